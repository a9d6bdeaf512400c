// The analysis of rows spilled to a file (engine/motion_rows.h, a clip too large to hold) is the
// analysis of the clip in memory, bit for bit, for every corpus file of `variety/` and `large/`,
// every energy mode and any thread count, and for a clip long enough that the feature pass keeps
// its per-frame tracks in files (frame_track.h); the spill holds exactly the rows the parse read;
// a track reads back what was added, in pieces either way, and selects the k-th smallest value
// as std::nth_element does; and a row that could not be read fails the analysis instead of
// giving a signature.
#include "engine/motion_rows.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "engine/bvh_reader.h"
#include "engine/frame_track.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

namespace fs = std::filesystem;

std::string TempFolder() { return fs::temp_directory_path().string(); }

MappedFile Map(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  Result<MappedFile> mapped = MappedFile::Map(fd, fs::file_size(path), path.string());
  ::close(fd);
  EXPECT_TRUE(mapped.ok()) << mapped.status().ToString();
  return mapped.ok() ? std::move(mapped).value() : MappedFile();
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void ExpectSameSignature(const Signature& a, const Signature& b) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t j = 0; j < a.joints.size(); ++j) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(SameBits(a.joints[j].per_axis[k], b.joints[j].per_axis[k])) << j << " " << k;
    }
  }
  ASSERT_EQ(a.features.size(), b.features.size());
  for (std::size_t i = 0; i < a.features.size(); ++i) {
    EXPECT_TRUE(SameBits(a.features[i], b.features[i]))
        << "feature " << i << ": " << a.features[i] << " vs " << b.features[i];
  }
  EXPECT_EQ(a.grouping.clusters.size(), b.grouping.clusters.size());
  EXPECT_EQ(a.MajorJointNames(), b.MajorJointNames());
}

TEST(MotionRowsTest, TheAnalysisOfSpilledRowsIsTheAnalysisInMemory) {
  MOTIONDB_REQUIRE_CORPUS();
  int files = 0;
  for (const char* folder : {"variety", "large"}) {
    for (const auto& e : fs::directory_iterator(testing::CorpusDir() / folder)) {
      if (e.path().extension() != ".bvh") continue;
      SCOPED_TRACE(e.path().filename().string());
      const Result<Clip> held = ReadBvhFile(e.path());
      if (!held.ok()) continue;  // the corpus tests say which files are refused, and why
      ++files;
      const MappedFile mapped = Map(e.path());
      // The rows written by a parse in windows and pieces (tiny, to cut every file) are the
      // serial parse's.
      Result<std::unique_ptr<MotionSpill>> pieces = MotionSpill::Create(TempFolder());
      ASSERT_TRUE(pieces.ok()) << pieces.status().ToString();
      const Result<Clip> in_pieces =
          ReadBvh(mapped, {}, Parallelism{.threads = 3, .min_chunk_bytes = 512}, pieces->get());
      ASSERT_TRUE(in_pieces.ok()) << in_pieces.status().ToString();
      std::vector<double> scratch_pieces;
      const double* rows_in_pieces = (*pieces)->Read(0, held->motion.frames, scratch_pieces);
      EXPECT_EQ(std::memcmp(rows_in_pieces, held->motion.values.data(),
                            held->motion.values.size() * sizeof(double)),
                0);
      Result<std::unique_ptr<MotionSpill>> spill = MotionSpill::Create(TempFolder());
      ASSERT_TRUE(spill.ok()) << spill.status().ToString();
      const Result<Clip> meta = ReadBvh(mapped, {}, {}, spill->get());
      ASSERT_TRUE(meta.ok()) << meta.status().ToString();
      EXPECT_TRUE(meta->motion.values.empty());
      ASSERT_EQ(meta->motion.frames, held->motion.frames);
      ASSERT_EQ((*spill)->frames(), held->motion.frames);
      std::vector<double> scratch;
      const double* all = (*spill)->Read(0, held->motion.frames, scratch);
      EXPECT_EQ(
          std::memcmp(all, held->motion.values.data(), held->motion.values.size() * sizeof(double)),
          0);
      for (EnergyMode mode : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
        AnalysisOptions options;
        options.energy.mode = mode;
        const Result<Signature> want = Analyze(*held, options);
        ASSERT_TRUE(want.ok()) << want.status().ToString();
        for (const Parallelism& parallel :
             {Parallelism{}, Parallelism{.threads = 3, .min_chunk_frames = 64}}) {
          SCOPED_TRACE(std::string(EnergyModeName(mode)) + " threads " +
                       std::to_string(parallel.threads));
          const Result<Signature> got = Analyze(*meta, **spill, options, parallel);
          ASSERT_TRUE(got.ok()) << got.status().ToString();
          ExpectSameSignature(*want, *got);
        }
      }
    }
  }
  EXPECT_GE(files, 10);
}

// Rows that cannot be read: zeros, and the error, which Analyze returns.
class UnreadableRows final : public MotionRows {
 public:
  explicit UnreadableRows(const Motion& m) { SetShape(m.frames, m.channels, m.frame_time); }
  const double* Read(int, int count, std::vector<double>& scratch) const override {
    scratch.assign(static_cast<std::size_t>(count) * channels(), 0.0);
    return scratch.data();
  }
  Status status() const override { return Unavailable("cannot read the motion spill"); }
};

TEST(MotionRowsTest, RowsThatCouldNotBeReadFailTheAnalysis) {
  const Result<Clip> clip = ReadBvh(
      "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
      "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "\tEnd Site\n\t{\n\t\tOFFSET 0 5 0\n\t}\n}\nMOTION\nFrames: 3\n"
      "Frame Time: 0.0333333\n0 90 0 0 0 0\n1 91 0 1 0 0\n2 92 0 2 0 0\n");
  ASSERT_TRUE(clip.ok()) << clip.status().ToString();
  const Result<Signature> s = Analyze(*clip, UnreadableRows(clip->motion));
  EXPECT_EQ(s.status().code(), StatusCode::kUnavailable) << s.status().ToString();
}

TEST(MotionRowsTest, ASpillIsNamelessAndChecksItsShape) {
  const std::string dir = (fs::temp_directory_path() / "motiondb-spill-test").string();
  fs::create_directories(dir);
  {
    Result<std::unique_ptr<MotionSpill>> spill = MotionSpill::Create(dir);
    ASSERT_TRUE(spill.ok()) << spill.status().ToString();
    EXPECT_TRUE(fs::is_empty(dir)) << "the spill's file has no name";
    const std::vector<double> values = {1, 2, 3, 4, 5, 6};
    ASSERT_TRUE((*spill)->Append(values).ok());
    EXPECT_EQ((*spill)->Finish(4, 2, 0.1).code(), StatusCode::kInternal);
    ASSERT_TRUE((*spill)->Finish(3, 2, 0.1).ok());
    std::vector<double> scratch;
    const double* rows = (*spill)->Read(1, 2, scratch);
    EXPECT_EQ(std::vector<double>(rows, rows + 4), (std::vector<double>{3, 4, 5, 6}));
    EXPECT_TRUE((*spill)->status().ok());
  }
  EXPECT_EQ(MotionSpill::Create(dir + "/missing").status().code(), StatusCode::kUnavailable);
  fs::remove_all(dir);
}

// A walk played again and again past several blocks of frame_track.h: the feet and root tracks
// go to files, and the signature is still the one computed in memory.
TEST(MotionRowsTest, ALongClipsTracksInFilesGiveTheSameSignature) {
  MOTIONDB_REQUIRE_CORPUS();
  std::string text =
      testing::ReadFile(testing::CorpusDir() / "variety/bvhtoolbox_walk01_24fps.bvh");
  std::erase(text, '\r');
  const std::size_t rows_at = text.find('\n', text.find("Frame Time:")) + 1;
  const std::string rows = text.substr(rows_at);
  const long long per_copy = std::count(rows.begin(), rows.end(), '\n');
  long long frames = 0;
  std::string out = text.substr(0, rows_at);
  while (frames < 3 * static_cast<long long>(FrameTrack::kBlock) + 1000) {
    out += rows;
    frames += per_copy;
  }
  const std::size_t f = out.find("Frames:");
  out.replace(f, out.find('\n', f) - f, "Frames: " + std::to_string(frames));
  const fs::path path = fs::temp_directory_path() / ("motiondb-long-" + std::to_string(::getpid()));
  std::ofstream(path, std::ios::binary) << out;
  const Result<Clip> held = ReadBvh(out);
  ASSERT_TRUE(held.ok()) << held.status().ToString();
  const MappedFile mapped = Map(path);
  Result<std::unique_ptr<MotionSpill>> spill = MotionSpill::Create(TempFolder());
  ASSERT_TRUE(spill.ok());
  // In windows of text, in pieces on two threads.
  const Result<Clip> meta = ReadBvh(mapped, {}, Parallelism{.threads = 2}, spill->get());
  ASSERT_TRUE(meta.ok()) << meta.status().ToString();
  const Result<Signature> want = Analyze(*held);
  ASSERT_TRUE(want.ok()) << want.status().ToString();
  const Result<Signature> got =
      Analyze(*meta, **spill, {}, Parallelism{.threads = 2, .min_chunk_frames = 4096});
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  ExpectSameSignature(*want, *got);
  // Rows in memory with a folder for the tracks (a held upload on the daemon): the same.
  const std::string dir = TempFolder();
  const Result<Signature> held_tracks_in_files = Analyze(*held, InMemoryRows(held->motion, &dir));
  ASSERT_TRUE(held_tracks_in_files.ok()) << held_tracks_in_files.status().ToString();
  ExpectSameSignature(*want, *held_tracks_in_files);
  fs::remove(path);
}

TEST(MotionRowsTest, AFrameTrackInAFileReadsBackAndSelectsAsInMemory) {
  const std::string dir = TempFolder();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2, 2);
  std::vector<double> a_values, b_values;
  FrameTrack a(&dir), b(&dir), a_held, b_held;
  const std::size_t n = 2 * FrameTrack::kBlock + 123;
  for (std::size_t i = 0; i < n; ++i) {
    // Negatives, both zeros and repeats among them.
    const double x = i % 17 == 0 ? 0.0 : i % 19 == 0 ? -0.0 : i % 5 == 0 ? 1.25 : u(rng);
    a_values.push_back(x);
    a.Add(x);
    a_held.Add(x);
    if (i % 2 == 0) {
      b_values.push_back(-x);
      b.Add(-x);
      b_held.Add(-x);
    }
  }
  EXPECT_TRUE(a.all().empty()) << "past a block, a track with a folder is in a file";
  EXPECT_EQ(a_held.all().size(), n);
  std::vector<double> forward, backward, one_by_one;
  a.ForEachPiece(0, n, [&](const double* v, std::size_t, std::size_t k) {
    forward.insert(forward.end(), v, v + k);
  });
  a.ForEachPieceBackward(5, n, [&](const double* v, std::size_t first, std::size_t k) {
    for (std::size_t i = k; i-- > 0;) backward.push_back(v[i]);
    EXPECT_GE(first, 5u);
  });
  FrameTrack::Reader reader(a);
  for (std::size_t i = 0; i < n; ++i) one_by_one.push_back(reader.Next());
  EXPECT_EQ(forward, a_values);
  EXPECT_EQ(one_by_one, a_values);
  std::reverse(backward.begin(), backward.end());
  EXPECT_EQ(backward, std::vector<double>(a_values.begin() + 5, a_values.end()));
  std::vector<double> all = a_values;
  all.insert(all.end(), b_values.begin(), b_values.end());
  for (std::size_t k :
       {std::size_t{0}, std::size_t{1}, all.size() / 20, all.size() / 2, all.size() - 1}) {
    std::vector<double> sorted = all;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    EXPECT_EQ(NthSmallest(a, b, k), sorted[k]) << k;
    EXPECT_EQ(NthSmallest(a_held, b_held, k), sorted[k]) << k;
  }
  EXPECT_TRUE(a.status().ok());
}

}  // namespace
}  // namespace motiondb
