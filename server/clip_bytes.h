// The bytes of one uploaded clip, gathered from its stream's chunks. A chunk is kept as gRPC
// delivered it (its buffer moved out of the message, no copy) and the whole is assembled once,
// into a buffer of exactly its size, when the stream ends: appending to one growing string
// copied a large clip's bytes again at every doubling, each time into fresh pages.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace motiondb::server {

class ClipBytes {
 public:
  // Keeps `chunk`'s buffer (left empty).
  void Add(std::string& chunk);
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // Everything added, in order, and empties this. One chunk is returned as it is; more are
  // copied into one buffer, each freed once copied, so the peak is the clip plus one chunk.
  std::string Take();
  // Drops everything added.
  void Clear();

 private:
  std::vector<std::string> chunks_;
  std::size_t size_ = 0;
};

}  // namespace motiondb::server
