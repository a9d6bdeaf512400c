// RankingCache (search/ranking_cache.h): the exact path's library, built once per settings
// and generation, rebuilt after Invalidate(); a cancelled build caches nothing.
#include "search/ranking_cache.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "engine/bvh_reader.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/test_support.h"

namespace motiondb::search {
namespace {

namespace fs = std::filesystem;
using ::motiondb::testing::ReadFile;

// The cache itself: built once per settings and generation, rebuilt after Invalidate().
TEST(RankingCacheTest, BuildsOncePerGenerationAndSettings) {
  MOTIONDB_REQUIRE_CORPUS();
  const fs::path dir =
      fs::temp_directory_path() / ("motiondb_ranking_cache_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path db = dir / "cache.sqlite";
  SqliteOptions options;
  options.path = db.string();
  auto repo = SqliteRepository::Open(options);
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  const auto files = testing::CorpusFiles("labelled/bandai-namco-1");
  ASSERT_GE(files.size(), 3u);
  auto put = [&](const fs::path& f) {
    NewClip clip;
    clip.source = ReadFile(f);
    auto parsed = ReadBvh(clip.source);
    ASSERT_TRUE(parsed.ok());
    clip.clip = std::move(parsed).value();
    auto sig = Analyze(clip.clip, AnalysisOptions{});
    ASSERT_TRUE(sig.ok());
    clip.signature = std::move(sig).value();
    clip.name = f.filename().string();
    clip.tags = {{"n", clip.name}};
    ASSERT_TRUE((*repo)->PutClip(clip).ok());
  };
  put(files[0]);
  put(files[1]);
  RankingCache cache;
  const SignatureSettings defaults;
  auto a = cache.Get(**repo, defaults, {});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ((*a)->ids.size(), 2u);
  EXPECT_EQ((*a)->index.size(), 2u);
  auto b = cache.Get(**repo, defaults, {});
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->get(), b->get());  // the same library, not rebuilt
  EXPECT_EQ(cache.builds(), 1u);
  put(files[2]);
  EXPECT_EQ(cache.Get(**repo, defaults, {}).value()->ids.size(), 2u);  // not told: stale
  cache.Invalidate();
  auto c = cache.Get(**repo, defaults, {});
  ASSERT_TRUE(c.ok());
  EXPECT_EQ((*c)->ids.size(), 3u);
  EXPECT_EQ(cache.builds(), 2u);
  EXPECT_EQ((*a)->ids.size(), 2u);  // a held snapshot stays valid
  SignatureSettings euler;
  euler.mode = EnergyMode::kEuler;
  auto d = cache.Get(**repo, euler, {});
  ASSERT_TRUE(d.ok());
  EXPECT_EQ((*d)->ids.size(), 0u);  // nothing stored with these settings
  EXPECT_EQ(cache.builds(), 3u);
  // A cancelled scan caches nothing.
  cache.Invalidate();
  EXPECT_FALSE(cache.Get(**repo, defaults, [] { return true; }).ok());
  EXPECT_EQ(cache.builds(), 3u);
  // The filters' fields of each entry come from the listing.
  auto e = cache.Get(**repo, defaults, {});
  ASSERT_TRUE(e.ok());
  ASSERT_EQ((*e)->tag_set.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_NE((*e)->tag_set[i], RankedLibrary::kNoTags);
    EXPECT_EQ((*e)->tag_sets[(*e)->tag_set[i]].size(), 1u);
    EXPECT_FALSE((*e)->derived[i]);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace motiondb::search
