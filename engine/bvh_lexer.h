// A single-pass cursor over BVH text that tracks 1-based line and column.
//
// Whitespace is space, tab, vertical tab, form feed, CR and LF; CR, LF and CRLF each end exactly
// one line. A token is a maximal run of non-whitespace bytes. Columns count bytes from the start
// of the line (a tab is one column). The lexer never allocates: tokens are views into the input,
// which must outlive the lexer.
//
// The hot path (data rows of the MOTION section) uses SkipBlanks / SkipWhitespace / ParseNumberAt
// directly on the cursor so that a row is parsed in one tight loop.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "engine/status.h"

namespace motiondb {

struct BvhToken {
  std::string_view text;  // empty at end of input
  SourceLocation where;   // of the first byte (or of the end of input)
  bool at_end() const { return text.empty(); }
};

namespace bvh_detail {

// true for the whitespace bytes above.
inline constexpr std::array<bool, 256> kWhitespace = [] {
  std::array<bool, 256> t{};
  for (unsigned char c : {' ', '\t', '\n', '\r', '\v', '\f'}) t[c] = true;
  return t;
}();
inline bool IsWhitespace(char c) { return kWhitespace[static_cast<unsigned char>(c)]; }
inline bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// 10^0 .. 10^22: every one exact in a double.
inline constexpr double kPowersOfTen[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                          1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                          1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// The common case of a BVH value: an optional '-', at most 15 digits with an optional '.' that
// has digits after it, and an optional exponent of at most 3 digits ("-12.345678", "0", ".5",
// "5.1072e-06"), followed by whitespace or the end. Returns one past it, or nullptr for anything
// else (the general path then decides). The digits make an integer m < 2^53 and the rest a power
// of ten p; for |p| <= 22, 10^|p| is exact too, so m / 10^-p or m * 10^p is one correctly rounded
// operation on two exact doubles (Clinger's fast path, which fast_float takes for these too): the
// bits are those of the general parser, without its cost on every value of a clip.
inline const char* ParseShortDecimal(const char* p, const char* end, double* out) {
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
  if (p < end && !IsWhitespace(*p)) {  // an exponent, or garbage after the number
    if (*p != 'e' && *p != 'E') return nullptr;
    ++p;
    const bool negative_exponent = p < end && *p == '-';
    if (p < end && (*p == '-' || *p == '+')) ++p;
    int exponent = 0, exponent_digits = 0;
    for (; p < end && IsDigit(*p) && exponent_digits < 4; ++p, ++exponent_digits) {
      exponent = exponent * 10 + (*p - '0');
    }
    if (exponent_digits == 0 || exponent_digits > 3) return nullptr;
    if (p < end && !IsWhitespace(*p)) return nullptr;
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

// Any number ParseNumberAt takes (the grammar of std::from_chars, with a leading '+'), by
// fast_float; returns one past it or nullptr.
const char* ParseGeneralNumber(const char* begin, const char* end, double* out);

// Parses [begin, end) from a number's first byte; returns one past the number or nullptr.
inline const char* ParseNumber(const char* begin, const char* end, double* out) {
  const char* next = ParseShortDecimal(begin, end, out);
  return next != nullptr ? next : ParseGeneralNumber(begin, end, out);
}

}  // namespace bvh_detail

class BvhLexer {
 public:
  explicit BvhLexer(std::string_view text)
      : begin_(text.data()), p_(text.data()), end_(text.data() + text.size()), line_start_(p_) {}

  // Skips whitespace and returns the next token (empty at end of input).
  BvhToken Next() {
    SkipWhitespace();
    const SourceLocation where = Here();
    const char* start = p_;
    while (p_ < end_ && !bvh_detail::IsWhitespace(*p_)) ++p_;
    return BvhToken{std::string_view(start, static_cast<std::size_t>(p_ - start)), where};
  }

  // Skips every whitespace byte; returns true when at least one line break was passed.
  bool SkipWhitespace() {
    bool newline = false;
    while (p_ < end_) {
      const char c = *p_;
      if (c == '\n') {
        ++p_;
        NewLine();
        newline = true;
      } else if (c == '\r') {
        ++p_;
        if (p_ < end_ && *p_ == '\n') ++p_;
        NewLine();
        newline = true;
      } else if (c == ' ' || c == '\t' || c == '\v' || c == '\f') {
        ++p_;
      } else {
        break;
      }
    }
    return newline;
  }

  // Skips whitespace that does not end a line.
  void SkipBlanks() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\v' || *p_ == '\f')) ++p_;
  }

  bool AtEnd() const { return p_ >= end_; }
  bool AtLineEnd() const { return p_ >= end_ || *p_ == '\n' || *p_ == '\r'; }
  const char* cursor() const { return p_; }
  const char* end() const { return end_; }
  std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

  // Location of the cursor.
  SourceLocation Here() const {
    return SourceLocation{line_, static_cast<int>(p_ - line_start_) + 1};
  }

  // Parses one number starting at the cursor (which must be at a non-whitespace byte) and, on
  // success, advances past it and returns true. The number must end at whitespace or end of
  // input. Accepts an optional sign ('+' or '-'), decimals with or without leading digits
  // (".5"), exponents; rejects nan, inf, hex and anything out of double range. On failure the
  // cursor does not move.
  bool ParseNumberAt(double* out) {
    const char* next = bvh_detail::ParseNumber(p_, end_, out);
    if (next == nullptr) return false;
    p_ = next;
    return true;
  }

  // The token starting at the cursor, without consuming it (for error messages).
  std::string_view PeekTokenText() const {
    const char* q = p_;
    while (q < end_ && !bvh_detail::IsWhitespace(*q)) ++q;
    return std::string_view(p_, static_cast<std::size_t>(q - p_));
  }

 private:
  void NewLine() {
    ++line_;
    line_start_ = p_;
  }

  const char* begin_;
  const char* p_;
  const char* end_;
  const char* line_start_;
  int line_ = 1;
};

// Parses a whole token as a number, with the rules of BvhLexer::ParseNumberAt.
bool ParseBvhNumber(std::string_view token, double* out);

// A token for an error message: quoted, at most ~40 bytes, control and non-ASCII bytes escaped
// as \xNN; "end of input" for an empty token.
std::string DescribeToken(std::string_view token);

// ASCII case-insensitive equality (keywords, channel names).
bool EqualsIgnoreCase(std::string_view a, std::string_view b);

}  // namespace motiondb
