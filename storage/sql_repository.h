// The core both SQL backends share: everything a Repository method does above its SQL
// (checking arguments, planning the query, decoding rows, assembling the answer), written
// once. A backend (storage/sqlite/, storage/postgres/) derives from SqlRepository, implements
// the remaining Repository methods and the hooks below with its own statements and
// connections, and decodes rows with storage/row_codec.h.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "storage/candidate_store.h"
#include "storage/list_query.h"
#include "storage/page_token.h"
#include "storage/paper_query.h"
#include "storage/repository.h"

#ifndef MOTIONDB_VERSION
#define MOTIONDB_VERSION "unknown"
#endif

namespace motiondb {

// The meta row holding the page-token secret, made once per library.
inline constexpr const char* kPageTokenSecretKey = "page_token_secret";
// ReadClipSource returns at most this many bytes per call.
inline constexpr std::int64_t kMaxSourceChunk = std::int64_t{64} << 20;

class SqlRepository : public Repository, public CandidateStore {
 public:
  CandidateStore* candidates() override { return this; }
  // From the page-token secret (one-way: the id does not reveal it).
  std::string LibraryId() const override { return library_id_; }
  Result<Clip> GetClipData(std::string_view id) override;
  Result<std::string> GetClipSource(std::string_view id) override;
  Result<std::string> ReadClipSource(std::string_view id, std::int64_t offset,
                                     std::int64_t max_bytes) override;
  Result<ClipPage> ListClips(const ListClipsRequest& request) override;
  Result<std::vector<PaperCandidate>> FindPaperSimilar(const Signature& query,
                                                       MajorMatch match) override;
  Result<std::vector<PaperCandidate>> FindPaperSimilarTop(const Signature& query, MajorMatch match,
                                                          int limit) override;
  Status ForEachFeatures(const SignatureSettings& settings,
                         const std::function<Status(const FeatureRow&)>& fn) override;
  Result<StoredSkeleton> GetSkeleton(std::string_view skeleton_id) override;
  Result<std::vector<ClipRef>> FindClipsByIdPrefix(std::string_view id_prefix, int limit) override;
  Result<std::vector<ClipRef>> FindClipsByName(std::string_view name, int limit) override;
  Result<std::vector<ClipRef>> FindChildClips(std::string_view parent_id, int limit) override;

 protected:
  // `page_token_secret`: the library's secret (kPageTokenSecretKey) that signs ListClips tokens.
  explicit SqlRepository(std::string page_token_secret);

  // The hooks: each runs its statements on one read snapshot. `id` is well-formed.

  // Calls fn with the clip's clip_motion.data ("" when it has no such row: clips stored from
  // schema v7 / PostgreSQL v6 on keep only their source) and skeletons.hierarchy; kNotFound if
  // absent.
  virtual Status ReadClipData(
      std::string_view id,
      const std::function<Status(std::string_view motion, std::string_view hierarchy)>& fn) = 0;
  // Calls fn with the skeleton's hierarchy, rig and canonical columns; kNotFound if absent.
  virtual Status ReadSkeleton(
      std::string_view skeleton_id,
      const std::function<Status(std::string_view hierarchy, std::string_view rig,
                                 std::string_view canonical)>& fn) = 0;
  // The original bytes [offset, offset + max_bytes) of the clip's source (clipped to its end),
  // or all of them when `whole`; offset and max_bytes are >= 0. kNotFound if absent.
  virtual Result<std::string> ReadSource(std::string_view id, std::int64_t offset,
                                         std::int64_t max_bytes, bool whole) = 0;
  // Runs q (its params, then LIMIT q.page_size + 1) and fills `clips` with at most
  // q.page_size rows, tags included; `more` says whether a further row came. When q.count_sql
  // is set, `total` is its answer (with q.count_params), read on the same snapshot as the
  // page; otherwise `total` is left as it is.
  virtual Status ReadClipPage(const ListClipsQuery& q, std::vector<ClipInfo>& clips, bool& more,
                              std::optional<std::int64_t>& total) = 0;
  // Runs q.sql (a SELECT of clips' id and name ending in "LIMIT <placeholder after q.params>")
  // with q.params, then q.page_size as the limit, and appends the rows to `out`. q.sql is one
  // of the few fixed texts of the clip-handle lookups, so a backend may keep it prepared.
  virtual Status ReadClipRefs(const ListClipsQuery& q, std::vector<ClipRef>& out) = 0;
  // The n-th bound parameter of a ListClipsQuery in this dialect (?n, $n).
  virtual std::string Placeholder(int n) const = 0;
  // Appends to `out`, through q.Keep, the clip_major rows of these settings with q.key in the
  // match's key column: without q.limit every row with |ec - q.ec| <= q.sigma (the index
  // range); with it, walking the (settings, key, ec) index outwards from q.ec in both
  // directions, each side stopping after q.limit rows passed (the union of both sides' first
  // q.limit holds the overall first q.limit). q.key is not empty.
  virtual Status ReadPaperCandidates(const PaperQuery& q, const std::string& settings,
                                     MajorMatch match, std::vector<PaperCandidate>& out) = 0;

 private:
  Result<std::vector<PaperCandidate>> FindPaper(const Signature& query, MajorMatch match,
                                                std::optional<int> limit);

  const std::string library_id_;  // immutable
  const PageTokenCodec tokens_;   // immutable, safe to share
};

}  // namespace motiondb
