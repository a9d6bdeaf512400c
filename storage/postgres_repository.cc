#include "storage/postgres_repository.h"

#include <openssl/rand.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <mutex>

#include "storage/candidate_store.h"
#include "storage/clip_validation.h"
#include "storage/content_id.h"
#include "storage/motion_codec.h"
#include "storage/page_token.h"
#include "storage/pg_connection.h"
#include "storage/pg_schema.h"
#include "storage/schema.h"
#include "storage/signature_codec.h"
#include "storage/source_codec.h"

#ifndef MOTIONDB_VERSION
#define MOTIONDB_VERSION "unknown"
#endif

namespace motiondb {

bool IsPostgresUri(std::string_view db) {
  return db.starts_with("postgresql://") || db.starts_with("postgres://");
}

std::string RedactPostgresUri(std::string_view uri) {
  // scheme://user:password@host... -> scheme://user:***@host...; and any password=... option.
  std::string out(uri);
  const std::size_t scheme = out.find("://");
  if (scheme != std::string::npos) {
    const std::size_t start = scheme + 3;
    const std::size_t at = out.find('@', start);
    const std::size_t slash = out.find('/', start);
    const std::size_t colon = out.find(':', start);
    if (at != std::string::npos && (slash == std::string::npos || at < slash) &&
        colon != std::string::npos && colon < at) {
      out.replace(colon + 1, at - colon - 1, "***");
    }
  }
  const std::size_t pw = out.find("password=");
  if (pw != std::string::npos) {
    const std::size_t value = pw + 9;
    const std::size_t end = std::min(out.find('&', value), out.size());
    out.replace(value, end - value, "***");
  }
  return out;
}

namespace {

constexpr std::int64_t kMaxSourceChunk = std::int64_t{64} << 20;
constexpr int kScanBatch = 256;
constexpr int kWriteAttempts = 4;
constexpr const char* kSecretKey = "page_token_secret";
constexpr const char* kSnapshot = "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY";
constexpr const char* kBumpGeneration = "UPDATE library_generation SET value = value + 1";

// The clip columns every metadata read selects, in ReadInfo's order.
constexpr const char* kInfoColumns =
    "c.id, c.name, c.frames, c.frame_time, c.joint_count, c.channel_count, c.skeleton_id, "
    "c.created_unix_ms, c.byte_size, c.parent_ids, c.parameters_json, c.reader_version";

ClipInfo ReadInfo(const PgResult& r, int row) {
  ClipInfo info;
  info.id = r.String(row, 0);
  info.name = r.String(row, 1);
  info.frames = static_cast<int>(r.Int(row, 2));
  info.frame_time = r.Double(row, 3);
  info.joints = static_cast<int>(r.Int(row, 4));
  info.channels = static_cast<int>(r.Int(row, 5));
  info.skeleton_id = r.String(row, 6);
  info.created_unix_ms = r.Int(row, 7);
  info.byte_size = r.Int(row, 8);
  if (!r.IsNull(row, 9)) {
    Provenance p;
    const std::string_view ids = r.Bytes(row, 9);
    std::size_t start = 0;
    while (start < ids.size()) {
      const std::size_t comma = std::min(ids.find(',', start), ids.size());
      p.parent_ids.emplace_back(ids.substr(start, comma - start));
      start = comma + 1;
    }
    p.parameters_json = r.String(row, 10);
    info.provenance = std::move(p);
  }
  info.reader_version = r.IsNull(row, 11) ? 0 : static_cast<int>(r.Int(row, 11));
  return info;
}

std::int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Status InsertSignature(PgConnection& db, const std::string& clip_id, const EncodedSignature& e) {
  Result<PgResult> r = db.Exec(
      "INSERT INTO signatures(clip_id, settings, engine_version, data) VALUES ($1, $2, $3, $4)",
      PgParams().Text(clip_id).Text(e.settings).Text(MOTIONDB_VERSION).Bytea(e.data));
  if (!r.ok()) return r.status();
  r = db.Exec("INSERT INTO signature_features(settings, clip_id, features) VALUES ($1, $2, $3)",
              PgParams().Text(e.settings).Text(clip_id).Bytea(e.features));
  if (!r.ok()) return r.status();
  PgParams p;
  p.Text(clip_id)
      .Text(e.settings)
      .Bytea(e.major_key)
      .Int4(e.major_count)
      .Float8(e.ec)
      .Float8(e.sigma);
  if (e.canonical_key.empty()) {
    p.Null();
  } else {
    p.Bytea(e.canonical_key);
  }
  r = db.Exec(
      "INSERT INTO clip_major(clip_id, settings, major_key, major_count, ec, sigma, "
      "canonical_key) VALUES ($1, $2, $3, $4, $5, $6, $7)",
      p);
  return r.ok() ? Status::Ok() : r.status();
}

class PostgresRepositoryImpl final : public Repository, public CandidateStore {
 public:
  static Result<std::unique_ptr<Repository>> Open(const PostgresOptions& options);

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
  Result<std::vector<Signature>> GetClipSignatures(std::string_view id) override;
  Result<std::int64_t> Generation() override;

  // Candidate-index support (storage/candidate_store.h).
  CandidateStore* candidates() override { return this; }
  Result<std::int64_t> CountSignatures(const SignatureSettings& settings) override;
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

 private:
  // A connection borrowed from the pool for one call; returned on destruction.
  class Lease {
   public:
    Lease(PostgresRepositoryImpl* repo, PgConnection* db) : repo_(repo), db_(db) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() { repo_->Release(db_); }
    PgConnection& db() { return *db_; }

   private:
    PostgresRepositoryImpl* repo_;
    PgConnection* db_;
  };

  PostgresRepositoryImpl(PostgresOptions options, std::vector<std::unique_ptr<PgConnection>> pool,
                         std::string secret)
      : options_(std::move(options)), pool_(std::move(pool)), tokens_(std::move(secret)) {
    for (auto& c : pool_) free_.push_back(c.get());
  }

  // Borrows a connection, reconnecting one the server dropped.
  Result<std::unique_ptr<Lease>> Acquire();
  void Release(PgConnection* db) {
    {
      std::lock_guard lock(pool_mu_);
      free_.push_back(db);
    }
    pool_cv_.notify_one();
  }

  Result<ClipInfo> LoadInfo(PgConnection& db, std::string_view id);
  Status LoadTags(PgConnection& db, std::vector<ClipInfo>& infos);
  Result<std::string> ReadSource(std::string_view id, std::int64_t offset, std::int64_t max_bytes,
                                 bool whole);
  // Runs `query` (a SELECT with one text parameter) through a cursor on one snapshot and calls
  // fn for every row. `first`, when given, runs on the same snapshot before the scan.
  Status Scan(const char* query, const std::string& param,
              const std::function<Status(const PgResult&, int)>& fn,
              const std::function<Status(PgConnection&)>& first = nullptr);

  const PostgresOptions options_;
  std::mutex pool_mu_;
  std::condition_variable pool_cv_;
  std::vector<std::unique_ptr<PgConnection>> pool_;  // fixed after construction
  std::vector<PgConnection*> free_;                  // GUARDED_BY(pool_mu_)
  const PageTokenCodec tokens_;                      // immutable, safe to share
};

// Applies the per-connection settings: the library's schema and read-only mode.
Status SetUpSession(PgConnection& conn, const PostgresOptions& options) {
  if (!options.schema.empty()) {
    Result<PgResult> r = conn.Exec("SELECT set_config('search_path', quote_ident($1), false)",
                                   PgParams().Text(options.schema));
    if (!r.ok()) return r.status();
  }
  if (options.read_only) {
    MOTIONDB_RETURN_IF_ERROR(conn.Run("SET default_transaction_read_only = on"));
  }
  return Status::Ok();
}

Result<std::unique_ptr<PgConnection>> ConnectSession(const PostgresOptions& options) {
  Result<PgConnection> conn = PgConnection::Connect(options.uri);
  if (!conn.ok()) return conn.status();
  auto out = std::make_unique<PgConnection>(std::move(*conn));
  MOTIONDB_RETURN_IF_ERROR(SetUpSession(*out, options));
  return out;
}

Result<std::unique_ptr<PostgresRepositoryImpl::Lease>> PostgresRepositoryImpl::Acquire() {
  PgConnection* db = nullptr;
  {
    std::unique_lock lock(pool_mu_);
    pool_cv_.wait(lock, [this] { return !free_.empty(); });
    db = free_.back();
    free_.pop_back();
  }
  auto lease = std::make_unique<Lease>(this, db);
  if (db->Broken()) {
    MOTIONDB_RETURN_IF_ERROR(db->Reset());
    MOTIONDB_RETURN_IF_ERROR(SetUpSession(*db, options_));
  }
  return lease;
}

Result<std::unique_ptr<Repository>> PostgresRepositoryImpl::Open(const PostgresOptions& options) {
  if (options.uri.empty()) return InvalidArgument("PostgreSQL connection URI is empty");
  if (options.connections < 1 || options.connections > 64) {
    return InvalidArgument("PostgreSQL pool size must be 1..64, got " +
                           std::to_string(options.connections));
  }
  if (options.schema.size() > 63) return InvalidArgument("schema name longer than 63 bytes");

  Result<std::unique_ptr<PgConnection>> first = ConnectSession(options);
  if (!first.ok()) return first.status();
  PgConnection& w = **first;
  if (!options.read_only) {
    if (!options.schema.empty()) {
      Result<PgTransaction> tx = PgTransaction::Begin(w);
      if (!tx.ok()) return tx.status();
      MOTIONDB_RETURN_IF_ERROR(w.Run("SELECT pg_advisory_xact_lock(7405632918347)"));
      // The identifier is quoted by the server (format %I); the name itself is bound.
      Result<PgResult> ddl = w.Exec("SELECT format('CREATE SCHEMA IF NOT EXISTS %I', $1::text)",
                                    PgParams().Text(options.schema));
      if (!ddl.ok()) return ddl.status();
      MOTIONDB_RETURN_IF_ERROR(w.Run(ddl->String(0, 0).c_str()));
      MOTIONDB_RETURN_IF_ERROR(tx->Commit());
    }
    MOTIONDB_RETURN_IF_ERROR(PgMigrate(w));
  } else {
    Result<int> version = PgSchemaVersion(w);
    if (!version.ok()) return version.status();
    if (*version != kPgSchemaVersion) {
      return FailedPrecondition("read-only PostgreSQL library has schema version " +
                                std::to_string(*version) + ", this build needs " +
                                std::to_string(kPgSchemaVersion) +
                                " (open it writable to migrate)");
    }
  }

  // The page-token secret: made once per library and shared by every replica, so a token
  // issued by one replica is accepted by another.
  if (!options.read_only) {
    std::string fresh(32, '\0');
    if (RAND_bytes(reinterpret_cast<unsigned char*>(fresh.data()), 32) != 1) {
      return Internal("no random bytes for the page-token secret");
    }
    Result<PgResult> ins =
        w.Exec("INSERT INTO meta(key, value) VALUES ($1, $2) ON CONFLICT (key) DO NOTHING",
               PgParams().Text(kSecretKey).Bytea(fresh));
    if (!ins.ok()) return ins.status();
  }
  Result<PgResult> sec =
      w.Exec("SELECT value FROM meta WHERE key = $1", PgParams().Text(kSecretKey));
  if (!sec.ok()) return sec.status();
  if (sec->rows() == 0) return FailedPrecondition("read-only library was never initialised");
  std::string secret = sec->String(0, 0);

  std::vector<std::unique_ptr<PgConnection>> pool;
  pool.push_back(std::move(*first));
  for (int i = 1; i < options.connections; ++i) {
    Result<std::unique_ptr<PgConnection>> c = ConnectSession(options);
    if (!c.ok()) return c.status();
    pool.push_back(std::move(*c));
  }
  return std::unique_ptr<Repository>(
      new PostgresRepositoryImpl(options, std::move(pool), std::move(secret)));
}

// A clip validated and encoded for insertion (before any connection is borrowed), with the
// creation time it is stored under.
struct PgPreparedPut : PreparedClip {
  std::int64_t created_ms = 0;
};

Result<PgPreparedPut> PreparePgPut(const NewClip& in) {
  Result<PreparedClip> clip = PrepareClip(in, [](const std::string&) { return true; });
  if (!clip.ok()) return clip.status();
  PgPreparedPut p;
  static_cast<PreparedClip&>(p) = std::move(clip).value();
  p.created_ms = in.created_unix_ms > 0 ? in.created_unix_ms : NowUnixMs();
  return p;
}

// Inserts one prepared clip inside the caller's open transaction. {id, created=false} when
// the clip row already exists (committed, in flight elsewhere: this waits for it, or written
// earlier in this transaction); the caller then undoes the skeleton insert (rollback or
// savepoint) so nothing is changed.
Result<PutResult> InsertPgPut(PgConnection& db, const PgPreparedPut& p) {
  const NewClip& in = *p.in;
  const Skeleton& skeleton = in.clip.skeleton;
  const Motion& motion = in.clip.motion;
  const int joints = static_cast<int>(skeleton.joints.size());
  Result<PgResult> r = db.Exec(
      "INSERT INTO skeletons(id, hierarchy, joint_count, channel_count, rig, canonical) "
      "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (id) DO NOTHING",
      PgParams()
          .Text(p.skeleton_id)
          .Bytea(p.hierarchy)
          .Int4(joints)
          .Int4(skeleton.channel_count)
          .Bytea(in.signature.mapping.rig)
          .Bytea(p.canonical));
  if (!r.ok()) return r.status();
  PgParams clip;
  clip.Text(p.id).Bytea(in.name).Text(p.skeleton_id).Int4(motion.frames).Float8(motion.frame_time);
  clip.Int4(joints).Int4(motion.channels).Int8(static_cast<std::int64_t>(in.source.size()));
  clip.Int8(p.created_ms).Text(p.sig.settings);
  if (in.provenance) {
    clip.Text(p.parent_ids).Bytea(in.provenance->parameters_json);
  } else {
    clip.Null().Null();
  }
  clip.Int4(in.reader_version);
  // Another upload of the same bytes that committed first (or is in flight: this waits for
  // it) wins; then nothing is changed here.
  r = db.Exec(
      "INSERT INTO clips(id, name, skeleton_id, frames, frame_time, joint_count, "
      "channel_count, byte_size, created_unix_ms, signature_settings, parent_ids, "
      "parameters_json, reader_version) "
      "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13) "
      "ON CONFLICT (id) DO NOTHING",
      clip);
  if (!r.ok()) return r.status();
  if (r->Affected() == 0) return PutResult{p.id, false, std::nullopt};
  for (const auto& [k, v] : in.tags) {
    r = db.Exec("INSERT INTO clip_tags(clip_id, key, value) VALUES ($1, $2, $3)",
                PgParams().Text(p.id).Text(k).Bytea(v));
    if (!r.ok()) return r.status();
  }
  const bool raw = p.source.codec == SourceCodec::kRaw;
  r = db.Exec("INSERT INTO clip_sources(clip_id, bytes, codec) VALUES ($1, $2, $3)",
              PgParams()
                  .Text(p.id)
                  .Bytea(raw ? std::string_view(in.source) : p.source.bytes)
                  .Int4(static_cast<std::int32_t>(p.source.codec)));
  if (!r.ok()) return r.status();
  r = db.Exec("INSERT INTO clip_motion(clip_id, data) VALUES ($1, $2)",
              PgParams().Text(p.id).Bytea(p.motion_blob));
  if (!r.ok()) return r.status();
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(db, p.id, p.sig));
  for (const EncodedSignature& e : p.extras) MOTIONDB_RETURN_IF_ERROR(InsertSignature(db, p.id, e));
  return PutResult{p.id, true, std::nullopt};
}

Result<PutResult> PostgresRepositoryImpl::PutClip(const NewClip& in) {
  // Validate and encode everything before borrowing a connection.
  Result<PgPreparedPut> prepared = PreparePgPut(in);
  if (!prepared.ok()) return prepared.status();
  const PgPreparedPut& p = *prepared;

  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  {
    // The common repeat upload: answered without sending the bytes again.
    Result<PgResult> r = db.Exec("SELECT 1 FROM clips WHERE id = $1", PgParams().Text(p.id));
    if (!r.ok()) return r.status();
    if (r->rows() > 0) return PutResult{p.id, false, std::nullopt};
  }
  // One transaction; re-run when it lost a race that PostgreSQL reports as an error: a
  // deadlock, or a skeleton deleted (by a concurrent DeleteClip of its last clip) between our
  // ON CONFLICT DO NOTHING and the clip's foreign-key check.
  Status last;
  for (int attempt = 0; attempt < kWriteAttempts; ++attempt) {
    auto run = [&]() -> Result<PutResult> {
      Result<PgTransaction> tx = PgTransaction::Begin(db);
      if (!tx.ok()) return tx.status();
      Result<PutResult> put = InsertPgPut(db, p);
      if (!put.ok() || !put->created) return put;         // rolls back: nothing changed
      MOTIONDB_RETURN_IF_ERROR(db.Run(kBumpGeneration));  // last: holds the row lock briefly
      MOTIONDB_RETURN_IF_ERROR(tx->Commit());
      return put;
    };
    Result<PutResult> out = run();
    if (out.ok()) return out;
    const std::string& state = db.last_sqlstate();
    if (!PgRetryable(state) && state != "23503") return out.status();
    last = out.status();
  }
  return Unavailable("upload kept conflicting with concurrent writes: " + last.message());
}

std::vector<Result<PutResult>> PostgresRepositoryImpl::PutClips(std::span<const NewClip> clips) {
  std::vector<Result<PgPreparedPut>> prepared;
  prepared.reserve(clips.size());
  for (const NewClip& clip : clips) prepared.push_back(PreparePgPut(clip));
  std::vector<Result<PutResult>> out;
  out.reserve(clips.size());
  for (const auto& p : prepared) {
    out.push_back(p.ok() ? Result<PutResult>(Internal("clip not written")) : p.status());
  }
  auto fail_pending = [&](const Status& s) {
    for (std::size_t i = 0; i < prepared.size(); ++i) {
      if (prepared[i].ok()) out[i] = s;
    }
  };
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) {
    fail_pending(lease.status());
    return out;
  }
  PgConnection& db = (*lease)->db();
  // One transaction for the batch, a SAVEPOINT per clip so a failing clip is undone alone.
  // Re-run whole when it lost a race PostgreSQL reports as an error (deadlock, a skeleton
  // deleted under it), as PutClip does.
  Status last;
  for (int attempt = 0; attempt < kWriteAttempts; ++attempt) {
    bool retry = false;
    auto run = [&]() -> Status {
      Result<PgTransaction> tx = PgTransaction::Begin(db);
      if (!tx.ok()) return tx.status();
      bool any_created = false;
      for (std::size_t i = 0; i < prepared.size(); ++i) {
        if (!prepared[i].ok()) continue;
        MOTIONDB_RETURN_IF_ERROR(db.Run("SAVEPOINT put_clip"));
        out[i] = InsertPgPut(db, *prepared[i]);
        if (!out[i].ok()) {
          const std::string state = db.last_sqlstate();
          if (db.Broken()) return out[i].status();
          if (PgRetryable(state) || state == "23503") {
            retry = true;
            return out[i].status();
          }
          MOTIONDB_RETURN_IF_ERROR(db.Run("ROLLBACK TO SAVEPOINT put_clip"));
        } else if (!out[i]->created) {
          // Undo the skeleton insert of a clip that was already there.
          MOTIONDB_RETURN_IF_ERROR(db.Run("ROLLBACK TO SAVEPOINT put_clip"));
        } else {
          any_created = true;
        }
        MOTIONDB_RETURN_IF_ERROR(db.Run("RELEASE SAVEPOINT put_clip"));
      }
      if (!any_created) return Status::Ok();              // rolls back: nothing changed
      MOTIONDB_RETURN_IF_ERROR(db.Run(kBumpGeneration));  // once per batch, last
      return tx->Commit();
    };
    Status s = run();
    if (s.ok()) return out;
    if (!retry && !PgRetryable(db.last_sqlstate())) {
      fail_pending(s);
      return out;
    }
    last = s;
  }
  fail_pending(
      Unavailable("batch upload kept conflicting with concurrent writes: " + last.message()));
  return out;
}

Result<ClipInfo> PostgresRepositoryImpl::LoadInfo(PgConnection& db, std::string_view id) {
  Result<PgResult> r = db.Exec(
      std::string("SELECT ") + kInfoColumns + " FROM clips c WHERE c.id = $1", PgParams().Text(id));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("no clip with id " + std::string(id));
  std::vector<ClipInfo> one{ReadInfo(*r, 0)};
  MOTIONDB_RETURN_IF_ERROR(LoadTags(db, one));
  return std::move(one.front());
}

Status PostgresRepositoryImpl::LoadTags(PgConnection& db, std::vector<ClipInfo>& infos) {
  if (infos.empty()) return Status::Ok();
  std::vector<std::string> ids;
  for (const ClipInfo& info : infos) ids.push_back(info.id);
  Result<PgResult> r =
      db.Exec("SELECT clip_id, key, value FROM clip_tags WHERE clip_id = ANY($1::text[])",
              PgParams().TextArray(ids));
  if (!r.ok()) return r.status();
  std::map<std::string, ClipInfo*, std::less<>> by_id;
  for (ClipInfo& info : infos) by_id[info.id] = &info;
  for (int i = 0; i < r->rows(); ++i) {
    auto it = by_id.find(r->Bytes(i, 0));
    if (it != by_id.end()) it->second->tags.emplace(r->String(i, 1), r->String(i, 2));
  }
  return Status::Ok();
}

Result<StoredClip> PostgresRepositoryImpl::GetClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Result<PgTransaction> tx = PgTransaction::Begin(db, kSnapshot);
  if (!tx.ok()) return tx.status();
  Result<ClipInfo> info = LoadInfo(db, id);
  if (!info.ok()) return info.status();
  Result<PgResult> r = db.Exec(
      "SELECT s.data, s.settings FROM clips c JOIN signatures s "
      "ON s.clip_id = c.id AND s.settings = c.signature_settings WHERE c.id = $1",
      PgParams().Text(id));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("clip " + std::string(id) + " has no main signature");
  Result<Signature> sig = DecodeSignature(r->Bytes(0, 0));
  if (!sig.ok()) return sig.status();
  return StoredClip{std::move(*info), std::move(*sig)};
}

Result<Clip> PostgresRepositoryImpl::GetClipData(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  Result<PgResult> r = (*lease)->db().Exec(
      "SELECT m.data, s.hierarchy FROM clips c JOIN clip_motion m ON m.clip_id = c.id "
      "JOIN skeletons s ON s.id = c.skeleton_id WHERE c.id = $1",
      PgParams().Text(id));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("no clip with id " + std::string(id));
  Result<Motion> motion = DecodeMotion(r->Bytes(0, 0));
  if (!motion.ok()) return motion.status();
  Result<Skeleton> skeleton = DecodeHierarchy(r->Bytes(0, 1));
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

Result<std::string> PostgresRepositoryImpl::ReadSource(std::string_view id, std::int64_t offset,
                                                       std::int64_t max_bytes, bool whole) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  if (offset < 0 || max_bytes < 0) return InvalidArgument("offset and length must be >= 0");
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  // bytea holds at most 1 GB, so an offset past INT_MAX is past the end. substring() on a raw
  // (STORAGE EXTERNAL) value reads only the TOAST chunks it needs; a zstd row (at most
  // kMaxCompressedSourceBytes decoded) is fetched whole, decoded, then cut here.
  const std::int64_t from = whole ? 1 : std::min<std::int64_t>(offset, INT_MAX - 1) + 1;
  const std::int64_t count = whole ? INT_MAX : std::min<std::int64_t>(max_bytes, INT_MAX);
  Result<PgResult> r = db.Exec(
      "SELECT s.codec, c.byte_size, "
      "CASE WHEN s.codec = 0 OR $3 = 0 THEN substring(s.bytes FROM $2 FOR $3) ELSE s.bytes END "
      "FROM clip_sources s JOIN clips c ON c.id = s.clip_id WHERE s.clip_id = $1",
      PgParams()
          .Text(id)
          .Int4(static_cast<std::int32_t>(from))
          .Int4(static_cast<std::int32_t>(count)));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("no clip with id " + std::string(id));
  const std::int64_t codec = r->Int(0, 0);
  MOTIONDB_RETURN_IF_ERROR(CheckSourceCodec(codec, id));
  // Raw, or an empty range (the blend cache's "still stored?" probe): nothing to decode.
  if (codec == static_cast<std::int64_t>(SourceCodec::kRaw) || count == 0) return r->String(0, 2);
  Result<std::string> source = DecodeSource(r->Bytes(0, 2), r->Int(0, 1), id);
  if (!source.ok() || whole) return source;
  const std::int64_t size = static_cast<std::int64_t>(source->size());
  const std::int64_t begin = std::min(offset, size);
  const std::int64_t n = std::min(max_bytes, size - begin);
  return source->substr(static_cast<std::size_t>(begin), static_cast<std::size_t>(n));
}

Result<std::string> PostgresRepositoryImpl::GetClipSource(std::string_view id) {
  return ReadSource(id, 0, 0, /*whole=*/true);
}

Result<std::string> PostgresRepositoryImpl::ReadClipSource(std::string_view id, std::int64_t offset,
                                                           std::int64_t max_bytes) {
  return ReadSource(id, offset, std::min(max_bytes, kMaxSourceChunk), /*whole=*/false);
}

Result<ClipPage> PostgresRepositoryImpl::ListClips(const ListClipsRequest& request) {
  Result<ListClipsQuery> q =
      PlanListClips(request, tokens_, kInfoColumns, [](int n) { return "$" + std::to_string(n); });
  if (!q.ok()) return q.status();
  const int page_size = q->page_size;
  PgParams params;
  for (const ListClipsQuery::Param& p : q->params) {
    if (p.bytes) {
      params.Bytea(p.value);
    } else {
      params.Text(p.value);
    }
  }
  params.Int8(page_size + 1);  // one extra row tells whether another page exists

  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Result<PgTransaction> tx = PgTransaction::Begin(db, kSnapshot);
  if (!tx.ok()) return tx.status();
  Result<PgResult> r = db.Exec(q->sql, params);
  if (!r.ok()) return r.status();
  ClipPage page;
  const bool more = r->rows() > page_size;
  for (int i = 0; i < std::min(r->rows(), page_size); ++i) page.clips.push_back(ReadInfo(*r, i));
  MOTIONDB_RETURN_IF_ERROR(LoadTags(db, page.clips));
  if (more) {
    page.next_page_token =
        tokens_.Issue({page.clips.back().name, page.clips.back().id}, request.filter);
  }
  return page;
}

Status PostgresRepositoryImpl::DeleteClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Status last;
  for (int attempt = 0; attempt < kWriteAttempts; ++attempt) {
    auto run = [&]() -> Status {
      Result<PgTransaction> tx = PgTransaction::Begin(db);
      if (!tx.ok()) return tx.status();
      Result<PgResult> r =
          db.Exec("SELECT skeleton_id FROM clips WHERE id = $1 FOR UPDATE", PgParams().Text(id));
      if (!r.ok()) return r.status();
      if (r->rows() == 0) return NotFound("no clip with id " + std::string(id));
      const std::string skeleton_id = r->String(0, 0);
      // Tags, source, motion and signatures go with it (ON DELETE CASCADE).
      r = db.Exec("DELETE FROM clips WHERE id = $1", PgParams().Text(id));
      if (!r.ok()) return r.status();
      // Lock the skeleton first: an upload that uses it and is not yet committed holds a key
      // share lock (its foreign-key check), so this waits and the next statement sees it.
      r = db.Exec("SELECT 1 FROM skeletons WHERE id = $1 FOR UPDATE", PgParams().Text(skeleton_id));
      if (!r.ok()) return r.status();
      r = db.Exec(
          "DELETE FROM skeletons WHERE id = $1 AND NOT EXISTS "
          "(SELECT 1 FROM clips WHERE skeleton_id = $1)",
          PgParams().Text(skeleton_id));
      if (!r.ok()) return r.status();
      MOTIONDB_RETURN_IF_ERROR(db.Run(kBumpGeneration));
      return tx->Commit();
    };
    Status s = run();
    if (s.ok() || !PgRetryable(db.last_sqlstate())) return s;
    last = s;
  }
  return Unavailable("delete kept conflicting with concurrent writes: " + last.message());
}

Status PostgresRepositoryImpl::PutSignature(std::string_view id, const Signature& signature) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  const std::string clip_id(id);
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Result<PgTransaction> tx = PgTransaction::Begin(db);
  if (!tx.ok()) return tx.status();
  // FOR UPDATE serialises writers of the same clip's signatures.
  Result<PgResult> r = db.Exec("SELECT joint_count, frames FROM clips WHERE id = $1 FOR UPDATE",
                               PgParams().Text(clip_id));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("no clip with id " + clip_id);
  MOTIONDB_RETURN_IF_ERROR(ValidateSignatureFor(signature, static_cast<int>(r->Int(0, 0)),
                                                static_cast<int>(r->Int(0, 1))));
  const EncodedSignature sig = EncodeForStorage(signature);
  r = db.Exec("DELETE FROM signatures WHERE clip_id = $1 AND settings = $2",
              PgParams().Text(clip_id).Text(sig.settings));
  if (!r.ok()) return r.status();
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(db, clip_id, sig));
  MOTIONDB_RETURN_IF_ERROR(db.Run(kBumpGeneration));
  return tx->Commit();
}

Result<Signature> PostgresRepositoryImpl::GetSignature(std::string_view id,
                                                       const SignatureSettings& settings) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  const std::string key = settings.Key();
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  // One statement, one snapshot: the clip's existence and the signature together.
  Result<PgResult> r = (*lease)->db().Exec(
      "SELECT s.data FROM clips c LEFT JOIN signatures s "
      "ON s.clip_id = c.id AND s.settings = $2 WHERE c.id = $1",
      PgParams().Text(id).Text(key));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("no clip with id " + std::string(id));
  if (r->IsNull(0, 0)) {
    return NotFound("clip " + std::string(id) + " has no signature for settings " + key);
  }
  return DecodeSignature(r->Bytes(0, 0));
}

Result<std::vector<Signature>> PostgresRepositoryImpl::GetClipSignatures(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  Result<PgResult> r = (*lease)->db().Exec(
      "SELECT s.data FROM clips c JOIN signatures s ON s.clip_id = c.id WHERE c.id = $1 "
      "ORDER BY (s.settings = c.signature_settings) DESC, s.settings",
      PgParams().Text(id));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("no clip with id " + std::string(id));
  std::vector<Signature> out;
  for (int i = 0; i < r->rows(); ++i) {
    Result<Signature> s = DecodeSignature(r->Bytes(i, 0));
    if (!s.ok()) return s.status();
    out.push_back(std::move(*s));
  }
  return out;
}

Result<std::vector<PaperCandidate>> PostgresRepositoryImpl::FindPaperSimilar(const Signature& query,
                                                                             MajorMatch match) {
  Result<PaperQuery> q = PlanPaperQuery(query, match);
  if (!q.ok()) return q.status();
  std::vector<PaperCandidate> out;
  if (q->key.empty()) return out;  // nothing can match

  // The index (settings, key, ec) narrows to |ec diff| <= sigma_query; the exact criterion
  // (<= min of both spreads) is applied to that small range below.
  const char* sql = match == MajorMatch::kNames ? kPgPaperByNameSql : kPgPaperByCanonicalSql;
  const std::string settings = SignatureSettings::Of(query).Key();
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  Result<PgResult> r = (*lease)->db().Exec(
      sql,
      PgParams().Text(settings).Bytea(q->key).Float8(q->ec - q->sigma).Float8(q->ec + q->sigma));
  if (!r.ok()) return r.status();
  for (int i = 0; i < r->rows(); ++i) {
    q->Keep(r->String(i, 0), r->String(i, 1), r->Double(i, 2), r->Double(i, 3), out);
  }
  q->Finish(out);
  return out;
}

Status PostgresRepositoryImpl::Scan(const char* query, const std::string& param,
                                    const std::function<Status(const PgResult&, int)>& fn,
                                    const std::function<Status(PgConnection&)>& first) {
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Result<PgTransaction> tx = PgTransaction::Begin(db, kSnapshot);
  if (!tx.ok()) return tx.status();
  if (first) MOTIONDB_RETURN_IF_ERROR(first(db));
  Result<PgResult> declared = db.Exec(
      std::string("DECLARE motiondb_scan NO SCROLL CURSOR FOR ") + query, PgParams().Text(param));
  if (!declared.ok()) return declared.status();
  const std::string fetch = "FETCH " + std::to_string(kScanBatch) + " FROM motiondb_scan";
  for (;;) {
    Result<PgResult> batch = db.Exec(fetch);
    if (!batch.ok()) return batch.status();
    if (batch->rows() == 0) return Status::Ok();
    for (int i = 0; i < batch->rows(); ++i) MOTIONDB_RETURN_IF_ERROR(fn(*batch, i));
  }
}

Status PostgresRepositoryImpl::ForEachFeatures(const SignatureSettings& settings,
                                               const std::function<Status(const FeatureRow&)>& fn) {
  FeatureRow row;
  return Scan(
      "SELECT clip_id, features FROM signature_features WHERE settings = $1 ORDER BY clip_id",
      settings.Key(), [&](const PgResult& r, int i) -> Status {
        Result<std::vector<double>> features = DecodeFeatures(r.Bytes(i, 1));
        if (!features.ok()) return features.status();
        row.clip_id = r.String(i, 0);
        row.features = *features;
        return fn(row);
      });
}

Status PostgresRepositoryImpl::ForEachSignature(
    const SignatureSettings& settings,
    const std::function<Status(std::string_view, const Signature&)>& fn) {
  return Scan(
      "SELECT s.clip_id, s.data FROM signature_features f JOIN signatures s "
      "ON s.clip_id = f.clip_id AND s.settings = f.settings WHERE f.settings = $1 "
      "ORDER BY f.clip_id",
      settings.Key(), [&](const PgResult& r, int i) -> Status {
        Result<Signature> sig = DecodeSignature(r.Bytes(i, 1));
        if (!sig.ok()) return sig.status();
        return fn(r.Bytes(i, 0), *sig);
      });
}

Result<StoredSkeleton> PostgresRepositoryImpl::GetSkeleton(std::string_view skeleton_id) {
  if (!IsWellFormedId(skeleton_id)) {
    return InvalidArgument("skeleton id must be 64 lowercase hex digits");
  }
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  Result<PgResult> r =
      (*lease)->db().Exec("SELECT hierarchy, rig, canonical FROM skeletons WHERE id = $1",
                          PgParams().Text(skeleton_id));
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return NotFound("no skeleton with id " + std::string(skeleton_id));
  Result<Skeleton> skeleton = DecodeHierarchy(r->Bytes(0, 0));
  if (!skeleton.ok()) return skeleton.status();
  Result<std::vector<std::string>> canonical = DecodeNameList(r->Bytes(0, 2));
  if (!canonical.ok()) return canonical.status();
  StoredSkeleton out;
  out.id = std::string(skeleton_id);
  out.skeleton = std::move(*skeleton);
  out.mapping.rig = r->String(0, 1);
  out.mapping.canonical = std::move(*canonical);
  return out;
}

Result<RepositoryStats> PostgresRepositoryImpl::GetStats() {
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  // One statement, one snapshot. database_bytes: every table of the library's schema with its
  // indexes and TOAST data.
  Result<PgResult> r = (*lease)->db().Exec(
      "SELECT (SELECT count(*) FROM clips), "
      "(SELECT coalesce(sum(frames), 0)::bigint FROM clips), "
      "(SELECT count(*) FROM skeletons), "
      "(SELECT coalesce(sum(pg_total_relation_size(c.oid)), 0)::bigint FROM pg_class c "
      " JOIN pg_namespace n ON n.oid = c.relnamespace "
      " WHERE n.nspname = current_schema() AND c.relkind = 'r')");
  if (!r.ok()) return r.status();
  RepositoryStats stats;
  stats.clips = r->Int(0, 0);
  stats.total_frames = r->Int(0, 1);
  stats.skeletons = r->Int(0, 2);
  stats.database_bytes = r->Int(0, 3);
  return stats;
}

Result<std::int64_t> PostgresRepositoryImpl::Generation() {
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  Result<PgResult> r = (*lease)->db().Exec("SELECT value FROM library_generation");
  if (!r.ok()) return r.status();
  if (r->rows() == 0) return Internal("library_generation has no row");
  return r->Int(0, 0);
}

// --- Candidate-index support. feature_changes gets its seq values in commit order (pg_schema.cc),
// so a snapshot's max(seq) covers every change that snapshot shows and none it does not.

constexpr const char* kLastChangeSeq = "SELECT coalesce(max(seq), 0) FROM feature_changes";

Result<std::int64_t> PostgresRepositoryImpl::CountSignatures(const SignatureSettings& settings) {
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  Result<PgResult> r =
      (*lease)->db().Exec("SELECT count(*) FROM signature_features WHERE settings = $1",
                          PgParams().Text(settings.Key()));
  if (!r.ok()) return r.status();
  return r->Int(0, 0);
}

Result<std::int64_t> PostgresRepositoryImpl::ForEachFeaturesWithSeq(
    const SignatureSettings& settings, const std::function<Status(const FeatureRow&)>& fn) {
  std::int64_t seq = 0;
  FeatureRow row;
  Status s = Scan(
      "SELECT clip_id, features FROM signature_features WHERE settings = $1 ORDER BY clip_id",
      settings.Key(),
      [&](const PgResult& r, int i) -> Status {
        Result<std::vector<double>> features = DecodeFeatures(r.Bytes(i, 1));
        if (!features.ok()) return features.status();
        row.clip_id = r.String(i, 0);
        row.features = *features;
        return fn(row);
      },
      [&](PgConnection& db) -> Status {
        Result<PgResult> r = db.Exec(kLastChangeSeq);
        if (!r.ok()) return r.status();
        seq = r->Int(0, 0);
        return Status::Ok();
      });
  if (!s.ok()) return s;
  return seq;
}

Result<CandidateStore::FeatureChanges> PostgresRepositoryImpl::FeatureChangesSince(
    const SignatureSettings& settings, std::int64_t after_seq) {
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Result<PgTransaction> tx = PgTransaction::Begin(db, kSnapshot);
  if (!tx.ok()) return tx.status();
  Result<PgResult> last = db.Exec(kLastChangeSeq);
  if (!last.ok()) return last.status();
  FeatureChanges out;
  out.last_seq = std::max(last->Int(0, 0), after_seq);
  Result<PgResult> r = db.Exec(
      "SELECT DISTINCT clip_id FROM feature_changes WHERE settings = $1 AND seq > $2 "
      "AND seq <= $3 ORDER BY clip_id",
      PgParams().Text(settings.Key()).Int8(after_seq).Int8(out.last_seq));
  if (!r.ok()) return r.status();
  out.clip_ids.reserve(r->rows());
  for (int i = 0; i < r->rows(); ++i) out.clip_ids.push_back(r->String(i, 0));
  return out;
}

Result<std::vector<std::optional<std::vector<double>>>> PostgresRepositoryImpl::GetFeatures(
    const SignatureSettings& settings, std::span<const std::string> ids) {
  std::vector<std::optional<std::vector<double>>> out(ids.size());
  // Only well-formed ids can be stored (and only ASCII may be bound as text).
  std::vector<std::string> wanted;
  for (const std::string& id : ids) {
    if (IsWellFormedId(id)) wanted.push_back(id);
  }
  if (wanted.empty()) return out;
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  // One statement: one snapshot.
  Result<PgResult> r = (*lease)->db().Exec(
      "SELECT clip_id, features FROM signature_features "
      "WHERE settings = $1 AND clip_id = ANY($2::text[])",
      PgParams().Text(settings.Key()).TextArray(wanted));
  if (!r.ok()) return r.status();
  std::map<std::string, std::vector<double>, std::less<>> found;
  for (int i = 0; i < r->rows(); ++i) {
    Result<std::vector<double>> f = DecodeFeatures(r->Bytes(i, 1));
    if (!f.ok()) return f.status();
    found.emplace(r->String(i, 0), std::move(*f));
  }
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto it = found.find(ids[i]);
    if (it != found.end()) out[i] = it->second;
  }
  return out;
}

Result<std::vector<std::optional<StoredClip>>> PostgresRepositoryImpl::GetClipsWithSignature(
    std::span<const std::string> ids, const SignatureSettings& settings) {
  std::vector<std::optional<StoredClip>> out(ids.size());
  std::vector<std::string> wanted;
  for (const std::string& id : ids) {
    if (IsWellFormedId(id)) wanted.push_back(id);
  }
  if (wanted.empty()) return out;
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Result<PgTransaction> tx = PgTransaction::Begin(db, kSnapshot);
  if (!tx.ok()) return tx.status();
  Result<PgResult> r = db.Exec(std::string("SELECT ") + kInfoColumns +
                                   ", s.data FROM clips c JOIN signatures s "
                                   "ON s.clip_id = c.id AND s.settings = $2 "
                                   "WHERE c.id = ANY($1::text[])",
                               PgParams().TextArray(wanted).Text(settings.Key()));
  if (!r.ok()) return r.status();
  std::vector<ClipInfo> infos;
  std::vector<Signature> signatures;
  for (int i = 0; i < r->rows(); ++i) {
    Result<Signature> sig = DecodeSignature(r->Bytes(i, 12));
    if (!sig.ok()) return sig.status();
    infos.push_back(ReadInfo(*r, i));
    signatures.push_back(std::move(*sig));
  }
  MOTIONDB_RETURN_IF_ERROR(LoadTags(db, infos));
  std::map<std::string, std::size_t, std::less<>> row_of;
  for (std::size_t k = 0; k < infos.size(); ++k) row_of.emplace(infos[k].id, k);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto it = row_of.find(ids[i]);
    if (it != row_of.end()) out[i] = StoredClip{infos[it->second], signatures[it->second]};
  }
  return out;
}

Result<std::vector<PaperCandidate>> PostgresRepositoryImpl::FindPaperSimilarTop(
    const Signature& query, MajorMatch match, int limit) {
  Result<PaperQuery> q = PlanPaperQuery(query, match, limit);
  if (!q.ok()) return q.status();
  std::vector<PaperCandidate> out;
  if (q->key.empty()) return out;  // nothing can match, or nothing wanted
  // Walk the (settings, key, ec) index outwards from ec in both directions with the exact
  // criterion as a filter, so each side stops after `limit` matches (the union of both sides'
  // first `limit` holds the overall first `limit`).
  const std::string column = match == MajorMatch::kNames ? "major_key" : "canonical_key";
  const std::string base =
      "SELECT m.clip_id, c.name, m.ec, m.sigma FROM clip_major m "
      "JOIN clips c ON c.id = m.clip_id WHERE m.settings = $1 AND m." +
      column + " = $2 AND abs(m.ec - $3) <= least($5, m.sigma) AND ";
  const std::string settings = SignatureSettings::Of(query).Key();
  Result<std::unique_ptr<Lease>> lease = Acquire();
  if (!lease.ok()) return lease.status();
  PgConnection& db = (*lease)->db();
  Result<PgTransaction> tx = PgTransaction::Begin(db, kSnapshot);
  if (!tx.ok()) return tx.status();
  for (int side = 0; side < 2; ++side) {
    Result<PgResult> r =
        db.Exec(base + (side == 0 ? "m.ec >= $3 AND m.ec <= $4 ORDER BY m.ec ASC LIMIT $6"
                                  : "m.ec < $3 AND m.ec >= $4 ORDER BY m.ec DESC LIMIT $6"),
                PgParams()
                    .Text(settings)
                    .Bytea(q->key)
                    .Float8(q->ec)
                    .Float8(side == 0 ? q->ec + q->sigma : q->ec - q->sigma)
                    .Float8(q->sigma)
                    .Int8(limit));
    if (!r.ok()) return r.status();
    for (int i = 0; i < r->rows(); ++i) {
      // PaperQuery::Keep, as in FindPaperSimilar, so both agree to the bit.
      q->Keep(r->String(i, 0), r->String(i, 1), r->Double(i, 2), r->Double(i, 3), out);
    }
  }
  q->Finish(out);
  return out;
}

}  // namespace

Result<std::unique_ptr<Repository>> PostgresRepository::Open(const PostgresOptions& options) {
  return PostgresRepositoryImpl::Open(options);
}

}  // namespace motiondb
