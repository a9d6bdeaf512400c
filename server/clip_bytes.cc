#include "server/clip_bytes.h"

#include <malloc.h>

namespace motiondb::server {

Status ClipBytes::Add(std::string& chunk) {
  if (chunk.empty()) return Status::Ok();
  if (spool_) {
    MOTIONDB_RETURN_IF_ERROR(spool_->Append(chunk));
    size_ += chunk.size();
    std::string().swap(chunk);
    return Status::Ok();
  }
  const bool whole = size_ == 0 && chunk.size() == declared_;
  if (declared_ > 0 && !whole) {
    if (declared_buffer_.capacity() < declared_) declared_buffer_.reserve(declared_);
    declared_buffer_.append(chunk);
    size_ += chunk.size();
    chunk.clear();
    return Status::Ok();
  }
  size_ += chunk.size();
  chunks_.emplace_back().swap(chunk);
  return Status::Ok();
}

Status ClipBytes::SpoolInto(std::unique_ptr<SourceSpool> spool) {
  // The bytes so far as they are kept, without joining them first.
  MOTIONDB_RETURN_IF_ERROR(spool->Append(declared_buffer_));
  for (const std::string& chunk : chunks_) MOTIONDB_RETURN_IF_ERROR(spool->Append(chunk));
  std::vector<std::string>().swap(chunks_);
  std::string().swap(declared_buffer_);
  spool_ = std::move(spool);
  return Status::Ok();
}

Result<std::unique_ptr<SourceSpool>> ClipBytes::TakeSpool() {
  std::unique_ptr<SourceSpool> spool = std::move(spool_);
  Clear();
  if (!spool) return Internal("the upload has no spool");
  MOTIONDB_RETURN_IF_ERROR(spool->Finish());
  return spool;
}

std::string ClipBytes::Take() {
  std::string out;
  if (!declared_buffer_.empty()) {
    out.swap(declared_buffer_);
  } else if (chunks_.size() == 1) {
    out.swap(chunks_.front());
  } else if (!chunks_.empty()) {
    out.reserve(size_);
    // The chunks come from the heap, where their freed memory stays resident (server/main.cc
    // keeps up to 128 MB of free heap for speed): without handing it back every so often, a
    // 400 MB clip peaked at twice its size here.
    std::size_t freed = 0;
    for (std::string& chunk : chunks_) {
      out.append(chunk);
      freed += chunk.size();
      std::string().swap(chunk);
      if (freed >= kTrimEveryBytes) {
        malloc_trim(0);
        freed = 0;
      }
    }
  }
  Clear();
  return out;
}

void ClipBytes::Clear() {
  spool_.reset();  // removes its file
  std::vector<std::string>().swap(chunks_);
  std::string().swap(declared_buffer_);
  declared_ = 0;
  size_ = 0;
}

}  // namespace motiondb::server
