// A fixed set of connections lent out one call at a time: SQLite's readers and PostgreSQL's
// connections. The pool does not own them; their owner keeps them alive longer than the pool.
// Acquire waits while every connection is lent. Thread-safe.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <utility>
#include <vector>

namespace motiondb {

template <typename Conn>
class ConnectionPool {
 public:
  // A borrowed connection, returned to the pool on destruction.
  class Lease {
   public:
    Lease(Lease&& other) noexcept
        : pool_(std::exchange(other.pool_, nullptr)), conn_(other.conn_) {}
    Lease& operator=(Lease&&) = delete;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() {
      if (pool_ != nullptr) pool_->Release(conn_);
    }
    Conn& db() const { return *conn_; }

   private:
    friend class ConnectionPool;
    Lease(ConnectionPool* pool, Conn* conn) : pool_(pool), conn_(conn) {}
    ConnectionPool* pool_;
    Conn* conn_;
  };

  // `on_release`, when given, runs on a returned connection before another call may borrow it
  // (on the returning thread, outside the pool's lock).
  explicit ConnectionPool(std::vector<Conn*> connections,
                          std::function<void(Conn&)> on_release = {})
      : free_(std::move(connections)), on_release_(std::move(on_release)) {}
  ConnectionPool(const ConnectionPool&) = delete;
  ConnectionPool& operator=(const ConnectionPool&) = delete;

  Lease Acquire() {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [this] { return !free_.empty(); });
    Conn* conn = free_.back();
    free_.pop_back();
    return Lease(this, conn);
  }

 private:
  void Release(Conn* conn) {
    if (on_release_) on_release_(*conn);
    {
      std::lock_guard lock(mu_);
      free_.push_back(conn);
    }
    cv_.notify_one();
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Conn*> free_;  // GUARDED_BY(mu_)
  const std::function<void(Conn&)> on_release_;
};

}  // namespace motiondb
