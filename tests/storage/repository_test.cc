// The Repository contract (storage/repository.h), checked on every backend.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "storage/content_id.h"
#include "storage/postgres/postgres_repository.h"
#include "storage/source_codec.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::MakeClip;
using testing::MakeSignature;
using testing::TempDir;

NewClip MakeNewClip(const std::string& name, unsigned seed, int joints = 5, int frames = 30) {
  NewClip c;
  c.name = name;
  c.clip = MakeClip(joints, frames, testing::NamedSeed(name, seed));
  c.source = testing::SourceOf(c.clip);
  c.signature = MakeSignature(c.clip, {0, 1}, 2.0 + seed % 7, 0.25, seed);
  return c;
}

const char* kAllTables[] = {"clips",       "skeletons",  "clip_tags",          "clip_sources",
                            "clip_motion", "signatures", "signature_features", "clip_major"};

// Every test runs on SQLite always and on PostgreSQL when MOTIONDB_TEST_POSTGRES is set.
class RepositoryTest : public ::testing::TestWithParam<testing::Backend> {
 protected:
  void SetUp() override {
    MOTIONDB_REQUIRE_BACKEND(lib_);
    repo_ = Reopen();
    ASSERT_NE(repo_, nullptr);
  }
  std::unique_ptr<Repository> Reopen(bool read_only = false) {
    Result<std::unique_ptr<Repository>> r = lib_.Open(read_only);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r.ok() ? std::move(*r) : nullptr;
  }
  std::int64_t CountRows(const std::string& table) { return lib_.CountRows(table); }

  testing::TestLibrary lib_{GetParam()};
  std::unique_ptr<Repository> repo_;
};

TEST_P(RepositoryTest, PutThenGetReturnsEverything) {
  NewClip in = MakeNewClip("walk_01", 3);
  in.tags = {{"action", "walk"}, {"style", "happy"}};
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  EXPECT_TRUE(put->created);
  EXPECT_EQ(put->id, ContentId(in.source));
  EXPECT_EQ(put->id.size(), 64u);

  Result<StoredClip> got = repo_->GetClip(put->id);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  const ClipInfo& info = got->info;
  EXPECT_EQ(info.id, put->id);
  EXPECT_EQ(info.name, "walk_01");
  EXPECT_EQ(info.tags, in.tags);
  EXPECT_EQ(info.frames, 30);
  EXPECT_EQ(info.frame_time, in.clip.motion.frame_time);
  EXPECT_EQ(info.joints, 5);
  EXPECT_EQ(info.channels, in.clip.skeleton.channel_count);
  EXPECT_EQ(info.byte_size, static_cast<std::int64_t>(in.source.size()));
  EXPECT_EQ(info.skeleton_id.size(), 64u);
  EXPECT_GT(info.created_unix_ms, 1'600'000'000'000);
  EXPECT_FALSE(info.provenance.has_value());
  testing::ExpectSameSignature(in.signature, got->signature);

  Result<Clip> data = repo_->GetClipData(put->id);
  ASSERT_TRUE(data.ok()) << data.status().ToString();
  testing::ExpectSameClip(in.clip, *data);

  Result<std::string> source = repo_->GetClipSource(put->id);
  ASSERT_TRUE(source.ok());
  EXPECT_EQ(*source, in.source);

  Result<StoredSkeleton> sk = repo_->GetSkeleton(info.skeleton_id);
  ASSERT_TRUE(sk.ok()) << sk.status().ToString();
  EXPECT_EQ(sk->mapping.rig, "generic");
  EXPECT_EQ(sk->mapping.canonical, in.signature.mapping.canonical);
  EXPECT_EQ(sk->skeleton.joints.size(), 5u);
}

// A clip's motion is stored once, as its source: GetClipData parses the source again and gives
// the values PutClip was given bit for bit, for a small clip (compressed source) and for one
// past kMaxCompressedSourceBytes (raw source).
TEST_P(RepositoryTest, TheMotionIsItsSourceParsedAgainNotASecondCopy) {
  // 6,000 frames: a raw source (past kMaxCompressedSourceBytes); 30,000: one that PostgreSQL
  // is sent in pieces (past kPgCopySourceBytes).
  for (int frames : {30, 6'000, 30'000}) {
    NewClip in = MakeNewClip("once_" + std::to_string(frames), 11, 12, frames);
    Result<PutResult> put = repo_->PutClip(in);
    ASSERT_TRUE(put.ok()) << put.status().ToString();
    Result<Clip> data = repo_->GetClipData(put->id);
    ASSERT_TRUE(data.ok()) << data.status().ToString();
    testing::ExpectSameClip(in.clip, *data);
  }
  EXPECT_GT(MakeNewClip("once_6000", 11, 12, 6'000).source.size(), kMaxCompressedSourceBytes);
  EXPECT_GT(MakeNewClip("once_30000", 11, 12, 30'000).source.size(), kPgCopySourceBytes);
  EXPECT_EQ(CountRows("clip_sources"), 3);
  EXPECT_EQ(CountRows("clip_motion"), 0);
}

// A stored source the reader no longer accepts (a damaged row, or a reader change that forgot
// to keep such clips' motion) is a server fault naming the clip and where the parse failed,
// never an empty or made-up clip; the clip's metadata and source stay readable.
TEST_P(RepositoryTest, AStoredSourceThatNoLongerParsesIsAnInternalErrorNamingTheClip) {
  NewClip in = MakeNewClip("unparsable", 4);
  in.source = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n";  // cut short
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  Result<Clip> data = repo_->GetClipData(put->id);
  ASSERT_EQ(data.status().code(), StatusCode::kInternal) << data.status().ToString();
  EXPECT_NE(data.status().message().find(put->id), std::string::npos) << data.status().ToString();
  EXPECT_NE(data.status().message().find("no longer parses: 5:1:"), std::string::npos)
      << data.status().ToString();
  EXPECT_TRUE(repo_->GetClip(put->id).ok());
  EXPECT_EQ(*repo_->GetClipSource(put->id), in.source);
}

TEST_P(RepositoryTest, SameBytesTwiceIsTheSameClipAndChangesNothing) {
  NewClip a = MakeNewClip("first", 1);
  Result<PutResult> p1 = repo_->PutClip(a);
  ASSERT_TRUE(p1.ok());
  NewClip again = MakeNewClip("first", 1);
  again.name = "renamed";
  again.tags = {{"k", "v"}};
  Result<PutResult> p2 = repo_->PutClip(again);
  ASSERT_TRUE(p2.ok());
  EXPECT_FALSE(p2->created);
  EXPECT_EQ(p1->id, p2->id);
  Result<StoredClip> got = repo_->GetClip(p1->id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->info.name, "first");
  EXPECT_TRUE(got->info.tags.empty());
  EXPECT_EQ(repo_->GetStats()->clips, 1);
}

TEST_P(RepositoryTest, SkeletonsAreDeduplicated) {
  for (unsigned s = 0; s < 4; ++s)
    ASSERT_TRUE(repo_->PutClip(MakeNewClip("c" + std::to_string(s), s)).ok());
  NewClip other = MakeNewClip("other", 9, /*joints=*/7);
  ASSERT_TRUE(repo_->PutClip(other).ok());
  Result<RepositoryStats> stats = repo_->GetStats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->clips, 5);
  EXPECT_EQ(stats->skeletons, 2);
  EXPECT_EQ(stats->total_frames, 5 * 30);
  EXPECT_GT(stats->database_bytes, 0);
}

TEST_P(RepositoryTest, ValidationMatrix) {
  struct Case {
    const char* what;
    std::function<void(NewClip&)> edit;
  };
  const std::vector<Case> cases = {
      {"empty name", [](NewClip& c) { c.name.clear(); }},
      {"name too long", [](NewClip& c) { c.name.assign(1025, 'a'); }},
      {"name with NUL", [](NewClip& c) { c.name = std::string("a\0b", 3); }},
      {"tag key empty",
       [](NewClip& c) {
         c.tags = {{"", "v"}};
       }},
      {"tag key bad char",
       [](NewClip& c) {
         c.tags = {{"a b", "v"}};
       }},
      {"tag key quote",
       [](NewClip& c) {
         c.tags = {{"k'", "v"}};
       }},
      {"tag key too long",
       [](NewClip& c) {
         c.tags = {{std::string(65, 'k'), "v"}};
       }},
      {"tag value too long",
       [](NewClip& c) {
         c.tags = {{"k", std::string(257, 'v')}};
       }},
      {"too many tags",
       [](NewClip& c) {
         for (int i = 0; i < 65; ++i) c.tags["k" + std::to_string(i)] = "v";
       }},
      {"signature joint count", [](NewClip& c) { c.signature.joint_names.pop_back(); }},
      {"signature frames", [](NewClip& c) { c.signature.frames += 1; }},
      {"signature no clusters", [](NewClip& c) { c.signature.grouping.clusters.clear(); }},
      {"motion size", [](NewClip& c) { c.clip.motion.values.pop_back(); }},
      {"channels mismatch", [](NewClip& c) { c.clip.motion.channels -= 1; }},
      {"bad parent id",
       [](NewClip& c) {
         c.provenance = Provenance{{"not-an-id"}, "{}"};
       }},
  };
  for (const Case& k : cases) {
    NewClip c = MakeNewClip("valid", 5);
    k.edit(c);
    Result<PutResult> r = repo_->PutClip(c);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << k.what;
  }
  // Limits themselves are accepted.
  NewClip edge = MakeNewClip(std::string(1024, 'n'), 6);
  for (int i = 0; i < 64; ++i) edge.tags["k." + std::to_string(i)] = std::string(256, 'v');
  edge.tags[std::string(64, 'K')] = "";
  edge.tags.erase("k.0");
  EXPECT_TRUE(repo_->PutClip(edge).ok());
  for (const char* t : kAllTables) {
    if (std::string(t) == "clip_tags" || std::string(t) == "clip_motion") continue;
    EXPECT_EQ(CountRows(t), 1) << t;
  }
}

TEST_P(RepositoryTest, FailedPutLeavesNothing) {
  ASSERT_TRUE(repo_->PutClip(MakeNewClip("keep", 1)).ok());
  std::map<std::string, std::int64_t> before;
  for (const char* t : kAllTables) before[t] = CountRows(t);

  // A signature that passes validation but violates a schema constraint (sigma >= 0) on the
  // last insert of the transaction, after clip, tags, source, motion and skeleton rows.
  NewClip bad = MakeNewClip("bad", 2, /*joints=*/8);  // a new skeleton too
  bad.tags = {{"a", "b"}};
  bad.signature.grouping.clusters[0].stddev = -1.0;
  Result<PutResult> r = repo_->PutClip(bad);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << r.status().ToString();
  for (const char* t : kAllTables) EXPECT_EQ(CountRows(t), before[t]) << t;
  EXPECT_EQ(repo_->GetClip(ContentId(bad.source)).status().code(), StatusCode::kNotFound);

  // NaN EC (stored as NULL by SQLite) also fails the NOT NULL constraint.
  bad.signature.grouping.clusters[0].stddev = 0.1;
  bad.signature.grouping.clusters[0].energy = std::nan("");
  EXPECT_FALSE(repo_->PutClip(bad).ok());
  for (const char* t : kAllTables) EXPECT_EQ(CountRows(t), before[t]) << t;

  // And the repository still works afterwards.
  bad.signature.grouping.clusters[0].energy = 1.0;
  EXPECT_TRUE(repo_->PutClip(bad).ok());
}

// A caller that gives up while its clip is written (CancelCheck, asked right before the
// COMMIT) gets kCancelled and nothing of the clip is stored; one that does not give up is
// stored as usual.
TEST_P(RepositoryTest, PutClipCancelledBeforeItsCommitStoresNothing) {
  ASSERT_TRUE(repo_->PutClip(MakeNewClip("keep", 1)).ok());
  std::map<std::string, std::int64_t> before;
  for (const char* t : kAllTables) before[t] = CountRows(t);
  int asked = 0;
  NewClip late = MakeNewClip("late", 2, /*joints=*/8);  // a new skeleton too
  late.tags = {{"a", "b"}};
  Result<PutResult> r = repo_->PutClip(late, [&] {
    ++asked;
    return true;
  });
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled) << r.status().ToString();
  EXPECT_GE(asked, 1);
  for (const char* t : kAllTables) EXPECT_EQ(CountRows(t), before[t]) << t;
  EXPECT_EQ(repo_->GetClip(ContentId(late.source)).status().code(), StatusCode::kNotFound);

  Result<PutResult> kept = repo_->PutClip(late, [] { return false; });
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  EXPECT_TRUE(kept->created);
  EXPECT_TRUE(repo_->GetClip(kept->id).ok());
}

// Concurrent uploads share one transaction on SQLite (group commit): the ones whose callers
// gave up are left out of it, the others are stored, each answered for itself.
TEST_P(RepositoryTest, ConcurrentPutsCancelledBeforeTheCommitAreLeftOutAlone) {
  constexpr int kThreads = 8;
  constexpr int kEach = 6;
  std::atomic<int> stored{0}, cancelled{0}, other{0};
  std::vector<std::thread> writers;
  for (int t = 0; t < kThreads; ++t) {
    writers.emplace_back([&, t] {
      for (int i = 0; i < kEach; ++i) {
        const unsigned seed = 100 + t * kEach + i;
        const bool give_up = (t + i) % 2 == 0;
        Result<PutResult> r = repo_->PutClip(MakeNewClip("c" + std::to_string(seed), seed),
                                             [give_up] { return give_up; });
        if (r.ok() && r->created && !give_up) {
          ++stored;
        } else if (!r.ok() && r.status().code() == StatusCode::kCancelled && give_up) {
          ++cancelled;
        } else {
          ++other;
        }
      }
    });
  }
  for (std::thread& w : writers) w.join();
  EXPECT_EQ(other.load(), 0);
  EXPECT_EQ(stored.load(), kThreads * kEach / 2);
  EXPECT_EQ(cancelled.load(), kThreads * kEach / 2);
  EXPECT_EQ(CountRows("clips"), kThreads * kEach / 2);
  EXPECT_EQ(CountRows("clip_sources"), kThreads * kEach / 2);
  for (int t = 0; t < kThreads; ++t) {
    for (int i = 0; i < kEach; ++i) {
      const unsigned seed = 100 + t * kEach + i;
      const bool give_up = (t + i) % 2 == 0;
      const std::string source = MakeNewClip("c" + std::to_string(seed), seed).source;
      EXPECT_EQ(repo_->GetClip(ContentId(source)).ok(), !give_up) << seed;
    }
  }
}

TEST_P(RepositoryTest, ReadOnlyDatabaseRefusesWritesAsUnavailable) {
  Result<PutResult> put = repo_->PutClip(MakeNewClip("x", 1));
  ASSERT_TRUE(put.ok());
  repo_.reset();
  std::unique_ptr<Repository> r = Reopen(/*read_only=*/true);
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(r->GetClip(put->id).ok());
  Result<PutResult> w = r->PutClip(MakeNewClip("y", 2));
  EXPECT_EQ(w.status().code(), StatusCode::kUnavailable) << w.status().ToString();
  EXPECT_EQ(r->DeleteClip(put->id).code(), StatusCode::kUnavailable);
  EXPECT_EQ(r->GetStats()->clips, 1);
}

TEST_P(RepositoryTest, NotFoundAndMalformedIds) {
  const std::string absent(64, 'a');
  EXPECT_EQ(repo_->GetClip(absent).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(repo_->GetClipData(absent).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(repo_->GetClipSource(absent).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(repo_->DeleteClip(absent).code(), StatusCode::kNotFound);
  EXPECT_EQ(repo_->GetSignature(absent, {}).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(repo_->GetSkeleton(absent).status().code(), StatusCode::kNotFound);
  for (std::string bad : {std::string(""), std::string(63, 'a'), std::string(64, 'A'),
                          std::string(64, 'g'), std::string("' OR 1=1 --")}) {
    EXPECT_EQ(repo_->GetClip(bad).status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_EQ(repo_->DeleteClip(bad).code(), StatusCode::kInvalidArgument) << bad;
  }
}

TEST_P(RepositoryTest, SourceReadsInChunks) {
  NewClip c = MakeNewClip("big", 4);
  c.source.clear();
  for (int i = 0; i < 300000; ++i) c.source += static_cast<char>(i * 7 % 251);
  Result<PutResult> put = repo_->PutClip(c);
  ASSERT_TRUE(put.ok());
  std::string joined;
  for (std::int64_t off = 0;; off += 65536) {
    Result<std::string> chunk = repo_->ReadClipSource(put->id, off, 65536);
    ASSERT_TRUE(chunk.ok()) << chunk.status().ToString();
    if (chunk->empty()) break;
    EXPECT_LE(chunk->size(), 65536u);
    joined += *chunk;
  }
  EXPECT_EQ(joined, c.source);
  EXPECT_TRUE(repo_->ReadClipSource(put->id, 1 << 30, 10)->empty());
  EXPECT_EQ(repo_->ReadClipSource(put->id, -1, 10).status().code(), StatusCode::kInvalidArgument);
}

TEST_P(RepositoryTest, DeleteRemovesEverythingButKeepsChildren) {
  NewClip a = MakeNewClip("parent_a", 1);
  NewClip b = MakeNewClip("parent_b", 2, /*joints=*/6);
  const std::string ida = repo_->PutClip(a)->id;
  const std::string idb = repo_->PutClip(b)->id;
  NewClip child = MakeNewClip("child", 3);
  child.provenance = Provenance{{ida, idb}, R"({"cut_a":10,"cut_b":5})"};
  const std::string idc = repo_->PutClip(child)->id;

  ASSERT_TRUE(repo_->DeleteClip(idb).ok());
  EXPECT_EQ(repo_->GetClip(idb).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(repo_->DeleteClip(idb).code(), StatusCode::kNotFound);
  // b's skeleton (6 joints) was used by b only.
  EXPECT_EQ(repo_->GetStats()->skeletons, 1);
  Result<StoredClip> c = repo_->GetClip(idc);
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->info.provenance.has_value());
  EXPECT_EQ(c->info.provenance->parent_ids, (std::vector<std::string>{ida, idb}));
  EXPECT_EQ(c->info.provenance->parameters_json, R"({"cut_a":10,"cut_b":5})");

  ASSERT_TRUE(repo_->DeleteClip(ida).ok());
  ASSERT_TRUE(repo_->DeleteClip(idc).ok());
  for (const char* t : kAllTables) EXPECT_EQ(CountRows(t), 0) << t;
}

TEST_P(RepositoryTest, ReopenKeepsEverything) {
  NewClip in = MakeNewClip("persist", 8);
  in.tags = {{"t", "1"}};
  const std::string id = repo_->PutClip(in)->id;
  ListClipsRequest req;
  req.page_size = 1;
  ASSERT_TRUE(repo_->PutClip(MakeNewClip("persist2", 9)).ok());
  const std::string token = repo_->ListClips(req)->next_page_token;
  ASSERT_FALSE(token.empty());
  repo_.reset();

  std::unique_ptr<Repository> again = Reopen();
  ASSERT_NE(again, nullptr);
  Result<StoredClip> got = again->GetClip(id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->info.tags, in.tags);
  testing::ExpectSameSignature(in.signature, got->signature);
  testing::ExpectSameClip(in.clip, *again->GetClipData(id));
  EXPECT_EQ(*again->GetClipSource(id), in.source);
  // A token issued before the restart still works.
  req.page_token = token;
  Result<ClipPage> page = again->ListClips(req);
  ASSERT_TRUE(page.ok()) << page.status().ToString();
  ASSERT_EQ(page->clips.size(), 1u);
  EXPECT_EQ(page->clips[0].name, "persist2");
}

TEST_P(RepositoryTest, ListPagesInNameOrderWithFilters) {
  std::vector<std::pair<std::string, std::string>> expected;  // (name, id)
  for (int i = 0; i < 25; ++i) {
    NewClip c = MakeNewClip("clip_" + std::to_string(i % 10) + "_" + std::to_string(i), i);
    c.tags = {{"action", i % 3 == 0 ? "walk" : "run"}, {"i", std::to_string(i)}};
    if (i % 5 == 0) c.name = "dup";  // equal names: ordered by id
    expected.emplace_back(c.name, repo_->PutClip(c)->id);
  }
  std::sort(expected.begin(), expected.end());

  for (int page_size : {1, 4, 7, 25, 100}) {
    std::vector<std::pair<std::string, std::string>> seen;
    ListClipsRequest req;
    req.page_size = page_size;
    int pages = 0;
    do {
      Result<ClipPage> page = repo_->ListClips(req);
      ASSERT_TRUE(page.ok()) << page.status().ToString();
      EXPECT_LE(static_cast<int>(page->clips.size()), page_size);
      for (const ClipInfo& c : page->clips) seen.emplace_back(c.name, c.id);
      req.page_token = page->next_page_token;
      ++pages;
    } while (!req.page_token.empty());
    EXPECT_EQ(seen, expected) << "page_size " << page_size;
    EXPECT_EQ(pages,
              (25 + page_size - 1) / page_size + (25 % page_size == 0 && page_size < 25 ? 0 : 0));
  }

  ListClipsRequest walk;
  walk.filter.tags = {{"action", "walk"}};
  Result<ClipPage> w = repo_->ListClips(walk);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->clips.size(), 9u);  // i = 0, 3, ..., 24
  for (const ClipInfo& c : w->clips) EXPECT_EQ(c.tags.at("action"), "walk");

  ListClipsRequest both;
  both.filter.tags = {{"action", "walk"}, {"i", "3"}};
  ASSERT_EQ(repo_->ListClips(both)->clips.size(), 1u);

  ListClipsRequest prefix;
  prefix.filter.name_prefix = "clip_1";
  Result<ClipPage> p = repo_->ListClips(prefix);
  ASSERT_TRUE(p.ok());
  std::set<std::string> names;
  for (const ClipInfo& c : p->clips) names.insert(c.name);
  EXPECT_EQ(names, (std::set<std::string>{"clip_1_1", "clip_1_11", "clip_1_21"}));

  ListClipsRequest prefix_and_tag;
  prefix_and_tag.filter.name_prefix = "clip_1";
  prefix_and_tag.filter.tags = {{"action", "walk"}};
  ASSERT_EQ(repo_->ListClips(prefix_and_tag)->clips.size(), 1u);  // clip_1_21

  ListClipsRequest none;
  none.filter.name_prefix = "zzz";
  EXPECT_TRUE(repo_->ListClips(none)->clips.empty());
}

// ListClipsRequest.include_total: the count of every clip matching the filter, whichever page
// is asked for; left out (nullopt) unless asked, because it reads every matching row.
TEST_P(RepositoryTest, TotalCountsTheFilterOnlyWhenAsked) {
  for (int i = 0; i < 25; ++i) {
    NewClip c = MakeNewClip("clip_" + std::to_string(i % 10) + "_" + std::to_string(i), i);
    c.tags = {{"action", i % 3 == 0 ? "walk" : "run"}, {"i", std::to_string(i)}};
    ASSERT_TRUE(repo_->PutClip(c).ok());
  }
  ListClipsRequest plain;
  plain.page_size = 4;
  Result<ClipPage> uncounted = repo_->ListClips(plain);
  ASSERT_TRUE(uncounted.ok()) << uncounted.status().ToString();
  EXPECT_EQ(uncounted->clips.size(), 4u);
  EXPECT_FALSE(uncounted->total_clips.has_value());

  ListClipsRequest req;
  req.page_size = 7;
  req.include_total = true;
  int pages = 0;
  do {
    Result<ClipPage> page = repo_->ListClips(req);
    ASSERT_TRUE(page.ok()) << page.status().ToString();
    EXPECT_EQ(page->total_clips, 25) << "page " << pages << " counts the whole library";
    req.page_token = page->next_page_token;
    ++pages;
  } while (!req.page_token.empty());
  EXPECT_EQ(pages, 4);

  auto total = [this](Tags tags, std::string prefix, int page_size) -> std::optional<std::int64_t> {
    ListClipsRequest r;
    r.filter.tags = std::move(tags);
    r.filter.name_prefix = std::move(prefix);
    r.page_size = page_size;
    r.include_total = true;
    Result<ClipPage> page = repo_->ListClips(r);
    EXPECT_TRUE(page.ok()) << page.status().ToString();
    return page.ok() ? page->total_clips : std::nullopt;
  };
  EXPECT_EQ(total({{"action", "walk"}}, "", 100), 9);  // i = 0, 3, ..., 24
  EXPECT_EQ(total({{"action", "walk"}}, "", 2), 9) << "the filter's count, not the page's";
  EXPECT_EQ(total({{"action", "walk"}, {"i", "3"}}, "", 100), 1);
  EXPECT_EQ(total({}, "clip_1", 1), 3);  // clip_1_1, clip_1_11, clip_1_21
  EXPECT_EQ(total({{"action", "walk"}}, "clip_1", 100), 1);
  EXPECT_EQ(total({}, "zzz", 100), 0);
  EXPECT_EQ(total({{"action", "jump"}}, "", 100), 0);
}

TEST_P(RepositoryTest, PrefixWithHighBytes) {
  const std::string hi = "\xff\xff";
  for (std::string name : {std::string("a\xff"),
                           std::string("a\xff\xff"
                                       "b"),
                           std::string("b"), hi, hi + "x"}) {
    NewClip c = MakeNewClip(name, static_cast<unsigned>(name.size() * 31 + name.back()));
    c.source += name;
    ASSERT_TRUE(repo_->PutClip(c).ok());
  }
  ListClipsRequest req;
  req.include_total = true;
  req.filter.name_prefix = "a\xff";
  EXPECT_EQ(repo_->ListClips(req)->clips.size(), 2u);
  EXPECT_EQ(repo_->ListClips(req)->total_clips, 2);
  req.filter.name_prefix = hi;
  EXPECT_EQ(repo_->ListClips(req)->clips.size(), 2u);
  EXPECT_EQ(repo_->ListClips(req)->total_clips, 2);
}

TEST_P(RepositoryTest, PageTokensNeverIssuedAreRejected) {
  for (int i = 0; i < 5; ++i)
    ASSERT_TRUE(repo_->PutClip(MakeNewClip("n" + std::to_string(i), i)).ok());
  ListClipsRequest req;
  req.page_size = 2;
  Result<ClipPage> first = repo_->ListClips(req);
  ASSERT_TRUE(first.ok());
  const std::string token = first->next_page_token;
  ASSERT_FALSE(token.empty());

  std::string flipped = token;
  flipped[10] = flipped[10] == '0' ? '1' : '0';
  for (const std::string& bad :
       {std::string("garbage"), std::string("00"), token.substr(0, token.size() - 2), flipped,
        token + "00", std::string("' OR 1=1 --")}) {
    ListClipsRequest r = req;
    r.page_token = bad;
    EXPECT_EQ(repo_->ListClips(r).status().code(), StatusCode::kInvalidArgument) << bad;
  }
  // A genuine token with a different filter.
  ListClipsRequest other = req;
  other.page_token = token;
  other.filter.name_prefix = "n";
  EXPECT_EQ(repo_->ListClips(other).status().code(), StatusCode::kInvalidArgument);
  // A token from another database.
  testing::TestLibrary other_library(GetParam());
  Result<std::unique_ptr<Repository>> other_opened = other_library.Open();
  ASSERT_TRUE(other_opened.ok()) << other_opened.status().ToString();
  std::unique_ptr<Repository> other_repo = std::move(*other_opened);
  ListClipsRequest foreign = req;
  foreign.page_token = token;
  EXPECT_EQ(other_repo->ListClips(foreign).status().code(), StatusCode::kInvalidArgument);
  // Negative page size and bad filter key.
  ListClipsRequest neg;
  neg.page_size = -1;
  EXPECT_EQ(repo_->ListClips(neg).status().code(), StatusCode::kInvalidArgument);
  ListClipsRequest badkey;
  badkey.filter.tags = {{"a'b", "c"}};
  EXPECT_EQ(repo_->ListClips(badkey).status().code(), StatusCode::kInvalidArgument);
}

TEST_P(RepositoryTest, SqlInjectionIsHarmless) {
  const std::string evil = "x'); DROP TABLE clips; --";
  NewClip c = MakeNewClip(evil, 1);
  c.tags = {{"k", "' OR '1'='1"}, {"drop", "\"; DELETE FROM clip_tags; --"}};
  Result<PutResult> put = repo_->PutClip(c);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  ASSERT_TRUE(repo_->PutClip(MakeNewClip("innocent", 2)).ok());
  EXPECT_EQ(repo_->GetClip(put->id)->info.name, evil);
  EXPECT_EQ(repo_->GetClip(put->id)->info.tags, c.tags);

  ListClipsRequest req;
  req.filter.name_prefix = "x') OR 1=1 --";
  EXPECT_TRUE(repo_->ListClips(req)->clips.empty());
  req.filter.name_prefix = "%";
  EXPECT_TRUE(repo_->ListClips(req)->clips.empty()) << "prefix must not be a LIKE pattern";
  req.filter.name_prefix = "x'";
  EXPECT_EQ(repo_->ListClips(req)->clips.size(), 1u);
  ListClipsRequest tag;
  tag.filter.tags = {{"k", "' OR '1'='1"}};
  EXPECT_EQ(repo_->ListClips(tag)->clips.size(), 1u);
  tag.filter.tags = {{"k", "anything' OR '1'='1"}};
  EXPECT_TRUE(repo_->ListClips(tag)->clips.empty());
  EXPECT_EQ(repo_->GetStats()->clips, 2);
}

TEST_P(RepositoryTest, SignaturesPerSettings) {
  NewClip in = MakeNewClip("s", 1);
  const std::string id = repo_->PutClip(in)->id;
  Signature euler = MakeSignature(in.clip, {2}, 9.0, 1.0, 77);
  euler.mode = EnergyMode::kEuler;
  euler.requested_clusters = 3;
  ASSERT_TRUE(repo_->PutSignature(id, euler).ok());
  Result<Signature> got = repo_->GetSignature(id, SignatureSettings::Of(euler));
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  testing::ExpectSameSignature(euler, *got);
  // The default one is untouched and still the one GetClip returns.
  testing::ExpectSameSignature(in.signature, *repo_->GetSignature(id, {}));
  testing::ExpectSameSignature(in.signature, repo_->GetClip(id)->signature);
  // Replacing the same settings replaces the index row too.
  euler.grouping.clusters[0].energy = 50.0;
  ASSERT_TRUE(repo_->PutSignature(id, euler).ok());
  EXPECT_EQ(CountRows("clip_major"), 2);
  EXPECT_EQ(repo_->FindPaperSimilar(euler)->size(), 1u);
  SignatureSettings missing;
  missing.requested_clusters = 5;
  EXPECT_EQ(repo_->GetSignature(id, missing).status().code(), StatusCode::kNotFound);
  Signature wrong = MakeSignature(MakeClip(3, 30, 1), {0}, 1, 1);
  EXPECT_EQ(repo_->PutSignature(id, wrong).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(repo_->PutSignature(std::string(64, 'b'), euler).code(), StatusCode::kNotFound);
}

TEST_P(RepositoryTest, ExtraSignaturesAreStoredWithTheClip) {
  NewClip in = MakeNewClip("extras", 1);
  Signature euler = MakeSignature(in.clip, {3}, 4.0, 1.0, 5);
  euler.mode = EnergyMode::kEuler;
  Signature k2 = MakeSignature(in.clip, {2}, 6.0, 1.0, 6);
  k2.requested_clusters = 2;
  in.extra_signatures = {euler, k2};
  const std::string id = repo_->PutClip(in)->id;
  testing::ExpectSameSignature(euler, *repo_->GetSignature(id, SignatureSettings::Of(euler)));
  testing::ExpectSameSignature(k2, *repo_->GetSignature(id, SignatureSettings::Of(k2)));
  testing::ExpectSameSignature(in.signature, repo_->GetClip(id)->signature);
  EXPECT_EQ(CountRows("signatures"), 3);

  // A bad extra signature fails the whole put; duplicate settings are refused.
  NewClip bad = MakeNewClip("bad_extras", 2);
  Signature broken = MakeSignature(bad.clip, {1}, 1.0, 0.5, 7);
  broken.mode = EnergyMode::kPaper;
  broken.grouping.clusters[0].stddev = -2;  // violates clip_major's CHECK
  bad.extra_signatures = {broken};
  EXPECT_EQ(repo_->PutClip(bad).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(repo_->GetClip(ContentId(bad.source)).status().code(), StatusCode::kNotFound);
  bad.extra_signatures = {bad.signature};
  EXPECT_EQ(repo_->PutClip(bad).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CountRows("clips"), 1);
}

// The paper's criterion straight from its definition, over every stored signature.
std::vector<std::string> BruteForcePaper(Repository& repo, const Signature& q, MajorMatch match) {
  auto key = [match](const Signature& s) {
    std::vector<std::string> names;
    for (int j : s.grouping.clusters[0].joints) {
      if (match == MajorMatch::kNames) {
        names.push_back(s.joint_names[j]);
      } else {
        if (s.mapping.canonical[j].empty()) return std::string();
        names.push_back(s.mapping.canonical[j]);
      }
    }
    std::sort(names.begin(), names.end());
    std::string k;
    for (const std::string& n : names) k += n + "|";
    return k;
  };
  const std::string qk = key(q);
  std::vector<std::string> out;
  EXPECT_TRUE(repo.ForEachSignature(SignatureSettings::Of(q),
                                    [&](std::string_view id, const Signature& s) {
                                      const double d = std::fabs(s.grouping.clusters[0].energy -
                                                                 q.grouping.clusters[0].energy);
                                      if (!qk.empty() && key(s) == qk &&
                                          d <= std::min(s.grouping.clusters[0].stddev,
                                                        q.grouping.clusters[0].stddev)) {
                                        out.emplace_back(id);
                                      }
                                      return Status::Ok();
                                    })
                  .ok());
  std::sort(out.begin(), out.end());
  return out;
}

TEST_P(RepositoryTest, PaperIndexMatchesBruteForce) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> ec(0.0, 10.0), sigma(0.0, 1.5);
  const std::vector<std::vector<int>> majors = {{0, 1}, {1, 2}, {0, 1, 2}, {4}, {3}};
  std::vector<Signature> queries;
  for (int i = 0; i < 300; ++i) {
    NewClip c;
    c.name = "p" + std::to_string(i);
    c.source = "src" + std::to_string(i);
    c.clip = MakeClip(5, 4, i);
    c.signature = MakeSignature(c.clip, majors[i % majors.size()], ec(rng), sigma(rng), i);
    if (i % 10 == 0) queries.push_back(c.signature);
    ASSERT_TRUE(repo_->PutClip(c).ok());
  }
  for (int i = 0; i < 20; ++i) {  // queries that are not stored clips
    Clip clip = MakeClip(5, 4, 1000 + i);
    queries.push_back(MakeSignature(clip, majors[i % majors.size()], ec(rng), sigma(rng), i));
  }
  std::size_t total = 0;
  for (MajorMatch match : {MajorMatch::kNames, MajorMatch::kCanonical}) {
    for (const Signature& q : queries) {
      Result<std::vector<PaperCandidate>> got = repo_->FindPaperSimilar(q, match);
      ASSERT_TRUE(got.ok()) << got.status().ToString();
      std::vector<std::string> ids;
      for (std::size_t k = 0; k < got->size(); ++k) {
        ids.push_back((*got)[k].id);
        if (k) {
          EXPECT_LE((*got)[k - 1].delta_energy, (*got)[k].delta_energy);
        }
      }
      std::sort(ids.begin(), ids.end());
      EXPECT_EQ(ids, BruteForcePaper(*repo_, q, match));
      total += ids.size();
    }
  }
  EXPECT_GT(total, 40u) << "the test data should produce matches";
}

TEST_P(RepositoryTest, FeatureScanSeesEverySignatureInIdOrder) {
  std::map<std::string, std::vector<double>> expected;
  for (int i = 0; i < 12; ++i) {
    NewClip c = MakeNewClip("f" + std::to_string(i), i);
    expected[repo_->PutClip(c)->id] = c.signature.features;
  }
  std::map<std::string, std::vector<double>> seen;
  std::string last;
  ASSERT_TRUE(repo_
                  ->ForEachFeatures({},
                                    [&](const FeatureRow& row) {
                                      EXPECT_LT(last, row.clip_id);
                                      last = row.clip_id;
                                      seen[row.clip_id].assign(row.features.begin(),
                                                               row.features.end());
                                      return Status::Ok();
                                    })
                  .ok());
  EXPECT_EQ(seen, expected);
  int calls = 0;
  Status stop = repo_->ForEachFeatures({}, [&](const FeatureRow&) {
    ++calls;
    return Status(StatusCode::kResourceExhausted, "stop");
  });
  EXPECT_EQ(stop.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(calls, 1);
}

TEST_P(RepositoryTest, ConcurrentReadersAndOneWriter) {
  constexpr int kSeed = 20;
  std::vector<NewClip> base;
  for (int i = 0; i < kSeed; ++i) {
    base.push_back(MakeNewClip("base" + std::to_string(i), i));
    ASSERT_TRUE(repo_->PutClip(base.back()).ok());
  }
  std::atomic<bool> done{false};
  std::atomic<int> failures{0};
  std::atomic<long> reads{0};
  std::thread writer([&] {
    for (int i = 0; i < 60; ++i) {
      NewClip c = MakeNewClip("w" + std::to_string(i), 100 + i);
      Result<PutResult> r = repo_->PutClip(c);
      if (!r.ok()) ++failures;
      if (i % 3 == 0 && r.ok() && !repo_->DeleteClip(r->id).ok()) ++failures;
    }
    done = true;
  });
  std::vector<std::thread> readers;
  for (int t = 0; t < 4; ++t) {
    readers.emplace_back([&, t] {
      int i = t;
      while (!done) {
        const NewClip& c = base[i++ % kSeed];
        Result<Clip> data = repo_->GetClipData(ContentId(c.source));
        if (!data.ok() || data->motion.values != c.clip.motion.values) ++failures;
        Result<ClipPage> page = repo_->ListClips({});
        if (!page.ok() || page->clips.size() < static_cast<std::size_t>(kSeed)) ++failures;
        Result<RepositoryStats> stats = repo_->GetStats();
        if (!stats.ok() || stats->clips < kSeed) ++failures;
        ++reads;
      }
    });
  }
  writer.join();
  for (std::thread& r : readers) r.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(reads.load(), 0);
  EXPECT_EQ(repo_->GetStats()->clips, kSeed + 40);
}

TEST_P(RepositoryTest, ConcurrentWritersOfTheSameBytesCreateOneClip) {
  std::atomic<int> created{0}, failed{0};
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t) {
    writers.emplace_back([&] {
      for (int i = 0; i < 10; ++i) {
        Result<PutResult> r = repo_->PutClip(MakeNewClip("same" + std::to_string(i), i));
        if (!r.ok())
          ++failed;
        else if (r->created)
          ++created;
      }
    });
  }
  for (std::thread& w : writers) w.join();
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(created.load(), 10);
  EXPECT_EQ(CountRows("clips"), 10);
}

// Two Repository objects on one library stand for two motiondbd replicas (or two processes
// on one SQLite file): racing uploads of the same bytes make one clip, and each sees the
// other's writes at once.
TEST_P(RepositoryTest, TwoInstancesRacingOnTheSameBytesCreateOneClip) {
  std::unique_ptr<Repository> other = Reopen();
  ASSERT_NE(other, nullptr);
  std::atomic<int> created{0}, failed{0};
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t) {
    Repository* repo = t % 2 == 0 ? repo_.get() : other.get();
    writers.emplace_back([&, repo] {
      for (int i = 0; i < 8; ++i) {
        Result<PutResult> r = repo->PutClip(MakeNewClip("race" + std::to_string(i), 50 + i));
        if (!r.ok())
          ++failed;
        else if (r->created)
          ++created;
      }
    });
  }
  for (std::thread& w : writers) w.join();
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(created.load(), 8);
  EXPECT_EQ(CountRows("clips"), 8);
  EXPECT_EQ(other->GetStats()->clips, 8);
  // A write through one is visible through the other immediately.
  NewClip blend = MakeNewClip("blend_on_a", 99);
  blend.provenance = Provenance{{ContentId(MakeNewClip("race0", 50).source)}, "{}"};
  const std::string id = repo_->PutClip(blend)->id;
  Result<StoredClip> seen = other->GetClip(id);
  ASSERT_TRUE(seen.ok()) << seen.status().ToString();
  ASSERT_TRUE(seen->info.provenance.has_value());
  EXPECT_EQ(seen->info.provenance->parameters_json, "{}");
}

// Generation(): on a backend shared by several processes it moves with every committed write,
// whoever made it, and stays put otherwise.
TEST_P(RepositoryTest, GenerationMovesWithEveryWriteOfAnyInstance) {
  std::unique_ptr<Repository> other = Reopen();
  ASSERT_NE(other, nullptr);
  Result<std::int64_t> g0 = other->Generation();
  ASSERT_TRUE(g0.ok()) << g0.status().ToString();
  if (GetParam() == testing::Backend::kSqlite) {
    // SQLite: one writing process; the caller's own invalidation is enough (constant 0).
    ASSERT_TRUE(repo_->PutClip(MakeNewClip("g", 1)).ok());
    EXPECT_EQ(*other->Generation(), *g0);
    return;
  }
  NewClip c = MakeNewClip("g", 1);
  const std::string id = repo_->PutClip(c)->id;
  const std::int64_t g1 = *other->Generation();
  EXPECT_GT(g1, *g0);
  EXPECT_FALSE(repo_->PutClip(c)->created);
  EXPECT_EQ(*other->Generation(), g1) << "a repeated upload changes nothing";
  Signature euler = MakeSignature(c.clip, {2}, 9.0, 1.0, 77);
  euler.mode = EnergyMode::kEuler;
  ASSERT_TRUE(repo_->PutSignature(id, euler).ok());
  const std::int64_t g2 = *other->Generation();
  EXPECT_GT(g2, g1);
  ASSERT_TRUE(repo_->DeleteClip(id).ok());
  EXPECT_GT(*other->Generation(), g2);
  EXPECT_FALSE(repo_->DeleteClip(id).ok());
}

TEST_P(RepositoryTest, GetClipSignaturesReturnsTheMainOneFirst) {
  NewClip in = MakeNewClip("all_sigs", 1);
  Signature euler = MakeSignature(in.clip, {3}, 4.0, 1.0, 5);
  euler.mode = EnergyMode::kEuler;
  Signature k2 = MakeSignature(in.clip, {2}, 6.0, 1.0, 6);
  k2.requested_clusters = 2;
  in.extra_signatures = {euler, k2};
  in.created_unix_ms = 1234567890123;
  const std::string id = repo_->PutClip(in)->id;
  Result<std::vector<Signature>> all = repo_->GetClipSignatures(id);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  ASSERT_EQ(all->size(), 3u);
  testing::ExpectSameSignature(in.signature, (*all)[0]);
  std::map<std::string, const Signature*> rest;
  for (std::size_t i = 1; i < all->size(); ++i) {
    rest[SignatureSettings::Of((*all)[i]).Key()] = &(*all)[i];
  }
  ASSERT_EQ(rest.size(), 2u);
  testing::ExpectSameSignature(euler, *rest.at(SignatureSettings::Of(euler).Key()));
  testing::ExpectSameSignature(k2, *rest.at(SignatureSettings::Of(k2).Key()));
  EXPECT_EQ(repo_->GetClip(id)->info.created_unix_ms, 1234567890123) << "given time is kept";
  EXPECT_EQ(repo_->GetClipSignatures(std::string(64, 'c')).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(repo_->GetClipSignatures("bad").status().code(), StatusCode::kInvalidArgument);
}

// Uploads that share a skeleton race with deletes of that skeleton's last clip: no call fails,
// and afterwards the skeleton exists exactly when a clip uses it.
TEST_P(RepositoryTest, UploadsAndDeletesSharingASkeletonDoNotRace) {
  std::unique_ptr<Repository> other = Reopen();
  ASSERT_NE(other, nullptr);
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    Repository* repo = t % 2 == 0 ? repo_.get() : other.get();
    threads.emplace_back([&, repo, t] {
      for (int i = 0; i < 15; ++i) {
        Result<PutResult> r = repo->PutClip(MakeNewClip("s", 1000 * t + i));
        if (!r.ok()) {
          ADD_FAILURE() << r.status().ToString();
          ++failures;
          continue;
        }
        if (i % 2 == 0) {
          Status d = repo->DeleteClip(r->id);
          if (!d.ok()) {
            ADD_FAILURE() << d.ToString();
            ++failures;
          }
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(CountRows("clips"), 4 * 7);
  EXPECT_EQ(CountRows("skeletons"), 1);
}

INSTANTIATE_TEST_SUITE_P(Backends, RepositoryTest,
                         ::testing::Values(testing::Backend::kSqlite, testing::Backend::kPostgres),
                         testing::BackendParamName);

TEST(PostgresRepositoryOpenTest, BadOptionsAndUnreachableServer) {
  PostgresOptions o;
  EXPECT_EQ(PostgresRepository::Open(o).status().code(), StatusCode::kInvalidArgument);
  o.uri = "postgresql://127.0.0.1:1/none?connect_timeout=2";
  o.connections = 0;
  EXPECT_EQ(PostgresRepository::Open(o).status().code(), StatusCode::kInvalidArgument);
  o.connections = 65;
  EXPECT_EQ(PostgresRepository::Open(o).status().code(), StatusCode::kInvalidArgument);
  o.connections = 2;
  Result<std::unique_ptr<Repository>> r = PostgresRepository::Open(o);
  EXPECT_EQ(r.status().code(), StatusCode::kUnavailable) << r.status().ToString();
  EXPECT_NE(r.status().message().find("cannot connect"), std::string::npos)
      << r.status().ToString();
}

TEST(PostgresRepositoryOpenTest, UriSelectionAndRedaction) {
  EXPECT_TRUE(IsPostgresUri("postgresql://h/db"));
  EXPECT_TRUE(IsPostgresUri("postgres://h/db"));
  EXPECT_FALSE(IsPostgresUri("./motiondb.sqlite"));
  EXPECT_FALSE(IsPostgresUri("postgresql.sqlite"));
  EXPECT_EQ(RedactPostgresUri("postgresql://u:secret@h:5432/db"), "postgresql://u:***@h:5432/db");
  EXPECT_EQ(RedactPostgresUri("postgresql://u@h/db?password=secret&sslmode=require"),
            "postgresql://u@h/db?password=***&sslmode=require");
  EXPECT_EQ(RedactPostgresUri("postgresql://h/db"), "postgresql://h/db");
}

TEST(SqliteRepositoryOpenTest, BadOptions) {
  SqliteOptions o;
  EXPECT_EQ(SqliteRepository::Open(o).status().code(), StatusCode::kInvalidArgument);
  o.path = ":memory:";
  EXPECT_EQ(SqliteRepository::Open(o).status().code(), StatusCode::kInvalidArgument);
  TempDir dir;
  o.path = dir.File("x.sqlite");
  o.reader_connections = 0;
  EXPECT_EQ(SqliteRepository::Open(o).status().code(), StatusCode::kInvalidArgument);
  o.reader_connections = 2;
  o.path = (dir.path() / "no" / "such" / "dir" / "x.sqlite").string();
  EXPECT_EQ(SqliteRepository::Open(o).status().code(), StatusCode::kUnavailable);
  // Not a database.
  o.path = dir.File("junk");
  { std::ofstream(o.path) << std::string(4096, 'j'); }
  EXPECT_FALSE(SqliteRepository::Open(o).ok());
  EXPECT_EQ(ParseSqliteSynchronous("full").value(), SqliteSynchronous::kFull);
  EXPECT_EQ(ParseSqliteSynchronous("FULLER").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace motiondb
