#include "server/clip_handle.h"

#include <algorithm>
#include <cctype>

namespace motiondb::server {

namespace {

bool IsHex(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; });
}

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string Quoted(std::string_view s) {
  constexpr std::size_t kShown = 80;
  std::string out = "\"" + std::string(s.substr(0, kShown));
  if (s.size() > kShown) out += "...";
  return out + "\"";
}

std::string Describe(const ClipRef& c) { return ShortId(c.id) + " (" + c.name + ")"; }

}  // namespace

std::string ShortId(std::string_view id) { return std::string(id.substr(0, kShortIdDigits)); }

Result<ClipRef> ResolveClipHandle(Repository& repo, std::string_view handle,
                                  std::string_view field) {
  const std::string what = std::string(field);
  if (handle.empty()) {
    return InvalidArgument(what + ": a clip handle is required (an id, an id prefix of at least " +
                           std::to_string(kMinIdPrefix) + " hex digits, or a clip name)");
  }
  if (handle.size() > kMaxClipNameBytes || handle.find('\0') != std::string_view::npos) {
    return InvalidArgument(what + ": a clip handle is at most " +
                           std::to_string(kMaxClipNameBytes) + " bytes without NUL");
  }
  if (handle.size() == 64 && IsHex(handle)) return ClipRef{Lower(handle), ""};

  // One more than the listed candidates tells "and more".
  const int limit = kMaxListedCandidates + 1;
  std::vector<ClipRef> found;
  auto by_name = repo.FindClipsByName(handle, limit);
  if (!by_name.ok()) return by_name.status();
  found = std::move(by_name).value();
  const bool prefix = handle.size() >= kMinIdPrefix && handle.size() < 64 && IsHex(handle);
  if (prefix) {
    auto by_id = repo.FindClipsByIdPrefix(Lower(handle), limit);
    if (!by_id.ok()) return by_id.status();
    for (ClipRef& c : *by_id) {
      const bool seen =
          std::any_of(found.begin(), found.end(), [&](const ClipRef& f) { return f.id == c.id; });
      if (!seen) found.push_back(std::move(c));
    }
  }
  if (found.size() == 1) return std::move(found.front());
  if (found.empty()) {
    std::string hint;
    if (IsHex(handle) && handle.size() < kMinIdPrefix) {
      hint = " (an id prefix needs at least " + std::to_string(kMinIdPrefix) + " hex digits)";
    }
    return NotFound(what + ": no clip has the name or id prefix " + Quoted(handle) + hint);
  }
  std::sort(found.begin(), found.end(),
            [](const ClipRef& x, const ClipRef& y) { return x.id < y.id; });
  std::string list;
  const std::size_t shown = std::min<std::size_t>(found.size(), kMaxListedCandidates);
  for (std::size_t i = 0; i < shown; ++i) list += (i ? ", " : "") + Describe(found[i]);
  if (found.size() > shown) list += ", and more";
  const std::string count = found.size() > shown
                                ? "more than " + std::to_string(kMaxListedCandidates)
                                : std::to_string(found.size());
  return FailedPrecondition(what + ": clip handle " + Quoted(handle) + " is ambiguous, " + count +
                            " clips match: " + list + "; name one by a longer id prefix");
}

Status CheckNameFree(Repository& repo, std::string_view name, std::string_view id) {
  auto same = repo.FindClipsByName(name, 2);
  if (!same.ok()) return same.status();
  for (const ClipRef& c : *same) {
    if (c.id != id) {
      return AlreadyExists("a clip named " + Quoted(name) + " is already stored (" + ShortId(c.id) +
                           "); clip names are unique: choose another name");
    }
  }
  return Status::Ok();
}

Result<std::string> FreeName(Repository& repo, const std::string& base) {
  constexpr int kTries = 1000;
  // Leave room for the " (NNNN)" suffix within the name limit.
  std::size_t keep = std::min(base.size(), kMaxClipNameBytes - 8);
  while (keep > 0 && keep < base.size() &&
         (static_cast<unsigned char>(base[keep]) & 0xC0) == 0x80) {
    --keep;  // do not cut a UTF-8 sequence
  }
  const std::string stem = base.substr(0, keep);
  for (int n = 1; n <= kTries; ++n) {
    const std::string name = n == 1 ? stem : stem + " (" + std::to_string(n) + ")";
    auto same = repo.FindClipsByName(name, 1);
    if (!same.ok()) return same.status();
    if (same->empty()) return name;
  }
  return AlreadyExists("no free name of the form " + Quoted(stem) +
                       " (N) up to N = " + std::to_string(kTries));
}

}  // namespace motiondb::server
