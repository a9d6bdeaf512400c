// UploadMemory: the daemon-wide budget of the uploads in progress (server/upload_memory.h).
#include "server/upload_memory.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace motiondb::server {
namespace {

TEST(UploadMemoryTest, ChargesUpToTheLimitAndGivesBackOnRelease) {
  UploadMemory memory(1000);
  {
    UploadMemory::Hold a(memory), b(memory);
    EXPECT_TRUE(a.Add(600).ok());
    EXPECT_TRUE(b.Add(400).ok());
    EXPECT_EQ(memory.held(), 1000);
    const Status past = b.Add(1);
    EXPECT_EQ(past.code(), StatusCode::kResourceExhausted);
    EXPECT_NE(past.message().find("past max_upload_memory_bytes"), std::string::npos)
        << past.message();
    EXPECT_EQ(b.held(), 400);  // a refused charge adds nothing
    EXPECT_EQ(memory.refused_count(), 1u);
    a.Release();
    EXPECT_EQ(memory.held(), 400);
    EXPECT_TRUE(b.AddValues(25).ok());  // 25 x 24 = 600
    EXPECT_EQ(b.held(), 1000);
  }
  EXPECT_EQ(memory.held(), 0);  // the holds gave everything back when they ended
}

// A spooled upload's rows and tracks are in files: its motion is charged a fixed share,
// whatever its size.
TEST(UploadMemoryTest, ASpooledUploadsMotionIsChargedAFixedShare) {
  UploadMemory memory(0);
  UploadMemory::Hold held(memory), spooled(memory), small(memory);
  ASSERT_TRUE(held.AddValues(60'000'000).ok());
  EXPECT_EQ(held.held(), 24ll * 60'000'000);
  ASSERT_TRUE(spooled.AddValues(60'000'000, /*spooled=*/true).ok());
  EXPECT_EQ(spooled.held(), UploadMemory::kSpooledUploadBytes);
  ASSERT_TRUE(small.AddValues(1000, /*spooled=*/true).ok());
  EXPECT_EQ(small.held(), 24'000) << "never more than the motion itself";
  EXPECT_EQ(memory.held(), held.held() + spooled.held() + small.held());
}

// A declared size is checked against the room left, but nothing is held until bytes arrive.
TEST(UploadMemoryTest, WouldFitAnswersAsAddWithoutCharging) {
  UploadMemory memory(1000);
  UploadMemory::Hold a(memory), said(memory);
  ASSERT_TRUE(a.Add(700).ok());
  EXPECT_TRUE(said.WouldFit(300).ok());
  EXPECT_EQ(memory.held(), 700);
  EXPECT_EQ(said.held(), 0);
  const Status past = said.WouldFit(301);
  EXPECT_EQ(past.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(past.message(), said.Add(301).message());
  EXPECT_EQ(memory.held(), 700);
  UploadMemory unlimited(0);
  EXPECT_TRUE(UploadMemory::Hold(unlimited).WouldFit(std::int64_t{1} << 40).ok());
}

TEST(UploadMemoryTest, NoLimitCountsButNeverRefuses) {
  UploadMemory memory(0);
  UploadMemory::Hold h(memory);
  EXPECT_TRUE(h.Add(std::int64_t{1} << 40).ok());
  EXPECT_EQ(memory.held(), std::int64_t{1} << 40);
}

// Concurrent holds never take the total past the limit, and every byte taken is given back.
TEST(UploadMemoryTest, ConcurrentChargesStayWithinTheLimit) {
  constexpr int kThreads = 8, kCharges = 20'000;
  UploadMemory memory(kThreads * kCharges / 2);
  std::vector<std::int64_t> taken(kThreads);
  std::vector<std::int64_t> highest(kThreads);
  {
    std::vector<std::thread> threads;
    std::vector<std::unique_ptr<UploadMemory::Hold>> holds;
    for (int t = 0; t < kThreads; ++t)
      holds.push_back(std::make_unique<UploadMemory::Hold>(memory));
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        for (int k = 0; k < kCharges; ++k) {
          if (holds[t]->Add(1).ok()) ++taken[t];
          highest[t] = std::max(highest[t], memory.held());
        }
      });
    }
    for (auto& th : threads) th.join();
    std::int64_t sum = 0;
    for (std::int64_t n : taken) sum += n;
    EXPECT_EQ(sum, memory.limit());  // exactly up to the limit, not past it
    EXPECT_EQ(memory.held(), memory.limit());
    EXPECT_EQ(memory.refused_count(), static_cast<std::uint64_t>(kThreads * kCharges - sum));
  }
  for (std::int64_t h : highest) EXPECT_LE(h, memory.limit());
  EXPECT_EQ(memory.held(), 0);
}

}  // namespace
}  // namespace motiondb::server
