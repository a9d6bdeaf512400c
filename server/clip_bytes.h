// The bytes of one uploaded clip, gathered from its stream's chunks. Without a declared size a
// chunk is kept as gRPC delivered it (its buffer moved out of the message, no copy) and the
// whole is joined once, into a buffer of exactly its size, when the stream ends: appending to
// one growing string copied a large clip's bytes again at every doubling, each time into fresh
// pages. With the size the client declared (UploadHeader.size_bytes), chunks are copied into
// one buffer of that size as they arrive, while the client sends the next, and nothing is left
// to join at the end. An upload too large to hold (ServiceLimits::spool_min_bytes) goes to a
// spool file instead, chunk by chunk (storage/source_spool.h).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "engine/status.h"
#include "storage/source_spool.h"

namespace motiondb::server {

class ClipBytes {
 public:
  // The total the chunks will hold (> 0), before the first Add. A first chunk of exactly that
  // size is kept without a copy, as without a declared size.
  void Declare(std::size_t size) { declared_ = size; }
  std::size_t declared() const { return declared_; }
  // Keeps `chunk`'s bytes (its buffer, or a copy into the declared buffer, or a write to the
  // spool); `chunk` is left empty. The caller keeps the total within a declared size
  // (AdmitChunk). Fails only on the spool's write (a full disk is kResourceExhausted).
  Status Add(std::string& chunk);
  // From now on the bytes go to `spool`, those added so far first (their memory freed).
  Status SpoolInto(std::unique_ptr<SourceSpool> spool);
  bool spooled() const { return spool_ != nullptr; }
  // The spool, finished (SourceSpool::Finish: mapped, and synced if it is to be kept), and
  // empties this.
  Result<std::unique_ptr<SourceSpool>> TakeSpool();
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // Everything added, in order, and empties this. One chunk is returned as it is; more are
  // copied into one buffer, each freed once copied and the free heap handed back to the kernel
  // every kTrimEveryBytes, so the peak is the clip plus that much.
  std::string Take();
  static constexpr std::size_t kTrimEveryBytes = std::size_t{32} << 20;
  // Drops everything added (the declared size too).
  void Clear();

 private:
  std::vector<std::string> chunks_;  // without a declared buffer
  std::string declared_buffer_;      // with one: every byte added so far
  std::size_t declared_ = 0;
  std::size_t size_ = 0;
  std::unique_ptr<SourceSpool> spool_;
};

}  // namespace motiondb::server
