// A Repository that forwards every call to a real one, for tests that inject a fault into one
// or two methods (override them in a subclass): a slow scan, a missing capability.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

#include "storage/candidate_store.h"
#include "storage/repository.h"

namespace motiondb::search {

class ForwardingRepository : public Repository, public CandidateStore {
 public:
  // `r` must have a CandidateStore (SQLite and PostgreSQL do).
  explicit ForwardingRepository(Repository& r) : r_(r), c_(*r.candidates()) {}
  CandidateStore* candidates() override { return this; }
  Result<PutResult> PutClip(const NewClip& c, const CancelCheck& cancelled = {}) override {
    return r_.PutClip(c, cancelled);
  }
  Result<StoredClip> GetClip(std::string_view id) override { return r_.GetClip(id); }
  Result<Clip> GetClipData(std::string_view id) override { return r_.GetClipData(id); }
  Result<std::string> GetClipSource(std::string_view id) override { return r_.GetClipSource(id); }
  Result<std::string> ReadClipSource(std::string_view id, std::int64_t o, std::int64_t n) override {
    return r_.ReadClipSource(id, o, n);
  }
  Result<ClipPage> ListClips(const ListClipsRequest& q) override { return r_.ListClips(q); }
  Status DeleteClip(std::string_view id) override { return r_.DeleteClip(id); }
  Result<std::vector<ClipRef>> FindClipsByIdPrefix(std::string_view p, int n) override {
    return r_.FindClipsByIdPrefix(p, n);
  }
  Result<std::vector<ClipRef>> FindClipsByName(std::string_view name, int n) override {
    return r_.FindClipsByName(name, n);
  }
  Result<std::vector<ClipRef>> FindChildClips(std::string_view id, int n) override {
    return r_.FindChildClips(id, n);
  }
  Status PutSignature(std::string_view id, const Signature& s) override {
    return r_.PutSignature(id, s);
  }
  Result<Signature> GetSignature(std::string_view id, const SignatureSettings& s) override {
    return r_.GetSignature(id, s);
  }
  Result<std::vector<PaperCandidate>> FindPaperSimilar(const Signature& q, MajorMatch m) override {
    return r_.FindPaperSimilar(q, m);
  }
  Status ForEachFeatures(const SignatureSettings& s,
                         const std::function<Status(const FeatureRow&)>& fn) override {
    return r_.ForEachFeatures(s, fn);
  }
  Status ForEachSignature(
      const SignatureSettings& s,
      const std::function<Status(std::string_view, const Signature&)>& fn) override {
    return r_.ForEachSignature(s, fn);
  }
  Result<StoredSkeleton> GetSkeleton(std::string_view id) override { return r_.GetSkeleton(id); }
  Result<RepositoryStats> GetStats() override { return r_.GetStats(); }
  std::string DatabasePath() const override { return c_.DatabasePath(); }
  std::string LibraryId() const override { return c_.LibraryId(); }
  bool KeepsReplicaPositions() const override { return c_.KeepsReplicaPositions(); }
  Status RecordReplicaPosition(std::string_view replica, std::optional<std::int64_t> seq) override {
    return c_.RecordReplicaPosition(replica, seq);
  }
  Result<Pruned> PruneFeatureChanges(std::chrono::seconds stale_after) override {
    return c_.PruneFeatureChanges(stale_after);
  }
  Result<std::int64_t> CountSignatures(const SignatureSettings& s) override {
    return c_.CountSignatures(s);
  }
  Result<std::int64_t> ForEachFeaturesWithSeq(
      const SignatureSettings& s, const std::function<Status(const FeatureRow&)>& fn) override {
    return c_.ForEachFeaturesWithSeq(s, fn);
  }
  Result<FeatureChanges> FeatureChangesSince(const SignatureSettings& s, std::int64_t a) override {
    return c_.FeatureChangesSince(s, a);
  }
  Result<std::vector<std::optional<std::vector<double>>>> GetFeatures(
      const SignatureSettings& s, std::span<const std::string> ids) override {
    return c_.GetFeatures(s, ids);
  }
  Result<std::vector<std::optional<StoredClip>>> GetClipsWithSignature(
      std::span<const std::string> ids, const SignatureSettings& s) override {
    return c_.GetClipsWithSignature(ids, s);
  }
  Result<std::vector<PaperCandidate>> FindPaperSimilarTop(const Signature& q, MajorMatch m,
                                                          int limit) override {
    return c_.FindPaperSimilarTop(q, m, limit);
  }
  Status ForEachMajor(const SignatureSettings& s,
                      const std::function<Status(const MajorRow&)>& fn) override {
    return c_.ForEachMajor(s, fn);
  }
  Result<std::vector<std::optional<MajorRow>>> GetMajors(
      const SignatureSettings& s, std::span<const std::string> ids) override {
    return c_.GetMajors(s, ids);
  }
  Result<std::int64_t> CountSignaturesUpTo(const SignatureSettings& s,
                                           std::int64_t at_most) override {
    return c_.CountSignaturesUpTo(s, at_most);
  }
  std::vector<Result<PutResult>> PutClips(std::span<const NewClip> clips,
                                          const CancelCheck& cancelled = {}) override {
    return r_.PutClips(clips, cancelled);
  }
  Result<std::int64_t> Generation() override { return r_.Generation(); }
  Result<std::vector<Signature>> GetClipSignatures(std::string_view id) override {
    return r_.GetClipSignatures(id);
  }

 protected:
  Repository& r_;
  CandidateStore& c_;
};

// The index build's scan (ForEachFeaturesWithSeq) waits until Release(): the library stays
// "large, index not ready" for as long as the test needs.
class HeldBuild final : public ForwardingRepository {
 public:
  using ForwardingRepository::ForwardingRepository;
  Result<std::int64_t> ForEachFeaturesWithSeq(
      const SignatureSettings& s, const std::function<Status(const FeatureRow&)>& fn) override {
    while (!released_) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return c_.ForEachFeaturesWithSeq(s, fn);
  }
  void Release() { released_ = true; }

 private:
  std::atomic<bool> released_{false};
};

// Holds the change-log read (FeatureChangesSince: every catch-up, the one after a load from
// files among them) until Release.
class HeldCatchUp final : public ForwardingRepository {
 public:
  using ForwardingRepository::ForwardingRepository;
  Result<FeatureChanges> FeatureChangesSince(const SignatureSettings& s, std::int64_t a) override {
    while (!released_) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return c_.FeatureChangesSince(s, a);
  }
  void Release() { released_ = true; }

 private:
  std::atomic<bool> released_{false};
};

}  // namespace motiondb::search
