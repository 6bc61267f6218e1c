#!/usr/bin/env bash
# Load test of GET /v1/reach with wrk on loopback, bounded in time.
#
#   ./scripts/loadtest.sh [seconds=60] [connections=32]
#
# Builds the release binary (or uses REACHMAP_BIN, e.g. a binary built elsewhere), imports the shipped OurAirports catalogue into a scratch database,
# starts `reachmap serve` on 127.0.0.1:18080 (logs at warn), creates 24 constant-wind cases
# (8 directions x 5, 10, 20 kt) and waits until their glide tables are built, then runs wrk for the
# given time: (1) valid reach queries from positions around real catalogue sites, each with a
# random wind case or calm (the table-driven solver), (2) the same with 10 % malformed requests
# mixed in (which must all be 400/422), (3) valid queries with an ad-hoc random `wind=` (0-359
# degrees, 0-25 kt: the sigma-normalised tables) and (4) with an ad-hoc `wind_profile=` of three
# knots, one of 24 random profiles (each one's first query builds its glide table; skip both with
# ADHOC=0), then with SLOW=1 (5) run (1) again while two clients (each one keep-alive
# connection, the next request as soon as the last is answered) keep repeating
# the hardening review's adversarial queries (a 500 km exact ad-hoc-wind reach from 11 000 m, a 1° footprint from
# 11 000 m: refused for their cost) and (6) while two keep repeating slow queries within the work
# budget (5° footprints from 11 000 m, calm and 90/40 kt, on the solver threads). Prints one
# RESULT line per wrk run: throughput, p50/p90/p99 latency, and the counts by status class; and
# one SLOW line per slow client: answers by status and their mean time. Figures:
# docs/performance.md.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/lib/serve.sh
load_args 60 32 "${LOADTEST_PORT:-18080}" "$@"

scratch_catalogue "${REACHMAP_BIN:-}" loadtest
sites=$(sqlite3 "$db" "SELECT COUNT(*) FROM sites")
write_sites_lua "$db" "$work/sites.lua"
start_server "$port" "$db" "$work/serve.log" loadtest
cases=0
for from in 0 45 90 135 180 225 270 315; do
  for kt in 5 10 20; do
    post_wind_case "http://127.0.0.1:$port" loadtest "$from" "$kt"
    cases=$((cases + 1))
  done
done
aircraft_n=$(curl -sf "http://127.0.0.1:$port/v1/aircraft" | grep -o '"id"' | wc -l)
want=$(( (cases + 1) * aircraft_n ))
started=$(date +%s.%N)
for _ in $(seq 1 600); do
  have=$(curl -sf "http://127.0.0.1:$port/metrics" | awk '/^reachmap_glide_tables /{print $2}')
  [ "${have:-0}" -ge "$want" ] && break
  sleep 0.1
done
echo "glide tables: ${have:-0} of $want built in $(awk "BEGIN{printf \"%.1f\", $(date +%s.%N) - $started}") s"
echo "catalogue: $sites sites; wrk -t$threads -c$conns -d${secs}s on 127.0.0.1:$port"

base="http://127.0.0.1:$port"
adversarial=("/v1/reach?lat=40&lon=-86&alt_m=11000&heading_deg=0&aircraft=ask21&limit=100&radius_km=500&wind=90/40kt&exact=true&delay_s=600&roll_rate_deg_s=0.5"
  "/v1/footprint?lat=40&lon=-86&alt_m=11000&heading_deg=0&aircraft=ask21&step_deg=1")
in_budget=("/v1/footprint?lat=40&lon=-86&alt_m=11000&heading_deg=0&aircraft=ask21&step_deg=5"
  "/v1/footprint?lat=40&lon=-86&alt_m=11000&heading_deg=0&aircraft=ask21&step_deg=5&wind=90/40kt")
# One client repeating $1 on a keep-alive connection until $work/slow.on is removed; one line
# per answer into $2 (scripts/loadtest/slow_client.py).
slow_client() {
  python3 scripts/loadtest/slow_client.py "$base" "$1" "$2" "$work/slow.on"
}
runs=("case 0 -" "case 10 -")
[ "${ADHOC:-1}" = 1 ] && runs+=("adhoc 0 -" "profile 0 -")
[ "${SLOW:-0}" = 1 ] && runs+=("case 0 adversarial" "case 0 in_budget")
for run in "${runs[@]}"; do
  read -r mode pct slow <<<"$run"
  echo "--- wind: $mode; ${pct}% malformed; slow clients: $slow"
  pids=()
  if [ "$slow" != - ]; then
    touch "$work/slow.on"
    declare -n urls="$slow"
    for i in 0 1; do
      : >"$work/slow$i.txt"
      slow_client "${urls[$i]}" "$work/slow$i.txt" &
      pids+=($!)
    done
    sleep 1
  fi
  SITES_LUA="$work/sites.lua" MALFORMED_PCT="$pct" WIND_MODE="$mode" \
    timeout $((secs + 30)) wrk -t"$threads" -c"$conns" -d"${secs}s" --timeout 5s \
    -s scripts/loadtest/reach.lua "$base" | grep -E "RESULT|Socket errors" || true
  if [ "$slow" != - ]; then
    rm -f "$work/slow.on"
    wait "${pids[@]}"
    for i in 0 1; do
      awk -v q="${urls[$i]}" '{n[$1]++; t+=$2} END {printf "SLOW %s:", q; for (s in n) printf " %s x%d", s, n[s]; printf "; mean %.4f s\n", t/NR}' "$work/slow$i.txt"
    done
    unset -n urls
  fi
done
curl -s "http://127.0.0.1:$port/metrics" | grep -E '^reachmap_http_requests_total\{method="GET",route="/v1/reach"' || true
kill -TERM "$server_pid"
wait "$server_pid"
echo "server exit: $?"
