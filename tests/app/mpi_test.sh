#!/usr/bin/env bash
# boundcheck-mpi on 2 ranks (1 thread each) against boundcheck: simulate (also
# on 3 ranks, with --dump, and with enough trials for the distributed selection's
# sampled rounds) and check print the same results, certify --deterministic
# writes byte-identical report.md and results.json. Usage: mpi_test.sh BOUNDCHECK BOUNDCHECK_MPI MPIRUN
# (ctest; as root OpenMPI needs the two OMPI_ALLOW_RUN_AS_ROOT variables).
set -euo pipefail
bc="$1"; bcmpi="$2"; mpirun="$3"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run2() { "$mpirun" --oversubscribe -np 2 "$bcmpi" "$@"; }
# Drop the timing fields (and the threads, which are per rank).
strip() { /usr/bin/python3 -c '
import json, sys
j = json.load(sys.stdin)
for k in ("seconds", "steps_per_second", "threads"): j.pop(k, None)
print(json.dumps(j, sort_keys=True))'; }
fail() { echo "FAIL: $*"; exit 1; }

sim=(simulate --example plant1 --trials 70 --horizon 400 --times 3,33 --threads 1 --json)
"$bc" "${sim[@]}" | strip > "$tmp/sim1"
run2 "${sim[@]}" | strip > "$tmp/sim2"
cmp -s "$tmp/sim1" "$tmp/sim2" || { diff "$tmp/sim1" "$tmp/sim2" | head; fail "simulate differs"; }
grep -q '"trials_to": 70' "$tmp/sim2" || fail "simulate: not all trials"

# The printed table, byte for byte but for the throughput line (timing); 3 ranks
# split 70 trials unevenly (23/23/24). Without --dump only a few values per grid
# time cross ranks (distributed selection, lib/distributed_quantile.h).
txt=(simulate --example plant1 --trials 70 --horizon 400 --times 3,33 --threads 1)
"$bc" "${txt[@]}" | grep -v '^throughput: ' > "$tmp/txt1"
run2 "${txt[@]}" | grep -v '^throughput: ' > "$tmp/txt2"
"$mpirun" --oversubscribe -np 3 "$bcmpi" "${txt[@]}" | grep -v '^throughput: ' > "$tmp/txt3"
cmp -s "$tmp/txt1" "$tmp/txt2" || { diff "$tmp/txt1" "$tmp/txt2" | head; fail "simulate text differs"; }
cmp -s "$tmp/txt1" "$tmp/txt3" || { diff "$tmp/txt1" "$tmp/txt3" | head; fail "simulate on 3 ranks differs"; }
# More trials than one pooled bracket (kSelectionGatherLimit): the sampled rounds.
big=(simulate --example plant1 --trials 40000 --horizon 30 --threads 1 --json)
"$bc" "${big[@]}" | strip > "$tmp/big1"
run2 "${big[@]}" | strip > "$tmp/big2"
cmp -s "$tmp/big1" "$tmp/big2" || { diff "$tmp/big1" "$tmp/big2" | head; fail "simulate of 40000 trials differs"; }
# --dump needs every trial's row: gathered to rank 0, the same file contents.
"$bc" "${sim[@]}" --dump "$tmp/d1.h5" | strip > "$tmp/dump1"
run2 "${sim[@]}" --dump "$tmp/d2.h5" | strip > "$tmp/dump2"
cmp -s "$tmp/sim1" "$tmp/dump2" || { diff "$tmp/sim1" "$tmp/dump2" | head; fail "simulate --dump prints otherwise"; }
/usr/bin/python3 - "$tmp/d1.h5" "$tmp/d2.h5" <<'PY' || fail "the 2-rank dump differs"
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
assert sorted(a.keys()) == sorted(b.keys()), (list(a.keys()), list(b.keys()))
for k in a.keys():
    x, y = a[k][()], b[k][()]
    assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), k
timing = {"seconds", "steps_per_second", "threads"}
for k in set(a.attrs) - timing:
    assert np.array_equal(a.attrs[k], b.attrs[k]), k
PY
# The same dump and report when every exchange goes in rounds of a few bytes (the
# path of parts over MPI's 2 GiB per call; BOUNDCHECK_TEST_MPI_ROUND_BYTES is a test hook).
BOUNDCHECK_TEST_MPI_ROUND_BYTES=1000 "$mpirun" --oversubscribe -np 3 -x BOUNDCHECK_TEST_MPI_ROUND_BYTES \
  "$bcmpi" "${sim[@]}" --dump "$tmp/d3.h5" | strip > "$tmp/dump3"
cmp -s "$tmp/sim1" "$tmp/dump3" || { diff "$tmp/sim1" "$tmp/dump3" | head; fail "simulate --dump in rounds prints otherwise"; }
/usr/bin/python3 - "$tmp/d1.h5" "$tmp/d3.h5" <<'PY' || fail "the dump exchanged in rounds differs"
import sys, h5py
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
assert sorted(a.keys()) == sorted(b.keys())
for k in a.keys():
    assert a[k][()].tobytes() == b[k][()].tobytes(), k
PY
set +e
BOUNDCHECK_TEST_MPI_ROUND_BYTES=0 "$mpirun" --oversubscribe -np 2 -x BOUNDCHECK_TEST_MPI_ROUND_BYTES \
  "$bcmpi" "${sim[@]}" --dump "$tmp/d4.h5" > /dev/null 2> "$tmp/bad_round"
rc=$?
set -e
[ "$rc" = 2 ] || { cat "$tmp/bad_round"; fail "a bad BOUNDCHECK_TEST_MPI_ROUND_BYTES gave exit $rc, not 2"; }
# One progress report (rank 0's), and it ends at 100 %.
BOUNDCHECK_PROGRESS_SECONDS=0 run2 "${txt[@]}" > /dev/null 2> "$tmp/progress"
grep -q '100% done' "$tmp/progress" || { cat "$tmp/progress"; fail "progress did not reach 100 %"; }

plant="$(dirname "$0")/../../reports/plants/example.toml"
claims=(--claims lemma:sat-func-bound,prop:stability-random-varying-param,lemma:stability-deterministic-param --scale 0.02 --threads 1)
"$bc" check "$plant" "${claims[@]}" --json | strip > "$tmp/check1"
run2 check "$plant" "${claims[@]}" --json | strip > "$tmp/check2"
cmp -s "$tmp/check1" "$tmp/check2" || { diff "$tmp/check1" "$tmp/check2" | head; fail "check differs"; }

cert=(--trials 40 --horizon 300 "${claims[@]}" --deterministic)
"$bc" certify "$plant" "${cert[@]}" --out "$tmp/r1" > /dev/null
run2 certify "$plant" "${cert[@]}" --out "$tmp/r2" > "$tmp/out2"
BOUNDCHECK_TEST_MPI_ROUND_BYTES=512 "$mpirun" --oversubscribe -np 2 -x BOUNDCHECK_TEST_MPI_ROUND_BYTES \
  "$bcmpi" certify "$plant" "${cert[@]}" --out "$tmp/r3" > /dev/null
for f in report.md results.json; do
  cmp -s "$tmp/r1/$f" "$tmp/r2/$f" || { diff "$tmp/r1/$f" "$tmp/r2/$f" | head; fail "certify $f differs"; }
  cmp -s "$tmp/r1/$f" "$tmp/r3/$f" || { diff "$tmp/r1/$f" "$tmp/r3/$f" | head; fail "certify $f in rounds differs"; }
done
grep -q "^report: " "$tmp/out2" || fail "certify: rank 0 printed no report line"
[ "$(grep -c '^report: ' "$tmp/out2")" = 1 ] || fail "certify: more than one rank printed"

# Bad input on every rank: exit 2 with the parser's message.
set +e
run2 simulate --example nope > "$tmp/bad" 2>&1
rc=$?
set -e
[ "$rc" = 2 ] || { cat "$tmp/bad"; fail "bad input gave exit $rc, not 2"; }
grep -q "example" "$tmp/bad" || fail "bad input: no message"
echo "boundcheck-mpi: simulate (2 and 3 ranks, --dump, exchanges in rounds), check and certify on 2 ranks equal boundcheck"
