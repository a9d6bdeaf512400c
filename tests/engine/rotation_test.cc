#include "engine/rotation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace motiondb {
namespace {

TEST(RotationTest, AxisAngleRotatesAboutTheRightAxis) {
  const Vec3 v = Rotate(AxisAngleDegrees(2, 90), {1, 0, 0});  // about z: x -> y
  EXPECT_NEAR(v[0], 0, 1e-12);
  EXPECT_NEAR(v[1], 1, 1e-12);
  EXPECT_NEAR(v[2], 0, 1e-12);
}

TEST(RotationTest, ChannelsComposeInFileOrder) {
  // CHANNELS Zrotation Xrotation: R = Rz(90) * Rx(90). Applied to y: Rx takes y to z, Rz keeps z.
  Skeleton s;
  Joint j;
  j.name = "a";
  j.channels = {ChannelType::kZrotation, ChannelType::kXrotation};
  s.joints.push_back(j);
  s.channel_count = 2;
  const double row[] = {90, 90};
  const Vec3 v = Rotate(JointRotation(s, 0, row), {0, 1, 0});
  EXPECT_NEAR(v[0], 0, 1e-12);
  EXPECT_NEAR(v[1], 0, 1e-12);
  EXPECT_NEAR(v[2], 1, 1e-12);
}

TEST(RotationTest, RotationVectorTakesTheShortArc) {
  const Vec3 r = RotationVectorDegrees(AxisAngleDegrees(1, 350));  // = -10 about y
  EXPECT_NEAR(r[0], 0, 1e-9);
  EXPECT_NEAR(r[1], -10, 1e-9);
  EXPECT_NEAR(r[2], 0, 1e-9);
  const Vec3 small = RotationVectorDegrees(AxisAngleDegrees(0, 1e-7));
  EXPECT_NEAR(small[0], 1e-7, 1e-15);
}

TEST(RotationTest, WrapDegreesIntoHalfOpenRange) {
  EXPECT_DOUBLE_EQ(WrapDegrees(180), 180);
  EXPECT_DOUBLE_EQ(WrapDegrees(-180), 180);
  EXPECT_DOUBLE_EQ(WrapDegrees(190), -170);
  EXPECT_DOUBLE_EQ(WrapDegrees(-190), 170);
  EXPECT_DOUBLE_EQ(WrapDegrees(720 + 5), 5);
}

}  // namespace
}  // namespace motiondb
