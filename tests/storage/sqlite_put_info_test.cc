// SqliteRepository::PutClip returns the stored clip's metadata (PutResult::info) so the upload
// handler need not read it back: it must be exactly what GetClip returns, for a new clip (with
// tags and provenance) and for bytes that were already stored under another name.
#include <gtest/gtest.h>

#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::MakeClip;
using testing::MakeSignature;
using testing::TempDir;

void ExpectSameInfo(const ClipInfo& a, const ClipInfo& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.tags, b.tags);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.frame_time, b.frame_time);
  EXPECT_EQ(a.joints, b.joints);
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_EQ(a.skeleton_id, b.skeleton_id);
  EXPECT_EQ(a.created_unix_ms, b.created_unix_ms);
  EXPECT_EQ(a.byte_size, b.byte_size);
  EXPECT_EQ(a.reader_version, b.reader_version);
  ASSERT_EQ(a.provenance.has_value(), b.provenance.has_value());
  if (a.provenance) {
    EXPECT_EQ(a.provenance->parent_ids, b.provenance->parent_ids);
    EXPECT_EQ(a.provenance->parameters_json, b.provenance->parameters_json);
  }
}

TEST(SqlitePutInfoTest, PutReturnsWhatGetClipReads) {
  TempDir dir;
  SqliteOptions o;
  o.path = dir.File("db.sqlite");
  auto repo = SqliteRepository::Open(o);
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();

  NewClip a;
  a.name = "first name";
  a.tags = {{"style", "normal"}, {"take", "3"}};
  a.source = "put info fake bytes";
  a.clip = MakeClip(4, 12, 7);
  a.signature = MakeSignature(a.clip, {0, 1}, 3.0, 0.5, 7);
  a.provenance = Provenance{{std::string(64, 'a'), std::string(64, 'b')}, R"({"cut_a":3})"};
  Result<PutResult> put = (*repo)->PutClip(a);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  ASSERT_TRUE(put->created);
  ASSERT_TRUE(put->info.has_value());
  Result<StoredClip> got = (*repo)->GetClip(put->id);
  ASSERT_TRUE(got.ok());
  ExpectSameInfo(*put->info, got->info);

  // The same bytes again under another name and without provenance: the stored clip is kept,
  // and its metadata (first name, tags, provenance) is what comes back.
  NewClip again;
  again.name = "second name";
  again.source = a.source;
  again.clip = MakeClip(4, 12, 7);
  again.signature = a.signature;
  Result<PutResult> second = (*repo)->PutClip(again);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_FALSE(second->created);
  ASSERT_TRUE(second->info.has_value());
  ExpectSameInfo(*second->info, got->info);
  EXPECT_EQ(second->info->name, "first name");
}

}  // namespace
}  // namespace motiondb
