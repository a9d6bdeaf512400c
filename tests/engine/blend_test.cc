#include "engine/blend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "engine/kinematics.h"
#include "engine/rotation.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

using CT = ChannelType;
constexpr double kDt = 1.0 / 30;

// A Bandai-like skeleton: Root (6 channels, constant zero in most clips), Hips (6 channels,
// carries the translation), Spine (3 rotations) with an End Site.
Skeleton ThreeJointSkeleton() {
  const std::vector<CT> six = {CT::kXposition, CT::kYposition, CT::kZposition,
                               CT::kZrotation, CT::kXrotation, CT::kYrotation};
  Skeleton s;
  Joint root;
  root.name = "Root";
  root.channels = six;
  Joint hips;
  hips.name = "Hips";
  hips.parent = 0;
  hips.depth = 1;
  hips.offset = {0, 90, 0};
  hips.channels = six;
  hips.first_channel = 6;
  Joint spine;
  spine.name = "Spine";
  spine.parent = 1;
  spine.depth = 2;
  spine.offset = {15, 0, 0};
  spine.channels = {CT::kZrotation, CT::kXrotation, CT::kYrotation};
  spine.first_channel = 12;
  spine.end_sites.push_back({10, 0, 0});
  s.joints = {root, hips, spine};
  s.channel_count = 15;
  return s;
}

Clip MakeClip(const Skeleton& s, int frames, const std::function<double(int, int)>& value,
              double dt = kDt) {
  Clip c;
  c.skeleton = s;
  c.motion.frames = frames;
  c.motion.channels = s.channel_count;
  c.motion.frame_time = dt;
  c.motion.values.resize(static_cast<std::size_t>(frames) * s.channel_count);
  for (int f = 0; f < frames; ++f) {
    for (int ch = 0; ch < s.channel_count; ++ch) c.motion.at(f, ch) = value(f, ch);
  }
  return c;
}

// Smooth, distinct curves that stay far from +-180 (no unwrapping is involved).
double CurveA(int f, int ch) {
  if (ch < 6) return 0;  // Root still
  return 20 * std::sin(0.11 * f + ch) + 3 * ch + 0.5 * f * (ch == 6);
}
double CurveB(int f, int ch) {
  if (ch < 6) return 0;
  return 30 * std::cos(0.07 * f + 2 * ch) - 2 * ch + 0.8 * f * (ch == 6);
}

// docs/method.md §5 for one channel, written from the text: the value of the output at frame f of
// the window [t1, t2], from the clips as given (no unwrapping, no alignment).
double FormulaValue(const Clip& a, const Clip& b, const BlendOptions& o, int f, int ch) {
  const int na = o.before, nb = o.after, t0 = o.cut_a, t1 = t0 - na, t2 = t0 + nb;
  auto C1 = [&](int g) { return a.motion.at(g, ch); };
  auto C2 = [&](int g) { return b.motion.at(o.cut_b + g - t0, ch); };
  const double CP1 = C1(t1), P1 = C1(t0), P2 = C2(t0), CP2 = C2(t2);
  auto h00 = [](double s) { return 2 * s * s * s - 3 * s * s + 1; };
  auto h10 = [](double s) { return s * s * s - 2 * s * s + s; };
  auto h11 = [](double s) { return s * s * s - s * s; };
  auto h01 = [](double s) { return -2 * s * s * s + 3 * s * s; };
  auto HA = [&](double s) {
    return CP1 * h00(s) + (P1 - CP1) / na * h10(s) + (CP2 - P2) / na * h11(s) + P2 * h01(s);
  };
  auto HB = [&](double s) {
    return P1 * h00(s) + (P1 - CP1) / nb * h10(s) + (CP2 - P2) / nb * h11(s) + CP2 * h01(s);
  };
  if (f <= t0) {
    const double t = double(f - t1) / (2 * na);
    return t * HA(double(f - t1) / na) + (1 - t) * C1(f);
  }
  const double t = 0.5 + double(f - t0) / (2 * nb);
  return (1 - t) * HB(double(f - t0) / nb) + t * C2(f);
}

BlendOptions Options(int cut_a, int cut_b, int before, int after, bool align) {
  BlendOptions o;
  o.cut_a = cut_a;
  o.cut_b = cut_b;
  o.before = before;
  o.after = after;
  o.align_root = align;
  return o;
}

// --- The formulas ----------------------------------------------------------------------------

TEST(BlendTest, HandComputedWindowOneChannel) {
  Skeleton s;
  Joint j;
  j.name = "root";
  j.channels = {CT::kXposition};
  s.joints.push_back(j);
  s.channel_count = 1;
  const std::vector<double> av = {7, 7, 0, 2, 4}, bv = {99, 8, 9, 10, 11, 12};
  const Clip a = MakeClip(s, 5, [&](int f, int) { return av[f]; });
  const Clip b = MakeClip(s, 6, [&](int f, int) { return bv[f]; });
  // t1 = 2, t0 = 4, t2 = 6. CP1 = 0, P1 = 4, P2 = 8, CP2 = 10. At s = 1/2: h00 = h01 = 1/2,
  // h10 = 1/8, h11 = -1/8. HA = 0 + 2/8 - 1/8 + 4 = 4.125, out(3) = 1/4 4.125 + 3/4 2;
  // HB = 2 + 2/8 - 1/8 + 5 = 7.125, out(5) = 1/4 7.125 + 3/4 9.
  auto r = Blend(a, b, Options(4, 1, 2, 2, /*align=*/false));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const std::vector<double> want = {7, 7, 0, 2.53125, 6, 8.53125, 10, 11, 12};
  ASSERT_EQ(r->clip.motion.frames, 9);
  for (int f = 0; f < 9; ++f) EXPECT_NEAR(r->clip.motion.at(f, 0), want[f], 1e-12) << f;
  EXPECT_EQ(r->t1, 2);
  EXPECT_EQ(r->t0, 4);
  EXPECT_EQ(r->t2, 6);

  // Aligned, B moves by A(4) - B(1) = -4: C2 = 4 5 6, HA = 2/8 - 1/8 + 2 = 2.125,
  // HB = 2 + 2/8 - 1/8 + 3 = 5.125.
  auto aligned = Blend(a, b, Options(4, 1, 2, 2, /*align=*/true));
  ASSERT_TRUE(aligned.ok()) << aligned.status().ToString();
  const std::vector<double> want_aligned = {7, 7, 0, 2.03125, 4, 5.03125, 6, 7, 8};
  for (int f = 0; f < 9; ++f) {
    EXPECT_NEAR(aligned->clip.motion.at(f, 0), want_aligned[f], 1e-12) << f;
  }
  EXPECT_EQ(aligned->root_joint, 0);
  EXPECT_DOUBLE_EQ(aligned->root_offset[0], -4);
}

TEST(BlendTest, PointByPointAgainstTheFormulas) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 60, CurveA);
  const Clip b = MakeClip(s, 50, CurveB);
  struct Case {
    int cut_a, cut_b, before, after;
  };
  for (const Case c : {Case{30, 10, 10, 10}, Case{1, 0, 1, 1}, Case{59, 0, 59, 49},
                       Case{20, 35, 7, 3}, Case{45, 5, 4, 12}}) {
    const BlendOptions o = Options(c.cut_a, c.cut_b, c.before, c.after, false);
    auto r = Blend(a, b, o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const Motion& m = r->clip.motion;
    const int t0 = c.cut_a, t1 = t0 - c.before, t2 = t0 + c.after;
    ASSERT_EQ(m.frames, c.cut_a + b.motion.frames - c.cut_b);
    ASSERT_EQ(m.channels, s.channel_count);
    EXPECT_EQ(m.frame_time, kDt);
    for (int ch = 0; ch < s.channel_count; ++ch) {
      for (int f = 0; f < t1; ++f) ASSERT_EQ(m.at(f, ch), a.motion.at(f, ch));
      for (int f = t1; f <= t2; ++f) {
        ASSERT_NEAR(m.at(f, ch), FormulaValue(a, b, o, f, ch), 1e-9) << "frame " << f;
      }
      for (int f = t2 + 1; f < m.frames; ++f) {
        ASSERT_EQ(m.at(f, ch), b.motion.at(c.cut_b + f - t0, ch));
      }
      // The three fixed points of the window.
      EXPECT_NEAR(m.at(t1, ch), a.motion.at(t1, ch), 1e-9);
      EXPECT_NEAR(m.at(t0, ch), (a.motion.at(t0, ch) + b.motion.at(c.cut_b, ch)) / 2, 1e-9);
      EXPECT_NEAR(m.at(t2, ch), b.motion.at(c.cut_b + c.after, ch), 1e-9);
    }
  }
}

TEST(BlendTest, OutputFrameCountAndWindow) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 40, CurveA);
  const Clip b = MakeClip(s, 25, CurveB);
  auto r = Blend(a, b, Options(30, 4, 6, 8, true));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->clip.motion.frames, 30 + 25 - 4);
  EXPECT_EQ(r->clip.motion.values.size(), std::size_t(51) * 15);
  EXPECT_EQ(r->t1, 24);
  EXPECT_EQ(r->t0, 30);
  EXPECT_EQ(r->t2, 38);
  EXPECT_EQ(r->clip.skeleton.joints.size(), 3u);
}

TEST(BlendTest, BlendIntoReusesTheOutputAndMatchesBlend) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 60, CurveA);
  const Clip b = MakeClip(s, 50, CurveB);
  const Clip b2 = MakeClip(s, 50, [](int f, int ch) { return CurveB(f + 3, ch) + 1; });
  const BlendOptions o = Options(30, 10, 10, 10, true);
  BlendResult out;
  ASSERT_TRUE(BlendInto(a, b2, o, out).ok());
  const double* data = out.clip.motion.values.data();
  ASSERT_TRUE(BlendInto(a, b, o, out).ok());
  EXPECT_EQ(out.clip.motion.values.data(), data);  // same size: the memory is reused
  auto fresh = Blend(a, b, o);
  ASSERT_TRUE(fresh.ok());
  EXPECT_EQ(out.clip.motion.values, fresh->clip.motion.values);  // no value of b2 is left
  EXPECT_EQ(out.quality.blend_peak, fresh->quality.blend_peak);
  EXPECT_EQ(out.quality.cut_peak, fresh->quality.cut_peak);
  EXPECT_EQ(out.root_offset, fresh->root_offset);
  // A refused blend leaves the output as it was.
  const std::vector<double> before = out.clip.motion.values;
  EXPECT_FALSE(BlendInto(a, b, Options(30, 45, 10, 10, true), out).ok());
  EXPECT_EQ(out.clip.motion.values, before);
  EXPECT_EQ(out.t0, 30);
}

// --- Unwrapping ------------------------------------------------------------------------------

TEST(BlendTest, RotationCrossingPlusMinus180DoesNotJump) {
  const Skeleton s = ThreeJointSkeleton();
  const int spine_z = 12;
  // The true curves are continuous lines; the files store them wrapped into (-180, 180].
  auto true_a = [](int f) { return 150.0 + 3 * f; };  // crosses 180 at f = 10
  auto true_b = [](int f) { return 200.0 + 2 * f; };  // stored as -160 + 2f: crosses later
  const Clip a = MakeClip(
      s, 30, [&](int f, int ch) { return ch == spine_z ? WrapDegrees(true_a(f)) : CurveA(f, ch); });
  const Clip b = MakeClip(s, 120, [&](int f, int ch) {
    return ch == spine_z ? WrapDegrees(true_b(f)) : CurveB(f, ch);
  });
  const BlendOptions o = Options(15, 3, 8, 6, false);
  auto r = Blend(a, b, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  // Expected: the formulas on the true curves (B within 180 of A at t0 already).
  const Clip ta = MakeClip(s, 30, [&](int f, int ch) { return ch == spine_z ? true_a(f) : 0; });
  const Clip tb = MakeClip(s, 120, [&](int f, int ch) { return ch == spine_z ? true_b(f) : 0; });
  const Motion& m = r->clip.motion;
  for (int f = r->t1; f <= r->t2; ++f) {
    const double want = FormulaValue(ta, tb, o, f, spine_z);
    EXPECT_NEAR(WrapDegrees(m.at(f, spine_z) - want), 0, 1e-9) << "frame " << f;
  }
  // Same pose as the sources outside the window, and no step larger than the curves' own.
  for (int f = 0; f < m.frames; ++f) {
    if (f > r->t2) {
      EXPECT_NEAR(WrapDegrees(m.at(f, spine_z) - b.motion.at(o.cut_b + f - o.cut_a, spine_z)), 0,
                  1e-9);
    }
    if (f > 0 && (f <= r->t2 + 1)) {
      EXPECT_LT(std::fabs(m.at(f, spine_z) - m.at(f - 1, spine_z)), 20) << "frame " << f;
    }
  }
}

TEST(BlendTest, SecondClipIsShiftedByWholeTurnsTowardsTheFirst) {
  const Skeleton s = ThreeJointSkeleton();
  const int spine_z = 12;
  // A stands at 179, B at -179: 2 degrees apart, not 358. The blend must pass through 180.
  const Clip a = MakeClip(s, 20, [&](int f, int ch) { return ch == spine_z ? 179.0 : 0.0; });
  const Clip b = MakeClip(s, 20, [&](int f, int ch) { return ch == spine_z ? -179.0 : 0.0; });
  auto r = Blend(a, b, Options(10, 2, 5, 5, false));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const Motion& m = r->clip.motion;
  EXPECT_NEAR(WrapDegrees(m.at(10, spine_z) - 180), 0, 1e-9);
  for (int f = r->t1; f <= r->t2; ++f) {
    EXPECT_LE(std::fabs(WrapDegrees(m.at(f, spine_z) - 180)), 1 + 1e-9) << "frame " << f;
  }
  // The tail continues B by the same whole turn: no 360 step after t2.
  for (int f = 1; f < m.frames; ++f) {
    EXPECT_LE(std::fabs(m.at(f, spine_z) - m.at(f - 1, spine_z)), 2 + 1e-9) << "frame " << f;
  }
  EXPECT_NEAR(WrapDegrees(m.at(m.frames - 1, spine_z) + 179), 0, 1e-9);
  // A plain far-apart pair (10 vs 100) is not shifted: the formulas hold exactly.
  const Clip c = MakeClip(s, 20, [&](int f, int ch) { return ch == spine_z ? 10.0 : 0.0; });
  const Clip d = MakeClip(s, 20, [&](int f, int ch) { return ch == spine_z ? 100.0 : 0.0; });
  auto e = Blend(c, d, Options(10, 2, 5, 5, false));
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e->clip.motion.at(10, spine_z), 55, 1e-12);
  EXPECT_EQ(e->clip.motion.at(19, spine_z), 100);
}

// --- Root alignment --------------------------------------------------------------------------

TEST(BlendTest, RootAlignmentMovesTheHorizontalTranslationOfTheMovingRoot) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 40, CurveA);
  // B's Hips starts elsewhere: +500 on x and z, +7 on y.
  const Clip b = MakeClip(s, 40, [](int f, int ch) {
    return CurveB(f, ch) + (ch == 6 || ch == 8 ? 500 : 0) + (ch == 7 ? 7 : 0);
  });
  const BlendOptions o = Options(20, 5, 6, 6, true);
  auto r = Blend(a, b, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->root_joint, 1);  // Hips: Root is constant zero
  // Expected: the formulas on B with x and z moved by A(cut_a) - B(cut_b); y (up) untouched.
  const double dx = a.motion.at(20, 6) - b.motion.at(5, 6);
  const double dz = a.motion.at(20, 8) - b.motion.at(5, 8);
  EXPECT_NEAR(r->root_offset[0], dx, 1e-12);
  EXPECT_EQ(r->root_offset[1], 0);
  EXPECT_NEAR(r->root_offset[2], dz, 1e-12);
  const Clip moved = MakeClip(s, 40, [&](int f, int ch) {
    return b.motion.at(f, ch) + (ch == 6 ? dx : 0) + (ch == 8 ? dz : 0);
  });
  const Motion& m = r->clip.motion;
  for (int ch = 0; ch < s.channel_count; ++ch) {
    for (int f = r->t1; f <= r->t2; ++f) {
      ASSERT_NEAR(m.at(f, ch), FormulaValue(a, moved, o, f, ch), 1e-9) << f << " " << ch;
    }
    for (int f = r->t2 + 1; f < m.frames; ++f) {
      ASSERT_NEAR(m.at(f, ch), moved.motion.at(o.cut_b + f - o.cut_a, ch), 1e-9);
    }
  }
  // At t0 the root stands where A's does on the ground plane (B's own x/z would be ~500 off).
  EXPECT_NEAR(m.at(20, 6), a.motion.at(20, 6), 1e-9);
  EXPECT_NEAR(m.at(20, 8), a.motion.at(20, 8), 1e-9);
  // Root channels (constant zero in both) stay zero.
  for (int f = 0; f < m.frames; ++f) ASSERT_EQ(m.at(f, 0), 0);

  // Z up: y and x move, z does not.
  BlendOptions z_up = o;
  z_up.up_axis = 2;
  auto rz = Blend(a, b, z_up);
  ASSERT_TRUE(rz.ok());
  EXPECT_NEAR(rz->root_offset[1], a.motion.at(20, 7) - b.motion.at(5, 7), 1e-12);
  EXPECT_EQ(rz->root_offset[2], 0);
  EXPECT_NEAR(rz->clip.motion.at(40, 8), b.motion.at(25, 8), 1e-12);

  // Alignment off: the formulas verbatim.
  BlendOptions off = o;
  off.align_root = false;
  auto r_off = Blend(a, b, off);
  ASSERT_TRUE(r_off.ok());
  EXPECT_EQ(r_off->root_joint, -1);
  EXPECT_NEAR(r_off->clip.motion.at(26, 6), b.motion.at(11, 6), 1e-12);
}

// --- Validity matrix -------------------------------------------------------------------------

TEST(BlendTest, InvalidParametersAreRefusedNamingTheParameterAndRange) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 40, CurveA);  // frames 0..39
  const Clip b = MakeClip(s, 30, CurveB);  // frames 0..29
  struct Case {
    const char* what;
    BlendOptions o;
    const char* message;
  };
  auto opt = [](int cut_a, int cut_b, int before, int after) {
    return Options(cut_a, cut_b, before, after, true);
  };
  BlendOptions bad_up = opt(20, 5, 5, 5);
  bad_up.up_axis = 3;
  BlendOptions bad_tolerance = opt(20, 5, 5, 5);
  bad_tolerance.offset_tolerance = -1;
  const Case cases[] = {
      {"window before 0", opt(20, 5, 0, 5), "before must be >= 1, got 0"},
      {"window after 0", opt(20, 5, 5, 0), "after must be >= 1, got 0"},
      {"negative before", opt(20, 5, -3, 5), "before must be >= 1, got -3"},
      {"cut_a negative", opt(-1, 5, 5, 5), "cut_a must be in [0, 39] (A has 40 frames), got -1"},
      {"cut_a past the end", opt(40, 5, 5, 5), "cut_a must be in [0, 39]"},
      {"t1 < 0", opt(3, 5, 4, 5), "before must be in [1, cut_a = 3]"},
      {"window larger than A", opt(39, 5, 40, 5), "before must be in [1, cut_a = 39]"},
      {"cut_b negative", opt(20, -1, 5, 5), "cut_b must be in [0, 29] (B has 30 frames), got -1"},
      {"cut_b past the end", opt(20, 30, 5, 5), "cut_b must be in [0, 29]"},
      {"cut_b + after beyond B", opt(20, 25, 5, 5),
       "cut_b + after must be a frame of B: cut_b 25 + after 5 > 29 (with this after, cut_b "
       "must be in [0, 24])"},
      {"window larger than B", opt(20, 0, 5, 30),
       "cut_b + after must be a frame of B: cut_b 0 + after 30 > 29 (after must be in [1, 29]"},
      {"after near INT_MAX", opt(20, 5, 5, 2147483647), "cut_b + after must be a frame of B"},
      {"before near INT_MAX", opt(20, 5, 2147483647, 5), "before must be in [1, cut_a = 20]"},
      {"up axis", bad_up, "up_axis must be 0 (x), 1 (y) or 2 (z), got 3"},
      {"offset tolerance", bad_tolerance, "offset_tolerance"},
  };
  // PlainCut validates the same options with the same messages.
  for (const Case& c : cases) {
    for (const Status& st : {Blend(a, b, c.o).status(), PlainCut(a, b, c.o).status()}) {
      ASSERT_FALSE(st.ok()) << c.what;
      EXPECT_EQ(st.code(), StatusCode::kInvalidArgument) << c.what;
      EXPECT_NE(st.message().find(c.message), std::string::npos) << c.what << ": " << st.message();
    }
  }
  // The edges of every range are accepted.
  for (const BlendOptions& o : {opt(1, 0, 1, 1), opt(39, 0, 39, 29), opt(39, 28, 1, 1)}) {
    EXPECT_TRUE(Blend(a, b, o).ok()) << o.cut_a << " " << o.cut_b;
    EXPECT_TRUE(PlainCut(a, b, o).ok()) << o.cut_a << " " << o.cut_b;
  }
  const Clip one = MakeClip(s, 1, CurveB);
  auto r = Blend(a, one, opt(20, 0, 5, 1));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
}

TEST(BlendTest, IncompatibleClipsAreRefusedNamingTheFirstDifference) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 40, CurveA);
  struct Case {
    const char* what;
    std::function<void(Clip&)> change;
    const char* message;  // empty: the change is compatible
  };
  const Case cases[] = {
      {"joint count",
       [](Clip& c) {
         Joint extra = c.skeleton.joints[2];
         extra.name = "Chest";
         extra.parent = 2;
         extra.depth = 3;
         extra.channels.clear();
         c.skeleton.joints.push_back(extra);
       },
       "clips differ: joint count 3 vs 4"},
      {"joint name", [](Clip& c) { c.skeleton.joints[1].name = "Pelvis"; },
       "clips differ: joint 1: 'Hips' vs 'Pelvis'"},
      {"parent", [](Clip& c) { c.skeleton.joints[2].parent = 0; },
       "clips differ: joint 2 'Spine': parent 'Hips' vs 'Root'"},
      {"channel layout",
       [](Clip& c) {
         c.skeleton.joints[2].channels = {CT::kXrotation, CT::kYrotation, CT::kZrotation};
       },
       "clips differ: joint 2 'Spine': channels 'Zrotation Xrotation Yrotation' vs 'Xrotation "
       "Yrotation Zrotation'"},
      {"fewer channels",
       [](Clip& c) {
         c.skeleton.joints[2].channels.pop_back();
         c.skeleton.channel_count = 14;
       },
       "clips differ: joint 2 'Spine': channels"},
      {"end site count", [](Clip& c) { c.skeleton.joints[2].end_sites.clear(); },
       "clips differ: joint 2 'Spine': 1 End Site(s) vs 0"},
      {"frame time", [](Clip& c) { c.motion.frame_time = 0.00833333; },
       "clips differ: frame time 0.0333333 vs 0.00833333"},
      {"frame time 1e-6 apart", [](Clip& c) { c.motion.frame_time = kDt * (1 + 1e-6); },
       "clips differ: frame time"},
      // Compatible: other bone lengths (OFFSETs, End Site OFFSETs: A's are output and the
      // difference is reported, BlendTest.OffsetDifferencesAreReported), offsets under position
      // channels (they never reach the pose), frame times within 1e-9 relative.
      {"offset", [](Clip& c) { c.skeleton.joints[2].offset[1] = 0.5; }, ""},
      {"end site offset",
       [](Clip& c) {
         c.skeleton.joints[2].end_sites[0] = {12, 0, 0};
       },
       ""},
      {"offset within tolerance", [](Clip& c) { c.skeleton.joints[2].offset[0] = 15 + 1e-5; }, ""},
      {"offset replaced by channels",
       [](Clip& c) {
         c.skeleton.joints[1].offset = {4, 93, -3};
       },
       ""},
      {"frame time written with 16 digits",
       [](Clip& c) { c.motion.frame_time = 0.03333333333333333; }, ""},
  };
  for (const Case& c : cases) {
    Clip b = MakeClip(s, 40, CurveB);
    c.change(b);
    // Keep B's motion array consistent with its (possibly changed) layout.
    b.motion.channels = b.skeleton.channel_count;
    b.motion.values.resize(static_cast<std::size_t>(b.motion.frames) * b.motion.channels);
    const BlendOptions o = Options(20, 5, 5, 5, true);
    for (const Status& st : {Blend(a, b, o).status(), PlainCut(a, b, o).status()}) {
      if (std::string(c.message).empty()) {
        EXPECT_TRUE(st.ok()) << c.what << ": " << st.ToString();
        continue;
      }
      ASSERT_FALSE(st.ok()) << c.what;
      EXPECT_EQ(st.code(), StatusCode::kFailedPrecondition) << c.what;
      EXPECT_NE(st.message().find(c.message), std::string::npos) << c.what << ": " << st.message();
    }
  }
}

TEST(BlendTest, OffsetDifferencesAreReported) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 40, CurveA);
  struct Case {
    const char* what;
    std::function<void(Clip&)> change;
    double largest;
    const char* joint;
    bool end_site;
  };
  const Case cases[] = {
      {"same skeleton", [](Clip&) {}, 0, "", false},
      {"within tolerance", [](Clip& c) { c.skeleton.joints[2].offset[0] = 15 + 1e-5; }, 0, "",
       false},
      {"under position channels",
       [](Clip& c) {
         c.skeleton.joints[1].offset = {4, 93, -3};
       },
       0, "", false},
      {"bone offset", [](Clip& c) { c.skeleton.joints[2].offset[1] = 0.5; }, 0.5, "Spine", false},
      {"end site",
       [](Clip& c) {
         c.skeleton.joints[2].end_sites[0] = {12, 0, 0};
       },
       2, "Spine", true},
      {"the largest of two",
       [](Clip& c) {
         c.skeleton.joints[2].offset[1] = 0.5;
         c.skeleton.joints[2].end_sites[0] = {7, 0, 0};
       },
       3, "Spine", true},
  };
  for (const Case& c : cases) {
    Clip b = MakeClip(s, 40, CurveB);
    c.change(b);
    auto r = Blend(a, b, Options(20, 5, 5, 5, true));
    ASSERT_TRUE(r.ok()) << c.what << ": " << r.status().ToString();
    EXPECT_NEAR(r->offsets.largest, c.largest, 1e-12) << c.what;
    EXPECT_EQ(r->offsets.joint, c.joint) << c.what;
    EXPECT_EQ(r->offsets.end_site, c.end_site) << c.what;
    // The output carries A's hierarchy.
    EXPECT_EQ(r->clip.skeleton.joints[2].offset, a.skeleton.joints[2].offset) << c.what;
    EXPECT_EQ(r->clip.skeleton.joints[2].end_sites, a.skeleton.joints[2].end_sites) << c.what;
  }
}

// --- Quality figures -------------------------------------------------------------------------

TEST(BlendTest, PeakAngularAccelerationOfKnownMotions) {
  const Skeleton s = ThreeJointSkeleton();
  // Spine z = f^2 / 2 degrees: the second difference is 1 degree per frame^2 = 900 deg/s^2.
  const Clip quadratic = MakeClip(s, 30, [](int f, int ch) { return ch == 12 ? 0.5 * f * f : 0; });
  EXPECT_NEAR(PeakAngularAcceleration(quadratic, 0, 29), 900, 1e-6);
  // The range is clamped to [1, frames-2]; one frame inside still counts.
  EXPECT_NEAR(PeakAngularAcceleration(quadratic, 5, 5), 900, 1e-6);
  EXPECT_EQ(PeakAngularAcceleration(quadratic, 29, 40), 0);
  // Constant angular velocity about a tilted axis (z turning, x fixed at 30): no acceleration,
  // although the z channel's Euler partner is non-zero.
  const Clip uniform = MakeClip(s, 30, [](int f, int ch) {
    if (ch == 12) return 7.0 * f;
    if (ch == 13) return 30.0;
    return 0.0;
  });
  EXPECT_NEAR(PeakAngularAcceleration(uniform, 0, 29), 0, 1e-6);
  // Crossing +-180 in the channels is not an acceleration.
  const Clip wrapped =
      MakeClip(s, 30, [](int f, int ch) { return ch == 12 ? WrapDegrees(170.0 + 4 * f) : 0; });
  EXPECT_NEAR(PeakAngularAcceleration(wrapped, 0, 29), 0, 1e-6);
}

TEST(BlendTest, BlendIsSmootherThanAPlainCut) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 30, [](int f, int ch) { return 0.0; });
  const Clip b = MakeClip(s, 30, [](int f, int ch) { return ch == 12 ? 60.0 : 0.0; });
  auto r = Blend(a, b, Options(15, 5, 5, 5, false));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  // The cut steps 60 degrees between frames 14 and 15: |60 - 0| / dt^2 on both sides.
  EXPECT_NEAR(r->quality.cut_peak, 60 * 900, 1e-6);
  EXPECT_GT(r->quality.blend_peak, 0);
  EXPECT_LT(r->quality.blend_peak, r->quality.cut_peak / 4);
  EXPECT_EQ(r->quality.source_a_peak, 0);
  EXPECT_EQ(r->quality.source_b_peak, 0);
  // The blend's figure is the definition applied to the output's window.
  EXPECT_DOUBLE_EQ(r->quality.blend_peak, PeakAngularAcceleration(r->clip, r->t1, r->t2));

  const Clip qa = MakeClip(s, 30, [](int f, int ch) { return ch == 12 ? 0.5 * f * f : 0; });
  BlendOptions no_sources = Options(15, 5, 5, 5, false);
  auto with = Blend(qa, b, Options(15, 5, 5, 5, false));
  ASSERT_TRUE(with.ok());
  EXPECT_NEAR(with->quality.source_a_peak, 900, 1e-6);
  no_sources.measure_sources = false;
  auto without = Blend(qa, b, no_sources);
  ASSERT_TRUE(without.ok());
  EXPECT_EQ(without->quality.source_a_peak, 0);
  EXPECT_EQ(without->quality.blend_peak, with->quality.blend_peak);
}

// --- The plain cut ---------------------------------------------------------------------------

// ThreeJointSkeleton's clips with Root tilted 30 degrees about x in every frame (its position
// channels still constant zero, so Hips stays the moving root): Hips' position channels are in
// the tilted frame, where "horizontal" x/z is not the world's x/z.
double Tilted(double value, int ch) { return ch == 4 ? 30.0 : value; }

TEST(PlainCutTest, IsAThenBWithBlendsRootAlignmentUnderARotatedParent) {
  const Skeleton s = ThreeJointSkeleton();
  const Clip a = MakeClip(s, 40, [](int f, int ch) { return Tilted(CurveA(f, ch), ch); });
  // B's Hips starts elsewhere: +500 on x and z, +7 on y (the up axis, not aligned).
  const Clip b = MakeClip(s, 36, [](int f, int ch) {
    return Tilted(CurveB(f, ch) + (ch == 6 || ch == 8 ? 500 : 0) + (ch == 7 ? 7 : 0), ch);
  });
  const BlendOptions o = Options(20, 5, 6, 6, true);
  auto blended = Blend(a, b, o);
  ASSERT_TRUE(blended.ok()) << blended.status().ToString();
  auto cut = PlainCut(a, b, o);
  ASSERT_TRUE(cut.ok()) << cut.status().ToString();
  const Motion& m = cut->motion;
  ASSERT_EQ(m.frames, 20 + 36 - 5);
  EXPECT_EQ(m.frames, blended->clip.motion.frames);
  EXPECT_EQ(m.channels, s.channel_count);
  EXPECT_EQ(m.frame_time, a.motion.frame_time);
  ASSERT_EQ(blended->root_joint, 1);
  const Vec3 offset = blended->root_offset;
  EXPECT_NEAR(offset[0], a.motion.at(20, 6) - b.motion.at(5, 6), 1e-12);
  EXPECT_EQ(offset[1], 0);
  // A's frames, then B's moved by Blend's offset on Hips' x and z channels, nothing else.
  for (int f = 0; f < m.frames; ++f) {
    for (int ch = 0; ch < m.channels; ++ch) {
      const double want = f < o.cut_a
                              ? a.motion.at(f, ch)
                              : b.motion.at(o.cut_b + f - o.cut_a, ch) + (ch == 6   ? offset[0]
                                                                          : ch == 8 ? offset[2]
                                                                                    : 0);
      ASSERT_EQ(m.at(f, ch), want) << "frame " << f << " channel " << ch;
    }
  }
  // Blend's output before t1 and after t2 is the plain cut: the blend only changes the window.
  for (int f = 0; f < m.frames; ++f) {
    if (f >= blended->t1 && f <= blended->t2) continue;
    for (int ch = 0; ch < m.channels; ++ch) {
      ASSERT_NEAR(blended->clip.motion.at(f, ch), m.at(f, ch), 1e-9) << f << " " << ch;
    }
  }
  // cut_peak is measured on this clip.
  EXPECT_DOUBLE_EQ(blended->quality.cut_peak,
                   PeakAngularAcceleration(*cut, blended->t1, blended->t2));
  // The case a world-space shift gets wrong: at t0 Hips' channels stand on A's, but the parent's
  // tilt carries B's 7 units of local y into world z, so in the world B's root is not moved
  // onto A's horizontally; shifting B's world positions by the root difference is another clip.
  const WorldPose at_a = ComputeWorldPose(a, 20), at_cut = ComputeWorldPose(*cut, 20);
  EXPECT_NEAR(m.at(20, 6), a.motion.at(20, 6), 1e-9);
  EXPECT_NEAR(m.at(20, 8), a.motion.at(20, 8), 1e-9);
  EXPECT_NEAR(at_cut.joint_positions[1][0], at_a.joint_positions[1][0], 1e-9);
  EXPECT_GT(std::fabs(at_cut.joint_positions[1][2] - at_a.joint_positions[1][2]), 1);

  // Written and read back: the same frames to the precision written.
  auto reread = ReadBvh(WriteBvh(*cut));
  ASSERT_TRUE(reread.ok()) << reread.status().ToString();
  ASSERT_EQ(reread->motion.frames, m.frames);
  for (std::size_t i = 0; i < m.values.size(); ++i) {
    ASSERT_NEAR(reread->motion.values[i], m.values[i], 1e-4) << i;
  }

  // Alignment off: B's own values; Z up: y and x move, z does not, as in Blend.
  BlendOptions off = o;
  off.align_root = false;
  auto unaligned = PlainCut(a, b, off);
  ASSERT_TRUE(unaligned.ok());
  EXPECT_EQ(unaligned->motion.at(30, 6), b.motion.at(15, 6));
  BlendOptions z_up = o;
  z_up.up_axis = 2;
  auto bz = Blend(a, b, z_up);
  auto cz = PlainCut(a, b, z_up);
  ASSERT_TRUE(bz.ok() && cz.ok());
  EXPECT_EQ(cz->motion.at(30, 7), b.motion.at(15, 7) + bz->root_offset[1]);
  EXPECT_EQ(cz->motion.at(30, 8), b.motion.at(15, 8));
}

TEST(PlainCutTest, AddsNoWholeTurnsAndIsBlendsPoseAfterTheWindow) {
  const Skeleton s = ThreeJointSkeleton();
  const int spine_z = 12;
  // A stands at 179, B at -179 (2 degrees apart): Blend moves B's tail by a whole turn.
  const Clip a = MakeClip(s, 20, [&](int f, int ch) { return ch == spine_z ? 179.0 : 0.0; });
  const Clip b = MakeClip(s, 20, [&](int f, int ch) { return ch == spine_z ? -179.0 : 0.0; });
  const BlendOptions o = Options(10, 2, 5, 5, false);
  auto blended = Blend(a, b, o);
  auto cut = PlainCut(a, b, o);
  ASSERT_TRUE(blended.ok() && cut.ok());
  for (int f = blended->t2 + 1; f < cut->motion.frames; ++f) {
    EXPECT_EQ(cut->motion.at(f, spine_z), -179) << f;
    EXPECT_NEAR(blended->clip.motion.at(f, spine_z), 181, 1e-9) << f;
    const WorldPose p = ComputeWorldPose(*cut, f), q = ComputeWorldPose(blended->clip, f);
    for (std::size_t e = 0; e < p.end_site_positions.size(); ++e) {
      for (int axis = 0; axis < 3; ++axis) {
        EXPECT_NEAR(p.end_site_positions[e][axis], q.end_site_positions[e][axis], 1e-9);
      }
    }
  }
}

// --- Hand-made BVH fixtures (tests/data/blend) ------------------------------------------------

TEST(BlendFixtureTest, HandComputedFilesWithAWrappedRotation) {
  // hand_a: Xposition 7 7 0 2 4, Zrotation 176 178 180 -178 -176 (a line through 180).
  // hand_b: Xposition 99 8 9 10 11 12, Zrotation 0 -170 -168 -166 -164 -162.
  auto a = ReadBvhFile(testing::TestDataDir() / "blend/hand_a.bvh");
  auto b = ReadBvhFile(testing::TestDataDir() / "blend/hand_b.bvh");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  auto r = Blend(*a, *b, Options(4, 1, 2, 2, /*align=*/false));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->clip.motion.frames, 9);
  // Xposition as in HandComputedWindowOneChannel.
  const std::vector<double> x = {7, 7, 0, 2.53125, 6, 8.53125, 10, 11, 12};
  // Zrotation: C1 = 180 182 184 from t1; C2 = -170 -168 -166 shifted by +360 = 190 192 194
  // (P2 within 180 of P1 = 184). HA(1/2) = 90 + 2/8 - 2/8 + 95 = 185, out(3) = 185/4 + 3 182/4;
  // out(4) = (184 + 190) / 2; HB(1/2) = 92 + 97 = 189, out(5) = 189/4 + 3 192/4; out(6) = 194;
  // the tail continues B by the same turn: -164 + 360, -162 + 360.
  const std::vector<double> z = {176, 178, 180, 182.75, 187, 191.25, 194, 196, 198};
  for (int f = 0; f < 9; ++f) {
    EXPECT_NEAR(r->clip.motion.at(f, 0), x[f], 1e-9) << f;
    EXPECT_NEAR(r->clip.motion.at(f, 1), z[f], 1e-9) << f;
  }
  auto other_rate = ReadBvhFile(testing::TestDataDir() / "blend/hand_b_60fps.bvh");
  ASSERT_TRUE(other_rate.ok()) << other_rate.status().ToString();
  auto refused = Blend(*a, *other_rate, Options(4, 1, 2, 2, false));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().message(), "clips differ: frame time 0.0333333 vs 0.0166667");
}

// --- Real corpus -----------------------------------------------------------------------------

std::filesystem::path Bandai(const std::string& name) {
  return testing::CorpusDir() / "labelled/bandai-namco-1" / ("dataset-1_" + name + "_001.bvh");
}

TEST(BlendCorpusTest, WalkToRunOnTheSameSkeleton) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const char* style : {"active", "childish", "old", "tired"}) {
    auto walk = ReadBvhFile(Bandai(std::string("walk_") + style));
    auto run = ReadBvhFile(Bandai(std::string("run_") + style));
    ASSERT_TRUE(walk.ok()) << walk.status().ToString();
    ASSERT_TRUE(run.ok()) << run.status().ToString();
    BlendOptions o;
    o.cut_a = walk->motion.frames / 2;
    o.cut_b = run->motion.frames / 3;
    o.before = o.after = 10;
    auto r = Blend(*walk, *run, o);
    ASSERT_TRUE(r.ok()) << style << ": " << r.status().ToString();
    EXPECT_EQ(r->clip.motion.frames, o.cut_a + run->motion.frames - o.cut_b);
    EXPECT_EQ(r->clip.skeleton.joints[r->root_joint].name, "Hips");
    const BlendQuality& q = r->quality;
    std::printf("%s walk %d -> run %d: blend %.0f, cut %.0f, walk %.0f, run %.0f deg/s^2\n", style,
                o.cut_a, o.cut_b, q.blend_peak, q.cut_peak, q.source_a_peak, q.source_b_peak);
    // Splicing mid-walk into mid-run is a visible jump: the cut is worse than either source.
    EXPECT_GT(q.cut_peak, std::max(q.source_a_peak, q.source_b_peak)) << style;
    EXPECT_LT(q.blend_peak, q.cut_peak) << style;
    // The root continues from where the walk stood at the cut, on the ground plane.
    const int hips_x = r->clip.skeleton.ChannelColumn(r->root_joint, ChannelType::kXposition);
    const int hips_z = r->clip.skeleton.ChannelColumn(r->root_joint, ChannelType::kZposition);
    EXPECT_NEAR(r->clip.motion.at(o.cut_a, hips_x), walk->motion.at(o.cut_a, hips_x), 1e-9);
    EXPECT_NEAR(r->clip.motion.at(o.cut_a, hips_z), walk->motion.at(o.cut_a, hips_z), 1e-9);
    // Written and read back, it is the same clip.
    auto back = ReadBvh(WriteBvh(r->clip));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->motion.frames, r->clip.motion.frames);
  }
}

TEST(BlendCorpusTest, OneRigWithOtherBoneLengthsBlendsAndOtherRigsAreRefused) {
  MOTIONDB_REQUIRE_CORPUS();
  // walk_normal and run_normal share one rig but not its End Site offsets (Head: (0 0 0) vs
  // (10 0 0)): blended with A's hierarchy, the difference reported.
  auto walk = ReadBvhFile(Bandai("walk_normal"));
  auto run = ReadBvhFile(Bandai("run_normal"));
  ASSERT_TRUE(walk.ok() && run.ok());
  BlendOptions o;
  o.cut_a = 50;
  o.cut_b = 10;
  auto r = Blend(*walk, *run, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_GT(r->offsets.largest, 0);
  EXPECT_FALSE(r->offsets.joint.empty());
  EXPECT_EQ(r->clip.skeleton.joints.size(), walk->skeleton.joints.size());
  // Another skeleton and frame rate altogether.
  auto cmu = ReadBvhFile(testing::CorpusDir() / "variety/cmu31_dme_example_crlf_120fps.bvh");
  ASSERT_TRUE(cmu.ok());
  auto c = Blend(*walk, *cmu, o);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("joint count 22 vs 31"), std::string::npos)
      << c.status().message();
}

}  // namespace
}  // namespace motiondb
