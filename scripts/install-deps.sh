#!/usr/bin/env bash
# Installs helitrack's build, test and figure dependencies from Debian's archive.
# Idempotent: does nothing (and needs no network) when every package is already present.
# Also the report's npm packages, into web/node_modules (npm ci from web/package-lock.json).
set -euo pipefail

packages=(
  g++ cmake ninja-build make pkg-config
  libeigen3-dev libyaml-cpp-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libdlib-dev libnlopt-cxx-dev libfftw3-dev libceres-dev
  python3 python3-matplotlib python3-numpy
  # Optional features, each found by CMake and skipped where absent: Open MPI (studies on a cluster), pybind11 and
  # the Python test and notebook tools (import helitrack), clang's libFuzzer (input fuzzing).
  libopenmpi-dev openmpi-bin
  pybind11-dev python3-dev python3-pytest python3-pandas jupyter-nbconvert python3-nbformat python3-ipykernel
  python3-pip python3-venv python3-setuptools python3-wheel
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
  # The report's browser test (docs/report.md): headless Chromium.
  chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# Node.js and npm for the report's JavaScript libraries: Debian's, unless a node with npm is already on PATH.
if ! command -v npm > /dev/null; then missing+=(nodejs npm); fi

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The report's JavaScript libraries (three, uPlot) and the browser test's driver (puppeteer-core), pinned by
# web/package-lock.json (docs/report.md): `npm ci` only when web/node_modules is missing or was installed from
# another lock file. --ignore-scripts: no package runs code at install time.
web="$(cd "$(dirname "$0")/../web" && pwd)"
stamp="$web/node_modules/.helitrack-lock-sha256"
lock_hash="$(sha256sum "$web/package-lock.json" | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$lock_hash" ]; then
  echo "install-deps: npm ci in web/ (node_modules missing or stale)"
  (cd "$web" && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error)
  echo "$lock_hash" > "$stamp"
fi
