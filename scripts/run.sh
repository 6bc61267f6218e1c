#!/usr/bin/env bash
# The README's main command: set up the machine, build the release binary, import the shipped
# OurAirports catalogue on first run (when the database has no sites), then serve it.
#
#   ./scripts/run.sh [reachmap serve flags...]     e.g. ./scripts/run.sh --bind 0.0.0.0:8080
#
# The database is REACHMAP_DB (default state/reachmap.db); configuration: README, "HTTP service".
set -euo pipefail
cd "$(dirname "$0")/.."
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
exec "$bin" serve --db "$db" "$@"
