// Closes client streams that stop sending: an upload (UploadClip, UploadClips, Analyze) whose
// client sends nothing for idle_timeout is cancelled by the server (ServerContext::TryCancel),
// so its handler returns and the bytes it buffered are freed. Without it, a client that opens
// streams, sends a header and a few MB each and then waits holds that memory for as long as it
// likes (200 such streams x 4 MB held 1 GB).
//
// After it cancels a stream, and when the last watched stream of a busy period ends, the
// watchdog hands free heap back to the kernel (malloc_trim): glibc keeps freed blocks of large
// uploads in its arenas otherwise (server/main.cc raises the trim threshold for speed).
//
// Thread-safe. A Watch is RAII: it registers a call's context and unregisters it (under the
// watchdog's lock, so the watchdog never touches a context that is gone); Touch() after every
// message read. idle_timeout 0 turns the watchdog off (Watch still works, nothing expires).
#pragma once

#include <grpcpp/server_context.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <list>
#include <mutex>
#include <thread>

namespace motiondb::server {

class StreamWatchdog {
 public:
  explicit StreamWatchdog(std::chrono::milliseconds idle_timeout);
  ~StreamWatchdog();
  StreamWatchdog(const StreamWatchdog&) = delete;
  StreamWatchdog& operator=(const StreamWatchdog&) = delete;

 private:
  struct Entry {
    grpc::ServerContext* ctx = nullptr;
    std::chrono::steady_clock::time_point last;
    bool expired = false;
  };

 public:
  class Watch {
   public:
    Watch(StreamWatchdog& dog, grpc::ServerContext* ctx);
    ~Watch();
    Watch(const Watch&) = delete;
    Watch& operator=(const Watch&) = delete;
    // A message arrived: the idle clock starts again.
    void Touch();
    // True once the watchdog cancelled this call for being idle.
    bool expired() const;

   private:
    StreamWatchdog& dog_;
    std::list<Entry>::iterator it_;
  };

  std::chrono::milliseconds idle_timeout() const { return idle_timeout_; }
  // Streams cancelled for being idle since the start (for tests and the log).
  std::uint64_t expired_count() const;

 private:
  void Run();

  const std::chrono::milliseconds idle_timeout_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  std::list<Entry> entries_;   // guarded by mu_
  bool stop_ = false;          // guarded by mu_
  bool trim_ = false;          // guarded by mu_: free heap to hand back
  std::uint64_t expired_ = 0;  // guarded by mu_
  std::thread thread_;         // last: started after everything above
};

}  // namespace motiondb::server
