// ClipBytes: an uploaded clip's chunks kept as delivered and assembled once.
#include "server/clip_bytes.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <string>

namespace motiondb::server {
namespace {

TEST(ClipBytesTest, OneChunkIsReturnedAsItsOwnBuffer) {
  ClipBytes bytes;
  std::string chunk(100'000, 'a');
  const char* buffer = chunk.data();
  ASSERT_TRUE(bytes.Add(chunk).ok());
  EXPECT_TRUE(chunk.empty());
  EXPECT_EQ(bytes.size(), 100'000u);
  std::string whole = bytes.Take();
  EXPECT_EQ(whole.data(), buffer) << "a one-chunk clip must not be copied";
  EXPECT_EQ(whole, std::string(100'000, 'a'));
  EXPECT_TRUE(bytes.empty());
}

TEST(ClipBytesTest, ChunksAreJoinedInOrderIntoOneBufferOfExactlyTheirSize) {
  ClipBytes bytes;
  std::string expected;
  for (int i = 0; i < 7; ++i) {
    std::string chunk(1000 + i, static_cast<char>('a' + i));
    expected += chunk;
    ASSERT_TRUE(bytes.Add(chunk).ok());
    std::string none;
    ASSERT_TRUE(bytes.Add(none).ok());  // an empty chunk adds nothing
  }
  EXPECT_EQ(bytes.size(), expected.size());
  const std::string whole = bytes.Take();
  EXPECT_EQ(whole, expected);
  EXPECT_LE(whole.capacity(), expected.size() + 16);  // one allocation, not a doubled one
  EXPECT_TRUE(bytes.empty());
  EXPECT_TRUE(bytes.Take().empty());
}

// Past kTrimEveryBytes the join hands free heap back as it goes; the bytes are the same.
TEST(ClipBytesTest, ALargeJoinKeepsEveryByteInOrder) {
  ClipBytes bytes;
  std::string expected;
  const std::size_t chunk_bytes = 1 << 20;
  const int chunks = static_cast<int>(2 * ClipBytes::kTrimEveryBytes / chunk_bytes) + 3;
  for (int i = 0; i < chunks; ++i) {
    std::string chunk(chunk_bytes, static_cast<char>(i * 37 % 256));
    chunk[i % chunk_bytes] = static_cast<char>(i);
    expected += chunk;
    ASSERT_TRUE(bytes.Add(chunk).ok());
  }
  const std::string whole = bytes.Take();
  EXPECT_EQ(whole.size(), expected.size());
  EXPECT_TRUE(whole == expected);
}

TEST(ClipBytesTest, WithADeclaredSizeChunksAreCopiedIntoOneBufferAsTheyArrive) {
  ClipBytes bytes;
  bytes.Declare(3000);
  EXPECT_EQ(bytes.declared(), 3000u);
  std::string expected;
  for (char c : {'x', 'y', 'z'}) {
    std::string chunk(1000, c);
    expected += chunk;
    ASSERT_TRUE(bytes.Add(chunk).ok());
    EXPECT_TRUE(chunk.empty());
  }
  EXPECT_EQ(bytes.size(), 3000u);
  const std::string whole = bytes.Take();
  EXPECT_EQ(whole, expected);
  EXPECT_LE(whole.capacity(), 3000u + 16);
  EXPECT_EQ(bytes.declared(), 0u) << "Take starts over";
}

TEST(ClipBytesTest, AFirstChunkOfTheDeclaredSizeIsKeptWithoutACopy) {
  ClipBytes bytes;
  bytes.Declare(5000);
  std::string chunk(5000, 'q');
  const char* buffer = chunk.data();
  ASSERT_TRUE(bytes.Add(chunk).ok());
  EXPECT_EQ(bytes.Take().data(), buffer);
}

TEST(ClipBytesTest, ClearDropsEverything) {
  ClipBytes bytes;
  std::string chunk = "HIERARCHY";
  ASSERT_TRUE(bytes.Add(chunk).ok());
  bytes.Clear();
  EXPECT_EQ(bytes.size(), 0u);
  EXPECT_TRUE(bytes.Take().empty());
}

// An upload too large to hold goes to a spool file: the bytes kept so far first, then every
// chunk as it comes, in order; the file goes with the spool unless something adopts it.
TEST(ClipBytesTest, ASpoolTakesTheBytesSoFarAndEveryChunkAfterInOrder) {
  std::string dir_template =
      (std::filesystem::temp_directory_path() / "motiondb-clip-bytes-XXXXXX").string();
  const std::filesystem::path dir = ::mkdtemp(dir_template.data());
  std::string expected;
  {
    ClipBytes bytes;
    for (int i = 0; i < 3; ++i) {
      std::string chunk(1000 + i, static_cast<char>('a' + i));
      expected += chunk;
      ASSERT_TRUE(bytes.Add(chunk).ok());
    }
    auto spool = SourceSpool::Create(dir.string(), /*adoptable=*/true, /*sync=*/false);
    ASSERT_TRUE(spool.ok()) << spool.status().ToString();
    ASSERT_TRUE(bytes.SpoolInto(std::move(spool).value()).ok());
    EXPECT_TRUE(bytes.spooled());
    for (int i = 3; i < 6; ++i) {
      std::string chunk(2000 + i, static_cast<char>('a' + i));
      expected += chunk;
      ASSERT_TRUE(bytes.Add(chunk).ok());
      EXPECT_TRUE(chunk.empty());
    }
    EXPECT_EQ(bytes.size(), expected.size());
    auto taken = bytes.TakeSpool();
    ASSERT_TRUE(taken.ok()) << taken.status().ToString();
    EXPECT_EQ((*taken)->bytes(), expected);
    EXPECT_TRUE(bytes.empty());
    EXPECT_FALSE(bytes.spooled());
    EXPECT_FALSE(std::filesystem::is_empty(dir));
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "a spool nobody adopted removes its file";
  {
    ClipBytes bytes;
    auto spool = SourceSpool::Create(dir.string(), /*adoptable=*/true, /*sync=*/false);
    ASSERT_TRUE(spool.ok());
    ASSERT_TRUE(bytes.SpoolInto(std::move(spool).value()).ok());
    std::string chunk = "HIERARCHY";
    ASSERT_TRUE(bytes.Add(chunk).ok());
    bytes.Clear();
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "Clear drops the spool and its file";
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace motiondb::server
