#!/usr/bin/env bash
# Installs the Debian packages boundcheck builds and runs with, and only those
# that are missing. Safe to run repeatedly; needs root (or sudo) for apt-get.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  ninja-build            # the build tool of a fresh build folder (scripts/test.sh, scripts/fuzz.sh)
  libeigen3-dev          # Eigen 3.4
  libboost-dev           # Boost.Math (header-only parts: distributions, roots, quadrature)
  libnlopt-cxx-dev       # NLopt 2.7, C++ API
  catch2                 # Catch2 2.13 (v2 single header + catch_discover_tests)
  libfmt-dev             # fmt 9
  libcli11-dev           # CLI11
  libtomlplusplus-dev    # toml++
  nlohmann-json3-dev     # nlohmann-json
  librandom123-dev       # Random123 (Philox counter-based generator)
  gnuplot-nox            # figures (SVG terminal)
  clang libclang-rt-14-dev   # libFuzzer target and sanitizer runtimes
  libopenmpi-dev openmpi-bin # boundcheck-mpi
  libhdf5-dev            # shard files and simulate --dump
  pybind11-dev python3-dev   # the Python module
  python3-pytest python3-numpy python3-h5py python3-jsonschema python3-matplotlib
  python3-venv python3-pip python3-setuptools python3-wheel python3-pandas python3-tqdm  # docs/python.md: pip install into a venv, the walk-through
  cmark-gfm              # GFM validation of report.md in the tests
  pandoc chromium        # certify --html and its rendering test
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
