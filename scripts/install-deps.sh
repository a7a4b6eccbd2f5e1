#!/usr/bin/env bash
# Installs helitrack's build, test and figure dependencies from Debian's archive.
# Idempotent: does nothing (and needs no network) when every package is already present.
set -euo pipefail

packages=(
  g++ cmake ninja-build make pkg-config
  libeigen3-dev libyaml-cpp-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libdlib-dev libnlopt-cxx-dev libfftw3-dev
  python3 python3-matplotlib python3-numpy
  # Optional features, each found by CMake and skipped where absent: Open MPI (studies on a cluster), pybind11 and
  # the Python test and notebook tools (import helitrack), clang's libFuzzer (input fuzzing).
  libopenmpi-dev openmpi-bin
  pybind11-dev python3-dev python3-pytest python3-pandas jupyter-nbconvert python3-nbformat python3-ipykernel
  python3-pip python3-venv python3-setuptools python3-wheel
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
