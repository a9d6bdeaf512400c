#!/usr/bin/env bash
# Builds motiondb and runs the whole test suite (unit and integration, against the real corpus
# in ../shared/corpus when present). Installs missing Debian packages first.
#   scripts/test.sh                 release-ish build in build/
#   MOTIONDB_SANITIZE=1 scripts/test.sh   the same under ASan + UBSan, in build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh

build=build
extra=()
if [ "${MOTIONDB_SANITIZE:-0}" = "1" ]; then
  build=build-asan
  extra+=(-DMOTIONDB_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug)
fi
jobs=$(nproc)
cmake -S . -B "$build" "${extra[@]}" >/dev/null
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600
# The PostgreSQL variants (storage suite, schema, copy round trip, replicas behind nginx) on a
# throw-away server: scripts/with-postgres.sh sets MOTIONDB_TEST_POSTGRES for them. ctest names
# parametrised tests "Suite.Test/postgres  # GetParam() = ...", hence the "( |$)".
scripts/with-postgres.sh ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600 \
  -R '/postgres( |$)|^Postgres|^LibraryCopy|^ReplicasTest'
