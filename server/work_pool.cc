#include "server/work_pool.h"

#include <atomic>

namespace motiondb::server {

struct WorkPool::Job {
  const std::function<void(std::size_t)>* fn;
  std::size_t n;
  std::atomic<std::size_t> next{0};  // next index to claim
  std::mutex mu;
  std::condition_variable cv;
  std::size_t finished = 0;  // GUARDED_BY(mu)
  int active = 0;            // GUARDED_BY(WorkPool::mu_): workers inside Drain(job)
};

WorkPool::WorkPool(int threads) {
  for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

WorkPool::~WorkPool() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

std::size_t WorkPool::Drain(Job& job) {
  std::size_t ran = 0;
  for (;;) {
    const std::size_t i = job.next.fetch_add(1);
    if (i >= job.n) break;
    (*job.fn)(i);
    ++ran;
  }
  if (ran > 0) {
    std::lock_guard lock(job.mu);
    job.finished += ran;
    if (job.finished == job.n) job.cv.notify_all();
  }
  return ran;
}

void WorkPool::WorkerLoop() {
  std::unique_lock lock(mu_);
  for (;;) {
    cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
    if (stopping_) return;
    Job* job = jobs_.front();
    ++job->active;
    lock.unlock();
    Drain(*job);
    lock.lock();
    --job->active;
    // Every index is claimed: later workers need not look at it.
    if (!jobs_.empty() && jobs_.front() == job && job->next.load() >= job->n) jobs_.pop_front();
    if (job->active == 0) cv_.notify_all();  // RunAll may be waiting to retire the job
  }
}

void WorkPool::RunAll(std::size_t n, const std::function<void(std::size_t)>& fn) {
  if (n == 0) return;
  Job job;
  job.fn = &fn;
  job.n = n;
  if (!workers_.empty() && n > 1) {
    std::lock_guard lock(mu_);
    jobs_.push_back(&job);
  }
  cv_.notify_all();
  Drain(job);
  {
    std::unique_lock lock(job.mu);
    job.cv.wait(lock, [&] { return job.finished == job.n; });
  }
  // The job lives on this stack: no worker may still hold it when RunAll returns.
  std::unique_lock lock(mu_);
  for (auto it = jobs_.begin(); it != jobs_.end(); ++it) {
    if (*it == &job) {
      jobs_.erase(it);
      break;
    }
  }
  cv_.wait(lock, [&] { return job.active == 0; });
}

}  // namespace motiondb::server
