// A fixed pool of worker threads for CPU-bound steps of a request (parse + analyze of the
// clips of a batch upload). Owned by the service; no global state.
//
// RunAll(n, fn) calls fn(0) .. fn(n-1), each exactly once, spread over the pool's threads AND
// the calling thread, and returns when every call has returned. Because the caller works too,
// RunAll never waits for a free worker to make progress, so concurrent RunAll calls (several
// uploads at once) and a pool of 0 threads are both fine; the pool bounds how many threads run
// such work beside the gRPC threads. fn must not throw (an escaped exception terminates).
// Thread-safe. The destructor joins the workers; no RunAll may be running then.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace motiondb::server {

class WorkPool {
 public:
  // threads: worker threads (0 = none: RunAll runs everything on the caller).
  explicit WorkPool(int threads);
  ~WorkPool();
  WorkPool(const WorkPool&) = delete;
  WorkPool& operator=(const WorkPool&) = delete;

  void RunAll(std::size_t n, const std::function<void(std::size_t)>& fn);

  int threads() const { return static_cast<int>(workers_.size()); }

 private:
  struct Job;  // one RunAll call: its function, next index, and count of finished calls
  void WorkerLoop();
  // Runs indexes of job until none is left to claim; returns how many it ran.
  static std::size_t Drain(Job& job);

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job*> jobs_;  // GUARDED_BY(mu_): jobs with indexes left to claim
  bool stopping_ = false;  // GUARDED_BY(mu_)
  std::vector<std::thread> workers_;
};

}  // namespace motiondb::server
