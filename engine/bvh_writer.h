// Writing a Clip as BVH text. The output reads back (ReadBvh) to the same hierarchy, channel
// layout and values, to the precision written.
#pragma once

#include <filesystem>
#include <string>

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

struct BvhWriteOptions {
  int significant_digits = 9;  // at least 6; 17 round-trips doubles exactly
};

std::string WriteBvh(const Clip& clip, const BvhWriteOptions& options = {});
Status WriteBvhFile(const Clip& clip, const std::filesystem::path& path,
                    const BvhWriteOptions& options = {});

}  // namespace motiondb
