// search/batch_reader.h: many pieces of a file read at once give the bytes one pread each
// gives, in one submission and in several (more pieces than a ring holds), and a piece past
// the end of the file is reported.
#include "search/batch_reader.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace motiondb::search {
namespace {

class BatchReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("motiondb_batch_reader_" + std::to_string(::getpid())))
                .string();
    std::mt19937 rng(3);
    bytes_.resize(1 << 20);
    for (char& c : bytes_) c = static_cast<char>(rng());
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(std::fwrite(bytes_.data(), 1, bytes_.size(), f), bytes_.size());
    std::fclose(f);
    fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    ASSERT_GE(fd_, 0);
  }
  void TearDown() override {
    if (fd_ >= 0) ::close(fd_);
    std::filesystem::remove(path_);
  }
  std::string path_;
  std::string bytes_;
  int fd_ = -1;
};

TEST_F(BatchReaderTest, PiecesAreTheFilesBytes) {
  BatchReader reader;
  std::mt19937 rng(5);
  for (const std::size_t n : {1u, 2u, 30u, 64u, 65u, 200u}) {  // a ring holds 64
    std::vector<std::string> out(n, std::string(1664, '\0'));
    std::vector<ReadPiece> pieces;
    std::vector<off_t> at;
    for (std::size_t i = 0; i < n; ++i) {
      at.push_back(static_cast<off_t>(rng() % (bytes_.size() - 1664)));
      pieces.push_back({at.back(), 1664, out[i].data()});
    }
    ASSERT_TRUE(reader.Read(fd_, pieces)) << n;
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(out[i], bytes_.substr(static_cast<std::size_t>(at[i]), 1664)) << n << " " << i;
    }
  }
  std::printf("[ measured ] io_uring %s\n", reader.uses_io_uring() ? "used" : "unavailable: pread");
}

TEST_F(BatchReaderTest, APiecePastTheEndFails) {
  BatchReader reader;
  std::string a(100, '\0'), b(100, '\0');
  const std::vector<ReadPiece> pieces = {{0, 100, a.data()},
                                         {static_cast<off_t>(bytes_.size() - 50), 100, b.data()}};
  EXPECT_FALSE(reader.Read(fd_, pieces));
  EXPECT_EQ(a, bytes_.substr(0, 100));
}

}  // namespace
}  // namespace motiondb::search
