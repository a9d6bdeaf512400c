#!/usr/bin/env bash
# Large-clip ingest as a studio does it (BENCHMARKS.md "Ingest"): `motiondb upload FOLDER` of a
# folder of large clips into a new SQLite library on a real motiondbd on loopback. The folder
# holds COPIES distinct copies of each corpus large/ file (copy k has its first value shifted by
# k/1000, so every file is a new clip). Each daemon binary given is run ROUNDS times, the binaries
# alternating, each run on a fresh library; the same motiondb CLI uploads for all of them.
#
#   benchmarks/upload_folder.sh MOTIONDBD [MOTIONDBD ...]
# Environment: COPIES (default 300: 900 files, 2.57 GB), ROUNDS (default 3), CLI (the motiondb
# binary, default build-bench/bin/motiondb), MOTIONDB_CORPUS (default ../shared/corpus), JOBS
# and BATCH (motiondb upload --jobs and --batch, default its own 4 and 64).
# The copies are synced to disk and read into the page cache before the first run, so no run
# competes with their writeback.
# Prints per run: files, MB/s by wall clock, the daemon's CPU seconds (utime + stime from
# /proc/PID/stat) and the client's.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
corpus="${MOTIONDB_CORPUS:-$root/../shared/corpus}"
copies="${COPIES:-300}"
rounds="${ROUNDS:-3}"
cli="${CLI:-$root/build-bench/bin/motiondb}"
py=/usr/bin/python3
[ "$#" -ge 1 ] || { echo "usage: $0 MOTIONDBD [MOTIONDBD ...]" >&2; exit 2; }
[ -d "$corpus/large" ] || { echo "upload_folder: $corpus/large not found (corpus)" >&2; exit 1; }
out="$(mktemp -d /tmp/motiondb-upload-folder-XXXXXX)"
trap 'rm -rf "$out"' EXIT
mkdir "$out/clips"
"$py" - "$corpus/large" "$out/clips" "$copies" <<'PY'
import os, sys
src, dst, copies = sys.argv[1], sys.argv[2], int(sys.argv[3])
for name in sorted(os.listdir(src)):
    if not name.endswith(".bvh"):
        continue
    text = open(os.path.join(src, name), "rb").read()
    at = text.index(b"\n", text.index(b"Frame Time:")) + 1
    head, rows = text[:at], text[at:]
    end = rows.index(b"\n")
    values = rows[:end].split()
    for k in range(copies):
        first = repr(float(values[0]) + (k + 1) / 1000).encode()
        with open(os.path.join(dst, "%04d_%s" % (k, name)), "wb") as f:
            f.write(head + b" ".join([first] + values[1:]) + rows[end:])
PY
bytes=$(du -sb "$out/clips" | cut -f1)
files=$(find "$out/clips" -name "*.bvh" | wc -l)
sync  # the copies on disk, so that their writeback does not compete with the uploads
cat "$out/clips"/* > /dev/null  # in the page cache for every run alike
echo "== $files files, $((bytes / 1000000)) MB; load $(cut -d' ' -f1-3 /proc/loadavg)"
port=51180
cpu_of() { awk '{print $14 + $15}' "/proc/$1/stat"; }
for ((r = 1; r <= rounds; ++r)); do
  for daemon in "$@"; do
    lib="$out/lib"
    rm -rf "$lib" && mkdir "$lib"
    addr="127.0.0.1:$port"
    "$daemon" --db "$lib/l.sqlite" --listen "$addr" > "$lib/daemon.log" 2>&1 &
    pid=$!
    until "$cli" --server "$addr" health > /dev/null 2>&1; do sleep 0.02; done
    c0=$(cpu_of "$pid")
    t0=$(date +%s.%N)
    jobs=()
    [ -n "${JOBS:-}" ] && jobs=(--jobs "$JOBS")
    [ -n "${BATCH:-}" ] && jobs+=(--batch "$BATCH")
    /usr/bin/time -o "$lib/client" -f "%U %S" "$cli" --server "$addr" upload "$out/clips" \
      "${jobs[@]}" > "$lib/upload.log" 2>&1
    t1=$(date +%s.%N)
    c1=$(cpu_of "$pid")
    kill -TERM "$pid"
    wait "$pid" || true
    "$py" - "$daemon" "$bytes" "$t0" "$t1" "$c0" "$c1" "$lib/client" "$lib/upload.log" <<'PY'
import sys
daemon, size, t0, t1, c0, c1, client, log = sys.argv[1:]
wall = float(t1) - float(t0)
user, system = open(client).read().split()
summary = open(log).read().strip().splitlines()[-1]
hz = 100  # clock ticks of /proc/PID/stat
print("%s: %s; %.1f MB/s wall (%.2f s); daemon CPU %.2f s; client CPU %.2f s" % (
    daemon, summary, int(size) / wall / 1e6, wall, (float(c1) - float(c0)) / hz,
    float(user) + float(system)))
PY
    port=$((port + 1))
  done
done
