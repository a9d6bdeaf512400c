// Clip handles: how a request names a stored clip. Resolved here, in one place, for every RPC
// that takes a clip (GetClip, DeleteClip, DownloadClip, RecommendEdits, FindSimilar.clip_id,
// Blend's A and B) and for any other front end of the same repository (the web viewer).
//
// A handle is one of
//   - the full id: 64 hex digits (upper case is read as lower case). Always taken as an id,
//     without a read (a clip whose name is 64 hex digits can only be named by its id);
//   - a unique id prefix: 6 to 63 hex digits (upper case is read as lower case), like git's
//     short ids; the human output shows 12;
//   - an exact clip name, byte for byte.
// A handle of 6..63 hex digits is looked up both as a prefix and as a name; the union of the
// matches counts. Exactly one match resolves; none is kNotFound; several is
// kFailedPrecondition ("ambiguous"), whose message lists up to kMaxListedCandidates of them as
// "<12-digit id> (<name>)" so the caller can pick a longer prefix. An empty handle, one longer
// than kMaxClipNameBytes or holding a NUL is kInvalidArgument.
//
// Names are kept unique by the service (CheckNameFree, below): a library written before that
// rule may still hold duplicate names; such a name is then ambiguous and its clips are named by
// id prefix.
#pragma once

#include <string>
#include <string_view>

#include "engine/status.h"
#include "storage/repository.h"

namespace motiondb::server {

inline constexpr std::size_t kMinIdPrefix = 6;     // hex digits
inline constexpr std::size_t kShortIdDigits = 12;  // what human output shows
inline constexpr int kMaxListedCandidates = 10;    // of an ambiguous handle

// The first 12 hex digits of an id (the whole text when shorter).
std::string ShortId(std::string_view id);

// Resolves `handle` as above. `field` names the request field in messages ("clip_a_id"). The
// returned ClipRef's name is empty when the handle was a full id (nothing was read).
Result<ClipRef> ResolveClipHandle(Repository& repo, std::string_view handle,
                                  std::string_view field);

// kAlreadyExists when a clip other than `id` is stored under `name` (the message names it by
// short id); ok when the name is free or names that very clip (re-uploading the same bytes
// under their own name is no change). The check is a read before the write: two concurrent
// uploads of different bytes under one new name can both pass it, and the name is then
// ambiguous as above.
Status CheckNameFree(Repository& repo, std::string_view name, std::string_view id);

// `base` when no clip holds that name, else "base (2)", "base (3)", ... the first free one
// (up to 1000 tries, then kAlreadyExists). For names the service makes up (a stored blend's
// default name), so a second blend of the same parents is stored, not refused.
Result<std::string> FreeName(Repository& repo, const std::string& base);

}  // namespace motiondb::server
