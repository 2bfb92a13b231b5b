#!/usr/bin/env bash
# Builds boundcheck and its Catch2 tests with AddressSanitizer and
# UndefinedBehaviorSanitizer (BOUNDCHECK_SANITIZE=ON: -O1, the sanitizer build's
# own light flags, cmake/BoundcheckWarnings.cmake) in BUILD_DIR and runs every Catch2 test of
# the four layers (lib, bounds, checks, app) there. Any sanitizer report fails
# its test (UBSan does not recover; ASan aborts), as does a test that fails.
# The Python module, the consumer project, MPI, the fuzzer and the committed
# reports are the release build's tests and are not repeated here. CI runs the same
# Catch2 tests in the clang build instead (scripts/fuzz.sh --tests, without the
# fixed-size kernels and the [empirical] checks); this GCC build is the one that runs
# the fixed-size kernels instrumented (docs/build-notes.md, "Sanitizers").
# Usage: bash scripts/sanitize.sh [BUILD_DIR]   (default build-asan)
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${1:-build-asan}"
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
start=$(date +%s)
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DBOUNDCHECK_SANITIZE=ON \
  -DBOUNDCHECK_PYTHON=OFF "${launcher[@]}" >/dev/null
cmake --build "$build_dir" -j "${SANITIZE_JOBS:-$(nproc)}" \
  --target boundcheck test_lib test_bounds test_checks test_app >/dev/null
built=$(date +%s)
echo "sanitize: built in $(( built - start )) s"
# detect_leaks=0: LeakSanitizer needs ptrace, which containers often refuse.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir "$build_dir" -L catch2 -E "${SANITIZE_EXCLUDE:-^$}" \
  -j "$(nproc)" --output-on-failure --timeout 1800
echo "sanitize: tests passed in $(( $(date +%s) - built )) s"
