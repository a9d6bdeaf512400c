// FindSimilar: the ranked list from the cached RankingIndex (small libraries) or from the
// candidate index re-ranked exactly (large ones), with the paper verdict per result.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_set>

#include "engine/ranking.h"
#include "engine/similarity.h"
#include "server/clip_handle.h"
#include "server/service_support.h"

namespace motiondb::server {

namespace {

// Paper-criterion rows read from the clip_major index for the verdict-first order.
constexpr int kMinPaperCandidates = 50;
// Candidates asked of the index: AnnCandidates(limit) (server/ann_index.h; the embedding only
// approximates the fused distance, the re-rank sorts them out). The pool is first ordered by
// the approximate fused distance of the index's feature codes; the best AnnExact(limit) have
// their stored features read and are re-ranked by the exact fused distance; only the `limit`
// returned are described.

// A large library's answer: candidates from the index, scored by the approximate fused
// distance of their in-memory feature codes; with the verdict-first order, the strictly
// similar set from the clip_major index joins them. The best few are re-ranked exactly from
// their feature rows (the index's feature file, else the repository); Compare runs only on the
// results returned, on the index's clip store (else on the signatures read from the
// repository): a stored query on a SQLite library reads nothing from the database.
grpc::Status AnswerFromCandidates(Repository& repo, const AnnIndex& index, const Signature& query,
                                  const std::string& query_id, const SignatureSettings& settings,
                                  SimilarityRule rule, ResultOrder order, int limit,
                                  v1::FindSimilarResponse* response) {
  using Label = AnnIndex::Label;
  // The pool names indexed clips by label (no hex id strings until the response); a clip the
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
  const std::size_t want = AnnCandidates(static_cast<std::size_t>(limit));
  std::vector<Pool> pool;
  std::unordered_set<Label> seen;
  for (const AnnIndex::LabelHit& h : index.SearchLabels(query.features, want + 1)) {
    if (h.label == query_label) continue;
    seen.insert(h.label);
    pool.push_back({h.label, {}, {}, h.approx, false});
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
        if (!found.ok()) return ToGrpcStatus(found.status());
        for (Label l : *found) {
          if (l == query_label) continue;
          if (paper.insert(l).second) paper_labels.push_back(l);
        }
        continue;
      }
      // A backend without the clip_major reads (ForEachMajor): ask it.
      auto found = repo.FindPaperSimilarTop(query, m, take);
      if (!found.ok()) return ToGrpcStatus(found.status());
      for (PaperCandidate& c : *found) {
        if (c.id == query_id) continue;
        if (const std::optional<Label> l = index.LabelOf(c.id)) {
          if (paper.insert(*l).second) paper_labels.push_back(*l);
        } else if (unindexed_seen.insert(c.id).second) {
          unindexed.push_back(std::move(c.id));
        }
      }
    }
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
      auto features = repo.GetFeatures(settings, unindexed);
      if (!features.ok()) return ToGrpcStatus(features.status());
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
  auto by_rank = [](const Pool& a, const Pool& b) {
    if (a.paper != b.paper) return a.paper;
    // NaN (only a row stored before the rule for numbers) sorts last: a strict weak order.
    const double fa = std::isnan(a.fused) ? HUGE_VAL : a.fused;
    const double fb = std::isnan(b.fused) ? HUGE_VAL : b.fused;
    return fa != fb ? fa < fb : a.key < b.key;
  };
  auto id_of = [&](const Pool& p) { return p.label ? index.IdOf(*p.label) : p.id; };
  std::sort(pool.begin(), pool.end(), by_rank);
  // With the cardinality rule the index cannot answer the verdict: order the whole pool by it.
  const bool verdict_of_pool =
      order == ResultOrder::kVerdictFirst && rule == SimilarityRule::kCardinality;
  const std::size_t exact = AnnExact(static_cast<std::size_t>(limit));
  if (!verdict_of_pool && pool.size() > exact) pool.resize(exact);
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
      auto features = repo.GetFeatures(settings, missing);
      if (!features.ok()) return ToGrpcStatus(features.status());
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
  if (!missing.empty()) {
    auto clips = repo.GetClipsWithSignature(missing, settings);
    if (!clips.ok()) return ToGrpcStatus(clips.status());
    const CompareSide q = SideOf(query);
    for (std::size_t i = 0, m = 0; i < pool.size(); ++i) {
      if (described[i]) continue;
      auto& c = (*clips)[m++];
      if (!c) continue;  // deleted meanwhile
      described[i] =
          AnnIndex::Described{std::move(c->info), CompareSides(q, SideOf(c->signature), rule)};
    }
  }
  struct Result1 {
    ClipInfo info;
    Comparison cmp;
  };
  std::vector<Result1> results;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (!described[i]) continue;  // deleted meanwhile
    if (!std::isfinite(pool[i].fused)) continue;  // no distance: not an answer (see below)
    Result1 r{std::move(described[i]->info), std::move(described[i]->comparison)};
    r.cmp.distance = pool[i].fused;
    results.push_back(std::move(r));
  }
  if (order == ResultOrder::kVerdictFirst) {
    // The reported verdict is Compare's; keep it first even where the index's criterion and
    // Compare's name matching disagree.
    std::stable_partition(results.begin(), results.end(),
                          [](const Result1& r) { return r.cmp.similar; });
  }
  if (results.size() > static_cast<std::size_t>(limit)) results.resize(limit);
  response->set_query(query_id);
  for (const Result1& res : results) {
    const Comparison& cmp = res.cmp;
    auto* r = response->add_results();
    ToProto(res.info, r->mutable_clip());
    r->set_similar(cmp.similar);
    r->set_delta_energy(cmp.delta_energy);
    r->set_distance(cmp.distance);
    r->set_mapping(cmp.mapping);
    for (const auto& u : cmp.unmatched_joints) r->add_unmatched_joints(u);
  }
  return grpc::Status::OK;
}

}  // namespace

grpc::Status MotionDbService::FindSimilar(Ctx* ctx, const v1::FindSimilarRequest* request,
                                          v1::FindSimilarResponse* response) {
  return Call("FindSimilar", ctx, [&]() -> grpc::Status {
    const int limit = request->limit() == 0 ? kDefaultSimilarLimit : request->limit();
    if (limit < 1 || limit > kMaxSimilarLimit) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       "limit must be 1.." + std::to_string(kMaxSimilarLimit));
    }
    auto rule = FromProto(request->rule());
    if (!rule.ok()) return ToGrpcStatus(rule.status());
    auto options = FromProto(request->settings());
    if (!options.ok()) return ToGrpcStatus(options.status());
    const SignatureSettings settings = SettingsOf(*options);

    ResultOrder order = ResultOrder::kDistance;  // UNSPECIFIED (0) and DISTANCE
    switch (request->order()) {
      case v1::SIMILAR_ORDER_UNSPECIFIED:
      case v1::SIMILAR_ORDER_DISTANCE:
        break;
      case v1::SIMILAR_ORDER_VERDICT_FIRST:
        order = ResultOrder::kVerdictFirst;
        break;
      default:
        return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                         "order must be UNSPECIFIED, DISTANCE or VERDICT_FIRST");
    }

    std::optional<Signature> query;
    std::string query_id;
    switch (request->query_case()) {
      case v1::FindSimilarRequest::kClipId: {
        auto ref = ResolveClipHandle(repo_, request->clip_id(), "clip_id");
        if (!ref.ok()) return ToGrpcStatus(ref.status());
        query_id = std::move(ref->id);
        break;
      }  // read below: from the candidate index's memory when it holds the clip
      case v1::FindSimilarRequest::kBvh: {
        auto clip = ReadBvh(request->bvh(), ReaderLimits());
        if (!clip.ok()) return ToGrpcStatus(clip.status());
        auto computed = motiondb::Analyze(*clip, *options);
        if (!computed.ok()) return ToGrpcStatus(computed.status());
        query = std::move(computed).value();
        break;
      }
      default:
        return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "set clip_id or bvh");
    }
    // A stored query clip's signature from the repository.
    auto read_query = [&]() -> grpc::Status {
      auto sig = repo_.GetSignature(query_id, settings);
      if (!sig.ok() && sig.status().code() == StatusCode::kNotFound) {
        // The clip may be stored without a signature for these settings: compute it.
        auto clip = repo_.GetClipData(query_id);
        if (!clip.ok()) return ToGrpcStatus(clip.status());
        auto computed = motiondb::Analyze(*clip, *options);
        if (!computed.ok()) return ToGrpcStatus(computed.status());
        query = std::move(computed).value();
      } else if (!sig.ok()) {
        return ToGrpcStatus(sig.status());
      } else {
        query = std::move(sig).value();
      }
      return grpc::Status::OK;
    };

    auto candidates = ranking_.Candidates(repo_, settings, [ctx] { return ctx->IsCancelled(); });
    if (ctx->IsCancelled()) return Cancelled(ctx);
    if (!candidates.ok()) return ToGrpcStatus(candidates.status());
    if (*candidates) {
      if (!query) query = (*candidates)->QuerySignature(query_id);
      if (!query) {
        grpc::Status read = read_query();
        if (!read.ok()) return read;
      }
      return AnswerFromCandidates(repo_, **candidates, *query, query_id, settings, *rule, order,
                                  limit, response);
    }
    if (!query) {
      grpc::Status read = read_query();
      if (!read.ok()) return read;
    }

    auto library = ranking_.Get(repo_, settings, [ctx] { return ctx->IsCancelled(); });
    if (ctx->IsCancelled()) return Cancelled(ctx);
    if (!library.ok()) return ToGrpcStatus(library.status());
    const RankedLibrary& lib = **library;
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
        RankSimilar(*query, lib.signatures, lib.index, self, *rule, order);
    if (hits.size() > static_cast<std::size_t>(limit)) hits.resize(limit);
    response->set_query(query_id);
    for (const SimilarMatch& h : hits) {
      // A clip without a finite distance (a row stored before the rule for numbers,
      // engine/numeric_limits.h) is no answer: NaN and infinity never leave the server.
      if (!std::isfinite(h.comparison.distance)) continue;
      const std::string& id = lib.ids[h.index];
      auto info = repo_.GetClip(id);
      if (!info.ok()) {
        if (info.status().code() == StatusCode::kNotFound) continue;  // deleted meanwhile
        return ToGrpcStatus(info.status());
      }
      const Comparison& cmp = h.comparison;
      auto* r = response->add_results();
      ToProto(info->info, r->mutable_clip());
      r->set_similar(cmp.similar);
      r->set_delta_energy(cmp.delta_energy);
      r->set_distance(cmp.distance);
      r->set_mapping(cmp.mapping);
      for (const auto& u : cmp.unmatched_joints) r->add_unmatched_joints(u);
    }
    return grpc::Status::OK;
  });
}

}  // namespace motiondb::server
