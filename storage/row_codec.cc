#include "storage/row_codec.h"

#include <chrono>

#include "engine/bvh_reader.h"
#include "storage/motion_codec.h"
#include "storage/name_list.h"

namespace motiondb {

std::vector<std::string> SplitParentIds(std::string_view joined) {
  std::vector<std::string> ids;
  std::size_t start = 0;
  while (start < joined.size()) {
    const std::size_t comma = std::min(joined.find(',', start), joined.size());
    ids.emplace_back(joined.substr(start, comma - start));
    start = comma + 1;
  }
  return ids;
}

ClipInfo InfoOfPrepared(const PreparedClip& p, std::int64_t created_unix_ms) {
  const NewClip& in = *p.in;
  ClipInfo info;
  info.id = p.id;
  info.name = in.name;
  info.tags = in.tags;
  info.frames = in.clip.motion.frames;
  info.frame_time = in.clip.motion.frame_time;
  info.joints = static_cast<int>(in.clip.skeleton.joints.size());
  info.channels = in.clip.motion.channels;
  info.skeleton_id = p.skeleton_id;
  info.created_unix_ms = created_unix_ms;
  info.byte_size = static_cast<std::int64_t>(in.SourceBytes().size());
  info.provenance = in.provenance;
  info.reader_version = in.reader_version;
  return info;
}

Result<Clip> DecodeClipData(std::string_view clip_id, std::string_view motion,
                            std::string_view hierarchy) {
  Clip clip;
  MOTIONDB_ASSIGN_OR_RETURN(clip.motion, DecodeMotion(motion));
  MOTIONDB_ASSIGN_OR_RETURN(clip.skeleton, DecodeHierarchy(hierarchy));
  if (clip.skeleton.channel_count != clip.motion.channels) {
    return Internal("stored motion of clip " + std::string(clip_id) +
                    " does not match its skeleton's channel count");
  }
  return clip;
}

// Clips stored without a motion row are read again by this build's reader. A new reader version
// may parse their sources differently from what was analysed and stored: it must come with a
// migration that stores those clips' motion first (and then change this).
static_assert(kBvhReaderVersion == 1,
              "a new BVH reader must first store the motion of clips stored without a "
              "clip_motion row (row_codec.h ParseStoredSource)");

Result<Clip> ParseStoredSource(std::string_view clip_id, std::string_view source,
                               std::string_view hierarchy) {
  Result<Clip> clip = ReadBvh(source);
  if (!clip.ok()) {
    return Internal("the stored source of clip " + std::string(clip_id) +
                    " no longer parses: " + clip.status().ToString());
  }
  if (EncodeHierarchy(clip->skeleton) != hierarchy) {
    return Internal("the stored source of clip " + std::string(clip_id) +
                    " does not give its stored skeleton");
  }
  return clip;
}

Result<StoredSkeleton> DecodeSkeleton(std::string_view skeleton_id, std::string_view hierarchy,
                                      std::string_view rig, std::string_view canonical) {
  StoredSkeleton out;
  MOTIONDB_ASSIGN_OR_RETURN(out.skeleton, DecodeHierarchy(hierarchy));
  MOTIONDB_ASSIGN_OR_RETURN(out.mapping.canonical, DecodeNameList(canonical));
  out.id = std::string(skeleton_id);
  out.mapping.rig = std::string(rig);
  return out;
}

SourceSpan SourceSpanOf(std::int64_t size, std::int64_t offset, std::int64_t max_bytes,
                        bool whole) {
  if (whole) return {0, size};
  const std::int64_t begin = std::min(offset, size);
  return {begin, std::min(max_bytes, size - begin)};
}

std::string SourceRange(std::string whole_source, std::int64_t offset, std::int64_t max_bytes,
                        bool whole) {
  const std::int64_t size = static_cast<std::int64_t>(whole_source.size());
  const SourceSpan span = SourceSpanOf(size, offset, max_bytes, whole);
  if (span.begin == 0 && span.n == size) return whole_source;
  return whole_source.substr(static_cast<std::size_t>(span.begin),
                             static_cast<std::size_t>(span.n));
}

std::int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace motiondb
