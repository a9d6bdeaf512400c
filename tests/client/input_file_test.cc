// Tests client/input_file.cc: files read whole, one after another into one InputBuffer.
#include "client/input_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

namespace motiondb::cli {
namespace {

namespace fs = std::filesystem;

class InputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("motiondb-input-file-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& bytes) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path.string();
  }

  static std::string Noise(std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::string s(n, '\0');
    for (char& c : s) c = static_cast<char>(rng());
    return s;
  }

  fs::path dir_;
};

TEST_F(InputFileTest, FilesOfEverySizeOneAfterAnotherInOneBuffer) {
  InputBuffer buffer;
  // Growing, shrinking, empty and growing again: each view holds exactly its own file.
  for (std::size_t size : {5'000'000, 100, 0, 70'000, 3'000'000, 9'000'000, 1}) {
    const std::string bytes = Noise(size, static_cast<unsigned>(size));
    const std::string path = Write("clip_" + std::to_string(size) + ".bvh", bytes);
    std::string_view read;
    std::string error;
    ASSERT_TRUE(buffer.Read(path, &read, &error)) << error;
    ASSERT_EQ(read.size(), bytes.size());
    EXPECT_TRUE(read == bytes) << size;
  }
}

TEST_F(InputFileTest, APipeIsReadToItsEnd) {
  // Not a regular file: no size to read at once, the buffer grows as the bytes come.
  const std::string path = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  const std::string bytes = Noise(1'500'000, 7);
  std::thread writer([&] { std::ofstream(path, std::ios::binary) << bytes; });
  InputBuffer buffer;
  std::string_view read;
  std::string error;
  const bool ok = buffer.Read(path, &read, &error);
  writer.join();
  ASSERT_TRUE(ok) << error;
  EXPECT_TRUE(read == bytes);
  std::string copy;
  EXPECT_TRUE(ReadInputFile(Write("after.bvh", "HIERARCHY\n"), &copy, &error)) << error;
  EXPECT_EQ(copy, "HIERARCHY\n");
}

TEST_F(InputFileTest, WhatCannotBeReadSaysWhichFileAndWhy) {
  InputBuffer buffer;
  std::string_view read;
  std::string error;
  const std::string missing = (dir_ / "missing.bvh").string();
  EXPECT_FALSE(buffer.Read(missing, &read, &error));
  EXPECT_EQ(error, missing + ": No such file or directory");
  EXPECT_FALSE(buffer.Read(dir_.string(), &read, &error));
  EXPECT_EQ(error, dir_.string() + ": Is a directory");
  std::string bytes;
  EXPECT_FALSE(ReadInputFile(missing, &bytes, &error));
  EXPECT_EQ(error, missing + ": No such file or directory");
}

}  // namespace
}  // namespace motiondb::cli
