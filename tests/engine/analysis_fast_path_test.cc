// The analysis shares work between its passes (issue #6: each joint's rotation composed once
// per frame and reused while its channels do not change, forward kinematics of the joints the
// features read only, smoothing a block of columns at a time). Each shortcut must give the
// numbers of the plain computation bit for bit: these tests compare them on real corpus clips
// and on the edge cases (a -0.0 channel, constant channels, joints without rotation channels).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>

#include "engine/bvh_reader.h"
#include "engine/energy.h"
#include "engine/kinematics.h"
#include "engine/motion_features.h"
#include "engine/rotation.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool SameBits(const Quat& a, const Quat& b) {
  return SameBits(a.w, b.w) && SameBits(a.x, b.x) && SameBits(a.y, b.y) && SameBits(a.z, b.z);
}
bool SameBits(const Vec3& a, const Vec3& b) {
  return SameBits(a[0], b[0]) && SameBits(a[1], b[1]) && SameBits(a[2], b[2]);
}

// A few corpus clips of different rigs and rates: the 100-joint iClone clip (fingers that stay
// still), a 120 fps CMU clip, a Bandai clip (constant joint_Root), a short Mixamo clip.
std::vector<Clip> SampleClips() {
  std::vector<Clip> clips;
  const auto dir = testing::CorpusDir();
  for (const char* name :
       {"large/cmu_iclone_001_01_playground.bvh", "large/cmu_01_01_fairmotion_120fps.bvh",
        "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh",
        "variety/games105_mixamo_65joint_xyz.bvh"}) {
    Result<Clip> c = ReadBvhFile(dir / name);
    EXPECT_TRUE(c.ok()) << name << ": " << c.status().ToString();
    if (c.ok()) clips.push_back(std::move(c).value());
  }
  return clips;
}

// The plain form: every joint's rotation from JointRotation, in every frame.
void ExpectSequenceMatchesJointRotation(const Clip& clip) {
  const Skeleton& sk = clip.skeleton;
  JointRotationSequence sequence(sk);
  std::vector<Quat> got(sk.joints.size());
  for (int f = 0; f < clip.motion.frames; ++f) {
    sequence.Next(clip.motion.frame(f), got);
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
      const Quat want = JointRotation(sk, static_cast<int>(j), clip.motion.frame(f));
      ASSERT_TRUE(SameBits(got[j], want)) << "frame " << f << " joint " << sk.joints[j].name;
    }
  }
}

TEST(AnalysisFastPathTest, RotationSequenceEqualsJointRotationOnCorpusClips) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) ExpectSequenceMatchesJointRotation(clip);
}

TEST(AnalysisFastPathTest, RotationSequenceOnSignedZerosAndConstantChannels) {
  // 0.0 == -0.0 but their sines differ in sign, so the sequence compares bits; constant
  // channels and a joint without rotation channels are reused or left at the identity.
  Skeleton sk;
  Joint a;
  a.name = "a";
  a.channels = {ChannelType::kXposition, ChannelType::kZrotation, ChannelType::kXrotation,
                ChannelType::kYrotation};
  sk.joints.push_back(a);
  Joint b;
  b.name = "b";
  b.parent = 0;
  b.depth = 1;
  b.first_channel = 4;
  b.channels = {ChannelType::kYposition};
  sk.joints.push_back(b);
  sk.channel_count = 5;
  Clip clip;
  clip.skeleton = sk;
  clip.motion.frames = 5;
  clip.motion.channels = 5;
  clip.motion.frame_time = 0.1;
  clip.motion.values = {1, 0.0,  10.0, -0.0, 2,  //
                        1, -0.0, 10.0, 0.0,  2,  //
                        1, -0.0, 10.0, 0.0,  3,  //
                        1, 5.0,  10.0, 0.0,  3,  //
                        1, 5.0,  10.0, 0.0,  3};
  ExpectSequenceMatchesJointRotation(clip);
}

TEST(AnalysisFastPathTest, PartialPoseEqualsFullPoseForItsJoints) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) {
    const Skeleton& sk = clip.skeleton;
    // The last joint and one in the middle, with their ancestors.
    const std::vector<int> wanted = {static_cast<int>(sk.joints.size()) - 1,
                                     static_cast<int>(sk.joints.size()) / 2, -1};
    const std::vector<int> joints = WithAncestors(sk, wanted);
    ASSERT_FALSE(joints.empty());
    for (std::size_t i = 1; i < joints.size(); ++i) ASSERT_LT(joints[i - 1], joints[i]);
    for (int j : joints) {
      const int parent = sk.joints[j].parent;
      ASSERT_TRUE(parent < 0 || std::find(joints.begin(), joints.end(), parent) != joints.end());
    }
    WorldPose partial = ComputeWorldPose(clip, 0);
    std::vector<Quat> local(sk.joints.size());
    for (int f = 0; f < clip.motion.frames; f += 7) {
      JointRotations(sk, clip.motion.frame(f), local);
      ComputeWorldPoseOf(sk, clip.motion.frame(f), local, joints, partial);
      const WorldPose full = ComputeWorldPose(clip, f);
      for (int j : joints) {
        ASSERT_TRUE(SameBits(partial.joint_positions[j], full.joint_positions[j]))
            << "frame " << f << " joint " << sk.joints[j].name;
        ASSERT_TRUE(SameBits(partial.joint_rotations[j], full.joint_rotations[j]));
      }
    }
  }
}

// The rotvec amounts as docs/method.md §2 states them, one joint at a time.
Vec3 PlainRotvecAmount(const Clip& clip, int joint) {
  const Motion& m = clip.motion;
  Vec3 v{0, 0, 0};
  Quat prev = JointRotation(clip.skeleton, joint, m.frame(0));
  for (int t = 0; t + 1 < m.frames; ++t) {
    const Quat next = JointRotation(clip.skeleton, joint, m.frame(t + 1));
    const Vec3 r = RotationVectorDegrees(Multiply(Conjugate(prev), next));
    for (int k = 0; k < 3; ++k) v[k] += std::abs(r[k]);
    prev = next;
  }
  return v;
}

TEST(AnalysisFastPathTest, FrameByFrameEnergiesEqualJointByJointSums) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) {
    const EnergyOptions options;
    const std::vector<JointEnergy> got = ComputeJointEnergies(clip, options);
    std::vector<Vec3> amounts;
    for (std::size_t j = 0; j < clip.skeleton.joints.size(); ++j) {
      amounts.push_back(PlainRotvecAmount(clip, static_cast<int>(j)));
    }
    const std::vector<JointEnergy> want = EnergiesFromAmounts(clip, options, amounts);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t j = 0; j < got.size(); ++j) {
      EXPECT_TRUE(SameBits(got[j].per_axis, want[j].per_axis)) << clip.skeleton.joints[j].name;
      EXPECT_TRUE(SameBits(got[j].energy, want[j].energy));
    }
  }
}

// The moving average of SmoothForFeatures written out one channel at a time.
Clip PlainSmooth(const Clip& clip, double half_window_seconds) {
  Clip out = clip.Copy();
  const Motion& m = clip.motion;
  const int h = static_cast<int>(half_window_seconds / m.frame_time + 1e-3);
  if (h < 1 || m.frames < 3) return out;
  std::vector<double> column(m.frames), prefix(m.frames + 1);
  for (const Joint& j : clip.skeleton.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      const int c = j.first_channel + static_cast<int>(k);
      column[0] = m.at(0, c);
      for (int f = 1; f < m.frames; ++f) {
        const double step = m.at(f, c) - m.at(f - 1, c);
        column[f] = column[f - 1] + (IsRotation(j.channels[k]) ? WrapDegrees(step) : step);
      }
      prefix[0] = 0;
      for (int f = 0; f < m.frames; ++f) prefix[f + 1] = prefix[f] + column[f];
      for (int f = 0; f < m.frames; ++f) {
        const int r = std::min({h, f, m.frames - 1 - f});
        out.motion.at(f, c) = (prefix[f + r + 1] - prefix[f - r]) / (2 * r + 1);
      }
    }
  }
  return out;
}

TEST(AnalysisFastPathTest, BlockedSmoothingEqualsChannelByChannel) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) {
    const Clip got = SmoothForFeatures(clip, kFeatureSmoothingSeconds);
    const Clip want = PlainSmooth(clip, kFeatureSmoothingSeconds);
    ASSERT_EQ(got.motion.values.size(), want.motion.values.size());
    EXPECT_EQ(std::memcmp(got.motion.values.data(), want.motion.values.data(),
                          got.motion.values.size() * sizeof(double)),
              0);
  }
}

TEST(AnalysisFastPathTest, FeatureEnergiesEqualTheSmoothedClipsEnergies) {
  MOTIONDB_REQUIRE_CORPUS();
  // ComputeMotionFeatures sums the rotvec energies inside its own frame loop; they must be
  // ComputeJointEnergies of the smoothed clip, slot by slot (motion_features.h kEnergy). The
  // other modes take ComputeJointEnergies itself.
  for (const Clip& clip : SampleClips()) {
    for (EnergyMode mode : {EnergyMode::kRotvec, EnergyMode::kEuler}) {
      EnergyOptions options;
      options.mode = mode;
      const JointMapping mapping = MapSkeleton(clip.skeleton);
      const MotionFeatures features = ComputeMotionFeatures(clip, options, mapping);
      const std::vector<JointEnergy> smoothed =
          ComputeJointEnergies(SmoothForFeatures(clip, kFeatureSmoothingSeconds), options);
      const auto energy = features.group(FeatureGroup::kEnergy);
      const auto& slots = FeatureSlots();
      for (std::size_t s = 0; s < slots.size(); ++s) {
        const auto it = std::find(mapping.canonical.begin(), mapping.canonical.end(), slots[s]);
        for (int a = 0; a < 3; ++a) {
          const double want = it == mapping.canonical.end()
                                  ? 0.0
                                  : smoothed[it - mapping.canonical.begin()].per_axis[a];
          EXPECT_TRUE(SameBits(energy[3 * s + a], want)) << slots[s] << " axis " << a;
        }
      }
    }
  }
}

}  // namespace
}  // namespace motiondb
