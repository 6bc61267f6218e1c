#!/usr/bin/env bash
# Reduced JSBSim validation for CI: the harness self-tests, three speed-policy flights (a fixed glide
# airspeed, one airspeed throughout, a reported schedule: jsbval.speeds --ci), then six flights from
# 800 m against the committed identified profile. Prints `validation: N passed, M failed` last;
# non-zero exit on failure.
# Binary: $REACHMAP_BIN, else ${CARGO_TARGET_DIR:-target}/debug/reachmap (`cargo build` output).
# Python: $PYTHON, else the repository's .venv (scripts/setup.sh creates it).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
PY="${PYTHON:-$ROOT/.venv/bin/python}"
"$PY" -m pytest -q -p no:cacheprovider "$ROOT/tests/validation/test_harness.py"
PYTHONPATH="$ROOT/tests/validation" "$PY" -m jsbval.speeds --ci
PYTHONPATH="$ROOT/tests/validation" exec "$PY" -m jsbval.ci
