#include "search/similar_search.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <queue>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "engine/mirror.h"
#include "storage/candidate_store.h"

namespace motiondb::search {

namespace {

// Paper-criterion rows read for the verdict-first order: max(this, 2 * limit).
constexpr int kMinPaperCandidates = 50;
// Feature rows the scan path computes its scales from (LibraryScales spreads 512 evenly).
constexpr std::size_t kScanScaleSample = 512;
// How much further the index and the scan paths look when a filter left too few results.
constexpr std::size_t kFilterWiden = 4;

Status CancelledStatus() { return Unavailable("cancelled"); }

// The small library's answer: RankingIndex over all of it, the filter applied in rank order
// so that `limit` results come back whenever that many clips match.
Result<std::vector<SimilarResult>> RankExact(Repository& repo, const RankedLibrary& lib,
                                             const Signature& query, const std::string& query_id,
                                             const SimilarRequest& request) {
  std::optional<std::size_t> self;  // the query itself is not a result
  if (!query_id.empty()) {
    auto it = std::lower_bound(lib.ids.begin(), lib.ids.end(), query_id);
    if (it != lib.ids.end() && *it == query_id) {
      self = static_cast<std::size_t>(it - lib.ids.begin());
    } else {
      // ForEachSignature promises id order; fall back to a scan should that ever change.
      it = std::find(lib.ids.begin(), lib.ids.end(), query_id);
      if (it != lib.ids.end()) self = static_cast<std::size_t>(it - lib.ids.begin());
    }
  }
  // Ties in distance keep the index order, which is clip id order: answers are stable.
  std::vector<SimilarMatch> hits =
      RankSimilar(query, lib.signatures, lib.index, self, request.rule, request.order);
  std::vector<SimilarResult> out;
  for (SimilarMatch& h : hits) {
    if (out.size() >= static_cast<std::size_t>(request.limit)) break;
    const std::uint32_t tags = lib.tag_set[h.index];
    if (tags == RankedLibrary::kNoTags ||
        !request.filter.Matches(lib.tag_sets[tags], lib.derived[h.index])) {
      continue;
    }
    auto info = repo.GetClip(lib.ids[h.index]);
    if (!info.ok()) {
      if (info.status().code() == StatusCode::kNotFound) continue;  // deleted meanwhile
      return info.status();
    }
    out.push_back({std::move(info->info), std::move(h.comparison), false});
  }
  return out;
}

// ClipInfo and Compare of clips read from the repository (the scan path, and what the index's
// clip store lacks); nullopt where the clip is gone.
Result<std::vector<std::optional<SimilarResult>>> DescribeFromRepository(
    CandidateStore& repo, const Signature& query, std::span<const std::string> ids,
    const SignatureSettings& settings, SimilarityRule rule) {
  std::vector<std::optional<SimilarResult>> out(ids.size());
  if (ids.empty()) return out;
  auto clips = repo.GetClipsWithSignature(ids, settings);
  if (!clips.ok()) return clips.status();
  const CompareSide q = SideOf(query);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto& c = (*clips)[i];
    if (!c) continue;  // deleted meanwhile
    out[i] = SimilarResult{std::move(c->info), CompareSides(q, SideOf(c->signature), rule), false};
  }
  return out;
}

// A large library's answer: candidates from the index, scored by the approximate fused
// distance of their in-memory feature codes and filtered by the clip store; with the
// verdict-first order, the strictly similar set from the clip_major index joins them. The best
// few are re-ranked exactly from their feature rows (the index's feature file, else the
// repository); Compare runs only on the results returned, on the index's clip store (else on
// the signatures read from the repository): a stored query on a SQLite library reads nothing
// from the database.
Result<std::vector<SimilarResult>> RankByIndex(CandidateStore& repo, const AnnIndex& index,
                                               const Signature& query, const std::string& query_id,
                                               const SimilarRequest& request) {
  using Label = AnnIndex::Label;
  using Verdict = AnnIndex::FilterVerdict;
  const int limit = request.limit;
  const SimilarityRule rule = request.rule;
  const ResultOrder order = request.order;
  // The pool names indexed clips by label (no hex id strings until the answer); a clip the
  // index does not hold (only from the repository's paper rows) by its id.
  struct Pool {
    std::optional<Label> label;
    std::string id;           // when !label
    AnnIndex::ClipKey key{};  // the id's bytes: ties go in id order
    double fused = 0;         // approximate, then exact for the ones re-ranked
    bool paper = false;       // passes the paper criterion by the clip_major index
  };
  constexpr Label kNoLabel = std::numeric_limits<Label>::max();  // no clip has it
  const Label query_label =
      query_id.empty() ? kNoLabel : index.LabelOf(query_id).value_or(kNoLabel);
  // Candidates asked of the graph: AnnCandidates(limit) passing the filter (the embedding only
  // approximates the fused distance, the re-rank sorts them out). A filter that leaves too few
  // widens the search until enough pass or the graph is exhausted.
  const std::size_t want = AnnCandidates(static_cast<std::size_t>(limit));
  std::vector<Pool> pool;
  std::unordered_set<Label> seen;
  for (std::size_t k = want + 1;; k *= kFilterWiden) {
    pool.clear();
    seen.clear();
    const std::vector<AnnIndex::LabelHit> hits = index.SearchLabels(query.features, k);
    std::vector<Label> labels;
    labels.reserve(hits.size());
    for (const AnnIndex::LabelHit& h : hits) labels.push_back(h.label);
    const std::vector<Verdict> pass = index.FilterByLabel(labels, request.filter);
    for (std::size_t i = 0; i < hits.size(); ++i) {
      if (hits[i].label == query_label || pass[i] == Verdict::kFails) continue;
      seen.insert(hits[i].label);
      pool.push_back({hits[i].label, {}, {}, hits[i].approx, false});
    }
    if (pool.size() >= want || hits.size() < k || k >= index.size()) break;
  }
  if (order == ResultOrder::kVerdictFirst && rule == SimilarityRule::kJoints) {
    // The strictly similar set from the index (same major set by name, or by canonical name
    // across rigs, and |EC difference| within both spreads), nearest in EC first: bounded work
    // however many clips share the major set.
    const int take = std::max(kMinPaperCandidates, 2 * limit);
    std::vector<Label> paper_labels;
    std::unordered_set<Label> paper;
    std::vector<std::string> unindexed;  // not in the index: read exactly
    std::unordered_set<std::string> unindexed_seen;
    for (MajorMatch m : {MajorMatch::kNames, MajorMatch::kCanonical}) {
      if (index.has_paper_rows()) {
        auto found = index.PaperTopLabels(query, m, take);  // FindPaperSimilarTop, from memory
        if (!found.ok()) return found.status();
        for (Label l : *found) {
          if (l == query_label) continue;
          if (paper.insert(l).second) paper_labels.push_back(l);
        }
        continue;
      }
      // A backend without the clip_major reads (ForEachMajor): ask it.
      auto found = repo.FindPaperSimilarTop(query, m, take);
      if (!found.ok()) return found.status();
      for (PaperCandidate& c : *found) {
        if (c.id == query_id) continue;
        if (const std::optional<Label> l = index.LabelOf(c.id)) {
          if (paper.insert(*l).second) paper_labels.push_back(*l);
        } else if (unindexed_seen.insert(c.id).second) {
          unindexed.push_back(std::move(c.id));
        }
      }
    }
    {
      const std::vector<Verdict> pass = index.FilterByLabel(paper_labels, request.filter);
      std::size_t kept = 0;
      for (std::size_t i = 0; i < paper_labels.size(); ++i) {
        if (pass[i] != Verdict::kFails) paper_labels[kept++] = paper_labels[i];
      }
      paper_labels.resize(kept);
    }
    paper.clear();
    paper.insert(paper_labels.begin(), paper_labels.end());
    for (Pool& p : pool) p.paper = paper.count(*p.label) > 0;
    std::vector<Label> extra;  // paper candidates the graph search did not propose
    for (Label l : paper_labels) {
      if (!seen.count(l)) extra.push_back(l);
    }
    const std::vector<std::optional<double>> approx = index.ApproxByLabel(query.features, extra);
    for (std::size_t i = 0; i < extra.size(); ++i) {
      if (approx[i]) {
        pool.push_back({extra[i], {}, {}, *approx[i], true});
      } else {
        unindexed.push_back(index.IdOf(extra[i]));  // deleted meanwhile: the repository says
      }
    }
    if (!unindexed.empty()) {
      auto features = repo.GetFeatures(request.settings, unindexed);
      if (!features.ok()) return features.status();
      for (std::size_t i = 0; i < unindexed.size(); ++i) {
        if (!(*features)[i]) continue;  // deleted meanwhile
        Pool p{std::nullopt,
               std::move(unindexed[i]),
               {},
               FusedDistance(query.features, *(*features)[i], index.embedding().scales()),
               true};
        AnnIndex::ParseKey(p.id, p.key);
        pool.push_back(std::move(p));
      }
    }
  }
  {
    std::vector<Label> labels;
    for (const Pool& p : pool) {
      if (p.label) labels.push_back(*p.label);
    }
    const std::vector<AnnIndex::ClipKey> keys = index.KeysOf(labels);
    for (std::size_t i = 0, k = 0; i < pool.size(); ++i) {
      if (pool[i].label) pool[i].key = keys[k++];
    }
  }
  // The pool's own order (which candidates are re-ranked and described): the index's paper
  // criterion first for the verdict-first order, then the fused distance, ties by id. The
  // answer's order is SortResults'.
  auto by_rank = [](const Pool& a, const Pool& b) {
    if (a.paper != b.paper) return a.paper;
    return a.fused != b.fused ? a.fused < b.fused : a.key < b.key;
  };
  auto id_of = [&](const Pool& p) { return p.label ? index.IdOf(*p.label) : p.id; };
  // With the cardinality rule the index cannot answer the verdict: order the whole pool by it.
  const bool verdict_of_pool =
      order == ResultOrder::kVerdictFirst && rule == SimilarityRule::kCardinality;
  const std::size_t exact = AnnExact(static_cast<std::size_t>(limit));
  if (!verdict_of_pool && pool.size() > exact) {
    // Only which ones are re-ranked matters here (they are sorted after the re-rank).
    std::nth_element(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(exact), pool.end(),
                     by_rank);
    pool.resize(exact);
  }
  {
    // Exact re-rank: the fused distance with the scales frozen in the index, on the exact
    // feature rows the index keeps beside the database (one pread a clip); rows it lacks are
    // read from the repository (two B-tree lookups a clip).
    std::vector<Label> labels;
    for (const Pool& p : pool) labels.push_back(p.label.value_or(0));
    std::vector<std::optional<double>> exact_fused = index.ExactByLabel(query.features, labels);
    std::vector<std::string> missing;
    for (std::size_t i = 0; i < pool.size(); ++i) {
      if (!pool[i].label) exact_fused[i].reset();  // label 0 stood in: not this clip
      if (!exact_fused[i]) missing.push_back(id_of(pool[i]));
    }
    if (!missing.empty()) {
      auto features = repo.GetFeatures(request.settings, missing);
      if (!features.ok()) return features.status();
      for (std::size_t i = 0, m = 0; i < pool.size(); ++i) {
        if (exact_fused[i]) continue;
        const auto& f = (*features)[m++];
        if (f) exact_fused[i] = FusedDistance(query.features, *f, index.embedding().scales());
      }
    }
    std::vector<Pool> kept;
    for (std::size_t i = 0; i < pool.size(); ++i) {
      if (!exact_fused[i]) continue;  // deleted meanwhile
      pool[i].fused = *exact_fused[i];
      kept.push_back(std::move(pool[i]));
    }
    pool = std::move(kept);
  }
  std::sort(pool.begin(), pool.end(), by_rank);
  if (!verdict_of_pool && pool.size() > static_cast<std::size_t>(limit)) pool.resize(limit);
  // ClipInfo and Compare from the index's clip store; clips it lacks from the repository.
  std::vector<Label> result_labels;
  for (const Pool& p : pool) result_labels.push_back(p.label.value_or(0));
  std::vector<std::optional<AnnIndex::Described>> described =
      index.DescribeByLabel(query, result_labels, rule);
  std::vector<std::string> missing;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (!pool[i].label) described[i].reset();
    if (!described[i]) missing.push_back(id_of(pool[i]));
  }
  auto read = DescribeFromRepository(repo, query, missing, request.settings, rule);
  if (!read.ok()) return read.status();
  std::vector<SimilarResult> results;
  for (std::size_t i = 0, m = 0; i < pool.size(); ++i) {
    std::optional<SimilarResult> r;
    if (described[i]) {
      r = SimilarResult{std::move(described[i]->info), std::move(described[i]->comparison), false};
    } else {
      r = std::move((*read)[m++]);
    }
    // Clips the clip store could not judge (or unindexed ones) are filtered here.
    if (!r || !request.filter.Matches(r->info)) continue;
    r->comparison.distance = pool[i].fused;
    results.push_back(std::move(*r));
  }
  return results;
}

// A large library whose index is not ready yet: one pass over every feature row, the exact
// fused distance (scales from the first kScanScaleSample rows by id, a random sample as the
// ids are hashes), the best few kept in a heap and described from the repository. A filter
// that leaves fewer than `limit` of them passes again with a wider heap.
Result<std::vector<SimilarResult>> RankByScan(Repository& repo, CandidateStore& store,
                                              const Signature& query, const std::string& query_id,
                                              const SimilarRequest& request,
                                              const std::function<bool()>& cancelled) {
  std::vector<std::vector<double>> sample;
  bool sampled = false;
  Status s = repo.ForEachFeatures(request.settings, [&](const FeatureRow& row) -> Status {
    sample.emplace_back(row.features.begin(), row.features.end());
    if (sample.size() < kScanScaleSample) return Status::Ok();
    sampled = true;
    return Unavailable("sample complete");  // stops the scan
  });
  if (!s.ok() && !sampled) return s;
  const RankingScales scales = LibraryScales(sample);
  sample.clear();

  // The strictly similar set joins the candidates for the verdict-first order, as on the
  // index path.
  std::unordered_set<std::string> paper;
  if (request.order == ResultOrder::kVerdictFirst && request.rule == SimilarityRule::kJoints) {
    const int take = std::max(kMinPaperCandidates, 2 * request.limit);
    for (MajorMatch m : {MajorMatch::kNames, MajorMatch::kCanonical}) {
      auto found = store.FindPaperSimilarTop(query, m, take);
      if (!found.ok()) return found.status();
      for (const PaperCandidate& c : *found) {
        if (c.id != query_id) paper.insert(c.id);
      }
    }
  }
  const std::size_t limit = static_cast<std::size_t>(request.limit);
  for (std::size_t k = AnnExact(limit);; k *= kFilterWiden) {
    using Entry = std::pair<double, std::string>;  // fused, id: a max-heap keeps the k best
    std::priority_queue<Entry> heap;
    std::unordered_map<std::string, double> paper_fused;
    std::size_t rows = 0;
    Status scan = repo.ForEachFeatures(request.settings, [&](const FeatureRow& row) -> Status {
      if ((++rows & 4095) == 0 && cancelled && cancelled()) return CancelledStatus();
      if (row.clip_id == query_id) return Status::Ok();
      const double d = FusedDistance(query.features, row.features, scales);
      if (paper.count(row.clip_id)) paper_fused[row.clip_id] = d;
      if (heap.size() < k) {
        heap.emplace(d, row.clip_id);
      } else if (Entry e{d, row.clip_id}; e < heap.top()) {
        heap.pop();
        heap.push(std::move(e));
      }
      return Status::Ok();
    });
    if (!scan.ok()) return scan;
    const bool everything = heap.size() < k;
    std::vector<std::string> ids;
    std::vector<double> fused;
    std::unordered_set<std::string> in_heap;
    for (; !heap.empty(); heap.pop()) {
      in_heap.insert(heap.top().second);
      ids.push_back(heap.top().second);
      fused.push_back(heap.top().first);
    }
    for (const auto& [id, d] : paper_fused) {
      if (in_heap.count(id)) continue;
      ids.push_back(id);
      fused.push_back(d);
    }
    auto described = DescribeFromRepository(store, query, ids, request.settings, request.rule);
    if (!described.ok()) return described.status();
    std::vector<SimilarResult> results;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      std::optional<SimilarResult>& r = (*described)[i];
      if (!r || !request.filter.Matches(r->info)) continue;
      r->comparison.distance = fused[i];
      results.push_back(std::move(*r));
    }
    std::size_t near = 0;  // results from the heap, not only from the paper rows
    for (const SimilarResult& r : results) near += in_heap.count(r.info.id);
    if (near >= limit || everything) {
      std::sort(results.begin(), results.end(),
                [](const auto& a, const auto& b) { return a.info.id < b.info.id; });
      SortResults(request.order, results);  // ties in id order, as on the other paths
      if (results.size() > limit) results.resize(limit);
      return results;
    }
  }
}

// The query's signature: analysed from the given clip, or the stored clip's (from the index's
// memory when it holds it, else the repository's; computed when the clip has none for these
// settings).
Result<Signature> QuerySignature(Repository& repo, const AnnIndex* index,
                                 const SimilarRequest& request) {
  if (request.clip) return Analyze(*request.clip, request.analysis);
  if (index) {
    if (std::optional<Signature> s = index->QuerySignature(request.clip_id)) return *s;
  }
  auto sig = repo.GetSignature(request.clip_id, request.settings);
  if (sig.ok() || sig.status().code() != StatusCode::kNotFound) return sig;
  // The clip may be stored without a signature for these settings: compute it.
  auto clip = repo.GetClipData(request.clip_id);
  if (!clip.ok()) return clip.status();
  return Analyze(*clip, request.analysis);
}

Result<Signature> MirroredSignature(Repository& repo, const SimilarRequest& request) {
  Result<Clip> stored =
      request.clip ? Result<Clip>(InvalidArgument("unused")) : repo.GetClipData(request.clip_id);
  if (!request.clip && !stored.ok()) return stored.status();
  const Clip& clip = request.clip ? *request.clip : *stored;
  Result<Clip> mirror = MirrorClip(clip);
  if (!mirror.ok()) return mirror.status();
  return Analyze(*mirror, request.analysis);
}

bool Before(ResultOrder order, const SimilarResult& a, const SimilarResult& b) {
  if (order == ResultOrder::kVerdictFirst && a.comparison.similar != b.comparison.similar) {
    return a.comparison.similar;
  }
  return a.comparison.distance < b.comparison.distance;
}

}  // namespace

void SortResults(ResultOrder order, std::vector<SimilarResult>& results) {
  std::stable_sort(
      results.begin(), results.end(),
      [order](const SimilarResult& a, const SimilarResult& b) { return Before(order, a, b); });
}

Result<SimilarAnswer> FindSimilar(Repository& repo, RankingCache& cache,
                                  const SimilarRequest& request,
                                  const std::function<bool()>& cancelled) {
  if (request.limit < 1) return InvalidArgument("limit must be at least 1");
  if (request.clip == nullptr && request.clip_id.empty()) {
    return InvalidArgument("set clip_id or bvh");
  }
  Result<SearchPlan> plan = cache.Plan(repo, request.settings, cancelled);
  if (cancelled && cancelled()) return CancelledStatus();
  if (!plan.ok()) return plan.status();
  const std::string query_id = request.clip ? std::string() : request.clip_id;

  std::vector<Signature> queries;  // [0] the query, [1] its mirror
  {
    Result<Signature> q = QuerySignature(repo, plan->index.get(), request);
    if (!q.ok()) return q.status();
    queries.push_back(std::move(q).value());
  }
  if (request.mirrored) {
    Result<Signature> m = MirroredSignature(repo, request);
    if (!m.ok()) return m.status();
    queries.push_back(std::move(m).value());
  }

  std::shared_ptr<const RankedLibrary> library;
  if (plan->path == SearchPath::kExact) {
    auto got = cache.Get(repo, request.settings, cancelled);
    if (cancelled && cancelled()) return CancelledStatus();
    if (!got.ok()) return got.status();
    library = std::move(got).value();
  }
  SimilarAnswer answer;
  answer.path = plan->path;
  for (std::size_t q = 0; q < queries.size(); ++q) {
    Result<std::vector<SimilarResult>> found =
        plan->path == SearchPath::kExact ? RankExact(repo, *library, queries[q], query_id, request)
        : plan->path == SearchPath::kIndex
            ? RankByIndex(*repo.candidates(), *plan->index, queries[q], query_id, request)
            : RankByScan(repo, *repo.candidates(), queries[q], query_id, request, cancelled);
    if (!found.ok()) return found.status();
    for (SimilarResult& r : *found) {
      r.mirrored = q == 1;
      answer.results.push_back(std::move(r));
    }
  }
  SortResults(request.order, answer.results);
  if (request.mirrored) {
    // A clip found by both the query and its mirror keeps its better place.
    std::unordered_set<std::string> kept;
    std::vector<SimilarResult> merged;
    for (SimilarResult& r : answer.results) {
      if (kept.insert(r.info.id).second) merged.push_back(std::move(r));
    }
    answer.results = std::move(merged);
  }
  if (answer.results.size() > static_cast<std::size_t>(request.limit)) {
    answer.results.resize(request.limit);
  }
  return answer;
}

}  // namespace motiondb::search
