#!/usr/bin/env bash
# The README's main command: set up the machine, build the release binary, import the shipped
# OurAirports catalogue on first run (when the database has no sites), then serve it.
#
#   ./scripts/run.sh [reachmap serve flags...]     e.g. ./scripts/run.sh --bind 0.0.0.0:8080
#   ./scripts/run.sh --demo-fleet [serve flags...]  also flies 20 simulated aircraft over the East
#                                                   Midlands (reachmap fleet simulate) for an hour
#
# The database is REACHMAP_DB (default state/reachmap.db); configuration: README, "HTTP service".
# With --demo-fleet the address is REACHMAP_BIND (default 127.0.0.1:8080), and the write key the
# simulator needs is REACHMAP_API_KEY (a random one is made for this run when it is unset).
set -euo pipefail
cd "$(dirname "$0")/.."
demo=0
if [ "${1:-}" = "--demo-fleet" ]; then demo=1; shift; fi
./scripts/setup.sh
cargo build --release
bin=target/release/reachmap
if [ -n "${CARGO_TARGET_DIR:-}" ]; then bin="$CARGO_TARGET_DIR/release/reachmap"; fi
db="${REACHMAP_DB:-state/reachmap.db}"
sites=0
if [ -f "$db" ]; then
  sites=$(sqlite3 "$db" "SELECT COUNT(*) FROM sites" 2>/dev/null || echo 0)
fi
if [ "$sites" = "0" ]; then
  echo "run: importing the shipped OurAirports catalogue into $db (first run)"
  "$bin" import ourairports data/ourairports/airports.csv.gz data/ourairports/runways.csv.gz \
    --db "$db" --dem data/dem/reachmap.vrt
fi
# Terrain: the shipped DEM mosaic unless REACHMAP_DEM (or a --dem flag) names another.
export REACHMAP_DEM="${REACHMAP_DEM:-data/dem/reachmap.vrt}"
if [ "$demo" = 0 ]; then exec "$bin" serve --db "$db" "$@"; fi
export REACHMAP_API_KEY="${REACHMAP_API_KEY:-$(head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n')}"
addr="${REACHMAP_BIND:-127.0.0.1:8080}"
"$bin" serve --db "$db" --bind "$addr" "$@" &
server=$!
trap 'kill "$server" 2>/dev/null || true' EXIT
until curl -sf "http://$addr/readyz" >/dev/null; do
  kill -0 "$server" 2>/dev/null || exit 1
  sleep 0.5
done
echo "run: dashboard at http://$addr/ ; 20 simulated aircraft for ${REACHMAP_DEMO_SECONDS:-3600} s"
"$bin" fleet simulate --server "http://$addr" --vehicles 20 --duration-s "${REACHMAP_DEMO_SECONDS:-3600}" \
  --aircraft c182,ask21 &
wait "$server"
