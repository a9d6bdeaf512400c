#!/usr/bin/env bash
# Runs a command with a throw-away PostgreSQL server: initdb into a temporary directory, start
# it on 127.0.0.1 at a free port (no other interface, Unix socket inside the directory), export
# MOTIONDB_TEST_POSTGRES=postgresql://motiondb@127.0.0.1:PORT/motiondb, run the command, then
# stop the server and delete the directory. The command's exit code is the script's.
#
#   scripts/with-postgres.sh ctest --test-dir build -L storage
#   scripts/with-postgres.sh build/bin/motiondbd --db '$MOTIONDB_TEST_POSTGRES'   (quote it)
#
# PostgreSQL refuses to run as root, so as root the server runs as user "nobody" (or
# $MOTIONDB_PG_USER); the command itself runs as the caller. Authentication is "trust" for
# the one role "motiondb", which is fine only because the server listens on loopback and lives
# for one command. Needs Debian's postgresql (scripts/install-deps.sh installs it).
set -euo pipefail

if [ $# -eq 0 ]; then
  echo "usage: $0 COMMAND [ARGS...]" >&2
  exit 2
fi

pgbin="${MOTIONDB_PG_BIN:-}"
if [ -z "$pgbin" ]; then
  for d in /usr/lib/postgresql/*/bin; do
    if [ -x "$d/initdb" ]; then pgbin="$d"; fi
  done
fi
if [ -z "$pgbin" ] || [ ! -x "$pgbin/initdb" ]; then
  echo "with-postgres: no initdb found (apt-get install postgresql, or set MOTIONDB_PG_BIN)" >&2
  exit 2
fi

dir="$(mktemp -d /tmp/motiondb-pg-XXXXXX)"
as_server=()
if [ "$(id -u)" -eq 0 ]; then
  user="${MOTIONDB_PG_USER:-nobody}"
  chown "$user" "$dir"
  as_server=(runuser -u "$user" --)
fi
chmod 700 "$dir"

cleanup() {
  if [ -f "$dir/data/postmaster.pid" ]; then
    (cd "$dir" && "${as_server[@]}" "$pgbin/pg_ctl" -D "$dir/data" -m fast -w stop >/dev/null 2>&1) || true
  fi
  rm -rf "$dir"
}
trap cleanup EXIT INT TERM

port="$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"

cd "$dir"
"${as_server[@]}" "$pgbin/initdb" -D "$dir/data" -U motiondb --auth=trust -E UTF8 --locale=C.UTF-8 \
  >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
# fsync stays on: tests that kill processes rely on committed data being durable as usual.
"${as_server[@]}" "$pgbin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
  -o "-c listen_addresses=127.0.0.1 -p $port -k $dir -c max_connections=200" start >/dev/null \
  || { cat "$dir/server.log" >&2; exit 1; }
"${as_server[@]}" "$pgbin/psql" -q -h "$dir" -p "$port" -U motiondb -d postgres \
  -c "CREATE DATABASE motiondb" >/dev/null
cd - >/dev/null

export MOTIONDB_TEST_POSTGRES="postgresql://motiondb@127.0.0.1:$port/motiondb"
echo "with-postgres: PostgreSQL $("$pgbin/postgres" --version | awk '{print $3}') at $MOTIONDB_TEST_POSTGRES" >&2
set +e
"$@"
rc=$?
set -e
exit $rc
