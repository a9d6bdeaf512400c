#include "engine/bvh_lexer.h"

#include <fast_float/fast_float.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <system_error>

namespace motiondb {
namespace bvh_detail {

const char* ParseGeneralNumber(const char* begin, const char* end, double* out) {
  const char* q = begin;
  bool plus = false;
  if (q < end && *q == '+') {  // std::from_chars does not take a leading '+'
    ++q;
    plus = true;
  }
  // The first byte after the sign must be a digit or '.': this is what rules out nan, inf and
  // "+-1" before from_chars sees them.
  const char* first = q;
  if (!plus && first < end && *first == '-') ++first;
  if (first >= end || !(IsDigit(*first) || *first == '.')) return nullptr;
  double value = 0;
  // fast_float: the same grammar as std::from_chars, several times faster than libstdc++ 12's.
  const auto [ptr, ec] = fast_float::from_chars(q, end, value, fast_float::chars_format::general);
  if (ec != std::errc() || !std::isfinite(value)) return nullptr;  // 1e999 overflows to inf
  if (ptr < end && !IsWhitespace(*ptr)) return nullptr;
  *out = value;
  return ptr;
}

}  // namespace bvh_detail

bool ParseBvhNumber(std::string_view token, double* out) {
  if (token.empty()) return false;
  const char* next = bvh_detail::ParseNumber(token.data(), token.data() + token.size(), out);
  return next == token.data() + token.size();
}

std::string DescribeToken(std::string_view token) {
  if (token.empty()) return "end of input";
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  const std::size_t n = token.size() < kMax ? token.size() : kMax;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c < 0x20 || c >= 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += "'";
  if (token.size() > kMax) out += "... (" + std::to_string(token.size()) + " bytes)";
  return out;
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

}  // namespace motiondb
