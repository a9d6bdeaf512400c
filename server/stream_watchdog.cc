#include "server/stream_watchdog.h"

#include <malloc.h>

#include <algorithm>

namespace motiondb::server {

StreamWatchdog::StreamWatchdog(std::chrono::milliseconds idle_timeout)
    : idle_timeout_(idle_timeout) {
  if (idle_timeout_.count() > 0) thread_ = std::thread([this] { Run(); });
}

StreamWatchdog::~StreamWatchdog() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::uint64_t StreamWatchdog::expired_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return expired_;
}

StreamWatchdog::Watch::Watch(StreamWatchdog& dog, grpc::ServerContext* ctx) : dog_(dog) {
  std::lock_guard<std::mutex> lock(dog_.mu_);
  it_ = dog_.entries_.insert(dog_.entries_.end(),
                             Entry{ctx, std::chrono::steady_clock::now(), false});
}

StreamWatchdog::Watch::~Watch() {
  std::lock_guard<std::mutex> lock(dog_.mu_);
  // The watchdog's next pass (after the handler has returned and freed its buffers) trims
  // when a cancelled stream ended or the last stream of a busy period did.
  if (it_->expired) dog_.trim_ = true;
  dog_.entries_.erase(it_);
  if (dog_.entries_.empty()) dog_.trim_ = true;
}

void StreamWatchdog::Watch::Touch() {
  std::lock_guard<std::mutex> lock(dog_.mu_);
  it_->last = std::chrono::steady_clock::now();
}

bool StreamWatchdog::Watch::expired() const {
  std::lock_guard<std::mutex> lock(dog_.mu_);
  return it_->expired;
}

void StreamWatchdog::Run() {
  // Checked a few times per timeout, at most every second.
  const auto period = std::clamp<std::chrono::milliseconds>(
      idle_timeout_ / 4, std::chrono::milliseconds(10), std::chrono::milliseconds(1000));
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    wake_.wait_for(lock, period, [this] { return stop_; });
    if (stop_) break;
    const auto now = std::chrono::steady_clock::now();
    for (Entry& e : entries_) {
      if (e.expired || now - e.last < idle_timeout_) continue;
      e.expired = true;
      ++expired_;
      e.ctx->TryCancel();  // thread-safe; the handler's Read() returns false
    }
    if (trim_) {
      trim_ = false;
      lock.unlock();
      malloc_trim(0);
      lock.lock();
    }
  }
}

}  // namespace motiondb::server
