#!/usr/bin/env bash
# Runs every benchmark the project keeps, in one command, and prints the figures
# (BENCHMARKS.md says what each one measures and holds the last results):
#   1. the Google Benchmark programs in benchmarks/ (release build in build-bench/);
#   2. three.js's BVHLoader on the large corpus files, right after our parser on the same files,
#      and the ratio per file (needs node + npm; skipped if absent);
#   3. ingest end to end through a real motiondbd on loopback (motiondb-bench upload): the whole
#      corpus with 1 and 4 streams, the large files repeated, and N synthetic small clips, with
#      the daemon's resident memory (start / peak / end) sampled over the whole ingest.
# Environment: MOTIONDB_CORPUS (corpus dir), BENCH_SMALL_CLIPS (synthetic clips, default
# 100000), BENCH_LARGE_REPEAT (copies of each large file, default 20), BENCH_MIN_TIME (Google
# Benchmark min time per benchmark in s, default 1), BENCH_ONLY=micro|threejs|ingest (one part).
# Extra arguments go to every Google Benchmark program (e.g. --benchmark_filter=blend).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
scripts/install-deps.sh
corpus="${MOTIONDB_CORPUS:-$(cd .. && pwd)/shared/corpus}"
small="${BENCH_SMALL_CLIPS:-100000}"
repeat="${BENCH_LARGE_REPEAT:-20}"
min_time="${BENCH_MIN_TIME:-1}"
only="${BENCH_ONLY:-}"
py=/usr/bin/python3
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DMOTIONDB_BUILD_BENCHMARKS=ON \
  -DMOTIONDB_BUILD_TESTS=OFF >/dev/null
cmake --build build-bench -j "$(nproc)"
out="$(mktemp -d /tmp/motiondb-bench-XXXXXX)"
echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
  "$(free -g | awk '/Mem:/{print $2}') GB RAM, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%F %H:%M UTC')"
echo "== results and logs in $out"

if [[ -z "$only" || "$only" == micro ]]; then
  for b in build-bench/bin/*_benchmark; do
    [[ "$(basename "$b")" == bvh_parse_benchmark ]] && continue  # with three.js below
    echo "== $b"
    MOTIONDB_CORPUS="$corpus" "$b" --benchmark_min_time="$min_time" "$@"
  done
fi

if [[ -z "$only" || "$only" == micro || "$only" == threejs ]]; then
  echo "== build-bench/bin/bvh_parse_benchmark"
  MOTIONDB_CORPUS="$corpus" build-bench/bin/bvh_parse_benchmark --benchmark_min_time="$min_time" \
    --benchmark_out="$out/parse.json" --benchmark_out_format=json "$@"
  if command -v node >/dev/null && command -v npm >/dev/null; then
    echo "== three.js BVHLoader (node $(node --version)), same files, right after"
    (cd benchmarks/threejs && { [ -d node_modules/three ] || npm install --no-audit --no-fund --silent; } \
      && node parse_bench.mjs "$corpus"/large/*.bvh) | tee "$out/threejs.jsonl"
    echo "== parse ratio (ours / three.js, MB/s; targets: >= 400 MB/s, >= 25x)"
    "$py" - "$out/parse.json" "$out/threejs.jsonl" <<'PY'
import json, sys
scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
ours = {b["name"].split("/", 1)[1]: b for b in json.load(open(sys.argv[1]))["benchmarks"]
        if b["name"].startswith("parse/")}
for line in open(sys.argv[2]):
    t = json.loads(line)
    o = ours.get(t["file"])
    if o is None: continue
    u = scale[o.get("time_unit", "ns")]
    cpu, wall = t["bytes"] / (o["cpu_time"] * u) / 1e6, t["bytes"] / (o["real_time"] * u) / 1e6
    print(f'{t["file"]:40s} CPU: ours {cpu:6.1f} MB/s, three.js {t["cpu_mb_per_s"]:5.1f} MB/s, '
          f'ratio {cpu / t["cpu_mb_per_s"]:5.1f}x | wall: ours {wall:6.1f}, three.js '
          f'{t["mb_per_s"]:5.1f}, ratio {wall / t["mb_per_s"]:5.1f}x')
PY
  else
    echo "== three.js comparison skipped: node/npm not installed"
  fi
fi

if [[ -z "$only" || "$only" == ingest ]]; then
  db="$out/ingest.sqlite"
  port=$(( 20000 + RANDOM % 20000 ))
  build-bench/bin/motiondbd --listen "127.0.0.1:$port" --db "$db" >"$out/motiondbd.log" 2>&1 &
  daemon=$!
  trap 'kill "$daemon" 2>/dev/null || true' EXIT
  cli=(build-bench/bin/motiondb --server "127.0.0.1:$port")
  bench=(build-bench/bin/motiondb-bench --server "127.0.0.1:$port")
  for _ in $(seq 100); do "${cli[@]}" stats >/dev/null 2>&1 && break; sleep 0.1; done
  rss() { awk '/VmRSS/{print $2}' "/proc/$daemon/status"; }
  start_rss=$(rss)
  (while kill -0 "$daemon" 2>/dev/null; do rss; sleep 0.5; done) >"$out/rss.txt" 2>/dev/null &
  sampler=$!
  echo "== ingest through motiondbd (127.0.0.1:$port, db $db), daemon RSS at start ${start_rss} kB"
  # One motiondb-bench upload run, with the daemon's CPU time over it (utime + stime): on a loaded
  # machine the wall-clock rate understates what the server does per CPU-second.
  cpu() { awk '{print $14 + $15}' "/proc/$daemon/stat"; }
  run() {
    local c0 c1 json
    c0=$(cpu); json=$("${bench[@]}" upload "$@" --json); c1=$(cpu)
    "$py" -c '
import json, sys
j = json.loads(sys.argv[1]); cpu = (float(sys.argv[3]) - float(sys.argv[2])) / 100.0
n, mb, st, cps, mbps = j["clips"], j["bytes"] / 1e6, j["streams"], j["clips_per_s"], j["mb_per_s"]
p50, p99, created, failed, b = j["p50_ms"], j["p99_ms"], j["created"], j["failed"], j["batch"]
print(f"{n} clips, {mb:.1f} MB, {st} streams, batch {b}: {cps:.0f} clips/s, {mbps:.1f} MB/s wall; "
      f"p50 {p50:.1f} ms, p99 {p99:.1f} ms; daemon CPU {cpu:.2f} s = {cpu * 1000 / n:.2f} ms/clip, "
      f"{mb / max(cpu, 1e-9):.1f} MB per CPU-second; created {created}, failed {failed}")' "$json" "$c0" "$c1"
  }
  echo "-- whole corpus, 1 stream"; run "$corpus" --streams 1 --name-prefix c1
  echo "-- whole corpus, new copies, 4 streams"; run "$corpus" --streams 4 --first-copy 1 --name-prefix c4
  # Large clips one per UploadClip call (--batch 1); small ones through UploadClips (--batch,
  # default 64 clips per call).
  echo "-- large/ files x $repeat distinct copies, 1 stream"
  run "$corpus/large" --streams 1 --repeat "$repeat" --first-copy 10 --name-prefix l1 --batch 1
  echo "-- large/ files x $repeat distinct copies, 4 streams"
  run "$corpus/large" --streams 4 --repeat "$repeat" --first-copy $(( 10 + repeat )) --name-prefix l4 \
    --batch 1
  from="$corpus/labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh"
  for s in 1 4 8; do
    n=$(( s == 8 ? small : small / 10 ))
    echo "-- $n synthetic small clips (first 30 frames of $(basename "$from")), $s stream(s)"
    run --synthetic "$n" --from "$from" --frames 30 --streams "$s" --first-copy $(( s * 1000000 )) \
      --name-prefix "s$s"
  done
  echo "-- $(( small / 10 )) synthetic small clips, 4 streams, one UploadClip call per clip (--batch 1)"
  run --synthetic $(( small / 10 )) --from "$from" --frames 30 --streams 4 --first-copy 5000000 \
    --name-prefix u4 --batch 1
  # Re-sent bytes: parse + analyze + the id lookup, nothing inserted (created 0).
  echo "-- the same $(( small / 10 )) small clips as the 4-stream run again, 4 streams (already stored)"
  run --synthetic $(( small / 10 )) --from "$from" --frames 30 --streams 4 --first-copy 4000000 \
    --name-prefix s4
  kill "$sampler" 2>/dev/null || true
  end_rss=$(rss)
  peak_rss=$(sort -n "$out/rss.txt" | tail -1)
  echo "== daemon RSS: start ${start_rss} kB, peak ${peak_rss} kB, end ${end_rss} kB;" \
    "database $(du -sm "$db"* | awk '{s+=$1} END {print s}') MB"
  kill -TERM "$daemon"; wait "$daemon" || true
  trap - EXIT
fi
