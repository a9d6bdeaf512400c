// motiondb-fill: writes N synthetic clips into a motiondb SQLite file, fast, for the
// library-scale measurements (BENCHMARKS.md "Similarity at scale").
//
// How the clips are drawn: every corpus BVH is analysed once (default settings) and becomes a
// template. Synthetic clip i takes a random template A and a random template B:
// - features: A's vector moved towards B's by t ~ U(0, 0.5) (group by group), then per-axis
//   energies times a per-clip intensity ~ logN(0, 0.3) and a per-value jitter ~ logN(0, 0.25);
//   the energy distribution group is recomputed from those energies (so it stays a unit
//   vector); travel times logN(0, 0.2); pose + N(0, 0.02) body heights; time profile
//   + |N(0, 0.03)|. So the library has the corpus's mix of rigs and motion kinds, spread out
//   rather than 110 tight copies.
// - signature: A's joints, mapping and grouping, with every energy (per joint, per axis, the
//   clusters' EC and spread) times the same intensity, so the paper criterion (same major set,
//   |EC difference| within the spreads) has realistic neighbourhoods.
// - clip: A's skeleton with 2 frames of A's motion, the root's first channel shifted by
//   i * 1e-4 so every source (a valid BVH, WriteBvh) and hence every id differs.
// Rows are written with the storage encoders into the same tables and columns PutClip fills,
// in transactions of --batch clips (synchronous=OFF while filling; the file is checkpointed at
// the end). The feature_changes log is emptied afterwards: a daemon without an index file
// builds it from the signatures anyway.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "benchmarks/fill_synthesis.h"
#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "engine/motion_features.h"
#include "engine/signature.h"
#include "storage/byte_io.h"
#include "storage/content_id.h"
#include "storage/paper_query.h"
#include "storage/signature_codec.h"
#include "storage/sqlite/schema.h"
#include "storage/sqlite/sqlite_handle.h"
#include "storage/sqlite/sqlite_repository.h"

namespace motiondb {
namespace {

using fill::MakeTemplate;
using fill::Perturb;
using fill::SyntheticClip;
using fill::Template;

#define FILL_CHECK(expr)                                                  \
  do {                                                                    \
    Status s_ = (expr);                                                   \
    if (!s_.ok()) {                                                       \
      std::fprintf(stderr, "motiondb-fill: %s\n", s_.ToString().c_str()); \
      return 1;                                                           \
    }                                                                     \
  } while (0)

int Run(int argc, char** argv) {
  CLI::App app{"motiondb-fill: write N synthetic clips into a motiondb SQLite database"};
  std::string db_path, corpus = MOTIONDB_DEFAULT_CORPUS_DIR;
  long long count = 1000;
  int batch = 5000;
  unsigned long long seed = 1;
  app.add_option("--db", db_path, "database file (created / migrated; clips are added)")
      ->required();
  app.add_option("--count,-n", count, "clips to add")->check(CLI::PositiveNumber);
  app.add_option("--corpus", corpus, "directory of BVH templates (searched recursively)");
  app.add_option("--batch", batch, "clips per transaction")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "random seed (the same seed gives the same clips)");
  CLI11_PARSE(app, argc, argv);

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Template> templates;
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(corpus, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    if (it->path().extension() == ".bvh") files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& path : files) {
    if (auto t = MakeTemplate(path)) templates.push_back(std::move(*t));
  }
  if (templates.size() < 2) {
    std::fprintf(stderr, "motiondb-fill: fewer than 2 usable BVH templates under %s\n",
                 corpus.c_str());
    return 2;
  }
  const auto t1 = std::chrono::steady_clock::now();

  {  // Create / migrate through the repository, so the schema is exactly the current one.
    SqliteOptions o;
    o.path = db_path;
    auto repo = SqliteRepository::Open(o);
    FILL_CHECK(repo.ok() ? Status::Ok() : repo.status());
  }
  Result<Database> opened =
      Database::Open(db_path, SQLITE_OPEN_READWRITE, /*busy_timeout_ms=*/10000);
  FILL_CHECK(opened.ok() ? Status::Ok() : opened.status());
  Database& db = *opened;
  // Bulk load: no journal, no fsync, no foreign-key lookups (the rows written are consistent
  // by construction). A crash mid-fill leaves a damaged file: fill a fresh one again.
  FILL_CHECK(db.Exec("PRAGMA journal_mode = OFF"));
  FILL_CHECK(db.Exec("PRAGMA synchronous = OFF"));
  FILL_CHECK(db.Exec("PRAGMA foreign_keys = OFF"));
  FILL_CHECK(db.Exec("PRAGMA cache_size = -1048576"));  // 1 GB while filling

  auto prepare = [&](const char* sql) { return db.Prepare(sql); };
  auto skel = prepare(
      "INSERT INTO skeletons(id, hierarchy, joint_count, channel_count, rig, canonical) "
      "VALUES(?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT(id) DO NOTHING");
  auto clip_st = prepare(
      "INSERT OR IGNORE INTO clips(id, name, skeleton_id, frames, frame_time, joint_count, "
      "channel_count, byte_size, created_unix_ms, signature_settings, parent_ids, "
      "parameters_json, reader_version) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, NULL, "
      "NULL, ?11)");
  auto tag_st = prepare("INSERT INTO clip_tags(clip_id, key, value) VALUES(?1, ?2, ?3)");
  auto src_st = prepare("INSERT INTO clip_sources(clip_id, bytes) VALUES(?1, ?2)");
  auto sig_st = prepare(
      "INSERT INTO signatures(clip_id, settings, engine_version, data) VALUES(?1, ?2, ?3, ?4)");
  auto feat_st =
      prepare("INSERT INTO signature_features(settings, clip_id, features) VALUES(?1, ?2, ?3)");
  auto major_st = prepare(
      "INSERT INTO clip_major(clip_id, settings, major_key, major_count, ec, sigma, "
      "canonical_key) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  for (auto* st : {&skel, &clip_st, &tag_st, &src_st, &sig_st, &feat_st, &major_st}) {
    FILL_CHECK(st->ok() ? Status::Ok() : st->status());
  }
  {
    Result<Transaction> tx = Transaction::Begin(db, Transaction::Mode::kImmediate);
    FILL_CHECK(tx.ok() ? Status::Ok() : tx.status());
    for (const Template& t : templates) {
      (*skel).BindText(1, t.skeleton_id).BindBlob(2, t.hierarchy);
      (*skel).BindInt(3, static_cast<std::int64_t>(t.tiny.skeleton.joints.size()));
      (*skel).BindInt(4, t.tiny.skeleton.channel_count).BindText(5, t.signature.mapping.rig);
      (*skel).BindBlob(6, t.canonical);
      FILL_CHECK((*skel).Run());
      (*skel).Reset();
    }
    FILL_CHECK(tx->Commit());
  }

  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, templates.size() - 1);
  const std::string settings = SignatureSettings{}.Key();
  const std::int64_t now_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                                  std::chrono::system_clock::now().time_since_epoch())
                                  .count();
  long long written = 0, skipped = 0;
  for (long long start = 0; start < count; start += batch) {
    Result<Transaction> tx = Transaction::Begin(db, Transaction::Mode::kImmediate);
    FILL_CHECK(tx.ok() ? Status::Ok() : tx.status());
    const long long end = std::min<long long>(count, start + batch);
    // Drawn first, then written in id order: every table is keyed by the (random) id, so
    // sorted inserts touch each B-tree page once per batch instead of once per row.
    struct Row {
      std::string id, name, source;
      const Template* a;
      Signature sig;
      Clip clip;
    };
    std::vector<Row> rows;
    rows.reserve(end - start);
    for (long long i = start; i < end; ++i) {
      const Template& a = templates[pick(rng)];
      const Template& b = templates[pick(rng)];
      Row r;
      r.a = &a;
      r.sig = Perturb(a, b, rng);
      r.clip = SyntheticClip(a, i, seed);
      r.source = WriteBvh(r.clip);
      r.id = ContentId(r.source);
      r.name = "synthetic-" + std::to_string(i) + "-" + a.name;
      rows.push_back(std::move(r));
    }
    std::sort(rows.begin(), rows.end(), [](const Row& x, const Row& y) { return x.id < y.id; });
    for (Row& row : rows) {
      const Template& a = *row.a;
      const Signature& sig = row.sig;
      const Clip& clip = row.clip;
      const std::string& source = row.source;
      const std::string& id = row.id;
      const std::string& name = row.name;
      auto& c = *clip_st;
      c.BindText(1, id).BindText(2, name).BindText(3, a.skeleton_id);
      c.BindInt(4, clip.motion.frames).BindDouble(5, clip.motion.frame_time);
      c.BindInt(6, static_cast<std::int64_t>(clip.skeleton.joints.size()));
      c.BindInt(7, clip.motion.channels).BindInt(8, static_cast<std::int64_t>(source.size()));
      c.BindInt(9, now_ms).BindText(10, settings).BindInt(11, kBvhReaderVersion);
      FILL_CHECK(c.Run());
      c.Reset();
      if (db.Changes() == 0) {  // these bytes are stored already (same seed run twice)
        ++skipped;
        continue;
      }
      for (const auto& [k, v] : {std::pair<std::string, std::string>{"synthetic", "1"},
                                 std::pair<std::string, std::string>{"template", a.name}}) {
        (*tag_st).BindText(1, id).BindText(2, k).BindText(3, v);
        FILL_CHECK((*tag_st).Run());
        (*tag_st).Reset();
      }
      (*src_st).BindText(1, id).BindBlob(2, source);
      FILL_CHECK((*src_st).Run());
      (*src_st).Reset();
      (*sig_st).BindText(1, id).BindText(2, settings).BindText(3, "motiondb-fill");
      // Statements bind without copying: every bound value must outlive its Run.
      const std::string sig_blob = EncodeSignature(sig);
      const std::string feature_blob = EncodeFeatures(sig.features);
      const std::string major_key = MajorNameKey(sig);
      (*sig_st).BindBlob(4, sig_blob);
      FILL_CHECK((*sig_st).Run());
      (*sig_st).Reset();
      (*feat_st).BindText(1, settings).BindText(2, id).BindBlob(3, feature_blob);
      FILL_CHECK((*feat_st).Run());
      (*feat_st).Reset();
      const Cluster& major = sig.grouping.clusters.front();
      const std::string canonical_key = MajorCanonicalKey(sig);
      auto& m = *major_st;
      m.BindText(1, id).BindText(2, settings).BindText(3, major_key);
      m.BindInt(4, static_cast<std::int64_t>(major.joints.size()));
      m.BindDouble(5, major.energy).BindDouble(6, major.stddev);
      if (canonical_key.empty()) {
        m.BindNull(7);
      } else {
        m.BindText(7, canonical_key);
      }
      FILL_CHECK(m.Run());
      m.Reset();
      ++written;
    }
    FILL_CHECK(tx->Commit());
    if ((start / batch) % 20 == 19) {
      std::fprintf(stderr, "motiondb-fill: %lld clips\n", end);
    }
  }
  // Nothing to replay: an index built after this reads every signature.
  FILL_CHECK(db.Exec("DELETE FROM feature_changes"));
  FILL_CHECK(db.Exec("PRAGMA journal_mode = WAL"));  // what the daemon expects
  const auto t2 = std::chrono::steady_clock::now();
  const double fill_s = std::chrono::duration<double>(t2 - t1).count();
  std::printf(
      "{\"db\": \"%s\", \"written\": %lld, \"skipped_existing\": %lld, \"templates\": %zu, "
      "\"template_seconds\": %.2f, \"fill_seconds\": %.2f, \"clips_per_second\": %.0f, "
      "\"db_bytes\": %lld}\n",
      db_path.c_str(), written, skipped, templates.size(),
      std::chrono::duration<double>(t1 - t0).count(), fill_s, written / std::max(fill_s, 1e-9),
      static_cast<long long>(std::filesystem::file_size(db_path, ec)));
  return 0;
}

}  // namespace
}  // namespace motiondb

int main(int argc, char** argv) { return motiondb::Run(argc, argv); }
