// Who may call what: bearer tokens with roles, read < write < admin (README "Security").
//
// The tokens file (config key tokens_file) is JSON; only SHA-256 hashes of the secrets are kept:
//   { "tokens": [
//       { "name": "studio-ci", "role": "write",
//         "sha256": "<64 hex digits: SHA-256 of the secret's bytes>" } ] }
// `motiondbd token new --name NAME --role ROLE` makes a secret and prints the entry to add.
// A client sends the secret as gRPC metadata `authorization: Bearer <secret>`.
//
// The role table (RequiredRole): read may GetClip, ListClips, DownloadClip, FindSimilar,
// Analyze, RecommendEdits, GetPoses and Blend without store; write adds UploadClip, UploadClips,
// Blend with store and DeleteClip; admin adds GetStats and every method the table does not name
// (new RPCs are admin-only until placed in the table). The gRPC health service and server
// reflection are not MotionDb methods and stay open: health must answer load balancers, and
// reflection only describes the public proto.
#pragma once

#include <grpcpp/support/status.h>

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/status.h"

namespace motiondb::server {

enum class Role { kRead = 1, kWrite = 2, kAdmin = 3 };  // ordered: a role includes the lower

// "read" | "write" | "admin".
const char* RoleName(Role role);
// kInvalidArgument for anything but those three names (exact, lower case).
Result<Role> ParseRole(std::string_view name);

// The least role that may call the MotionDb method named as in the call log ("GetClip").
// Blend is listed at write because it may store; a Blend request without store needs only
// RequiredRoleForBlend(false) = read. Unknown methods need admin.
Role RequiredRole(std::string_view method);
Role RequiredRoleForBlend(bool store);

using TokenDigest = std::array<unsigned char, 32>;  // SHA-256

// SHA-256 of the secret's bytes as 64 lowercase hex digits (the tokens file's "sha256").
std::string TokenHashHex(std::string_view secret);

struct TokenEntry {
  std::string name;  // shown in the call log instead of the secret; 1-64 of [A-Za-z0-9_.@:-]
  Role role = Role::kRead;
  TokenDigest sha256{};
};

// The parsed tokens file. Immutable once built, so it is safe to share between threads.
class TokenTable {
 public:
  // kInvalidArgument naming the entry ("tokens[2].role: ...") for: text that is not a JSON
  // object with a "tokens" array, an unknown key, a missing or malformed name/role/sha256,
  // two entries with one name or one hash, or an empty list (it would refuse every call).
  static Result<TokenTable> Parse(std::string_view json_text);
  // Parse of the file's text; errors are prefixed with the path (also for an unreadable file).
  static Result<TokenTable> Load(const std::string& path);

  // The entry whose hash equals SHA-256(secret), or nullptr. Every entry is compared with a
  // constant-time comparison, and all of them are compared whatever matches.
  const TokenEntry* Find(std::string_view secret) const;
  const std::vector<TokenEntry>& entries() const { return entries_; }

 private:
  std::vector<TokenEntry> entries_;
};

// What a call may do, decided from its `authorization` metadata.
struct AuthDecision {
  grpc::Status status;     // OK, UNAUTHENTICATED or PERMISSION_DENIED (with a message)
  std::string token_name;  // the matching token's name; empty when none matched or checks off
};

class Authorizer {
 public:
  // No tokens: every call is allowed (the default; safe only on loopback, see tls.h).
  Authorizer() = default;
  explicit Authorizer(TokenTable tokens) : tokens_(std::move(tokens)) {}

  bool enabled() const { return tokens_.has_value(); }
  std::size_t token_count() const { return tokens_ ? tokens_->entries().size() : 0; }
  // authorization: the metadata value, nullopt when the call carried none. Accepted form:
  // "Bearer <secret>" (scheme case-insensitive). Never echoes the secret in a message.
  AuthDecision Check(std::optional<std::string_view> authorization, std::string_view method,
                     Role needed) const;

 private:
  std::optional<TokenTable> tokens_;
};

// A new random secret: "mdb_" + 64 hex digits (32 bytes from OpenSSL's RAND_bytes).
// kInternal if the random generator fails.
Result<std::string> NewTokenSecret();

}  // namespace motiondb::server
