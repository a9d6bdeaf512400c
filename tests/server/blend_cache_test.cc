// server/blend_cache: clips decoded once and kept within the byte budget, a deleted clip is
// not served from the cache, output buffers are reused, and the cached peak is the clip's
// whole-clip PeakAngularAcceleration.
#include "server/blend_cache.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "engine/bvh_reader.h"
#include "engine/signature.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/test_support.h"

namespace motiondb::server {
namespace {

class BlendCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl =
        (std::filesystem::temp_directory_path() / "motiondb-blendcache-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    SqliteOptions o;
    o.path = (dir_ / "db.sqlite").string();
    auto r = SqliteRepository::Open(o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    repo_ = std::move(*r);
  }
  void TearDown() override {
    repo_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  // Stores a corpus clip; returns its id.
  std::string Put(const std::string& name) {
    NewClip c;
    c.name = name;
    auto path =
        testing::CorpusDir() / "labelled/bandai-namco-1" / ("dataset-1_" + name + "_001.bvh");
    auto clip = ReadBvhFile(path);
    EXPECT_TRUE(clip.ok()) << clip.status().ToString();
    if (!clip.ok()) return "";
    c.source = testing::ReadFile(path);
    c.clip = std::move(clip).value();
    auto sig = Analyze(c.clip);
    EXPECT_TRUE(sig.ok());
    c.signature = std::move(sig).value();
    auto put = repo_->PutClip(c);
    EXPECT_TRUE(put.ok()) << put.status().ToString();
    return put.ok() ? put->id : "";
  }
  std::filesystem::path dir_;
  std::unique_ptr<Repository> repo_;
};

TEST_F(BlendCacheTest, CachesWithinBudgetAndRefusesDeletedClips) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string walk = Put("walk_active"), run = Put("run_active");
  ASSERT_FALSE(walk.empty());
  ASSERT_FALSE(run.empty());
  auto data = repo_->GetClipData(walk);
  ASSERT_TRUE(data.ok());
  const std::size_t walk_bytes = data->motion.values.size() * sizeof(double);

  BlendCache cache(walk_bytes + 16);  // room for the walk alone
  auto a = cache.Get(*repo_, walk);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_TRUE((*a)->clip.motion.values == data->motion.values);
  EXPECT_EQ((*a)->peak, PeakAngularAcceleration(*data, 0, data->motion.frames - 1));
  EXPECT_EQ(cache.cached_bytes(), walk_bytes);
  auto again = cache.Get(*repo_, walk);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->get(), a->get());  // the same decoded clip, not a second load

  auto b = cache.Get(*repo_, run);  // evicts the walk (budget), still returned to the caller
  ASSERT_TRUE(b.ok());
  EXPECT_LE(cache.cached_bytes(), walk_bytes + 16);
  EXPECT_TRUE((*a)->clip.motion.values == data->motion.values);  // held clips stay valid

  // A clip deleted after it was cached is not served.
  ASSERT_TRUE(cache.Get(*repo_, run).ok());
  ASSERT_TRUE(repo_->DeleteClip(run).ok());
  EXPECT_EQ(cache.Get(*repo_, run).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(cache.Get(*repo_, std::string(64, 'a')).status().code(), StatusCode::kNotFound);
}

TEST_F(BlendCacheTest, BuffersAreReusedUpToTheLimit) {
  BlendCache cache(1 << 20);
  const BlendResult* first = nullptr;
  {
    BlendBufferLease lease(cache);
    first = &*lease;
    lease->clip.motion.values.resize(1000);
  }
  {
    BlendBufferLease lease(cache);
    EXPECT_EQ(&*lease, first);  // the idle buffer came back
    EXPECT_EQ(lease->clip.motion.values.capacity(), 1000u);
    BlendBufferLease second(cache);  // a second concurrent blend gets its own
    EXPECT_NE(&*second, first);
    second->clip.motion.values.resize((1 << 20) / sizeof(double));  // over half the budget
  }
  BlendBufferLease l1(cache), l2(cache);
  EXPECT_TRUE(&*l1 == first || &*l2 == first);
  // The oversized one was dropped, not kept idle.
  EXPECT_LT(std::max(l1->clip.motion.values.capacity(), l2->clip.motion.values.capacity()),
            (std::size_t{1} << 20) / sizeof(double));
}

}  // namespace
}  // namespace motiondb::server
