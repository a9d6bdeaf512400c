#include "storage/library_copy.h"

#include "storage/motion_codec.h"
#include "storage/signature_codec.h"

namespace motiondb {

namespace {

Status Differs(std::string_view id, const std::string& what) {
  return Internal("clip " + std::string(id) + ": " + what + " differs after the copy");
}

bool SameProvenance(const std::optional<Provenance>& a, const std::optional<Provenance>& b) {
  if (a.has_value() != b.has_value()) return false;
  return !a || (a->parent_ids == b->parent_ids && a->parameters_json == b->parameters_json);
}

}  // namespace

Status CompareClip(Repository& a, Repository& b, std::string_view id) {
  Result<StoredClip> ca = a.GetClip(id);
  if (!ca.ok()) return ca.status();
  Result<StoredClip> cb = b.GetClip(id);
  if (!cb.ok()) return Status(cb.status().code(), "destination: " + cb.status().message());
  const ClipInfo& x = ca->info;
  const ClipInfo& y = cb->info;
  if (x.name != y.name) return Differs(id, "name");
  if (x.tags != y.tags) return Differs(id, "tags");
  if (x.frames != y.frames || x.frame_time != y.frame_time || x.joints != y.joints ||
      x.channels != y.channels || x.byte_size != y.byte_size) {
    return Differs(id, "frame, joint or size metadata");
  }
  if (x.skeleton_id != y.skeleton_id) return Differs(id, "skeleton id");
  if (x.created_unix_ms != y.created_unix_ms) return Differs(id, "creation time");
  if (x.reader_version != y.reader_version) return Differs(id, "reader version");
  if (!SameProvenance(x.provenance, y.provenance)) return Differs(id, "provenance");

  Result<std::string> sa = a.GetClipSource(id);
  if (!sa.ok()) return sa.status();
  Result<std::string> sb = b.GetClipSource(id);
  if (!sb.ok()) return sb.status();
  if (*sa != *sb) return Differs(id, "source bytes");

  Result<Clip> da = a.GetClipData(id);
  if (!da.ok()) return da.status();
  Result<Clip> db = b.GetClipData(id);
  if (!db.ok()) return db.status();
  // The stored encodings are bit-exact, so equal blobs mean equal clips (NaN payloads too).
  Result<std::string> ma = EncodeMotion(da->motion);
  Result<std::string> mb = EncodeMotion(db->motion);
  if (!ma.ok() || !mb.ok() || *ma != *mb) return Differs(id, "motion data");
  if (EncodeHierarchy(da->skeleton) != EncodeHierarchy(db->skeleton)) {
    return Differs(id, "hierarchy");
  }

  Result<std::vector<Signature>> ga = a.GetClipSignatures(id);
  if (!ga.ok()) return ga.status();
  Result<std::vector<Signature>> gb = b.GetClipSignatures(id);
  if (!gb.ok()) return gb.status();
  if (ga->size() != gb->size()) return Differs(id, "number of signatures");
  for (std::size_t i = 0; i < ga->size(); ++i) {
    if (EncodeSignature((*ga)[i]) != EncodeSignature((*gb)[i])) {
      return Differs(id, "signature " + SignatureSettings::Of((*ga)[i]).Key());
    }
  }
  return Status::Ok();
}

Result<CopyReport> CopyLibrary(Repository& from, Repository& to, const CopyOptions& options) {
  CopyReport report;
  ListClipsRequest request;
  request.page_size = options.page_size;
  do {
    Result<ClipPage> page = from.ListClips(request);
    if (!page.ok()) return page.status();
    for (const ClipInfo& listed : page->clips) {
      const std::string& id = listed.id;
      Result<std::vector<Signature>> signatures = from.GetClipSignatures(id);
      if (!signatures.ok()) return signatures.status();
      Result<Clip> data = from.GetClipData(id);
      if (!data.ok()) return data.status();
      Result<std::string> source = from.GetClipSource(id);
      if (!source.ok()) return source.status();
      NewClip clip;
      clip.name = listed.name;
      clip.tags = listed.tags;
      clip.source = std::move(*source);
      clip.clip = std::move(*data);
      clip.signature = std::move(signatures->front());
      for (std::size_t i = 1; i < signatures->size(); ++i) {
        clip.extra_signatures.push_back(std::move((*signatures)[i]));
      }
      clip.provenance = listed.provenance;
      clip.reader_version = listed.reader_version;
      clip.created_unix_ms = listed.created_unix_ms;
      Result<PutResult> put = to.PutClip(clip);
      if (!put.ok()) {
        return Status(put.status().code(),
                      "copying clip " + id + " (" + listed.name + "): " + put.status().message());
      }
      if (put->id != id) return Internal("clip " + id + " got id " + put->id + " on the copy");
      ++report.clips;
      report.created += put->created;
      report.signatures += static_cast<std::int64_t>(1 + clip.extra_signatures.size());
      report.source_bytes += listed.byte_size;
      if (options.verify) {
        MOTIONDB_RETURN_IF_ERROR(CompareClip(from, to, id));
        ++report.verified;
      }
      if (options.on_clip) options.on_clip(listed, put->created);
    }
    request.page_token = page->next_page_token;
  } while (!request.page_token.empty());
  return report;
}

}  // namespace motiondb
