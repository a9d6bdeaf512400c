// storage/connection_pool.h: every connection is lent to one caller at a time, a lease gives
// its connection back on destruction (also after a move), and Acquire waits while all are out.
#include "storage/connection_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace motiondb {
namespace {

TEST(ConnectionPoolTest, LeasesAreExclusiveAndReturned) {
  int a = 1, b = 2;
  ConnectionPool<int> pool({&a, &b});
  {
    auto first = pool.Acquire();
    auto second = pool.Acquire();
    EXPECT_NE(&first.db(), &second.db());
    auto moved = std::move(first);  // the moved-from lease returns nothing
    EXPECT_TRUE(&moved.db() == &a || &moved.db() == &b);
  }
  // Both are back: two more leases do not wait.
  auto c = pool.Acquire();
  auto d = pool.Acquire();
  EXPECT_NE(&c.db(), &d.db());
}

TEST(ConnectionPoolTest, OnReleaseRunsBeforeTheConnectionIsLentAgain) {
  int a = 0;
  ConnectionPool<int> pool({&a}, [](int& conn) { conn = 7; });  // e.g. replace its session
  {
    auto lease = pool.Acquire();
    EXPECT_EQ(lease.db(), 0);
  }
  EXPECT_EQ(pool.Acquire().db(), 7);
}

TEST(ConnectionPoolTest, AcquireWaitsForAReturnedConnection) {
  int only = 7;
  ConnectionPool<int> pool({&only});
  std::atomic<bool> got{false};
  std::thread waiter;
  {
    auto held = pool.Acquire();
    waiter = std::thread([&] {
      auto lease = pool.Acquire();
      got = true;
      EXPECT_EQ(lease.db(), 7);
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_FALSE(got.load());  // still held here
  }
  waiter.join();
  EXPECT_TRUE(got.load());
}

TEST(ConnectionPoolTest, ManyThreadsNeverShareAConnection) {
  std::vector<int> conns(3, 0);
  std::vector<int*> ptrs;
  for (int& c : conns) ptrs.push_back(&c);
  ConnectionPool<int> pool(ptrs);
  std::atomic<int> overlaps{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 200; ++i) {
        auto lease = pool.Acquire();
        if (++lease.db() != 1) ++overlaps;  // 1 while this caller alone holds it
        --lease.db();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(overlaps.load(), 0);
}

}  // namespace
}  // namespace motiondb
