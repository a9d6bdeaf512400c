// Raw copies of trivially copyable values into and out of a byte string, for files that only
// the same build on the same machine reads back (the candidate index and its embedding beside
// the database): no byte-order conversion. Portable blobs use storage/byte_io.h instead.
#pragma once

#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

namespace motiondb::raw {

template <typename T>
void Put(std::string& out, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// Reads one T from the front of `in` and advances it; false (and `v` untouched) when too short.
template <typename T>
bool Get(std::string_view& in, T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  if (in.size() < sizeof(T)) return false;
  std::memcpy(&v, in.data(), sizeof(T));
  in.remove_prefix(sizeof(T));
  return true;
}

}  // namespace motiondb::raw
