#include "server/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

namespace motiondb::server {
namespace {

constexpr char kHex[] = "0123456789abcdef";
constexpr std::size_t kMaxTokenName = 64;
// A secret longer than this is refused before hashing (a metadata value may be up to 8 KB).
constexpr std::size_t kMaxSecretBytes = 1024;

std::string Hex(const unsigned char* bytes, std::size_t n) {
  std::string out;
  out.reserve(n * 2);
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(kHex[bytes[i] >> 4]);
    out.push_back(kHex[bytes[i] & 0xf]);
  }
  return out;
}

// false only if OpenSSL cannot allocate its digest context.
bool Sha256(std::string_view bytes, TokenDigest* out) {
  unsigned int length = 0;
  return EVP_Digest(bytes.data(), bytes.size(), out->data(), &length, EVP_sha256(), nullptr) == 1 &&
         length == out->size();
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool ParseDigest(const std::string& hex, TokenDigest* out) {
  if (hex.size() != 2 * out->size()) return false;
  for (std::size_t i = 0; i < out->size(); ++i) {
    const int hi = HexValue(hex[2 * i]), lo = HexValue(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    (*out)[i] = static_cast<unsigned char>(hi * 16 + lo);
  }
  return true;
}

bool IsNameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-' ||
         c == '@' || c == ':';
}

// The rows of the role table, in the proto's order.
const std::map<std::string_view, Role>& RoleTable() {
  static const std::map<std::string_view, Role> table = {
      {"UploadClip", Role::kWrite}, {"UploadClips", Role::kWrite},   {"GetClip", Role::kRead},
      {"ListClips", Role::kRead},   {"DeleteClip", Role::kWrite},    {"DownloadClip", Role::kRead},
      {"Analyze", Role::kRead},     {"RecommendEdits", Role::kRead}, {"FindSimilar", Role::kRead},
      {"Blend", Role::kWrite},  // see RequiredRoleForBlend
      {"GetStats", Role::kAdmin},   {"GetPoses", Role::kRead},
  };
  return table;
}

}  // namespace

const char* RoleName(Role role) {
  switch (role) {
    case Role::kRead:
      return "read";
    case Role::kWrite:
      return "write";
    case Role::kAdmin:
      return "admin";
  }
  return "?";
}

Result<Role> ParseRole(std::string_view name) {
  if (name == "read") return Role::kRead;
  if (name == "write") return Role::kWrite;
  if (name == "admin") return Role::kAdmin;
  return InvalidArgument("role must be read, write or admin, got \"" +
                         std::string(name.substr(0, 40)) + "\"");
}

Role RequiredRole(std::string_view method) {
  const auto& table = RoleTable();
  auto it = table.find(method);
  return it == table.end() ? Role::kAdmin : it->second;
}

Role RequiredRoleForBlend(bool store) { return store ? Role::kWrite : Role::kRead; }

std::string TokenHashHex(std::string_view secret) {
  TokenDigest d;
  if (!Sha256(secret, &d)) return std::string();
  return Hex(d.data(), d.size());
}

Result<TokenTable> TokenTable::Parse(std::string_view json_text) {
  nlohmann::json j = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false,
                                           /*ignore_comments=*/true);
  if (j.is_discarded()) return InvalidArgument("not valid JSON");
  if (!j.is_object()) return InvalidArgument("expected a JSON object {\"tokens\": [...]}");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() != "tokens") return InvalidArgument("unknown key \"" + it.key() + "\"");
  }
  if (!j.contains("tokens") || !j["tokens"].is_array()) {
    return InvalidArgument("\"tokens\" must be an array of {name, role, sha256}");
  }
  const auto& list = j["tokens"];
  if (list.empty()) {
    return InvalidArgument(
        "\"tokens\" is empty: every call would be refused (to turn token "
        "checks off, leave tokens_file unset)");
  }
  TokenTable table;
  std::set<std::string> names;
  std::set<TokenDigest> digests;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = "tokens[" + std::to_string(i) + "]";
    const auto& e = list[i];
    if (!e.is_object()) return InvalidArgument(where + ": expected an object {name, role, sha256}");
    for (auto it = e.begin(); it != e.end(); ++it) {
      if (it.key() != "name" && it.key() != "role" && it.key() != "sha256") {
        return InvalidArgument(where + ": unknown key \"" + it.key() + "\"");
      }
    }
    for (const char* key : {"name", "role", "sha256"}) {
      if (!e.contains(key) || !e[key].is_string()) {
        return InvalidArgument(where + "." + key + ": missing or not a string");
      }
    }
    TokenEntry entry;
    entry.name = e["name"].get<std::string>();
    if (entry.name.empty() || entry.name.size() > kMaxTokenName ||
        !std::all_of(entry.name.begin(), entry.name.end(), IsNameChar)) {
      return InvalidArgument(where + ".name: must be 1-64 characters of A-Z a-z 0-9 _ . @ : -");
    }
    if (!names.insert(entry.name).second) {
      return InvalidArgument(where + ".name: \"" + entry.name + "\" is used twice");
    }
    auto role = ParseRole(e["role"].get<std::string>());
    if (!role.ok()) return InvalidArgument(where + ".role: " + role.status().message());
    entry.role = *role;
    if (!ParseDigest(e["sha256"].get<std::string>(), &entry.sha256)) {
      return InvalidArgument(where + ".sha256: must be 64 hex digits (the SHA-256 of the secret)");
    }
    if (!digests.insert(entry.sha256).second) {
      return InvalidArgument(where + ".sha256: the same secret is listed twice");
    }
    table.entries_.push_back(std::move(entry));
  }
  return table;
}

Result<TokenTable> TokenTable::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument("tokens file " + path + ": cannot be opened");
  std::ostringstream ss;
  ss << in.rdbuf();
  auto r = Parse(ss.str());
  if (!r.ok()) return InvalidArgument("tokens file " + path + ": " + r.status().message());
  return r;
}

const TokenEntry* TokenTable::Find(std::string_view secret) const {
  TokenDigest d;
  if (!Sha256(secret, &d)) return nullptr;
  const TokenEntry* found = nullptr;
  for (const TokenEntry& e : entries_) {
    // No early exit: the time taken does not depend on which entry (if any) matches.
    const bool equal = CRYPTO_memcmp(e.sha256.data(), d.data(), d.size()) == 0;
    if (equal) found = &e;
  }
  return found;
}

AuthDecision Authorizer::Check(std::optional<std::string_view> authorization,
                               std::string_view method, Role needed) const {
  AuthDecision out;
  if (!tokens_) return out;
  constexpr std::string_view kHint = " (send metadata \"authorization: Bearer <token>\")";
  if (!authorization || authorization->empty()) {
    out.status = grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                              "missing bearer token" + std::string(kHint));
    return out;
  }
  std::string_view v = *authorization;
  constexpr std::string_view kScheme = "bearer ";
  const bool bearer = v.size() > kScheme.size() &&
                      std::equal(kScheme.begin(), kScheme.end(), v.begin(), [](char a, char b) {
                        return a == std::tolower(static_cast<unsigned char>(b));
                      });
  if (!bearer) {
    out.status = grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                              "authorization is not a bearer token" + std::string(kHint));
    return out;
  }
  std::string_view secret = v.substr(kScheme.size());
  while (!secret.empty() && secret.front() == ' ') secret.remove_prefix(1);
  while (!secret.empty() && secret.back() == ' ') secret.remove_suffix(1);
  const TokenEntry* entry = secret.size() <= kMaxSecretBytes ? tokens_->Find(secret) : nullptr;
  if (entry == nullptr) {
    out.status = grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                              "unknown bearer token (not in the server's tokens file)");
    return out;
  }
  out.token_name = entry->name;
  if (entry->role < needed) {
    out.status =
        grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                     std::string(method) + " needs role " + RoleName(needed) + "; token \"" +
                         entry->name + "\" has role " + RoleName(entry->role));
  }
  return out;
}

Result<std::string> NewTokenSecret() {
  unsigned char bytes[32];
  if (RAND_bytes(bytes, sizeof bytes) != 1) {
    return Internal("OpenSSL RAND_bytes failed: no secure random bytes available");
  }
  std::string out = "mdb_" + Hex(bytes, sizeof bytes);
  OPENSSL_cleanse(bytes, sizeof bytes);
  return out;
}

}  // namespace motiondb::server
