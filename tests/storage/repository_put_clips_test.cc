// Repository::PutClips (one transaction for many clips), checked on every backend: results in
// order, each clip all or nothing, duplicates inside the batch and against the library, and
// the same stored rows as PutClip one by one.
#include <gtest/gtest.h>

#include <map>

#include "storage/content_id.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::MakeClip;
using testing::MakeSignature;

NewClip MakeBatchClip(const std::string& name, unsigned seed, int joints = 5) {
  NewClip c;
  c.name = name;
  c.clip = MakeClip(joints, 20, seed);
  c.source = testing::SourceOf(c.clip);
  c.signature = MakeSignature(c.clip, {0, 1}, 2.0 + seed % 7, 0.25, seed);
  return c;
}

const char* kTables[] = {"clips",       "skeletons",  "clip_tags",          "clip_sources",
                         "clip_motion", "signatures", "signature_features", "clip_major"};

class BatchPutTest : public ::testing::TestWithParam<testing::Backend> {
 protected:
  void SetUp() override {
    MOTIONDB_REQUIRE_BACKEND(lib_);
    Result<std::unique_ptr<Repository>> r = lib_.Open();
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    repo_ = std::move(*r);
  }
  std::map<std::string, std::int64_t> Counts() {
    std::map<std::string, std::int64_t> out;
    for (const char* t : kTables) out[t] = lib_.CountRows(t);
    return out;
  }

  testing::TestLibrary lib_{GetParam()};
  std::unique_ptr<Repository> repo_;
};

TEST_P(BatchPutTest, StoresEveryClipInOrderAsPutClipWould) {
  std::vector<NewClip> batch;
  for (unsigned i = 0; i < 10; ++i) batch.push_back(MakeBatchClip("c" + std::to_string(i), i + 1));
  batch[3].tags = {{"action", "walk"}};
  std::vector<Result<PutResult>> out = repo_->PutClips(batch);
  ASSERT_EQ(out.size(), batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    ASSERT_TRUE(out[i].ok()) << i << ": " << out[i].status().ToString();
    EXPECT_TRUE(out[i]->created);
    EXPECT_EQ(out[i]->id, ContentId(batch[i].source));
    Result<StoredClip> got = repo_->GetClip(out[i]->id);
    ASSERT_TRUE(got.ok()) << got.status().ToString();
    EXPECT_EQ(got->info.name, batch[i].name);
    EXPECT_EQ(got->info.tags, batch[i].tags);
    Result<Clip> data = repo_->GetClipData(out[i]->id);
    ASSERT_TRUE(data.ok());
    EXPECT_EQ(data->motion.values, batch[i].clip.motion.values);  // bit for bit
    Result<std::string> source = repo_->GetClipSource(out[i]->id);
    ASSERT_TRUE(source.ok());
    EXPECT_EQ(*source, batch[i].source);
    if (out[i]->info) {
      EXPECT_EQ(out[i]->info->name, got->info.name);
      EXPECT_EQ(out[i]->info->created_unix_ms, got->info.created_unix_ms);
    }
  }
  EXPECT_EQ(lib_.CountRows("clips"), 10);
  EXPECT_TRUE(repo_->PutClips({}).empty());
}

TEST_P(BatchPutTest, ABadClipIsUndoneAloneAndTheOthersAreKept) {
  ASSERT_TRUE(repo_->PutClip(MakeBatchClip("before", 100)).ok());
  std::vector<NewClip> batch;
  batch.push_back(MakeBatchClip("good-0", 1));
  // Fails validation (before any insert).
  batch.push_back(MakeBatchClip("", 2));
  // Passes validation, fails a schema constraint (sigma >= 0) on the last insert of the clip,
  // after its clip, tags, source, motion and (new) skeleton rows.
  batch.push_back(MakeBatchClip("bad-late", 3, /*joints=*/9));
  batch.back().tags = {{"a", "b"}};
  batch.back().signature.grouping.clusters[0].stddev = -1.0;
  batch.push_back(MakeBatchClip("good-3", 4));
  const auto before = Counts();
  std::vector<Result<PutResult>> out = repo_->PutClips(batch);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_TRUE(out[0].ok()) << out[0].status().ToString();
  EXPECT_EQ(out[1].status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(out[2].status().code(), StatusCode::kInvalidArgument) << out[2].status().ToString();
  EXPECT_TRUE(out[3].ok()) << out[3].status().ToString();
  EXPECT_EQ(repo_->GetClip(ContentId(batch[2].source)).status().code(), StatusCode::kNotFound);
  const auto after = Counts();
  // Exactly the two good clips' rows were added (same skeleton as "before": none new).
  EXPECT_EQ(after.at("clips"), before.at("clips") + 2);
  EXPECT_EQ(after.at("clip_sources"), before.at("clip_sources") + 2);
  EXPECT_EQ(after.at("clip_motion"), 0) << "a clip's motion is its source, parsed again";
  EXPECT_EQ(after.at("signatures"), before.at("signatures") + 2);
  EXPECT_EQ(after.at("signature_features"), before.at("signature_features") + 2);
  EXPECT_EQ(after.at("clip_major"), before.at("clip_major") + 2);
  EXPECT_EQ(after.at("skeletons"), before.at("skeletons"));
  EXPECT_EQ(after.at("clip_tags"), before.at("clip_tags"));
}

TEST_P(BatchPutTest, DuplicatesInsideTheBatchAndAgainstTheLibrary) {
  NewClip stored = MakeBatchClip("stored", 7);
  ASSERT_TRUE(repo_->PutClip(stored).ok());
  std::vector<NewClip> batch;
  batch.push_back(MakeBatchClip("a", 1));
  batch.push_back(MakeBatchClip("a-again", 1));  // same bytes as "a" but for the name
  batch.back().source = batch[0].source;
  batch.back().tags = {{"x", "y"}};
  NewClip restored = MakeBatchClip("renamed", 7);  // stored's bytes, another name
  batch.push_back(std::move(restored));
  std::vector<Result<PutResult>> out = repo_->PutClips(batch);
  ASSERT_EQ(out.size(), 3u);
  for (const auto& r : out) ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(out[0]->created);
  EXPECT_FALSE(out[1]->created);
  EXPECT_EQ(out[1]->id, out[0]->id);
  EXPECT_FALSE(out[2]->created);
  EXPECT_EQ(out[2]->id, ContentId(stored.source));
  // The first copy is kept, name and tags included; the stored clip is unchanged.
  Result<StoredClip> a = repo_->GetClip(out[0]->id);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->info.name, "a");
  EXPECT_TRUE(a->info.tags.empty());
  Result<StoredClip> s = repo_->GetClip(out[2]->id);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->info.name, "stored");
  EXPECT_EQ(lib_.CountRows("clips"), 2);
}

// A batch whose caller gave up while it was written (CancelCheck, asked right before the
// COMMIT) stores nothing; every clip is answered kCancelled.
TEST_P(BatchPutTest, ABatchCancelledBeforeItsCommitStoresNothing) {
  ASSERT_TRUE(repo_->PutClip(MakeBatchClip("keep", 1)).ok());
  const auto before = Counts();
  std::vector<NewClip> batch;
  for (unsigned i = 0; i < 5; ++i) batch.push_back(MakeBatchClip("c" + std::to_string(i), 10 + i));
  int asked = 0;
  std::vector<Result<PutResult>> out = repo_->PutClips(batch, [&] {
    ++asked;
    return true;
  });
  ASSERT_EQ(out.size(), batch.size());
  for (const Result<PutResult>& r : out) {
    EXPECT_EQ(r.status().code(), StatusCode::kCancelled) << r.status().ToString();
  }
  EXPECT_GE(asked, 1);
  EXPECT_EQ(Counts(), before);
  out = repo_->PutClips(batch, [] { return false; });
  for (const Result<PutResult>& r : out) EXPECT_TRUE(r.ok() && r->created);
  EXPECT_EQ(lib_.CountRows("clips"), 6);
}

TEST_P(BatchPutTest, GenerationMovesWhenTheBatchCreatesClips) {
  Result<std::int64_t> g0 = repo_->Generation();
  ASSERT_TRUE(g0.ok());
  std::vector<NewClip> batch;
  batch.push_back(MakeBatchClip("g1", 1));
  batch.push_back(MakeBatchClip("g2", 2));
  for (const auto& r : repo_->PutClips(batch)) ASSERT_TRUE(r.ok());
  Result<std::int64_t> g1 = repo_->Generation();
  ASSERT_TRUE(g1.ok());
  if (GetParam() == testing::Backend::kPostgres) {
    EXPECT_GT(*g1, *g0);
  }
  // A batch of already stored clips changes nothing.
  for (const auto& r : repo_->PutClips(batch)) ASSERT_TRUE(r.ok() && !r->created);
  Result<std::int64_t> g2 = repo_->Generation();
  ASSERT_TRUE(g2.ok());
  EXPECT_EQ(*g2, *g1);
}

TEST_P(BatchPutTest, AnIdTheCallerHashedIsUsedAndAMalformedOneRefused) {
  std::vector<NewClip> batch;
  batch.push_back(MakeBatchClip("hashed", 1));
  batch[0].id = ContentId(batch[0].source);
  batch.push_back(MakeBatchClip("malformed", 2));
  batch[1].id = "not-an-id";
  batch.push_back(MakeBatchClip("unhashed", 3));
  std::vector<Result<PutResult>> out = repo_->PutClips(batch);
  ASSERT_EQ(out.size(), 3u);
  ASSERT_TRUE(out[0].ok()) << out[0].status().ToString();
  EXPECT_EQ(out[0]->id, batch[0].id);
  ASSERT_FALSE(out[1].ok());
  EXPECT_EQ(out[1].status().code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(out[2].ok()) << out[2].status().ToString();
  EXPECT_EQ(out[2]->id, ContentId(batch[2].source));
  EXPECT_EQ(lib_.CountRows("clips"), 2);
}

INSTANTIATE_TEST_SUITE_P(Backends, BatchPutTest,
                         ::testing::Values(testing::Backend::kSqlite, testing::Backend::kPostgres),
                         testing::BackendParamName);

}  // namespace
}  // namespace motiondb
