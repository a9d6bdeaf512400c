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
  bool ParseNumberAt(double* out);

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
