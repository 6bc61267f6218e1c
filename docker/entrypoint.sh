#!/bin/sh
# Container entrypoint: import the shipped OurAirports catalogue when the SQLite database has no
# sites (first start on an empty volume), then exec the server (PID 1 receives SIGTERM: graceful
# stop). On PostgreSQL (REACHMAP_DB=postgres://...), shared by replicas, only a container with
# REACHMAP_SEED_CATALOGUE=1 imports, at every start (an upsert by source id: the same rows again,
# one generation that the other replicas reload).
set -eu
import_shipped() {
  reachmap import ourairports data/ourairports/airports.csv.gz data/ourairports/runways.csv.gz \
    --db "$REACHMAP_DB" --dem data/dem/reachmap.vrt
}
case "$REACHMAP_DB" in
  postgres://*|postgresql://*)
    if [ "${REACHMAP_SEED_CATALOGUE:-0}" = "1" ]; then import_shipped; fi
    ;;
  *)
    sites=0
    if [ -f "$REACHMAP_DB" ]; then
      sites=$(sqlite3 "$REACHMAP_DB" "SELECT COUNT(*) FROM sites" 2>/dev/null || echo 0)
    fi
    if [ "$sites" = "0" ]; then import_shipped; fi
    ;;
esac
exec reachmap serve "$@"
