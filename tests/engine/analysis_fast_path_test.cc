// The analysis' fast paths (each joint's rotation and step computed a block of frames at a time
// in SIMD lanes, forward kinematics of the joints the features read only, smoothing in one pass)
// against the plain computation: within the stated tolerances (rotation.h RotationBlocks) where
// the SIMD math rounds differently, bit for bit where the same numbers are only shared, on real
// corpus clips and on the edge cases (a -0.0 channel, constant channels, joints without
// rotation channels, angles of many turns). The smoothed motion read a range of frames at a
// time (smoothed_motion.h) gives the whole smoothed clip's bits, whatever the ranges.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>

#include "engine/bvh_reader.h"
#include "engine/energy.h"
#include "engine/kinematics.h"
#include "engine/motion_features.h"
#include "engine/pose_blocks.h"
#include "engine/rotation.h"
#include "engine/signature.h"
#include "engine/smoothed_motion.h"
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
        "variety/games105_mixamo_65joint_xyz.bvh",
        // Position channels on every joint.
        "variety/geno_bind_6ch_all_joints.bvh"}) {
    Result<Clip> c = ReadBvhFile(dir / name);
    EXPECT_TRUE(c.ok()) << name << ": " << c.status().ToString();
    if (c.ok()) clips.push_back(std::move(c).value());
  }
  return clips;
}

// Within the stated bounds of RotationBlocks (rotation.h): Highway's sin, cos and atan are
// within 3 ULP, so a quaternion component is within a few 1e-16 of JointRotation's and a
// step's rotation vector within a few 1e-14 degrees of RotationVectorDegrees of the scalar
// quaternions (what their own rounding allows). Measured on the corpus clips below (AVX-512
// and AVX2 targets): at most 6.7e-16 and 6.5e-14 degrees. The bounds leave a margin of 15.
constexpr double kQuatTolerance = 1e-14;
double StepTolerance(const Vec3& want) {
  return 1e-12 *
         std::max(1.0, std::sqrt(want[0] * want[0] + want[1] * want[1] + want[2] * want[2]));
}

// The plain form: every joint's rotation from JointRotation, the step from
// RotationVectorDegrees of the previous frame's, in every frame.
void ExpectBlocksMatchJointRotation(const Clip& clip) {
  const Skeleton& sk = clip.skeleton;
  RotationBlocks blocks(sk, clip.motion);
  // The reference on angles reduced by whole turns of the half angle (fmod is exact), as
  // RotationBlocks reduces them: JointRotation converts 1e9 degrees to radians first, which
  // alone rounds by ~1e-9 radians.
  Motion reduced = clip.motion;
  for (const Joint& j : sk.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      if (!IsRotation(j.channels[k])) continue;
      for (int f = 0; f < reduced.frames; ++f) {
        double& v = reduced.at(f, j.first_channel + static_cast<int>(k));
        v = std::fmod(v, 720.0);
      }
    }
  }
  std::vector<Quat> previous(sk.joints.size());
  for (int b = 0; b < blocks.block_count(); ++b) {
    blocks.Compute(b);
    ASSERT_EQ(blocks.first_frame(), b * RotationBlocks::kFrames);
    for (int i = 0; i < blocks.frame_count(); ++i) {
      const int f = blocks.first_frame() + i;
      for (std::size_t j = 0; j < sk.joints.size(); ++j) {
        const int joint = static_cast<int>(j);
        const Quat want = JointRotation(sk, joint, reduced.frame(f));
        const Quat got = blocks.rotation(joint, i);
        ASSERT_NEAR(got.w, want.w, kQuatTolerance)
            << "frame " << f << " joint " << sk.joints[j].name;
        ASSERT_NEAR(got.x, want.x, kQuatTolerance)
            << "frame " << f << " joint " << sk.joints[j].name;
        ASSERT_NEAR(got.y, want.y, kQuatTolerance)
            << "frame " << f << " joint " << sk.joints[j].name;
        ASSERT_NEAR(got.z, want.z, kQuatTolerance)
            << "frame " << f << " joint " << sk.joints[j].name;
        const Vec3 step =
            f == 0 ? Vec3{0, 0, 0} : RotationVectorDegrees(Multiply(Conjugate(previous[j]), want));
        const Vec3 got_step = blocks.step(joint, i);
        for (int k = 0; k < 3; ++k) {
          ASSERT_NEAR(got_step[k], step[k], StepTolerance(step))
              << "frame " << f << " joint " << sk.joints[j].name << " axis " << k;
        }
        const double angle = std::sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]);
        ASSERT_NEAR(blocks.step_angle(joint, i), angle, StepTolerance(step));
        previous[j] = want;
      }
    }
  }
}

TEST(AnalysisFastPathTest, RotationBlocksAgreeWithJointRotationOnCorpusClips) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) ExpectBlocksMatchJointRotation(clip);
}

// Two clips' worth of edge cases: signed zeros (their sines differ in sign), constant channels
// and a joint without rotation channels (steps exactly 0), angles of many turns up to the
// numeric limit (reduced exactly before sin/cos), and a clip longer than one block.
Clip EdgeCaseClip(int frames) {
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
  Joint c;
  c.name = "c";
  c.parent = 0;
  c.depth = 1;
  c.first_channel = 5;
  c.channels = {ChannelType::kYrotation};
  sk.joints.push_back(c);
  sk.channel_count = 6;
  Clip clip;
  clip.skeleton = sk;
  clip.motion.frames = frames;
  clip.motion.channels = 6;
  clip.motion.frame_time = 0.1;
  const double zrot[] = {0.0, -0.0, -0.0, 5.0, 5.0, 1e9, -1e9, 720.0 * 1e5 + 30, 180, -180};
  for (int f = 0; f < frames; ++f) {
    const double row[] = {1, zrot[f % 10], 10.0, f % 3 == 0 ? -0.0 : 0.0, 2.0 + f / 4, 33.0};
    clip.motion.values.insert(clip.motion.values.end(), std::begin(row), std::end(row));
  }
  return clip;
}

TEST(AnalysisFastPathTest, RotationBlocksOnEdgeCases) {
  for (int frames : {1, 5, RotationBlocks::kFrames, RotationBlocks::kFrames + 3}) {
    const Clip clip = EdgeCaseClip(frames);
    ExpectBlocksMatchJointRotation(clip);
    RotationBlocks blocks(clip.skeleton, clip.motion);
    for (int b = 0; b < blocks.block_count(); ++b) {
      blocks.Compute(b);
      for (int i = 0; i < blocks.frame_count(); ++i) {
        const int f = blocks.first_frame() + i;
        // b has no rotation channel, c's never changes: identity or constant, steps exactly 0.
        EXPECT_EQ(blocks.rotation(1, i).w, 1.0);
        for (int joint : {1, 2}) {
          EXPECT_EQ(blocks.step(joint, i), (Vec3{0, 0, 0})) << "frame " << f;
          EXPECT_EQ(blocks.step_angle(joint, i), 0.0);
        }
        // a is the same in frames 1 and 2 (-0.0, 10, +-0.0) and 3 and 4: exactly 0 as well.
        if (f == 0 || f % 10 == 2 || f % 10 == 4) {
          EXPECT_EQ(blocks.step(0, i), (Vec3{0, 0, 0})) << "frame " << f;
        }
      }
    }
  }
}

TEST(AnalysisFastPathTest, RotationBlocksDoNotDependOnTheOrderOfBlocks) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) {
    RotationBlocks forward(clip.skeleton, clip.motion), backward(clip.skeleton, clip.motion);
    const int n = forward.block_count();
    std::vector<std::vector<double>> seen(n);
    for (int b = 0; b < n; ++b) {
      forward.Compute(b);
      for (std::size_t j = 0; j < clip.skeleton.joints.size(); ++j) {
        const int joint = static_cast<int>(j);
        for (int i = 0; i < forward.frame_count(); ++i) {
          const Quat q = forward.rotation(joint, i);
          const Vec3 s = forward.step(joint, i);
          seen[b].insert(seen[b].end(), {q.w, q.x, q.y, q.z, s[0], s[1], s[2]});
        }
        const Vec3& a = forward.step_amount(joint);
        seen[b].insert(seen[b].end(), a.begin(), a.end());
      }
    }
    for (int b = n - 1; b >= 0; --b) {
      backward.Compute(b);
      std::vector<double> again;
      for (std::size_t j = 0; j < clip.skeleton.joints.size(); ++j) {
        const int joint = static_cast<int>(j);
        for (int i = 0; i < backward.frame_count(); ++i) {
          const Quat q = backward.rotation(joint, i);
          const Vec3 s = backward.step(joint, i);
          again.insert(again.end(), {q.w, q.x, q.y, q.z, s[0], s[1], s[2]});
        }
        const Vec3& a = backward.step_amount(joint);
        again.insert(again.end(), a.begin(), a.end());
      }
      ASSERT_EQ(again.size(), seen[b].size());
      EXPECT_EQ(std::memcmp(again.data(), seen[b].data(), again.size() * sizeof(double)), 0)
          << "block " << b;
    }
  }
}

TEST(AnalysisFastPathTest, PoseBlocksPlaceTheirJointsAsTheFullPoseDoes) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) {
    const Skeleton& sk = clip.skeleton;
    const int n = static_cast<int>(sk.joints.size());
    std::vector<int> every(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) every[static_cast<std::size_t>(j)] = j;
    // Every joint, and the last and a middle one (the constructor adds their ancestors).
    for (const std::vector<int>& wanted : {every, std::vector<int>{n - 1, n / 2, -1}}) {
      RotationBlocks rotations(sk, clip.motion);
      PoseBlocks poses(sk, wanted);
      const std::vector<int> joints = WithAncestors(sk, wanted);
      std::vector<Quat> local(sk.joints.size());
      WorldPose full;
      for (int b = 0; b < rotations.block_count(); ++b) {
        rotations.Compute(b);
        poses.Compute(rotations);
        for (int i = 0; i < rotations.frame_count(); ++i) {
          // The reference is the scalar pose from the same (lane-computed) local rotations.
          rotations.Rotations(i, local);
          ComputeWorldPose(sk, rotations.row(i), local, full);
          for (int j : joints) {
            ASSERT_TRUE(SameBits(poses.position(j, i), full.joint_positions[j]))
                << "frame " << rotations.first_frame() + i << " joint " << sk.joints[j].name;
          }
        }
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
      // Sums of a few thousand steps, each within its tolerance: relative 1e-9.
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(got[j].per_axis[k], want[j].per_axis[k], 1e-9 * (1 + want[j].per_axis[k]))
            << clip.skeleton.joints[j].name;
      }
      EXPECT_NEAR(got[j].energy, want[j].energy, 1e-9 * (1 + want[j].energy));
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

TEST(AnalysisFastPathTest, OnePassSmoothingEqualsChannelByChannel) {
  MOTIONDB_REQUIRE_CORPUS();
  // SmoothForFeatures sums each window directly (and unwraps by whole turns); the plain form
  // subtracts running sums, which round differently: equal within 1e-9 of the values' scale.
  for (const Clip& clip : SampleClips()) {
    for (double half_window : {kFeatureSmoothingSeconds, 0.05, 0.1}) {
      const Clip got = SmoothForFeatures(clip, half_window);
      const Clip want = PlainSmooth(clip, half_window);
      ASSERT_EQ(got.motion.values.size(), want.motion.values.size());
      for (std::size_t i = 0; i < got.motion.values.size(); ++i) {
        ASSERT_NEAR(got.motion.values[i], want.motion.values[i],
                    1e-9 * (1 + std::abs(want.motion.values[i])))
            << "value " << i << ", half window " << half_window;
      }
    }
  }
}

// SmoothForFeatures' arithmetic written out plainly, one channel at a time: a rotation
// channel's value plus 360 x the whole turns WrapDegrees took off its steps so far, then each
// window summed in frame order and divided by its length. The bits every way of reading the
// smoothed motion must give, whatever the range asked for.
Motion ExactSmooth(const Clip& clip, double half_window_seconds) {
  const Motion& m = clip.motion;
  Motion out = m;
  const int h = static_cast<int>(half_window_seconds / m.frame_time + 1e-3);
  if (h < 1 || m.frames < 3) return out;
  std::vector<double> unwrapped(m.frames);
  for (const Joint& j : clip.skeleton.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      const int c = j.first_channel + static_cast<int>(k);
      double turns = 0;
      for (int f = 0; f < m.frames; ++f) {
        const double step = f > 0 ? m.at(f, c) - m.at(f - 1, c) : 0.0;
        if (IsRotation(j.channels[k]) && !(step > -180.0 && step <= 180.0)) {
          turns += 360.0 * std::round((WrapDegrees(step) - step) / 360.0);
        }
        unwrapped[f] = m.at(f, c) + turns;
      }
      for (int f = 0; f < m.frames; ++f) {
        const int r = std::min({h, f, m.frames - 1 - f});
        double sum = unwrapped[f - r];
        for (int i = f - r + 1; i <= f + r; ++i) sum += unwrapped[i];
        out.at(f, c) = sum / (2 * r + 1);
      }
    }
  }
  return out;
}

// Clips whose rotation channels wrap: the edge cases (1e9 degrees, many turns, +-180) and a
// channel that spins at 7 turns a second, at 120 fps so that the window is +-4 frames.
std::vector<Clip> TurningClips() {
  std::vector<Clip> clips;
  clips.push_back(EdgeCaseClip(300));
  Clip spin = EdgeCaseClip(500);
  spin.motion.frame_time = 1.0 / 120;
  for (int f = 0; f < spin.motion.frames; ++f) spin.motion.at(f, 3) = std::fmod(21.0 * f, 360.0);
  clips.push_back(std::move(spin));
  return clips;
}

bool SameRows(const double* a, const double* b, std::size_t n) {
  return std::memcmp(a, b, n * sizeof(double)) == 0;
}

// Every range of rows a reader may ask for, in any order, with one cursor: the exact rows.
void ExpectWindowedRowsExact(const Clip& clip, double half_window, const std::string& what) {
  const Motion want = ExactSmooth(clip, half_window);
  const SmoothedMotion smoothed(clip.skeleton, clip.motion, half_window);
  const Motion& m = clip.motion;
  const std::size_t channels = static_cast<std::size_t>(m.channels);
  for (const Parallelism& parallel : {Parallelism{}, Parallelism{3, 512, 16}}) {
    const Clip whole = SmoothForFeatures(clip, half_window, parallel);
    ASSERT_TRUE(SameRows(whole.motion.values.data(), want.values.data(), want.values.size()))
        << what << " threads " << parallel.threads;
  }
  SmoothedMotion::Cursor cursor = smoothed.Start();
  std::vector<double> rows;
  for (int size : {1, 5, RotationBlocks::kFrames + 1}) {
    std::vector<int> firsts;
    for (int f = 0; f < m.frames; f += size) firsts.push_back(f);
    // Forward, then backward (the cursor goes back over the turns), then scattered.
    std::vector<int> order = firsts;
    order.insert(order.end(), firsts.rbegin(), firsts.rend());
    for (std::size_t i = 0; i < firsts.size(); ++i) {
      order.push_back(firsts[(i * 7919 + firsts.size() / 2) % firsts.size()]);
    }
    for (int first : order) {
      const int count = std::min(size, m.frames - first);
      rows.assign(static_cast<std::size_t>(count) * channels, -1.0);
      smoothed.Rows(first, count, cursor, rows.data());
      ASSERT_TRUE(SameRows(rows.data(), want.frame(first).data(), rows.size()))
          << what << ": rows " << first << " + " << count;
    }
  }
  SmoothedMotion::Cursor position_cursor = smoothed.Start();
  for (const Joint& j : clip.skeleton.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      if (IsRotation(j.channels[k])) continue;
      const int c = j.first_channel + static_cast<int>(k);
      for (int f = 0; f < m.frames; ++f) {
        ASSERT_TRUE(SameBits(smoothed.PositionValue(f, c, position_cursor), want.at(f, c)))
            << what << ": frame " << f << " channel " << c;
      }
    }
  }
}

TEST(AnalysisFastPathTest, WindowedSmoothingGivesTheExactRowsInAnyRange) {
  for (const Clip& clip : TurningClips()) {
    for (double half_window : {kFeatureSmoothingSeconds, 0.1, 0.35}) {
      ExpectWindowedRowsExact(clip, half_window, "turning clip");
    }
  }
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) {
    for (double half_window : {kFeatureSmoothingSeconds, 0.05}) {
      ExpectWindowedRowsExact(clip, half_window, "corpus clip");
    }
  }
}

// RotationBlocks of a SmoothedMotion (what ComputeMotionFeatures reads) against those of the
// whole smoothed clip: the same rows, rotations, steps and amounts, bit for bit, with helper
// threads or without and in any order of blocks. Blocks of only some joints give those joints'
// numbers and the identity for the others; LaneJointRotations gives any row's rotations.
void ExpectBlocksOfSmoothedRowsExact(const Clip& clip) {
  const Skeleton& sk = clip.skeleton;
  const Clip whole = SmoothForFeatures(clip, kFeatureSmoothingSeconds);
  const SmoothedMotion smoothed(sk, clip.motion, kFeatureSmoothingSeconds);
  RotationBlocks want(sk, whole.motion);
  RotationBlocks serial(sk, smoothed), threaded(sk, smoothed, Parallelism{3, 512, 16});
  std::vector<int> some = {-1};
  for (int j = 1; j < static_cast<int>(sk.joints.size()); j += 3) some.push_back(j);
  RotationBlocks partial(sk, smoothed, Parallelism{3, 512, 16}, some);
  std::vector<Quat> lanes(sk.joints.size());
  const int n = want.block_count();
  std::vector<int> order;
  for (int b = 0; b < n; ++b) order.push_back(b);
  for (int b = n - 1; b >= 0; b -= 3) order.push_back(b);
  for (int b : order) {
    want.Compute(b);
    for (RotationBlocks* got : {&serial, &threaded}) {
      got->Compute(b);
      ASSERT_EQ(got->frame_count(), want.frame_count());
      for (int i = -1; i < got->frame_count(); ++i) {
        ASSERT_TRUE(SameRows(got->row(i).data(), want.row(i).data(), want.row(i).size()))
            << "block " << b << " row " << i;
        ASSERT_TRUE(
            SameRows(want.row(i).data(),
                     whole.motion.frame(std::max(0, b * RotationBlocks::kFrames + i)).data(),
                     want.row(i).size()));
      }
      for (std::size_t j = 0; j < sk.joints.size(); ++j) {
        const int joint = static_cast<int>(j);
        ASSERT_TRUE(SameBits(got->step_amount(joint), want.step_amount(joint)))
            << "block " << b << " joint " << j;
        for (int i = 0; i < got->frame_count(); ++i) {
          ASSERT_TRUE(SameBits(got->rotation(joint, i), want.rotation(joint, i)));
          ASSERT_TRUE(SameBits(got->step(joint, i), want.step(joint, i)));
          ASSERT_TRUE(SameBits(got->step_angle(joint, i), want.step_angle(joint, i)));
        }
      }
    }
    partial.Compute(b);
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
      const int joint = static_cast<int>(j);
      const bool in = std::find(some.begin(), some.end(), joint) != some.end();
      const Vec3 zero{0, 0, 0};
      ASSERT_TRUE(SameBits(partial.step_amount(joint), in ? want.step_amount(joint) : zero))
          << "block " << b << " joint " << j;
      for (int i = 0; i < partial.frame_count(); ++i) {
        ASSERT_TRUE(SameBits(partial.rotation(joint, i), in ? want.rotation(joint, i) : Quat{}));
        ASSERT_TRUE(SameBits(partial.step(joint, i), in ? want.step(joint, i) : zero));
        ASSERT_TRUE(SameBits(partial.step_angle(joint, i), in ? want.step_angle(joint, i) : 0.0));
      }
    }
    for (int i = 0; i < want.frame_count(); i += 5) {
      LaneJointRotations(sk, want.row(i), lanes);
      for (std::size_t j = 0; j < sk.joints.size(); ++j) {
        ASSERT_TRUE(SameBits(lanes[j], want.rotation(static_cast<int>(j), i)))
            << "block " << b << " frame " << i << " joint " << j;
      }
    }
  }
}

TEST(AnalysisFastPathTest, RotationBlocksOfSmoothedRowsEqualThoseOfTheSmoothedClip) {
  for (const Clip& clip : TurningClips()) ExpectBlocksOfSmoothedRowsExact(clip);
  MOTIONDB_REQUIRE_CORPUS();
  for (const Clip& clip : SampleClips()) ExpectBlocksOfSmoothedRowsExact(clip);
}

TEST(AnalysisFastPathTest, FeatureEnergiesEqualTheSmoothedClipsEnergies) {
  MOTIONDB_REQUIRE_CORPUS();
  // ComputeMotionFeatures sums the energies inside its own frame loop, over the smoothed rows a
  // block at a time; they must be ComputeJointEnergies of the whole smoothed clip, slot by slot
  // (motion_features.h kEnergy), in every mode.
  for (const Clip& clip : SampleClips()) {
    for (EnergyMode mode : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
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
