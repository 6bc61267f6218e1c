#!/usr/bin/env bash
# Fuzz reachmap's untrusted inputs with cargo-fuzz (libFuzzer), each target for a bounded time.
#
#   ./scripts/fuzz.sh [target ...]        (default: every target in fuzz/Cargo.toml)
#   FUZZ_SECONDS=600 ./scripts/fuzz.sh query
#
# FUZZ_SECONDS (default 60) is the time per target; 0 skips fuzzing. Builds the targets once with
# the nightly toolchain (scripts/setup.sh installs it and cargo-fuzz), then runs each from its
# committed seeds (fuzz/seeds/<target>, read only) plus the growing corpus of earlier runs
# (fuzz/corpus/<target>, not committed). Prints one FUZZ line per target (executions, corpus
# size, seconds) and fails if any target found a crash, a failed invariant or a hang; the input
# that did it is saved under fuzz/artifacts/<target>/ (reproduce: cargo +nightly fuzz run
# <target> <file>). Targets and their invariants: docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${FUZZ_SECONDS:-60}"
if [ "$secs" = 0 ]; then
  echo "fuzz: skipped (FUZZ_SECONDS=0)"
  exit 0
fi
# No sanitizer: the targets are safe Rust, and debug assertions with overflow checks (on in
# cargo-fuzz builds) plus the targets' own invariants are the oracle. 16 codegen units: a
# quicker build of the instrumented dependency tree.
flags=(--sanitizer none --codegen-units 16)
cd fuzz
if [ $# -gt 0 ]; then targets=("$@"); else mapfile -t targets < <(cargo +nightly fuzz list); fi
started=$(date +%s)
cargo +nightly fuzz build "${flags[@]}" >/dev/null
echo "fuzz: built ${#targets[@]} targets in $(($(date +%s) - started)) s; ${secs} s each"
failed=()
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  log="artifacts/$t/last-run.log"
  rc=0
  cargo +nightly fuzz run "${flags[@]}" "$t" "$PWD/corpus/$t" "$PWD/seeds/$t" -- \
    -max_total_time="$secs" -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \
    >"$log" 2>&1 || rc=$?
  execs=$(awk '/stat::number_of_executed_units/{print $NF}' "$log" | tail -1)
  cps=$(awk '/stat::average_exec_per_sec/{print $NF}' "$log" | tail -1)
  echo "FUZZ target=$t seconds=$secs executions=${execs:-?} execs_per_s=${cps:-?} corpus=$(find "corpus/$t" -type f | wc -l) rc=$rc"
  if [ "$rc" -ne 0 ]; then
    failed+=("$t")
    grep -E "panicked at|==ERROR|ALARM|Test unit written" "$log" | head -5 || tail -20 "$log"
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]} (logs and inputs in fuzz/artifacts/)"
  exit 1
fi
echo "fuzz: no crashes in $(($(date +%s) - started)) s"
