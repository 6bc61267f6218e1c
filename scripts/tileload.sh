#!/usr/bin/env bash
# Tile load test with wrk on loopback, bounded in time.
#
#   ./scripts/tileload.sh [seconds=20] [connections=8]
#
# Builds the release binary, imports the shipped OurAirports catalogue into a scratch database,
# starts `reachmap serve` on 127.0.0.1:18090 (logs at warn), builds the c182/calm map with one
# tile request, then runs wrk twice over colour tiles (scripts/loadtest/tiles.lua): (1) distinct
# z11 tiles over Europe, each rendered on the solver threads (uncached), (2) 64 tiles served from
# the tile cache. Before them, scripts/loadtest/tile_serial.py asks the 64 z10 tiles around East
# Midlands one at a time, colour then Terrarium (uncached; not among the wrk runs' tiles) and sets each end-to-end time
# against the server's own wait, field and encode times (`Server-Timing`). Prints one RESULT line per run (tiles/s, p50/p90/p99) and the time of the
# first request, which builds the map. REACHMAP_BIN=path uses that binary instead of building one.
# Figures: docs/performance.md.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/lib/serve.sh
load_args 20 8 "${TILELOAD_PORT:-18090}" "$@"

scratch_catalogue "${REACHMAP_BIN:-}" tileload
start_server "$port" "$db" "$work/serve.log"
base="http://127.0.0.1:$port"
curl -s -o /dev/null -w 'first tile (builds the c182/calm map): %{http_code} in %{time_total} s\n' \
  --max-time 120 "$base/v1/tiles/c182/calm/8/127/83.png"
for format in png terrarium.png; do
  python3 scripts/loadtest/tile_serial.py "$base" 64 10 52.87 -1.1 "$format"
done
echo "wrk -t$threads -c$conns -d${secs}s on 127.0.0.1:$port"
for mode in uncached cached; do
  TILE_MODE="$mode" TILE_STRIDE="$threads" timeout $((secs + 30)) wrk -t"$threads" -c"$conns" -d"${secs}s" --timeout 10s \
    -s scripts/loadtest/tiles.lua "$base" | grep -E "RESULT|Socket errors" || true
done
kill -TERM "$server_pid"
wait "$server_pid"
echo "server exit: $?"
