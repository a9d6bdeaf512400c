// Large sources kept as files beside a SQLite library (storage/sqlite/source_files.h): written
// once (or staged while the clip is analyzed and renamed into place), read back byte for byte
// (whole and in ranges, also read-only), counted in the library's size, removed with their clip,
// never left behind by a clip that was not stored, and taken away when a crash left them without a
// clip; a file that does not match its clip is a server fault naming both. With source_files off
// every source stays in its row.
#include "storage/sqlite/source_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "storage/content_id.h"
#include "storage/source_codec.h"
#include "storage/source_spool.h"
#include "storage/sqlite/sqlite_handle.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

NewClip Large(const std::string& name, unsigned seed) {
  NewClip c;
  c.name = name;
  c.clip = testing::MakeClip(12, 6'000, seed);
  c.source = testing::SourceOf(c.clip);
  c.signature = testing::MakeSignature(c.clip, {0, 1}, 3.0, 0.5, seed);
  return c;
}

std::string FileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// codec and stored length of a clip's clip_sources row, or (-1, -1).
std::pair<std::int64_t, std::int64_t> SourceRow(const std::string& db, const std::string& id) {
  Result<Database> d = Database::Open(db, SQLITE_OPEN_READONLY, 1000);
  if (!d.ok()) return {-1, -1};
  Result<Statement> st =
      d->Prepare("SELECT codec, length(bytes) FROM clip_sources WHERE clip_id = ?1");
  if (!st.ok()) return {-1, -1};
  st->BindText(1, id);
  Result<bool> row = st->Step();
  if (!row.ok() || !*row) return {-1, -1};
  return {st->Int(0), st->Int(1)};
}

class SourceFilesTest : public ::testing::Test {
 protected:
  void SetUp() override { Open(); }
  void Open(bool source_files = true, bool read_only = false) {
    repo_.reset();
    SqliteOptions o;
    o.path = db_;
    o.source_files = source_files;
    o.read_only = read_only;
    auto r = SqliteRepository::Open(o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    repo_ = std::move(*r);
  }
  std::string FileOf(const std::string& id) const {
    return SourceFiles(SourceFiles::DirFor(db_), true).PathOf(id);
  }
  TempDir dir_;
  std::string db_ = dir_.File("db.sqlite");
  std::unique_ptr<Repository> repo_;
};

TEST_F(SourceFilesTest, ALargeSourceIsAFileBesideTheLibraryAndReadsAsItWasStored) {
  const NewClip in = Large("large", 1);
  ASSERT_GE(in.source.size(), kSourceFileMinBytes);
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  const std::string path = FileOf(put->id);
  EXPECT_EQ(path, db_ + ".sources/" + put->id.substr(0, 2) + "/" + put->id);
  EXPECT_TRUE(FileText(path) == in.source);
  EXPECT_EQ(SourceRow(db_, put->id), (std::pair<std::int64_t, std::int64_t>{
                                         static_cast<std::int64_t>(SourceCodec::kFile), 0}));

  for (bool read_only : {false, true}) {
    if (read_only) Open(true, true);
    Result<std::string> whole = repo_->GetClipSource(put->id);
    ASSERT_TRUE(whole.ok()) << whole.status().ToString();
    EXPECT_TRUE(*whole == in.source);
    Result<std::string> range = repo_->ReadClipSource(put->id, 1000, 4096);
    ASSERT_TRUE(range.ok()) << range.status().ToString();
    EXPECT_EQ(*range, in.source.substr(1000, 4096));
    EXPECT_TRUE(repo_->ReadClipSource(put->id, 1 << 30, 10)->empty());
    Result<Clip> data = repo_->GetClipData(put->id);
    ASSERT_TRUE(data.ok()) << data.status().ToString();
    testing::ExpectSameClip(in.clip, *data);
    Result<RepositoryStats> stats = repo_->GetStats();
    ASSERT_TRUE(stats.ok()) << stats.status().ToString();
    EXPECT_GE(stats->database_bytes,
              static_cast<std::int64_t>(fs::file_size(db_) + in.source.size()));
  }
}

TEST_F(SourceFilesTest, SmallSourcesAndTheOneFileModeStayInTheirRows) {
  NewClip small = Large("small", 2);
  small.clip = testing::MakeClip(5, 30, 2);
  small.source = testing::SourceOf(small.clip);
  small.signature = testing::MakeSignature(small.clip, {0, 1}, 3.0, 0.5, 2);
  Result<PutResult> a = repo_->PutClip(small);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_FALSE(fs::exists(FileOf(a->id)));

  Open(/*source_files=*/false);
  const NewClip in = Large("inline", 3);
  Result<PutResult> b = repo_->PutClip(in);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_FALSE(fs::exists(FileOf(b->id)));
  EXPECT_EQ(SourceRow(db_, b->id).second, static_cast<std::int64_t>(in.source.size()));
  EXPECT_TRUE(*repo_->GetClipSource(b->id) == in.source);
}

TEST_F(SourceFilesTest, DeleteRemovesTheFileAndTheSameBytesCanBeStoredAgain) {
  const NewClip in = Large("large", 4);
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  ASSERT_TRUE(fs::exists(FileOf(put->id)));
  ASSERT_TRUE(repo_->DeleteClip(put->id).ok());
  EXPECT_FALSE(fs::exists(FileOf(put->id)));
  Result<PutResult> again = repo_->PutClip(in);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_TRUE(again->created);
  EXPECT_TRUE(*repo_->GetClipSource(again->id) == in.source);
}

TEST_F(SourceFilesTest, AClipNotStoredLeavesNoFileAndADuplicateKeepsTheStoredOnes) {
  const NewClip in = Large("large", 5);
  const CancelCheck gave_up = [] { return true; };
  Result<PutResult> cancelled = repo_->PutClip(in, gave_up);
  ASSERT_EQ(cancelled.status().code(), StatusCode::kCancelled) << cancelled.status().ToString();
  EXPECT_FALSE(fs::exists(FileOf(ContentId(in.source))));
  // The same bytes twice in one group: stored once, and its file stays.
  std::vector<NewClip> twice;
  twice.push_back(Large("large", 5));
  twice.push_back(Large("large_again", 5));
  std::vector<Result<PutResult>> puts = repo_->PutClips(twice);
  ASSERT_EQ(puts.size(), 2u);
  ASSERT_TRUE(puts[0].ok()) << puts[0].status().ToString();
  ASSERT_TRUE(puts[1].ok()) << puts[1].status().ToString();
  EXPECT_TRUE(puts[0]->created);
  EXPECT_FALSE(puts[1]->created);
  EXPECT_TRUE(FileText(FileOf(puts[0]->id)) == in.source);
  // Sent again later: nothing is written, the file stays.
  Result<PutResult> resent = repo_->PutClip(in);
  ASSERT_TRUE(resent.ok()) << resent.status().ToString();
  EXPECT_FALSE(resent->created);
  EXPECT_TRUE(FileText(FileOf(puts[0]->id)) == in.source);
}

// A source staged while its clip is analyzed (Repository::StageSource) is renamed into place
// by the put; unused, or for bytes already stored, it leaves nothing.
TEST_F(SourceFilesTest, AStagedSourceIsKeptByItsPutAndRemovedUnused) {
  auto temp_files = [&] {
    int n = 0;
    for (const auto& e : fs::recursive_directory_iterator(SourceFiles::DirFor(db_))) {
      n += e.path().extension() == ".tmp";
    }
    return n;
  };
  NewClip in = Large("staged", 8);
  const std::string id = ContentId(in.source);
  in.staged_source = repo_->StageSource(id, in.source);
  ASSERT_NE(in.staged_source, nullptr);
  EXPECT_EQ(temp_files(), 1);
  EXPECT_FALSE(fs::exists(FileOf(id)));  // nothing a reader sees before the put
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  EXPECT_TRUE(FileText(FileOf(id)) == in.source);
  in.staged_source.reset();
  EXPECT_EQ(temp_files(), 0);
  EXPECT_EQ(repo_->StageSource(id, in.source), nullptr) << "stored already";

  NewClip unused = Large("unused", 9);
  unused.staged_source = repo_->StageSource(ContentId(unused.source), unused.source);
  ASSERT_NE(unused.staged_source, nullptr);
  unused.staged_source.reset();
  EXPECT_EQ(temp_files(), 0);
  EXPECT_FALSE(fs::exists(FileOf(ContentId(unused.source))));
  EXPECT_EQ(repo_->StageSource(std::string(64, 'b'), "small"), nullptr);

  // Abandoned (its clip was found bad while it was written): nothing staged, nothing left.
  const NewClip bad = Large("bad", 10);
  EXPECT_EQ(repo_->StageSource(ContentId(bad.source), bad.source, [] { return true; }), nullptr);
  EXPECT_EQ(temp_files(), 0);
}

TEST_F(SourceFilesTest, FilesACrashLeftWithoutAClipAreRemovedAtTheNextOpen) {
  const NewClip in = Large("kept", 6);
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  const std::string orphan = FileOf(std::string(64, 'a'));
  fs::create_directories(fs::path(orphan).parent_path());
  std::ofstream(orphan) << "a source whose COMMIT never came";
  const std::string cut = FileOf(put->id) + ".tmp";
  std::ofstream(cut) << "half a write";
  const std::string foreign = fs::path(orphan).parent_path() / "README";
  std::ofstream(foreign) << "not ours";
  const std::string spool = SourceFiles::DirFor(db_) + "/spool-Ab12Cd.tmp";
  std::ofstream(spool) << "an upload's first chunks";
  Open();
  EXPECT_FALSE(fs::exists(orphan));
  EXPECT_FALSE(fs::exists(cut));
  EXPECT_FALSE(fs::exists(spool));
  EXPECT_TRUE(fs::exists(foreign));
  EXPECT_TRUE(FileText(FileOf(put->id)) == in.source);
  EXPECT_TRUE(*repo_->GetClipSource(put->id) == in.source);
}

TEST_F(SourceFilesTest, AFileThatDoesNotMatchItsClipIsAServerFaultNamingBoth) {
  const NewClip in = Large("large", 7);
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  const std::string path = FileOf(put->id);
  fs::resize_file(path, in.source.size() / 2);
  Result<std::string> cut = repo_->GetClipSource(put->id);
  ASSERT_EQ(cut.status().code(), StatusCode::kInternal) << cut.status().ToString();
  EXPECT_NE(cut.status().message().find(put->id), std::string::npos);
  EXPECT_NE(cut.status().message().find(path), std::string::npos);
  fs::remove(path);
  Result<Clip> gone = repo_->GetClipData(put->id);
  EXPECT_EQ(gone.status().code(), StatusCode::kInternal) << gone.status().ToString();
  EXPECT_TRUE(repo_->GetClip(put->id).ok());  // the metadata is still there
}

// An upload's spool (source_spool.h) on a library with source files: a temporary file in the
// sources' folder, which the put renames into place (never written twice); the put reads it
// through the mapping.
TEST_F(SourceFilesTest, ASpooledSourceIsRenamedIntoPlaceByItsPut) {
  const NewClip full = Large("spooled", 11);
  Result<std::unique_ptr<SourceSpool>> spool = repo_->SpoolSource(dir_.File("elsewhere"));
  ASSERT_TRUE(spool.ok()) << spool.status().ToString();
  const std::string spool_path = (*spool)->path();
  EXPECT_EQ(fs::path(spool_path).parent_path(), fs::path(SourceFiles::DirFor(db_)));
  for (std::size_t at = 0; at < full.source.size(); at += 100'000) {
    ASSERT_TRUE((*spool)->Append(std::string_view(full.source).substr(at, 100'000)).ok());
  }
  ASSERT_TRUE((*spool)->Finish().ok());
  EXPECT_TRUE((*spool)->synced());
  NewClip in = Large("spooled", 11);
  in.source.clear();
  in.spooled_source = &(*spool)->mapped();
  in.staged_source = std::move(*spool);
  EXPECT_TRUE(in.SourceBytes() == full.source);
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  EXPECT_EQ(put->id, ContentId(full.source));
  EXPECT_FALSE(fs::exists(spool_path)) << "renamed, not copied";
  EXPECT_TRUE(FileText(FileOf(put->id)) == full.source);
  EXPECT_EQ(repo_->GetClip(put->id)->info.byte_size, static_cast<std::int64_t>(full.source.size()));
  EXPECT_TRUE(*repo_->GetClipSource(put->id) == full.source);
  in = NewClip();  // the spool object goes, the adopted file stays
  EXPECT_TRUE(FileText(FileOf(put->id)) == full.source);
}

TEST_F(SourceFilesTest, ASpoolNotStoredRemovesItsFile) {
  std::string path;
  {
    Result<std::unique_ptr<SourceSpool>> spool = repo_->SpoolSource(dir_.File("elsewhere"));
    ASSERT_TRUE(spool.ok()) << spool.status().ToString();
    path = (*spool)->path();
    ASSERT_TRUE((*spool)->Append("HIERARCHY").ok());
    EXPECT_TRUE(fs::exists(path));
  }
  EXPECT_FALSE(fs::exists(path));
  // Without source files (one-file mode) a spool is a nameless file in the folder given.
  Open(/*source_files=*/false);
  fs::create_directories(dir_.File("elsewhere"));
  Result<std::unique_ptr<SourceSpool>> spool = repo_->SpoolSource(dir_.File("elsewhere"));
  ASSERT_TRUE(spool.ok()) << spool.status().ToString();
  EXPECT_EQ((*spool)->path(), "");
  EXPECT_TRUE(fs::is_empty(dir_.File("elsewhere")));
  const NewClip full = Large("kept in its row", 12);
  ASSERT_TRUE((*spool)->Append(full.source).ok());
  ASSERT_TRUE((*spool)->Finish().ok());
  EXPECT_FALSE((*spool)->synced()) << "a spool that is not adopted need not be durable";
  EXPECT_EQ((*spool)->bytes(), full.source);
  NewClip in = Large("kept in its row", 12);
  in.source.clear();
  in.spooled_source = &(*spool)->mapped();
  in.staged_source = std::move(*spool);
  Result<PutResult> put = repo_->PutClip(in);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  EXPECT_EQ(SourceRow(db_, put->id).second, static_cast<std::int64_t>(full.source.size()));
  EXPECT_TRUE(*repo_->GetClipSource(put->id) == full.source);
  in = NewClip();
  EXPECT_TRUE(fs::is_empty(dir_.File("elsewhere")));
}

}  // namespace
}  // namespace motiondb
