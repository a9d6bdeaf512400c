#include "storage/postgres/postgres_repository.h"

#include <openssl/rand.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <mutex>

#include "storage/candidate_store.h"
#include "storage/clip_encoding.h"
#include "storage/clip_validation.h"
#include "storage/connection_pool.h"
#include "storage/content_id.h"
#include "storage/postgres/pg_connection.h"
#include "storage/postgres/pg_schema.h"
#include "storage/row_codec.h"
#include "storage/signature_codec.h"
#include "storage/source_codec.h"
#include "storage/sql_repository.h"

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

constexpr int kScanBatch = 256;
constexpr int kWriteAttempts = 4;

Status CancelledWrite() {
  return Cancelled("cancelled before the write committed; nothing was stored");
}
constexpr const char* kSnapshot = "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY";
constexpr const char* kBumpGeneration = "UPDATE library_generation SET value = value + 1";

Status InsertSignature(PgConnection& db, const std::string& clip_id, const EncodedSignature& e) {
  MOTIONDB_RETURN_IF_ERROR(
      db.Exec("INSERT INTO signatures(clip_id, settings, engine_version, data) "
              "VALUES ($1, $2, $3, $4)",
              PgParams().Text(clip_id).Text(e.settings).Text(MOTIONDB_VERSION).Bytea(e.data))
          .status());
  MOTIONDB_RETURN_IF_ERROR(
      db.Exec("INSERT INTO signature_features(settings, clip_id, features) VALUES ($1, $2, $3)",
              PgParams().Text(e.settings).Text(clip_id).Bytea(e.features))
          .status());
  PgParams p;
  p.Text(clip_id).Text(e.settings).Bytea(e.major_key).Int4(e.major_count);
  p.Float8(e.ec).Float8(e.sigma);
  if (e.canonical_key.empty()) {
    p.Null();
  } else {
    p.Bytea(e.canonical_key);
  }
  return db
      .Exec(
          "INSERT INTO clip_major(clip_id, settings, major_key, major_count, ec, sigma, "
          "canonical_key) VALUES ($1, $2, $3, $4, $5, $6, $7)",
          p)
      .status();
}

class PostgresRepositoryImpl final : public SqlRepository {
 public:
  static Result<std::unique_ptr<Repository>> Open(const PostgresOptions& options);

  Result<PutResult> PutClip(const NewClip& clip, const CancelCheck& cancelled = {}) override;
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
  Result<std::vector<Signature>> GetClipSignatures(std::string_view id) override;
  Result<std::int64_t> Generation() override;

  // Candidate-index support (storage/candidate_store.h).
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
  Status ForEachMajor(const SignatureSettings& settings,
                      const std::function<Status(const MajorRow&)>& fn) override;
  Result<std::vector<std::optional<MajorRow>>> GetMajors(const SignatureSettings& settings,
                                                         std::span<const std::string> ids) override;
  bool KeepsReplicaPositions() const override { return !options_.read_only; }
  Status RecordReplicaPosition(std::string_view replica, std::optional<std::int64_t> seq) override;
  Result<Pruned> PruneFeatureChanges(std::chrono::seconds stale_after) override;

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
  std::string Placeholder(int n) const override { return "$" + std::to_string(n); }
  Status ReadPaperCandidates(const PaperQuery& q, const std::string& settings, MajorMatch match,
                             std::vector<PaperCandidate>& out) override;

 private:
  using Lease = ConnectionPool<PgConnection>::Lease;

  PostgresRepositoryImpl(PostgresOptions options, std::vector<std::unique_ptr<PgConnection>> conns,
                         std::string secret)
      : SqlRepository(std::move(secret)),
        options_(std::move(options)),
        conns_(std::move(conns)),
        pool_(Pointers(conns_), [this](PgConnection& c) { ShedLargeBuffers(c); }) {}

  static std::vector<PgConnection*> Pointers(
      const std::vector<std::unique_ptr<PgConnection>>& conns) {
    std::vector<PgConnection*> out;
    for (const auto& c : conns) out.push_back(c.get());
    return out;
  }
  // Borrows a connection, reconnecting one the server dropped.
  Result<Lease> Acquire();
  // A returned connection that carried a large value is replaced by a fresh session, which
  // frees libpq's grown buffers (PgConnection::holds_large_buffers). Should the server not
  // answer, the old one is kept (it is asked again at its next return).
  void ShedLargeBuffers(PgConnection& conn) const;

  Result<ClipInfo> LoadInfo(PgConnection& db, std::string_view id);
  Status LoadTags(PgConnection& db, std::vector<ClipInfo>& infos);
  // Runs `query` (a SELECT with one text parameter) through a cursor on one snapshot and calls
  // fn for every row. `first`, when given, runs on the same snapshot before the scan.
  Status Scan(const char* query, const std::string& param,
              const std::function<Status(const PgRow&)>& fn,
              const std::function<Status(PgConnection&)>& first = nullptr);

  const PostgresOptions options_;
  std::vector<std::unique_ptr<PgConnection>> conns_;  // fixed after construction
  ConnectionPool<PgConnection> pool_;                 // lends conns_
};

// Applies the per-connection settings: the library's schema and read-only mode.
Status SetUpSession(PgConnection& conn, const PostgresOptions& options) {
  if (!options.schema.empty()) {
    MOTIONDB_RETURN_IF_ERROR(conn.Exec("SELECT set_config('search_path', quote_ident($1), false)",
                                       PgParams().Text(options.schema))
                                 .status());
  }
  if (options.read_only) {
    MOTIONDB_RETURN_IF_ERROR(conn.Run("SET default_transaction_read_only = on"));
  }
  return Status::Ok();
}

Result<std::unique_ptr<PgConnection>> ConnectSession(const PostgresOptions& options) {
  MOTIONDB_ASSIGN_OR_RETURN(PgConnection conn, PgConnection::Connect(options.uri));
  auto out = std::make_unique<PgConnection>(std::move(conn));
  MOTIONDB_RETURN_IF_ERROR(SetUpSession(*out, options));
  return out;
}

void PostgresRepositoryImpl::ShedLargeBuffers(PgConnection& conn) const {
  if (!conn.holds_large_buffers()) return;
  Result<std::unique_ptr<PgConnection>> fresh = ConnectSession(options_);
  if (fresh.ok()) conn = std::move(**fresh);
}

Result<PostgresRepositoryImpl::Lease> PostgresRepositoryImpl::Acquire() {
  Lease lease = pool_.Acquire();
  PgConnection& db = lease.db();
  if (db.Broken()) {
    MOTIONDB_RETURN_IF_ERROR(db.Reset());
    MOTIONDB_RETURN_IF_ERROR(SetUpSession(db, options_));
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

  MOTIONDB_ASSIGN_OR_RETURN(std::unique_ptr<PgConnection> first, ConnectSession(options));
  PgConnection& w = *first;
  if (!options.read_only) {
    if (!options.schema.empty()) {
      MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(w));
      MOTIONDB_RETURN_IF_ERROR(w.Run("SELECT pg_advisory_xact_lock(7405632918347)"));
      // The identifier is quoted by the server (format %I); the name itself is bound.
      MOTIONDB_ASSIGN_OR_RETURN(const PgResult ddl,
                                w.Exec("SELECT format('CREATE SCHEMA IF NOT EXISTS %I', $1::text)",
                                       PgParams().Text(options.schema)));
      MOTIONDB_RETURN_IF_ERROR(w.Run(ddl.String(0, 0).c_str()));
      MOTIONDB_RETURN_IF_ERROR(tx.Commit());
    }
    MOTIONDB_RETURN_IF_ERROR(PgMigrate(w));
  } else {
    MOTIONDB_ASSIGN_OR_RETURN(const int version, PgSchemaVersion(w));
    if (version != kPgSchemaVersion) {
      return FailedPrecondition("read-only PostgreSQL library has schema version " +
                                std::to_string(version) + ", this build needs " +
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
    MOTIONDB_RETURN_IF_ERROR(
        w.Exec("INSERT INTO meta(key, value) VALUES ($1, $2) ON CONFLICT (key) DO NOTHING",
               PgParams().Text(kPageTokenSecretKey).Bytea(fresh))
            .status());
  }
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult sec, w.Exec("SELECT value FROM meta WHERE key = $1",
                                                       PgParams().Text(kPageTokenSecretKey)));
  if (sec.rows() == 0) return FailedPrecondition("read-only library was never initialised");
  std::string secret = sec.String(0, 0);

  std::vector<std::unique_ptr<PgConnection>> pool;
  pool.push_back(std::move(first));
  for (int i = 1; i < options.connections; ++i) {
    MOTIONDB_ASSIGN_OR_RETURN(std::unique_ptr<PgConnection> c, ConnectSession(options));
    pool.push_back(std::move(c));
  }
  return std::unique_ptr<Repository>(
      new PostgresRepositoryImpl(options, std::move(pool), std::move(secret)));
}

// A clip validated and encoded for insertion (before any connection is borrowed), with the
// creation time it is stored under.
struct PgPreparedPut : PreparedClip {
  std::int64_t created_ms = 0;
};

Result<PgPreparedPut> PreparePgPut(const NewClip& in, SourceEncoder& sources) {
  PgPreparedPut p;
  MOTIONDB_ASSIGN_OR_RETURN(static_cast<PreparedClip&>(p),
                            PrepareClip(in, sources, [](const std::string&) { return true; }));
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
  MOTIONDB_RETURN_IF_ERROR(
      db.Exec("INSERT INTO skeletons(id, hierarchy, joint_count, channel_count, rig, canonical) "
              "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (id) DO NOTHING",
              PgParams()
                  .Text(p.skeleton_id)
                  .Bytea(p.hierarchy)
                  .Int4(joints)
                  .Int4(skeleton.channel_count)
                  .Bytea(in.signature.mapping.rig)
                  .Bytea(p.canonical))
          .status());
  PgParams clip;
  clip.Text(p.id).Bytea(in.name).Text(p.skeleton_id).Int4(motion.frames).Float8(motion.frame_time);
  clip.Int4(joints).Int4(motion.channels).Int8(static_cast<std::int64_t>(in.SourceBytes().size()));
  clip.Int8(p.created_ms).Text(p.sig.settings);
  if (in.provenance) {
    clip.Text(p.parent_ids).Bytea(in.provenance->parameters_json);
  } else {
    clip.Null().Null();
  }
  clip.Int4(in.reader_version);
  // Another upload of the same bytes that committed first (or is in flight: this waits for
  // it) wins; then nothing is changed here.
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult inserted,
      db.Exec("INSERT INTO clips(id, name, skeleton_id, frames, frame_time, joint_count, "
              "channel_count, byte_size, created_unix_ms, signature_settings, parent_ids, "
              "parameters_json, reader_version) "
              "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13) "
              "ON CONFLICT (id) DO NOTHING",
              clip));
  if (inserted.Affected() == 0) return PutResult{p.id, false, std::nullopt};
  for (const auto& [k, v] : in.tags) {
    MOTIONDB_RETURN_IF_ERROR(
        db.Exec("INSERT INTO clip_tags(clip_id, key, value) VALUES ($1, $2, $3)",
                PgParams().Text(p.id).Text(k).Bytea(v))
            .status());
  }
  const bool raw = p.source.codec == SourceCodec::kRaw;
  const std::string_view stored = raw ? in.SourceBytes() : p.source.bytes;
  PgParams source;
  source.Text(p.id).Bytea(stored).Int2(static_cast<std::int16_t>(p.source.codec));
  // A large source goes in pieces (COPY): as one INSERT parameter libpq would copy all of it
  // into its send buffer first (a second 400 MB for a clip at the caps). COPY costs a round
  // trip more, which small clips do not pay.
  if (stored.size() >= kPgCopySourceBytes) {
    MOTIONDB_RETURN_IF_ERROR(
        db.CopyRow("COPY clip_sources(clip_id, bytes, codec) FROM STDIN (FORMAT binary)", source,
                   in.spooled_source));
  } else {
    MOTIONDB_RETURN_IF_ERROR(
        db.Exec("INSERT INTO clip_sources(clip_id, bytes, codec) VALUES ($1, $2, $3)", source)
            .status());
  }
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(db, p.id, p.sig));
  for (const EncodedSignature& e : p.extras) MOTIONDB_RETURN_IF_ERROR(InsertSignature(db, p.id, e));
  return PutResult{p.id, true, std::nullopt};
}

Result<PutResult> PostgresRepositoryImpl::PutClip(const NewClip& in, const CancelCheck& cancelled) {
  // Validate and encode everything before borrowing a connection.
  SourceEncoder sources;
  MOTIONDB_ASSIGN_OR_RETURN(const PgPreparedPut p, PreparePgPut(in, sources));
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  {
    // The common repeat upload: answered without sending the bytes again.
    MOTIONDB_ASSIGN_OR_RETURN(const PgResult r,
                              db.Exec("SELECT 1 FROM clips WHERE id = $1", PgParams().Text(p.id)));
    if (r.rows() > 0) return PutResult{p.id, false, std::nullopt};
  }
  // One transaction; re-run when it lost a race that PostgreSQL reports as an error: a
  // deadlock, or a skeleton deleted (by a concurrent DeleteClip of its last clip) between our
  // ON CONFLICT DO NOTHING and the clip's foreign-key check.
  Status last;
  for (int attempt = 0; attempt < kWriteAttempts; ++attempt) {
    auto run = [&]() -> Result<PutResult> {
      MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db));
      Result<PutResult> put = InsertPgPut(db, p);
      if (!put.ok() || !put->created) return put;         // rolls back: nothing changed
      MOTIONDB_RETURN_IF_ERROR(db.Run(kBumpGeneration));  // last: holds the row lock briefly
      // Right before the COMMIT: a caller that gave up meanwhile stores nothing (rolls back).
      if (cancelled && cancelled()) return CancelledWrite();
      MOTIONDB_RETURN_IF_ERROR(tx.Commit());
      return put;
    };
    Result<PutResult> out = run();
    if (out.ok() || out.status().code() == StatusCode::kCancelled) return out;
    const std::string& state = db.last_sqlstate();
    if (!PgRetryable(state) && state != "23503") return out.status();
    last = out.status();
  }
  return Unavailable("upload kept conflicting with concurrent writes: " + last.message());
}

std::vector<Result<PutResult>> PostgresRepositoryImpl::PutClips(std::span<const NewClip> clips,
                                                                const CancelCheck& cancelled) {
  std::vector<Result<PgPreparedPut>> prepared;
  prepared.reserve(clips.size());
  SourceEncoder sources;
  for (const NewClip& clip : clips) prepared.push_back(PreparePgPut(clip, sources));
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
  Result<Lease> lease = Acquire();
  if (!lease.ok()) {
    fail_pending(lease.status());
    return out;
  }
  PgConnection& db = lease->db();
  // One transaction for the batch, a SAVEPOINT per clip so a failing clip is undone alone.
  // Re-run whole when it lost a race PostgreSQL reports as an error (deadlock, a skeleton
  // deleted under it), as PutClip does.
  Status last;
  for (int attempt = 0; attempt < kWriteAttempts; ++attempt) {
    bool retry = false;
    auto run = [&]() -> Status {
      MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db));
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
      // Right before the COMMIT: a caller that gave up meanwhile stores nothing (rolls back).
      if (cancelled && cancelled()) return CancelledWrite();
      return tx.Commit();
    };
    Status s = run();
    if (s.ok()) return out;
    if (s.code() == StatusCode::kCancelled || (!retry && !PgRetryable(db.last_sqlstate()))) {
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
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult r, db.Exec(std::string("SELECT ") + kInfoColumns +
                                                          " FROM clips c WHERE c.id = $1",
                                                      PgParams().Text(id)));
  if (r.rows() == 0) return NotFound("no clip with id " + std::string(id));
  std::vector<ClipInfo> one{ReadClipInfo(r.Row(0))};
  MOTIONDB_RETURN_IF_ERROR(LoadTags(db, one));
  return std::move(one.front());
}

Status PostgresRepositoryImpl::LoadTags(PgConnection& db, std::vector<ClipInfo>& infos) {
  if (infos.empty()) return Status::Ok();
  std::vector<std::string> ids;
  for (const ClipInfo& info : infos) ids.push_back(info.id);
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      db.Exec("SELECT clip_id, key, value FROM clip_tags WHERE clip_id = ANY($1::text[])",
              PgParams().TextArray(ids)));
  std::map<std::string, ClipInfo*, std::less<>> by_id;
  for (ClipInfo& info : infos) by_id[info.id] = &info;
  for (int i = 0; i < r.rows(); ++i) {
    auto it = by_id.find(r.Bytes(i, 0));
    if (it != by_id.end()) it->second->tags.emplace(r.String(i, 1), r.String(i, 2));
  }
  return Status::Ok();
}

Result<StoredClip> PostgresRepositoryImpl::GetClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db, kSnapshot));
  MOTIONDB_ASSIGN_OR_RETURN(ClipInfo info, LoadInfo(db, id));
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      db.Exec("SELECT s.data, s.settings FROM clips c JOIN signatures s "
              "ON s.clip_id = c.id AND s.settings = c.signature_settings WHERE c.id = $1",
              PgParams().Text(id)));
  if (r.rows() == 0) return NotFound("clip " + std::string(id) + " has no main signature");
  MOTIONDB_ASSIGN_OR_RETURN(Signature sig, DecodeSignature(r.Bytes(0, 0)));
  return StoredClip{std::move(info), std::move(sig)};
}

Status PostgresRepositoryImpl::ReadClipData(
    std::string_view id, const std::function<Status(std::string_view, std::string_view)>& fn) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      lease.db().Exec("SELECT m.data, s.hierarchy FROM clips c LEFT JOIN clip_motion m ON "
                      "m.clip_id = c.id JOIN skeletons s ON s.id = c.skeleton_id "
                      "WHERE c.id = $1",
                      PgParams().Text(id)));
  if (r.rows() == 0) return NotFound("no clip with id " + std::string(id));
  return fn(r.Bytes(0, 0), r.Bytes(0, 1));
}

Result<std::string> PostgresRepositoryImpl::ReadSource(std::string_view id, std::int64_t offset,
                                                       std::int64_t max_bytes, bool whole) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  // bytea holds at most 1 GB, so an offset past INT_MAX is past the end. substring() on a raw
  // (STORAGE EXTERNAL) value reads only the TOAST chunks it needs; a zstd row (at most
  // kMaxCompressedSourceBytes decoded) is fetched whole, decoded, then cut here.
  const std::int64_t from = whole ? 1 : std::min<std::int64_t>(offset, INT_MAX - 1) + 1;
  const std::int64_t count = whole ? INT_MAX : std::min<std::int64_t>(max_bytes, INT_MAX);
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      db.Exec("SELECT s.codec, c.byte_size, "
              "CASE WHEN s.codec = 0 OR $3 = 0 THEN substring(s.bytes FROM $2 FOR $3) "
              "ELSE s.bytes END "
              "FROM clip_sources s JOIN clips c ON c.id = s.clip_id WHERE s.clip_id = $1",
              PgParams()
                  .Text(id)
                  .Int4(static_cast<std::int32_t>(from))
                  .Int4(static_cast<std::int32_t>(count))));
  if (r.rows() == 0) return NotFound("no clip with id " + std::string(id));
  const std::int64_t codec = r.Int(0, 0);
  MOTIONDB_RETURN_IF_ERROR(CheckSourceCodec(codec, id));
  // Raw, or an empty range (the blend cache's "still stored?" probe): nothing to decode.
  if (codec == static_cast<std::int64_t>(SourceCodec::kRaw) || count == 0) return r.String(0, 2);
  MOTIONDB_ASSIGN_OR_RETURN(std::string source, DecodeSource(r.Bytes(0, 2), r.Int(0, 1), id));
  return SourceRange(std::move(source), offset, max_bytes, whole);
}

// A ListClipsQuery's parameters: names and tag values are bytea, the rest text.
PgParams BindListParams(const std::vector<ListClipsQuery::Param>& list) {
  PgParams params;
  for (const ListClipsQuery::Param& p : list) {
    if (p.bytes) {
      params.Bytea(p.value);
    } else {
      params.Text(p.value);
    }
  }
  return params;
}

Status PostgresRepositoryImpl::ReadClipPage(const ListClipsQuery& q, std::vector<ClipInfo>& clips,
                                            bool& more, std::optional<std::int64_t>& total) {
  PgParams params = BindListParams(q.params);
  params.Int8(q.page_size + 1);  // one extra row tells whether another page exists

  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db, kSnapshot));
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult r, db.Exec(q.sql, params));
  more = r.rows() > q.page_size;
  for (int i = 0; i < std::min(r.rows(), q.page_size); ++i) clips.push_back(ReadClipInfo(r.Row(i)));
  MOTIONDB_RETURN_IF_ERROR(LoadTags(db, clips));
  if (q.count_sql.empty()) return Status::Ok();
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult counted,
                            db.Exec(q.count_sql, BindListParams(q.count_params)));
  total = counted.rows() > 0 ? counted.Int(0, 0) : 0;
  return Status::Ok();
}

Status PostgresRepositoryImpl::ReadClipRefs(const ListClipsQuery& q, std::vector<ClipRef>& out) {
  PgParams params = BindListParams(q.params);
  params.Int8(q.page_size);
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult r, lease.db().Exec(q.sql, params));
  for (int i = 0; i < r.rows(); ++i) out.push_back({r.String(i, 0), r.String(i, 1)});
  return Status::Ok();
}

Status PostgresRepositoryImpl::DeleteClip(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  Status last;
  for (int attempt = 0; attempt < kWriteAttempts; ++attempt) {
    auto run = [&]() -> Status {
      MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db));
      MOTIONDB_ASSIGN_OR_RETURN(
          const PgResult r,
          db.Exec("SELECT skeleton_id FROM clips WHERE id = $1 FOR UPDATE", PgParams().Text(id)));
      if (r.rows() == 0) return NotFound("no clip with id " + std::string(id));
      const std::string skeleton_id = r.String(0, 0);
      // Tags, source, motion and signatures go with it (ON DELETE CASCADE).
      MOTIONDB_RETURN_IF_ERROR(
          db.Exec("DELETE FROM clips WHERE id = $1", PgParams().Text(id)).status());
      // Lock the skeleton first: an upload that uses it and is not yet committed holds a key
      // share lock (its foreign-key check), so this waits and the next statement sees it.
      MOTIONDB_RETURN_IF_ERROR(
          db.Exec("SELECT 1 FROM skeletons WHERE id = $1 FOR UPDATE", PgParams().Text(skeleton_id))
              .status());
      MOTIONDB_RETURN_IF_ERROR(db.Exec("DELETE FROM skeletons WHERE id = $1 AND NOT EXISTS "
                                       "(SELECT 1 FROM clips WHERE skeleton_id = $1)",
                                       PgParams().Text(skeleton_id))
                                   .status());
      MOTIONDB_RETURN_IF_ERROR(db.Run(kBumpGeneration));
      return tx.Commit();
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
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db));
  // FOR UPDATE serialises writers of the same clip's signatures.
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r, db.Exec("SELECT joint_count, frames FROM clips WHERE id = $1 FOR UPDATE",
                                PgParams().Text(clip_id)));
  if (r.rows() == 0) return NotFound("no clip with id " + clip_id);
  MOTIONDB_RETURN_IF_ERROR(ValidateSignatureFor(signature, static_cast<int>(r.Int(0, 0)),
                                                static_cast<int>(r.Int(0, 1))));
  const EncodedSignature sig = EncodeForStorage(signature);
  MOTIONDB_RETURN_IF_ERROR(db.Exec("DELETE FROM signatures WHERE clip_id = $1 AND settings = $2",
                                   PgParams().Text(clip_id).Text(sig.settings))
                               .status());
  MOTIONDB_RETURN_IF_ERROR(InsertSignature(db, clip_id, sig));
  MOTIONDB_RETURN_IF_ERROR(db.Run(kBumpGeneration));
  return tx.Commit();
}

Result<Signature> PostgresRepositoryImpl::GetSignature(std::string_view id,
                                                       const SignatureSettings& settings) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  const std::string key = settings.Key();
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  // One statement, one snapshot: the clip's existence and the signature together.
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult r,
                            lease.db().Exec("SELECT s.data FROM clips c LEFT JOIN signatures s "
                                            "ON s.clip_id = c.id AND s.settings = $2 "
                                            "WHERE c.id = $1",
                                            PgParams().Text(id).Text(key)));
  if (r.rows() == 0) return NotFound("no clip with id " + std::string(id));
  if (r.IsNull(0, 0)) {
    return NotFound("clip " + std::string(id) + " has no signature for settings " + key);
  }
  return DecodeSignature(r.Bytes(0, 0));
}

Result<std::vector<Signature>> PostgresRepositoryImpl::GetClipSignatures(std::string_view id) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipId(id));
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      lease.db().Exec("SELECT s.data FROM clips c JOIN signatures s ON s.clip_id = c.id "
                      "WHERE c.id = $1 "
                      "ORDER BY (s.settings = c.signature_settings) DESC, s.settings",
                      PgParams().Text(id)));
  if (r.rows() == 0) return NotFound("no clip with id " + std::string(id));
  std::vector<Signature> out;
  for (int i = 0; i < r.rows(); ++i) {
    MOTIONDB_ASSIGN_OR_RETURN(Signature sig, DecodeSignature(r.Bytes(i, 0)));
    out.push_back(std::move(sig));
  }
  return out;
}

Status PostgresRepositoryImpl::ReadPaperCandidates(const PaperQuery& q, const std::string& settings,
                                                   MajorMatch match,
                                                   std::vector<PaperCandidate>& out) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  if (!q.limit) {
    // The index (settings, key, ec) narrows to |ec diff| <= sigma_query; q.Keep applies the
    // exact criterion (<= min of both spreads) to that small range.
    MOTIONDB_ASSIGN_OR_RETURN(
        const PgResult r,
        db.Exec(
            PaperRangeSql(match, "$"),
            PgParams().Text(settings).Bytea(q.key).Float8(q.ec - q.sigma).Float8(q.ec + q.sigma)));
    for (int i = 0; i < r.rows(); ++i) {
      q.Keep(r.String(i, 0), r.String(i, 1), r.Double(i, 2), r.Double(i, 3), out);
    }
    return Status::Ok();
  }
  // The exact criterion is also a filter in SQL, so each side's LIMIT counts matches only;
  // q.Keep tests it again in C++ so that every query agrees to the bit.
  const std::string column = match == MajorMatch::kNames ? "major_key" : "canonical_key";
  const std::string base =
      "SELECT m.clip_id, c.name, m.ec, m.sigma FROM clip_major m "
      "JOIN clips c ON c.id = m.clip_id WHERE m.settings = $1 AND m." +
      column + " = $2 AND abs(m.ec - $3) <= least($5, m.sigma) AND ";
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db, kSnapshot));
  for (int side = 0; side < 2; ++side) {
    MOTIONDB_ASSIGN_OR_RETURN(
        const PgResult r,
        db.Exec(base + (side == 0 ? "m.ec >= $3 AND m.ec <= $4 ORDER BY m.ec ASC LIMIT $6"
                                  : "m.ec < $3 AND m.ec >= $4 ORDER BY m.ec DESC LIMIT $6"),
                PgParams()
                    .Text(settings)
                    .Bytea(q.key)
                    .Float8(q.ec)
                    .Float8(side == 0 ? q.ec + q.sigma : q.ec - q.sigma)
                    .Float8(q.sigma)
                    .Int8(*q.limit)));
    for (int i = 0; i < r.rows(); ++i) {
      q.Keep(r.String(i, 0), r.String(i, 1), r.Double(i, 2), r.Double(i, 3), out);
    }
  }
  return Status::Ok();
}

Status PostgresRepositoryImpl::Scan(const char* query, const std::string& param,
                                    const std::function<Status(const PgRow&)>& fn,
                                    const std::function<Status(PgConnection&)>& first) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db, kSnapshot));
  if (first) MOTIONDB_RETURN_IF_ERROR(first(db));
  MOTIONDB_RETURN_IF_ERROR(
      db.Exec(std::string("DECLARE motiondb_scan NO SCROLL CURSOR FOR ") + query,
              PgParams().Text(param))
          .status());
  const std::string fetch = "FETCH " + std::to_string(kScanBatch) + " FROM motiondb_scan";
  for (;;) {
    MOTIONDB_ASSIGN_OR_RETURN(const PgResult batch, db.Exec(fetch));
    if (batch.rows() == 0) return Status::Ok();
    for (int i = 0; i < batch.rows(); ++i) MOTIONDB_RETURN_IF_ERROR(fn(batch.Row(i)));
  }
}

Status PostgresRepositoryImpl::ForEachSignature(
    const SignatureSettings& settings,
    const std::function<Status(std::string_view, const Signature&)>& fn) {
  return Scan(
      "SELECT s.clip_id, s.data FROM signature_features f JOIN signatures s "
      "ON s.clip_id = f.clip_id AND s.settings = f.settings WHERE f.settings = $1 "
      "ORDER BY f.clip_id",
      settings.Key(), [&](const PgRow& row) -> Status {
        MOTIONDB_ASSIGN_OR_RETURN(const Signature sig, DecodeSignature(row.Text(1)));
        return fn(row.Text(0), sig);
      });
}

Status PostgresRepositoryImpl::ReadSkeleton(
    std::string_view skeleton_id,
    const std::function<Status(std::string_view, std::string_view, std::string_view)>& fn) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      lease.db().Exec("SELECT hierarchy, rig, canonical FROM skeletons WHERE id = $1",
                      PgParams().Text(skeleton_id)));
  if (r.rows() == 0) return NotFound("no skeleton with id " + std::string(skeleton_id));
  return fn(r.Bytes(0, 0), r.Bytes(0, 1), r.Bytes(0, 2));
}

Result<RepositoryStats> PostgresRepositoryImpl::GetStats() {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  // One statement, one snapshot. database_bytes: every table of the library's schema with its
  // indexes and TOAST data.
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      lease.db().Exec("SELECT (SELECT count(*) FROM clips), "
                      "(SELECT coalesce(sum(frames), 0)::bigint FROM clips), "
                      "(SELECT count(*) FROM skeletons), "
                      "(SELECT coalesce(sum(pg_total_relation_size(c.oid)), 0)::bigint "
                      " FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace "
                      " WHERE n.nspname = current_schema() AND c.relkind = 'r')"));
  RepositoryStats stats;
  stats.clips = r.Int(0, 0);
  stats.total_frames = r.Int(0, 1);
  stats.skeletons = r.Int(0, 2);
  stats.database_bytes = r.Int(0, 3);
  return stats;
}

Result<std::int64_t> PostgresRepositoryImpl::Generation() {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult r,
                            lease.db().Exec("SELECT value FROM library_generation"));
  if (r.rows() == 0) return Internal("library_generation has no row");
  return r.Int(0, 0);
}

// --- Candidate-index support. feature_changes gets its seq values in commit order (pg_schema.cc),
// so a snapshot's max(seq) covers every change that snapshot shows and none it does not.

// The last change: the log's newest row, or where it was pruned through when it is empty.
constexpr const char* kLastChangeSeq =
    "SELECT greatest(coalesce((SELECT max(seq) FROM feature_changes), 0), "
    "(SELECT through FROM feature_changes_pruned))";
constexpr const char* kPrunedThrough = "SELECT through FROM feature_changes_pruned";

Result<std::int64_t> PostgresRepositoryImpl::CountSignatures(const SignatureSettings& settings) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      lease.db().Exec("SELECT count(*) FROM signature_features WHERE settings = $1",
                      PgParams().Text(settings.Key())));
  return r.Int(0, 0);
}

Result<std::int64_t> PostgresRepositoryImpl::ForEachFeaturesWithSeq(
    const SignatureSettings& settings, const std::function<Status(const FeatureRow&)>& fn) {
  std::int64_t seq = 0;
  FeatureRow row;
  MOTIONDB_RETURN_IF_ERROR(Scan(
      "SELECT clip_id, features FROM signature_features WHERE settings = $1 ORDER BY clip_id",
      settings.Key(),
      [&](const PgRow& r) -> Status {
        MOTIONDB_ASSIGN_OR_RETURN(const std::vector<double> features, DecodeFeatures(r.Text(1)));
        row.clip_id = std::string(r.Text(0));
        row.features = features;
        return fn(row);
      },
      [&](PgConnection& db) -> Status {
        MOTIONDB_ASSIGN_OR_RETURN(const PgResult r, db.Exec(kLastChangeSeq));
        seq = r.Int(0, 0);
        return Status::Ok();
      }));
  return seq;
}

Result<CandidateStore::FeatureChanges> PostgresRepositoryImpl::FeatureChangesSince(
    const SignatureSettings& settings, std::int64_t after_seq) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db, kSnapshot));
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult last, db.Exec(kLastChangeSeq));
  FeatureChanges out;
  out.last_seq = std::max(last.Int(0, 0), after_seq);
  // Read in the same snapshot as the rows: either they are there or `through` says they went.
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult through, db.Exec(kPrunedThrough));
  if (through.rows() == 1 && through.Int(0, 0) > after_seq) {
    out.pruned = true;
    return out;
  }
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      db.Exec("SELECT DISTINCT clip_id FROM feature_changes WHERE settings = $1 AND seq > $2 "
              "AND seq <= $3 ORDER BY clip_id",
              PgParams().Text(settings.Key()).Int8(after_seq).Int8(out.last_seq)));
  out.clip_ids.reserve(r.rows());
  for (int i = 0; i < r.rows(); ++i) out.clip_ids.push_back(r.String(i, 0));
  return out;
}

namespace {
// The ids that can be stored (and, being ASCII, bound as text).
std::vector<std::string> WellFormedIds(std::span<const std::string> ids) {
  std::vector<std::string> wanted;
  for (const std::string& id : ids) {
    if (IsWellFormedId(id)) wanted.push_back(id);
  }
  return wanted;
}
}  // namespace

Status PostgresRepositoryImpl::ForEachMajor(const SignatureSettings& settings,
                                            const std::function<Status(const MajorRow&)>& fn) {
  MajorRow row;
  return Scan(
      (std::string("SELECT ") + kMajorColumns + " FROM clip_major WHERE settings = $1").c_str(),
      settings.Key(), [&](const PgRow& r) -> Status {
        ReadMajorRow(r, row);
        return fn(row);
      });
}

Result<std::vector<std::optional<MajorRow>>> PostgresRepositoryImpl::GetMajors(
    const SignatureSettings& settings, std::span<const std::string> ids) {
  std::vector<std::optional<MajorRow>> out(ids.size());
  const std::vector<std::string> wanted = WellFormedIds(ids);
  if (wanted.empty()) return out;
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  // One statement: one snapshot.
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult r,
      lease.db().Exec(std::string("SELECT ") + kMajorColumns +
                          " FROM clip_major WHERE settings = $1 AND clip_id = ANY($2::text[])",
                      PgParams().Text(settings.Key()).TextArray(wanted)));
  std::map<std::string, MajorRow, std::less<>> found;
  for (int i = 0; i < r.rows(); ++i) {
    MajorRow row;
    ReadMajorRow(r.Row(i), row);
    found.emplace(row.clip_id, std::move(row));
  }
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto it = found.find(ids[i]);
    if (it != found.end()) out[i] = it->second;
  }
  return out;
}

Status PostgresRepositoryImpl::RecordReplicaPosition(std::string_view replica,
                                                     std::optional<std::int64_t> seq) {
  if (replica.empty() || replica.size() > 200) {
    return InvalidArgument("a replica name is 1..200 bytes");
  }
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgParams p;
  p.Text(std::string(replica));
  if (seq) {
    p.Int8(std::max<std::int64_t>(*seq, 0));
  } else {
    p.Null();
  }
  // NULL: hold the log where it is pruned through now (a replica loading or building).
  return lease.db()
      .Exec(
          "INSERT INTO replica_positions(replica, seq, updated_at) "
          "VALUES ($1, coalesce($2, (SELECT through FROM feature_changes_pruned)), now()) "
          "ON CONFLICT (replica) DO UPDATE SET seq = EXCLUDED.seq, updated_at = now()",
          p)
      .status();
}

Result<CandidateStore::Pruned> PostgresRepositoryImpl::PruneFeatureChanges(
    std::chrono::seconds stale_after) {
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db));
  // One pruner at a time; each statement below then sees every position committed before it.
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult locked,
                            db.Exec("SELECT through FROM feature_changes_pruned FOR UPDATE"));
  if (locked.rows() != 1) return Internal("feature_changes_pruned has no row");
  Pruned out;
  out.through = locked.Int(0, 0);
  MOTIONDB_ASSIGN_OR_RETURN(
      const PgResult below,
      db.Exec("SELECT coalesce((SELECT min(seq) FROM replica_positions "
              "WHERE updated_at > now() - make_interval(secs => $1::float8)), "
              "(SELECT max(seq) FROM feature_changes), 0)",
              PgParams().Int8(stale_after.count())));
  const std::int64_t upto = below.Int(0, 0);
  // Stale rows are ignored from now on; a replica coming back records itself anew (and finds
  // out from `through` whether the log still holds what it needs).
  MOTIONDB_RETURN_IF_ERROR(db.Exec("DELETE FROM replica_positions "
                                   "WHERE updated_at <= now() - make_interval(secs => $1::float8)",
                                   PgParams().Int8(stale_after.count()))
                               .status());
  if (upto > out.through) {
    MOTIONDB_ASSIGN_OR_RETURN(
        const PgResult deleted,
        db.Exec("WITH d AS (DELETE FROM feature_changes WHERE seq <= $1 RETURNING 1) "
                "SELECT count(*) FROM d",
                PgParams().Int8(upto)));
    MOTIONDB_RETURN_IF_ERROR(
        db.Exec("UPDATE feature_changes_pruned SET through = $1", PgParams().Int8(upto)).status());
    out.deleted = deleted.Int(0, 0);
    out.through = upto;
  }
  MOTIONDB_RETURN_IF_ERROR(tx.Commit());
  return out;
}

Result<std::vector<std::optional<std::vector<double>>>> PostgresRepositoryImpl::GetFeatures(
    const SignatureSettings& settings, std::span<const std::string> ids) {
  std::vector<std::optional<std::vector<double>>> out(ids.size());
  const std::vector<std::string> wanted = WellFormedIds(ids);
  if (wanted.empty()) return out;
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  // One statement: one snapshot.
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult r,
                            lease.db().Exec("SELECT clip_id, features FROM signature_features "
                                            "WHERE settings = $1 AND clip_id = ANY($2::text[])",
                                            PgParams().Text(settings.Key()).TextArray(wanted)));
  std::map<std::string, std::vector<double>, std::less<>> found;
  for (int i = 0; i < r.rows(); ++i) {
    MOTIONDB_ASSIGN_OR_RETURN(std::vector<double> f, DecodeFeatures(r.Bytes(i, 1)));
    found.emplace(r.String(i, 0), std::move(f));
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
  const std::vector<std::string> wanted = WellFormedIds(ids);
  if (wanted.empty()) return out;
  MOTIONDB_ASSIGN_OR_RETURN(Lease lease, Acquire());
  PgConnection& db = lease.db();
  MOTIONDB_ASSIGN_OR_RETURN(PgTransaction tx, PgTransaction::Begin(db, kSnapshot));
  MOTIONDB_ASSIGN_OR_RETURN(const PgResult r,
                            db.Exec(std::string("SELECT ") + kInfoColumns +
                                        ", s.data FROM clips c JOIN signatures s "
                                        "ON s.clip_id = c.id AND s.settings = $2 "
                                        "WHERE c.id = ANY($1::text[])",
                                    PgParams().TextArray(wanted).Text(settings.Key())));
  std::vector<ClipInfo> infos;
  std::vector<Signature> signatures;
  for (int i = 0; i < r.rows(); ++i) {
    MOTIONDB_ASSIGN_OR_RETURN(Signature sig, DecodeSignature(r.Bytes(i, kInfoColumnCount)));
    infos.push_back(ReadClipInfo(r.Row(i)));
    signatures.push_back(std::move(sig));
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

}  // namespace

Result<std::unique_ptr<Repository>> PostgresRepository::Open(const PostgresOptions& options) {
  return PostgresRepositoryImpl::Open(options);
}

}  // namespace motiondb
