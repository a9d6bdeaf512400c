// Opaque ListClips page tokens.
//
// A token records the keyset position after the last clip of a page (its name and id) and a
// fingerprint of the filter it was issued for, authenticated with HMAC-SHA256 under a random
// per-database secret (stored in the meta table), and hex-encoded. A token that this database
// never issued -- garbage, an edited token, one from another database, or one presented with
// a different filter -- is rejected with kInvalidArgument.
#pragma once

#include <string>
#include <string_view>

#include "engine/status.h"
#include "storage/repository.h"

namespace motiondb {

struct PagePosition {
  std::string name;  // the last returned clip's name
  std::string id;    // and id: the next page starts strictly after (name, id)
};

class PageTokenCodec {
 public:
  explicit PageTokenCodec(std::string secret) : secret_(std::move(secret)) {}

  std::string Issue(const PagePosition& after, const ClipFilter& filter) const;
  Result<PagePosition> Parse(std::string_view token, const ClipFilter& filter) const;

 private:
  std::string Mac(std::string_view payload) const;
  std::string secret_;
};

}  // namespace motiondb
