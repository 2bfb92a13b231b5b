#!/usr/bin/env bash
# The clang build under AddressSanitizer and UndefinedBehaviorSanitizer (-O1,
# fuzz/CMakeLists.txt): the libFuzzer target fuzz/plant_fuzzer.cc over the
# plant-file reader and the bounds, and the Catch2 tests of the same code
# (test_sanitized_lib: tests/lib/ without the simulator's; test_sanitized_bounds:
# tests/bounds/).
# Default: build, then fuzz for a bounded time seeded with reports/plants/. Exits
# non-zero on a finding (the crashing input is kept in BUILD_DIR/findings/) or when
# clang or libFuzzer is missing: a fuzz run that cannot run fails, it never skips.
# Usage: bash scripts/fuzz.sh [BUILD_DIR [SECONDS]]   (default build-fuzz, 60)
#        FUZZ_SEED=N bash scripts/fuzz.sh ...   libFuzzer's seed (default: from the commit)
#        bash scripts/fuzz.sh --build-only [BUILD_DIR]   configure and build, run nothing
#        (scripts/test.sh builds this way beside the main build)
#        bash scripts/fuzz.sh --tests [BUILD_DIR [lib|bounds|all]]   build, then run the
#        sanitized Catch2 tests of those layers (default lib; ctest runs lib and bounds
#        as two tests); any sanitizer report or failed assertion fails
#        FUZZ_NO_BUILD=1 bash scripts/fuzz.sh ...   use the build as it is (ctest: the
#        build is its own test, so the fuzz run and the tests do not build at once)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=fuzz
case "${1:-}" in
  --build-only) mode=build; shift ;;
  --tests) mode=tests; shift ;;
esac
build_dir="${1:-build-fuzz}"
seconds="${2:-60}"
layers="${2:-lib}"
# A bad layer is refused before anything is built.
if [ "$mode" = tests ]; then
  case "$layers" in
    lib) targets=(test_sanitized_lib) ;;
    bounds) targets=(test_sanitized_bounds) ;;
    all) targets=(test_sanitized_lib test_sanitized_bounds) ;;
    *) echo "fuzz: --tests takes lib, bounds or all, not '$layers'" >&2; exit 2 ;;
  esac
fi
cxx="${FUZZ_CXX:-clang++}"
if ! command -v "$cxx" >/dev/null; then
  echo "fuzz: $cxx not found (scripts/install-deps.sh installs clang)" >&2
  exit 1
fi
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [ "${FUZZ_NO_BUILD:-0}" != 1 ]; then
  cmake -S fuzz -B "$build_dir" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=None "${launcher[@]}" >/dev/null
  cmake --build "$build_dir" -j "${FUZZ_JOBS:-2}" >/dev/null
fi
if [ "$mode" = build ]; then
  exit 0
fi
if [ "$mode" = tests ]; then
  # detect_leaks=0: LeakSanitizer needs ptrace, which containers often refuse.
  # abort_on_error / halt_on_error: the first report ends the run with a failure.
  export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
  for t in "${targets[@]}"; do
    if [ ! -x "$build_dir/$t" ]; then
      echo "fuzz: $build_dir/$t was not built (see the build's output above)" >&2
      exit 1
    fi
    start=$(date +%s)
    "$build_dir/$t" --reporter compact >"$build_dir/$t.log" 2>&1 || {
      tail -n 60 "$build_dir/$t.log" >&2
      echo "fuzz: $t FAILED under ASan+UBSan; the whole log is $build_dir/$t.log" >&2
      exit 1
    }
    tail -n 2 "$build_dir/$t.log"
    echo "fuzz: $t passed under ASan+UBSan in $(( $(date +%s) - start )) s"
  done
  exit 0
fi
if [ ! -x "$build_dir/plant_fuzzer" ]; then
  echo "fuzz: $build_dir/plant_fuzzer was not built (see the build's output above)" >&2
  exit 1
fi
corpus="$build_dir/corpus"
findings="$build_dir/findings"
mkdir -p "$corpus" "$findings"
cp reports/plants/*.toml "$corpus/"
start=$(date +%s)
# The seed of libFuzzer's mutations: FUZZ_SEED, else one derived from the commit (the
# first 8 hex digits of HEAD), so that a run tries the same inputs for a given commit
# (as far as it gets in the time) and every new commit explores new ones; 1 outside a
# git checkout. (Without -seed,
# libFuzzer picks one from the clock, and a CI failure could not be replayed.)
if [ -n "${FUZZ_SEED:-}" ]; then
  seed="$FUZZ_SEED"
elif head=$(git rev-parse --short=8 HEAD 2>/dev/null); then
  seed=$(( 16#$head % 2147483647 + 1 ))
else
  seed=1
fi
echo "fuzz: seed $seed (FUZZ_SEED=$seed bash scripts/fuzz.sh $build_dir $seconds replays this run)"
# -timeout: one input slower than this is a finding (a hang); -rss_limit_mb: memory.
"$build_dir/plant_fuzzer" "$corpus" -seed="$seed" -max_total_time="$seconds" -timeout=30 \
  -rss_limit_mb=2048 -max_len=16384 -artifact_prefix="$findings/" -print_final_stats=1 \
  2>"$build_dir/fuzz.log" || {
  tail -n 40 "$build_dir/fuzz.log" >&2
  echo "fuzz: FINDING (seed $seed): the input is in $findings/; replay it with" >&2
  echo "  $build_dir/plant_fuzzer $findings/<file>" >&2
  exit 1
}
grep -E "^stat::number_of_executed_units|^#[0-9]+ +DONE" "$build_dir/fuzz.log" | tail -n 2
echo "fuzz: no finding in $(( $(date +%s) - start )) s"
