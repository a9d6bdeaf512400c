#include "server/upload_memory.h"

#include <algorithm>
#include <string>

namespace motiondb::server {
namespace {

std::string Mib(std::int64_t bytes) { return std::to_string((bytes + (1 << 19)) >> 20) + " MiB"; }

Status Refusal(std::int64_t total, std::int64_t bytes, std::int64_t limit) {
  return ResourceExhausted(
      "the daemon's uploads in progress hold " + Mib(total) + " and this one needs " + Mib(bytes) +
      " more, past max_upload_memory_bytes (" + Mib(limit) + "): retry when others have finished");
}

}  // namespace

Status UploadMemory::Hold::Add(std::int64_t bytes) {
  if (bytes <= 0) return Status::Ok();
  std::int64_t total = memory_.held_.load(std::memory_order_relaxed);
  do {
    if (memory_.limit_ > 0 && total + bytes > memory_.limit_) {
      memory_.refused_.fetch_add(1, std::memory_order_relaxed);
      return Refusal(total, bytes, memory_.limit_);
    }
  } while (!memory_.held_.compare_exchange_weak(total, total + bytes, std::memory_order_relaxed));
  held_.fetch_add(bytes, std::memory_order_relaxed);
  return Status::Ok();
}

Status UploadMemory::Hold::WouldFit(std::int64_t bytes) const {
  const std::int64_t total = memory_.held_.load(std::memory_order_relaxed);
  if (bytes <= 0 || memory_.limit_ == 0 || total + bytes <= memory_.limit_) return Status::Ok();
  memory_.refused_.fetch_add(1, std::memory_order_relaxed);
  return Refusal(total, bytes, memory_.limit_);
}

Status UploadMemory::Hold::AddValues(long long values, bool spooled) {
  const std::int64_t bytes = kBytesPerValue * values;
  return Add(spooled ? std::min(bytes, kSpooledUploadBytes) : bytes);
}

void UploadMemory::Hold::Release() {
  const std::int64_t mine = held_.exchange(0, std::memory_order_relaxed);
  if (mine != 0) memory_.held_.fetch_sub(mine, std::memory_order_relaxed);
}

}  // namespace motiondb::server
