#include "storage/sqlite_repository.h"

#include <openssl/rand.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>

#include "storage/byte_io.h"
#include "storage/candidate_store.h"
#include "storage/clip_validation.h"
#include "storage/content_id.h"
#include "storage/motion_codec.h"
#include "storage/page_token.h"
#include "storage/schema.h"
#include "storage/signature_codec.h"
#include "storage/source_codec.h"
#include "storage/sqlite_checkpointer.h"
#include "storage/sqlite_handle.h"

#ifndef MOTIONDB_VERSION
#define MOTIONDB_VERSION "unknown"
#endif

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

constexpr std::int64_t kMaxSourceChunk = std::int64_t{64} << 20;
constexpr const char* kSecretKey = "page_token_secret";

// The clip columns every metadata read selects, in ReadInfo's order.
constexpr const char* kInfoColumns =
    "c.id, c.name, c.frames, c.frame_time, c.joint_count, c.channel_count, c.skeleton_id, "
    "c.created_unix_ms, c.byte_size, c.parent_ids, c.parameters_json, c.reader_version";

ClipInfo ReadInfo(const Statement& st) {
  ClipInfo info;
  info.id = std::string(st.Text(0));
  info.name = std::string(st.Text(1));
  info.frames = static_cast<int>(st.Int(2));
  info.frame_time = st.Double(3);
  info.joints = static_cast<int>(st.Int(4));
  info.channels = static_cast<int>(st.Int(5));
  info.skeleton_id = std::string(st.Text(6));
  info.created_unix_ms = st.Int(7);
  info.byte_size = st.Int(8);
  if (!st.IsNull(9)) {
    Provenance p;
    const std::string_view ids = st.Text(9);
    std::size_t start = 0;
    while (start < ids.size()) {
      const std::size_t comma = std::min(ids.find(',', start), ids.size());
      p.parent_ids.emplace_back(ids.substr(start, comma - start));
      start = comma + 1;
    }
    p.parameters_json = std::string(st.Text(10));
    info.provenance = std::move(p);
  }
  info.reader_version = st.IsNull(11) ? 0 : static_cast<int>(st.Int(11));
  return info;
}

std::int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Result<std::int64_t> QueryInt(Database& db, const char* sql) {
  Result<Statement> st = db.Prepare(sql);
  if (!st.ok()) return st.status();
  Result<bool> row = st->Step();
  if (!row.ok()) return row.status();
  if (!*row) return Internal(std::string("no row from ") + sql);
  return st->Int(0);
}

Status InsertSignature(Database& db, const std::string& clip_id, const EncodedSignature& e) {
  {
    Result<CachedStatement> cached = db.Cached(
        "INSERT INTO signatures(clip_id, settings, engine_version, data) VALUES(?1, ?2, ?3, ?4)");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    st.BindText(1, clip_id)
        .BindText(2, e.settings)
        .BindText(3, MOTIONDB_VERSION)
        .BindBlob(4, e.data);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  {
    Result<CachedStatement> cached =
        db.Cached("INSERT INTO signature_features(settings, clip_id, features) VALUES(?1, ?2, ?3)");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    st.BindText(1, e.settings).BindText(2, clip_id).BindBlob(3, e.features);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  Result<CachedStatement> cached = db.Cached(
      "INSERT INTO clip_major(clip_id, settings, major_key, major_count, ec, sigma, "
      "canonical_key) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  if (!cached.ok()) return cached.status();
  Statement& st = **cached;
  st.BindText(1, clip_id).BindText(2, e.settings).BindText(3, e.major_key);
  st.BindInt(4, e.major_count).BindDouble(5, e.ec).BindDouble(6, e.sigma);
  if (e.canonical_key.empty()) {
    st.BindNull(7);
  } else {
    st.BindText(7, e.canonical_key);
  }
  return st.Run();
}

class SqliteRepositoryImpl final : public Repository, public CandidateStore {
 public:
  static Result<std::unique_ptr<Repository>> Open(const SqliteOptions& options);

  Result<PutResult> PutClip(const NewClip& clip) override;
  std::vector<Result<PutResult>> PutClips(std::span<const NewClip> clips) override;
  Result<StoredClip> GetClip(std::string_view id) override;
  Result<Clip> GetClipData(std::string_view id) override;
  Result<std::string> GetClipSource(std::string_view id) override;
  Result<std::string> ReadClipSource(std::string_view id, std::int64_t offset,
                                     std::int64_t max_bytes) override;
  Result<ClipPage> ListClips(const ListClipsRequest& request) override;
  Status DeleteClip(std::string_view id) override;
  Status PutSignature(std::string_view id, const Signature& signature) override;
  Result<Signature> GetSignature(std::string_view id, const SignatureSettings& settings) override;
  Result<std::vector<PaperCandidate>> FindPaperSimilar(const Signature& query,
                                                       MajorMatch match) override;
  Status ForEachFeatures(const SignatureSettings& settings,
                         const std::function<Status(const FeatureRow&)>& fn) override;
  Status ForEachSignature(
      const SignatureSettings& settings,
      const std::function<Status(std::string_view, const Signature&)>& fn) override;
  Result<StoredSkeleton> GetSkeleton(std::string_view skeleton_id) override;
  Result<RepositoryStats> GetStats() override;

  // Candidate-index support (storage/candidate_store.h; defined at the end of the file).
  CandidateStore* candidates() override { return this; }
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
  Result<std::vector<PaperCandidate>> FindPaperSimilarTop(const Signature& query, MajorMatch match,
                                                          int limit) override;
  Status ForEachMajor(const SignatureSettings& settings,
                      const std::function<Status(const MajorRow&)>& fn) override;
  Result<std::vector<std::optional<MajorRow>>> GetMajors(const SignatureSettings& settings,
                                                         std::span<const std::string> ids) override;
  std::string path_;  // set once by Open
  // Copy support (defined at the end of the file).
  Result<std::vector<Signature>> GetClipSignatures(std::string_view id) override;

 private:
  // A reader connection borrowed from the pool for one call; returned on destruction.
  class Lease {
   public:
    Lease(SqliteRepositoryImpl* repo, Database* db) : repo_(repo), db_(db) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() { repo_->Release(db_); }
    Database& db() { return *db_; }

   private:
    SqliteRepositoryImpl* repo_;
    Database* db_;
  };

  SqliteRepositoryImpl(Database writer, std::vector<Database> readers, std::string secret)
      : writer_(std::move(writer)), readers_(std::move(readers)), tokens_(std::move(secret)) {
    for (Database& r : readers_) free_readers_.push_back(&r);
  }

  Lease Acquire() {
    std::unique_lock lock(pool_mu_);
    pool_cv_.wait(lock, [this] { return !free_readers_.empty(); });
    Database* db = free_readers_.back();
    free_readers_.pop_back();
    return Lease(this, db);
  }
  void Release(Database* db) {
    {
      std::lock_guard lock(pool_mu_);
      free_readers_.push_back(db);
    }
    pool_cv_.notify_one();
  }

  // Reads done on a leased reader inside one snapshot.
  Result<ClipInfo> LoadInfo(Database& db, std::string_view id);
  Status LoadTags(Database& db, ClipInfo& info);
  Result<Signature> LoadSignature(Database& db, std::string_view id, const std::string& settings);
  Result<std::string> ReadSource(std::string_view id, std::int64_t offset, std::int64_t max_bytes,
                                 bool whole);

  // PutClip, as group commit: each call validates and encodes its clip on its own thread
  // (PreparePut), then queues it; whichever caller finds no batch being written becomes the
  // leader and writes every queued clip (up to kMaxGroup) in one transaction, each inside its
  // own SAVEPOINT so a failing clip is undone alone; every caller is answered only after that
  // COMMIT returned. Concurrent uploads thus share one commit instead of one each.
  struct PreparedPut;
  struct PendingPut;
  static constexpr std::size_t kMaxGroup = 64;
  Result<PreparedPut> PreparePut(const NewClip& in);
  bool StoredAlready(std::string_view id);  // on a reader; may be stale (a hint only)
  Result<PutResult> InsertPrepared(const PreparedPut& p);  // inside the open transaction
  void WriteGroup(const std::vector<PendingPut*>& group);

  std::mutex group_mu_;
  std::condition_variable group_cv_;
  std::deque<PendingPut*> group_queue_;  // GUARDED_BY(group_mu_)
  bool group_writing_ = false;           // GUARDED_BY(group_mu_): a leader is writing

  std::mutex write_mu_;
  Database writer_;  // GUARDED_BY(write_mu_): the only connection that writes
  // WAL checkpoints in the background (null when read-only); declared after writer_ so it is
  // destroyed, and its hook removed, before writer_ closes.
  std::unique_ptr<WalCheckpointer> checkpointer_;

  std::mutex pool_mu_;
  std::condition_variable pool_cv_;
  std::vector<Database> readers_;        // fixed after construction
  std::vector<Database*> free_readers_;  // GUARDED_BY(pool_mu_)

  const PageTokenCodec tokens_;  // immutable, safe to share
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
  Result<Database> writer = Database::Open(options.path, write_flags, options.busy_timeout_ms);
  if (!writer.ok()) return writer.status();
  Database& w = *writer;
  if (!options.read_only && sqlite3_db_readonly(w.get(), "main") == 1) {
    // SQLite quietly falls back to read-only when it cannot write the file; say so plainly
    // instead of failing later on the WAL files with "unable to open database file".
    return Unavailable("database file " + options.path +
                       " is read-only (read-only file system or no write permission); the "
                       "server needs it writable");
  }
  MOTIONDB_RETURN_IF_ERROR(w.Exec("PRAGMA foreign_keys = ON"));
  if (!options.read_only) {
    MOTIONDB_RETURN_IF_ERROR(w.Exec("PRAGMA journal_mode = WAL"));
    const std::string sync =
        std::string("PRAGMA synchronous = ") + SqliteSynchronousName(options.synchronous);
    MOTIONDB_RETURN_IF_ERROR(w.Exec(sync.c_str()));
    MOTIONDB_RETURN_IF_ERROR(Migrate(w));
  } else {
    Result<int> version = SchemaVersion(w);
    if (!version.ok()) return version.status();
    if (*version != kSchemaVersion) {
      return FailedPrecondition("read-only database has schema version " +
                                std::to_string(*version) + ", this build needs " +
                                std::to_string(kSchemaVersion) + " (open it writable to migrate)");
    }
  }

  // The page-token secret: made once per database, so tokens survive restarts.
  std::string secret;
  {
    Result<Statement> st = w.Prepare("SELECT value FROM meta WHERE key = ?1");
    if (!st.ok()) return st.status();
    st->BindText(1, kSecretKey);
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (*row) secret = std::string(st->Blob(0));
  }
  if (secret.empty()) {
    if (options.read_only) return FailedPrecondition("read-only database was never initialised");
    secret.resize(32);
    if (RAND_bytes(reinterpret_cast<unsigned char*>(secret.data()), 32) != 1) {
      return Internal("no random bytes for the page-token secret");
    }
    Result<Statement> st =
        w.Prepare("INSERT INTO meta(key, value) VALUES(?1, ?2) ON CONFLICT(key) DO NOTHING");
    if (!st.ok()) return st.status();
    st->BindText(1, kSecretKey).BindBlob(2, secret);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }

  std::vector<Database> readers;
  for (int i = 0; i < options.reader_connections; ++i) {
    Result<Database> r =
        Database::Open(options.path, SQLITE_OPEN_READONLY, options.busy_timeout_ms);
    if (!r.ok()) return r.status();
    // 16 MiB of page cache per reader (SQLite's default is 2 MiB): at a million clips the
    // interior pages of the B-trees a FindSimilar descends then stay cached, so a lookup reads
    // about one page from the file instead of three. Bounded: 16 MiB x reader_connections.
    MOTIONDB_RETURN_IF_ERROR(r->Exec("PRAGMA cache_size = -16384"));
    readers.push_back(std::move(*r));
  }
  std::unique_ptr<SqliteRepositoryImpl> impl(
      new SqliteRepositoryImpl(std::move(w), std::move(readers), std::move(secret)));
  impl->path_ = options.path;
  if (!options.read_only) {
    Result<std::unique_ptr<WalCheckpointer>> c =
        WalCheckpointer::Start(impl->writer_, options.path);
    // Not in WAL mode (journal_mode = WAL was refused): there is no WAL to checkpoint.
    if (!c.ok() && c.status().code() != StatusCode::kFailedPrecondition) return c.status();
    if (c.ok()) impl->checkpointer_ = std::move(c).value();
  }
  return std::unique_ptr<Repository>(std::move(impl));
}

struct SqliteRepositoryImpl::PreparedPut : PreparedClip {};

// One caller's clip waiting in the group-commit queue; lives on that caller's stack.
struct SqliteRepositoryImpl::PendingPut {
  const PreparedPut* put;
  Result<PutResult> result = Internal("clip not written");
  bool done = false;  // GUARDED_BY(group_mu_)
};

Result<PutResult> SqliteRepositoryImpl::PutClip(const NewClip& in) {
  Result<PreparedPut> prepared = PreparePut(in);
  if (!prepared.ok()) return prepared.status();
  PendingPut me{&*prepared};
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

std::vector<Result<PutResult>> SqliteRepositoryImpl::PutClips(std::span<const NewClip> clips) {
  // Validated and encoded on this thread; the ones that pass are written as one group (one
  // transaction, a SAVEPOINT each), serialised with the group-commit leaders by write_mu_.
  std::vector<Result<PutResult>> out;
  out.reserve(clips.size());
  std::vector<Result<PreparedPut>> prepared;
  prepared.reserve(clips.size());
  std::vector<PendingPut> pending;
  pending.reserve(clips.size());
  for (const NewClip& clip : clips) {
    prepared.push_back(PreparePut(clip));
    if (prepared.back().ok()) pending.push_back(PendingPut{&*prepared.back()});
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
  for (Result<PreparedPut>& p : prepared) {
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
  auto fail_all = [&](const Status& s) {
    for (PendingPut* p : group) p->result = s;
  };
  Result<Transaction> tx = Transaction::Begin(writer_, Transaction::Mode::kImmediate);
  if (!tx.ok()) return fail_all(tx.status());
  for (PendingPut* p : group) {
    if (Status s = writer_.ExecCached("SAVEPOINT put_clip"); !s.ok()) return fail_all(s);
    p->result = InsertPrepared(*p->put);
    if (!p->result.ok()) {
      if (sqlite3_get_autocommit(writer_.get())) {
        // SQLite rolled the whole transaction back (disk full, I/O error, ...): the clips
        // written before this one in the group are gone too.
        return fail_all(p->result.status());
      }
      // Undo this clip alone; the others stay in the transaction.
      if (Status s = writer_.ExecCached("ROLLBACK TO put_clip"); !s.ok()) return fail_all(s);
    }
    if (Status s = writer_.ExecCached("RELEASE put_clip"); !s.ok()) return fail_all(s);
  }
  if (Status s = tx->Commit(); !s.ok()) {
    // Nothing of the group is stored (the transaction rolls back): every caller gets the error.
    return fail_all(s);
  }
}

Result<SqliteRepositoryImpl::PreparedPut> SqliteRepositoryImpl::PreparePut(const NewClip& in) {
  // Validate and encode everything before queueing for the writer. A clip stored already is
  // written as nothing (InsertPrepared finds it): spare a re-sent clip the compression.
  Result<PreparedClip> clip =
      PrepareClip(in, [this](const std::string& id) { return !StoredAlready(id); });
  if (!clip.ok()) return clip.status();
  PreparedPut p;
  static_cast<PreparedClip&>(p) = std::move(clip).value();
  return p;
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

Result<PutResult> SqliteRepositoryImpl::InsertPrepared(const PreparedPut& p) {
  const NewClip& in = *p.in;
  const Skeleton& skeleton = in.clip.skeleton;
  const Motion& motion = in.clip.motion;
  const std::string& id = p.id;
  const std::string& hierarchy = p.hierarchy;
  const std::string& skeleton_id = p.skeleton_id;
  const std::string& canonical = p.canonical;
  const std::string& parent_ids = p.parent_ids;
  const std::string& motion_blob = p.motion_blob;
  const EncodedSignature& sig = p.sig;
  const std::vector<EncodedSignature>& extras = p.extras;
  {
    Result<CachedStatement> cached = writer_.Cached("SELECT 1 FROM clips WHERE id = ?1");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    st.BindText(1, id);
    Result<bool> row = st.Step();
    if (!row.ok()) return row.status();
    if (*row) {
      // Nothing written for this clip; the stored one's metadata for the caller.
      Result<ClipInfo> info = LoadInfo(writer_, id);
      if (!info.ok()) return info.status();
      return PutResult{id, false, std::move(info).value()};
    }
  }
  const std::int64_t created_unix_ms = in.created_unix_ms > 0 ? in.created_unix_ms : NowUnixMs();
  {
    Result<CachedStatement> cached = writer_.Cached(
        "INSERT INTO skeletons(id, hierarchy, joint_count, channel_count, rig, canonical) "
        "VALUES(?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT(id) DO NOTHING");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    st.BindText(1, skeleton_id).BindBlob(2, hierarchy);
    st.BindInt(3, static_cast<std::int64_t>(skeleton.joints.size()))
        .BindInt(4, skeleton.channel_count);
    st.BindText(5, in.signature.mapping.rig).BindBlob(6, canonical);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  {
    Result<CachedStatement> cached = writer_.Cached(
        "INSERT INTO clips(id, name, skeleton_id, frames, frame_time, joint_count, "
        "channel_count, byte_size, created_unix_ms, signature_settings, parent_ids, "
        "parameters_json, reader_version) "
        "VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    st.BindText(1, id).BindText(2, in.name).BindText(3, skeleton_id);
    st.BindInt(4, motion.frames).BindDouble(5, motion.frame_time);
    st.BindInt(6, static_cast<std::int64_t>(skeleton.joints.size())).BindInt(7, motion.channels);
    st.BindInt(8, static_cast<std::int64_t>(in.source.size())).BindInt(9, created_unix_ms);
    st.BindText(10, sig.settings);
    if (in.provenance) {
      st.BindText(11, parent_ids).BindText(12, in.provenance->parameters_json);
    } else {
      st.BindNull(11).BindNull(12);
    }
    st.BindInt(13, in.reader_version);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  if (!in.tags.empty()) {
    Result<CachedStatement> cached =
        writer_.Cached("INSERT INTO clip_tags(clip_id, key, value) VALUES(?1, ?2, ?3)");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    for (const auto& [k, v] : in.tags) {
      st.BindText(1, id).BindText(2, k).BindText(3, v);
      MOTIONDB_RETURN_IF_ERROR(st.Run());
      st.Reset();
    }
  }
  {
    Result<CachedStatement> cached =
        writer_.Cached("INSERT INTO clip_sources(clip_id, bytes, codec) VALUES(?1, ?2, ?3)");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    const bool raw = p.source.codec == SourceCodec::kRaw;
    st.BindText(1, id).BindBlob(2, raw ? std::string_view(in.source) : p.source.bytes);
    st.BindInt(3, static_cast<std::int64_t>(p.source.codec));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  {
    Result<CachedStatement> cached =
        writer_.Cached("INSERT INTO clip_motion(clip_id, data) VALUES(?1, ?2)");
    if (!cached.ok()) return cached.status();
    Statement& st = **cached;
    st.BindText(1, id).BindBlob(2, motion_blob);
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(writer_, id, sig));
  for (const EncodedSignature& e : extras)
    MOTIONDB_RETURN_IF_ERROR(InsertSignature(writer_, id, e));
  // What LoadInfo would read back from the rows just written.
  ClipInfo info;
  info.id = id;
  info.name = in.name;
  info.tags = in.tags;
  info.frames = motion.frames;
  info.frame_time = motion.frame_time;
  info.joints = static_cast<int>(skeleton.joints.size());
  info.channels = motion.channels;
  info.skeleton_id = skeleton_id;
  info.created_unix_ms = created_unix_ms;
  info.byte_size = static_cast<std::int64_t>(in.source.size());
  info.provenance = in.provenance;
  info.reader_version = in.reader_version;
  return PutResult{id, true, std::move(info)};
}

Result<ClipInfo> SqliteRepositoryImpl::LoadInfo(Database& db, std::string_view id) {
  Result<CachedStatement> st_lease =
      db.Cached(std::string("SELECT ") + kInfoColumns + " FROM clips c WHERE c.id = ?1");
  if (!st_lease.ok()) return st_lease.status();
  Statement& st = **st_lease;
  st.BindText(1, id);
  Result<bool> row = st.Step();
  if (!row.ok()) return row.status();
  if (!*row) return NotFound("no clip with id " + std::string(id));
  ClipInfo info = ReadInfo(st);
  MOTIONDB_RETURN_IF_ERROR(LoadTags(db, info));
  return info;
}

Status SqliteRepositoryImpl::LoadTags(Database& db, ClipInfo& info) {
  Result<CachedStatement> st_lease =
      db.Cached("SELECT key, value FROM clip_tags WHERE clip_id = ?1");
  if (!st_lease.ok()) return st_lease.status();
  Statement& st = **st_lease;
  st.BindText(1, info.id);
  for (;;) {
    Result<bool> row = st.Step();
    if (!row.ok()) return row.status();
    if (!*row) return Status::Ok();
    info.tags.emplace(std::string(st.Text(0)), std::string(st.Text(1)));
  }
}

Result<Signature> SqliteRepositoryImpl::LoadSignature(Database& db, std::string_view id,
                                                      const std::string& settings) {
  Result<CachedStatement> st_lease =
      db.Cached("SELECT data FROM signatures WHERE clip_id = ?1 AND settings = ?2");
  if (!st_lease.ok()) return st_lease.status();
  Statement& st = **st_lease;
  st.BindText(1, id).BindText(2, settings);
  Result<bool> row = st.Step();
  if (!row.ok()) return row.status();
  if (!*row) {
    return NotFound("clip " + std::string(id) + " has no signature for settings " + settings);
  }
  return DecodeSignature(st.Blob(0));
}

Result<StoredClip> SqliteRepositoryImpl::GetClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<ClipInfo> info = LoadInfo(lease.db(), id);
  if (!info.ok()) return info.status();
  std::string settings;
  {
    Result<Statement> st = lease.db().Prepare("SELECT signature_settings FROM clips WHERE id = ?1");
    if (!st.ok()) return st.status();
    st->BindText(1, id);
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (!*row) return NotFound("no clip with id " + std::string(id));
    settings = std::string(st->Text(0));
  }
  Result<Signature> sig = LoadSignature(lease.db(), id, settings);
  if (!sig.ok()) return sig.status();
  return StoredClip{std::move(*info), std::move(*sig)};
}

Result<Clip> SqliteRepositoryImpl::GetClipData(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Lease lease = Acquire();
  Result<Statement> st = lease.db().Prepare(
      "SELECT m.data, s.hierarchy FROM clips c JOIN clip_motion m ON m.clip_id = c.id "
      "JOIN skeletons s ON s.id = c.skeleton_id WHERE c.id = ?1");
  if (!st.ok()) return st.status();
  st->BindText(1, id);
  Result<bool> row = st->Step();
  if (!row.ok()) return row.status();
  if (!*row) return NotFound("no clip with id " + std::string(id));
  Result<Motion> motion = DecodeMotion(st->Blob(0));
  if (!motion.ok()) return motion.status();
  Result<Skeleton> skeleton = DecodeHierarchy(st->Blob(1));
  if (!skeleton.ok()) return skeleton.status();
  if (skeleton->channel_count != motion->channels) {
    return Internal("stored motion of clip " + std::string(id) +
                    " does not match its skeleton's channel count");
  }
  Clip clip;
  clip.skeleton = std::move(*skeleton);
  clip.motion = std::move(*motion);
  return clip;
}

Result<std::string> SqliteRepositoryImpl::ReadSource(std::string_view id, std::int64_t offset,
                                                     std::int64_t max_bytes, bool whole) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  if (offset < 0 || max_bytes < 0) return InvalidArgument("offset and length must be >= 0");
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<Statement> st = lease.db().Prepare(
      "SELECT s.rowid, s.codec, c.byte_size FROM clip_sources s JOIN clips c ON c.id = s.clip_id "
      "WHERE s.clip_id = ?1");
  if (!st.ok()) return st.status();
  st->BindText(1, id);
  Result<bool> row = st->Step();
  if (!row.ok()) return row.status();
  if (!*row) return NotFound("no clip with id " + std::string(id));
  const std::int64_t codec = st->Int(1);
  const std::int64_t byte_size = st->Int(2);
  MOTIONDB_RETURN_IF_ERROR(CheckSourceCodec(codec, id));
  Result<Blob> blob = Blob::Open(lease.db(), "clip_sources", "bytes", st->Int(0));
  if (!blob.ok()) return blob.status();
  if (codec == static_cast<std::int64_t>(SourceCodec::kZstd)) {
    // An empty range (the blend cache's "still stored?" probe) decodes nothing.
    if (!whole && (max_bytes == 0 || offset >= byte_size)) return std::string();
    // At most kMaxCompressedSourceBytes once decoded: the whole clip, then the range.
    std::string stored(static_cast<std::size_t>(blob->size()), '\0');
    if (!stored.empty()) MOTIONDB_RETURN_IF_ERROR(blob->Read(0, stored));
    Result<std::string> source = DecodeSource(stored, byte_size, id);
    if (!source.ok()) return source.status();
    const std::int64_t size = static_cast<std::int64_t>(source->size());
    if (whole) return std::move(source).value();
    const std::int64_t begin = std::min(offset, size);
    const std::int64_t n = std::min(max_bytes, size - begin);
    if (begin == 0 && n == size) return std::move(source).value();
    return source->substr(static_cast<std::size_t>(begin), static_cast<std::size_t>(n));
  }
  const std::int64_t size = blob->size();
  if (whole) max_bytes = size;
  const std::int64_t begin = std::min(offset, size);
  const std::int64_t n = std::min(max_bytes, size - begin);
  std::string out(static_cast<std::size_t>(n), '\0');
  if (n > 0) MOTIONDB_RETURN_IF_ERROR(blob->Read(begin, out));
  return out;
}

Result<std::string> SqliteRepositoryImpl::GetClipSource(std::string_view id) {
  return ReadSource(id, 0, 0, /*whole=*/true);
}

Result<std::string> SqliteRepositoryImpl::ReadClipSource(std::string_view id, std::int64_t offset,
                                                         std::int64_t max_bytes) {
  return ReadSource(id, offset, std::min(max_bytes, kMaxSourceChunk), /*whole=*/false);
}

Result<ClipPage> SqliteRepositoryImpl::ListClips(const ListClipsRequest& request) {
  Result<ListClipsQuery> q =
      PlanListClips(request, tokens_, kInfoColumns, [](int n) { return "?" + std::to_string(n); });
  if (!q.ok()) return q.status();
  const int page_size = q->page_size;

  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<Statement> st = lease.db().Prepare(q->sql);
  if (!st.ok()) return st.status();
  int at = 1;
  for (const ListClipsQuery::Param& p : q->params) st->BindText(at++, p.value);
  st->BindInt(at, page_size + 1);  // one extra row tells whether another page exists

  ClipPage page;
  bool more = false;
  for (;;) {
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    if (static_cast<int>(page.clips.size()) == page_size) {
      more = true;
      break;
    }
    page.clips.push_back(ReadInfo(*st));
  }
  for (ClipInfo& info : page.clips) MOTIONDB_RETURN_IF_ERROR(LoadTags(lease.db(), info));
  if (more) {
    page.next_page_token =
        tokens_.Issue({page.clips.back().name, page.clips.back().id}, request.filter);
  }
  return page;
}

Status SqliteRepositoryImpl::DeleteClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  std::lock_guard lock(write_mu_);
  Result<Transaction> tx = Transaction::Begin(writer_, Transaction::Mode::kImmediate);
  if (!tx.ok()) return tx.status();
  std::string skeleton_id;
  {
    Result<Statement> st = writer_.Prepare("SELECT skeleton_id FROM clips WHERE id = ?1");
    if (!st.ok()) return st.status();
    st->BindText(1, id);
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (!*row) return NotFound("no clip with id " + std::string(id));
    skeleton_id = std::string(st->Text(0));
  }
  {
    // Tags, source, motion and signatures go with it (ON DELETE CASCADE).
    Result<Statement> st = writer_.Prepare("DELETE FROM clips WHERE id = ?1");
    if (!st.ok()) return st.status();
    st->BindText(1, id);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }
  {
    Result<Statement> st = writer_.Prepare(
        "DELETE FROM skeletons WHERE id = ?1 AND NOT EXISTS "
        "(SELECT 1 FROM clips WHERE skeleton_id = ?1)");
    if (!st.ok()) return st.status();
    st->BindText(1, skeleton_id);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }
  return tx->Commit();
}

Status SqliteRepositoryImpl::PutSignature(std::string_view id, const Signature& signature) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  std::lock_guard lock(write_mu_);
  Result<Transaction> tx = Transaction::Begin(writer_, Transaction::Mode::kImmediate);
  if (!tx.ok()) return tx.status();
  const std::string clip_id(id);
  {
    Result<Statement> st = writer_.Prepare("SELECT joint_count, frames FROM clips WHERE id = ?1");
    if (!st.ok()) return st.status();
    st->BindText(1, clip_id);
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (!*row) return NotFound("no clip with id " + clip_id);
    MOTIONDB_RETURN_IF_ERROR(ValidateSignatureFor(signature, static_cast<int>(st->Int(0)),
                                                  static_cast<int>(st->Int(1))));
  }
  const EncodedSignature sig = EncodeForStorage(signature);
  {
    Result<Statement> st =
        writer_.Prepare("DELETE FROM signatures WHERE clip_id = ?1 AND settings = ?2");
    if (!st.ok()) return st.status();
    st->BindText(1, clip_id).BindText(2, sig.settings);
    MOTIONDB_RETURN_IF_ERROR(st->Run());
  }
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(writer_, clip_id, sig));
  return tx->Commit();
}

Result<Signature> SqliteRepositoryImpl::GetSignature(std::string_view id,
                                                     const SignatureSettings& settings) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  // The signature first (one lookup, FindSimilar's usual case); only a miss asks whether the
  // clip itself exists, to say which of the two is absent.
  Result<Signature> found = LoadSignature(lease.db(), id, settings.Key());
  if (found.ok() || found.status().code() != StatusCode::kNotFound) return found;
  Result<std::int64_t> exists = [&]() -> Result<std::int64_t> {
    Result<Statement> st = lease.db().Prepare("SELECT count(*) FROM clips WHERE id = ?1");
    if (!st.ok()) return st.status();
    st->BindText(1, id);
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    return st->Int(0);
  }();
  if (!exists.ok()) return exists.status();
  if (*exists == 0) return NotFound("no clip with id " + std::string(id));
  return found;
}

Result<std::vector<PaperCandidate>> SqliteRepositoryImpl::FindPaperSimilar(const Signature& query,
                                                                           MajorMatch match) {
  Result<PaperQuery> q = PlanPaperQuery(query, match);
  if (!q.ok()) return q.status();
  std::vector<PaperCandidate> out;
  if (q->key.empty()) return out;  // nothing can match

  // The index (settings, key, ec) narrows to |ec diff| <= sigma_query; the exact criterion
  // (<= min of both spreads) is applied to that small range below.
  const char* sql = match == MajorMatch::kNames ? kPaperByNameSql : kPaperByCanonicalSql;
  const std::string settings = SignatureSettings::Of(query).Key();
  Lease lease = Acquire();
  Result<Statement> st = lease.db().Prepare(sql);
  if (!st.ok()) return st.status();
  st->BindText(1, settings)
      .BindText(2, q->key)
      .BindDouble(3, q->ec - q->sigma)
      .BindDouble(4, q->ec + q->sigma);
  for (;;) {
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    q->Keep(std::string(st->Text(0)), std::string(st->Text(1)), st->Double(2), st->Double(3), out);
  }
  q->Finish(out);
  return out;
}

Status SqliteRepositoryImpl::ForEachFeatures(const SignatureSettings& settings,
                                             const std::function<Status(const FeatureRow&)>& fn) {
  const std::string key = settings.Key();
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<Statement> st = lease.db().Prepare(
      "SELECT clip_id, features FROM signature_features WHERE settings = ?1 ORDER BY clip_id");
  if (!st.ok()) return st.status();
  st->BindText(1, key);
  FeatureRow row;
  for (;;) {
    Result<bool> has = st->Step();
    if (!has.ok()) return has.status();
    if (!*has) return Status::Ok();
    Result<std::vector<double>> features = DecodeFeatures(st->Blob(1));
    if (!features.ok()) return features.status();
    row.clip_id = std::string(st->Text(0));
    row.features = *features;
    MOTIONDB_RETURN_IF_ERROR(fn(row));
  }
}

Status SqliteRepositoryImpl::ForEachSignature(
    const SignatureSettings& settings,
    const std::function<Status(std::string_view, const Signature&)>& fn) {
  const std::string key = settings.Key();
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<Statement> st = lease.db().Prepare(
      "SELECT s.clip_id, s.data FROM signature_features f JOIN signatures s "
      "ON s.clip_id = f.clip_id AND s.settings = f.settings WHERE f.settings = ?1 "
      "ORDER BY f.clip_id");
  if (!st.ok()) return st.status();
  st->BindText(1, key);
  for (;;) {
    Result<bool> has = st->Step();
    if (!has.ok()) return has.status();
    if (!*has) return Status::Ok();
    Result<Signature> sig = DecodeSignature(st->Blob(1));
    if (!sig.ok()) return sig.status();
    const std::string clip_id(st->Text(0));
    MOTIONDB_RETURN_IF_ERROR(fn(clip_id, *sig));
  }
}

Result<StoredSkeleton> SqliteRepositoryImpl::GetSkeleton(std::string_view skeleton_id) {
  if (!IsWellFormedId(skeleton_id)) {
    return InvalidArgument("skeleton id must be 64 lowercase hex digits");
  }
  Lease lease = Acquire();
  Result<Statement> st =
      lease.db().Prepare("SELECT hierarchy, rig, canonical FROM skeletons WHERE id = ?1");
  if (!st.ok()) return st.status();
  st->BindText(1, skeleton_id);
  Result<bool> row = st->Step();
  if (!row.ok()) return row.status();
  if (!*row) return NotFound("no skeleton with id " + std::string(skeleton_id));
  Result<Skeleton> skeleton = DecodeHierarchy(st->Blob(0));
  if (!skeleton.ok()) return skeleton.status();
  Result<std::vector<std::string>> canonical = DecodeNameList(st->Blob(2));
  if (!canonical.ok()) return canonical.status();
  StoredSkeleton out;
  out.id = std::string(skeleton_id);
  out.skeleton = std::move(*skeleton);
  out.mapping.rig = std::string(st->Text(1));
  out.mapping.canonical = std::move(*canonical);
  return out;
}

Result<RepositoryStats> SqliteRepositoryImpl::GetStats() {
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  RepositoryStats stats;
  Result<std::int64_t> v = QueryInt(lease.db(), "SELECT count(*) FROM clips");
  if (!v.ok()) return v.status();
  stats.clips = *v;
  v = QueryInt(lease.db(), "SELECT coalesce(sum(frames), 0) FROM clips");
  if (!v.ok()) return v.status();
  stats.total_frames = *v;
  v = QueryInt(lease.db(), "SELECT count(*) FROM skeletons");
  if (!v.ok()) return v.status();
  stats.skeletons = *v;
  Result<std::int64_t> pages = QueryInt(lease.db(), "PRAGMA page_count");
  if (!pages.ok()) return pages.status();
  Result<std::int64_t> page_size = QueryInt(lease.db(), "PRAGMA page_size");
  if (!page_size.ok()) return page_size.status();
  stats.database_bytes = *pages * *page_size;
  return stats;
}

// --- Candidate-index support.

Result<std::int64_t> SqliteRepositoryImpl::CountSignatures(const SignatureSettings& settings) {
  Lease lease = Acquire();
  Result<Statement> st =
      lease.db().Prepare("SELECT count(*) FROM signature_features WHERE settings = ?1");
  if (!st.ok()) return st.status();
  const std::string key = settings.Key();  // bound without a copy: must outlive the step
  st->BindText(1, key);
  Result<bool> row = st->Step();
  if (!row.ok()) return row.status();
  return st->Int(0);
}

Result<std::int64_t> SqliteRepositoryImpl::CountSignaturesUpTo(const SignatureSettings& settings,
                                                               std::int64_t at_most) {
  Lease lease = Acquire();
  Result<Statement> st = lease.db().Prepare(
      "SELECT count(*) FROM (SELECT 1 FROM signature_features WHERE settings = ?1 LIMIT ?2)");
  if (!st.ok()) return st.status();
  const std::string key = settings.Key();  // bound without a copy: must outlive the step
  st->BindText(1, key).BindInt(2, std::max<std::int64_t>(at_most, 0));
  Result<bool> row = st->Step();
  if (!row.ok()) return row.status();
  return st->Int(0);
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
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  // Read first: the snapshot starts with this read, so seq and the rows agree.
  Result<std::int64_t> seq = LastChangeSeq(lease.db());
  if (!seq.ok()) return seq.status();
  Result<Statement> st = lease.db().Prepare(
      "SELECT clip_id, features FROM signature_features WHERE settings = ?1 ORDER BY clip_id");
  if (!st.ok()) return st.status();
  st->BindText(1, key);
  FeatureRow row;
  for (;;) {
    Result<bool> has = st->Step();
    if (!has.ok()) return has.status();
    if (!*has) return *seq;
    Result<std::vector<double>> features = DecodeFeatures(st->Blob(1));
    if (!features.ok()) return features.status();
    row.clip_id = std::string(st->Text(0));
    row.features = *features;
    MOTIONDB_RETURN_IF_ERROR(fn(row));
  }
}

Result<CandidateStore::FeatureChanges> SqliteRepositoryImpl::FeatureChangesSince(
    const SignatureSettings& settings, std::int64_t after_seq) {
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  FeatureChanges out;
  Result<std::int64_t> last = LastChangeSeq(lease.db());
  if (!last.ok()) return last.status();
  out.last_seq = std::max(*last, after_seq);
  Result<Statement> st = lease.db().Prepare(
      "SELECT DISTINCT clip_id FROM feature_changes WHERE settings = ?1 AND seq > ?2 "
      "AND seq <= ?3 ORDER BY clip_id");
  if (!st.ok()) return st.status();
  const std::string key = settings.Key();  // bound without a copy: must outlive the steps
  st->BindText(1, key).BindInt(2, after_seq).BindInt(3, out.last_seq);
  for (;;) {
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (!*row) return out;
    out.clip_ids.emplace_back(st->Text(0));
  }
}

Result<std::vector<std::optional<std::vector<double>>>> SqliteRepositoryImpl::GetFeatures(
    const SignatureSettings& settings, std::span<const std::string> ids) {
  std::vector<std::optional<std::vector<double>>> out(ids.size());
  if (ids.empty()) return out;
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<CachedStatement> st_lease = lease.db().Cached(
      "SELECT features FROM signature_features WHERE settings = ?1 AND clip_id = ?2");
  if (!st_lease.ok()) return st_lease.status();
  Statement& st = **st_lease;
  const std::string key = settings.Key();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    st.BindText(1, key).BindText(2, ids[i]);
    Result<bool> row = st.Step();
    if (!row.ok()) return row.status();
    if (*row) {
      Result<std::vector<double>> f = DecodeFeatures(st.Blob(0));
      if (!f.ok()) return f.status();
      out[i] = std::move(*f);
    }
    st.Reset();
  }
  return out;
}

Result<std::vector<std::optional<StoredClip>>> SqliteRepositoryImpl::GetClipsWithSignature(
    std::span<const std::string> ids, const SignatureSettings& settings) {
  std::vector<std::optional<StoredClip>> out(ids.size());
  if (ids.empty()) return out;
  Lease lease = Acquire();
  Database& db = lease.db();
  Result<Transaction> tx = Transaction::Begin(db, Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<CachedStatement> info_st_lease =
      db.Cached(std::string("SELECT ") + kInfoColumns +
                ", s.data FROM clips c JOIN signatures s ON "
                "s.clip_id = c.id AND s.settings = ?2 WHERE c.id = ?1");
  if (!info_st_lease.ok()) return info_st_lease.status();
  Statement& info_st = **info_st_lease;
  Result<CachedStatement> tags_st_lease =
      db.Cached("SELECT key, value FROM clip_tags WHERE clip_id = ?1");
  if (!tags_st_lease.ok()) return tags_st_lease.status();
  Statement& tags_st = **tags_st_lease;
  const std::string key = settings.Key();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    info_st.BindText(1, ids[i]).BindText(2, key);
    Result<bool> row = info_st.Step();
    if (!row.ok()) return row.status();
    if (*row) {
      StoredClip clip;
      clip.info = ReadInfo(info_st);
      Result<Signature> sig = DecodeSignature(info_st.Blob(12));
      if (!sig.ok()) return sig.status();
      clip.signature = std::move(*sig);
      tags_st.BindText(1, ids[i]);
      for (;;) {
        Result<bool> t = tags_st.Step();
        if (!t.ok()) return t.status();
        if (!*t) break;
        clip.info.tags.emplace(std::string(tags_st.Text(0)), std::string(tags_st.Text(1)));
      }
      tags_st.Reset();
      out[i] = std::move(clip);
    }
    info_st.Reset();
  }
  return out;
}

Result<std::vector<PaperCandidate>> SqliteRepositoryImpl::FindPaperSimilarTop(
    const Signature& query, MajorMatch match, int limit) {
  Result<PaperQuery> q = PlanPaperQuery(query, match, limit);
  if (!q.ok()) return q.status();
  std::vector<PaperCandidate> out;
  if (q->key.empty()) return out;  // nothing can match, or nothing wanted
  // Walk the (settings, key, ec) index outwards from ec in both directions, so the rows read
  // are the nearest in EC; stop each side once `limit` rows passed the criterion there (the
  // union of both sides' first `limit` holds the overall first `limit`).
  const std::string settings = SignatureSettings::Of(query).Key();
  const std::string column = match == MajorMatch::kNames ? "major_key" : "canonical_key";
  const std::string base =
      "SELECT m.clip_id, c.name, m.ec, m.sigma FROM clip_major m "
      "JOIN clips c ON c.id = m.clip_id WHERE m.settings = ?1 AND m." +
      column + " = ?2 AND ";
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  for (int side = 0; side < 2; ++side) {
    Result<Statement> st =
        lease.db().Prepare(base + (side == 0 ? "m.ec >= ?3 AND m.ec <= ?4 ORDER BY m.ec ASC"
                                             : "m.ec < ?3 AND m.ec >= ?4 ORDER BY m.ec DESC"));
    if (!st.ok()) return st.status();
    st->BindText(1, settings)
        .BindText(2, q->key)
        .BindDouble(3, q->ec)
        .BindDouble(4, side == 0 ? q->ec + q->sigma : q->ec - q->sigma);
    int taken = 0;
    while (taken < limit) {
      Result<bool> row = st->Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      taken += q->Keep(std::string(st->Text(0)), std::string(st->Text(1)), st->Double(2),
                       st->Double(3), out);
    }
  }
  q->Finish(out);
  return out;
}

namespace {
void ReadMajorRow(const Statement& st, MajorRow& row) {
  row.clip_id = std::string(st.Text(0));
  row.major_key = std::string(st.Text(1));
  row.canonical_key = st.IsNull(2) ? std::string() : std::string(st.Text(2));
  row.ec = st.Double(3);
  row.sigma = st.Double(4);
}
}  // namespace

Status SqliteRepositoryImpl::ForEachMajor(const SignatureSettings& settings,
                                          const std::function<Status(const MajorRow&)>& fn) {
  const std::string key = settings.Key();  // bound without a copy: must outlive the steps
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<Statement> st = lease.db().Prepare(
      "SELECT clip_id, major_key, canonical_key, ec, sigma FROM clip_major WHERE settings = ?1");
  if (!st.ok()) return st.status();
  st->BindText(1, key);
  MajorRow row;
  for (;;) {
    Result<bool> has = st->Step();
    if (!has.ok()) return has.status();
    if (!*has) return Status::Ok();
    ReadMajorRow(*st, row);
    MOTIONDB_RETURN_IF_ERROR(fn(row));
  }
}

Result<std::vector<std::optional<MajorRow>>> SqliteRepositoryImpl::GetMajors(
    const SignatureSettings& settings, std::span<const std::string> ids) {
  std::vector<std::optional<MajorRow>> out(ids.size());
  if (ids.empty()) return out;
  const std::string key = settings.Key();
  Lease lease = Acquire();
  Result<Transaction> tx = Transaction::Begin(lease.db(), Transaction::Mode::kDeferred);
  if (!tx.ok()) return tx.status();
  Result<Statement> st = lease.db().Prepare(
      "SELECT clip_id, major_key, canonical_key, ec, sigma FROM clip_major "
      "WHERE clip_id = ?1 AND settings = ?2");
  if (!st.ok()) return st.status();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    st->BindText(1, ids[i]).BindText(2, key);
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (*row) {
      out[i].emplace();
      ReadMajorRow(*st, *out[i]);
    }
    st->Reset();
  }
  return out;
}

// --- Copy support.

Result<std::vector<Signature>> SqliteRepositoryImpl::GetClipSignatures(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Lease lease = Acquire();
  Result<Statement> st = lease.db().Prepare(
      "SELECT s.data FROM clips c JOIN signatures s ON s.clip_id = c.id WHERE c.id = ?1 "
      "ORDER BY (s.settings = c.signature_settings) DESC, s.settings");
  if (!st.ok()) return st.status();
  st->BindText(1, id);
  std::vector<Signature> out;
  for (;;) {
    Result<bool> row = st->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    Result<Signature> sig = DecodeSignature(st->Blob(0));
    if (!sig.ok()) return sig.status();
    out.push_back(std::move(*sig));
  }
  if (out.empty()) return NotFound("no clip with id " + std::string(id));
  return out;
}

}  // namespace

Result<std::unique_ptr<Repository>> SqliteRepository::Open(const SqliteOptions& options) {
  return SqliteRepositoryImpl::Open(options);
}

}  // namespace motiondb
