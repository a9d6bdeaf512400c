// Reading BVH text into a Clip (docs/method.md §1).
//
// Accepts any whitespace between tokens (CR, LF and CRLF each end one line), keywords in any
// case, joint names byte for byte, any subset and order of the six channels on any joint
// (CHANNELS 0 too), several ROOTs, End Sites (kept on their parent), a leading UTF-8 byte order
// mark, blank lines (also between data rows), trailing whitespace, and numbers with a sign ('+' or
// '-'), exponents, ".5" and "-0".
//
// Rejects: nan/inf/hex and any other non-number where a number belongs; a channel value or
// OFFSET outside |value| <= 1e9, or a frame time outside 1e-4 .. 1e3 s (the rule for numbers,
// engine/numeric_limits.h: "LINE:COL: frame 3, channel 2: '1e308' is outside ..."); a Frames: count
// that does not match the data rows; a row with too few or too many values (a row is one line: a
// row split across lines or two rows on one line is an error); Frames: 0; a Frame Time that is not
// > 0; a hierarchy with no channel at all; duplicate channels in one joint; duplicate joint
// names; names that are not printable UTF-8 (NUL, control bytes, invalid sequences).
//
// Every rejection is a Status with code kInvalidArgument (malformed) or kResourceExhausted (a
// cap in BvhLimits exceeded) and a SourceLocation: the 1-based line and column (in bytes, a tab
// is one column) of the offending token, or of the line end where a row stopped short. The
// message says what was expected and what was found ("expected '{' after joint name, found
// 'OFFSET'", "frame 12 has 95 values, expected 96"); frames in messages are numbered from 0.
//
// Declared counts are never trusted for allocation: the values array grows with the data (at
// most what the remaining bytes could hold is reserved). A Frames: count above max_frames, or
// frames x channels above max_values, is rejected at once without reading the rows.
//
// Speed: one pass, no per-token allocation, numbers by fast_float. With parallel.threads > 1 and
// at least two parallel.min_chunk_bytes of MOTION rows, the rows are cut at line ends into up to
// that many chunks: each chunk's rows are counted, then parsed at once straight into their place
// in Motion::values. The clip is the serial reading's, bit for bit; input the chunks do not
// accept as plain rows (an error, a row count other than Frames:, a line end other than LF or
// CRLF between rows) is read again serially, so every error is the serial one (same message,
// line and column).
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string_view>

#include "engine/clip.h"
#include "engine/mapped_file.h"
#include "engine/motion_rows.h"
#include "engine/parallel.h"
#include "engine/status.h"

namespace motiondb {

// Version of the language ReadBvh accepts and of the Clip it builds. Bump it when either changes
// (a file accepted or rejected differently, a field filled differently), so that stored clips
// can record which reader produced them and be re-read when it changes.
inline constexpr int kBvhReaderVersion = 1;

// Caps on what one input may demand. Defaults suit trusted local files; a server should set
// smaller ones.
struct BvhLimits {
  std::size_t max_bytes = std::size_t{1} << 30;  // whole input
  int max_depth = 256;                           // nesting of JOINT / End Site blocks
  int max_joints = 4096;                         // ROOT + JOINT entries
  int max_channels = 6 * 4096;                   // channels per frame row
  long long max_frames = 10'000'000;             // data rows
  std::size_t max_name_bytes = 1024;             // one joint name
  long long max_values = 2'000'000'000;          // frames * channels
  // Asked at the Frames: line with frames * channels, before any row is read: a caller that
  // budgets memory across readers (the daemon's max_upload_memory_bytes) refuses a clip there.
  // Its error is returned with the location of the frame count. Unset: every size is admitted.
  std::function<Status(long long values)> admit_values;
};

// Parses a whole BVH text. On success the Skeleton is in file pre-order (parents before
// children) with depth, parent, first_channel filled in, and Motion holds frames x channels
// values row-major.
Result<Clip> ReadBvh(std::string_view text, const BvhLimits& limits = {},
                     const Parallelism& parallel = {});

// The same, of a mapped file: the pages of the text are given back as the rows are read
// (MappedFile::Release), so that a large clip's text is never resident whole. With a `spill`
// the rows are written to it (and Finish()ed) as they are read, a window of text at a time
// (cut in pieces for parallel.threads as above, else on the calling thread), and
// clip.motion's values stay empty (its frames, channels and frame time are set):
// nothing of the clip's size is held in memory. Errors as ReadBvh's, and the spill's own (a
// full disk is kResourceExhausted).
Result<Clip> ReadBvh(const MappedFile& file, const BvhLimits& limits = {},
                     const Parallelism& parallel = {}, MotionSpill* spill = nullptr);

// Reads the file and parses it. The size is checked against max_bytes before reading.
// File-system errors are kNotFound / kInvalidArgument without a location (a file over
// max_bytes is kResourceExhausted without a location); parse errors as ReadBvh.
Result<Clip> ReadBvhFile(const std::filesystem::path& path, const BvhLimits& limits = {},
                         const Parallelism& parallel = {});

}  // namespace motiondb
