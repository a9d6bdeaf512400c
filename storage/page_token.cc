#include "storage/page_token.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include "storage/byte_io.h"
#include "storage/content_id.h"

namespace motiondb {

namespace {
constexpr std::uint8_t kTokenVersion = 1;
constexpr std::size_t kMacBytes = 16;  // truncated HMAC-SHA256

std::string FilterFingerprint(const ClipFilter& filter) {
  ByteWriter w;
  w.Str(filter.name_prefix);
  w.U32(static_cast<std::uint32_t>(filter.tags.size()));
  for (const auto& [k, v] : filter.tags) {
    w.Str(k);
    w.Str(v);
  }
  return ContentId(w.bytes()).substr(0, 16);
}

std::string Hex(std::string_view bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (unsigned char c : bytes) {
    out.push_back(kHex[c >> 4]);
    out.push_back(kHex[c & 0xf]);
  }
  return out;
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool Unhex(std::string_view hex, std::string& out) {
  if (hex.size() % 2) return false;
  out.clear();
  out.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int hi = HexDigit(hex[i]), lo = HexDigit(hex[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out.push_back(static_cast<char>(hi * 16 + lo));
  }
  return true;
}

Status NotIssued() {
  return InvalidArgument("page token was not issued by this server for this query");
}
}  // namespace

std::string PageTokenCodec::Mac(std::string_view payload) const {
  unsigned char mac[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  HMAC(EVP_sha256(), secret_.data(), static_cast<int>(secret_.size()),
       reinterpret_cast<const unsigned char*>(payload.data()), payload.size(), mac, &length);
  return std::string(reinterpret_cast<const char*>(mac), std::min<std::size_t>(length, kMacBytes));
}

std::string PageTokenCodec::Issue(const PagePosition& after, const ClipFilter& filter) const {
  ByteWriter w;
  w.U8(kTokenVersion);
  w.Str(after.name);
  w.Str(after.id);
  w.Str(FilterFingerprint(filter));
  std::string payload = w.Take();
  payload += Mac(payload);
  return Hex(payload);
}

Result<PagePosition> PageTokenCodec::Parse(std::string_view token, const ClipFilter& filter) const {
  std::string raw;
  if (!Unhex(token, raw) || raw.size() <= kMacBytes) return NotIssued();
  const std::string_view payload(raw.data(), raw.size() - kMacBytes);
  const std::string expected = Mac(payload);
  if (expected.size() != kMacBytes ||
      CRYPTO_memcmp(expected.data(), raw.data() + payload.size(), kMacBytes) != 0) {
    return NotIssued();
  }
  ByteReader r(payload);
  if (r.U8() != kTokenVersion) return NotIssued();
  PagePosition pos;
  pos.name = r.Str();
  pos.id = r.Str();
  const std::string fingerprint = r.Str();
  if (!r.ok() || !r.AtEnd()) return NotIssued();
  if (fingerprint != FilterFingerprint(filter)) {
    return InvalidArgument("page token was issued for a different filter");
  }
  return pos;
}

}  // namespace motiondb
