// CopyLibrary (the admin tool's copy/export/import): the real corpus round-trips
// SQLite -> PostgreSQL -> SQLite with everything equal; without PostgreSQL the same round trip
// runs SQLite -> SQLite -> SQLite. A re-run copies nothing new; a difference is detected.
#include "storage/library_copy.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "engine/bvh_reader.h"
#include "engine/signature.h"
#include "storage/content_id.h"
#include "storage/open_repository.h"
#include "tests/storage/storage_fixtures.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

using testing::Backend;
using testing::TestLibrary;

std::unique_ptr<Repository> OpenOrFail(const TestLibrary& lib) {
  Result<std::unique_ptr<Repository>> r = lib.Open();
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? std::move(*r) : nullptr;
}

// Every clip of `a` against `b`, plus the listing as a whole.
void ExpectSameLibrary(Repository& a, Repository& b) {
  ListClipsRequest req;
  req.page_size = 1000;
  Result<ClipPage> pa = a.ListClips(req);
  Result<ClipPage> pb = b.ListClips(req);
  ASSERT_TRUE(pa.ok() && pb.ok());
  ASSERT_EQ(pa->clips.size(), pb->clips.size());
  for (std::size_t i = 0; i < pa->clips.size(); ++i) {
    EXPECT_EQ(pa->clips[i].id, pb->clips[i].id);
    Status s = CompareClip(a, b, pa->clips[i].id);
    EXPECT_TRUE(s.ok()) << s.ToString();
  }
  EXPECT_EQ(a.GetStats()->skeletons, b.GetStats()->skeletons);
  EXPECT_EQ(a.GetStats()->total_frames, b.GetStats()->total_frames);
}

TEST(LibraryCopyTest, CorpusRoundTripsThroughTheOtherBackendWithoutLoss) {
  MOTIONDB_REQUIRE_CORPUS();
  TestLibrary first(Backend::kSqlite);
  const bool with_pg = !testing::PostgresTestUri().empty();
  TestLibrary middle(with_pg ? Backend::kPostgres : Backend::kSqlite);
  TestLibrary last(Backend::kSqlite);
  if (!with_pg) {
    std::cout << "[ note     ] MOTIONDB_TEST_POSTGRES not set: the middle library is SQLite\n";
  }
  std::unique_ptr<Repository> a = OpenOrFail(first);
  std::unique_ptr<Repository> b = OpenOrFail(middle);
  std::unique_ptr<Repository> c = OpenOrFail(last);
  ASSERT_TRUE(a && b && c);

  // The corpus, with tags, one extra signature on some clips and a blend-like provenance.
  std::string first_id;
  int n = 0;
  for (const auto& path : testing::CorpusFiles()) {
    const std::string bytes = testing::ReadFile(path);
    Result<Clip> clip = ReadBvh(bytes);
    ASSERT_TRUE(clip.ok()) << path;
    Result<Signature> sig = Analyze(*clip);
    ASSERT_TRUE(sig.ok()) << path;
    NewClip in;
    in.name = path.filename().string();
    in.tags = {{"set", path.parent_path().filename().string()}, {"n", std::to_string(n)}};
    in.source = bytes;
    if (n % 10 == 0) {
      AnalysisOptions euler;
      euler.energy.mode = EnergyMode::kEuler;
      Result<Signature> extra = Analyze(*clip, euler);
      ASSERT_TRUE(extra.ok());
      in.extra_signatures.push_back(*extra);
    }
    if (n % 7 == 3 && !first_id.empty()) {
      in.provenance = Provenance{{first_id, first_id}, R"({"cut_a":1,"window":0.5})"};
    }
    in.clip = std::move(*clip);
    in.signature = std::move(*sig);
    Result<PutResult> put = a->PutClip(in);
    ASSERT_TRUE(put.ok()) << put.status().ToString();
    if (first_id.empty()) first_id = put->id;
    ++n;
  }

  Result<CopyReport> there = CopyLibrary(*a, *b);
  ASSERT_TRUE(there.ok()) << there.status().ToString();
  Result<CopyReport> back = CopyLibrary(*b, *c);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  const std::int64_t clips = a->GetStats()->clips;
  EXPECT_EQ(there->clips, clips);
  EXPECT_EQ(there->created, clips);
  EXPECT_EQ(there->verified, clips);
  EXPECT_EQ(back->created, clips);
  EXPECT_GT(there->signatures, clips) << "the extra signatures are copied too";
  ExpectSameLibrary(*a, *c);
  ExpectSameLibrary(*a, *b);
  std::cout << "[ figures  ] copied " << clips << " clips, " << there->signatures << " signatures, "
            << there->source_bytes << " source bytes, there and back ("
            << (with_pg ? "via PostgreSQL" : "via SQLite") << ")\n";

  // Re-running copies nothing new.
  Result<CopyReport> again = CopyLibrary(*a, *b);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->created, 0);
  EXPECT_EQ(again->clips, clips);
}

TEST(LibraryCopyTest, ADifferenceIsReported) {
  TestLibrary x(Backend::kSqlite), y(Backend::kSqlite);
  std::unique_ptr<Repository> a = OpenOrFail(x);
  std::unique_ptr<Repository> b = OpenOrFail(y);
  ASSERT_TRUE(a && b);
  NewClip in;
  in.name = "one";
  in.clip = testing::MakeClip(4, 10, 1);
  in.source = testing::SourceOf(in.clip);
  in.signature = testing::MakeSignature(in.clip, {0}, 1.0, 0.5);
  ASSERT_TRUE(a->PutClip(in).ok());
  // The destination already holds the same bytes under another name: verification says so.
  in.name = "other";
  ASSERT_TRUE(b->PutClip(in).ok());
  Result<CopyReport> r = CopyLibrary(*a, *b);
  EXPECT_EQ(r.status().code(), StatusCode::kInternal);
  EXPECT_NE(r.status().message().find("name differs"), std::string::npos) << r.status().ToString();
}

// An export (motiondb-admin export: a SQLite destination opened with sqlite_source_files off)
// is one file, its large sources in their rows; a library the daemon serves keeps them beside
// it. Both read back equal.
TEST(LibraryCopyTest, AnExportKeepsEveryLargeSourceInsideItsOneFile) {
  testing::TempDir dir;
  const std::string from = dir.File("library.sqlite"), to = dir.File("export.sqlite");
  Result<std::unique_ptr<Repository>> a = OpenRepository(from);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  NewClip in;
  in.name = "large";
  in.clip = testing::MakeClip(12, 6'000, 2);
  in.source = testing::SourceOf(in.clip);
  in.signature = testing::MakeSignature(in.clip, {0}, 1.0, 0.5);
  ASSERT_GE(in.source.size(), kStagedSourceMinBytes);
  ASSERT_TRUE((*a)->PutClip(in).ok());
  EXPECT_TRUE(std::filesystem::exists(from + ".sources"));
  OpenOptions one_file;
  one_file.sqlite_source_files = false;
  Result<std::unique_ptr<Repository>> b = OpenRepository(to, one_file);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  Result<CopyReport> r = CopyLibrary(**a, **b);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->clips, 1);
  EXPECT_FALSE(std::filesystem::exists(to + ".sources"));
  ExpectSameLibrary(**a, **b);
}

}  // namespace
}  // namespace motiondb
