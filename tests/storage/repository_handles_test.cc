// Repository::FindClipsByIdPrefix, FindClipsByName and FindChildClips (storage/repository.h),
// the reads clip handles (server/clip_handle.h) stand on, on every backend.
#include <gtest/gtest.h>

#include <algorithm>

#include "storage/content_id.h"
#include "storage/postgres/postgres_repository.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::MakeClip;
using testing::MakeSignature;

NewClip MakeNewClip(const std::string& name, unsigned seed) {
  NewClip c;
  c.name = name;
  c.source = "HIERARCHY handle bytes for " + name + " #" + std::to_string(seed);
  c.clip = MakeClip(5, 30, seed);
  c.signature = MakeSignature(c.clip, {0, 1}, 2.0 + seed % 7, 0.25, seed);
  return c;
}

class RepositoryHandlesTest : public ::testing::TestWithParam<testing::Backend> {
 protected:
  void SetUp() override {
    MOTIONDB_REQUIRE_BACKEND(lib_);
    auto r = lib_.Open();
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    repo_ = std::move(*r);
  }
  std::string Put(const NewClip& c) {
    auto r = repo_->PutClip(c);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r.ok() ? r->id : "";
  }

  testing::TestLibrary lib_{GetParam()};
  std::unique_ptr<Repository> repo_;
};

TEST_P(RepositoryHandlesTest, IdPrefixFindsTheClipsOfThatPrefixInIdOrder) {
  std::vector<std::string> ids;
  for (unsigned k = 0; k < 40; ++k) ids.push_back(Put(MakeNewClip("c" + std::to_string(k), k)));
  std::sort(ids.begin(), ids.end());
  for (const std::string& id : ids) {
    for (std::size_t n : {1u, 2u, 6u, 12u, 64u}) {
      const std::string prefix = id.substr(0, n);
      std::vector<std::string> want;
      for (const std::string& other : ids) {
        if (other.rfind(prefix, 0) == 0) want.push_back(other);
      }
      auto got = repo_->FindClipsByIdPrefix(prefix, 100);
      ASSERT_TRUE(got.ok()) << got.status().ToString();
      std::vector<std::string> got_ids;
      for (const ClipRef& c : *got) got_ids.push_back(c.id);
      EXPECT_EQ(got_ids, want) << prefix;
    }
  }
  // The limit bounds the answer; the first ids come first.
  auto one = repo_->FindClipsByIdPrefix(ids.front().substr(0, 1), 1);
  ASSERT_TRUE(one.ok());
  ASSERT_EQ(one->size(), 1u);
  EXPECT_EQ(one->front().id.substr(0, 1), ids.front().substr(0, 1));
  // "ff..." has no upper neighbour problem: nothing past 'f' is matched.
  auto none = repo_->FindClipsByIdPrefix(std::string(10, 'f'), 10);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST_P(RepositoryHandlesTest, NameIsMatchedExactly) {
  const std::string a = Put(MakeNewClip("walk", 1));
  Put(MakeNewClip("walk2", 2));
  Put(MakeNewClip("Walk", 3));
  auto got = repo_->FindClipsByName("walk", 10);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  ASSERT_EQ(got->size(), 1u);
  EXPECT_EQ(got->front(), (ClipRef{a, "walk"}));
  // The repository itself does not keep names unique (the service does): both are found.
  const std::string b = Put(MakeNewClip("walk", 4));
  got = repo_->FindClipsByName("walk", 10);
  ASSERT_TRUE(got.ok());
  ASSERT_EQ(got->size(), 2u);
  EXPECT_EQ(std::min(a, b), got->front().id);
  auto none = repo_->FindClipsByName("wal", 10);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST_P(RepositoryHandlesTest, ChildrenAreTheClipsWhoseProvenanceNamesTheParent) {
  const std::string a = Put(MakeNewClip("a", 1));
  const std::string b = Put(MakeNewClip("b", 2));
  const std::string c = Put(MakeNewClip("c", 3));
  NewClip ab = MakeNewClip("ab", 4);
  ab.provenance = Provenance{{a, b}, "{}"};
  const std::string ab_id = Put(ab);
  NewClip ba = MakeNewClip("ba", 5);
  ba.provenance = Provenance{{b, a}, "{}"};
  const std::string ba_id = Put(ba);
  auto of_a = repo_->FindChildClips(a, 10);
  ASSERT_TRUE(of_a.ok()) << of_a.status().ToString();
  std::vector<std::string> want = {ab_id, ba_id};
  std::sort(want.begin(), want.end());
  ASSERT_EQ(of_a->size(), 2u);
  EXPECT_EQ((*of_a)[0].id, want[0]);
  EXPECT_EQ((*of_a)[1].id, want[1]);
  auto of_c = repo_->FindChildClips(c, 10);
  ASSERT_TRUE(of_c.ok());
  EXPECT_TRUE(of_c->empty());
  // Deleting the child removes it from the answer.
  ASSERT_TRUE(repo_->DeleteClip(ab_id).ok());
  of_a = repo_->FindChildClips(a, 10);
  ASSERT_TRUE(of_a.ok());
  ASSERT_EQ(of_a->size(), 1u);
  EXPECT_EQ(of_a->front().id, ba_id);
}

TEST_P(RepositoryHandlesTest, MalformedArgumentsAreInvalid) {
  for (const std::string& bad :
       {std::string(), std::string("ABCDEF"), std::string("xyz123"), std::string(65, 'a')}) {
    auto r = repo_->FindClipsByIdPrefix(bad, 10);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_EQ(repo_->FindClipsByIdPrefix("abc", 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(repo_->FindClipsByName("x", 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(repo_->FindChildClips("abc", 10).status().code(), StatusCode::kInvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(Backends, RepositoryHandlesTest,
                         ::testing::Values(testing::Backend::kSqlite, testing::Backend::kPostgres),
                         testing::BackendParamName);

}  // namespace
}  // namespace motiondb
