# Sourced by the load scripts (loadtest.sh, soak.sh, tileload.sh), run from the repository root:
# the binary, the scratch catalogue, the server on loopback and its wind cases, defined once.

# load_args SECS CONNS PORT [SECONDS [CONNECTIONS]]: a load run's $secs and $conns (the
# script's arguments, defaults SECS and CONNS), its server's $port, $threads (WRK_THREADS,
# default 2) and a scratch folder $work, removed on exit with the server (a script with more to
# stop sets its own EXIT trap).
load_args() {
  secs="${4:-$1}"
  conns="${5:-$2}"
  port="$3"
  threads="${WRK_THREADS:-2}"
  work="$(mktemp -d)"
  trap 'kill "${server_pid:-0}" 2>/dev/null || true; rm -rf "$work"' EXIT
}

# scratch_catalogue [PATH] NAME: the binary (as serve_bin PATH) and the shipped catalogue
# imported into $work/NAME.db; sets $bin and $db.
scratch_catalogue() {
  serve_bin "$1"
  db="$work/$2.db"
  import_catalogue "$db"
}

# serve_bin [PATH]: PATH when given, else the release binary, built; sets $bin.
serve_bin() {
  if [ -n "${1:-}" ]; then
    bin="$1"
  else
    cargo build --release --bin reachmap
    bin="${CARGO_TARGET_DIR:-target}/release/reachmap"
  fi
}

# import_catalogue DB: the shipped OurAirports catalogue into the scratch database DB.
import_catalogue() {
  "$bin" import ourairports data/ourairports/airports.csv.gz data/ourairports/runways.csv.gz \
    --db "$1" >/dev/null 2>&1
}

# write_sites_lua DB OUT: the wrk scripts' query positions {lat, lon, elevation} into OUT, every
# 11th site of DB with a known elevation (deterministic).
write_sites_lua() {
  {
    echo "return {"
    sqlite3 -separator ',' "$1" \
      "SELECT aim_lat_deg, aim_lon_deg, COALESCE(end1_elev_catalogue_m, end1_elev_dem_m)
         FROM sites WHERE COALESCE(end1_elev_catalogue_m, end1_elev_dem_m) IS NOT NULL
          AND rowid % 11 = 0" | sed 's/^/{/; s/$/},/'
    echo "}"
  } > "$2"
}

# start_server PORT DB LOG [API_KEY]: `reachmap serve` on 127.0.0.1:PORT over DB in the
# background (logs at warn into LOG, REACHMAP_API_KEY set when a key is given); sets $server_pid
# and returns once /readyz answers (fails if it does not within 20 s).
start_server() {
  env ${4:+REACHMAP_API_KEY="$4"} RUST_LOG=warn "$bin" serve --bind "127.0.0.1:$1" --db "$2" \
    >"$3" 2>&1 &
  server_pid=$!
  for _ in $(seq 1 100); do
    curl -sf "http://127.0.0.1:$1/readyz" >/dev/null 2>&1 && break
    sleep 0.2
  done
  curl -sf "http://127.0.0.1:$1/readyz" >/dev/null
}

# post_wind_case BASE API_KEY FROM_DEG KT: the constant wind case w<FROM_DEG>-<KT> (FROM_DEG
# degrees, KT knots at every altitude) on the server at BASE.
post_wind_case() {
  local mps
  mps=$(awk "BEGIN{print $4*1852/3600}")
  curl -sf -o /dev/null -X POST "$1/v1/wind-cases" \
    -H "Authorization: Bearer $2" -H "Content-Type: application/json" \
    -d "{\"id\":\"w$3-$4\",\"description\":\"constant $3/$4kt\",\"knots\":[{\"alt_m\":0,\"from_deg\":$3,\"speed_mps\":$mps}]}"
}
