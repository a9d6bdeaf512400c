// The candidate index behind FindSimilar on large libraries (search/ann_index.h,
// search/ranking_cache.h), on real parts: a SQLite file, synthetic clips drawn from the corpus
// as motiondb-fill draws them, and a real daemon with the index forced on small libraries
// (config ann_min_clips 1).
#include "search/ann_index.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <random>
#include <set>
#include <thread>

#include "benchmarks/fill_synthesis.h"
#include "engine/bvh_writer.h"
#include "engine/ranking.h"
#include "search/ranking_cache.h"
#include "server/server.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/search/forwarding_repository.h"
#include "tests/search/synthetic_library.h"
#include "tests/test_support.h"

namespace motiondb::search {
namespace {

using server::Daemon;
using server::Log;
using server::ServerConfig;

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("motiondb_ann_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::unique_ptr<Repository> OpenRepo(const fs::path& path) {
  SqliteOptions o;
  o.path = path.string();
  o.synchronous = SqliteSynchronous::kOff;  // test speed; durability is tested elsewhere
  auto repo = SqliteRepository::Open(o);
  EXPECT_TRUE(repo.ok()) << repo.status().ToString();
  return repo.ok() ? std::move(*repo) : nullptr;
}

struct Library {
  std::vector<std::string> ids;
  std::vector<std::vector<double>> features;
};
Library LoadAll(Repository& repo) {
  Library lib;
  Status s = repo.ForEachFeatures(SignatureSettings{}, [&](const FeatureRow& r) {
    lib.ids.push_back(r.clip_id);
    lib.features.emplace_back(r.features.begin(), r.features.end());
    return Status::Ok();
  });
  EXPECT_TRUE(s.ok()) << s.ToString();
  return lib;
}

// The index's answer as FindSimilar computes it (server/similarity_handler.cc): candidates
// scored by the approximate fused distance of the in-memory feature codes, the best
// k + max(5, k / 4) re-ranked by the exact fused distance of their stored features (with k
// alone, recall@10 drops from 0.997 to 0.980 on the 6,000 clips: the codes' rounding).
std::vector<std::string> AnnTop(const AnnIndex& index, Repository& repo, std::span<const double> q,
                                const std::string& self, std::size_t k) {
  std::vector<std::pair<double, std::string>> approx;
  for (auto& h : index.Search(q, AnnCandidates(k) + 1)) {
    if (h.id != self) approx.push_back({h.approx, h.id});
  }
  std::sort(approx.begin(), approx.end());
  approx.resize(std::min(approx.size(), AnnExact(k)));
  std::vector<std::string> ids;
  for (const auto& a : approx) ids.push_back(a.second);
  auto f = repo.candidates()->GetFeatures(SignatureSettings{}, ids);
  EXPECT_TRUE(f.ok());
  std::vector<std::pair<double, std::string>> scored;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if ((*f)[i]) scored.push_back({FusedDistance(q, *(*f)[i], index.embedding().scales()), ids[i]});
  }
  std::sort(scored.begin(), scored.end());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < std::min(k, scored.size()); ++i) out.push_back(scored[i].second);
  return out;
}

std::vector<std::string> ExactTop(const Library& lib, const RankingScales& scales,
                                  std::span<const double> q, const std::string& self,
                                  std::size_t k) {
  std::vector<std::pair<double, std::string>> scored;
  for (std::size_t i = 0; i < lib.ids.size(); ++i) {
    if (lib.ids[i] != self)
      scored.push_back({FusedDistance(q, lib.features[i], scales), lib.ids[i]});
  }
  std::partial_sort(scored.begin(), scored.begin() + std::min(k, scored.size()), scored.end());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < std::min(k, scored.size()); ++i) out.push_back(scored[i].second);
  return out;
}

double Recall(const std::vector<std::string>& got, const std::vector<std::string>& want) {
  const std::set<std::string> w(want.begin(), want.end());
  int hit = 0;
  for (const auto& g : got) hit += w.count(g);
  return want.empty() ? 1.0 : static_cast<double>(hit) / want.size();
}

// Recall@10 of the candidate path against the exact fused ranking, on 6,000 synthetic clips
// drawn like motiondb-fill's (long form: MOTIONDB_ANN_TEST_CLIPS=N); then the index follows an
// upload and a delete (CatchUp from the feature_changes log) and survives Save / Load.
TEST(AnnIndexTest, CandidatePathRecallAndIndexKeptCurrent) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto templates = Templates();
  ASSERT_GE(templates.size(), 100u);
  const fs::path dir = FreshDir("recall");
  auto repo = OpenRepo(dir / "db.sqlite");
  ASSERT_TRUE(repo);
  int n = 6000;
  if (const char* v = std::getenv("MOTIONDB_ANN_TEST_CLIPS")) n = std::max(100, std::atoi(v));
  FillSynthetic(*repo, templates, n, 7);
  const Library lib = LoadAll(*repo);
  ASSERT_EQ(lib.ids.size(), static_cast<std::size_t>(n));

  auto built = AnnIndex::Build(*repo->candidates(), SignatureSettings{}, AnnOptions{}, nullptr);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  AnnIndex& index = **built;
  EXPECT_EQ(index.size(), lib.ids.size());
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> pick(0, lib.ids.size() - 1);
  double recall = 0, rank1 = 0;
  const int queries = 200;
  for (int q = 0; q < queries; ++q) {
    const std::size_t i = pick(rng);
    const auto exact = ExactTop(lib, index.embedding().scales(), lib.features[i], lib.ids[i], 10);
    const auto ann = AnnTop(index, *repo, lib.features[i], lib.ids[i], 10);
    recall += Recall(ann, exact);
    rank1 += !ann.empty() && ann.front() == exact.front();
  }
  recall /= queries;
  rank1 /= queries;
  std::printf(
      "synthetic %d clips: recall@10 %.4f, rank-1 agreement %.4f (%zu candidates, feature codes, "
      "%zu re-ranked exactly)\n",
      n, recall, rank1, AnnCandidates(10), AnnExact(10));
  EXPECT_GE(recall, 0.95);
  EXPECT_GE(rank1, 0.97);

  // The paper criterion from memory gives FindPaperSimilarTop's answer, by name and by
  // canonical name.
  int paper_hits = 0;
  for (int q = 0; q < 50; ++q) {
    const std::size_t i = pick(rng);
    auto sig = repo->GetSignature(lib.ids[i], SignatureSettings{});
    ASSERT_TRUE(sig.ok()) << sig.status().ToString();
    for (MajorMatch m : {MajorMatch::kNames, MajorMatch::kCanonical}) {
      auto want = repo->candidates()->FindPaperSimilarTop(*sig, m, 50);
      auto got = index.PaperTop(*sig, m, 50);
      ASSERT_TRUE(want.ok() && got.ok());
      std::vector<std::string> want_ids;
      for (const auto& c : *want) want_ids.push_back(c.id);
      EXPECT_EQ(*got, want_ids) << "query " << lib.ids[i];
      auto labels = index.PaperTopLabels(*sig, m, 50);  // the same, by label
      ASSERT_TRUE(labels.ok());
      std::vector<std::string> label_ids;
      for (AnnIndex::Label l : *labels) label_ids.push_back(index.IdOf(l));
      EXPECT_EQ(label_ids, want_ids) << "query " << lib.ids[i];
      paper_hits += static_cast<int>(got->size());
    }
  }
  EXPECT_GT(paper_hits, 100);  // the criterion has neighbourhoods in this library

  // An upload: the new clip is found as its own nearest after CatchUp; a delete removes it.
  const std::vector<std::string> added = FillSynthetic(*repo, templates, 1, 99);
  ASSERT_EQ(added.size(), 1u);
  auto added_features = repo->candidates()->GetFeatures(SignatureSettings{}, added);
  ASSERT_TRUE(added_features.ok() && (*added_features)[0]);
  const std::vector<double> f = *(*added_features)[0];
  EXPECT_NE(index.Search(f, 1).front().id, added[0]);  // not yet caught up
  auto caught = index.CatchUp(*repo->candidates());
  ASSERT_TRUE(caught.ok()) << caught.status().ToString();
  EXPECT_EQ(*caught, 1u);
  EXPECT_EQ(index.Search(f, 1).front().id, added[0]);
  EXPECT_EQ(index.size(), lib.ids.size() + 1);
  ASSERT_TRUE(repo->DeleteClip(added[0]).ok());
  ASSERT_TRUE(repo->DeleteClip(lib.ids[0]).ok());
  caught = index.CatchUp(*repo->candidates());
  ASSERT_TRUE(caught.ok());
  EXPECT_EQ(*caught, 2u);
  EXPECT_EQ(index.size(), lib.ids.size() - 1);
  for (const auto& h : index.Search(f, 50)) EXPECT_NE(h.id, added[0]);
  for (const auto& h : index.Search(lib.features[0], 50)) EXPECT_NE(h.id, lib.ids[0]);
  {
    auto sig0 = repo->GetSignature(lib.ids[1], SignatureSettings{});
    ASSERT_TRUE(sig0.ok());
    auto want = repo->candidates()->FindPaperSimilarTop(*sig0, MajorMatch::kNames, 50);
    auto got = index.PaperTop(*sig0, MajorMatch::kNames, 50);
    ASSERT_TRUE(want.ok() && got.ok());
    std::vector<std::string> want_ids;
    for (const auto& c : *want) want_ids.push_back(c.id);
    EXPECT_EQ(*got, want_ids);  // the deleted clips are gone from both
  }

  // Save / Load: the same answers, the same coverage of the log; a later change is replayed.
  const std::string base = AnnIndex::BasePath((dir / "db.sqlite").string(), SignatureSettings{});
  ASSERT_TRUE(index.Save(base).ok());
  auto loaded = AnnIndex::Load(base, SignatureSettings{}, AnnOptions{});
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ((*loaded)->seq(), index.seq());
  EXPECT_EQ((*loaded)->size(), index.size());
  for (int q = 0; q < 20; ++q) {
    const std::size_t i = pick(rng);
    const auto a = index.Search(lib.features[i], 10), b = (*loaded)->Search(lib.features[i], 10);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].id, b[k].id);
  }
  // The feature codes: the approximate fused distance stays close to the exact one, survives
  // Save / Load bit for bit, and says nullopt for a clip the index does not hold.
  {
    const std::size_t a = 1 + pick(rng) % (lib.ids.size() - 1),
                      b = 1 + pick(rng) % (lib.ids.size() - 1);
    const std::vector<std::string> probe = {lib.ids[b], lib.ids[0], std::string(64, 'f')};
    const auto got = index.ApproxDistances(lib.features[a], probe);
    const auto again = (*loaded)->ApproxDistances(lib.features[a], probe);
    ASSERT_EQ(got.size(), 3u);
    ASSERT_TRUE(got[0].has_value());
    const double exact =
        FusedDistance(lib.features[a], lib.features[b], index.embedding().scales());
    EXPECT_NEAR(*got[0], exact, 0.05 * exact + 1e-9);
    EXPECT_EQ(again[0], got[0]);
    EXPECT_FALSE(got[1].has_value());  // deleted above
    EXPECT_FALSE(got[2].has_value());  // never stored
  }
  {
    // A .codes file of another index (here: truncated) is refused, so the caller rebuilds.
    const std::string codes = base + ".codes";
    const auto size = fs::file_size(codes);
    fs::copy_file(codes, codes + ".keep");
    fs::resize_file(codes, size - 1);
    EXPECT_EQ(AnnIndex::Load(base, SignatureSettings{}, AnnOptions{}).status().code(),
              StatusCode::kInvalidArgument);
    fs::remove(codes);
    EXPECT_EQ(AnnIndex::Load(base, SignatureSettings{}, AnnOptions{}).status().code(),
              StatusCode::kInvalidArgument);
    fs::rename(codes + ".keep", codes);
  }
  const std::vector<std::string> later = FillSynthetic(*repo, templates, 1, 123);
  auto later_f = repo->candidates()->GetFeatures(SignatureSettings{}, later);
  ASSERT_TRUE((*loaded)->CatchUp(*repo->candidates()).ok());
  EXPECT_EQ((*loaded)->Search(*(*later_f)[0], 1).front().id, later[0]);
  {
    // The loaded index read its paper rows at its first CatchUp, the later clip's included.
    auto sig = repo->GetSignature(later[0], SignatureSettings{});
    ASSERT_TRUE(sig.ok());
    auto want = repo->candidates()->FindPaperSimilarTop(*sig, MajorMatch::kNames, 50);
    auto got = (*loaded)->PaperTop(*sig, MajorMatch::kNames, 50);
    ASSERT_TRUE(want.ok() && got.ok());
    std::vector<std::string> want_ids;
    for (const auto& c : *want) want_ids.push_back(c.id);
    EXPECT_EQ(*got, want_ids);
    EXPECT_NE(std::find(got->begin(), got->end(), later[0]), got->end());
  }
  // Other settings' files are refused, so the caller rebuilds.
  SignatureSettings euler;
  euler.mode = EnergyMode::kEuler;
  EXPECT_EQ(AnnIndex::Load(base, euler, AnnOptions{}).status().code(),
            StatusCode::kInvalidArgument);
  fs::remove_all(dir);
}

// A backend without the clip_major reads (the optional part of CandidateStore): every
// call forwards to a real SQLite repository except ForEachMajor / GetMajors, which answer as
// CandidateStore's defaults do. The index still builds and catches up; PaperTop says
// kFailedPrecondition, so FindSimilar asks FindPaperSimilarTop instead.
class WithoutMajorRows final : public ForwardingRepository {
 public:
  using ForwardingRepository::ForwardingRepository;
  Status ForEachMajor(const SignatureSettings& s,
                      const std::function<Status(const MajorRow&)>& fn) override {
    return CandidateStore::ForEachMajor(s, fn);
  }
  Result<std::vector<std::optional<MajorRow>>> GetMajors(
      const SignatureSettings& s, std::span<const std::string> ids) override {
    return CandidateStore::GetMajors(s, ids);
  }
};

// Long form on a filled library's persisted index (BENCHMARKS.md "Similarity at scale"):
// MOTIONDB_ANN_RECALL_BASE=<db>.ann-<settings> (e.g. the 1M library's), optionally
// MOTIONDB_ANN_RECALL_QUERIES (default 20) and MOTIONDB_ANN_RECALL_EF (comma-separated ef_search
// values, default the AnnOptions one). The exact top 10 of each query is a scan of every
// feature row (~2 s a query at 1M); the candidate path is the handler's, by label.
TEST(AnnIndexTest, RecallOnAPersistedLibrary) {
  const char* base = std::getenv("MOTIONDB_ANN_RECALL_BASE");
  if (!base) GTEST_SKIP() << "set MOTIONDB_ANN_RECALL_BASE to measure a persisted library";
  int queries = 20;
  if (const char* v = std::getenv("MOTIONDB_ANN_RECALL_QUERIES")) queries = std::atoi(v);
  std::vector<int> efs;
  if (const char* v = std::getenv("MOTIONDB_ANN_RECALL_EF")) {
    for (std::string_view rest = v; !rest.empty();) {
      const std::size_t comma = rest.find(',');
      efs.push_back(std::atoi(std::string(rest.substr(0, comma)).c_str()));
      rest = comma == std::string_view::npos ? "" : rest.substr(comma + 1);
    }
  } else {
    efs.push_back(AnnOptions{}.ef_search);
  }
  using Label = AnnIndex::Label;
  std::vector<Label> query_labels;
  std::vector<std::vector<double>> query_features;
  std::vector<std::vector<Label>> exact_top;
  for (int ef : efs) {
    AnnOptions options;
    options.ef_search = ef;
    auto loaded = AnnIndex::Load(base, SignatureSettings{}, options);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    const AnnIndex& index = **loaded;
    ASSERT_TRUE(index.has_feature_rows());
    const std::size_t n = index.size();
    if (exact_top.empty()) {
      std::vector<Label> all(n);
      std::iota(all.begin(), all.end(), Label{0});
      std::mt19937 rng(5);
      std::uniform_int_distribution<Label> pick(0, static_cast<Label>(n - 1));
      for (int q = 0; q < queries; ++q) {
        const Label self = pick(rng);
        auto sig = index.QuerySignature(index.IdOf(self));
        ASSERT_TRUE(sig);
        const std::vector<std::optional<double>> d = index.ExactByLabel(sig->features, all);
        std::vector<std::pair<double, Label>> scored;
        for (Label l = 0; l < n; ++l) {
          if (l != self && d[l]) scored.push_back({*d[l], l});
        }
        std::partial_sort(scored.begin(), scored.begin() + 10, scored.end());
        std::vector<Label> top;
        for (int i = 0; i < 10; ++i) top.push_back(scored[i].second);
        query_labels.push_back(self);
        query_features.push_back(std::move(sig->features));
        exact_top.push_back(std::move(top));
      }
    }
    double recall = 0, rank1 = 0;
    for (std::size_t q = 0; q < query_labels.size(); ++q) {
      std::vector<std::pair<double, Label>> approx;
      for (const auto& h : index.SearchLabels(query_features[q], AnnCandidates(10) + 1)) {
        if (h.label != query_labels[q]) approx.push_back({h.approx, h.label});
      }
      std::sort(approx.begin(), approx.end());
      approx.resize(std::min(approx.size(), AnnExact(10)));
      std::vector<Label> labels;
      for (const auto& a : approx) labels.push_back(a.second);
      const auto d = index.ExactByLabel(query_features[q], labels);
      std::vector<std::pair<double, Label>> scored;
      for (std::size_t i = 0; i < labels.size(); ++i) {
        if (d[i]) scored.push_back({*d[i], labels[i]});
      }
      std::sort(scored.begin(), scored.end());
      const std::set<Label> want(exact_top[q].begin(), exact_top[q].end());
      int hit = 0;
      for (std::size_t i = 0; i < std::min<std::size_t>(10, scored.size()); ++i) {
        hit += want.count(scored[i].second);
      }
      recall += hit / 10.0;
      rank1 += !scored.empty() && scored.front().second == exact_top[q].front();
    }
    std::printf(
        "%s: %zu clips, %zu queries, ef_search %d, %zu candidates, %zu re-ranked: "
        "recall@10 %.4f, rank-1 agreement %.4f\n",
        base, n, query_labels.size(), ef, AnnCandidates(10), AnnExact(10),
        recall / query_labels.size(), rank1 / query_labels.size());
  }
}

std::vector<int> IntList(const char* v, std::vector<int> fallback) {
  if (!v) return fallback;
  std::vector<int> out;
  for (std::string_view rest = v; !rest.empty();) {
    const std::size_t comma = rest.find(',');
    out.push_back(std::atoi(std::string(rest.substr(0, comma)).c_str()));
    rest = comma == std::string_view::npos ? "" : rest.substr(comma + 1);
  }
  return out;
}

// Long form: what recall@10 costs, on a filled library (motiondb-fill) given by
// MOTIONDB_ANN_RECALL_DB. For each embedding size in MOTIONDB_ANN_RECALL_DIMS (default 40) the
// index is built in memory (its feature rows in a scratch file), then for each graph candidate
// count in MOTIONDB_ANN_RECALL_CANDIDATES (default 100) and each re-ranked count in
// MOTIONDB_ANN_RECALL_EXACT (default 15) the handler's steps (graph, approximate codes, exact
// re-rank of the best few) are scored against the exact fused top 10 of
// MOTIONDB_ANN_RECALL_QUERIES (default 50) stored clips.
TEST(AnnIndexTest, RecallAgainstCandidatesAndDims) {
  const char* db = std::getenv("MOTIONDB_ANN_RECALL_DB");
  if (!db) GTEST_SKIP() << "set MOTIONDB_ANN_RECALL_DB to a filled library to measure";
  const int queries = IntList(std::getenv("MOTIONDB_ANN_RECALL_QUERIES"), {50})[0];
  const std::vector<int> dims = IntList(std::getenv("MOTIONDB_ANN_RECALL_DIMS"), {40});
  const std::vector<int> candidates = IntList(std::getenv("MOTIONDB_ANN_RECALL_CANDIDATES"), {100});
  const std::vector<int> exacts = IntList(std::getenv("MOTIONDB_ANN_RECALL_EXACT"), {15});
  auto repo = OpenRepo(db);
  ASSERT_TRUE(repo);
  const fs::path dir = FreshDir("recall");
  using Label = AnnIndex::Label;
  for (int dim : dims) {
    AnnOptions options;
    options.dims = dim;
    const auto t0 = std::chrono::steady_clock::now();
    auto built = AnnIndex::Build(*repo->candidates(), SignatureSettings{}, options, nullptr,
                                 (dir / ("d" + std::to_string(dim))).string());
    ASSERT_TRUE(built.ok()) << built.status().ToString();
    const double build_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const AnnIndex& index = **built;
    const std::size_t n = index.size();
    std::vector<Label> all(n);
    std::iota(all.begin(), all.end(), Label{0});
    std::mt19937 rng(5);
    std::uniform_int_distribution<Label> pick(0, static_cast<Label>(n - 1));
    std::vector<Label> self;
    std::vector<std::vector<double>> features;
    std::vector<std::set<Label>> truth;
    for (int q = 0; q < queries; ++q) {
      const Label l = pick(rng);
      const std::vector<std::string> id = {index.IdOf(l)};
      auto f = repo->candidates()->GetFeatures(SignatureSettings{}, id);
      ASSERT_TRUE(f.ok() && (*f)[0]);
      const std::vector<std::optional<double>> d = index.ExactByLabel(*(*f)[0], all);
      std::vector<std::pair<double, Label>> scored;
      for (Label o = 0; o < n; ++o) {
        if (o != l && d[o]) scored.push_back({*d[o], o});
      }
      std::partial_sort(scored.begin(), scored.begin() + 10, scored.end());
      std::set<Label> top;
      for (int i = 0; i < 10; ++i) top.insert(scored[i].second);
      self.push_back(l);
      features.push_back(std::move(*(*f)[0]));
      truth.push_back(std::move(top));
    }
    for (int c : candidates) {
      for (int e : exacts) {
        double recall = 0;
        for (std::size_t q = 0; q < self.size(); ++q) {
          std::vector<std::pair<double, Label>> approx;
          for (const auto& h : index.SearchLabels(features[q], static_cast<std::size_t>(c) + 1)) {
            if (h.label != self[q]) approx.push_back({h.approx, h.label});
          }
          std::sort(approx.begin(), approx.end());
          approx.resize(std::min(approx.size(), static_cast<std::size_t>(e)));
          std::vector<Label> labels;
          for (const auto& a : approx) labels.push_back(a.second);
          const auto d = index.ExactByLabel(features[q], labels);
          std::vector<std::pair<double, Label>> scored;
          for (std::size_t i = 0; i < labels.size(); ++i) {
            if (d[i]) scored.push_back({*d[i], labels[i]});
          }
          std::sort(scored.begin(), scored.end());
          int hit = 0;
          for (std::size_t i = 0; i < std::min<std::size_t>(10, scored.size()); ++i) {
            hit += truth[q].count(scored[i].second);
          }
          recall += hit / 10.0;
        }
        std::printf(
            "recall %zu clips dims %d (built in %.1f s) candidates %d re-ranked %d: "
            "recall@10 %.4f over %zu queries\n",
            n, dim, build_s, c, e, recall / self.size(), self.size());
      }
    }
  }
  fs::remove_all(dir);
}

TEST(AnnIndexTest, BackendWithoutMajorRowsFallsBackToTheRepository) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto templates = Templates();
  const fs::path dir = FreshDir("nomajors");
  auto sqlite = OpenRepo(dir / "db.sqlite");
  ASSERT_TRUE(sqlite);
  WithoutMajorRows repo(*sqlite);
  const auto ids = FillSynthetic(repo, templates, 300, 5);
  auto built = AnnIndex::Build(repo, SignatureSettings{}, AnnOptions{}, nullptr);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  EXPECT_FALSE((*built)->has_paper_rows());
  auto sig = repo.GetSignature(ids[0], SignatureSettings{});
  ASSERT_TRUE(sig.ok());
  EXPECT_EQ((*built)->PaperTop(*sig, MajorMatch::kNames, 10).status().code(),
            StatusCode::kFailedPrecondition);
  FillSynthetic(repo, templates, 1, 55);
  auto caught = (*built)->CatchUp(repo);
  ASSERT_TRUE(caught.ok()) << caught.status().ToString();
  EXPECT_EQ(*caught, 1u);
  EXPECT_EQ((*built)->size(), 301u);
  fs::remove_all(dir);
}

// The cache builds the index once, persists it, and a new cache (a restarted daemon) loads the
// file instead of reading the signatures, then replays what changed meanwhile.
TEST(AnnIndexTest, RestartLoadsThePersistedIndexAndReplaysChanges) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto templates = Templates();
  const fs::path dir = FreshDir("restart");
  auto repo = OpenRepo(dir / "db.sqlite");
  ASSERT_TRUE(repo);
  const auto ids = FillSynthetic(*repo, templates, 500, 3);
  SearchOptions config;
  config.min_clips = 400;
  // Sanitizer builds take far longer than the default 1 s wait to build the index; this test checks
  // what is built and loaded, not how long a query waits.
  config.wait_ms = 10 * 60 * 1000;
  {
    RankingCache small(SearchOptions{});  // default threshold: 500 clips rank exactly
    auto c = small.Plan(*repo, SignatureSettings{}, nullptr);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->path, SearchPath::kExact);
    EXPECT_EQ(c->index, nullptr);
  }
  {
    RankingCache cache(config);
    cache.Warm(*repo);
    auto c = cache.Plan(*repo, SignatureSettings{}, nullptr);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_EQ(c->path, SearchPath::kIndex);
    ASSERT_NE(c->index, nullptr);
    EXPECT_EQ(c->index->size(), 500u);
    EXPECT_EQ(cache.ann_builds(), 1u);
    EXPECT_EQ(cache.ann_loads(), 0u);
  }
  ASSERT_TRUE(repo->DeleteClip(ids[0]).ok());  // while "the daemon is down"
  {
    RankingCache cache(config);
    auto c = cache.Plan(*repo, SignatureSettings{}, nullptr);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_EQ(c->path, SearchPath::kIndex);
    ASSERT_NE(c->index, nullptr);
    EXPECT_EQ(cache.ann_builds(), 0u);  // loaded, not rebuilt from the signatures
    EXPECT_EQ(cache.ann_loads(), 1u);
    EXPECT_EQ(c->index->size(), 499u);  // the delete was replayed
    // A change through the service's path: Invalidate, then the next query catches up.
    const auto more = FillSynthetic(*repo, templates, 1, 77);
    cache.Invalidate();
    c = cache.Plan(*repo, SignatureSettings{}, nullptr);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->index->size(), 500u);
  }
  fs::remove_all(dir);
}

// A query during a restart's load from files waits for it (load_wait_ms) instead of taking the
// scan path after wait_ms: at a million clips the load takes seconds, the scan longer.
TEST(AnnIndexTest, AQueryWaitsForALoadFromFilesButNotForABuild) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto templates = Templates();
  const fs::path dir = FreshDir("load-wait");
  auto repo = OpenRepo(dir / "db.sqlite");
  ASSERT_TRUE(repo);
  FillSynthetic(*repo, templates, 450, 9);
  SearchOptions config;
  config.min_clips = 400;
  config.wait_ms = 10 * 60 * 1000;
  {
    RankingCache cache(config);  // builds and saves the files
    cache.Warm(*repo);
    auto c = cache.Plan(*repo, SignatureSettings{}, nullptr);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_EQ(c->path, SearchPath::kIndex);
  }
  config.wait_ms = 0;  // a build would be answered by the scan at once
  for (const int load_wait_ms : {10 * 60 * 1000, 0}) {
    config.load_wait_ms = load_wait_ms;
    HeldCatchUp held(*repo);  // the load's catch-up waits until released
    RankingCache cache(config);
    cache.Warm(held);
    std::thread release([&held] {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      held.Release();
    });
    const auto t0 = std::chrono::steady_clock::now();
    auto c = cache.Plan(held, SignatureSettings{}, nullptr);
    const auto waited = std::chrono::steady_clock::now() - t0;
    release.join();
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(cache.ann_loads(), 1u);
    if (load_wait_ms > 0) {
      EXPECT_EQ(c->path, SearchPath::kIndex) << "waited for the load";
      EXPECT_GE(waited, std::chrono::milliseconds(250));
    } else {
      EXPECT_EQ(c->path, SearchPath::kScan) << "load_wait_ms 0: scanned meanwhile";
    }
  }
  fs::remove_all(dir);
}

// FindSimilar through a real daemon with the index forced on (ann_min_clips 1) over the
// whole corpus: near copies (resampled to 60 fps, trimmed 10 %) of Bandai clips uploaded later
// find their original first, and the CMU 01_01 pair ranks each other first, as on the exact path.
TEST(AnnIndexTest, DaemonOnTheIndexFindsNearCopiesAndTheCmuPairFirst) {
  MOTIONDB_REQUIRE_CORPUS();
  const fs::path dir = FreshDir("daemon");
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db = (dir / "db.sqlite").string();
  config.ann_min_clips = 1;
  Log log(std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>()),
          false);
  auto daemon = Daemon::Start(config, log);
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string((*daemon)->port()),
                                     grpc::InsecureChannelCredentials());
  auto stub = v1::MotionDb::NewStub(channel);
  auto upload = [&](const std::string& name, const std::string& bytes) {
    grpc::ClientContext ctx;
    v1::UploadClipResponse resp;
    auto w = stub->UploadClip(&ctx, &resp);
    v1::UploadClipRequest m;
    m.mutable_header()->set_name(name);
    w->Write(m);
    for (std::size_t off = 0; off < bytes.size(); off += 1 << 20) {
      m.set_chunk(bytes.substr(off, 1 << 20));
      w->Write(m);
    }
    w->WritesDone();
    const grpc::Status st = w->Finish();
    EXPECT_TRUE(st.ok()) << name << ": " << st.error_message();
    return resp.id();
  };
  // While the index is still being built the daemon answers from the scan path; UNAVAILABLE
  // would be retried (for up to 10 minutes: sanitizer builds are slow).
  auto first = [&](const std::string& id) {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(10);
    for (;;) {
      grpc::ClientContext ctx;
      v1::FindSimilarRequest req;
      req.set_clip_id(id);
      req.set_limit(5);
      req.set_order(v1::SIMILAR_ORDER_DISTANCE);
      v1::FindSimilarResponse resp;
      const grpc::Status st = stub->FindSimilar(&ctx, req, &resp);
      if (st.error_code() == grpc::StatusCode::UNAVAILABLE &&
          std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        continue;
      }
      EXPECT_TRUE(st.ok()) << st.error_message();
      return resp.results_size() ? resp.results(0).clip().id() : std::string();
    }
  };
  std::map<std::string, std::string> id_of;
  const auto files = testing::CorpusFiles();
  for (const fs::path& f : files)
    id_of[f.filename().string()] = upload(f.filename().string(), testing::ReadFile(f));
  const std::string cmu = id_of["cmu_01_01_fairmotion_120fps.bvh"];
  const std::string icl = id_of["cmu_iclone_001_01_playground.bvh"];
  ASSERT_FALSE(cmu.empty());
  ASSERT_FALSE(icl.empty());
  EXPECT_EQ(first(cmu), icl);  // builds the index (first query on a large-enough library)
  EXPECT_EQ(first(icl), cmu);

  // Near copies uploaded after the index exists: caught up from the log, found first.
  const auto bandai = testing::CorpusFiles("labelled/bandai-namco-1");
  int checked = 0, not_first = 0;
  std::vector<std::string> copies;
  for (std::size_t i = 0; i < bandai.size(); i += 9) {
    auto clip = ReadBvhFile(bandai[i]);
    ASSERT_TRUE(clip.ok());
    Clip trimmed = clip->Copy();
    const int cut = clip->motion.frames / 10;
    trimmed.motion.frames = clip->motion.frames - 2 * cut;
    const auto row = static_cast<std::ptrdiff_t>(clip->motion.channels);
    trimmed.motion.values.assign(clip->motion.values.begin() + cut * row,
                                 clip->motion.values.begin() + (clip->motion.frames - cut) * row);
    const std::string copy = upload("trimmed-" + bandai[i].filename().string(), WriteBvh(trimmed));
    copies.push_back(copy);
    ++checked;
    if (first(copy) != id_of[bandai[i].filename().string()]) {
      ++not_first;
      ADD_FAILURE() << "trimmed copy of " << bandai[i].filename() << " did not find it first";
    }
  }
  std::printf("index path: %d trimmed Bandai copies, %d not first\n", checked, not_first);
  // A deleted clip is no longer returned.
  {
    grpc::ClientContext ctx;
    v1::DeleteClipRequest req;
    req.set_id(icl);
    v1::DeleteClipResponse resp;
    ASSERT_TRUE(stub->DeleteClip(&ctx, req, &resp).ok());
  }
  EXPECT_NE(first(cmu), icl);
  daemon->reset();  // graceful stop: the changed index is saved beside the database
  EXPECT_TRUE(fs::exists(AnnIndex::BasePath(config.db, SignatureSettings{}) + ".meta"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace motiondb::search
