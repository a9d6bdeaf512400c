#include "server/signature_backfill.h"

#include <chrono>
#include <utility>

#include "engine/signature.h"
#include "storage/candidate_store.h"

namespace motiondb::server {

SignatureBackfill::SignatureBackfill(Repository& repo, Log& log, std::function<void()> on_stored)
    : repo_(repo),
      log_(log),
      on_stored_(std::move(on_stored)),
      thread_([this](std::stop_token stop) { Run(stop); }) {}

void SignatureBackfill::Run(std::stop_token stop) {
  const SignatureSettings settings;  // the current default: what FindSimilar ranks by
  auto stats = repo_.GetStats();
  if (!stats.ok() || stats->clips == 0) return;
  // A backend without a CandidateStore cannot count cheaply: walk the clips.
  CandidateStore* store = repo_.candidates();
  auto counted = store ? store->CountSignatures(settings)
                       : Result<std::int64_t>(FailedPrecondition("no count"));
  if (counted.ok() && *counted >= stats->clips) return;  // nothing to do: the usual start

  const auto start = std::chrono::steady_clock::now();
  std::int64_t stored = 0, failed = 0;
  ListClipsRequest request;
  request.page_size = 200;
  do {
    auto page = repo_.ListClips(request);
    if (!page.ok()) {
      log_.Error("signature_backfill", {{"error", page.status().message()}});
      return;
    }
    std::int64_t stored_in_page = 0;
    for (const ClipInfo& info : page->clips) {
      if (stop.stop_requested()) return;
      auto have = repo_.GetSignature(info.id, settings);
      if (have.ok() || have.status().code() != StatusCode::kNotFound) continue;
      auto clip = repo_.GetClipData(info.id);
      Result<Signature> signature = clip.ok() ? motiondb::Analyze(*clip, AnalysisOptions{})
                                              : Result<Signature>(clip.status());
      Status put = signature.ok() ? repo_.PutSignature(info.id, *signature) : signature.status();
      if (put.ok()) {
        ++stored_in_page;
      } else if (put.code() != StatusCode::kNotFound) {  // kNotFound: deleted meanwhile
        ++failed;
        log_.Warn("signature_backfill", {{"clip", info.id}, {"error", put.message()}});
      }
    }
    if (stored_in_page > 0 && on_stored_) on_stored_();
    stored += stored_in_page;
    request.page_token = page->next_page_token;
  } while (!request.page_token.empty());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  log_.Info(
      "signature_backfill",
      {{"settings", settings.Key()}, {"stored", stored}, {"failed", failed}, {"seconds", seconds}});
}

}  // namespace motiondb::server
