#include "storage/sql_repository.h"

#include <algorithm>

#include "storage/clip_validation.h"
#include "storage/content_id.h"
#include "storage/row_codec.h"

namespace motiondb {

SqlRepository::SqlRepository(std::string page_token_secret)
    : library_id_(ContentId("motiondb library id\n" + page_token_secret).substr(0, 16)),
      tokens_(std::move(page_token_secret)) {}

Result<Clip> SqlRepository::GetClipData(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Result<Clip> clip = Internal("clip data not read");
  std::string hierarchy;  // kept when the motion is parsed from the source
  MOTIONDB_RETURN_IF_ERROR(
      ReadClipData(id, [&](std::string_view motion, std::string_view stored_hierarchy) {
        if (motion.empty()) {
          hierarchy = stored_hierarchy;
        } else {
          clip = DecodeClipData(id, motion, stored_hierarchy);
        }
        return Status::Ok();
      }));
  if (hierarchy.empty()) return clip;
  Result<std::string> source = ReadSource(id, 0, 0, /*whole=*/true);
  if (!source.ok()) return source.status();
  return ParseStoredSource(id, *source, hierarchy);
}

Result<std::string> SqlRepository::GetClipSource(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  return ReadSource(id, 0, 0, /*whole=*/true);
}

Result<std::string> SqlRepository::ReadClipSource(std::string_view id, std::int64_t offset,
                                                  std::int64_t max_bytes) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  if (offset < 0 || max_bytes < 0) return InvalidArgument("offset and length must be >= 0");
  return ReadSource(id, offset, std::min(max_bytes, kMaxSourceChunk), /*whole=*/false);
}

Result<ClipPage> SqlRepository::ListClips(const ListClipsRequest& request) {
  MOTIONDB_ASSIGN_OR_RETURN(
      const ListClipsQuery q,
      PlanListClips(request, tokens_, kInfoColumns, [this](int n) { return Placeholder(n); }));
  ClipPage page;
  bool more = false;
  MOTIONDB_RETURN_IF_ERROR(ReadClipPage(q, page.clips, more, page.total_clips));
  if (more && !page.clips.empty()) {
    page.next_page_token =
        tokens_.Issue({page.clips.back().name, page.clips.back().id}, request.filter);
  }
  return page;
}

Result<std::vector<PaperCandidate>> SqlRepository::FindPaper(const Signature& query,
                                                             MajorMatch match,
                                                             std::optional<int> limit) {
  MOTIONDB_ASSIGN_OR_RETURN(const PaperQuery q, PlanPaperQuery(query, match, limit));
  std::vector<PaperCandidate> out;
  if (q.key.empty()) return out;  // nothing can match, or nothing wanted
  MOTIONDB_RETURN_IF_ERROR(ReadPaperCandidates(q, SignatureSettings::Of(query).Key(), match, out));
  q.Finish(out);
  return out;
}

Result<std::vector<PaperCandidate>> SqlRepository::FindPaperSimilar(const Signature& query,
                                                                    MajorMatch match) {
  return FindPaper(query, match, std::nullopt);
}

Result<std::vector<PaperCandidate>> SqlRepository::FindPaperSimilarTop(const Signature& query,
                                                                       MajorMatch match,
                                                                       int limit) {
  return FindPaper(query, match, limit);
}

Status SqlRepository::ForEachFeatures(const SignatureSettings& settings,
                                      const std::function<Status(const FeatureRow&)>& fn) {
  return ForEachFeaturesWithSeq(settings, fn).status();
}

Result<StoredSkeleton> SqlRepository::GetSkeleton(std::string_view skeleton_id) {
  if (!IsWellFormedId(skeleton_id)) {
    return InvalidArgument("skeleton id must be 64 lowercase hex digits");
  }
  Result<StoredSkeleton> out = Internal("skeleton not read");
  MOTIONDB_RETURN_IF_ERROR(ReadSkeleton(
      skeleton_id,
      [&](std::string_view hierarchy, std::string_view rig, std::string_view canonical) {
        out = DecodeSkeleton(skeleton_id, hierarchy, rig, canonical);
        return Status::Ok();
      }));
  return out;
}

// --- Clip handles: the lookups behind naming a clip by id prefix or name, and the stored
// blends made from a clip.

Result<std::vector<ClipRef>> SqlRepository::FindClipsByIdPrefix(std::string_view id_prefix,
                                                                int limit) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipIdPrefix(id_prefix));
  MOTIONDB_RETURN_IF_ERROR(ValidateLookupLimit(limit));
  // Every id is lowercase hex, so [prefix, prefix + "g") is exactly the ids with that prefix:
  // a range of the primary key.
  ListClipsQuery q;
  q.page_size = limit;
  q.params = {{std::string(id_prefix), false}, {std::string(id_prefix) + "g", false}};
  q.sql = "SELECT id, name FROM clips WHERE id >= " + Placeholder(1) + " AND id < " +
          Placeholder(2) + " ORDER BY id LIMIT " + Placeholder(3);
  std::vector<ClipRef> out;
  MOTIONDB_RETURN_IF_ERROR(ReadClipRefs(q, out));
  return out;
}

Result<std::vector<ClipRef>> SqlRepository::FindClipsByName(std::string_view name, int limit) {
  MOTIONDB_RETURN_IF_ERROR(ValidateLookupLimit(limit));
  ListClipsQuery q;
  q.page_size = limit;
  q.params = {{std::string(name), true}};
  q.sql = "SELECT id, name FROM clips WHERE name = " + Placeholder(1) + " ORDER BY id LIMIT " +
          Placeholder(2);
  std::vector<ClipRef> out;
  MOTIONDB_RETURN_IF_ERROR(ReadClipRefs(q, out));
  return out;
}

Result<std::vector<ClipRef>> SqlRepository::FindChildClips(std::string_view parent_id, int limit) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(parent_id));
  MOTIONDB_RETURN_IF_ERROR(ValidateLookupLimit(limit));
  // parent_ids is the ids joined by ','; an id is 64 hex digits (no LIKE wildcard), so a
  // substring match of a whole id is a match of one of the parents.
  ListClipsQuery q;
  q.page_size = limit;
  q.params = {{"%" + std::string(parent_id) + "%", false}};
  q.sql = "SELECT id, name FROM clips WHERE parent_ids IS NOT NULL AND parent_ids LIKE " +
          Placeholder(1) + " ORDER BY id LIMIT " + Placeholder(2);
  std::vector<ClipRef> out;
  MOTIONDB_RETURN_IF_ERROR(ReadClipRefs(q, out));
  return out;
}

}  // namespace motiondb
