// The engine's work on one clip spread over threads (parallel.h): reading the MOTION rows in
// chunks and analysing in pieces must give the serial result bit for bit, and the serial errors
// (message, line and column), whatever the number of threads and however small the pieces.
#include "engine/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/bvh_reader.h"
#include "engine/motion_features.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

// Pieces far smaller than the defaults, so that even the small corpus clips are cut up.
Parallelism Forced(int threads) {
  Parallelism p;
  p.threads = threads;
  p.min_chunk_bytes = 512;
  p.min_chunk_frames = 16;
  return p;
}

bool SameValues(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(ParallelTest, PieceCountKeepsPiecesAboveTheMinimum) {
  EXPECT_EQ(PieceCount(1000, 100, 1), 1);
  EXPECT_EQ(PieceCount(1000, 100, 0), 1);
  EXPECT_EQ(PieceCount(1000, 100, 4), 4);
  EXPECT_EQ(PieceCount(250, 100, 4), 2);
  EXPECT_EQ(PieceCount(199, 100, 4), 1);
  EXPECT_EQ(PieceCount(10, 0, 3), 3);
}

TEST(ParallelTest, ParallelForRunsEveryPieceOnceAndRethrows) {
  std::vector<std::atomic<int>> runs(5);
  ParallelFor(5, [&](int i) { runs[i]++; });
  for (const auto& r : runs) EXPECT_EQ(r.load(), 1);
  std::atomic<int> done{0};
  EXPECT_THROW(ParallelFor(3,
                           [&](int i) {
                             if (i == 1) throw std::runtime_error("piece 1");
                             done++;
                           }),
               std::runtime_error);
  EXPECT_EQ(done.load(), 2);  // the other pieces still ran to the end
}

void ExpectSameClip(const Clip& a, const Clip& b, const std::string& what) {
  EXPECT_EQ(a.motion.frames, b.motion.frames) << what;
  EXPECT_EQ(a.motion.channels, b.motion.channels) << what;
  EXPECT_EQ(a.motion.frame_time, b.motion.frame_time) << what;
  EXPECT_TRUE(SameValues(a.motion.values, b.motion.values)) << what;
  EXPECT_EQ(a.skeleton.joints.size(), b.skeleton.joints.size()) << what;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  std::string out;
  std::size_t pos = 0;
  for (std::size_t at; (at = text.find(from, pos)) != std::string::npos; pos = at + from.size()) {
    out.append(text, pos, at - pos).append(to);
  }
  return out.append(text, pos, std::string::npos);
}

TEST(ParallelTest, ReadBvhInChunksEqualsSerialOnCorpusFiles) {
  MOTIONDB_REQUIRE_CORPUS();
  int files = 0;
  for (const auto& path : testing::CorpusFiles()) {
    const std::string text = testing::ReadFile(path);
    auto serial = ReadBvh(text);
    ASSERT_TRUE(serial.ok()) << path << ": " << serial.status().ToString();
    for (int threads : {2, 3, 8}) {
      auto chunked = ReadBvh(text, BvhLimits{}, Forced(threads));
      ASSERT_TRUE(chunked.ok()) << path << ": " << chunked.status().ToString();
      ExpectSameClip(*serial, *chunked, path.string() + " threads " + std::to_string(threads));
    }
    ++files;
  }
  EXPECT_GT(files, 10);
}

TEST(ParallelTest, ReadBvhInChunksTakesEveryLineEnd) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string lf =
      testing::ReadFile(testing::CorpusDir() / "variety/games105_mixamo_65joint_xyz.bvh");
  const std::string plain = Replace(lf, "\r\n", "\n");
  // CRLF, CR only (no chunk cut: read serially), blank lines and trailing blanks between rows.
  for (const std::string& text :
       {Replace(plain, "\n", "\r\n"), Replace(plain, "\n", "\r"), Replace(plain, "\n", "\n \n"),
        Replace(plain, "\n", "  \t\n") + "\n\n"}) {
    auto serial = ReadBvh(text);
    ASSERT_TRUE(serial.ok()) << serial.status().ToString();
    auto chunked = ReadBvh(text, BvhLimits{}, Forced(4));
    ASSERT_TRUE(chunked.ok()) << chunked.status().ToString();
    ExpectSameClip(*serial, *chunked, "line ends");
  }
}

void ExpectSameError(const std::string& text, const std::string& what) {
  auto serial = ReadBvh(text);
  for (int threads : {2, 5}) {
    auto chunked = ReadBvh(text, BvhLimits{}, Forced(threads));
    ASSERT_EQ(serial.ok(), chunked.ok()) << what;
    if (serial.ok()) continue;
    EXPECT_EQ(chunked.status().ToString(), serial.status().ToString()) << what;
    EXPECT_EQ(chunked.status().code(), serial.status().code()) << what;
  }
}

TEST(ParallelTest, ReadBvhInChunksReportsTheSerialErrors) {
  for (const auto& entry : std::filesystem::directory_iterator(testing::TestDataDir() / "bad")) {
    if (entry.path().extension() != ".bvh") continue;
    ExpectSameError(testing::ReadFile(entry.path()), entry.path().filename().string());
  }
  MOTIONDB_REQUIRE_CORPUS();
  // Errors deep in the rows, where a later chunk meets them: a bad number, a short row, a row
  // too many, a row missing, two rows on one line, NaN, a value over the numeric limit.
  const std::string text =
      Replace(testing::ReadFile(testing::CorpusDir() / "variety/games105_mixamo_65joint_xyz.bvh"),
              "\r\n", "\n");
  const std::size_t middle = text.find('\n', text.size() * 2 / 3) + 1;
  const std::size_t next = text.find('\n', middle) + 1;
  const std::string row = text.substr(middle, next - middle);
  const std::size_t space = row.find(' ', row.size() / 2);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bad number", text.substr(0, middle) + "1x" + text.substr(middle + 1)},
      {"short row", text.substr(0, middle) + row.substr(0, space) + "\n" + text.substr(next)},
      {"row too many", text + row},
      {"row missing", text.substr(0, middle) + text.substr(next)},
      {"two rows on a line",
       text.substr(0, middle) + row.substr(0, row.size() - 1) + " " + text.substr(next)},
      {"nan", text.substr(0, middle) + "nan " + text.substr(middle + row.find(' ') + 1)},
      {"over the limit",
       text.substr(0, middle) + "1e10 " + text.substr(middle + row.find(' ') + 1)},
      {"junk after the rows", text + "End\n"},
  };
  for (const auto& [what, bad] : cases) {
    ASSERT_FALSE(ReadBvh(bad).ok()) << what;
    ExpectSameError(bad, what);
  }
}

void ExpectSameSignature(const Signature& a, const Signature& b, const std::string& what) {
  EXPECT_TRUE(SameValues(a.features, b.features)) << what;
  ASSERT_EQ(a.joints.size(), b.joints.size()) << what;
  for (std::size_t j = 0; j < a.joints.size(); ++j) {
    EXPECT_EQ(std::memcmp(&a.joints[j].energy, &b.joints[j].energy, sizeof(double)), 0) << what;
    EXPECT_EQ(
        std::memcmp(a.joints[j].per_axis.data(), b.joints[j].per_axis.data(), 3 * sizeof(double)),
        0)
        << what;
  }
  EXPECT_EQ(a.grouping.cluster_of_joint, b.grouping.cluster_of_joint) << what;
}

TEST(ParallelTest, AnalyzeOnThreadsEqualsSerial) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const char* name :
       {"large/cmu_iclone_001_01_playground.bvh", "large/cmu_01_01_fairmotion_120fps.bvh",
        "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh",
        "variety/games105_mixamo_65joint_xyz.bvh", "variety/bvhtoolbox_walk01_24fps.bvh"}) {
    auto clip = ReadBvhFile(testing::CorpusDir() / name);
    ASSERT_TRUE(clip.ok()) << name;
    for (EnergyMode mode : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
      AnalysisOptions options;
      options.energy.mode = mode;
      auto serial = Analyze(*clip, options);
      ASSERT_TRUE(serial.ok()) << name;
      for (int threads : {2, 3, 7}) {
        auto threaded = Analyze(*clip, options, Forced(threads));
        ASSERT_TRUE(threaded.ok()) << name;
        ExpectSameSignature(*serial, *threaded,
                            std::string(name) + " threads " + std::to_string(threads));
      }
    }
  }
}

TEST(ParallelTest, AnalyzeOnThreadsEqualsSerialOnEveryCorpusFile) {
  MOTIONDB_REQUIRE_CORPUS();
  // Blocks of smoothed rows computed by helpers and by the reader, in pieces of 16 frames.
  int files = 0;
  for (const auto& path : testing::CorpusFiles()) {
    auto clip = ReadBvhFile(path);
    ASSERT_TRUE(clip.ok()) << path;
    auto serial = Analyze(*clip);
    auto threaded = Analyze(*clip, AnalysisOptions{}, Forced(4));
    ASSERT_EQ(serial.ok(), threaded.ok()) << path;
    if (serial.ok()) ExpectSameSignature(*serial, *threaded, path.string());
    ++files;
  }
  EXPECT_GT(files, 10);
}

TEST(ParallelTest, SmoothingOnThreadsEqualsSerialAcrossTurns) {
  // A channel that turns many times (unwrapped across piece boundaries) beside a plain one.
  Clip clip;
  Joint j;
  j.name = "spin";
  j.channels = {ChannelType::kXposition, ChannelType::kYrotation};
  clip.skeleton.joints.push_back(j);
  clip.skeleton.channel_count = 2;
  clip.motion.channels = 2;
  clip.motion.frames = 1000;
  clip.motion.frame_time = 1.0 / 120;  // h = 4
  for (int f = 0; f < clip.motion.frames; ++f) {
    clip.motion.values.push_back(0.01 * f);
    clip.motion.values.push_back(WrapDegrees(37.0 * f));
  }
  const Clip serial = SmoothForFeatures(clip, kFeatureSmoothingSeconds);
  for (int threads : {2, 3, 8}) {
    const Clip threaded = SmoothForFeatures(clip, kFeatureSmoothingSeconds, Forced(threads));
    EXPECT_TRUE(SameValues(serial.motion.values, threaded.motion.values)) << threads;
  }
  // Unwrapped: the spin's smoothed value keeps growing, 37 degrees a frame.
  EXPECT_NEAR(serial.motion.at(900, 1) - serial.motion.at(100, 1), 37.0 * 800, 1e-6);
}

}  // namespace
}  // namespace motiondb
