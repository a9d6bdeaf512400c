// Writing a Clip as BVH text. The output reads back (ReadBvh) to the same hierarchy, channel
// layout and values, to the precision written.
//
// Layout: LF line ends, one tab per nesting level, each joint's OFFSET then CHANNELS (omitted
// when it has none), its child JOINTs, then its End Sites. Joints are written in pre-order of
// the parent links (children in index order) and each data row follows that order, taking the
// values from each joint's first_channel; a clip read by ReadBvh is written in its own order.
// The frame time is always written exactly (shortest round-trip text).
//
// The clip must be well formed: joints need not be in pre-order, but parent indices must form
// a forest, and names must be non-empty without whitespace (as ReadBvh guarantees); otherwise
// the text will not read back.
#pragma once

#include <filesystem>
#include <string>

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

struct BvhWriteOptions {
  // Significant digits of OFFSETs and values (general format, as %g). Clamped to [6, 17];
  // 17 writes the shortest text that reads back to exactly the same double.
  int significant_digits = 9;
};

std::string WriteBvh(const Clip& clip, const BvhWriteOptions& options = {});
// Writes WriteBvh's text to `path` (replacing it). kInvalidArgument if the file cannot be
// opened, kUnavailable if the write or the close fails (e.g. disk full).
Status WriteBvhFile(const Clip& clip, const std::filesystem::path& path,
                    const BvhWriteOptions& options = {});

}  // namespace motiondb
