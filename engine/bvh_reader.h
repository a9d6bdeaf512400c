// Reading BVH text into a Clip (METHOD.md §1).
//
// Accepts any whitespace between tokens, keywords in any case, joint names byte for byte, any
// subset and order of the six channels on any joint, several ROOTs, End Sites, and numbers with
// exponents, ".5" and "-0". Rejects nan/inf, a Frames: count that does not match the data rows,
// rows with too few or too many values, and anything else malformed.
//
// Every rejection is a Status with code kInvalidArgument (malformed) or kResourceExhausted (a
// cap in BvhLimits exceeded) and a SourceLocation (1-based line and column of the offending
// token) whose message says what was expected and what was found. Declared counts are never
// trusted for allocation before the data proves them.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string_view>

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

struct BvhLimits {
  std::size_t max_bytes = std::size_t{1} << 30;  // whole input
  int max_depth = 256;                           // nesting of JOINT / End Site blocks
  int max_joints = 4096;                         // ROOT + JOINT entries
  int max_channels = 6 * 4096;                   // channels per frame row
  long long max_frames = 10'000'000;             // data rows
  std::size_t max_name_bytes = 1024;             // one joint name
  long long max_values = 2'000'000'000;          // frames * channels
};

Result<Clip> ReadBvh(std::string_view text, const BvhLimits& limits = {});

// Reads the file and parses it. File-system errors are kNotFound / kInvalidArgument without a
// location; parse errors as ReadBvh.
Result<Clip> ReadBvhFile(const std::filesystem::path& path, const BvhLimits& limits = {});

}  // namespace motiondb
