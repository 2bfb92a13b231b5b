#!/usr/bin/env bash
# Installs what is missing, builds boundcheck and runs every test with ctest.
# Usage: bash scripts/test.sh            (build folder: build/)
#        BOUNDCHECK_SANITIZE=ON BUILD_DIR=build-asan bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir="${BUILD_DIR:-build}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DBOUNDCHECK_SANITIZE="${BOUNDCHECK_SANITIZE:-OFF}"
cmake --build "$build_dir" -j "$(nproc)"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)"
