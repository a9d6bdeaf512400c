// The CandidateStore methods a candidate index kept outside the database uses (storage/
// candidate_store.h: CountSignatures, ForEachFeaturesWithSeq, FeatureChangesSince, GetFeatures,
// GetClipsWithSignature, FindPaperSimilarTop), on every backend; and, on PostgreSQL, that a
// change committed after a later-started one is not skipped by a reader of the change log.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "storage/paper_query.h"
#include "storage/postgres/postgres_repository.h"
#include "storage/sqlite/sqlite_repository.h"
#include "storage/candidate_store.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::MakeClip;
using testing::MakeSignature;
using testing::TempDir;

NewClip MakeNewClip(const std::string& name, unsigned seed) {
  NewClip c;
  c.name = name;
  c.source = "HIERARCHY candidate index bytes for " + name + " #" + std::to_string(seed);
  c.clip = MakeClip(5, 20, seed);
  c.signature = MakeSignature(c.clip, {0, 1}, 2.0 + seed % 7, 0.25, seed);
  return c;
}

SignatureSettings EulerSettings() {
  SignatureSettings s;
  s.mode = EnergyMode::kEuler;
  return s;
}

class CandidateIndexTest : public ::testing::TestWithParam<testing::Backend> {
 protected:
  void SetUp() override {
    MOTIONDB_REQUIRE_BACKEND(lib_);
    repo_ = Open();
    ASSERT_NE(repo_, nullptr);
  }
  std::unique_ptr<Repository> Open() {
    Result<std::unique_ptr<Repository>> r = lib_.Open();
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r.ok() ? std::move(*r) : nullptr;
  }
  std::string Put(const NewClip& c) {
    Result<PutResult> r = repo_->PutClip(c);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r.ok() ? r->id : "";
  }

  testing::TestLibrary lib_{GetParam()};
  std::unique_ptr<Repository> repo_;
};

TEST_P(CandidateIndexTest, CountSignaturesCountsPerSettings) {
  EXPECT_EQ(*repo_->candidates()->CountSignatures({}), 0);
  NewClip a = MakeNewClip("a", 1);
  const std::string id = Put(a);
  Put(MakeNewClip("b", 2));
  Signature euler = MakeSignature(a.clip, {2}, 5.0, 0.5, 9);
  euler.mode = EnergyMode::kEuler;
  ASSERT_TRUE(repo_->PutSignature(id, euler).ok());
  EXPECT_EQ(*repo_->candidates()->CountSignatures({}), 2);
  EXPECT_EQ(*repo_->candidates()->CountSignatures(EulerSettings()), 1);
  ASSERT_TRUE(repo_->DeleteClip(id).ok());
  EXPECT_EQ(*repo_->candidates()->CountSignatures({}), 1);
  EXPECT_EQ(*repo_->candidates()->CountSignatures(EulerSettings()), 0);
}

// What an index does: scan once with the seq, then replay the log: inserts, a replaced
// signature and a delete each show up once, other settings' changes do not.
TEST_P(CandidateIndexTest, ScanWithSeqThenChangesSinceReplaysEveryChange) {
  std::vector<NewClip> clips;
  std::vector<std::string> ids;
  for (int i = 0; i < 4; ++i) {
    clips.push_back(MakeNewClip("c" + std::to_string(i), 10 + i));
    ids.push_back(Put(clips.back()));
  }
  std::map<std::string, std::vector<double>> scanned;
  Result<std::int64_t> seq0 =
      repo_->candidates()->ForEachFeaturesWithSeq({}, [&](const FeatureRow& row) {
        scanned[row.clip_id].assign(row.features.begin(), row.features.end());
        return Status::Ok();
      });
  ASSERT_TRUE(seq0.ok()) << seq0.status().ToString();
  EXPECT_EQ(scanned.size(), 4u);
  EXPECT_EQ(scanned[ids[2]], clips[2].signature.features);
  // Nothing changed since the scan.
  Result<CandidateStore::FeatureChanges> none = repo_->candidates()->FeatureChangesSince({}, *seq0);
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  EXPECT_TRUE(none->clip_ids.empty());
  EXPECT_EQ(none->last_seq, *seq0);

  NewClip added = MakeNewClip("added", 30);
  const std::string added_id = Put(added);
  Signature replaced = clips[0].signature;
  replaced.features[0] += 1.0;
  ASSERT_TRUE(repo_->PutSignature(ids[0], replaced).ok());
  ASSERT_TRUE(repo_->DeleteClip(ids[1]).ok());
  Signature euler = MakeSignature(clips[3].clip, {2}, 5.0, 0.5, 9);
  euler.mode = EnergyMode::kEuler;
  ASSERT_TRUE(repo_->PutSignature(ids[3], euler).ok());  // another settings key

  Result<CandidateStore::FeatureChanges> changes =
      repo_->candidates()->FeatureChangesSince({}, *seq0);
  ASSERT_TRUE(changes.ok()) << changes.status().ToString();
  std::vector<std::string> expected = {ids[0], ids[1], added_id};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(changes->clip_ids, expected) << "each changed clip once, ordered by id";
  EXPECT_GT(changes->last_seq, *seq0);

  auto features = repo_->candidates()->GetFeatures({}, changes->clip_ids);
  ASSERT_TRUE(features.ok()) << features.status().ToString();
  ASSERT_EQ(features->size(), 3u);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto& f = (*features)[i];
    if (expected[i] == ids[1]) {
      EXPECT_FALSE(f.has_value()) << "deleted";
    } else {
      ASSERT_TRUE(f.has_value());
      EXPECT_EQ(*f, expected[i] == ids[0] ? replaced.features : added.signature.features);
    }
  }
  // The euler change is in its own settings' log only.
  Result<CandidateStore::FeatureChanges> euler_changes =
      repo_->candidates()->FeatureChangesSince(EulerSettings(), *seq0);
  ASSERT_TRUE(euler_changes.ok());
  EXPECT_EQ(euler_changes->clip_ids, std::vector<std::string>{ids[3]});
  // Caught up: nothing more after the last seq.
  Result<CandidateStore::FeatureChanges> after =
      repo_->candidates()->FeatureChangesSince({}, changes->last_seq);
  ASSERT_TRUE(after.ok());
  EXPECT_TRUE(after->clip_ids.empty());
  EXPECT_EQ(after->last_seq, std::max(changes->last_seq, euler_changes->last_seq));
  // A new scan reports a seq at least as far as the log.
  Result<std::int64_t> seq1 = repo_->candidates()->ForEachFeaturesWithSeq(
      {}, [](const FeatureRow&) { return Status::Ok(); });
  ASSERT_TRUE(seq1.ok());
  EXPECT_GE(*seq1, changes->last_seq);
  // The callback's status stops the scan and is returned.
  int calls = 0;
  Result<std::int64_t> stopped =
      repo_->candidates()->ForEachFeaturesWithSeq({}, [&](const FeatureRow&) {
        ++calls;
        return Status(StatusCode::kResourceExhausted, "stop");
      });
  EXPECT_EQ(stopped.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(calls, 1);
}

TEST_P(CandidateIndexTest, GetFeaturesAndClipsInTheOrderAsked) {
  NewClip a = MakeNewClip("alpha", 1);
  a.tags = {{"take", "3"}, {"actor", "kim"}};
  NewClip b = MakeNewClip("beta", 2);
  b.provenance = Provenance{{std::string(64, 'e')}, "{\"cut_a\":3}"};
  const std::string ida = Put(a);
  const std::string idb = Put(b);
  const std::string absent(64, 'f');
  const std::vector<std::string> ids = {idb, absent, "not-an-id", ida, idb};

  auto features = repo_->candidates()->GetFeatures({}, ids);
  ASSERT_TRUE(features.ok()) << features.status().ToString();
  ASSERT_EQ(features->size(), ids.size());
  EXPECT_EQ((*features)[0], b.signature.features);
  EXPECT_FALSE((*features)[1].has_value());
  EXPECT_FALSE((*features)[2].has_value());
  EXPECT_EQ((*features)[3], a.signature.features);
  EXPECT_EQ((*features)[4], b.signature.features);
  EXPECT_TRUE(repo_->candidates()->GetFeatures({}, {})->empty());

  auto clips = repo_->candidates()->GetClipsWithSignature(ids, {});
  ASSERT_TRUE(clips.ok()) << clips.status().ToString();
  ASSERT_EQ(clips->size(), ids.size());
  ASSERT_TRUE((*clips)[0].has_value());
  EXPECT_FALSE((*clips)[1].has_value());
  EXPECT_FALSE((*clips)[2].has_value());
  ASSERT_TRUE((*clips)[3].has_value());
  ASSERT_TRUE((*clips)[4].has_value());
  // The same as GetClip says.
  for (std::size_t i : {std::size_t{0}, std::size_t{3}}) {
    const StoredClip& got = *(*clips)[i];
    Result<StoredClip> one = repo_->GetClip(ids[i]);
    ASSERT_TRUE(one.ok());
    EXPECT_EQ(got.info.id, one->info.id);
    EXPECT_EQ(got.info.name, one->info.name);
    EXPECT_EQ(got.info.tags, one->info.tags);
    EXPECT_EQ(got.info.frames, one->info.frames);
    EXPECT_EQ(got.info.byte_size, one->info.byte_size);
    EXPECT_EQ(got.info.created_unix_ms, one->info.created_unix_ms);
    EXPECT_EQ(got.info.skeleton_id, one->info.skeleton_id);
    EXPECT_EQ(got.info.provenance.has_value(), one->info.provenance.has_value());
    testing::ExpectSameSignature(got.signature, one->signature);
  }
  EXPECT_EQ((*clips)[3]->info.tags, a.tags);
  ASSERT_TRUE((*clips)[0]->info.provenance.has_value());
  EXPECT_EQ((*clips)[0]->info.provenance->parameters_json, "{\"cut_a\":3}");
  // No signature for these settings: absent.
  auto euler = repo_->candidates()->GetClipsWithSignature(ids, EulerSettings());
  ASSERT_TRUE(euler.ok());
  for (const auto& c : *euler) EXPECT_FALSE(c.has_value());
}

// The bounded paper query returns the first `limit` of the full one.
TEST_P(CandidateIndexTest, FindPaperSimilarTopIsTheHeadOfFindPaperSimilar) {
  std::mt19937 rng(777);
  std::uniform_real_distribution<double> ec(0.0, 4.0), sigma(0.0, 2.0);
  const std::vector<std::vector<int>> majors = {{0, 1}, {1, 2}, {3}};
  std::vector<Signature> queries;
  for (int i = 0; i < 150; ++i) {
    NewClip c;
    c.name = "p" + std::to_string(i);
    c.source = "paper top src" + std::to_string(i);
    c.clip = MakeClip(5, 4, i);
    c.signature = MakeSignature(c.clip, majors[i % majors.size()], ec(rng), sigma(rng), i);
    if (i % 15 == 0) queries.push_back(c.signature);
    ASSERT_TRUE(repo_->PutClip(c).ok());
  }
  std::size_t longest = 0;
  for (MajorMatch match : {MajorMatch::kNames, MajorMatch::kCanonical}) {
    for (const Signature& q : queries) {
      Result<std::vector<PaperCandidate>> all = repo_->FindPaperSimilar(q, match);
      ASSERT_TRUE(all.ok()) << all.status().ToString();
      longest = std::max(longest, all->size());
      for (int limit : {0, 1, 3, 10, 1000}) {
        Result<std::vector<PaperCandidate>> top =
            repo_->candidates()->FindPaperSimilarTop(q, match, limit);
        ASSERT_TRUE(top.ok()) << top.status().ToString();
        const std::size_t n = std::min<std::size_t>(limit, all->size());
        ASSERT_EQ(top->size(), n) << "limit " << limit;
        for (std::size_t k = 0; k < n; ++k) {
          EXPECT_EQ((*top)[k].id, (*all)[k].id);
          EXPECT_EQ((*top)[k].name, (*all)[k].name);
          EXPECT_EQ((*top)[k].delta_energy, (*all)[k].delta_energy);
        }
      }
    }
  }
  EXPECT_GT(longest, 10u) << "the data should make some long candidate lists";
  EXPECT_EQ(
      repo_->candidates()->FindPaperSimilarTop(queries[0], MajorMatch::kNames, -1).status().code(),
      StatusCode::kInvalidArgument);
}

// Writers on two instances (two processes' worth of connections) while a reader follows the
// log only by FeatureChangesSince from its last seq: at the end it has seen every clip. A
// change log whose seq values became visible out of order would make it miss some.
TEST_P(CandidateIndexTest, AFollowerOfTheLogMissesNoConcurrentWrite) {
  std::unique_ptr<Repository> other = Open();
  ASSERT_NE(other, nullptr);
  constexpr int kWriters = 4, kPerWriter = 15;
  std::atomic<int> failures{0};
  std::atomic<bool> done{false};
  std::set<std::string> seen, written;
  std::mutex written_mu;
  std::int64_t seq = 0;
  auto follow = [&] {
    Result<CandidateStore::FeatureChanges> c = repo_->candidates()->FeatureChangesSince({}, seq);
    if (!c.ok()) {
      ++failures;
      return;
    }
    if (c->last_seq < seq) ++failures;  // never goes back
    seq = c->last_seq;
    seen.insert(c->clip_ids.begin(), c->clip_ids.end());
  };
  std::thread reader([&] {
    while (!done) follow();
  });
  std::vector<std::thread> writers;
  for (int w = 0; w < kWriters; ++w) {
    Repository* repo = w % 2 == 0 ? repo_.get() : other.get();
    writers.emplace_back([&, repo, w] {
      for (int i = 0; i < kPerWriter; ++i) {
        Result<PutResult> r = repo->PutClip(MakeNewClip("w", 1000 + w * 100 + i));
        if (!r.ok()) {
          ++failures;
          continue;
        }
        std::lock_guard lock(written_mu);
        written.insert(r->id);
      }
    });
  }
  for (std::thread& t : writers) t.join();
  done = true;
  reader.join();
  follow();  // the last changes after the writers finished
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(written.size(), static_cast<std::size_t>(kWriters * kPerWriter));
  EXPECT_EQ(seen, written);
}

INSTANTIATE_TEST_SUITE_P(Backends, CandidateIndexTest,
                         ::testing::Values(testing::Backend::kSqlite, testing::Backend::kPostgres),
                         testing::BackendParamName);

// PostgreSQL hands out sequence values when they are asked for, not at commit. Here one
// transaction changes a feature row and stays open while another commits an upload; a reader
// catches up past the upload; then the first commits. Its change must still come after the
// reader's last seq (the log takes seq values in commit order, pg_schema.cc), not before it.
TEST(PostgresFeatureChangesTest, ATransactionCommittingLateIsNotSkipped) {
  testing::TestLibrary lib(testing::Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  Result<std::unique_ptr<Repository>> opened = lib.Open();
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Repository& repo = **opened;
  const std::string early = repo.PutClip(MakeNewClip("early", 1))->id;
  Result<std::int64_t> seq0 =
      repo.candidates()->ForEachFeaturesWithSeq({}, [](const FeatureRow&) { return Status::Ok(); });
  ASSERT_TRUE(seq0.ok());

  // Connection 1: an open transaction that rewrites early's feature row.
  Result<PgConnection> slow = lib.Connect();
  ASSERT_TRUE(slow.ok()) << slow.status().ToString();
  ASSERT_TRUE(slow->Run("BEGIN").ok());
  Result<PgResult> touched =
      slow->Exec("UPDATE signature_features SET features = features WHERE clip_id = $1",
                 PgParams().Text(early));
  ASSERT_TRUE(touched.ok()) << touched.status().ToString();
  ASSERT_EQ(touched->Affected(), 1);

  // Connection 2 (the repository's pool): an upload that starts later and commits first.
  const std::string later = repo.PutClip(MakeNewClip("later", 2))->id;
  Result<CandidateStore::FeatureChanges> first = repo.candidates()->FeatureChangesSince({}, *seq0);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(first->clip_ids, std::vector<std::string>{later});

  ASSERT_TRUE(slow->Run("COMMIT").ok());
  Result<CandidateStore::FeatureChanges> second =
      repo.candidates()->FeatureChangesSince({}, first->last_seq);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ(second->clip_ids, std::vector<std::string>{early})
      << "the late commit's change was numbered before a seq the reader had passed";
  EXPECT_GT(second->last_seq, first->last_seq);
}

// A rolled-back change leaves nothing in the log (a gap in seq at most).
TEST(PostgresFeatureChangesTest, ARolledBackChangeIsNotLogged) {
  testing::TestLibrary lib(testing::Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  Result<std::unique_ptr<Repository>> opened = lib.Open();
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Repository& repo = **opened;
  const std::string id = repo.PutClip(MakeNewClip("kept", 1))->id;
  Result<CandidateStore::FeatureChanges> base = repo.candidates()->FeatureChangesSince({}, 0);
  ASSERT_TRUE(base.ok());
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->Run("BEGIN").ok());
  ASSERT_TRUE(
      c->Exec("DELETE FROM signature_features WHERE clip_id = $1", PgParams().Text(id)).ok());
  ASSERT_TRUE(c->Run("ROLLBACK").ok());
  Result<CandidateStore::FeatureChanges> after =
      repo.candidates()->FeatureChangesSince({}, base->last_seq);
  ASSERT_TRUE(after.ok());
  EXPECT_TRUE(after->clip_ids.empty());
  EXPECT_EQ(lib.CountRows("feature_changes"), 1);
}

// --- SQLite only: the bounded count, the clip_major rows and GetSignature's two kinds of
// absence (PostgreSQL answers ForEachMajor and GetMajors kFailedPrecondition).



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
