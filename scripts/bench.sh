#!/usr/bin/env bash
# Runs every benchmark the project keeps, in one command, and prints the figures:
#   Google Benchmark programs in benchmarks/ (release build in build-bench/), then three.js's
#   BVHLoader on the same large corpus files for comparison (needs node + npm; skipped if absent).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
corpus="${MOTIONDB_CORPUS:-$(cd .. && pwd)/shared/corpus}"
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DMOTIONDB_BUILD_BENCHMARKS=ON \
  -DMOTIONDB_BUILD_TESTS=OFF >/dev/null
cmake --build build-bench -j "$(nproc)"
echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(date -u +%F)"
for b in build-bench/bin/*_benchmark; do
  echo "== $b"
  MOTIONDB_CORPUS="$corpus" "$b" --benchmark_min_time=1 "$@"
done
if command -v node >/dev/null && command -v npm >/dev/null; then
  echo "== three.js BVHLoader (node $(node --version))"
  (cd benchmarks/threejs && { [ -d node_modules/three ] || npm install --no-audit --no-fund --silent; } \
    && node parse_bench.mjs "$corpus"/large/*.bvh)
else
  echo "== three.js comparison skipped: node/npm not installed"
fi
