// MirrorClip (engine/mirror.h) on the corpus rigs: mirroring twice gives the clip back bit for
// bit, the mirror's per-joint energies are the original's with left and right exchanged, and a
// rig without left/right joints is refused.
#include "engine/mirror.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/bvh_reader.h"
#include "engine/joint_mapping.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

// Joint index by canonical name.
int Canonical(const JointMapping& m, const std::string& name) {
  for (std::size_t j = 0; j < m.canonical.size(); ++j) {
    if (m.canonical[j] == name) return static_cast<int>(j);
  }
  return -1;
}

TEST(MirrorTest, TwiceIsTheIdentityAndSidesSwapOnEveryCorpusRig) {
  MOTIONDB_REQUIRE_CORPUS();
  int mirrored = 0, refused = 0;
  for (const auto& f : testing::CorpusFiles()) {
    if (f.string().find("/labelled/") != std::string::npos &&
        f.filename().string().find("_001") == std::string::npos) {
      continue;  // one take per labelled set's style is enough for the rigs
    }
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f << ": " << clip.status().ToString();
    auto once = MirrorClip(*clip);
    if (!once.ok()) {
      EXPECT_EQ(once.status().code(), StatusCode::kInvalidArgument) << f;
      EXPECT_EQ(LateralAxis(clip->skeleton), -1) << f << ": " << once.status().ToString();
      ++refused;
      continue;
    }
    ++mirrored;
    ASSERT_EQ(once->motion.values.size(), clip->motion.values.size());
    const bool moves = std::any_of(clip->motion.values.begin(), clip->motion.values.end(),
                                   [](double v) { return v != 0; });
    if (moves) EXPECT_NE(once->motion.values, clip->motion.values) << f;  // a rest pose stays
    auto twice = MirrorClip(*once);
    ASSERT_TRUE(twice.ok()) << f;
    EXPECT_EQ(twice->motion.values, clip->motion.values) << f << ": mirror twice";

    // Rotation magnitudes survive a reflection: the mirror's left hand moves as the
    // original's right hand did.
    auto a = Analyze(*clip);
    auto b = Analyze(*once);
    ASSERT_TRUE(a.ok() && b.ok()) << f;
    int pairs = 0;
    for (const char* stem : {"hand", "lower_arm", "upper_leg", "foot"}) {
      const int l = Canonical(a->mapping, std::string("left_") + stem);
      const int r = Canonical(a->mapping, std::string("right_") + stem);
      if (l < 0 || r < 0) continue;
      ++pairs;
      const double want = a->joints[static_cast<std::size_t>(r)].energy;
      EXPECT_NEAR(b->joints[static_cast<std::size_t>(l)].energy, want, 1e-6 * (1 + want))
          << f << " " << stem;
    }
    EXPECT_GT(pairs, 0) << f;
  }
  std::printf("mirrored %d corpus clips, %d refused (no left/right joints)\n", mirrored, refused);
  EXPECT_GT(mirrored, 10);
}

TEST(MirrorTest, BandaiRigIsMirroredAcrossX) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles("labelled/bandai-namco-1");
  ASSERT_FALSE(files.empty());
  auto clip = ReadBvhFile(files[0]);
  ASSERT_TRUE(clip.ok());
  EXPECT_EQ(LateralAxis(clip->skeleton), 0);
  auto m = MirrorClip(*clip);
  ASSERT_TRUE(m.ok());
  // The root's lateral position is negated, its height kept.
  const Skeleton& sk = clip->skeleton;
  const int x = sk.ChannelColumn(0, ChannelType::kXposition);
  const int y = sk.ChannelColumn(0, ChannelType::kYposition);
  ASSERT_GE(x, 0);
  ASSERT_GE(y, 0);
  for (int f = 0; f < clip->motion.frames; f += 7) {
    EXPECT_EQ(m->motion.at(f, x), -clip->motion.at(f, x));
    EXPECT_EQ(m->motion.at(f, y), clip->motion.at(f, y));
  }
}

TEST(MirrorTest, RigWithoutSidesIsInvalidArgument) {
  Clip clip;
  Joint root;
  root.name = "Root";
  root.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition,
                   ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation};
  clip.skeleton.joints.push_back(root);
  clip.skeleton.channel_count = 6;
  clip.motion.frames = 2;
  clip.motion.channels = 6;
  clip.motion.frame_time = 1.0 / 30;
  clip.motion.values.assign(12, 1.0);
  auto m = MirrorClip(clip);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(m.status().message().find("left/right"), std::string::npos);
  EXPECT_EQ(LateralAxis(clip.skeleton), -1);
}

}  // namespace
}  // namespace motiondb
