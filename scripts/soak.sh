#!/usr/bin/env bash
# Soak test of `reachmap serve` on loopback: mixed load for a bounded time, RSS sampled throughout.
#
#   ./scripts/soak.sh [seconds=600] [connections=16]
#
# Builds the release binary, imports the shipped OurAirports catalogue into a scratch database,
# starts the server on 127.0.0.1:$SOAK_PORT (default 18090, logs at warn) with an API key,
# creates four constant-wind cases, then runs wrk with scripts/loadtest/soak.lua for the given time:
# reach with wind cases and ad-hoc winds, colour and Terrarium tiles, site PUT/DELETE and
# wind-case POST with the key, 10 % malformed requests. Samples the server's RSS every
# $SAMPLE_S seconds (default 10) into $SOAK_CSV (default target/soak-rss.csv: seconds,rss_kb) and
# fails if the RSS at the end exceeds the RSS after the first minute by more than 10 %.
# SOAK_BIN=path runs an already built binary instead of building the release one.
# Not part of CI (it takes ten minutes); figures in docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/lib/serve.sh
load_args 600 16 "${SOAK_PORT:-18090}" "$@"
sample_s="${SAMPLE_S:-10}"
target="${CARGO_TARGET_DIR:-target}"
csv="${SOAK_CSV:-$target/soak-rss.csv}"
key=soak
base="http://127.0.0.1:$port"
trap 'kill "${sampler_pid:-0}" "${server_pid:-0}" 2>/dev/null || true; rm -rf "$work"' EXIT

scratch_catalogue "${SOAK_BIN:-}" soak
sites=$(sqlite3 "$db" "SELECT COUNT(*) FROM sites")
write_sites_lua "$db" "$work/sites.lua"
start_server "$port" "$db" "$work/serve.log" "$key"
for spec in 0-10 90-10 180-20 270-20; do
  post_wind_case "$base" "$key" "${spec%-*}" "${spec#*-}"
done

rss_kb() { awk '/^VmRSS:/{print $2}' "/proc/$server_pid/status"; }
mkdir -p "$(dirname "$csv")"
echo "seconds,rss_kb" > "$csv"
start=$(date +%s)
(
  while kill -0 "$server_pid" 2>/dev/null; do
    echo "$(($(date +%s) - start)),$(rss_kb)" >> "$csv"
    sleep "$sample_s"
  done
) &
sampler_pid=$!
echo "soak: $sites sites; wrk -t$threads -c$conns -d${secs}s on $base; RSS every ${sample_s} s into $csv"
SITES_LUA="$work/sites.lua" API_KEY=$key \
  timeout $((secs + 60)) wrk -t"$threads" -c"$conns" -d"${secs}s" --timeout 10s \
  -s scripts/loadtest/soak.lua "$base" | grep -E "RESULT|Socket errors" || true
sleep "$sample_s"
kill "$sampler_pid" 2>/dev/null || true
wait "$sampler_pid" 2>/dev/null || true
curl -s "$base/metrics" | grep -E '^reachmap_(glide_tables|catalogue_sites|http_panics_total)' || true
kill -TERM "$server_pid"
wait "$server_pid" || true
echo "soak: server log lines with panic or error: $(grep -ciE "panic|error" "$work/serve.log" || true)"

# RSS after the first minute: the first sample at or after 60 s.
read -r t1 r1 < <(awk -F, 'NR > 1 && $1 >= 60 {print $1, $2; exit}' "$csv")
read -r tn rn < <(awk -F, 'NR > 1 && $2 != "" {t = $1; r = $2} END {print t, r}' "$csv")
growth=$(awk "BEGIN{printf \"%.1f\", ($rn - $r1) * 100 / $r1}")
echo "RSS: ${r1} kB at ${t1} s, ${rn} kB at ${tn} s (${growth} %); limit +10 %"
awk "BEGIN{exit !($rn <= 1.1 * $r1)}" || { echo "soak: FAILED: RSS grew more than 10 %"; exit 1; }
echo "soak: passed"
