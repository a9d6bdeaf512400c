#include "storage/sqlite/sqlite_repository.h"

#include <openssl/rand.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>

#include "storage/candidate_store.h"
#include "storage/clip_encoding.h"
#include "storage/clip_validation.h"
#include "storage/connection_pool.h"
#include "storage/content_id.h"
#include "storage/row_codec.h"
#include "storage/signature_codec.h"
#include "storage/source_codec.h"
#include "storage/source_spool.h"
#include "storage/spare_file.h"
#include "storage/sql_repository.h"
#include "storage/sqlite/schema.h"
#include "storage/sqlite/source_files.h"
#include "storage/sqlite/sqlite_checkpointer.h"
#include "storage/sqlite/sqlite_handle.h"

namespace motiondb {

const char* SqliteSynchronousName(SqliteSynchronous s) {
  switch (s) {
    case SqliteSynchronous::kOff:
      return "off";
    case SqliteSynchronous::kNormal:
      return "normal";
    case SqliteSynchronous::kFull:
      return "full";
    case SqliteSynchronous::kExtra:
      return "extra";
  }
  return "?";
}

Result<SqliteSynchronous> ParseSqliteSynchronous(std::string_view s) {
  for (SqliteSynchronous v : {SqliteSynchronous::kOff, SqliteSynchronous::kNormal,
                              SqliteSynchronous::kFull, SqliteSynchronous::kExtra}) {
    if (s == SqliteSynchronousName(v)) return v;
  }
  return InvalidArgument("synchronous must be one of off, normal, full, extra; got \"" +
                         std::string(s) + "\"");
}

namespace {

Result<std::int64_t> QueryInt(Database& db, const char* sql) {
  MOTIONDB_ASSIGN_OR_RETURN(Statement st, db.Prepare(sql));
  MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
  if (!row) return Internal(std::string("no row from ") + sql);
  return st.Int(0);
}

Status InsertSignature(Database& db, const std::string& clip_id, const EncodedSignature& e) {
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        CachedStatement st,
        db.Cached("INSERT INTO signatures(clip_id, settings, engine_version, data) "
                  "VALUES(?1, ?2, ?3, ?4)"));
    st->BindText(1, clip_id).BindText(2, e.settings).BindText(3, MOTIONDB_VERSION);
    st->BindBlob(4, e.data);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        CachedStatement st, db.Cached("INSERT INTO signature_features(settings, clip_id, features) "
                                      "VALUES(?1, ?2, ?3)"));
    st->BindText(1, e.settings).BindText(2, clip_id).BindBlob(3, e.features);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }
  MOTIONDB_ASSIGN_OR_RETURN(
      CachedStatement st,
      db.Cached("INSERT INTO clip_major(clip_id, settings, major_key, major_count, ec, sigma, "
                "canonical_key) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7)"));
  st->BindText(1, clip_id).BindText(2, e.settings).BindText(3, e.major_key);
  st->BindInt(4, e.major_count).BindDouble(5, e.ec).BindDouble(6, e.sigma);
  if (e.canonical_key.empty()) {
    st->BindNull(7);
  } else {
    st->BindText(7, e.canonical_key);
  }
  return st->Run();
}

// A blob at least this large is written into its row through incremental blob I/O, a piece of
// this size at a time, instead of being bound: SQLite copies a bound value whole into the row's
// record before it writes the row, which for a 114 MB source or a 480 MB motion blob is one more
// copy of it in memory. Smaller values are bound (one write, one small copy).
constexpr std::size_t kBlobPieceBytes = 1 << 20;

// Runs the INSERT `st` (every parameter bound but `index`) with `bytes` as parameter `index`
// of `table`.`column`: bound when small, else as a zeroblob filled piece by piece.
Status InsertBlob(Database& db, Statement& st, int index, const char* table, const char* column,
                  std::string_view bytes) {
  if (bytes.size() < kBlobPieceBytes) {
    st.BindBlob(index, bytes);
    return st.Run();
  }
  st.BindZeroBlob(index, static_cast<std::int64_t>(bytes.size()));
  MOTIONDB_RETURN_IF_ERROR(st.Run());
  MOTIONDB_ASSIGN_OR_RETURN(
      Blob blob, Blob::OpenForWrite(db, table, column, sqlite3_last_insert_rowid(db.get())));
  for (std::size_t at = 0; at < bytes.size(); at += kBlobPieceBytes) {
    MOTIONDB_RETURN_IF_ERROR(
        blob.Write(static_cast<std::int64_t>(at), bytes.substr(at, kBlobPieceBytes)));
  }
  return Status::Ok();
}

static_assert(kStagedSourceMinBytes == kSourceFileMinBytes);

class SqliteRepositoryImpl final : public SqlRepository {
 public:
  static Result<std::unique_ptr<Repository>> Open(const SqliteOptions& options);

  Result<PutResult> PutClip(const NewClip& clip, const CancelCheck& cancelled = {}) override;
  std::unique_ptr<StagedSource> StageSource(std::string_view id, std::string_view source,
                                            const CancelCheck& abandon = {}) override {
    // A clip stored already (a re-sent one) is written as nothing: no file either.
    if (!write_files_ || source.size() < kSourceFileMinBytes || !IsWellFormedId(id) ||
        StoredAlready(id)) {
      return nullptr;
    }
    Result<std::unique_ptr<SourceSpool>> staged = files_.Stage(source, abandon);
    if (!staged.ok()) return nullptr;  // the put writes the file itself, and reports the error
    return std::move(staged).value();
  }
  Result<std::unique_ptr<SourceSpool>> SpoolSource(const std::string& spool_dir) override {
    // In the sources' folder, so that the put renames it into place.
    if (write_files_) return files_.Spool();
    return SqlRepository::SpoolSource(spool_dir);
  }
  std::vector<Result<PutResult>> PutClips(std::span<const NewClip> clips,
                                          const CancelCheck& cancelled = {}) override;
  Result<StoredClip> GetClip(std::string_view id) override;
  Status DeleteClip(std::string_view id) override;
  Status PutSignature(std::string_view id, const Signature& signature) override;
  Result<Signature> GetSignature(std::string_view id, const SignatureSettings& settings) override;
  Status ForEachSignature(
      const SignatureSettings& settings,
      const std::function<Status(std::string_view, const Signature&)>& fn) override;
  Result<RepositoryStats> GetStats() override;

  // Candidate-index support (storage/candidate_store.h; defined at the end of the file).
  std::string DatabasePath() const override { return path_; }
  Result<std::int64_t> CountSignatures(const SignatureSettings& settings) override;
  Result<std::int64_t> CountSignaturesUpTo(const SignatureSettings& settings,
                                           std::int64_t at_most) override;
  Result<std::int64_t> ForEachFeaturesWithSeq(
      const SignatureSettings& settings,
      const std::function<Status(const FeatureRow&)>& fn) override;
  Result<FeatureChanges> FeatureChangesSince(const SignatureSettings& settings,
                                             std::int64_t after_seq) override;
  Result<std::vector<std::optional<std::vector<double>>>> GetFeatures(
      const SignatureSettings& settings, std::span<const std::string> ids) override;
  Result<std::vector<std::optional<StoredClip>>> GetClipsWithSignature(
      std::span<const std::string> ids, const SignatureSettings& settings) override;
  Status ForEachMajor(const SignatureSettings& settings,
                      const std::function<Status(const MajorRow&)>& fn) override;
  Result<std::vector<std::optional<MajorRow>>> GetMajors(const SignatureSettings& settings,
                                                         std::span<const std::string> ids) override;
  // Copy support (defined at the end of the file).
  Result<std::vector<Signature>> GetClipSignatures(std::string_view id) override;

 protected:
  // SqlRepository's hooks.
  Status ReadClipData(std::string_view id,
                      const std::function<Status(std::string_view, std::string_view)>& fn) override;
  Status ReadSkeleton(std::string_view skeleton_id,
                      const std::function<Status(std::string_view, std::string_view,
                                                 std::string_view)>& fn) override;
  Result<std::string> ReadSource(std::string_view id, std::int64_t offset, std::int64_t max_bytes,
                                 bool whole) override;
  Status ReadClipPage(const ListClipsQuery& q, std::vector<ClipInfo>& clips, bool& more,
                      std::optional<std::int64_t>& total) override;
  Status ReadClipRefs(const ListClipsQuery& q, std::vector<ClipRef>& out) override;
  std::string Placeholder(int n) const override {
    std::string p = "?";  // not "?" + to_string: GCC 12 -O2 warns falsely (-Wrestrict) on that
    return p.append(std::to_string(n));
  }
  Status ReadPaperCandidates(const PaperQuery& q, const std::string& settings, MajorMatch match,
                             std::vector<PaperCandidate>& out) override;

 private:
  using Lease = ConnectionPool<Database>::Lease;

  SqliteRepositoryImpl(Database writer, std::vector<Database> readers, std::string secret,
                       std::string path, SourceFiles files, bool write_files)
      : SqlRepository(std::move(secret)),
        path_(std::move(path)),
        files_(std::move(files)),
        write_files_(write_files),
        writer_(std::move(writer)),
        readers_(std::move(readers)),
        pool_(Pointers(readers_)) {}

  static std::vector<Database*> Pointers(std::vector<Database>& readers) {
    std::vector<Database*> out;
    for (Database& r : readers) out.push_back(&r);
    return out;
  }
  // A reader connection for one call.
  Lease Acquire() { return pool_.Acquire(); }

  // Reads done on a leased reader inside one snapshot.
  Result<ClipInfo> LoadInfo(Database& db, std::string_view id);
  Status LoadTags(Database& db, ClipInfo& info);
  Result<Signature> LoadSignature(Database& db, std::string_view id, const std::string& settings);

  // PutClip, as group commit: each call validates and encodes its clip on its own thread
  // (PreparePut), then queues it; whichever caller finds no batch being written becomes the
  // leader and writes every queued clip (up to kMaxGroup) in one transaction (a clip that fails
  // inside its inserts is undone alone: WriteGroup); every caller is answered only after that
  // COMMIT returned. Concurrent uploads thus share one commit instead of one each. Right before
  // the COMMIT each clip's CancelCheck is asked; when one has given up, the transaction is
  // rolled back and written again without it.
  struct PendingPut;
  static constexpr std::size_t kMaxGroup = 64;
  Result<PreparedClip> PreparePut(const NewClip& in, SourceEncoder& sources);
  bool StoredAlready(std::string_view id);  // on a reader; may be stale (a hint only)
  Result<PutResult> InsertPrepared(const PreparedClip& p);  // inside the open transaction
  void WriteGroup(const std::vector<PendingPut*>& group);

  const std::string path_;
  const SourceFiles files_;  // large sources, beside the database
  const bool write_files_;   // SqliteOptions::source_files
  // The clips whose source file the group being written wrote (GUARDED_BY(write_mu_)); those
  // not stored once the group is done lose their file (WriteGroup).
  std::vector<std::string> files_written_;
  // Removes the source files a crash left without a clip (Open, writable).
  Status RemoveOrphanSourceFiles();

  std::mutex group_mu_;
  std::condition_variable group_cv_;
  std::deque<PendingPut*> group_queue_;  // GUARDED_BY(group_mu_)
  bool group_writing_ = false;           // GUARDED_BY(group_mu_): a leader is writing

  std::mutex write_mu_;
  Database writer_;  // GUARDED_BY(write_mu_): the only connection that writes
  SpareFile spare_;  // GUARDED_BY(write_mu_): room for a delete on a full disk
  Status DeleteClipLocked(std::string_view id);  // DeleteClip's transaction, under write_mu_
  // WAL checkpoints in the background (null when read-only); declared after writer_ so it is
  // destroyed, and its hook removed, before writer_ closes.
  std::unique_ptr<WalCheckpointer> checkpointer_;

  std::vector<Database> readers_;  // fixed after construction
  ConnectionPool<Database> pool_;  // lends readers_
};

Result<std::unique_ptr<Repository>> SqliteRepositoryImpl::Open(const SqliteOptions& options) {
  if (options.path.empty() || options.path == ":memory:" || options.path.starts_with("file:")) {
    return InvalidArgument("database path must name a file (readers share it), got \"" +
                           options.path + "\"");
  }
  if (options.reader_connections < 1 || options.reader_connections > 64) {
    return InvalidArgument("reader_connections must be 1..64");
  }
  if (options.busy_timeout_ms < 0) return InvalidArgument("busy_timeout_ms must be >= 0");

  const int write_flags =
      options.read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  MOTIONDB_ASSIGN_OR_RETURN(Database w,
                            Database::Open(options.path, write_flags, options.busy_timeout_ms));
  if (!options.read_only && sqlite3_db_readonly(w.get(), "main") == 1) {
    // SQLite quietly falls back to read-only when it cannot write the file; say so plainly
    // instead of failing later on the WAL files with "unable to open database file".
    return Unavailable("database file " + options.path +
                       " is read-only (read-only file system or no write permission); the "
                       "server needs it writable");
  }
  MOTIONDB_RETURN_IF_ERROR(w.Exec("PRAGMA foreign_keys = ON"));
  if (!options.read_only) {
    // Only a new, empty file takes it (an existing one keeps its page size; WAL mode forbids
    // changing it), so it must come before journal_mode writes the first page.
    MOTIONDB_RETURN_IF_ERROR(
        w.Exec(("PRAGMA page_size = " + std::to_string(kNewLibraryPageSize)).c_str()));
    MOTIONDB_RETURN_IF_ERROR(w.Exec("PRAGMA journal_mode = WAL"));
    const std::string sync =
        std::string("PRAGMA synchronous = ") + SqliteSynchronousName(options.synchronous);
    MOTIONDB_RETURN_IF_ERROR(w.Exec(sync.c_str()));
    MOTIONDB_RETURN_IF_ERROR(Migrate(w));
    // The writer's page cache (SQLite's default is 2 MiB): a group of 64 new clips dirties more
    // than that: pages would be spilled to the WAL mid-transaction and index pages re-read from
    // the file for every group. WAL mode keeps the cache across transactions (one writer).
    MOTIONDB_RETURN_IF_ERROR(
        w.Exec(("PRAGMA cache_size = -" + std::to_string(kWriterCacheKiB)).c_str()));
    // A round of clips written again after one failed has a SAVEPOINT a clip (WriteGroup), and
    // SQLite journals the prior content of every page a savepoint changes. Past 64 KiB that
    // journal goes to a temporary file, two write syscalls a page (when every clip had one, a
    // quarter of the write syscalls of a small-clip ingest). In memory it holds one clip's
    // changed pages at a time (~0.2 MB for a small clip; at most the clip's size when it fills
    // pages a delete freed). After the
    // migrations, so their index builds still sort on disk. SQLITE_CONFIG_STMTJRNL_SPILL would
    // bound it, but SQLite 3.40 fails a large DELETE (SQLITE_FULL) once such a journal spills.
    MOTIONDB_RETURN_IF_ERROR(w.Exec("PRAGMA temp_store = MEMORY"));
  } else {
    MOTIONDB_ASSIGN_OR_RETURN(const int version, SchemaVersion(w));
    if (version != kSchemaVersion) {
      return FailedPrecondition("read-only database has schema version " + std::to_string(version) +
                                ", this build needs " + std::to_string(kSchemaVersion) +
                                " (open it writable to migrate)");
    }
  }

  // The page-token secret: made once per database, so tokens survive restarts.
  std::string secret;
  {
    MOTIONDB_ASSIGN_OR_RETURN(Statement st, w.Prepare("SELECT value FROM meta WHERE key = ?1"));
    st.BindText(1, kPageTokenSecretKey);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (row) secret = std::string(st.Blob(0));
  }
  if (secret.empty()) {
    if (options.read_only) return FailedPrecondition("read-only database was never initialised");
    secret.resize(32);
    if (RAND_bytes(reinterpret_cast<unsigned char*>(secret.data()), 32) != 1) {
      return Internal("no random bytes for the page-token secret");
    }
    MOTIONDB_ASSIGN_OR_RETURN(
        Statement st,
        w.Prepare("INSERT INTO meta(key, value) VALUES(?1, ?2) ON CONFLICT(key) DO NOTHING"));
    st.BindText(1, kPageTokenSecretKey).BindBlob(2, secret);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }

  std::vector<Database> readers;
  for (int i = 0; i < options.reader_connections; ++i) {
    MOTIONDB_ASSIGN_OR_RETURN(
        Database r, Database::Open(options.path, SQLITE_OPEN_READONLY, options.busy_timeout_ms));
    // 16 MiB of page cache per reader (SQLite's default is 2 MiB): at a million clips the
    // interior pages of the B-trees a FindSimilar descends then stay cached, so a lookup reads
    // about one page from the file instead of three. Bounded: 16 MiB x reader_connections.
    MOTIONDB_RETURN_IF_ERROR(r.Exec("PRAGMA cache_size = -16384"));
    readers.push_back(std::move(r));
  }
  SourceFiles files(SourceFiles::DirFor(options.path),
                    options.synchronous != SqliteSynchronous::kOff);
  std::unique_ptr<SqliteRepositoryImpl> impl(
      new SqliteRepositoryImpl(std::move(w), std::move(readers), std::move(secret), options.path,
                               std::move(files), options.source_files && !options.read_only));
  if (!options.read_only) {
    MOTIONDB_RETURN_IF_ERROR(impl->RemoveOrphanSourceFiles());
    impl->spare_ = SpareFile(options.path + "-spare");
    impl->spare_.Ensure();  // best effort: a disk already full has none until space returns
    MOTIONDB_ASSIGN_OR_RETURN(const std::int64_t page_size,
                              QueryInt(impl->writer_, "PRAGMA page_size"));
    Result<std::unique_ptr<WalCheckpointer>> c = WalCheckpointer::Start(
        impl->writer_, options.path, CheckpointOptions::ForPageSize(static_cast<int>(page_size)));
    // Not in WAL mode (journal_mode = WAL was refused): there is no WAL to checkpoint.
    if (!c.ok() && c.status().code() != StatusCode::kFailedPrecondition) return c.status();
    if (c.ok()) impl->checkpointer_ = std::move(c).value();
  }
  return std::unique_ptr<Repository>(std::move(impl));
}

// One caller's clip waiting in the group-commit queue; lives on that caller's stack.
struct SqliteRepositoryImpl::PendingPut {
  const PreparedClip* put;
  const CancelCheck* cancelled;  // the caller's, alive until it is answered; may be empty
  Result<PutResult> result = Internal("clip not written");
  bool done = false;  // GUARDED_BY(group_mu_)
};

Result<PutResult> SqliteRepositoryImpl::PutClip(const NewClip& in, const CancelCheck& cancelled) {
  SourceEncoder sources;
  MOTIONDB_ASSIGN_OR_RETURN(const PreparedClip prepared, PreparePut(in, sources));
  PendingPut me{&prepared, &cancelled};
  std::unique_lock lock(group_mu_);
  group_queue_.push_back(&me);
  while (!me.done) {
    if (group_writing_) {
      group_cv_.wait(lock);
      continue;
    }
    // Lead: take what is queued (this caller's clip among it unless more than kMaxGroup
    // were ahead of it; then it leads again, or follows, next round).
    group_writing_ = true;
    std::vector<PendingPut*> group;
    while (!group_queue_.empty() && group.size() < kMaxGroup) {
      group.push_back(group_queue_.front());
      group_queue_.pop_front();
    }
    lock.unlock();
    try {
      WriteGroup(group);
    } catch (const std::exception& e) {  // bad_alloc: answer everyone rather than hang them
      for (PendingPut* p : group) p->result = Internal(std::string("writing clips: ") + e.what());
    }
    lock.lock();
    for (PendingPut* p : group) p->done = true;
    group_writing_ = false;
    group_cv_.notify_all();
  }
  return std::move(me.result);
}

std::vector<Result<PutResult>> SqliteRepositoryImpl::PutClips(std::span<const NewClip> clips,
                                                              const CancelCheck& cancelled) {
  // Validated and encoded on this thread; the ones that pass are written as one group (one
  // transaction, WriteGroup), serialised with the group-commit leaders by write_mu_.
  std::vector<Result<PutResult>> out;
  out.reserve(clips.size());
  std::vector<Result<PreparedClip>> prepared;
  prepared.reserve(clips.size());
  std::vector<PendingPut> pending;
  pending.reserve(clips.size());
  SourceEncoder sources;
  for (const NewClip& clip : clips) {
    prepared.push_back(PreparePut(clip, sources));
    if (prepared.back().ok()) pending.push_back(PendingPut{&*prepared.back(), &cancelled});
  }
  if (!pending.empty()) {
    std::vector<PendingPut*> group;
    for (PendingPut& p : pending) group.push_back(&p);
    try {
      WriteGroup(group);
    } catch (const std::exception& e) {
      for (PendingPut* p : group) p->result = Internal(std::string("writing clips: ") + e.what());
    }
  }
  std::size_t next = 0;
  for (Result<PreparedClip>& p : prepared) {
    if (!p.ok()) {
      out.push_back(p.status());
    } else {
      out.push_back(std::move(pending[next++].result));
    }
  }
  return out;
}

void SqliteRepositoryImpl::WriteGroup(const std::vector<PendingPut*>& group) {
  std::lock_guard lock(write_mu_);
  // However the group ends, a source file written for a clip that is not stored goes (the same
  // clip twice in a group is written once and stored once: its file stays).
  files_written_.clear();
  struct RemoveUnstoredFiles {
    SqliteRepositoryImpl& repo;
    const std::vector<PendingPut*>& group;
    ~RemoveUnstoredFiles() {
      for (const std::string& id : repo.files_written_) {
        const bool stored = std::any_of(group.begin(), group.end(), [&](const PendingPut* p) {
          return p->put->id == id && p->result.ok() && p->result->created;
        });
        if (!stored) repo.files_.Remove(id);
      }
      repo.files_written_.clear();
    }
  } remove_unstored{*this, group};
  std::vector<PendingPut*> live = group;
  auto fail_all = [&](const Status& s) {
    for (PendingPut* p : live) p->result = s;
  };
  // A clip that passed PrepareClip almost never fails inside its inserts, so a round first
  // writes the clips without a SAVEPOINT each (one costs ~8 % of a small clip's ingest: SQLite
  // copies every page the clip changes into the savepoint's journal). When a clip does fail,
  // the round is rolled back and written again with one SAVEPOINT a clip, so the failed clip is
  // undone alone.
  bool savepoint_each = false;
  while (!live.empty()) {
    Result<Transaction> tx = Transaction::Begin(writer_, Transaction::Mode::kImmediate);
    if (!tx.ok()) return fail_all(tx.status());
    bool failed_without_savepoint = false;
    for (PendingPut* p : live) {
      if (savepoint_each) {
        if (Status s = writer_.ExecCached("SAVEPOINT put_clip"); !s.ok()) return fail_all(s);
      }
      p->result = InsertPrepared(*p->put);
      if (!p->result.ok()) {
        if (sqlite3_get_autocommit(writer_.get())) {
          // SQLite rolled the whole transaction back (disk full, I/O error, ...): the clips
          // written before this one in the group are gone too.
          return fail_all(p->result.status());
        }
        if (!savepoint_each) {
          failed_without_savepoint = true;
          break;
        }
        // Undo this clip alone; the others stay in the transaction.
        if (Status s = writer_.ExecCached("ROLLBACK TO put_clip"); !s.ok()) return fail_all(s);
      }
      if (savepoint_each) {
        if (Status s = writer_.ExecCached("RELEASE put_clip"); !s.ok()) return fail_all(s);
      }
    }
    if (failed_without_savepoint) {
      savepoint_each = true;
      continue;  // ~Transaction: ROLLBACK, then the same clips again, a SAVEPOINT each
    }
    // Last, right before the COMMIT: a caller that gave up while its clip was written (its
    // deadline passed, its client left) is answered kCancelled and its clip is not stored.
    // Its rows are in the transaction already, so the transaction is rolled back and the
    // others written again (rare: only a call cancelled inside its write costs the re-run).
    std::vector<PendingPut*> kept;
    bool undo = false;
    // The clips of one PutClips share its check: it is asked once, not once a clip (a gRPC
    // cancellation check takes the call's locks).
    const CancelCheck* asked = nullptr;
    bool asked_cancelled = false;
    for (PendingPut* p : live) {
      if (p->cancelled != asked) {
        asked = p->cancelled;
        asked_cancelled = *asked && (*asked)();
      }
      if (asked_cancelled) {
        if (p->result.ok() && p->result->created) undo = true;
        p->result = Cancelled("cancelled before the write committed; nothing was stored");
      } else {
        kept.push_back(p);
      }
    }
    if (!undo) {
      live = std::move(kept);
      if (Status s = tx->Commit(); !s.ok()) {
        // Nothing of the group is stored (the transaction rolls back): every caller gets it.
        return fail_all(s);
      }
      return;
    }
    live = std::move(kept);
  }  // ~Transaction of a round not committed: ROLLBACK
}

Result<PreparedClip> SqliteRepositoryImpl::PreparePut(const NewClip& in, SourceEncoder& sources) {
  // Validate and encode everything before queueing for the writer. A clip stored already is
  // written as nothing (InsertPrepared finds it): spare a re-sent clip the compression.
  return PrepareClip(in, sources, [this](const std::string& id) { return !StoredAlready(id); });
}

bool SqliteRepositoryImpl::StoredAlready(std::string_view id) {
  Lease lease = Acquire();
  Result<CachedStatement> cached = lease.db().Cached("SELECT 1 FROM clips WHERE id = ?1");
  if (!cached.ok()) return false;
  Statement& st = **cached;
  st.BindText(1, id);
  Result<bool> row = st.Step();
  return row.ok() && *row;
}

Result<PutResult> SqliteRepositoryImpl::InsertPrepared(const PreparedClip& p) {
  const NewClip& in = *p.in;
  const Skeleton& skeleton = in.clip.skeleton;
  const Motion& motion = in.clip.motion;
  const std::string& id = p.id;
  {
    MOTIONDB_ASSIGN_OR_RETURN(CachedStatement st,
                              writer_.Cached("SELECT 1 FROM clips WHERE id = ?1"));
    st->BindText(1, id);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st->Step());
    if (row) {
      // Nothing written for this clip; the stored one's metadata for the caller.
      MOTIONDB_ASSIGN_OR_RETURN(ClipInfo info, LoadInfo(writer_, id));
      return PutResult{id, false, std::move(info)};
    }
  }
  const std::int64_t created_unix_ms = in.created_unix_ms > 0 ? in.created_unix_ms : NowUnixMs();
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        CachedStatement st,
        writer_.Cached(
            "INSERT INTO skeletons(id, hierarchy, joint_count, channel_count, rig, canonical) "
            "VALUES(?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT(id) DO NOTHING"));
    st->BindText(1, p.skeleton_id).BindBlob(2, p.hierarchy);
    st->BindInt(3, static_cast<std::int64_t>(skeleton.joints.size()))
        .BindInt(4, skeleton.channel_count);
    st->BindText(5, in.signature.mapping.rig).BindBlob(6, p.canonical);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        CachedStatement st,
        writer_.Cached("INSERT INTO clips(id, name, skeleton_id, frames, frame_time, joint_count, "
                       "channel_count, byte_size, created_unix_ms, signature_settings, parent_ids, "
                       "parameters_json, reader_version) "
                       "VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)"));
    st->BindText(1, id).BindText(2, in.name).BindText(3, p.skeleton_id);
    st->BindInt(4, motion.frames).BindDouble(5, motion.frame_time);
    st->BindInt(6, static_cast<std::int64_t>(skeleton.joints.size())).BindInt(7, motion.channels);
    st->BindInt(8, static_cast<std::int64_t>(in.SourceBytes().size())).BindInt(9, created_unix_ms);
    st->BindText(10, p.sig.settings);
    if (in.provenance) {
      st->BindText(11, p.parent_ids).BindText(12, in.provenance->parameters_json);
    } else {
      st->BindNull(11).BindNull(12);
    }
    st->BindInt(13, in.reader_version);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }
  if (!in.tags.empty()) {
    MOTIONDB_ASSIGN_OR_RETURN(
        CachedStatement st,
        writer_.Cached("INSERT INTO clip_tags(clip_id, key, value) VALUES(?1, ?2, ?3)"));
    for (const auto& [k, v] : in.tags) {
      st->BindText(1, id).BindText(2, k).BindText(3, v);
      MOTIONDB_RETURN_IF_ERROR(st->Run());
      st->Reset();
    }
  }
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        CachedStatement st,
        writer_.Cached("INSERT INTO clip_sources(clip_id, bytes, codec) VALUES(?1, ?2, ?3)"));
    const bool raw = p.source.codec == SourceCodec::kRaw;
    std::string_view bytes = raw ? in.SourceBytes() : p.source.bytes;
    SourceCodec codec = p.source.codec;
    if (raw && write_files_ && bytes.size() >= kSourceFileMinBytes) {
      // Its row does not exist (checked above, under the writer's lock): the file is this
      // clip's alone until the COMMIT, and complete on disk before it. A staged file is
      // renamed into place (the staged_source is the caller's, handed over for this put): a
      // spool of this library's (StageSource, SpoolSource), whose mapping (which `bytes` may be)
      // stays readable once renamed.
      files_written_.push_back(id);
      auto* spool = dynamic_cast<SourceSpool*>(in.staged_source.get());
      const bool adoptable = spool != nullptr && !spool->path().empty() &&
                             spool->size() == bytes.size() && (spool->synced() || !files_.sync());
      Status kept = adoptable ? files_.Adopt(*spool, id) : files_.Write(id, bytes);
      if (!kept.ok() && adoptable) kept = files_.Write(id, bytes);
      MOTIONDB_RETURN_IF_ERROR(kept);
      codec = SourceCodec::kFile;
      bytes = {};
    }
    st->BindText(1, id).BindInt(3, static_cast<std::int64_t>(codec));
    MOTIONDB_RETURN_IF_ERROR(InsertBlob(writer_, *st, 2, "clip_sources", "bytes", bytes));
  }
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(writer_, id, p.sig));
  for (const EncodedSignature& e : p.extras) {
    MOTIONDB_RETURN_IF_ERROR(InsertSignature(writer_, id, e));
  }
  return PutResult{id, true, InfoOfPrepared(p, created_unix_ms)};
}

Result<ClipInfo> SqliteRepositoryImpl::LoadInfo(Database& db, std::string_view id) {
  MOTIONDB_ASSIGN_OR_RETURN(CachedStatement st, db.Cached(std::string("SELECT ") + kInfoColumns +
                                                          " FROM clips c WHERE c.id = ?1"));
  st->BindText(1, id);
  MOTIONDB_ASSIGN_OR_RETURN(const bool row, st->Step());
  if (!row) return NotFound("no clip with id " + std::string(id));
  ClipInfo info = ReadClipInfo(*st);
  MOTIONDB_RETURN_IF_ERROR(LoadTags(db, info));
  return info;
}

Status SqliteRepositoryImpl::LoadTags(Database& db, ClipInfo& info) {
  MOTIONDB_ASSIGN_OR_RETURN(CachedStatement st,
                            db.Cached("SELECT key, value FROM clip_tags WHERE clip_id = ?1"));
  st->BindText(1, info.id);
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st->Step());
    if (!row) return Status::Ok();
    info.tags.emplace(std::string(st->Text(0)), std::string(st->Text(1)));
  }
}

Result<Signature> SqliteRepositoryImpl::LoadSignature(Database& db, std::string_view id,
                                                      const std::string& settings) {
  MOTIONDB_ASSIGN_OR_RETURN(
      CachedStatement st,
      db.Cached("SELECT data FROM signatures WHERE clip_id = ?1 AND settings = ?2"));
  st->BindText(1, id).BindText(2, settings);
  MOTIONDB_ASSIGN_OR_RETURN(const bool row, st->Step());
  if (!row) {
    return NotFound("clip " + std::string(id) + " has no signature for settings " + settings);
  }
  return DecodeSignature(st->Blob(0));
}

Result<StoredClip> SqliteRepositoryImpl::GetClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(ClipInfo info, LoadInfo(lease.db(), id));
  std::string settings;
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        Statement st, lease.db().Prepare("SELECT signature_settings FROM clips WHERE id = ?1"));
    st.BindText(1, id);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (!row) return NotFound("no clip with id " + std::string(id));
    settings = std::string(st.Text(0));
  }
  MOTIONDB_ASSIGN_OR_RETURN(Signature sig, LoadSignature(lease.db(), id, settings));
  return StoredClip{std::move(info), std::move(sig)};
}

Status SqliteRepositoryImpl::ReadClipData(
    std::string_view id, const std::function<Status(std::string_view, std::string_view)>& fn) {
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT m.data, s.hierarchy FROM clips c LEFT JOIN clip_motion m ON "
                         "m.clip_id = c.id JOIN skeletons s ON s.id = c.skeleton_id "
                         "WHERE c.id = ?1"));
  st.BindText(1, id);
  MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
  if (!row) return NotFound("no clip with id " + std::string(id));
  return fn(st.Blob(0), st.Blob(1));
}

Result<std::string> SqliteRepositoryImpl::ReadSource(std::string_view id, std::int64_t offset,
                                                     std::int64_t max_bytes, bool whole) {
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT s.rowid, s.codec, c.byte_size FROM clip_sources s JOIN clips c "
                         "ON c.id = s.clip_id WHERE s.clip_id = ?1"));
  st.BindText(1, id);
  MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
  if (!row) return NotFound("no clip with id " + std::string(id));
  const std::int64_t codec = st.Int(1);
  const std::int64_t byte_size = st.Int(2);
  const bool in_file = codec == static_cast<std::int64_t>(SourceCodec::kFile);
  if (!in_file) MOTIONDB_RETURN_IF_ERROR(CheckSourceCodec(codec, id));
  // An empty range (the blend cache's "still stored?" probe) reads nothing.
  if (!whole && (max_bytes == 0 || offset >= byte_size)) return std::string();
  if (in_file) {
    const SourceSpan span = SourceSpanOf(byte_size, offset, max_bytes, whole);
    return files_.Read(id, byte_size, span.begin, span.n);
  }
  MOTIONDB_ASSIGN_OR_RETURN(Blob blob, Blob::Open(lease.db(), "clip_sources", "bytes", st.Int(0)));
  if (codec == static_cast<std::int64_t>(SourceCodec::kZstd)) {
    // At most kMaxCompressedSourceBytes once decoded: the whole clip, then the range.
    std::string stored(static_cast<std::size_t>(blob.size()), '\0');
    if (!stored.empty()) MOTIONDB_RETURN_IF_ERROR(blob.Read(0, stored));
    MOTIONDB_ASSIGN_OR_RETURN(std::string source, DecodeSource(stored, byte_size, id));
    return SourceRange(std::move(source), offset, max_bytes, whole);
  }
  // Raw: read only the range, straight from the blob.
  const SourceSpan span = SourceSpanOf(blob.size(), offset, max_bytes, whole);
  std::string out(static_cast<std::size_t>(span.n), '\0');
  if (span.n > 0) MOTIONDB_RETURN_IF_ERROR(blob.Read(span.begin, out));
  return out;
}

Status SqliteRepositoryImpl::ReadClipPage(const ListClipsQuery& q, std::vector<ClipInfo>& clips,
                                          bool& more, std::optional<std::int64_t>& total) {
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(Statement st, lease.db().Prepare(q.sql));
  int at = 1;
  for (const ListClipsQuery::Param& p : q.params) st.BindText(at++, p.value);
  st.BindInt(at, q.page_size + 1);  // one extra row tells whether another page exists
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (!row) break;
    if (static_cast<int>(clips.size()) == q.page_size) {
      more = true;
      break;
    }
    clips.push_back(ReadClipInfo(st));
  }
  for (ClipInfo& info : clips) MOTIONDB_RETURN_IF_ERROR(LoadTags(lease.db(), info));
  if (q.count_sql.empty()) return Status::Ok();
  MOTIONDB_ASSIGN_OR_RETURN(Statement count, lease.db().Prepare(q.count_sql));
  at = 1;
  for (const ListClipsQuery::Param& p : q.count_params) count.BindText(at++, p.value);
  MOTIONDB_ASSIGN_OR_RETURN(const bool counted, count.Step());
  total = counted ? count.Int(0) : 0;
  return Status::Ok();
}

Status SqliteRepositoryImpl::ReadClipRefs(const ListClipsQuery& q, std::vector<ClipRef>& out) {
  Lease lease = Acquire();
  // Cached: only the clip-handle lookups come here, a few fixed texts, and the name lookup
  // runs for every uploaded clip.
  MOTIONDB_ASSIGN_OR_RETURN(CachedStatement st, lease.db().Cached(q.sql));
  int at = 1;
  for (const ListClipsQuery::Param& p : q.params) st->BindText(at++, p.value);
  st->BindInt(at, q.page_size);
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st->Step());
    if (!row) break;
    out.push_back({std::string(st->Text(0)), std::string(st->Text(1))});
  }
  return Status::Ok();
}

Status SqliteRepositoryImpl::DeleteClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  std::lock_guard lock(write_mu_);
  Status deleted = DeleteClipLocked(id);
  // A full disk: the delete needs WAL space before it frees any. The spare file (spare_file.h)
  // gives it that room once.
  if (deleted.code() == StatusCode::kResourceExhausted && spare_.Release()) {
    deleted = DeleteClipLocked(id);
  }
  // After the COMMIT (a crash before it leaves the file, which the next open removes); the
  // writer's lock keeps a new upload of the same bytes from writing it meanwhile.
  if (deleted.ok()) files_.Remove(id);
  if (deleted.ok()) spare_.Ensure();  // best effort: again when there is room
  return deleted;
}

Status SqliteRepositoryImpl::DeleteClipLocked(std::string_view id) {
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(writer_, Transaction::Mode::kImmediate));
  std::string skeleton_id;
  {
    MOTIONDB_ASSIGN_OR_RETURN(Statement st,
                              writer_.Prepare("SELECT skeleton_id FROM clips WHERE id = ?1"));
    st.BindText(1, id);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (!row) return NotFound("no clip with id " + std::string(id));
    skeleton_id = std::string(st.Text(0));
  }
  {
    // Tags, source, motion and signatures go with it (ON DELETE CASCADE).
    MOTIONDB_ASSIGN_OR_RETURN(Statement st, writer_.Prepare("DELETE FROM clips WHERE id = ?1"));
    st.BindText(1, id);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  {
    MOTIONDB_ASSIGN_OR_RETURN(Statement st,
                              writer_.Prepare("DELETE FROM skeletons WHERE id = ?1 AND NOT EXISTS "
                                              "(SELECT 1 FROM clips WHERE skeleton_id = ?1)"));
    st.BindText(1, skeleton_id);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  return tx.Commit();
}

Status SqliteRepositoryImpl::RemoveOrphanSourceFiles() {
  std::lock_guard lock(write_mu_);
  // Inside a write transaction: another process writing this library (a second daemon, or
  // motiondb-admin) writes its files inside its own, so none is between its file and its
  // COMMIT while this runs.
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(writer_, Transaction::Mode::kImmediate));
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      writer_.Prepare("SELECT 1 FROM clip_sources WHERE clip_id = ?1 AND codec = ?2"));
  Result<std::int64_t> removed = files_.RemoveOrphans([&](std::string_view id) -> Result<bool> {
    st.Reset();
    st.BindText(1, id).BindInt(2, static_cast<std::int64_t>(SourceCodec::kFile));
    return st.Step();
  });
  if (!removed.ok()) return removed.status();
  return tx.Commit();
}

Status SqliteRepositoryImpl::PutSignature(std::string_view id, const Signature& signature) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  std::lock_guard lock(write_mu_);
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(writer_, Transaction::Mode::kImmediate));
  const std::string clip_id(id);
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        Statement st, writer_.Prepare("SELECT joint_count, frames FROM clips WHERE id = ?1"));
    st.BindText(1, clip_id);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (!row) return NotFound("no clip with id " + clip_id);
    MOTIONDB_RETURN_IF_ERROR(
        ValidateSignatureFor(signature, static_cast<int>(st.Int(0)), static_cast<int>(st.Int(1))));
  }
  const EncodedSignature sig = EncodeForStorage(signature);
  {
    MOTIONDB_ASSIGN_OR_RETURN(
        Statement st,
        writer_.Prepare("DELETE FROM signatures WHERE clip_id = ?1 AND settings = ?2"));
    st.BindText(1, clip_id).BindText(2, sig.settings);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(writer_, clip_id, sig));
  return tx.Commit();
}

Result<Signature> SqliteRepositoryImpl::GetSignature(std::string_view id,
                                                     const SignatureSettings& settings) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  // The signature first (one lookup, FindSimilar's usual case); only a miss asks whether the
  // clip itself exists, to say which of the two is absent.
  Result<Signature> found = LoadSignature(lease.db(), id, settings.Key());
  if (found.ok() || found.status().code() != StatusCode::kNotFound) return found;
  MOTIONDB_ASSIGN_OR_RETURN(Statement st,
                            lease.db().Prepare("SELECT count(*) FROM clips WHERE id = ?1"));
  st.BindText(1, id);
  MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
  if (!row || st.Int(0) == 0) return NotFound("no clip with id " + std::string(id));
  return found;
}

Status SqliteRepositoryImpl::ReadPaperCandidates(const PaperQuery& q, const std::string& settings,
                                                 MajorMatch match,
                                                 std::vector<PaperCandidate>& out) {
  Lease lease = Acquire();
  if (!q.limit) {
    // The index (settings, key, ec) narrows to |ec diff| <= sigma_query; q.Keep applies the
    // exact criterion (<= min of both spreads) to that small range.
    MOTIONDB_ASSIGN_OR_RETURN(Statement st, lease.db().Prepare(PaperRangeSql(match, "?")));
    st.BindText(1, settings).BindText(2, q.key);
    st.BindDouble(3, q.ec - q.sigma).BindDouble(4, q.ec + q.sigma);
    for (;;) {
      MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
      if (!row) return Status::Ok();
      q.Keep(std::string(st.Text(0)), std::string(st.Text(1)), st.Double(2), st.Double(3), out);
    }
  }
  const std::string column = match == MajorMatch::kNames ? "major_key" : "canonical_key";
  const std::string base =
      "SELECT m.clip_id, c.name, m.ec, m.sigma FROM clip_major m "
      "JOIN clips c ON c.id = m.clip_id WHERE m.settings = ?1 AND m." +
      column + " = ?2 AND ";
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  for (int side = 0; side < 2; ++side) {
    MOTIONDB_ASSIGN_OR_RETURN(
        Statement st,
        lease.db().Prepare(base + (side == 0 ? "m.ec >= ?3 AND m.ec <= ?4 ORDER BY m.ec ASC"
                                             : "m.ec < ?3 AND m.ec >= ?4 ORDER BY m.ec DESC")));
    st.BindText(1, settings).BindText(2, q.key).BindDouble(3, q.ec);
    st.BindDouble(4, side == 0 ? q.ec + q.sigma : q.ec - q.sigma);
    int taken = 0;
    while (taken < *q.limit) {
      MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
      if (!row) break;
      taken +=
          q.Keep(std::string(st.Text(0)), std::string(st.Text(1)), st.Double(2), st.Double(3), out);
    }
  }
  return Status::Ok();
}

Status SqliteRepositoryImpl::ForEachSignature(
    const SignatureSettings& settings,
    const std::function<Status(std::string_view, const Signature&)>& fn) {
  const std::string key = settings.Key();
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT s.clip_id, s.data FROM signature_features f JOIN signatures s "
                         "ON s.clip_id = f.clip_id AND s.settings = f.settings "
                         "WHERE f.settings = ?1 ORDER BY f.clip_id"));
  st.BindText(1, key);
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (!row) return Status::Ok();
    MOTIONDB_ASSIGN_OR_RETURN(const Signature sig, DecodeSignature(st.Blob(1)));
    const std::string clip_id(st.Text(0));
    MOTIONDB_RETURN_IF_ERROR(fn(clip_id, sig));
  }
}

Status SqliteRepositoryImpl::ReadSkeleton(
    std::string_view skeleton_id,
    const std::function<Status(std::string_view, std::string_view, std::string_view)>& fn) {
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT hierarchy, rig, canonical FROM skeletons WHERE id = ?1"));
  st.BindText(1, skeleton_id);
  MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
  if (!row) return NotFound("no skeleton with id " + std::string(skeleton_id));
  return fn(st.Blob(0), st.Text(1), st.Blob(2));
}

Result<RepositoryStats> SqliteRepositoryImpl::GetStats() {
  Lease lease = Acquire();
  Database& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx, Transaction::Begin(db, Transaction::Mode::kDeferred));
  RepositoryStats stats;
  MOTIONDB_ASSIGN_OR_RETURN(stats.clips, QueryInt(db, "SELECT count(*) FROM clips"));
  MOTIONDB_ASSIGN_OR_RETURN(stats.total_frames,
                            QueryInt(db, "SELECT coalesce(sum(frames), 0) FROM clips"));
  MOTIONDB_ASSIGN_OR_RETURN(stats.skeletons, QueryInt(db, "SELECT count(*) FROM skeletons"));
  MOTIONDB_ASSIGN_OR_RETURN(const std::int64_t pages, QueryInt(db, "PRAGMA page_count"));
  MOTIONDB_ASSIGN_OR_RETURN(const std::int64_t page_size, QueryInt(db, "PRAGMA page_size"));
  // With the sources kept beside it (the files' sizes are their clips' byte_size).
  MOTIONDB_ASSIGN_OR_RETURN(
      const std::int64_t file_bytes,
      QueryInt(db, ("SELECT coalesce(sum(c.byte_size), 0) FROM clips c JOIN clip_sources s ON "
                    "s.clip_id = c.id WHERE c.byte_size >= " +
                    std::to_string(kSourceFileMinBytes) +
                    " AND s.codec = " + std::to_string(static_cast<int>(SourceCodec::kFile)))
                       .c_str()));
  stats.database_bytes = pages * page_size + file_bytes;
  return stats;
}

// --- Candidate-index support.

Result<std::int64_t> SqliteRepositoryImpl::CountSignatures(const SignatureSettings& settings) {
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT count(*) FROM signature_features WHERE settings = ?1"));
  const std::string key = settings.Key();  // bound without a copy: must outlive the step
  st.BindText(1, key);
  MOTIONDB_RETURN_IF_ERROR(st.Step().status());
  return st.Int(0);
}

Result<std::int64_t> SqliteRepositoryImpl::CountSignaturesUpTo(const SignatureSettings& settings,
                                                               std::int64_t at_most) {
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st, lease.db().Prepare("SELECT count(*) FROM (SELECT 1 FROM signature_features "
                                       "WHERE settings = ?1 LIMIT ?2)"));
  const std::string key = settings.Key();  // bound without a copy: must outlive the step
  st.BindText(1, key).BindInt(2, std::max<std::int64_t>(at_most, 0));
  MOTIONDB_RETURN_IF_ERROR(st.Step().status());
  return st.Int(0);
}

namespace {
Result<std::int64_t> LastChangeSeq(Database& db) {
  return QueryInt(db, "SELECT coalesce(max(seq), 0) FROM feature_changes");
}
}  // namespace

Result<std::int64_t> SqliteRepositoryImpl::ForEachFeaturesWithSeq(
    const SignatureSettings& settings, const std::function<Status(const FeatureRow&)>& fn) {
  const std::string key = settings.Key();
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  // Read first: the snapshot starts with this read, so seq and the rows agree.
  MOTIONDB_ASSIGN_OR_RETURN(const std::int64_t seq, LastChangeSeq(lease.db()));
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT clip_id, features FROM signature_features WHERE settings = ?1 "
                         "ORDER BY clip_id"));
  st.BindText(1, key);
  FeatureRow row;
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool has, st.Step());
    if (!has) return seq;
    MOTIONDB_ASSIGN_OR_RETURN(const std::vector<double> features, DecodeFeatures(st.Blob(1)));
    row.clip_id = std::string(st.Text(0));
    row.features = features;
    MOTIONDB_RETURN_IF_ERROR(fn(row));
  }
}

Result<CandidateStore::FeatureChanges> SqliteRepositoryImpl::FeatureChangesSince(
    const SignatureSettings& settings, std::int64_t after_seq) {
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  FeatureChanges out;
  MOTIONDB_ASSIGN_OR_RETURN(const std::int64_t last, LastChangeSeq(lease.db()));
  out.last_seq = std::max(last, after_seq);
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT DISTINCT clip_id FROM feature_changes WHERE settings = ?1 "
                         "AND seq > ?2 AND seq <= ?3 ORDER BY clip_id"));
  const std::string key = settings.Key();  // bound without a copy: must outlive the steps
  st.BindText(1, key).BindInt(2, after_seq).BindInt(3, out.last_seq);
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (!row) return out;
    out.clip_ids.emplace_back(st.Text(0));
  }
}

Result<std::vector<std::optional<std::vector<double>>>> SqliteRepositoryImpl::GetFeatures(
    const SignatureSettings& settings, std::span<const std::string> ids) {
  std::vector<std::optional<std::vector<double>>> out(ids.size());
  if (ids.empty()) return out;
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(
      CachedStatement st,
      lease.db().Cached(
          "SELECT features FROM signature_features WHERE settings = ?1 AND clip_id = ?2"));
  const std::string key = settings.Key();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    st->BindText(1, key).BindText(2, ids[i]);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st->Step());
    if (row) {
      MOTIONDB_ASSIGN_OR_RETURN(out[i], DecodeFeatures(st->Blob(0)));
    }
    st->Reset();
  }
  return out;
}

Result<std::vector<std::optional<StoredClip>>> SqliteRepositoryImpl::GetClipsWithSignature(
    std::span<const std::string> ids, const SignatureSettings& settings) {
  std::vector<std::optional<StoredClip>> out(ids.size());
  if (ids.empty()) return out;
  Lease lease = Acquire();
  Database& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx, Transaction::Begin(db, Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(CachedStatement info_st,
                            db.Cached(std::string("SELECT ") + kInfoColumns +
                                      ", s.data FROM clips c JOIN signatures s ON "
                                      "s.clip_id = c.id AND s.settings = ?2 WHERE c.id = ?1"));
  const std::string key = settings.Key();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    info_st->BindText(1, ids[i]).BindText(2, key);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, info_st->Step());
    if (row) {
      StoredClip clip;
      clip.info = ReadClipInfo(*info_st);
      MOTIONDB_ASSIGN_OR_RETURN(clip.signature, DecodeSignature(info_st->Blob(kInfoColumnCount)));
      MOTIONDB_RETURN_IF_ERROR(LoadTags(db, clip.info));
      out[i] = std::move(clip);
    }
    info_st->Reset();
  }
  return out;
}

Status SqliteRepositoryImpl::ForEachMajor(const SignatureSettings& settings,
                                          const std::function<Status(const MajorRow&)>& fn) {
  const std::string key = settings.Key();  // bound without a copy: must outlive the steps
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(Statement st,
                            lease.db().Prepare(std::string("SELECT ") + kMajorColumns +
                                               " FROM clip_major WHERE settings = ?1"));
  st.BindText(1, key);
  MajorRow row;
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool has, st.Step());
    if (!has) return Status::Ok();
    ReadMajorRow(st, row);
    MOTIONDB_RETURN_IF_ERROR(fn(row));
  }
}

Result<std::vector<std::optional<MajorRow>>> SqliteRepositoryImpl::GetMajors(
    const SignatureSettings& settings, std::span<const std::string> ids) {
  std::vector<std::optional<MajorRow>> out(ids.size());
  if (ids.empty()) return out;
  const std::string key = settings.Key();
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(Transaction tx,
                            Transaction::Begin(lease.db(), Transaction::Mode::kDeferred));
  MOTIONDB_ASSIGN_OR_RETURN(Statement st,
                            lease.db().Prepare(std::string("SELECT ") + kMajorColumns +
                                               " FROM clip_major WHERE clip_id = ?1 AND "
                                               "settings = ?2"));
  for (std::size_t i = 0; i < ids.size(); ++i) {
    st.BindText(1, ids[i]).BindText(2, key);
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (row) {
      out[i].emplace();
      ReadMajorRow(st, *out[i]);
    }
    st.Reset();
  }
  return out;
}

// --- Copy support.

Result<std::vector<Signature>> SqliteRepositoryImpl::GetClipSignatures(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Lease lease = Acquire();
  MOTIONDB_ASSIGN_OR_RETURN(
      Statement st,
      lease.db().Prepare("SELECT s.data FROM clips c JOIN signatures s ON s.clip_id = c.id "
                         "WHERE c.id = ?1 "
                         "ORDER BY (s.settings = c.signature_settings) DESC, s.settings"));
  st.BindText(1, id);
  std::vector<Signature> out;
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const bool row, st.Step());
    if (!row) break;
    MOTIONDB_ASSIGN_OR_RETURN(Signature sig, DecodeSignature(st.Blob(0)));
    out.push_back(std::move(sig));
  }
  if (out.empty()) return NotFound("no clip with id " + std::string(id));
  return out;
}

}  // namespace

Result<std::unique_ptr<Repository>> SqliteRepository::Open(const SqliteOptions& options) {
  return SqliteRepositoryImpl::Open(options);
}

}  // namespace motiondb
