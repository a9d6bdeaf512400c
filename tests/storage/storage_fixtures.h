// Hand-made clips and signatures for the storage tests, and a temporary directory that cleans
// up after itself. Built in code so the storage tests do not depend on the BVH reader or the
// analysis; the corpus tests use the real engine where it is available.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "engine/bvh_writer.h"
#include "engine/clip.h"
#include "engine/signature.h"
#include "storage/postgres/pg_connection.h"
#include "storage/postgres/postgres_repository.h"
#include "storage/sqlite/sqlite_handle.h"
#include "storage/sqlite/sqlite_repository.h"

namespace motiondb::testing {

class TempDir {
 public:
  TempDir() {
    std::string tmpl =
        (std::filesystem::temp_directory_path() / "motiondb-storage-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// The storage backends every repository test runs on.
enum class Backend { kSqlite, kPostgres };

inline const char* BackendName(Backend b) { return b == Backend::kSqlite ? "sqlite" : "postgres"; }

// The PostgreSQL server tests may use (a URI, from MOTIONDB_TEST_POSTGRES; scripts/
// with-postgres.sh starts one and sets it); "" when none.
inline std::string PostgresTestUri() {
  const char* uri = std::getenv("MOTIONDB_TEST_POSTGRES");
  return uri ? uri : "";
}

// One fresh, empty library on one backend, removed at destruction: a SQLite file in a
// temporary directory, or a schema of its own in the test PostgreSQL database (so tests never
// see each other's rows and need no CREATE DATABASE).
class TestLibrary {
 public:
  explicit TestLibrary(Backend backend) : backend_(backend) {
    if (backend_ == Backend::kSqlite) {
      locator_ = dir_.File("db.sqlite");
      return;
    }
    uri_ = PostgresTestUri();
    if (uri_.empty()) return;
    static std::atomic<int> counter{0};
    std::random_device rd;
    schema_ = "motiondb_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + "_" +
              std::to_string(rd() % 1000000);
    locator_ = uri_ + " schema " + schema_;
  }
  ~TestLibrary() {
    if (schema_.empty()) return;
    Result<PgConnection> c = PgConnection::Connect(uri_);
    if (!c.ok()) return;
    Result<PgResult> ddl = c->Exec("SELECT format('DROP SCHEMA IF EXISTS %I CASCADE', $1::text)",
                                   PgParams().Text(schema_));
    if (ddl.ok()) (void)c->Run(ddl->String(0, 0).c_str());
  }
  TestLibrary(const TestLibrary&) = delete;
  TestLibrary& operator=(const TestLibrary&) = delete;

  Backend backend() const { return backend_; }
  // False when this is the PostgreSQL variant and no server is configured: skip the test.
  bool available() const { return backend_ == Backend::kSqlite || !uri_.empty(); }
  const std::string& locator() const { return locator_; }
  const std::string& uri() const { return uri_; }
  const std::string& schema() const { return schema_; }
  const TempDir& dir() const { return dir_; }

  Result<std::unique_ptr<Repository>> Open(bool read_only = false, int connections = 4) const {
    if (backend_ == Backend::kSqlite) {
      SqliteOptions o;
      o.path = locator_;
      o.read_only = read_only;
      o.reader_connections = connections;
      return SqliteRepository::Open(o);
    }
    PostgresOptions o;
    o.uri = uri_;
    o.schema = schema_;
    o.read_only = read_only;
    o.connections = connections;
    return PostgresRepository::Open(o);
  }

  // Rows of a table, counted on a connection of its own, not through the repository. Table
  // names come from the tests' constant lists, never from input.
  std::int64_t CountRows(const std::string& table) const {
    if (backend_ == Backend::kSqlite) {
      Result<Database> db = Database::Open(locator_, SQLITE_OPEN_READONLY, 1000);
      if (!db.ok()) return -1;
      Result<Statement> st = db->Prepare("SELECT count(*) FROM " + table);
      if (!st.ok()) return -1;
      Result<bool> row = st->Step();
      return row.ok() && *row ? st->Int(0) : -1;
    }
    Result<PgConnection> c = Connect();
    if (!c.ok()) return -1;
    Result<PgResult> r = c->Exec("SELECT count(*) FROM " + table);
    return r.ok() ? r->Int(0, 0) : -1;
  }

  // PostgreSQL only: a connection whose search_path is this library's schema.
  Result<PgConnection> Connect() const {
    Result<PgConnection> c = PgConnection::Connect(uri_);
    if (!c.ok()) return c.status();
    Result<PgResult> r = c->Exec("SELECT set_config('search_path', quote_ident($1), false)",
                                 PgParams().Text(schema_));
    if (!r.ok()) return r.status();
    return c;
  }

 private:
  Backend backend_;
  TempDir dir_;
  std::string uri_;
  std::string schema_;
  std::string locator_;
};

#define MOTIONDB_REQUIRE_BACKEND(library)                                              \
  do {                                                                                 \
    if (!(library).available()) {                                                      \
      GTEST_SKIP() << "MOTIONDB_TEST_POSTGRES is not set: PostgreSQL variant skipped " \
                      "(scripts/with-postgres.sh starts a server and sets it)";        \
    }                                                                                  \
  } while (0)

// For INSTANTIATE_TEST_SUITE_P(..., ::testing::Values(Backend::kSqlite, Backend::kPostgres),
// BackendParamName).
inline std::string BackendParamName(const ::testing::TestParamInfo<Backend>& info) {
  return BackendName(info.param);
}

// A chain skeleton root -> j1 -> ... with `joints` joints named prefix+index, 6 channels on
// the root and 3 rotations elsewhere, an End Site on the last joint, and pseudo-random motion.
inline Clip MakeClip(int joints, int frames, unsigned seed, const std::string& prefix = "J") {
  Clip clip;
  int column = 0;
  for (int i = 0; i < joints; ++i) {
    Joint j;
    j.name = prefix + std::to_string(i);
    j.parent = i - 1;
    j.depth = i;
    j.offset = {0.5 * i, 10.0 + i, -0.25 * i};
    if (i == 0) {
      j.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition,
                    ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation};
    } else {
      j.channels = {ChannelType::kZrotation, ChannelType::kYrotation, ChannelType::kXrotation};
    }
    j.first_channel = column;
    column += static_cast<int>(j.channels.size());
    if (i == joints - 1) j.end_sites.push_back({0, 3.5, 0});
    clip.skeleton.joints.push_back(j);
  }
  clip.skeleton.channel_count = column;
  clip.motion.frames = frames;
  clip.motion.channels = column;
  clip.motion.frame_time = 1.0 / 120.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(-180.0, 180.0);
  clip.motion.values.resize(static_cast<std::size_t>(frames) * column);
  for (double& v : clip.motion.values) v = d(rng);
  return clip;
}

// The source a NewClip of `clip` must have (repository.h: the clip is what its source parses
// to, and GetClipData parses it again): `clip` written as BVH with the shortest text that reads
// back to every double exactly.
inline std::string SourceOf(const Clip& clip) {
  BvhWriteOptions exact;
  exact.significant_digits = 17;
  return WriteBvh(clip, exact);
}

// A MakeClip seed that also depends on `name`, so clips made with one seed under two names
// have different motion, hence different sources and ids.
inline unsigned NamedSeed(const std::string& name, unsigned seed) {
  return static_cast<unsigned>(std::hash<std::string>{}(name)) ^ (seed * 2654435761u);
}

// A consistent signature for `clip`: cluster 0 holds `major` (joint indices), the rest one
// minor cluster; EC and sigma as given; every other field filled with distinct values.
inline Signature MakeSignature(const Clip& clip, const std::vector<int>& major, double ec,
                               double sigma, unsigned seed = 1) {
  Signature s;
  const int n = static_cast<int>(clip.skeleton.joints.size());
  s.frames = clip.motion.frames;
  s.frame_time = clip.motion.frame_time;
  s.height = clip.skeleton.Height();
  s.mapping.rig = "generic";
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(0.0, 5.0);
  Cluster major_cluster, minor_cluster;
  major_cluster.energy = ec;
  major_cluster.stddev = sigma;
  minor_cluster.energy = ec / 10;
  minor_cluster.stddev = sigma / 10;
  s.grouping.cluster_of_joint.assign(n, 1);
  for (int j : major) s.grouping.cluster_of_joint[j] = 0;
  for (int j = 0; j < n; ++j) {
    const Joint& joint = clip.skeleton.joints[j];
    s.joint_names.push_back(joint.name);
    s.mapping.canonical.push_back(j % 4 == 3 ? "" : "canon_" + joint.name);
    JointEnergy e;
    e.depth = joint.depth;
    e.weight = s.height - joint.depth;
    e.per_axis = {d(rng), d(rng), d(rng)};
    e.energy = e.per_axis[0] + e.per_axis[1] + e.per_axis[2];
    s.joints.push_back(e);
    (s.grouping.cluster_of_joint[j] == 0 ? major_cluster : minor_cluster).joints.push_back(j);
    EditLimit l;
    l.lower = d(rng);
    l.upper = j == 0 ? std::numeric_limits<double>::infinity() : l.lower + d(rng);
    l.may_rise = l.upper - e.energy;
    l.may_fall = e.energy - l.lower;
    s.grouping.limits.push_back(l);
  }
  s.grouping.clusters.push_back(major_cluster);
  if (!minor_cluster.joints.empty()) s.grouping.clusters.push_back(minor_cluster);
  for (int i = 0; i < 63; ++i) s.features.push_back(d(rng));
  s.missing_slots = {"left_toe", "right_toe"};
  return s;
}

inline void ExpectSameClip(const Clip& a, const Clip& b) {
  ASSERT_EQ(a.skeleton.joints.size(), b.skeleton.joints.size());
  EXPECT_EQ(a.skeleton.channel_count, b.skeleton.channel_count);
  for (std::size_t i = 0; i < a.skeleton.joints.size(); ++i) {
    const Joint& x = a.skeleton.joints[i];
    const Joint& y = b.skeleton.joints[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.depth, y.depth);
    EXPECT_EQ(x.offset, y.offset);
    EXPECT_EQ(x.channels, y.channels);
    EXPECT_EQ(x.first_channel, y.first_channel);
    EXPECT_EQ(x.end_sites, y.end_sites);
  }
  EXPECT_EQ(a.motion.frames, b.motion.frames);
  EXPECT_EQ(a.motion.channels, b.motion.channels);
  EXPECT_EQ(a.motion.frame_time, b.motion.frame_time);
  ASSERT_EQ(a.motion.values.size(), b.motion.values.size());
  // Bit-exact: memcmp, so -0 and NaN payloads count too.
  EXPECT_EQ(0, std::memcmp(a.motion.values.data(), b.motion.values.data(),
                           a.motion.values.size() * sizeof(double)));
}

inline void ExpectSameSignature(const Signature& a, const Signature& b) {
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.normalization, b.normalization);
  EXPECT_EQ(a.requested_clusters, b.requested_clusters);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.frame_time, b.frame_time);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.joint_names, b.joint_names);
  EXPECT_EQ(a.mapping.rig, b.mapping.rig);
  EXPECT_EQ(a.mapping.canonical, b.mapping.canonical);
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_EQ(a.joints[i].depth, b.joints[i].depth);
    EXPECT_EQ(a.joints[i].weight, b.joints[i].weight);
    EXPECT_EQ(a.joints[i].energy, b.joints[i].energy);
    EXPECT_EQ(a.joints[i].per_axis, b.joints[i].per_axis);
  }
  EXPECT_EQ(a.grouping.cluster_of_joint, b.grouping.cluster_of_joint);
  ASSERT_EQ(a.grouping.clusters.size(), b.grouping.clusters.size());
  for (std::size_t i = 0; i < a.grouping.clusters.size(); ++i) {
    EXPECT_EQ(a.grouping.clusters[i].joints, b.grouping.clusters[i].joints);
    EXPECT_EQ(a.grouping.clusters[i].energy, b.grouping.clusters[i].energy);
    EXPECT_EQ(a.grouping.clusters[i].stddev, b.grouping.clusters[i].stddev);
  }
  ASSERT_EQ(a.grouping.limits.size(), b.grouping.limits.size());
  for (std::size_t i = 0; i < a.grouping.limits.size(); ++i) {
    EXPECT_EQ(a.grouping.limits[i].lower, b.grouping.limits[i].lower);
    EXPECT_EQ(a.grouping.limits[i].upper, b.grouping.limits[i].upper);
    EXPECT_EQ(a.grouping.limits[i].may_rise, b.grouping.limits[i].may_rise);
    EXPECT_EQ(a.grouping.limits[i].may_fall, b.grouping.limits[i].may_fall);
  }
  EXPECT_EQ(a.features, b.features);
  EXPECT_EQ(a.missing_slots, b.missing_slots);
}

}  // namespace motiondb::testing
