#include "storage/clip_encoding.h"

#include "storage/clip_validation.h"
#include "storage/content_id.h"
#include "storage/motion_codec.h"  // EncodeHierarchy
#include "storage/name_list.h"
#include "storage/paper_query.h"
#include "storage/signature_codec.h"

namespace motiondb {

EncodedSignature EncodeForStorage(const Signature& s) {
  EncodedSignature e;
  e.settings = SignatureSettings::Of(s).Key();
  e.data = EncodeSignature(s);
  e.features = EncodeFeatures(s.features);
  e.major_key = MajorNameKey(s);
  e.canonical_key = MajorCanonicalKey(s);
  const Cluster& major = s.grouping.clusters.front();
  e.major_count = static_cast<int>(major.joints.size());
  e.ec = major.energy;
  e.sigma = major.stddev;
  return e;
}

Result<PreparedClip> PrepareClip(const NewClip& in, SourceEncoder& sources,
                                 const std::function<bool(const std::string&)>& encode_source) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipName(in.name));
  MOTIONDB_RETURN_IF_ERROR(ValidateTags(in.tags));
  const Skeleton& skeleton = in.clip.skeleton;
  const Motion& motion = in.clip.motion;
  if (skeleton.joints.empty()) return InvalidArgument("clip has no joints");
  if (motion.channels != skeleton.channel_count) {
    return InvalidArgument("motion has " + std::to_string(motion.channels) +
                           " channels, the skeleton " + std::to_string(skeleton.channel_count));
  }
  // The motion itself is not stored (GetClipData parses the source again), but it must be
  // whole: the signature was computed from it. A spooled clip's rows were analyzed from a file
  // (engine/motion_rows.h), so it has none in memory.
  const bool spilled = in.spooled_source != nullptr && motion.values.empty();
  if (!spilled &&
      motion.values.size() != static_cast<std::size_t>(motion.frames) * motion.channels) {
    return InvalidArgument("motion has " + std::to_string(motion.values.size()) + " values, not " +
                           std::to_string(motion.frames) + " frames x " +
                           std::to_string(motion.channels) + " channels");
  }
  const int joints = static_cast<int>(skeleton.joints.size());
  MOTIONDB_RETURN_IF_ERROR(ValidateSignatureFor(in.signature, joints, motion.frames));
  PreparedClip p;
  p.in = &in;
  if (in.provenance) {
    for (const std::string& parent : in.provenance->parent_ids) {
      MOTIONDB_RETURN_IF_ERROR(ValidateClipId(parent));
      if (!p.parent_ids.empty()) p.parent_ids += ',';
      p.parent_ids += parent;
    }
  }
  p.id = in.id.empty() ? ContentId(in.SourceBytes()) : in.id;
  if (p.id.empty()) return Internal("SHA-256 failed");
  if (!IsWellFormedId(p.id)) return InvalidArgument("the clip's id is not 64 lowercase hex digits");
  if (encode_source(p.id)) p.source = sources.Encode(in.SourceBytes());
  p.hierarchy = EncodeHierarchy(skeleton);
  p.skeleton_id = ContentId(p.hierarchy);
  p.canonical = EncodeNameList(in.signature.mapping.canonical);
  p.sig = EncodeForStorage(in.signature);
  for (const Signature& extra : in.extra_signatures) {
    MOTIONDB_RETURN_IF_ERROR(ValidateSignatureFor(extra, joints, motion.frames));
    p.extras.push_back(EncodeForStorage(extra));
    for (std::size_t k = 0; k + 1 < p.extras.size(); ++k) {
      if (p.extras[k].settings == p.extras.back().settings) {
        return InvalidArgument("two extra signatures with settings " + p.extras.back().settings);
      }
    }
    if (p.extras.back().settings == p.sig.settings) {
      return InvalidArgument("an extra signature repeats the main signature's settings " +
                             p.sig.settings);
    }
  }
  return p;
}

}  // namespace motiondb
