#!/usr/bin/env bash
# The speed-policy validation (docs/method.md §14.16, §14.17): flights at a fixed glide airspeed
# above best glide, flights flown on the schedule the CLI reports, and a c182 steady-turn sweep fed
# to `reachmap polar fit --turn-samples`; writes its block of docs/validation.md and
# data/validation/c182_turn_samples.csv, data/validation/c182-jsbsim-turns.toml.
# Binary: $REACHMAP_BIN, else ${CARGO_TARGET_DIR:-target}/debug/reachmap (run `cargo build` first).
# Python: $PYTHON, else the repository's .venv (scripts/setup.sh creates it).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
PY="${PYTHON:-$ROOT/.venv/bin/python}"
start=$(date +%s)
PYTHONPATH="$ROOT/tests/validation" "$PY" -m jsbval.speeds
echo "speeds.sh: $(( $(date +%s) - start )) s"
