#!/usr/bin/env bash
# The clang build under AddressSanitizer and UndefinedBehaviorSanitizer (-O1,
# fuzz/CMakeLists.txt): the libFuzzer targets, one per reader (plant_fuzzer: the
# plant-file reader and the bounds; json_plant_fuzzer: the JSON plant reader;
# set_fuzzer: --set; shard_fuzzer: the shard-file reader), and the Catch2 tests of
# every layer on the same instrumented code (test_sanitized_lib: tests/lib/ without
# the simulator's; test_sanitized_sim: tests/lib/sim_*; test_sanitized_bounds,
# test_sanitized_checks, test_sanitized_app: tests/app/, which runs the sanitized
# `boundcheck` of the same build). The simulator dispatches to its run-time-sized and
# general kernels only there (BOUNDCHECK_FIXED_KERNELS=0, lib/sim/detail/kernel_dispatch.h).
# Default: build, then fuzz plant_fuzzer for a bounded time. Exits non-zero on a
# finding (the crashing input is kept in BUILD_DIR/findings/FUZZER/) or when clang or
# libFuzzer is missing: a fuzz run that cannot run fails, it never skips.
# Usage: bash scripts/fuzz.sh [BUILD_DIR [SECONDS [FUZZER|all]]]
#        (default build-fuzz, 60, plant_fuzzer; all: each fuzzer SECONDS in turn)
#        FUZZ_SEED=N bash scripts/fuzz.sh ...   libFuzzer's seed (default: from the commit)
#        bash scripts/fuzz.sh --build-only [BUILD_DIR]   configure and build, run nothing
#        (scripts/test.sh builds this way beside the main build)
#        bash scripts/fuzz.sh --tests [BUILD_DIR [lib|sim|bounds|checks|app|all]]
#        build, then run the sanitized Catch2 tests of those layers (default lib; ctest
#        runs each layer as a test of its own); any sanitizer report, in the test
#        program or in a `boundcheck` it runs, or a failed assertion fails
#        FUZZ_NO_BUILD=1 bash scripts/fuzz.sh ...   use the build as it is (ctest: the
#        build is its own test, so the fuzz runs and the tests do not build at once)
# Seeds: fuzz/corpus/NAME/ (FUZZER without _fuzzer: plant, json_plant, set, shard)
# where it exists; plant_fuzzer also takes reports/plants/, shard_fuzzer a few fixed
# pseudo-random byte strings (its input drives the forgery of a shard it writes).
set -euo pipefail
cd "$(dirname "$0")/.."
fuzzers_all=(plant_fuzzer json_plant_fuzzer set_fuzzer shard_fuzzer)
layers_all=(lib sim bounds checks app)
mode=fuzz
case "${1:-}" in
  --build-only) mode=build; shift ;;
  --tests) mode=tests; shift ;;
esac
build_dir="${1:-build-fuzz}"
# Bad arguments are refused before anything is configured or built.
if [ "$mode" = tests ]; then
  layer="${2:-lib}"
  case "$layer" in
    lib|sim|bounds|checks|app) layers=("$layer") ;;
    all) layers=("${layers_all[@]}") ;;
    *) echo "fuzz: --tests takes lib, sim, bounds, checks, app or all, not '$layer'" >&2; exit 2 ;;
  esac
elif [ "$mode" = fuzz ]; then
  seconds="${2:-60}"
  if ! [[ "$seconds" =~ ^[1-9][0-9]*$ ]]; then
    echo "fuzz: SECONDS is '$seconds', but must be a whole number >= 1" >&2
    exit 2
  fi
  which="${3:-plant_fuzzer}"
  if [ "$which" = all ]; then
    fuzzers=("${fuzzers_all[@]}")
  else
    fuzzers=()
    for f in "${fuzzers_all[@]}"; do [ "$f" = "$which" ] && fuzzers=("$f"); done
    if [ "${#fuzzers[@]}" = 0 ]; then
      echo "fuzz: FUZZER is '$which', but must be one of ${fuzzers_all[*]} or all" >&2
      exit 2
    fi
  fi
fi
cxx="${FUZZ_CXX:-clang++}"
if ! command -v "$cxx" >/dev/null; then
  echo "fuzz: $cxx not found (scripts/install-deps.sh installs clang)" >&2
  exit 1
fi
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [ "${FUZZ_NO_BUILD:-0}" != 1 ]; then
  generator=()  # as scripts/test.sh: Ninja for a fresh folder
  if [ ! -f "$build_dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
  cmake -S fuzz -B "$build_dir" "${generator[@]}" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=None "${launcher[@]}" >/dev/null
  cmake --build "$build_dir" -j "${FUZZ_JOBS:-2}" >/dev/null
fi
if [ "$mode" = build ]; then
  exit 0
fi

# detect_leaks=0: LeakSanitizer needs ptrace, which containers often refuse.
# abort_on_error / halt_on_error: the first report ends the run with a failure.
# log_path (tests): every sanitizer report, the test program's and those of the
# `boundcheck` processes it starts (they inherit these options), also goes to a file
# named PREFIX.PID; a test that expects the command to fail cannot mistake a report
# for the failure it expected, since any such file fails the run.
asan_options="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}"
ubsan_options="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
sanitizer_options() {  # $1: log prefix, or empty
  local log=""
  if [ -n "$1" ]; then log=":log_path=$1"; fi
  export ASAN_OPTIONS="$asan_options$log" UBSAN_OPTIONS="$ubsan_options$log"
}

if [ "$mode" = tests ]; then
  # The tests' own ASan settings (not the fuzzers'): 8 frames of allocation stack instead
  # of 30, a 16 MB quarantine of freed blocks instead of 256 MB and redzones of at most
  # 128 bytes instead of 2048; 10-13 % off the checks and bounds layers (measured side by
  # side on the fresh-clone CI's build, 2026-12-25). A use after free is still caught
  # while the block is among the last 16 MB freed, an overflow within 128 bytes of any
  # block; scripts/sanitize.sh keeps ASan's defaults. ASAN_OPTIONS given outside wins.
  if [ -z "${ASAN_OPTIONS:-}" ]; then
    asan_options="$asan_options:malloc_context_size=8:quarantine_size_mb=16:max_redzone=128"
  fi
  for layer in "${layers[@]}"; do
    t="test_sanitized_$layer"
    if [ ! -x "$build_dir/$t" ]; then
      echo "fuzz: $build_dir/$t was not built (see the build's output above)" >&2
      exit 1
    fi
    reports="$build_dir/sanitizer-reports/$layer"
    rm -rf "$reports"
    mkdir -p "$reports"
    sanitizer_options "$(cd "$reports" && pwd)/report"
    start=$(date +%s)
    status=0
    # The checks tests but the [empirical] ones (tests/checks/empirical_vs_theory_test.cc:
    # each claim against its failure rate at honest sizes, up to 4.3e6 steps a trial,
    # about 700 of the layer's 820 s under the sanitizers). The code they run, the
    # checks over the simulator, is the same the other checks tests run at small
    # sizes here; the release build runs them all.
    # And the app tests but CheckProgressOffATerminalIsPlainLinesWithEachVerdict
    # (tests/app/check_command_test.cc): its `check` of prop:estim-bound on the example
    # plant is about 35 of the layer's 100 CPU-s there; the progress lines it checks are
    # those the other check-command tests print, and that check runs in
    # ProbabilityCheckResultsDependOnlyOnTheSeed (tests/checks) under the sanitizers.
    # And (issue 27) the slack ledger's calibrations: the [ledger-measurements] checks tests,
    # the informative corner's theorem check (4e5 steps a trial) and the ledger command's
    # tests (Ledger*, CertifyLedger*: each runs the command's envelope simulations). Under
    # the sanitizers they took the checks layer from 80 to 417 s and the app layer from 78
    # to 479 s in the fresh-clone CI of 79e9e8d; what they run beyond the simulator and the
    # statistics (tested here) is arithmetic the release build tests in full. The untrusted
    # file they read (--from-results) goes through lib/untrusted_json.h, fuzzed above.
    # And (CI time, 2026-12-25) the cases whose cost under the sanitizers is a second run
    # of paths the layer's other cases run: in checks, the rest of
    # empirical_vs_theory_test.cc (the all-time claim's earliest violation, 13 s: that
    # claim runs in probability_checks_test.cc; the check command's exit codes, 5 s: the
    # app layer runs the command); in app, two of the three shard-merge equalities (the
    # check and anytime merges, 10 s: the certify merge runs, and the shard reader is
    # fuzzed), the same-seed report comparison (6 s: one certify runs in many cases) and
    # the ledger's calibrated-substitute refusal (5 s of calibration simulations); in
    # bounds, the two closed-loop small-ball frequency tests (15 s of Monte Carlo over the
    # certificate the other BMSB cases compute).
    # Separate arguments: Catch2 ANDs the exclusions.
    filter=()
    case "$layer" in
      checks) filter=("~[empirical]" "~[ledger-measurements]"
                      "~TheTheoremIsCheckedPastTheFirstInformativeTauOnTheCorner"
                      "~AllTimeCheckSeesEveryStepBetweenT0AndTheHorizon"
                      "~CheckCommandExitsOneWithAPerturbedClaimAndZeroWithout") ;;
      app) filter=("~CheckProgressOffATerminalIsPlainLinesWithEachVerdict" "~Ledger*" "~CertifyLedger*"
                   "~CheckShardsMergeToTheUnshardedVerdicts" "~AnytimeShardsMergeToTheRunThatStoppedEarly"
                   "~TwoRunsWithTheSameSeedGiveTheSameReportApartFromTheMarkedSection"
                   "~ACalibratedSubstituteThatFailsItsValidationIsRefusedAndFlagged") ;;
      bounds) filter=("~ClosedLoopSmallBallFrequenciesAreAboveTheCertificate"
                      "~ClosedLoopSmallBallFrequenciesAreAboveThePropagatedCertificate") ;;
    esac
    "$build_dir/$t" "${filter[@]}" --reporter compact >"$build_dir/$t.log" 2>&1 || status=$?
    found=$(find "$reports" -type f | sort)
    if [ "$status" != 0 ] || [ -n "$found" ]; then
      tail -n 60 "$build_dir/$t.log" >&2
      for f in $found; do
        echo "fuzz: sanitizer report $f:" >&2
        head -n 60 "$f" >&2
      done
      echo "fuzz: $t FAILED under ASan+UBSan (exit $status); the whole log is $build_dir/$t.log" >&2
      exit 1
    fi
    tail -n 2 "$build_dir/$t.log"
    echo "fuzz: $t passed under ASan+UBSan in $(( $(date +%s) - start )) s"
  done
  exit 0
fi

# The seed of libFuzzer's mutations: FUZZ_SEED, else one derived from the commit (the
# first 8 hex digits of HEAD), so that a run tries the same inputs for a given commit
# (as far as it gets in the time) and every new commit explores new ones; 1 outside a
# git checkout. (Without -seed, libFuzzer picks one from the clock, and a CI failure
# could not be replayed.)
if [ -n "${FUZZ_SEED:-}" ]; then
  seed="$FUZZ_SEED"
elif head=$(git rev-parse --short=8 HEAD 2>/dev/null); then
  seed=$(( 16#$head % 2147483647 + 1 ))
else
  seed=1
fi

# seed_corpus FUZZER DIR: the inputs a fuzz run starts from, copied into DIR (libFuzzer
# adds the new inputs it finds there, so a later run in the same build starts further).
seed_corpus() {
  local name="$1" dir="$2" seeds="fuzz/corpus/${1%_fuzzer}"
  if [ -d "$seeds" ]; then
    find "$seeds" -maxdepth 1 -type f -exec cp {} "$dir/" \;
  fi
  case "$name" in
    plant_fuzzer) cp reports/plants/*.toml "$dir/" ;;
    shard_fuzzer)
      # Its input is not a file but the bytes that drive the forgery of a valid shard
      # (fuzz/shard_fuzzer.cc): a few fixed pseudo-random byte strings start it.
      local i
      for i in 1 2 3 4; do
        LC_ALL=C awk -v s="$i" 'BEGIN { srand(s); for (k = 0; k < 512; k++) printf "%c", int(rand() * 256) }' \
          >"$dir/seed-$i"
      done
      ;;
  esac
  if [ -z "$(ls -A "$dir")" ]; then
    echo "fuzz: no seed inputs for $name ($seeds/ is missing or empty)" >&2
    return 1
  fi
}

for name in "${fuzzers[@]}"; do
  if [ ! -x "$build_dir/$name" ]; then
    echo "fuzz: $build_dir/$name was not built (see the build's output above)" >&2
    exit 1
  fi
  corpus="$build_dir/corpus/$name"
  findings="$build_dir/findings/$name"
  mkdir -p "$corpus" "$findings"
  sanitizer_options ""
  seed_corpus "$name" "$corpus"
  start=$(date +%s)
  echo "fuzz: $name, seed $seed (FUZZ_SEED=$seed bash scripts/fuzz.sh $build_dir $seconds $name replays this run)"
  # -timeout: one input slower than this is a finding (a hang); -rss_limit_mb: memory.
  "$build_dir/$name" "$corpus" -seed="$seed" -max_total_time="$seconds" -timeout=30 \
    -rss_limit_mb=2048 -max_len=16384 -artifact_prefix="$findings/" -print_final_stats=1 \
    2>"$build_dir/$name.log" || {
    tail -n 40 "$build_dir/$name.log" >&2
    echo "fuzz: FINDING in $name (seed $seed): the input is in $findings/; replay it with" >&2
    echo "  $build_dir/$name $findings/<file>" >&2
    exit 1
  }
  grep -E "^stat::number_of_executed_units|^#[0-9]+ +DONE" "$build_dir/$name.log" | tail -n 2
  echo "fuzz: $name: no finding in $(( $(date +%s) - start )) s"
done
