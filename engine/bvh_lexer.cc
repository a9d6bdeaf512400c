#include "engine/bvh_lexer.h"

#include <fast_float/fast_float.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <system_error>

namespace motiondb {

namespace {

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// 10^0 .. 10^22: every one exact in a double.
constexpr double kPowersOfTen[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// The common case of a BVH value: an optional '-', at most 15 digits with an optional '.' that
// has digits after it, and an optional exponent of at most 3 digits ("-12.345678", "0", ".5",
// "5.1072e-06"), followed by whitespace or the end. Returns one past it, or nullptr for anything
// else (the general path then decides). The digits make an integer m < 2^53 and the rest a power
// of ten p; for |p| <= 22, 10^|p| is exact too, so m / 10^-p or m * 10^p is one correctly rounded
// operation on two exact doubles (Clinger's fast path, which fast_float takes for these too): the
// bits are those of the general parser, without its cost on every value of a clip.
const char* ParseSimpleDecimal(const char* p, const char* end, double* out) {
  const bool negative = p < end && *p == '-';
  if (negative) ++p;
  std::uint64_t m = 0;
  int digits = 0;
  for (; p < end && IsDigit(*p); ++p, ++digits) m = m * 10 + static_cast<unsigned>(*p - '0');
  int decimals = 0;
  if (p < end && *p == '.') {
    ++p;
    for (; p < end && IsDigit(*p); ++p, ++decimals) m = m * 10 + static_cast<unsigned>(*p - '0');
    if (decimals == 0) return nullptr;  // "5." or "."
  }
  if (digits + decimals == 0 || digits + decimals > 15) return nullptr;
  int power = -decimals;
  if (p < end && !bvh_detail::IsWhitespace(*p)) {  // an exponent, or garbage after the number
    if (*p != 'e' && *p != 'E') return nullptr;
    ++p;
    const bool negative_exponent = p < end && *p == '-';
    if (p < end && (*p == '-' || *p == '+')) ++p;
    int exponent = 0, exponent_digits = 0;
    for (; p < end && IsDigit(*p) && exponent_digits < 4; ++p, ++exponent_digits) {
      exponent = exponent * 10 + (*p - '0');
    }
    if (exponent_digits == 0 || exponent_digits > 3) return nullptr;
    if (p < end && !bvh_detail::IsWhitespace(*p)) return nullptr;
    power += negative_exponent ? -exponent : exponent;
    if (power < -22 || power > 22) return nullptr;
  }
  double value = static_cast<double>(m);
  if (power < 0) {
    value /= kPowersOfTen[-power];
  } else if (power > 0) {
    value *= kPowersOfTen[power];
  }
  *out = negative ? -value : value;
  return p;
}

// Parses [begin, end) from a number's first byte; returns one past the number or nullptr.
const char* ParseNumber(const char* begin, const char* end, double* out) {
  if (const char* next = ParseSimpleDecimal(begin, end, out)) return next;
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
  if (ptr < end && !bvh_detail::IsWhitespace(*ptr)) return nullptr;
  *out = value;
  return ptr;
}

}  // namespace

bool BvhLexer::ParseNumberAt(double* out) {
  const char* next = ParseNumber(p_, end_, out);
  if (next == nullptr) return false;
  p_ = next;
  return true;
}

bool ParseBvhNumber(std::string_view token, double* out) {
  if (token.empty()) return false;
  const char* next = ParseNumber(token.data(), token.data() + token.size(), out);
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
