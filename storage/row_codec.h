// One decoding of the rows both SQL backends store, for any row type with the accessors
//   std::string_view Text(int col)  (text, blob or bytea bytes, valid while the row is)
//   std::int64_t Int(int col); double Double(int col); bool IsNull(int col)
// (SQLite's Statement, PostgreSQL's PgRow). Columns are 0-based from where the caller says.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/clip.h"
#include "engine/status.h"
#include "storage/clip_encoding.h"
#include "storage/repository.h"

namespace motiondb {

// The clip columns every metadata read selects (clips c), in ReadClipInfo's order.
inline constexpr const char* kInfoColumns =
    "c.id, c.name, c.frames, c.frame_time, c.joint_count, c.channel_count, c.skeleton_id, "
    "c.created_unix_ms, c.byte_size, c.parent_ids, c.parameters_json, c.reader_version";
inline constexpr int kInfoColumnCount = 12;

// clips.parent_ids: the parents' ids joined by ','.
std::vector<std::string> SplitParentIds(std::string_view joined);

// A ClipInfo (without tags) from the kInfoColumns of `row`, starting at column `first`.
template <typename Row>
ClipInfo ReadClipInfo(const Row& row, int first = 0) {
  ClipInfo info;
  info.id = std::string(row.Text(first + 0));
  info.name = std::string(row.Text(first + 1));
  info.frames = static_cast<int>(row.Int(first + 2));
  info.frame_time = row.Double(first + 3);
  info.joints = static_cast<int>(row.Int(first + 4));
  info.channels = static_cast<int>(row.Int(first + 5));
  info.skeleton_id = std::string(row.Text(first + 6));
  info.created_unix_ms = row.Int(first + 7);
  info.byte_size = row.Int(first + 8);
  if (!row.IsNull(first + 9)) {
    Provenance p;
    p.parent_ids = SplitParentIds(row.Text(first + 9));
    p.parameters_json = std::string(row.Text(first + 10));
    info.provenance = std::move(p);
  }
  info.reader_version = row.IsNull(first + 11) ? 0 : static_cast<int>(row.Int(first + 11));
  return info;
}

// The columns of a clip_major read, in ReadMajorRow's order.
inline constexpr const char* kMajorColumns = "clip_id, major_key, canonical_key, ec, sigma";

template <typename Row>
void ReadMajorRow(const Row& row, MajorRow& out) {
  out.clip_id = std::string(row.Text(0));
  out.major_key = std::string(row.Text(1));
  out.canonical_key = row.IsNull(2) ? std::string() : std::string(row.Text(2));
  out.ec = row.Double(3);
  out.sigma = row.Double(4);
}

// What GetClip(id).info reads back from the rows InsertClip writes for `p`.
ClipInfo InfoOfPrepared(const PreparedClip& p, std::int64_t created_unix_ms);

// A clip from its clip_motion.data and skeletons.hierarchy blobs; kInternal when either is
// corrupt or they disagree.
Result<Clip> DecodeClipData(std::string_view clip_id, std::string_view motion,
                            std::string_view hierarchy);

// A clip stored without a clip_motion row (schema v7 / PostgreSQL v6 on): its source parsed
// again, by the reader that stored it (clips.reader_version; a reader change that reads a
// stored source differently must store such clips' motion first), with the reader's default
// limits (never the upload caps of the day: a stored clip stays readable when they are
// lowered). kInternal when the source no longer parses or its hierarchy is not the stored one.
Result<Clip> ParseStoredSource(std::string_view clip_id, std::string_view source,
                               std::string_view hierarchy);

// A skeleton from its row (hierarchy blob, rig name, canonical-name list).
Result<StoredSkeleton> DecodeSkeleton(std::string_view skeleton_id, std::string_view hierarchy,
                                      std::string_view rig, std::string_view canonical);

// The range [offset, offset + max_bytes) of a source of `size` bytes, clipped to its end; all
// of it when `whole`: the `n` bytes from `begin`.
struct SourceSpan {
  std::int64_t begin = 0;
  std::int64_t n = 0;
};
SourceSpan SourceSpanOf(std::int64_t size, std::int64_t offset, std::int64_t max_bytes, bool whole);

// That range of `whole_source`.
std::string SourceRange(std::string whole_source, std::int64_t offset, std::int64_t max_bytes,
                        bool whole);

// Milliseconds since 1970 UTC.
std::int64_t NowUnixMs();

}  // namespace motiondb
