// Every real corpus file parses, matches MANIFEST.tsv, and round-trips through the writer.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

struct ManifestRow {
  int joints = 0;
  int frames = 0;
  std::string frame_time;  // as written in the file
};

// path (relative to the corpus) -> row, from the header-named columns of MANIFEST.tsv.
std::map<std::string, ManifestRow> ReadManifest(const std::filesystem::path& file) {
  std::map<std::string, ManifestRow> rows;
  std::istringstream in(testing::ReadFile(file));
  std::string line;
  std::map<std::string, std::size_t> col;
  auto split = [](const std::string& s) {
    std::vector<std::string> f;
    std::size_t start = 0;
    for (;;) {
      const auto tab = s.find('\t', start);
      f.push_back(s.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
      if (tab == std::string::npos) return f;
      start = tab + 1;
    }
  };
  bool header = true;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const auto f = split(line);
    if (header) {
      for (std::size_t i = 0; i < f.size(); ++i) col[f[i]] = i;
      header = false;
      continue;
    }
    ManifestRow r;
    r.joints = std::stoi(f.at(col.at("joints")));
    r.frames = std::stoi(f.at(col.at("frames")));
    r.frame_time = f.at(col.at("frame_time"));
    rows[f.at(col.at("path"))] = r;
  }
  return rows;
}

void ExpectSameLayout(const Clip& a, const Clip& b) {
  ASSERT_EQ(a.skeleton.joints.size(), b.skeleton.joints.size());
  ASSERT_EQ(a.skeleton.channel_count, b.skeleton.channel_count);
  for (std::size_t i = 0; i < a.skeleton.joints.size(); ++i) {
    const Joint& x = a.skeleton.joints[i];
    const Joint& y = b.skeleton.joints[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.depth, y.depth);
    EXPECT_EQ(x.channels, y.channels) << x.name;
    EXPECT_EQ(x.first_channel, y.first_channel);
    EXPECT_EQ(x.end_sites.size(), y.end_sites.size());
  }
  EXPECT_EQ(a.motion.frames, b.motion.frames);
  EXPECT_EQ(a.motion.channels, b.motion.channels);
  EXPECT_EQ(a.motion.frame_time, b.motion.frame_time);
}

bool CloseRel(double a, double b, double rel) {
  return std::fabs(a - b) <= rel * std::max({std::fabs(a), std::fabs(b), 1e-12});
}

TEST(BvhCorpusTest, EveryFileParsesAndMatchesManifest) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto manifest = ReadManifest(testing::CorpusDir() / "MANIFEST.tsv");
  const auto files = testing::CorpusFiles();
  ASSERT_GT(testing::CorpusManifestCount(), 0u);
  ASSERT_EQ(files.size(), testing::CorpusManifestCount());
  ASSERT_EQ(manifest.size(), files.size());
  for (const auto& path : files) {
    const std::string rel = std::filesystem::relative(path, testing::CorpusDir()).string();
    SCOPED_TRACE(rel);
    const auto it = manifest.find(rel);
    ASSERT_NE(it, manifest.end()) << "not in MANIFEST.tsv";
    auto clip = ReadBvhFile(path);
    ASSERT_TRUE(clip.ok()) << clip.status().ToString();
    EXPECT_EQ(static_cast<int>(clip->skeleton.joints.size()), it->second.joints);
    EXPECT_EQ(clip->motion.frames, it->second.frames);
    double ft = 0;
    const std::string& s = it->second.frame_time;
    std::from_chars(s.data(), s.data() + s.size(), ft);
    EXPECT_EQ(clip->motion.frame_time, ft);
    EXPECT_EQ(clip->motion.values.size(),
              static_cast<std::size_t>(clip->motion.frames) * clip->motion.channels);
    EXPECT_EQ(clip->motion.channels, clip->skeleton.channel_count);
  }
}

TEST(BvhCorpusTest, EveryFileRoundTripsExactlyAt17Digits) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const auto& path : testing::CorpusFiles()) {
    SCOPED_TRACE(path.filename().string());
    auto clip = ReadBvhFile(path);
    ASSERT_TRUE(clip.ok()) << clip.status().ToString();
    auto back = ReadBvh(WriteBvh(*clip, {.significant_digits = 17}));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectSameLayout(*clip, *back);
    EXPECT_EQ(clip->motion.values, back->motion.values);
    for (std::size_t i = 0; i < clip->skeleton.joints.size(); ++i) {
      EXPECT_EQ(clip->skeleton.joints[i].offset, back->skeleton.joints[i].offset);
      EXPECT_EQ(clip->skeleton.joints[i].end_sites, back->skeleton.joints[i].end_sites);
    }
  }
}

TEST(BvhCorpusTest, EveryFileRoundTripsWithin1e5At6Digits) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const auto& path : testing::CorpusFiles()) {
    SCOPED_TRACE(path.filename().string());
    auto clip = ReadBvhFile(path);
    ASSERT_TRUE(clip.ok()) << clip.status().ToString();
    auto back = ReadBvh(WriteBvh(*clip, {.significant_digits = 6}));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectSameLayout(*clip, *back);
    const auto& a = clip->motion.values;
    const auto& b = back->motion.values;
    ASSERT_EQ(a.size(), b.size());
    std::size_t bad = 0;
    for (std::size_t i = 0; i < a.size(); ++i) bad += !CloseRel(a[i], b[i], 1e-5);
    EXPECT_EQ(bad, 0u);
    for (std::size_t i = 0; i < clip->skeleton.joints.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(
            CloseRel(clip->skeleton.joints[i].offset[k], back->skeleton.joints[i].offset[k], 1e-5));
      }
    }
  }
}

// Bandai: the real ROOT joint_Root, Hips below it, Spine with OFFSET 15.7357 0 0 and an
// Xposition channel that repeats it (docs/method.md §1: position channels replace the OFFSET).
TEST(BvhCorpusTest, BandaiSpineOffsetAndPositionChannels) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto path = testing::CorpusDir() / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh";
  ASSERT_TRUE(std::filesystem::exists(path));
  auto clip = ReadBvhFile(path);
  ASSERT_TRUE(clip.ok()) << clip.status().ToString();
  const Skeleton& sk = clip->skeleton;
  ASSERT_EQ(sk.joints[0].name, "joint_Root");
  EXPECT_EQ(sk.joints[0].parent, -1);
  const int hips = sk.FindJoint("Hips");
  const int spine = sk.FindJoint("Spine");
  ASSERT_GE(hips, 0);
  ASSERT_GE(spine, 0);
  EXPECT_EQ(sk.joints[hips].parent, 0);
  EXPECT_EQ(sk.joints[spine].parent, hips);
  EXPECT_EQ(sk.joints[spine].depth, 2);
  EXPECT_EQ(sk.joints[spine].offset, (Vec3{15.7357, 0, 0}));
  const std::vector<ChannelType> six = {ChannelType::kXposition, ChannelType::kYposition,
                                        ChannelType::kZposition, ChannelType::kZrotation,
                                        ChannelType::kXrotation, ChannelType::kYrotation};
  EXPECT_EQ(sk.joints[spine].channels, six);
  EXPECT_EQ(sk.joints[spine].first_channel, 12);
  const int x = sk.ChannelColumn(spine, ChannelType::kXposition);
  ASSERT_EQ(x, 12);
  for (int f = 0; f < clip->motion.frames; ++f) {
    EXPECT_NEAR(clip->motion.at(f, x), 15.7357, 1e-3) << "frame " << f;
  }
}

}  // namespace
}  // namespace motiondb

namespace motiondb {
namespace {

// The smallest real file, cut at every byte and with bytes flipped: never a crash, always ok or a
// located kInvalidArgument / kResourceExhausted.
TEST(BvhCorpusTest, SmallestFileTruncatedAndFlippedIsAlwaysACleanOutcome) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string text =
      testing::ReadFile(testing::CorpusDir() / "variety/bvhio_example_tiny.bvh");
  ASSERT_FALSE(text.empty());
  auto check = [](const Result<Clip>& r) {
    if (r.ok()) return;
    EXPECT_TRUE(r.status().code() == StatusCode::kInvalidArgument ||
                r.status().code() == StatusCode::kResourceExhausted);
    EXPECT_TRUE(r.status().has_location()) << r.status().ToString();
  };
  int accepted = 0;
  for (std::size_t n = 0; n < text.size(); ++n) {
    const auto r = ReadBvh(std::string_view(text).substr(0, n));
    check(r);
    accepted += r.ok();
  }
  // Only cuts inside the trailing line break or the last number can leave a valid file.
  EXPECT_LE(accepted, 12);
  std::uint32_t state = 12345;  // a fixed linear congruential sequence
  for (int i = 0; i < 5000; ++i) {
    std::string t = text;
    for (int k = 0; k < 3; ++k) {
      state = state * 1664525u + 1013904223u;
      t[(state >> 8) % t.size()] = static_cast<char>(state >> 24);
    }
    check(ReadBvh(t));
  }
}

}  // namespace
}  // namespace motiondb
