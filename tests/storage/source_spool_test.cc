// A spool's appends (storage/source_spool.h): what AppendUncached writes past the page cache
// reads back byte for byte at every size around the direct-I/O block, the padding of the last
// block never stays in the file, appends after an unaligned piece are buffered, and the bytes
// of a staged source really do not sit in the page cache afterwards.
#include "storage/source_spool.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/magic.h>
#include <sys/mman.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

// `n` bytes that differ from block to block, so a block written at the wrong offset shows.
std::string Bytes(std::size_t n, unsigned seed) {
  std::string s(n, '\0');
  unsigned x = seed * 2654435761u + 1;
  for (char& c : s) {
    x = x * 1664525u + 1013904223u;
    c = static_cast<char>(x >> 24);
  }
  return s;
}

// The spool's file as it is on disk (its size and bytes), read through a new descriptor.
std::string OnDisk(const std::string& path) {
  std::string out(std::filesystem::file_size(path), '\0');
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  EXPECT_GE(fd, 0) << path;
  EXPECT_EQ(::pread(fd, out.data(), out.size(), 0), static_cast<ssize_t>(out.size()));
  ::close(fd);
  return out;
}

// How many of the file's pages are in the page cache (mincore over a mapping of it).
std::size_t CachedPages(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  const std::size_t size = std::filesystem::file_size(path);
  void* p = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
  ::close(fd);
  const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  std::vector<unsigned char> in_core((size + page - 1) / page);
  EXPECT_EQ(::mincore(p, size, in_core.data()), 0);
  ::munmap(p, size);
  std::size_t cached = 0;
  for (unsigned char c : in_core) cached += c & 1;
  return cached;
}

// Whether a file in `dir` takes an aligned O_DIRECT write.
bool TakesDirectWrites(const std::string& dir) {
  const std::string path = dir + "/direct-probe";
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_DIRECT | O_CLOEXEC, 0600);
  if (fd < 0) return false;
  void* block = std::aligned_alloc(SourceSpool::kDirectAlign, SourceSpool::kDirectAlign);
  std::memset(block, 0, SourceSpool::kDirectAlign);
  const bool wrote = ::write(fd, block, SourceSpool::kDirectAlign) ==
                     static_cast<ssize_t>(SourceSpool::kDirectAlign);
  std::free(block);
  ::close(fd);
  ::unlink(path.c_str());
  return wrote;
}

class SourceSpoolTest : public ::testing::Test {
 protected:
  std::unique_ptr<SourceSpool> NewSpool() {
    auto spool = SourceSpool::Create(dir_.path().string(), /*adoptable=*/true, /*sync=*/true);
    EXPECT_TRUE(spool.ok()) << spool.status().ToString();
    return spool.ok() ? std::move(*spool) : nullptr;
  }
  testing::TempDir dir_;
};

TEST_F(SourceSpoolTest, AnUncachedAppendStoresEveryByteAtEverySizeAroundTheBlock) {
  constexpr std::size_t kBlock = SourceSpool::kDirectAlign;
  constexpr std::size_t kBuffer = SourceSpool::kDirectBufferBytes;
  for (std::size_t n : {std::size_t{1}, kBlock - 1, kBlock, kBlock + 1, kBuffer - 1, kBuffer,
                        kBuffer + 1, kBuffer + kBlock, 3 * kBuffer + 17}) {
    SCOPED_TRACE(n);
    std::unique_ptr<SourceSpool> spool = NewSpool();
    ASSERT_NE(spool, nullptr);
    const std::string bytes = Bytes(n, static_cast<unsigned>(n));
    ASSERT_TRUE(spool->AppendUncached(bytes).ok());
    EXPECT_EQ(spool->size(), n);
    ASSERT_TRUE(spool->Finish().ok());
    EXPECT_TRUE(spool->bytes() == bytes);
    EXPECT_TRUE(OnDisk(spool->path()) == bytes);  // no padding left past the end
  }
}

TEST_F(SourceSpoolTest, PiecesInAnyOrderOfUncachedAndBufferedAppendsKeepTheirOrder) {
  std::unique_ptr<SourceSpool> spool = NewSpool();
  ASSERT_NE(spool, nullptr);
  const std::string a = Bytes(2 * SourceSpool::kDirectAlign, 1);  // whole blocks: direct
  const std::string b = Bytes(SourceSpool::kDirectAlign + 5, 2);  // an unaligned last piece
  const std::string c = Bytes(3 * SourceSpool::kDirectAlign, 3);  // after it: buffered
  const std::string d = Bytes(7, 4);
  ASSERT_TRUE(spool->AppendUncached(a).ok());
  ASSERT_TRUE(spool->AppendUncached(b).ok());
  ASSERT_TRUE(spool->AppendUncached(c).ok());
  ASSERT_TRUE(spool->Append(d).ok());
  ASSERT_TRUE(spool->AppendUncached(std::string_view()).ok());
  ASSERT_TRUE(spool->Finish().ok());
  EXPECT_TRUE(OnDisk(spool->path()) == a + b + c + d);
  EXPECT_TRUE(spool->bytes() == a + b + c + d);
}

TEST_F(SourceSpoolTest, AnUncachedAppendLeavesTheBytesOutOfThePageCacheABufferedOneDoesNot) {
  struct statfs fs {};
  ASSERT_EQ(::statfs(dir_.path().c_str(), &fs), 0);
  if (fs.f_type == TMPFS_MAGIC) {
    GTEST_SKIP() << dir_.path() << " is on tmpfs, whose files are page-cache pages";
  }
  if (!TakesDirectWrites(dir_.path().string())) {
    GTEST_SKIP() << dir_.path()
                 << ": the file system refuses O_DIRECT (appends are buffered there)";
  }
  const std::string bytes = Bytes(8 * SourceSpool::kDirectBufferBytes + 100, 5);
  std::unique_ptr<SourceSpool> uncached = NewSpool();
  std::unique_ptr<SourceSpool> buffered = NewSpool();
  ASSERT_NE(uncached, nullptr);
  ASSERT_NE(buffered, nullptr);
  ASSERT_TRUE(uncached->AppendUncached(bytes).ok());
  ASSERT_TRUE(buffered->Append(bytes).ok());
  ASSERT_TRUE(uncached->Finish().ok());
  ASSERT_TRUE(buffered->Finish().ok());
  const std::size_t pages = (bytes.size() + 4095) / 4096;
  EXPECT_GT(CachedPages(buffered->path()), pages / 2);  // the comparison means something here
  // At most the last block, which is written buffered-equivalent after the cut.
  EXPECT_LE(CachedPages(uncached->path()), 2u)
      << dir_.path() << ": the file system did not take O_DIRECT";
  EXPECT_TRUE(OnDisk(uncached->path()) == bytes);
}

}  // namespace
}  // namespace motiondb
