// Little-endian byte buffers for the storage codecs (motion, hierarchy, signature blobs).
//
// ByteWriter appends fixed-width little-endian integers and IEEE-754 doubles (bit-exact, so
// values round-trip exactly, NaN payloads and -0 included) and length-prefixed strings.
// ByteReader reads them back with bounds checks: reading past the end or a length that does not
// fit marks the reader failed and returns zeros; callers check ok() once at the end (or before
// trusting a count) and turn failure into a kInternal "corrupt blob" Status.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace motiondb {

class ByteWriter {
 public:
  void U8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void U32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void I32(std::int32_t v) { U32(static_cast<std::uint32_t>(v)); }
  void U64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void F64(double v) { U64(std::bit_cast<std::uint64_t>(v)); }
  // Many doubles at once; a plain copy on little-endian hosts.
  void F64s(std::span<const double> v) {
    if constexpr (std::endian::native == std::endian::little) {
      const std::size_t at = out_.size();
      out_.resize(at + v.size() * sizeof(double));
      if (!v.empty()) std::memcpy(out_.data() + at, v.data(), v.size() * sizeof(double));
    } else {
      for (double d : v) F64(d);
    }
  }
  void Str(std::string_view s) {
    U32(static_cast<std::uint32_t>(s.size()));
    out_.append(s);
  }
  void Reserve(std::size_t n) { out_.reserve(n); }

  std::string& bytes() { return out_; }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view in) : in_(in) {}

  bool ok() const { return ok_; }
  bool AtEnd() const { return pos_ == in_.size(); }
  std::size_t remaining() const { return in_.size() - pos_; }

  std::uint8_t U8() {
    if (!Need(1)) return 0;
    return static_cast<std::uint8_t>(in_[pos_++]);
  }
  std::uint32_t U32() {
    if (!Need(4)) return 0;
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
      v |= std::uint32_t{static_cast<std::uint8_t>(in_[pos_ + i])} << (8 * i);
    pos_ += 4;
    return v;
  }
  std::int32_t I32() { return static_cast<std::int32_t>(U32()); }
  std::uint64_t U64() {
    if (!Need(8)) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
      v |= std::uint64_t{static_cast<std::uint8_t>(in_[pos_ + i])} << (8 * i);
    pos_ += 8;
    return v;
  }
  double F64() { return std::bit_cast<double>(U64()); }
  // Reads n doubles into out (resized). Fails without allocating when the input is too short.
  void F64s(std::size_t n, std::vector<double>& out) {
    if (n > remaining() / sizeof(double)) {
      ok_ = false;
      out.clear();
      return;
    }
    out.resize(n);
    if constexpr (std::endian::native == std::endian::little) {
      if (n) std::memcpy(out.data(), in_.data() + pos_, n * sizeof(double));
      pos_ += n * sizeof(double);
    } else {
      for (std::size_t i = 0; i < n; ++i) out[i] = F64();
    }
  }
  std::string Str() {
    const std::uint32_t n = U32();
    if (!Need(n)) return {};
    std::string s(in_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  // A count of items each at least min_item_bytes long: fails (returns 0) when the rest of the
  // input could not hold that many, so a corrupt count never drives a huge allocation.
  std::uint32_t Count(std::size_t min_item_bytes) {
    const std::uint32_t n = U32();
    if (min_item_bytes > 0 && n > remaining() / min_item_bytes) {
      ok_ = false;
      return 0;
    }
    return n;
  }

 private:
  bool Need(std::size_t n) {
    if (!ok_ || n > in_.size() - pos_) {
      ok_ = false;
      return false;
    }
    return true;
  }

  std::string_view in_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace motiondb
