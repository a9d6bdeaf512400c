// The canonical-name list of a skeleton as stored (skeletons.canonical).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/status.h"

namespace motiondb {

// u32 count + (u32 length + bytes) each.
std::string EncodeNameList(const std::vector<std::string>& names);
Result<std::vector<std::string>> DecodeNameList(std::string_view blob);

}  // namespace motiondb
