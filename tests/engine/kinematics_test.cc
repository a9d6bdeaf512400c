#include "engine/kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "engine/bvh_reader.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

using CT = ChannelType;

Joint MakeJoint(std::string name, int parent, int depth, Vec3 offset, std::vector<CT> channels,
                int first_channel) {
  Joint j;
  j.name = std::move(name);
  j.parent = parent;
  j.depth = depth;
  j.offset = offset;
  j.channels = std::move(channels);
  j.first_channel = first_channel;
  return j;
}

// root r (6 channels), j1 (Zrotation), j2 (Xposition Yrotation) with an End Site.
Skeleton ThreeJointChain() {
  Skeleton s;
  s.joints.push_back(MakeJoint("r", -1, 0, {1, 2, 3},
                               {CT::kXposition, CT::kYposition, CT::kZposition, CT::kZrotation,
                                CT::kXrotation, CT::kYrotation},
                               0));
  s.joints.push_back(MakeJoint("j1", 0, 1, {0, 2, 0}, {CT::kZrotation}, 6));
  s.joints.push_back(MakeJoint("j2", 1, 2, {5, 0.5, 0}, {CT::kXposition, CT::kYrotation}, 7));
  s.joints[2].end_sites.push_back({0, 0, 1});
  s.channel_count = 9;
  return s;
}

void ExpectVec(const Vec3& got, const Vec3& want, double tol, const std::string& what) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], tol) << what << " axis " << k;
}

double Distance(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

double Norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

TEST(KinematicsTest, HandComputedThreeJointChain) {
  const Skeleton s = ThreeJointChain();
  // Root at (10,0,0) turned 90 about z; j1 turned 90 about z; j2 at x = 3 (not 5, not 8),
  // turned 90 about y.
  const double row[] = {10, 0, 0, 90, 0, 0, 90, 3, 90};
  WorldPose pose;
  ComputeWorldPose(s, row, pose);
  ASSERT_EQ(pose.joint_positions.size(), 3u);
  ASSERT_EQ(pose.end_site_positions.size(), 1u);
  // The root's position channels replace its OFFSET (1,2,3).
  ExpectVec(pose.joint_positions[0], {10, 0, 0}, 1e-12, "root");
  // j1 = (10,0,0) + Rz(90) (0,2,0) = (8,0,0).
  ExpectVec(pose.joint_positions[1], {8, 0, 0}, 1e-12, "j1");
  // j2 local = (3, 0.5, 0): Xposition replaces OFFSET x, y keeps the OFFSET. Rz(180) of it.
  ExpectVec(pose.joint_positions[2], {5, -0.5, 0}, 1e-12, "j2");
  // End Site: Rz(180) Ry(90) (0,0,1) = Rz(180) (1,0,0) = (-1,0,0).
  ExpectVec(pose.end_site_positions[0], {4, -0.5, 0}, 1e-12, "end site");
  // j2's world rotation Rz(180) Ry(90) takes its local x axis to Rz(180) (0,0,-1) = (0,0,-1).
  ExpectVec(Rotate(pose.joint_rotations[2], {1, 0, 0}), {0, 0, -1}, 1e-12, "j2 x axis");
}

TEST(KinematicsTest, RestPoseIsTheOffsetsWhereChannelsRepeatThem) {
  Skeleton s = ThreeJointChain();
  const double row[] = {1, 2, 3, 0, 0, 0, 0, 5, 0};
  WorldPose pose;
  ComputeWorldPose(s, row, pose);
  ExpectVec(pose.joint_positions[2], {6, 4.5, 3}, 1e-12, "rest pose");
  ExpectVec(pose.end_site_positions[0], {6, 4.5, 4}, 1e-12, "rest end site");
}

TEST(KinematicsTest, ReusedPoseKeepsItsSize) {
  const Skeleton s = ThreeJointChain();
  const double row[] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  WorldPose pose;
  ComputeWorldPose(s, row, pose);
  const Vec3* data = pose.joint_positions.data();
  ComputeWorldPose(s, row, pose);
  EXPECT_EQ(pose.joint_positions.data(), data);  // no reallocation across frames
}

Clip ClipOf(Skeleton s, std::vector<std::vector<double>> rows) {
  Clip c;
  c.skeleton = std::move(s);
  c.motion.channels = c.skeleton.channel_count;
  c.motion.frames = static_cast<int>(rows.size());
  c.motion.frame_time = 1.0 / 30;
  for (const auto& r : rows) c.motion.values.insert(c.motion.values.end(), r.begin(), r.end());
  return c;
}

TEST(KinematicsTest, MovingRootIsTheTopmostJointWhosePositionsChange) {
  // Root constant, j2 moves: j2 is the moving root.
  Clip c = ClipOf(ThreeJointChain(), {{0, 0, 0, 0, 0, 0, 0, 5, 0}, {0, 0, 0, 5, 0, 0, 0, 6, 0}});
  EXPECT_EQ(MovingRootJoint(c), 2);
  // The root moves too: it is higher.
  c.motion.at(1, 1) = 0.5;
  EXPECT_EQ(MovingRootJoint(c), 0);
  // Nothing moves (rotations do not count): the first root.
  Clip still =
      ClipOf(ThreeJointChain(), {{0, 0, 0, 0, 0, 0, 0, 5, 0}, {0, 0, 0, 9, 9, 9, 9, 5, 9}});
  EXPECT_EQ(MovingRootJoint(still), 0);
  Clip empty;
  EXPECT_EQ(MovingRootJoint(empty), -1);
}

// --- Real corpus -----------------------------------------------------------------------------

TEST(KinematicsCorpusTest, BandaiSkeletonIsNotDoubled) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles("labelled/bandai-namco-1");
  ASSERT_EQ(files.size(), 90u);
  int roots_still = 0;
  for (const auto& path : files) {
    auto clip = ReadBvhFile(path);
    ASSERT_TRUE(clip.ok()) << path << ": " << clip.status().ToString();
    const Skeleton& s = clip->skeleton;
    const int hips = s.FindJoint("Hips"), spine = s.FindJoint("Spine");
    ASSERT_GE(hips, 0);
    ASSERT_GE(spine, 0);
    // joint_Root is constant zero in most clips, so Hips carries the translation; in a few
    // (dash_normal, run_normal) joint_Root itself translates and is the moving root.
    const Joint& root = s.joints[0];
    bool root_still = true;
    for (int f = 0; f < clip->motion.frames; ++f) {
      for (std::size_t k = 0; k < root.channels.size(); ++k) {
        if (IsPosition(root.channels[k]) && clip->motion.at(f, static_cast<int>(k)) != 0) {
          root_still = false;
        }
      }
    }
    EXPECT_EQ(MovingRootJoint(*clip), root_still ? hips : 0) << path;
    roots_still += root_still;
    const double spine_offset = Norm(s.joints[spine].offset);
    WorldPose pose;
    double worst = 0;
    for (int f = 0; f < clip->motion.frames; ++f) {
      ComputeWorldPose(s, clip->motion.frame(f), pose);
      const double d = Distance(pose.joint_positions[spine], pose.joint_positions[hips]);
      worst = std::max(worst, std::fabs(d - spine_offset));
    }
    // The Spine position channels repeat its OFFSET to the file's precision (about 1e-5);
    // adding them to the OFFSET would give twice the length.
    EXPECT_LT(worst, 1e-3) << path << ": |Spine OFFSET| = " << spine_offset;
  }
  EXPECT_EQ(roots_still, 88);
}

TEST(KinematicsCorpusTest, BoneLengthsAreConstantOverFrames) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles();
  ASSERT_EQ(files.size(), testing::CorpusManifestCount());
  int checked_bones = 0, moving_translation_bones = 0;
  for (const auto& path : files) {
    auto clip = ReadBvhFile(path);
    ASSERT_TRUE(clip.ok()) << path << ": " << clip.status().ToString();
    const Skeleton& s = clip->skeleton;
    const Motion& m = clip->motion;
    // A bone's length is constant when its local translation is: no position channels, or
    // position channels that stay at the OFFSET (Bandai, to about 1e-5 of the file's precision).
    std::vector<double> tolerance(s.joints.size(), -1);
    double scale = 0;
    for (const Joint& j : s.joints) scale = std::max(scale, Norm(j.offset));
    for (std::size_t i = 0; i < s.joints.size(); ++i) {
      const Joint& j = s.joints[i];
      if (j.parent < 0) continue;
      double drift = 0;
      for (std::size_t k = 0; k < j.channels.size(); ++k) {
        if (!IsPosition(j.channels[k])) continue;
        for (int f = 0; f < m.frames; ++f) {
          drift = std::max(drift, std::fabs(m.at(f, j.first_channel + static_cast<int>(k)) -
                                            j.offset[AxisOf(j.channels[k])]));
        }
      }
      if (drift <= 1e-3 * std::max(1.0, scale)) {
        tolerance[i] = 2 * std::sqrt(3.0) * drift + 1e-9 * std::max(1.0, scale);
      } else {
        ++moving_translation_bones;
      }
    }
    WorldPose pose;
    std::vector<double> lo(s.joints.size(), 1e300), hi(s.joints.size(), -1e300);
    for (int f = 0; f < m.frames; ++f) {
      ComputeWorldPose(s, m.frame(f), pose);
      for (std::size_t i = 0; i < s.joints.size(); ++i) {
        if (tolerance[i] < 0) continue;
        const double d =
            Distance(pose.joint_positions[i], pose.joint_positions[s.joints[i].parent]);
        lo[i] = std::min(lo[i], d);
        hi[i] = std::max(hi[i], d);
      }
    }
    for (std::size_t i = 0; i < s.joints.size(); ++i) {
      if (tolerance[i] < 0 || m.frames == 0) continue;
      ++checked_bones;
      EXPECT_LE(hi[i] - lo[i], tolerance[i]) << path << " joint " << s.joints[i].name;
      EXPECT_NEAR(hi[i], Norm(s.joints[i].offset), tolerance[i]) << path << " " << s.joints[i].name;
    }
  }
  std::printf("bones checked: %d, bones whose translation channels move: %d\n", checked_bones,
              moving_translation_bones);
  EXPECT_GT(checked_bones, 2500);
  RecordProperty("checked_bones", checked_bones);
  RecordProperty("bones_with_moving_translation", moving_translation_bones);
}

}  // namespace
}  // namespace motiondb
