// The memory that uploads in progress hold, bounded for the whole daemon
// (max_upload_memory_bytes). Every upload stream (UploadClip, each clip of UploadClips, Analyze)
// charges its bytes as they arrive (held in memory, or in a spool file: the budget bounds the
// disk a spool may take too) and, at its Frames: line, kBytesPerValue for every motion value it
// will parse, analyze and store (a spooled one's fixed share, kSpooledUploadBytes). A charge that
// would take the daemon's total past the limit is refused: that upload fails with
// RESOURCE_EXHAUSTED ("retry later") and gives back what it held, the others go on. However many
// streams clients open, and however large their clips, the uploads together hold about the limit at
// most (StreamWatchdog closes the idle ones; this bounds the busy ones).
//
// Thread-safe. A Hold is RAII: what one upload holds, given back when it is destroyed or
// Release()d. limit 0: no limit (charges are still counted, for the metrics).
#pragma once

#include <atomic>
#include <cstdint>

#include "engine/status.h"

namespace motiondb::server {

class UploadMemory {
 public:
  // Bytes an upload holds per motion value while it is parsed, analyzed and stored: the parsed
  // value (8 bytes) and, on PostgreSQL, libpq's copy of the source while its row is sent (a BVH
  // value takes ~7 bytes of text). Measured peaks for one clip at the caps (BENCHMARKS.md) are
  // source + 8 bytes a value on SQLite and 2 x source + 8 on PostgreSQL: 24 leaves room for
  // the analysis' per-frame tracks and the heap's slack.
  static constexpr std::int64_t kBytesPerValue = 24;
  // What a spooled upload (storage/source_spool.h: its text in a file, its rows and long
  // tracks in files) holds whatever its size, charged at its Frames: line instead of
  // kBytesPerValue a value: its blocks of rows, its pieces of text and its buffers, 40-60 MB
  // measured (BENCHMARKS.md), rounded up.
  static constexpr std::int64_t kSpooledUploadBytes = std::int64_t{64} << 20;
  // What one upload at the caps charges: the least limit that still stores every clip the
  // caps accept.
  static constexpr std::int64_t ForOneUpload(std::int64_t max_clip_bytes, std::int64_t max_values) {
    return max_clip_bytes + kBytesPerValue * max_values;
  }

  explicit UploadMemory(std::int64_t limit) : limit_(limit) {}
  UploadMemory(const UploadMemory&) = delete;
  UploadMemory& operator=(const UploadMemory&) = delete;

  std::int64_t limit() const { return limit_; }
  std::int64_t held() const { return held_.load(std::memory_order_relaxed); }
  std::uint64_t refused_count() const { return refused_.load(std::memory_order_relaxed); }

  class Hold {
   public:
    explicit Hold(UploadMemory& memory) : memory_(memory) {}
    ~Hold() { Release(); }
    Hold(const Hold&) = delete;
    Hold& operator=(const Hold&) = delete;

    // Charges `bytes` more; kResourceExhausted (nothing charged) when the daemon's uploads would
    // then hold more than the limit.
    Status Add(std::int64_t bytes);
    // Add's answer for `bytes` more now, charging nothing: an upload that says its size is
    // refused at once when it could not fit, but holds only what has arrived (a stream that
    // says 512 MiB and sends nothing must not keep others out).
    Status WouldFit(std::int64_t bytes) const;
    // Add(kBytesPerValue * values): the motion a clip of `values` values will need; for a
    // spooled one at most kSpooledUploadBytes.
    Status AddValues(long long values, bool spooled = false);
    // Gives back everything this hold charged.
    void Release();
    std::int64_t held() const { return held_.load(std::memory_order_relaxed); }

   private:
    UploadMemory& memory_;
    std::atomic<std::int64_t> held_{0};
  };

 private:
  const std::int64_t limit_;
  std::atomic<std::int64_t> held_{0};
  std::atomic<std::uint64_t> refused_{0};
};

}  // namespace motiondb::server
