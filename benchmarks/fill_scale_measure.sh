#!/usr/bin/env bash
# Library-scale measurement (BENCHMARKS.md "Similarity at scale"): starts motiondbd on a
# database filled by motiondb-fill, times it to a SERVING health check and to the first
# FindSimilar answer (the candidate index loaded or built), runs motiondb bench-similar, and
# reads the daemon's RSS (VmRSS now, VmHWM peak) from /proc.
#   benchmarks/fill_scale_measure.sh BUILD_DIR DB [PORT] [SECONDS] [CONCURRENCY]
set -euo pipefail
BUILD=${1:?build dir}; DB=${2:?database}; PORT=${3:-50999}; SECS=${4:-20}; CONC=${5:-2}
BIN=$BUILD/bin
now() { date +%s.%N; }
t0=$(now)
"$BIN/motiondbd" --db "$DB" --listen "127.0.0.1:$PORT" --log-format json > "$DB.daemon.log" 2>&1 &
PID=$!
trap 'kill $PID 2>/dev/null || true' EXIT
until "$BIN/motiondb" --server "127.0.0.1:$PORT" health > /dev/null 2>&1; do sleep 0.02; done
t1=$(now)
ID=$("$BIN/motiondb" --server "127.0.0.1:$PORT" --json list --limit 1 2>/dev/null \
       | /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); c=d if isinstance(d,list) else d.get("clips",d); print(c[0]["id"])')
until "$BIN/motiondb" --server "127.0.0.1:$PORT" similar "$ID" --limit 10 > /dev/null 2>&1; do sleep 0.1; done
t2=$(now)
rss_ready=$(awk '/VmRSS/{print $2}' /proc/$PID/status)
echo "{\"startup_to_serving_s\": $(echo "$t1 - $t0" | bc), \"startup_to_first_similar_s\": $(echo "$t2 - $t0" | bc), \"rss_kb_after_first_similar\": $rss_ready}"
"$BIN/motiondb" --server "127.0.0.1:$PORT" --json bench-similar -c "$CONC" -t "$SECS" --warmup 2
echo "{\"rss_kb\": $(awk '/VmRSS/{print $2}' /proc/$PID/status), \"hwm_kb\": $(awk '/VmHWM/{print $2}' /proc/$PID/status)}"
kill -TERM $PID; wait $PID || true
trap - EXIT
