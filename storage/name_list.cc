#include "storage/name_list.h"

#include "storage/byte_io.h"

namespace motiondb {

std::string EncodeNameList(const std::vector<std::string>& names) {
  ByteWriter w;
  w.U32(static_cast<std::uint32_t>(names.size()));
  for (const std::string& n : names) w.Str(n);
  return w.Take();
}

Result<std::vector<std::string>> DecodeNameList(std::string_view blob) {
  ByteReader r(blob);
  std::vector<std::string> names(r.Count(4));
  for (std::string& n : names) n = r.Str();
  if (!r.ok() || !r.AtEnd()) return Internal("corrupt canonical-name blob");
  return names;
}

}  // namespace motiondb
