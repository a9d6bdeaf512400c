// The checks of what a Repository accepts (the limits and rules of storage/repository.h), so
// every backend refuses the same inputs with the same messages.
#pragma once

#include <string_view>

#include "engine/signature.h"
#include "engine/status.h"
#include "storage/repository.h"

namespace motiondb {

Status ValidateClipName(std::string_view name);  // 1..kMaxClipNameBytes, no NUL
Status ValidateTagKey(std::string_view key);     // [A-Za-z0-9_.-]{1,64}
Status ValidateTags(const Tags& tags);
Status ValidateClipId(std::string_view id);  // 64 lowercase hex digits
// A signature must describe the clip it is stored with (joints, frames) and have a major group.
Status ValidateSignatureFor(const Signature& s, int joints, int frames);
// A clip id prefix for Repository::FindClipsByIdPrefix: 1..64 lowercase hex digits.
Status ValidateClipIdPrefix(std::string_view prefix);
// A row limit of the handle lookups: >= 1.
Status ValidateLookupLimit(int limit);

}  // namespace motiondb
