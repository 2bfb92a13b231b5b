#!/usr/bin/env bash
# Regenerates every committed report under reports/ (docs/report.md):
#   reports/example/                   example.toml, certified end to end
#   reports/paper-plant-{1,2,3}/       the plants of sec:sim (W ~ N(0, I), u_max = 1, C = 0.4, kappa = 2)
#   reports/paper-plant-1-uncontrolled/  plant 1 with U_t = 0 (the uncontrolled run of sec:sim)
#   reports/paper-plant-1-x0-{0,5,10,20}/  plant 1 with Sigma_W = 0.1 I from several x0
#   reports/paper-section5/            both figures of sec:sim in one page (boundcheck summary)
#   reports/informative-corner/        a scalar plant where Theorem 2 is informative within the horizon
# The reports are made with --deterministic (no run-specific section), so a
# regenerated report differs from the committed one only where results changed.
#
# Usage: bash scripts/regenerate-reports.sh           rewrite reports/
#        bash scripts/regenerate-reports.sh --check   regenerate into a temporary
#            folder and compare with reports/ (exit 1 and a diff if they differ)
# Environment: BOUNDCHECK (the binary; default build/boundcheck, built if missing),
#              THREADS (default 0: all cores; results do not depend on it).
set -euo pipefail
cd "$(dirname "$0")/.."

check=0
case "${1:-}" in
  --check) check=1 ;;
  "") ;;
  *) echo "usage: $0 [--check]" >&2; exit 2 ;;
esac

bin="${BOUNDCHECK:-build/boundcheck}"
if [ ! -x "$bin" ]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build -j "$(nproc)" --target boundcheck
  bin=build/boundcheck
fi
threads="${THREADS:-0}"

if [ "$check" = 1 ]; then
  root="$(mktemp -d "${TMPDIR:-/tmp}/boundcheck-reports.XXXXXX")"
else
  root=reports
fi
plants=reports/plants
start=$(date +%s)

# certify EXPECTED_EXIT_CODE NAME PLANT [OPTIONS...]
certify() {
  local expected="$1" name="$2" plant="$3"
  shift 3
  local t0 rc=0
  t0=$(date +%s)
  "$bin" certify "$plant" --out "$root/$name" --deterministic --threads "$threads" "$@" >/dev/null || rc=$?
  if [ "$rc" != "$expected" ]; then
    echo "regenerate-reports: $name: exit code $rc, expected $expected" >&2
    exit 1
  fi
  echo "regenerate-reports: $name (exit $rc, $(( $(date +%s) - t0 )) s)"
}

# reports/example/ is the long one (its prop:estim-bound-all-time simulates to 2 T_0 on
# every core); the other runs are mostly serial (bounds, adversarial searches), so they
# run beside it instead of after it. Results depend on neither threads nor order. The two
# examples and the informative corner carry the slack ledger (certify --ledger, issue 27).
certify 0 example "$plants/example.toml" --ledger &
example_pid=$!
# On any exit: a failing run below must not leave the example (the subshell and its
# boundcheck) running, and --check removes its folder.
cleanup() {
  if [ -n "${example_pid:-}" ]; then
    pkill -P "$example_pid" 2>/dev/null || true
    kill "$example_pid" 2>/dev/null || true
    wait "$example_pid" 2>/dev/null || true
  fi
  if [ "$check" = 1 ]; then rm -rf "$root"; fi
}
trap cleanup EXIT
certify 0 example-certified     "$plants/example-certified.toml" --ledger
certify 0 informative-corner    "$plants/informative-corner.toml" --ledger
# The paper's plants run every registered check but prop:estim-bound-all-time, at
# the default sizes. That one check simulates 1000 trials to 2 T_0 (~4.3e9 steps)
# per plant, about 2 minutes on two AVX2 cores, and the CI runs this script within
# its budget (docs/report.md, "The committed reports"); reports/example/ has it.
# The list is the registry as the certified example's run records it (every check
# runs there), so a new check is included without editing this script.
paper_claims="$(python3 -c '
import json, sys
claims = [c["claim"] for c in json.load(open(sys.argv[1]))["checks"]["checks"]]
assert sys.argv[2] in claims, "the registry has no " + sys.argv[2]
print(",".join(c for c in claims if c != sys.argv[2]))
' "$root/example-certified/results.json" prop:estim-bound-all-time)"
certify 4 paper-plant-1         "$plants/paper-plant-1.toml" --claims "$paper_claims"
certify 4 paper-plant-2         "$plants/paper-plant-2.toml" --claims "$paper_claims"
certify 4 paper-plant-3         "$plants/paper-plant-3.toml" --claims "$paper_claims"
certify 4 paper-plant-1-uncontrolled "$plants/paper-plant-1.toml" --uncontrolled
for x0 in 0 5 10 20; do
  certify 4 "paper-plant-1-x0-$x0" "$plants/paper-plant-1-x0-$x0.toml" --no-checks
done

"$bin" summary --out "$root/paper-section5" \
  --title "The numerical examples of sec:sim, reproduced" \
  --intro "This page reproduces the two figures of the paper's Section 5 (sec:sim, fig:median-90-plots): the median and 90th percentile of |X_t| over 100 trials of Algorithm 1 with u_max = 1, C = 0.4, kappa = 2 and V_t ~ Uniform(-C, C). Each curve comes from one certify report, linked in the tables; the plant files are in reports/plants/. The paper does not print (Abar_0, Bbar_0), the initial states or the horizon: ours are fixed in the plant files (the same (Abar_0, Bbar_0) for every plant, x0 = [1, 1] for plants 1-3, horizon 1000), so the curves can differ from the paper's in detail." \
  --intro "None of the paper's examples satisfies assump:large-sat-level (D/‖R_*^†‖ > M_V̄ + M_W̄): the theorem's bound does not apply to any of them (see the table below, with the margins and the u_max that would satisfy it). The simulations nevertheless show the bounded behaviour the paper reports; the project's example plant (reports/example/) is one that the theorem does cover." \
  --figure "fig-sim-compare-sys-v2|fig:sim-compare-sys-v2: plants 1-3 with W ~ N(0, I), and plant 1 uncontrolled|$root/paper-plant-1,$root/paper-plant-2,$root/paper-plant-3,$root/paper-plant-1-uncontrolled" \
  --figure "fig-sim-compare-x0|fig:sim-compare-x0: plant 1 with Sigma_W = 0.1 I from x0 = 0, [5, 5], [10, 10], [20, 20]|$root/paper-plant-1-x0-0,$root/paper-plant-1-x0-5,$root/paper-plant-1-x0-10,$root/paper-plant-1-x0-20" \
  >/dev/null
echo "regenerate-reports: paper-section5"
wait "$example_pid" || exit 1
example_pid=""
echo "regenerate-reports: done in $(( $(date +%s) - start )) s"

if [ "$check" = 1 ]; then
  status=0
  for dir in "$root"/*/; do
    name="$(basename "$dir")"
    if [ ! -d "reports/$name" ]; then
      echo "regenerate-reports --check: reports/$name is missing (not committed?)" >&2
      status=1
      continue
    fi
    # Text files must match byte for byte; SVGs depend on the gnuplot version,
    # so only their presence is compared.
    if ! diff -r -q -x '*.svg' "reports/$name" "$dir" >/dev/null; then
      echo "regenerate-reports --check: reports/$name differs from a regeneration:" >&2
      diff -r -u -x '*.svg' "reports/$name" "$dir" | head -n 60 >&2 || true
      status=1
    fi
    if ! diff <(cd "reports/$name" && ls -1 ./*.svg 2>/dev/null) <(cd "$dir" && ls -1 ./*.svg 2>/dev/null) >/dev/null; then
      echo "regenerate-reports --check: reports/$name has different figures" >&2
      status=1
    fi
  done
  if [ "$status" = 0 ]; then
    echo "regenerate-reports --check: reports/ matches a regeneration"
  fi
  exit "$status"
fi
