#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (-fsanitize=fuzzer,address,undefined) in build-fuzz/
# and runs each for a share of SECONDS (default 60 in total), seeded from the shared corpus
# (../shared/corpus, copied at run time into the build directory; never committed) and
# tests/data/bad/. Fails on any crash, leak, timeout or out-of-memory. See fuzz/README.md.
#   scripts/fuzz.sh [SECONDS]
#   MOTIONDB_FUZZ_BUILD=dir MOTIONDB_FUZZ_JOBS=2 scripts/fuzz.sh 3600
set -euo pipefail
cd "$(dirname "$0")/.."
total=${1:-60}
build=${MOTIONDB_FUZZ_BUILD:-build-fuzz}
jobs=${MOTIONDB_FUZZ_JOBS:-2}
corpus=${MOTIONDB_CORPUS_DIR:-$PWD/../shared/corpus}

# MOTIONDB_FUZZ_CONFIGURED=1: $build is already configured with clang, MOTIONDB_FUZZ=ON and the
# instrumentation (.ci/run shares its sanitizer build with the fuzzers this way).
if [ "${MOTIONDB_FUZZ_CONFIGURED:-0}" != 1 ]; then
  scripts/install-deps.sh
  CXX=${CXX:-clang++} cmake -S . -B "$build" -DMOTIONDB_FUZZ=ON -DMOTIONDB_BUILD_TESTS=OFF \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
    >/dev/null
fi
cmake --build "$build" -j "$jobs" --target bvh_reader_fuzzer request_fuzzer make_request_seeds

work="$build/fuzz-run"
rm -rf "$work"
mkdir -p "$work/bvh_seeds" "$work/request_seeds" "$work/preload" "$work/bvh_corpus" \
  "$work/request_corpus" "$work/artifacts"

# Seeds: short copies (8 frames, fuzz/shorten_seeds.py) of the corpus's labelled and variety
# clips, so every rig and number format is there without re-reading thousands of rows per
# input, plus the hand-made fixtures and the bad-input catalogue whole.
if [ -d "$corpus" ]; then
  find "$corpus/labelled" "$corpus/variety" -name '*.bvh' -print0 | sort -z |
    xargs -0 python3 fuzz/shorten_seeds.py "$work/bvh_seeds" 8 >/dev/null
else
  echo "fuzz.sh: corpus $corpus absent; seeding from tests/data only" >&2
fi
while IFS= read -r -d '' f; do
  cp "$f" "$work/bvh_seeds/$(echo "$f" | md5sum | cut -c1-12)_$(basename "$f")"
done < <(find tests/data/bvh tests/data/blend tests/data/energy tests/data/bad -name '*.bvh' -print0)
# Clips the request fuzzer stores at start-up (@0..@N): two Bandai clips with the same rig,
# one other rig, and the tiny hand-made blend pair.
if [ -d "$corpus/labelled/bandai-namco-1" ]; then
  cp "$corpus/labelled/bandai-namco-1/dataset-1_dash_musical_001.bvh" "$work/preload/0_a.bvh"
  cp "$corpus/labelled/bandai-namco-1/dataset-1_dash_giant_001.bvh" "$work/preload/1_b.bvh"
fi
cp tests/data/blend/hand_a.bvh "$work/preload/2_hand_a.bvh"
cp tests/data/blend/hand_b.bvh "$work/preload/3_hand_b.bvh"
cp tests/data/blend/hand_b_60fps.bvh "$work/preload/4_hand_b_60fps.bvh"
"$build/bin/make_request_seeds" "$work/request_seeds" "$work"/bvh_seeds/*.bvh >/dev/null

each=$((total / 2))
[ "$each" -ge 1 ] || each=1
status=0
run() {  # name corpus_dir seeds_dir extra-flags...
  local name=$1 cdir=$2 sdir=$3
  shift 3
  local log="$work/$name.log"
  local start=$SECONDS
  set +e
  MOTIONDB_FUZZ_PRELOAD_DIR="$PWD/$work/preload" \
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:symbolize=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$build/bin/$name" "$cdir" "$sdir" -max_total_time="$each" -rss_limit_mb=2048 \
    -timeout=30 -print_final_stats=1 -artifact_prefix="$work/artifacts/$name-" "$@" \
    >"$log" 2>&1
  local rc=$?
  set -e
  local execs rate
  execs=$(grep -m1 -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo '?')
  rate=$(grep -m1 -oE 'stat::average_exec_per_sec: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo '?')
  local cov
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1 || true)
  echo "fuzz.sh: $name: exit $rc, $execs execs, $rate exec/s, $((SECONDS - start)) s, $cov"
  if [ $rc -ne 0 ]; then
    echo "fuzz.sh: $name FAILED; last lines of $log:" >&2
    tail -40 "$log" >&2
    ls "$work/artifacts" >&2
    status=1
  fi
}
run bvh_reader_fuzzer "$work/bvh_corpus" "$work/bvh_seeds" -dict=fuzz/bvh.dict -max_len=65536
run request_fuzzer "$work/request_corpus" "$work/request_seeds" -max_len=131072
exit $status
