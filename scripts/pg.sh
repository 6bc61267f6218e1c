#!/usr/bin/env bash
# A throwaway PostgreSQL server (Debian's `postgresql` package, scripts/setup.sh installs it) for
# the tests and scripts/replicas.sh: a fresh cluster in a temporary directory, run by an
# unprivileged user (`postgres` when invoked as root, else the caller), listening on 127.0.0.1
# only, password login (scram-sha-256) as role `reachmap`, password `reachmap`.
#
#   scripts/pg.sh start DIR PORT    initdb DIR if empty, start; prints the URL of database `postgres`
#   scripts/pg.sh stop DIR          fast shutdown (the data stays)
#   scripts/pg.sh watch DIR PORT PID
#                                   start, print the URL, stay until process PID ends, then stop
#                                   and delete DIR (the tests' server lives as long as they do)
set -euo pipefail

bin=""
for d in /usr/lib/postgresql/*/bin; do [ -x "$d/initdb" ] && bin="$d"; done
if [ -z "$bin" ]; then
  echo "pg.sh: no PostgreSQL server binaries under /usr/lib/postgresql/*/bin (run scripts/setup.sh)" >&2
  exit 1
fi

as_owner() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}

start() {
  local dir=$1 port=$2
  mkdir -p "$dir"
  if [ "$(id -u)" -eq 0 ]; then
    chown postgres: "$dir"
    # The server user must be able to reach DIR (a root-owned temporary parent is 0700).
    chmod o+x "$(dirname "$dir")"
  fi
  chmod 700 "$dir"
  if [ ! -f "$dir/PG_VERSION" ]; then
    local pw log
    pw=$(mktemp) log=$(mktemp)
    echo reachmap > "$pw"
    [ "$(id -u)" -eq 0 ] && chown postgres: "$pw" "$log"
    as_owner "$bin/initdb" -D "$dir" -U reachmap --pwfile="$pw" --auth=scram-sha-256 \
      -E UTF8 --locale=C.UTF-8 >"$log" 2>&1 || { cat "$log" >&2; rm -f "$pw" "$log"; exit 1; }
    rm -f "$pw" "$log"
  fi
  as_owner "$bin/pg_ctl" -D "$dir" -l "$dir/server.log" -w -t 30 \
    -o "-c listen_addresses=127.0.0.1 -p $port -k $dir -c fsync=off -c max_connections=200" \
    start >/dev/null
  echo "postgres://reachmap:reachmap@127.0.0.1:$port/postgres"
}

cmd=${1:-}
case "$cmd" in
  start) start "$2" "$3" ;;
  stop) as_owner "$bin/pg_ctl" -D "$2" -m fast -w stop >/dev/null ;;
  watch)
    dir=$2 port=$3 parent=$4
    start "$dir" "$port"
    exec >/dev/null 2>&1 </dev/null
    while kill -0 "$parent" 2>/dev/null; do sleep 1; done
    as_owner "$bin/pg_ctl" -D "$dir" -m immediate -w stop || true
    rm -rf "$dir"
    ;;
  *) echo "usage: pg.sh start DIR PORT | stop DIR | watch DIR PORT PID" >&2; exit 2 ;;
esac
