#include "server/clip_bytes.h"

namespace motiondb::server {

void ClipBytes::Add(std::string& chunk) {
  if (chunk.empty()) return;
  size_ += chunk.size();
  chunks_.emplace_back().swap(chunk);
}

std::string ClipBytes::Take() {
  std::string out;
  if (chunks_.size() == 1) {
    out.swap(chunks_.front());
  } else if (!chunks_.empty()) {
    out.reserve(size_);
    for (std::string& chunk : chunks_) {
      out.append(chunk);
      std::string().swap(chunk);
    }
  }
  Clear();
  return out;
}

void ClipBytes::Clear() {
  std::vector<std::string>().swap(chunks_);
  size_ = 0;
}

}  // namespace motiondb::server
