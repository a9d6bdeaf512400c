// server/work_pool.h: every index runs exactly once, on the pool's threads and the caller,
// with concurrent RunAll calls and with no worker threads at all.
#include "server/work_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <thread>
#include <vector>

namespace motiondb::server {
namespace {

TEST(WorkPool, EveryIndexRunsOnceAcrossThreads) {
  WorkPool pool(3);
  EXPECT_EQ(pool.threads(), 3);
  std::vector<std::atomic<int>> runs(500);
  std::mutex mu;
  std::set<std::thread::id> threads;
  pool.RunAll(runs.size(), [&](std::size_t i) {
    runs[i]++;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    std::lock_guard lock(mu);
    threads.insert(std::this_thread::get_id());
  });
  for (auto& r : runs) EXPECT_EQ(r.load(), 1);
  EXPECT_GE(threads.size(), 2u);  // the work was shared
  pool.RunAll(0, [&](std::size_t) { ADD_FAILURE() << "nothing to run"; });
}

TEST(WorkPool, ConcurrentCallsAndNoWorkers) {
  for (int workers : {0, 1, 2}) {
    WorkPool pool(workers);
    std::atomic<long> sum{0};
    std::vector<std::thread> callers;
    for (int c = 0; c < 4; ++c) {
      callers.emplace_back([&] {
        for (int round = 0; round < 20; ++round) {
          std::atomic<int> mine{0};
          pool.RunAll(17, [&](std::size_t i) {
            sum += static_cast<long>(i);
            mine++;
          });
          EXPECT_EQ(mine.load(), 17);  // all done when RunAll returns
        }
      });
    }
    for (auto& t : callers) t.join();
    EXPECT_EQ(sum.load(), 4L * 20 * (16 * 17 / 2)) << workers << " workers";
  }
}

}  // namespace
}  // namespace motiondb::server
