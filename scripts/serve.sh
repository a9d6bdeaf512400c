#!/usr/bin/env bash
# Builds motiondb (installing missing Debian packages first) and starts motiondbd in the
# foreground on its embedded SQLite default, ready for uploads.
#   scripts/serve.sh [motiondbd flags...]      e.g. scripts/serve.sh --listen 127.0.0.1:6000
# Defaults: --listen 127.0.0.1:50051 --db ./motiondb.sqlite. Stop it with Ctrl-C (SIGINT).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc)" --target motiondbd motiondb
exec build/bin/motiondbd "$@"
