#!/usr/bin/env bash
# The replica topology on loopback without Docker, and its measurements: PostgreSQL
# (scripts/pg.sh), two `reachmap serve` replicas, nginx in front (scripts/replicas-nginx.conf);
# visibility of writes across replicas, failover under load, throughput with one and two
# replicas. Figures: docs/performance.md. The same topology with Docker: docker/compose.yaml.
#
#   ./scripts/replicas.sh            # the full run: 100 writes, 30 s of load, wrk 10 s x 2
#   ./scripts/replicas.sh --quick    # the CI version (tests/replicas.rs runs it)
#   ./scripts/replicas.sh --help     # every option
#
# Uses the debug binary (target/debug/reachmap, built here if missing); --bin another.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ " $* " != *" --bin "* ]] && [ ! -x target/debug/reachmap ]; then
  cargo build --bin reachmap
fi
exec python3 scripts/replicas.py "$@"
