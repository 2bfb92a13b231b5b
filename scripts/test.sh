#!/usr/bin/env bash
# Installs what is missing, builds boundcheck and runs every test with ctest.
# Usage: bash scripts/test.sh            (build folder: build/)
#        BOUNDCHECK_SANITIZE=ON BUILD_DIR=build-asan bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir="${BUILD_DIR:-build}"
# A fresh build folder uses Ninja (scripts/install-deps.sh installs it): on CI's two
# cores it keeps both busy with less overhead than make. A folder configured before keeps
# its generator (CMake refuses to switch one).
generator=()
if [ ! -f "$build_dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DBOUNDCHECK_SANITIZE="${BOUNDCHECK_SANITIZE:-OFF}"
# The clang ASan+UBSan build (the fuzzer, the sanitized lib and bounds tests: ctest's
# "fuzz: ..." and "sanitize: ..." tests, scripts/fuzz.sh) runs beside the main build
# rather than inside ctest: the main build leaves a core idle at its links and its
# last long files, and this fills it. Its failure is not fatal here: ctest's
# "fuzz: build ..." test builds again and says why, and the two tests fail with it.
fuzz_pid=""
if [ "${BOUNDCHECK_SANITIZE:-OFF}" = "OFF" ]; then
  bash scripts/fuzz.sh --build-only "$build_dir/fuzz" &
  fuzz_pid=$!
  # A failed main build exits here: stop the fuzzer's build with it.
  trap 'if [ -n "$fuzz_pid" ]; then pkill -P "$fuzz_pid" 2>/dev/null || true; kill "$fuzz_pid" 2>/dev/null || true; fi' EXIT
fi
cmake --build "$build_dir" -j "$(nproc)"
if [ -n "$fuzz_pid" ]; then
  if ! wait "$fuzz_pid"; then
    echo "test.sh: the clang ASan+UBSan build failed; ctest's 'fuzz: build' test will build it again and report" >&2
  fi
  fuzz_pid=""
fi
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)"
