#!/usr/bin/env bash
# The test command: sets up a fresh machine, then runs every Rust test, the reduced JSBSim
# validation subset and every fuzz target for FUZZ_SECONDS (default 20 here) each.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo test --all-targets
if [ -x tests/validation/ci.sh ]; then
  tests/validation/ci.sh
fi
FUZZ_SECONDS="${FUZZ_SECONDS:-20}" ./scripts/fuzz.sh
