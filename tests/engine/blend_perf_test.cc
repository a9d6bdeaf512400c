// The server's fast blend path (server/blend_cache.h): source peaks computed once per clip and
// BlendInto with measure_sources = false into one output buffer reused across blends of other
// sizes gives exactly what a plain Blend() gives, on real corpus clips.
#include <gtest/gtest.h>

#include "engine/blend.h"
#include "engine/bvh_reader.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

Clip Load(const std::string& name) {
  auto c = ReadBvhFile(testing::CorpusDir() / "labelled/bandai-namco-1" /
                       ("dataset-1_" + name + "_001.bvh"));
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? std::move(c).value() : Clip();
}

void ExpectSame(const BlendResult& got, const BlendResult& want) {
  EXPECT_EQ(got.clip.motion.frames, want.clip.motion.frames);
  EXPECT_EQ(got.clip.motion.channels, want.clip.motion.channels);
  EXPECT_EQ(got.clip.motion.frame_time, want.clip.motion.frame_time);
  EXPECT_TRUE(got.clip.motion.values == want.clip.motion.values);  // bit for bit
  EXPECT_EQ(got.clip.skeleton.joints.size(), want.clip.skeleton.joints.size());
  EXPECT_EQ(got.quality.blend_peak, want.quality.blend_peak);
  EXPECT_EQ(got.quality.cut_peak, want.quality.cut_peak);
  EXPECT_EQ(got.quality.source_a_peak, want.quality.source_a_peak);
  EXPECT_EQ(got.quality.source_b_peak, want.quality.source_b_peak);
  EXPECT_EQ(got.t1, want.t1);
  EXPECT_EQ(got.t0, want.t0);
  EXPECT_EQ(got.t2, want.t2);
  EXPECT_EQ(got.root_joint, want.root_joint);
  EXPECT_EQ(got.root_offset, want.root_offset);
}

TEST(BlendPerfTest, ReusedBufferAndCachedPeaksEqualThePlainBlend) {
  MOTIONDB_REQUIRE_CORPUS();
  const Clip walk = Load("walk_active"), run = Load("run_active");
  const Clip walk_old = Load("walk_old"), run_old = Load("run_old");
  ASSERT_GT(walk.motion.frames, 40);
  struct Case {
    const Clip *a, *b;
    int cut_a, cut_b, before, after;
    bool align;
  };
  // Long, then shorter, then longer outputs through the same buffer; both alignments.
  const Case cases[] = {
      {&walk, &run, walk.motion.frames - 5, 2, 20, 15, true},
      {&walk, &run, 12, run.motion.frames - 12, 10, 10, false},
      {&walk_old, &run_old, walk_old.motion.frames / 2, run_old.motion.frames / 3, 10, 10, true},
      {&run, &walk, run.motion.frames - 1, 0, 30, 5, true},
  };
  BlendResult reused;
  for (const Case& c : cases) {
    BlendOptions o;
    o.cut_a = c.cut_a;
    o.cut_b = c.cut_b;
    o.before = c.before;
    o.after = c.after;
    o.align_root = c.align;
    auto plain = Blend(*c.a, *c.b, o);
    ASSERT_TRUE(plain.ok()) << plain.status().ToString();

    BlendOptions fast = o;
    fast.measure_sources = false;
    ASSERT_TRUE(BlendInto(*c.a, *c.b, fast, reused).ok());
    EXPECT_EQ(reused.quality.source_a_peak, 0);  // not measured: the caller fills them in
    reused.quality.source_a_peak = PeakAngularAcceleration(*c.a, 0, c.a->motion.frames - 1);
    reused.quality.source_b_peak = PeakAngularAcceleration(*c.b, 0, c.b->motion.frames - 1);
    SCOPED_TRACE("cut_a " + std::to_string(c.cut_a) + " cut_b " + std::to_string(c.cut_b));
    ExpectSame(reused, *plain);
  }
}

}  // namespace
}  // namespace motiondb
