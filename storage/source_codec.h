// How a clip's uploaded bytes (table clip_sources) are stored: raw, or as one zstd frame.
//
// clip_sources.codec (schema v5 on SQLite, v3 on PostgreSQL) says which, per row:
//   0 = raw: the uploaded bytes as they are (every row written before; and clips this build
//       leaves uncompressed), so a ranged read fetches only the bytes it returns.
//   1 = zstd: one zstd frame (level 1) with its content size and an XXH64 content checksum.
// The clip id stays the SHA-256 of the original bytes, and clips.byte_size their size; every
// read returns the original bytes byte-exact.
//
// A source is compressed when it is at least kMinCompressedSourceBytes and at most
// kMaxCompressedSourceBytes long and compression saves at least an eighth of it. Small BVH
// files shrink about 4x (a 41 KB 30-frame Bandai clip to ~10 KB), which cuts what SQLite
// writes through its WAL and again in the checkpoint. Larger clips stay raw: a chunked
// download (ReadClipSource, 1 MiB chunks) of a compressed clip would decompress the whole
// clip for every chunk, and the write cost of a large clip is dominated by its analysis.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "engine/status.h"

namespace motiondb {

// kFile: SQLite only, the bytes are in a file beside the library (sqlite/source_files.h) and
// the row's are empty; CheckSourceCodec refuses it (the SQLite reader handles it before).
enum class SourceCodec : std::int64_t { kRaw = 0, kZstd = 1, kFile = 2 };

inline constexpr std::size_t kMinCompressedSourceBytes = 512;
inline constexpr std::size_t kMaxCompressedSourceBytes = std::size_t{1} << 20;

// What to store in clip_sources for `source`: codec kZstd when it pays (see above), else kRaw.
// In the raw case `bytes` is empty and the caller stores `source` itself (no copy).
struct EncodedSource {
  SourceCodec codec = SourceCodec::kRaw;
  std::string bytes;  // the zstd frame when codec == kZstd
};

// Encodes sources for storage, one zstd context kept across calls: setting a context up costs
// about a tenth of compressing a 41 KB clip, so a batch of clips shares one. One thread at a
// time.
class SourceEncoder {
 public:
  SourceEncoder();
  ~SourceEncoder();
  SourceEncoder(const SourceEncoder&) = delete;
  SourceEncoder& operator=(const SourceEncoder&) = delete;

  EncodedSource Encode(std::string_view source);

 private:
  struct Context;
  std::unique_ptr<Context> context_;  // made on the first source worth compressing
};

// One source, with a context of its own.
EncodedSource EncodeSource(std::string_view source);

// The original bytes of a stored kZstd row; `byte_size` is clips.byte_size (at most
// kMaxCompressedSourceBytes). Any damage (not a zstd frame, wrong content size, checksum
// mismatch, trailing bytes) is kInternal "corrupt stored source of clip ID: ...", as
// motion_codec does for its blobs; never a crash.
Result<std::string> DecodeSource(std::string_view stored, std::int64_t byte_size,
                                 std::string_view clip_id);

// kInternal (corrupt) for a codec value this build does not know.
Status CheckSourceCodec(std::int64_t codec, std::string_view clip_id);

}  // namespace motiondb
