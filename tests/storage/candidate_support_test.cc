// The SQLite repository's read methods for the in-memory candidate index (search/ann_index.h):
// the bounded count, the clip_major rows (ForEachMajor, GetMajors) and GetSignature's two kinds
// of absence.
#include <gtest/gtest.h>

#include <map>

#include "storage/candidate_store.h"
#include "storage/schema.h"
#include "storage/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::MakeClip;
using testing::MakeSignature;
using testing::TempDir;

struct Stored {
  std::string id;
  Signature signature;
};

std::vector<Stored> PutSome(Repository& repo, int n) {
  std::vector<Stored> out;
  for (int i = 0; i < n; ++i) {
    NewClip c;
    c.name = "clip-" + std::to_string(i);
    c.clip = MakeClip(6, 4, 100 + i);
    c.source = "source " + std::to_string(i);
    c.signature = MakeSignature(c.clip, {i % 3, 3 + i % 2}, 10.0 + i, 0.5 + 0.1 * i, i);
    auto put = repo.PutClip(c);
    EXPECT_TRUE(put.ok()) << put.status().ToString();
    if (put.ok()) out.push_back({put->id, c.signature});
  }
  return out;
}

TEST(CandidateSupportTest, CountUpToStopsAtTheBound) {
  TempDir dir;
  auto repo = SqliteRepository::Open({.path = dir.File("db.sqlite")});
  ASSERT_TRUE(repo.ok());
  const std::vector<Stored> stored = PutSome(**repo, 7);
  ASSERT_EQ(stored.size(), 7u);
  const SignatureSettings settings = SignatureSettings::Of(stored[0].signature);
  EXPECT_EQ(*(*repo)->candidates()->CountSignatures(settings), 7);
  EXPECT_EQ(*(*repo)->candidates()->CountSignaturesUpTo(settings, 3), 3);
  EXPECT_EQ(*(*repo)->candidates()->CountSignaturesUpTo(settings, 7), 7);
  EXPECT_EQ(*(*repo)->candidates()->CountSignaturesUpTo(settings, 100), 7);
  EXPECT_EQ(*(*repo)->candidates()->CountSignaturesUpTo(settings, 0), 0);
  SignatureSettings other = settings;
  other.mode = EnergyMode::kEuler;
  EXPECT_EQ(*(*repo)->candidates()->CountSignaturesUpTo(other, 100), 0);
}

TEST(CandidateSupportTest, MajorRowsAreThoseOfTheStoredSignatures) {
  TempDir dir;
  auto repo = SqliteRepository::Open({.path = dir.File("db.sqlite")});
  ASSERT_TRUE(repo.ok());
  const std::vector<Stored> stored = PutSome(**repo, 5);
  ASSERT_EQ(stored.size(), 5u);
  const SignatureSettings settings = SignatureSettings::Of(stored[0].signature);
  std::map<std::string, MajorRow> scanned;
  ASSERT_TRUE((*repo)
                  ->candidates()
                  ->ForEachMajor(settings,
                                 [&](const MajorRow& r) {
                                   scanned[r.clip_id] = r;
                                   return Status::Ok();
                                 })
                  .ok());
  ASSERT_EQ(scanned.size(), 5u);
  std::vector<std::string> ids;
  for (const Stored& s : stored) ids.push_back(s.id);
  ASSERT_TRUE((*repo)->DeleteClip(ids[4]).ok());
  ids.push_back(std::string(64, 'a'));  // never stored
  auto got = (*repo)->candidates()->GetMajors(settings, ids);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  ASSERT_EQ(got->size(), 6u);
  for (int i = 0; i < 4; ++i) {
    const Signature& sig = stored[i].signature;
    ASSERT_TRUE((*got)[i].has_value());
    const MajorRow& r = *(*got)[i];
    EXPECT_EQ(r.clip_id, stored[i].id);
    EXPECT_EQ(r.major_key, MajorNameKey(sig));
    EXPECT_EQ(r.canonical_key, MajorCanonicalKey(sig));
    EXPECT_EQ(r.ec, sig.grouping.clusters[0].energy);
    EXPECT_EQ(r.sigma, sig.grouping.clusters[0].stddev);
    EXPECT_EQ(scanned[r.clip_id].major_key, r.major_key);
    EXPECT_EQ(scanned[r.clip_id].ec, r.ec);
  }
  EXPECT_FALSE((*got)[4].has_value());  // deleted
  EXPECT_FALSE((*got)[5].has_value());
}

TEST(CandidateSupportTest, GetSignatureTellsAMissingClipFromAMissingSignature) {
  TempDir dir;
  auto repo = SqliteRepository::Open({.path = dir.File("db.sqlite")});
  ASSERT_TRUE(repo.ok());
  const std::vector<Stored> stored = PutSome(**repo, 1);
  ASSERT_EQ(stored.size(), 1u);
  const SignatureSettings settings = SignatureSettings::Of(stored[0].signature);
  auto sig = (*repo)->GetSignature(stored[0].id, settings);
  ASSERT_TRUE(sig.ok());
  EXPECT_EQ(sig->grouping.clusters[0].energy, stored[0].signature.grouping.clusters[0].energy);
  SignatureSettings other = settings;
  other.mode = EnergyMode::kEuler;
  auto no_sig = (*repo)->GetSignature(stored[0].id, other);
  EXPECT_EQ(no_sig.status().code(), StatusCode::kNotFound);
  EXPECT_NE(no_sig.status().message().find("has no signature"), std::string::npos);
  auto no_clip = (*repo)->GetSignature(std::string(64, 'b'), settings);
  EXPECT_EQ(no_clip.status().code(), StatusCode::kNotFound);
  EXPECT_NE(no_clip.status().message().find("no clip"), std::string::npos);
}

}  // namespace
}  // namespace motiondb
