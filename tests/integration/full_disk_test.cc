// Issue #5 "A full disk or a read-only database file gives clean errors, not a crash, and
// recovers when the condition clears": the database lives on a small tmpfs mounted by the test
// (needs root or CAP_SYS_ADMIN; skipped with a message otherwise). The disk is filled while
// the daemon runs, then freed; later the file system is remounted read-only and back.
#include <fcntl.h>
#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <memory>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

// A tmpfs of `size` mounted at path for the lifetime of the object.
class TmpfsMount {
 public:
  TmpfsMount(fs::path path, const std::string& size) : path_(std::move(path)) {
    fs::create_directories(path_);
    const std::string options = "size=" + size;
    if (::mount("tmpfs", path_.c_str(), "tmpfs", 0, options.c_str()) == 0) {
      mounted_ = true;
    } else {
      error_ = std::strerror(errno);
    }
  }
  ~TmpfsMount() {
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }
  // Fails with EBUSY while any file on it is open for writing (the kernel's rule).
  bool Remount(bool read_only) {
    const unsigned long flags = MS_REMOUNT | (read_only ? MS_RDONLY : 0);
    if (::mount("tmpfs", path_.c_str(), "tmpfs", flags, nullptr) == 0) return true;
    error_ = std::strerror(errno);
    return false;
  }

 private:
  fs::path path_;
  bool mounted_ = false;
  std::string error_;
};

// Writes zeros to `file` until the file system refuses (ENOSPC); returns the bytes written.
std::int64_t FillDisk(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return -1;
  std::vector<char> block(4096, 0);
  std::int64_t total = 0;
  for (;;) {
    const ssize_t n = ::write(fd, block.data(), block.size());
    if (n <= 0) break;
    total += n;
  }
  ::close(fd);
  return total;
}

// motiondbd run to completion (it should not start): exit code and stderr.
CliResult RunDaemonExpectingExit(const fs::path& db, const fs::path& scratch) {
  const fs::path err = scratch / "daemon_start.txt";
  const std::string cmd = "timeout 20 " + ShellQuote((BinDir() / "motiondbd").string()) +
                          " --listen 127.0.0.1:0 --db " + ShellQuote(db.string()) + " 2>" +
                          ShellQuote(err.string()) + " </dev/null >/dev/null";
  CliResult r;
  const int status = std::system(cmd.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = ReadFile(err);
  return r;
}

// Each test gets an 8 MB tmpfs at dir/mnt to fill, and the database path on it.
class FullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    MOTIONDB_REQUIRE_CORPUS();
    mnt_ = std::make_unique<TmpfsMount>(dir.path() / "mnt", "8m");
    if (!mnt_->mounted()) {
      GTEST_SKIP() << "cannot mount a tmpfs here (" << mnt_->error()
                   << "); this test needs root or CAP_SYS_ADMIN";
    }
  }

  TempDir dir{"full_disk"};
  std::unique_ptr<TmpfsMount> mnt_;  // unmounted before dir is removed
  const fs::path db = dir.path() / "mnt" / "db.sqlite";
};

TEST_F(FullDisk, FullDiskRefusesUploadsCleanlyReadsWorkAndFreeingSpaceRecovers) {
  // The log stays off the small disk: a full disk must not silence the daemon. SQLite even on
  // a PostgreSQL run: the test is about the library's own file filling a disk (a PostgreSQL
  // server's full disk is the server's to handle; the client side maps its SQLSTATE class 53
  // to UNAVAILABLE like any other transient server trouble).
  Daemon d(db, dir.path() / "daemon.log", DaemonDb::kSqliteFile);
  ASSERT_TRUE(d.Start());
  Rpc rpc(d.address());

  std::vector<std::pair<std::string, std::string>> kept;  // id, bytes
  for (const char* name : {"variety/bvhio_example_tiny.bvh", "variety/dme_rest_pose_1frame.bvh",
                           "labelled/bandai-namco-1/dataset-1_bow_active_001.bvh"}) {
    const std::string bytes = ReadFile(CorpusDir() / name);
    v1::UploadClipResponse r;
    const grpc::Status s = rpc.Upload(name, bytes, &r);
    ASSERT_TRUE(s.ok()) << name << ": " << Describe(s);
    kept.emplace_back(r.id(), bytes);
  }
  const std::string big = ReadFile(CorpusDir() / "variety/cmu_iclone_002_01_walk.bvh");

  auto expect_reads_work = [&] {
    EXPECT_EQ(rpc.ClipCount(), static_cast<long long>(kept.size()));
    for (const auto& [id, bytes] : kept) {
      std::string back;
      const grpc::Status s = rpc.Download(id, &back);
      EXPECT_TRUE(s.ok()) << Describe(s);
      EXPECT_TRUE(back == bytes) << id;
    }
    grpc::ClientContext ctx;
    v1::FindSimilarRequest req;
    req.set_clip_id(kept.back().first);
    v1::FindSimilarResponse resp;
    const grpc::Status s = rpc.stub().FindSimilar(&ctx, req, &resp);
    EXPECT_TRUE(s.ok()) << Describe(s);
    EXPECT_EQ(resp.results_size(), static_cast<int>(kept.size()) - 1);
  };

  for (int cycle = 0; cycle < 2; ++cycle) {
    SCOPED_TRACE("cycle " + std::to_string(cycle));
    const fs::path filler = dir.path() / "mnt" / "filler";
    const std::int64_t filled = FillDisk(filler);
    ASSERT_GT(filled, 0);
    // Each refused upload is a clean RESOURCE_EXHAUSTED saying the disk is full.
    const std::string bytes = BvhVariant(big, cycle + 1);
    const std::string name = "big_" + std::to_string(cycle) + ".bvh";  // names are unique
    for (int attempt = 0; attempt < 3; ++attempt) {
      const grpc::Status s = rpc.Upload(name, bytes);
      EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(s);
      EXPECT_NE(s.error_message().find("disk full"), std::string::npos) << Describe(s);
      if (attempt == 0) {
        std::printf("[ measured ] cycle %d: disk filled (%lld bytes of filler); upload got %s\n",
                    cycle, static_cast<long long>(filled), Describe(s).substr(0, 200).c_str());
      }
    }
    // A source of 1 MiB or more is a file beside the library: refused the same way, and
    // nothing of it is left in the folder.
    const std::string large = LargeClip(big, 1'200'000, 50 + cycle);
    const std::set<std::string> files_before = SourceFileNames(db);
    {
      const grpc::Status s = rpc.Upload("large_" + std::to_string(cycle) + ".bvh", large);
      EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(s);
      EXPECT_NE(s.error_message().find("disk full"), std::string::npos) << Describe(s);
    }
    EXPECT_EQ(SourceFileNames(db), files_before);
    expect_reads_work();
    EXPECT_TRUE(d.Serving());
    if (HaveSqliteShell()) {
      EXPECT_EQ(SqliteQuery(db, "PRAGMA integrity_check;", dir.path()), "ok\n");
    }
    // Space freed: the same daemon, with no restart, stores the clip.
    fs::remove(filler);
    v1::UploadClipResponse r;
    const grpc::Status s = rpc.Upload(name, bytes, &r);
    ASSERT_TRUE(s.ok()) << "after freeing space: " << Describe(s);
    EXPECT_TRUE(r.created());
    kept.emplace_back(r.id(), bytes);
    expect_reads_work();
  }
  EXPECT_EQ(d.Stop(), 0) << d.LogText();
  EXPECT_EQ(d.LogText().find("Segmentation"), std::string::npos);

  // Read-only: the kernel refuses to remount read-only while the daemon holds its files open
  // for writing (EBUSY), so the daemon is stopped first and started on the read-only mount.
  ASSERT_TRUE(mnt_->Remount(true)) << mnt_->error();
  const CliResult ro = RunDaemonExpectingExit(db, dir.path());
  EXPECT_NE(ro.exit_code, 0);
  EXPECT_NE(ro.exit_code, 124) << "the daemon hung on a read-only database";
  EXPECT_NE(ro.err.find("read-only"), std::string::npos) << ro.err;
  std::printf("[ measured ] started on a read-only file system: exit %d: %s\n", ro.exit_code,
              ro.err.substr(0, 300).c_str());
  ASSERT_TRUE(mnt_->Remount(false)) << mnt_->error();
  ASSERT_TRUE(d.Start());
  Rpc back(d.address());
  EXPECT_EQ(back.ClipCount(), static_cast<long long>(kept.size()));
  v1::UploadClipResponse r;
  const grpc::Status s = back.Upload("after_ro.bvh", BvhVariant(big, 99), &r);
  EXPECT_TRUE(s.ok()) << Describe(s);
  EXPECT_EQ(d.Stop(), 0);
}

// DeleteClip on a full disk: SQLite writes the delete to the WAL before it frees a page, so on a
// disk without a free byte it failed and the API could not make room. The spare file beside
// the database (storage/spare_file.h) gives the delete that room.
TEST_F(FullDisk, DeleteClipWorksOnAFullDisk) {
  // SQLite even on a PostgreSQL run: the test is about the library's own file on a full disk.
  Daemon d(db, dir.path() / "daemon.log", DaemonDb::kSqliteFile);
  ASSERT_TRUE(d.Start());
  EXPECT_TRUE(fs::exists(db.string() + "-spare"));
  Rpc rpc(d.address());
  std::vector<std::string> ids;
  for (const char* name : {"variety/bvhio_example_tiny.bvh", "variety/cmu_iclone_002_01_walk.bvh",
                           "labelled/bandai-namco-1/dataset-1_bow_active_001.bvh"}) {
    v1::UploadClipResponse r;
    const grpc::Status s = rpc.Upload(name, ReadFile(CorpusDir() / name), &r);
    ASSERT_TRUE(s.ok()) << name << ": " << Describe(s);
    ids.push_back(r.id());
  }
  const fs::path filler = dir.path() / "mnt" / "filler";
  ASSERT_GT(FillDisk(filler), 0);
  // The disk is full: an upload is refused...
  const grpc::Status up = rpc.Upload(
      "more.bvh", BvhVariant(ReadFile(CorpusDir() / "variety/bvhio_example_tiny.bvh"), 7));
  EXPECT_EQ(up.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(up);
  // ...but deleting works, twice.
  for (int k : {1, 2}) {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::DeleteClipRequest req;
    req.set_id(ids[k]);
    v1::DeleteClipResponse resp;
    const grpc::Status s = rpc.stub().DeleteClip(&ctx, req, &resp);
    EXPECT_TRUE(s.ok()) << "delete " << k << " on a full disk: " << Describe(s);
  }
  EXPECT_EQ(rpc.ClipCount(), 1);
  {
    grpc::ClientContext ctx;
    v1::GetClipRequest req;
    req.set_id(ids[1]);
    v1::GetClipResponse resp;
    EXPECT_EQ(rpc.stub().GetClip(&ctx, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  std::string back;
  EXPECT_TRUE(rpc.Download(ids[0], &back).ok());
  if (HaveSqliteShell()) {
    EXPECT_EQ(SqliteQuery(db, "PRAGMA integrity_check;", dir.path()), "ok\n");
  }
  // Space back: uploads work again and the spare is restored by the next delete.
  fs::remove(filler);
  v1::UploadClipResponse again;
  ASSERT_TRUE(
      rpc.Upload("again.bvh", ReadFile(CorpusDir() / "variety/cmu_iclone_002_01_walk.bvh"), &again)
          .ok());
  {
    grpc::ClientContext ctx;
    v1::DeleteClipRequest req;
    req.set_id(again.id());
    v1::DeleteClipResponse resp;
    EXPECT_TRUE(rpc.stub().DeleteClip(&ctx, req, &resp).ok());
  }
  EXPECT_TRUE(fs::exists(db.string() + "-spare"));
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace motiondb::testing
