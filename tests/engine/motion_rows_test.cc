// The analysis of rows spilled to a file (engine/motion_rows.h, a clip too large to hold) is the
// analysis of the clip in memory, bit for bit, for every corpus file of `variety/` and `large/`,
// every energy mode and any thread count; the spill holds exactly the rows the parse read; and a
// row that could not be read fails the analysis instead of giving a signature.
#include "engine/motion_rows.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/bvh_reader.h"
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
      Result<std::unique_ptr<MotionSpill>> spill = MotionSpill::Create(TempFolder());
      ASSERT_TRUE(spill.ok()) << spill.status().ToString();
      const Result<Clip> meta = ReadBvh(mapped, {}, {}, spill->get());
      ASSERT_TRUE(meta.ok()) << meta.status().ToString();
      EXPECT_TRUE(meta->motion.values.empty());
      ASSERT_EQ(meta->motion.frames, held->motion.frames);
      ASSERT_EQ((*spill)->frames(), held->motion.frames);
      std::vector<double> scratch;
      const double* all = (*spill)->Read(0, held->motion.frames, scratch);
      EXPECT_EQ(std::memcmp(all, held->motion.values.data(),
                            held->motion.values.size() * sizeof(double)),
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

}  // namespace
}  // namespace motiondb
