// The repository: where clips, their motion data, skeletons and signatures live.
//
// A small abstract interface in the LevelDB style: the server codes against Repository only.
// Two backends implement it over one shared core (storage/sql_repository.h): SQLite
// (storage/sqlite/, SqliteRepository::Open) and PostgreSQL (storage/postgres/,
// PostgresRepository::Open); storage/open_repository.h picks one from the --db setting.
//
// Conventions for every method:
// - Errors are values. kInvalidArgument for bad input (names, tags, ids, page tokens),
//   kNotFound for an id that is not stored, kAlreadyExists for a unique thing already present,
//   kUnavailable for transient storage trouble (database busy, disk full, I/O error, read-only
//   file) with a readable message, kInternal for corrupt stored data or a bug.
// - Clip ids are the lowercase hex SHA-256 (64 characters) of the exact uploaded bytes
//   (ContentId in storage/content_id.h). A malformed id is kInvalidArgument, a well-formed id
//   that is not stored is kNotFound.
// - Thread safety: every method of a Repository may be called concurrently from any number of
//   threads. Writes are serialised; reads run concurrently with each other and with a write and
//   see only committed data.
// - Each write is one transaction: it either happens completely or leaves nothing behind.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/bvh_reader.h"
#include "engine/clip.h"
#include "engine/joint_mapping.h"
#include "engine/signature.h"
#include "engine/status.h"

namespace motiondb {

class CandidateStore;  // storage/candidate_store.h

// Asked by a write right before its COMMIT, after everything else is written: true means the
// caller has given up (its client left, its deadline passed) and the write is rolled back and
// answered kCancelled instead, so nothing is stored for a call its client has seen fail. An
// empty CancelCheck never cancels. Called on the writing thread, possibly more than once (a
// transaction re-run after a conflict asks again); it must be cheap and must not call the
// repository. A deadline that passes during the COMMIT itself is not seen: the clip is stored.
using CancelCheck = std::function<bool()>;

// Limits on what PutClip accepts (kInvalidArgument beyond them).
inline constexpr std::size_t kMaxClipNameBytes = 1024;  // name: 1..1024 bytes, any bytes but NUL
inline constexpr std::size_t kMaxTagKeyBytes = 64;      // key: [A-Za-z0-9_.-]{1,64}
inline constexpr std::size_t kMaxTagValueBytes = 256;   // value: 0..256 bytes, no NUL
inline constexpr std::size_t kMaxTagsPerClip = 64;

using Tags = std::map<std::string, std::string>;  // key -> value, sorted by key

// Where a clip came from when it was made by the service (a blend), not uploaded.
struct Provenance {
  // Ids of the parent clips, in order (A then B for a blend). Kept as text: deleting a parent
  // keeps the child and its record of the parent's id.
  std::vector<std::string> parent_ids;
  // The parameters that produced the clip, as a JSON object text (e.g. cut frames, window,
  // alignment). Stored verbatim; storage does not interpret it.
  std::string parameters_json;
};

// The analysis settings a signature was computed with, plus the engine's signature version.
// Signatures are stored per (clip, settings): the same clip may have several.
struct SignatureSettings {
  EnergyMode mode = EnergyMode::kRotvec;
  EnergyNormalization normalization = EnergyNormalization::kPerSecond;
  int requested_clusters = 0;  // 0 = automatic
  int version = kSignatureVersion;

  static SignatureSettings Of(const Signature& s) {
    return {s.mode, s.normalization, s.requested_clusters, s.version};
  }
  // Stable text key, e.g. "v1;rotvec;per-second;k0". Used as the settings column.
  std::string Key() const;
  bool operator==(const SignatureSettings&) const = default;
};

// A clip's source written ahead of its PutClip (Repository::StageSource); destroyed unused, it
// removes what it wrote.
class StagedSource {
 public:
  virtual ~StagedSource() = default;
};

class SourceSpool;  // source_spool.h

// Everything PutClip stores. `source` is the original file's bytes (the id is their hash and
// DownloadClip returns them byte for byte); `clip` is what ReadBvh makes of `source` (its
// hierarchy is stored, deduplicated, in the skeletons table; its motion is not stored:
// GetClipData parses the source again); `signature` is the analysis of `clip` (normally with
// default settings).
struct NewClip {
  std::string name;
  Tags tags;
  std::string source;
  // The source when it is not in `source` (which is then empty): the mapping of a SourceSpool
  // (source_spool.h) that lives as long as this NewClip, usually as its staged_source. A put
  // that reads it gives its pages back as it goes (MappedFile::Release).
  const MappedFile* spooled_source = nullptr;
  std::string_view SourceBytes() const {
    return spooled_source != nullptr ? spooled_source->bytes() : std::string_view(source);
  }
  // ContentId(source) when the caller has it already (the upload handlers hash the bytes for
  // the name check), so the put does not hash them again; "" = the put computes it. A caller
  // that sets it must have computed it from exactly `source`.
  std::string id;
  Clip clip;
  Signature signature;
  std::optional<Provenance> provenance;
  // Further signatures of the same clip with other analysis settings (each must differ in
  // SignatureSettings from `signature` and from each other), stored in the same transaction,
  // so an upload with non-default settings is still all or nothing.
  std::vector<Signature> extra_signatures;
  // kBvhReaderVersion of the reader that built `clip` from `source`, so stored clips can be
  // re-read when the reader changes.
  int reader_version = kBvhReaderVersion;
  // When the clip was first stored, milliseconds since 1970 UTC; 0 = now. Set by a copy
  // between repositories (client/admin) so the creation time survives a migration.
  std::int64_t created_unix_ms = 0;
  // What StageSource(id, source) returned, if anything: the put keeps it instead of writing
  // the source again.
  std::unique_ptr<StagedSource> staged_source;
};

// Sources from this size on may be staged (Repository::StageSource); below it nothing is.
inline constexpr std::size_t kStagedSourceMinBytes = std::size_t{1} << 20;

// A clip's metadata, without its motion data or source bytes.
struct ClipInfo {
  std::string id;
  std::string name;
  Tags tags;
  int frames = 0;
  double frame_time = 0.0;           // seconds per frame
  int joints = 0;                    // ROOT + JOINT count
  int channels = 0;                  // values per frame
  std::string skeleton_id;           // lowercase hex SHA-256 of the encoded hierarchy
  std::int64_t created_unix_ms = 0;  // when PutClip committed, milliseconds since 1970 UTC
  std::int64_t byte_size = 0;        // size of the source bytes
  std::optional<Provenance> provenance;
  int reader_version = 0;  // kBvhReaderVersion that parsed it; 0 = unknown (stored before
                           // schema version 3)
};

struct PutResult {
  std::string id;
  bool created = false;  // false: these exact bytes were already stored; nothing was changed
  // The stored clip's metadata (the existing clip's when created is false), when the backend
  // has it at hand without another read (SQLite does; PostgreSQL leaves it empty): what
  // GetClip(id).info would return, so an upload need not read it back.
  std::optional<ClipInfo> info;
};

// GetClip's answer: metadata plus the signature stored by PutClip.
struct StoredClip {
  ClipInfo info;
  Signature signature;
};

// ListClips filter. All conditions must hold (AND). Empty means no condition.
struct ClipFilter {
  Tags tags;                // every key=value pair must be a tag of the clip
  std::string name_prefix;  // byte-wise prefix of the name
};

struct ListClipsRequest {
  ClipFilter filter;
  int page_size = 0;       // 0 = default (100); capped at 1000; negative is kInvalidArgument
  std::string page_token;  // "" for the first page, else a next_page_token from a previous
                           // call with the same filter; any other text is kInvalidArgument
  // Also count every clip matching the filter (ClipPage.total_clips). A count reads every
  // matching row, so callers paging through a whole library leave it off.
  bool include_total = false;
};

struct ClipPage {
  std::vector<ClipInfo> clips;  // ordered by name, then id (byte-wise)
  std::string next_page_token;  // "" when this is the last page
  // With include_total: the clips matching the filter on every page, counted on the page's
  // read snapshot; without it, nullopt.
  std::optional<std::int64_t> total_clips;
};

// A candidate of the paper's similarity criterion (docs/method.md §4).
struct PaperCandidate {
  std::string id;
  std::string name;
  double delta_energy = 0.0;  // |EC_query0 - EC_candidate0|
};

// How major groups are matched by FindPaperSimilar.
enum class MajorMatch {
  kNames,      // the same joint names (byte for byte), as within one rig
  kCanonical,  // the same canonical joint names (joint_mapping.h); only signatures whose major
               // joints all have a canonical name take part
};

// One stored signature's ranking features, for a cheap scan.
struct FeatureRow {
  std::string clip_id;
  std::span<const double> features;  // valid only during the callback
};

// One stored signature's row of the paper-criterion index (clip_major), for a candidate index
// that answers the criterion from memory (search/paper_index.h, storage/candidate_store.h).
struct MajorRow {
  std::string clip_id;
  std::string major_key;      // MajorNameKey (storage/sqlite/schema.h)
  std::string canonical_key;  // MajorCanonicalKey; "" when a major joint has no canonical name
  double ec = 0;              // EC of the major group
  double sigma = 0;           // its spread
};

struct StoredSkeleton {
  std::string id;
  Skeleton skeleton;
  JointMapping mapping;
};

// A clip's id and name, for naming clips by handle (server/clip_handle.h).
struct ClipRef {
  std::string id;
  std::string name;
  bool operator==(const ClipRef&) const = default;
};

struct RepositoryStats {
  std::int64_t clips = 0;
  std::int64_t total_frames = 0;
  std::int64_t skeletons = 0;
  std::int64_t database_bytes = 0;  // on disk (SQLite: the main file and its source files)
};

class Repository {
 public:
  virtual ~Repository() = default;
  Repository(const Repository&) = delete;
  Repository& operator=(const Repository&) = delete;

  // Stores a clip in one transaction. Validates name and tags (limits above), that the
  // signature describes this clip (same joint count and frames) and that the provenance's
  // parent ids are well-formed. If a clip with id ContentId(source) is stored already, returns
  // {id, created=false} and changes nothing (not even name or tags). kCancelled, with nothing
  // stored, when `cancelled` says so right before the commit.
  virtual Result<PutResult> PutClip(const NewClip& clip, const CancelCheck& cancelled = {}) = 0;
  // Writes `source`, the bytes of clip `id`, where a PutClip of that clip keeps them, so that
  // the write (and its sync) overlaps the clip's analysis; the caller puts the result in
  // NewClip::staged_source. nullptr when nothing is written ahead: sources under
  // kStagedSourceMinBytes, PostgreSQL, or an error (the put then writes the source itself).
  // Thread-safe; stores nothing a reader can see. Once `abandon` says so (asked between
  // pieces of the write), it stops and returns nullptr: a clip found bad while its source was
  // being staged costs a piece of writing, not the whole clip's.
  virtual std::unique_ptr<StagedSource> StageSource(std::string_view id, std::string_view source,
                                                    const CancelCheck& abandon = {}) {
    (void)id;
    (void)source;
    (void)abandon;
    return nullptr;
  }
  // A spool for a source still arriving (source_spool.h), the alternative to StageSource for
  // one too large to hold in memory: on a SQLite library with source files a temporary file its
  // put renames into place, elsewhere a nameless file in `spool_dir`.
  // Thread-safe.
  virtual Result<std::unique_ptr<SourceSpool>> SpoolSource(const std::string& spool_dir);

  // Stores many clips in one transaction (a batch upload), answering each as PutClip would,
  // in order: out[i] is clips[i]'s result. Each clip stays all or nothing: one that fails
  // validation or its inserts is undone alone (nothing of it stored) and the others are kept.
  // A clip whose bytes are already stored, or appear earlier in the same batch, gets
  // {id, created=false} and changes nothing. An ok result means committed. When the
  // transaction itself fails (begin or commit, disk full, connection lost) nothing of the batch
  // is stored and every clip that had no error of its own gets that error; so it is when
  // `cancelled` says so right before the commit (kCancelled). The default runs PutClip per
  // clip (one transaction each, each asking `cancelled`).
  virtual std::vector<Result<PutResult>> PutClips(std::span<const NewClip> clips,
                                                  const CancelCheck& cancelled = {});

  // Metadata and the signature PutClip stored. kNotFound if absent.
  virtual Result<StoredClip> GetClip(std::string_view id) = 0;

  // The clip: its stored source parsed again (ReadBvh, default limits), which gives the
  // values PutClip was given bit for bit (NewClip: the clip is what its source parses to). A
  // clip stored by a build before this layout is decoded from its stored motion blob.
  virtual Result<Clip> GetClipData(std::string_view id) = 0;

  // The original uploaded bytes, byte for byte.
  virtual Result<std::string> GetClipSource(std::string_view id) = 0;
  // Up to max_bytes of the source starting at offset (fewer at the end, empty at or past the
  // end). For streaming a large clip in chunks without a second full copy. Sizes come from
  // ClipInfo::byte_size.
  virtual Result<std::string> ReadClipSource(std::string_view id, std::int64_t offset,
                                             std::int64_t max_bytes) = 0;

  // One page of clips matching the filter, ordered by (name, id).
  virtual Result<ClipPage> ListClips(const ListClipsRequest& request) = 0;

  // Deletes the clip, its motion, source and signatures, and its skeleton if no other clip
  // uses it. Children whose provenance names it are kept (the id stays recorded as text).
  // kNotFound if absent.
  virtual Status DeleteClip(std::string_view id) = 0;

  // Stores (or replaces) a signature of a stored clip for the signature's own settings, e.g.
  // one computed with non-default analysis options. kNotFound if the clip is absent.
  virtual Status PutSignature(std::string_view id, const Signature& signature) = 0;
  // The clip's signature for these settings; kNotFound if the clip or that signature is absent.
  virtual Result<Signature> GetSignature(std::string_view id,
                                         const SignatureSettings& settings) = 0;

  // Clips whose signature for the query's settings (SignatureSettings::Of(query)) has the same
  // major set as the query and |EC difference| <= min(sigma_query, sigma_candidate), the paper's
  // criterion, answered from an index on (settings, major key, EC) without scanning all clips.
  // Ordered by delta_energy, then id. The query's own clip, if stored, is included.
  // Test-only: the service asks FindPaperSimilarTop; the tests use this unbounded answer as the
  // reference the bounded one must head.
  virtual Result<std::vector<PaperCandidate>> FindPaperSimilar(
      const Signature& query, MajorMatch match = MajorMatch::kNames) = 0;

  // Calls fn for every stored signature with these settings, ordered by clip id. Stops early
  // and returns fn's status when fn returns a non-ok Status. Runs on one read snapshot.
  // ForEachFeatures reads only the compact feature vectors (cheap); ForEachSignature decodes
  // whole signatures.
  virtual Status ForEachFeatures(const SignatureSettings& settings,
                                 const std::function<Status(const FeatureRow&)>& fn) = 0;
  virtual Status ForEachSignature(
      const SignatureSettings& settings,
      const std::function<Status(std::string_view clip_id, const Signature&)>& fn) = 0;

  // A stored skeleton (hierarchy and canonical mapping) by id; kNotFound if absent.
  // Test-only: the service reads skeletons through GetClipData and GetClip.
  virtual Result<StoredSkeleton> GetSkeleton(std::string_view skeleton_id) = 0;

  virtual Result<RepositoryStats> GetStats() = 0;

  // What a candidate index kept outside the repository reads (storage/candidate_store.h);
  // nullptr when the backend has none (its libraries are ranked exactly). Owned by the
  // repository, valid for its lifetime.
  virtual CandidateStore* candidates() { return nullptr; }

  // --- For copying a library between backends and for replicas sharing one database.

  // Every signature stored for the clip, the one GetClip returns first, the others ordered by
  // settings key. kNotFound if the clip is absent.
  virtual Result<std::vector<Signature>> GetClipSignatures(std::string_view id) = 0;
  // A number that changes whenever a write (put, delete, signature) is committed, by this
  // process or by another one sharing the database. A cache of the library built after reading
  // generation g is current as long as Generation() still returns g. Backends whose only
  // writer is this process may return a constant (0): the caller's own invalidation suffices.
  virtual Result<std::int64_t> Generation() { return std::int64_t{0}; }

  // --- For naming clips by handle (server/clip_handle.h) and for the parents of stored blends.

  // Up to `limit` (>= 1) clips whose id starts with `id_prefix` (1..64 lowercase hex digits,
  // else kInvalidArgument), ordered by id. Reads the id index, not the table.
  virtual Result<std::vector<ClipRef>> FindClipsByIdPrefix(std::string_view id_prefix,
                                                           int limit) = 0;
  // Up to `limit` (>= 1) clips whose name equals `name` byte for byte, ordered by id.
  virtual Result<std::vector<ClipRef>> FindClipsByName(std::string_view name, int limit) = 0;
  // Up to `limit` (>= 1) clips whose provenance lists `parent_id` (64 lowercase hex digits,
  // else kInvalidArgument) among its parents, ordered by id. Scans the stored blends' rows.
  virtual Result<std::vector<ClipRef>> FindChildClips(std::string_view parent_id, int limit) = 0;

 protected:
  Repository() = default;
};

}  // namespace motiondb
