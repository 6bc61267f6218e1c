#!/usr/bin/env bash
# Installs everything reachmap needs on a fresh Debian 12 machine (idempotent; quick when done).
# System: GDAL (DEM reading), SQLite, pkg-config, wrk (load tests), DejaVu fonts (PNG labels),
# PostgreSQL (the shared catalogue; tests start a throwaway server with scripts/pg.sh) and nginx
# (scripts/replicas.sh). Python venv: JSBSim and numpy
# for the validation harness, matplotlib for its plots, openapi-spec-validator for the OpenAPI test,
# pymavlink for the MAVLink bridge's vehicle peer (tests/mavlink.rs).
# Chromium, Node and puppeteer-core (tests/browser) for the cross-origin map-page test. Rust nightly and cargo-fuzz for scripts/fuzz.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
for pkg in libgdal-dev gdal-bin libsqlite3-dev sqlite3 pkg-config wrk fonts-dejavu-core chromium postgresql nginx; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
command -v npm >/dev/null 2>&1 || need_apt+=(nodejs npm)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing ${need_apt[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv"
  python3 -m venv .venv
fi
if ! .venv/bin/python -c "import jsbsim, numpy, matplotlib, pytest, openapi_spec_validator, pymavlink" >/dev/null 2>&1; then
  echo "setup: installing Python packages"
  .venv/bin/pip install -q -r tests/validation/requirements.txt
fi

if [ ! -d tests/browser/node_modules/puppeteer-core ]; then
  echo "setup: installing puppeteer-core (tests/browser)"
  (cd tests/browser && PUPPETEER_SKIP_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
fi

if ! rustup toolchain list | grep -q '^nightly'; then
  echo "setup: installing the nightly toolchain (cargo-fuzz)"
  rustup toolchain install nightly --profile minimal
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "setup: installing cargo-fuzz"
  cargo install cargo-fuzz --locked
fi
