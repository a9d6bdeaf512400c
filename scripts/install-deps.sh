#!/usr/bin/env bash
# Installs the Debian (bookworm) packages motiondb needs to build, test and run, where they are
# missing. Safe to run repeatedly; needs root (or sudo) only when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libsqlite3-dev sqlite3 libssl-dev openssl libzstd-dev
  libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-grpcio python3-protobuf
  clang libclang-rt-14-dev llvm
  libcairo2-dev libcpp-httplib-dev zlib1g-dev python3-yaml
  libhnswlib-dev
  libpq-dev postgresql nginx
  libfast-float-dev systemd
  # Highway: the SIMD lanes of the engine's rotation math (engine/rotation_simd.cc).
  libhwy-dev
  # liburing: a FindSimilar re-rank's feature rows in one io_uring submission
  # (search/batch_reader.h).
  liburing-dev
  # The web viewer (docs/web.md): three.js served by motiondbd; its browser tests run Debian's
  # chromium headless through chromedriver and python3-selenium.
  libjs-three chromium chromium-driver python3-selenium
  # scripts/tune_ranking.py (the offline ranking weight search) and its test.
  python3-numpy
)

# Optional extras, only for the tool checks (tests/tools: BVH imported into Blender and into
# three.js under Node; they skip when these are absent). Not installed by default, CI stays
# fast: `scripts/install-deps.sh --with-tools`. (node/npm may come from elsewhere: checked by
# command.)
OPTIONAL_PACKAGES=(blender)
if [ "${1:-}" = "--with-tools" ]; then
  PACKAGES+=("${OPTIONAL_PACKAGES[@]}")
  command -v node >/dev/null 2>&1 || PACKAGES+=(nodejs)
  command -v npm >/dev/null 2>&1 || PACKAGES+=(npm)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
