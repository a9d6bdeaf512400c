// Computes the default-settings signature of every stored clip that lacks it, in the
// background. A library stored by an older motiondbd has signatures of an older version (the
// version is part of the settings key, engine/signature.h), and FindSimilar ranks only clips
// with a signature of the current default settings; without this, upgrading the daemon would
// make stored clips vanish from similarity results until re-uploaded.
//
// The pass starts when constructed and stops early (between clips) when destroyed. Each clip
// is analysed from its stored motion (GetClipData) and stored with PutSignature; on_stored is
// called after each page that stored something (the service invalidates its ranking cache).
// Thread-safe as the repository is; no state shared with callers but the callback.
#pragma once

#include <cstdint>
#include <functional>
#include <stop_token>
#include <thread>

#include "server/logging.h"
#include "storage/repository.h"

namespace motiondb::server {

class SignatureBackfill {
 public:
  // repo and log must outlive this object.
  SignatureBackfill(Repository& repo, Log& log, std::function<void()> on_stored);
  ~SignatureBackfill() = default;  // jthread: requests stop, then joins
  SignatureBackfill(const SignatureBackfill&) = delete;
  SignatureBackfill& operator=(const SignatureBackfill&) = delete;

 private:
  void Run(std::stop_token stop);

  Repository& repo_;
  Log& log_;
  std::function<void()> on_stored_;
  std::jthread thread_;  // last: starts after the members above are ready
};

}  // namespace motiondb::server
