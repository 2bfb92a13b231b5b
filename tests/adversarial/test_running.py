"""Crossing 4, running (../shared/design/trust-boundaries.md; issue 26, item 4):
thread counts and sizes are checked before any work with the limit named (exit 2),
every exception on every thread reaches the command boundary and becomes an exit code
(never a signal), and one exit-code rule holds for check, certify, merge,
boundcheck-mpi and the Python module: a numerical failure anywhere in a run is never
CERTIFIED (exit 3; boundcheck.NumericalError in Python).

A numerical failure inside a check is reached through the documented test hook
BOUNDCHECK_TEST_NUMERICAL_FAILURE=LABEL (docs/checker.md, "Exit codes").
Every case asserts behaviour (exit codes, files, exception types), never wording.
"""
import json
import os
import resource
import subprocess
import sys
import time

import pytest

from conftest import (BAD_INPUT, BINARY, CHECK_FAILED, FAST, NUMERICAL, OK, SMALL_PLANT,
                      digest_tree, expect, run)

MPI_BINARY = os.environ.get("BOUNDCHECK_MPI_BINARY")
MPIEXEC = os.environ.get("MPIEXEC")

# A fast deterministic claim (a few thousand points at --scale 0.1).
FAST_CLAIM = "lemma:sat-func-bound"
HOOK = "BOUNDCHECK_TEST_NUMERICAL_FAILURE"

BAD_THREADS = ["-1", "100000", "1e9", "abc", "1025"]

# Every command with a --threads option, as a fast run of the small plant.
def command_args(command, plant, tmp_path):
    if command == "check":
        return ["check", plant, "--claims", FAST_CLAIM, "--scale", "0.1"]
    if command == "certify":
        return ["certify", plant, "--no-checks", "--out", tmp_path / "report"]
    if command == "simulate":
        return ["simulate", plant, "--trials", "8", "--horizon", "20"]
    if command == "sweep":
        return ["sweep", plant, "--set", "controller.u_max=2.4,2.5"]
    if command == "plan":
        return ["plan", plant, "--out", tmp_path / "report"]
    raise AssertionError(command)


COMMANDS = ["check", "certify", "simulate", "sweep", "plan"]


def limited_run(args, address_space=1 << 30, timeout=60, env=None):
    """Runs the command with its address space bounded (RLIMIT_AS): a run that tries
    to allocate a huge size before checking it dies or fails instead of passing."""
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))
    full_env = dict(os.environ)
    full_env.update(env or {})
    start = time.monotonic()
    p = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True,
                       errors="replace", preexec_fn=limit, timeout=timeout, env=full_env)
    return p, time.monotonic() - start


def expect_quick_bad_input(args, tmp_path):
    p, seconds = limited_run(args)
    assert p.returncode >= 0, f"killed by signal {-p.returncode}: {p.stderr[-2000:]}"
    assert p.returncode == BAD_INPUT, f"exit {p.returncode}: {p.stdout[-2000:]}{p.stderr[-2000:]}"
    assert seconds < 10, f"refused only after {seconds:.1f} s"
    assert not (tmp_path / "report").exists()


def test_memory_that_runs_out_mid_run_exits_3_saying_so(small_plant):
    # Within half the machine's memory (the up-front check passes) but over the address-space
    # limit: the allocation fails. It was "numerical failure: ... (best value nan)".
    p, _ = limited_run(["simulate", small_plant, "--trials", "30000000", "--horizon", "10",
                        "--threads", "1", "--json"])
    assert p.returncode == NUMERICAL, f"exit {p.returncode}: {p.stderr[-2000:]}"
    assert "out of memory" in p.stderr and "best value" not in p.stderr, p.stderr
    assert p.stdout == ""


# ---- threads -----------------------------------------------------------------

@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("threads", BAD_THREADS)
def test_bad_thread_counts_are_refused_before_any_work(command, threads, small_plant, tmp_path):
    args = command_args(command, small_plant, tmp_path) + ["--threads", threads]
    expect_quick_bad_input(args, tmp_path)


@pytest.mark.parametrize("command", COMMANDS)
def test_threads_zero_means_all_cores_and_runs(command, small_plant, tmp_path):
    expect(run(*command_args(command, small_plant, tmp_path), "--threads", "0"), OK)


@pytest.mark.parametrize("threads", ["2", "3"])
def test_the_thread_count_does_not_change_a_check(threads, small_plant):
    # The drift checks run on ParallelFor (lib/parallel.h): contiguous ranges, per-index seeds.
    claims = "lemma:stability-deterministic-param"
    one = json.loads(expect(run("check", small_plant, "--claims", claims, "--scale", "0.02",
                                "--threads", "1", "--json"), OK).stdout)
    other = json.loads(expect(run("check", small_plant, "--claims", claims, "--scale", "0.02",
                                  "--threads", threads, "--json"), OK).stdout)
    assert one["checks"] == other["checks"]


def mpi(*args, ranks=2, env=None, timeout=300):
    full_env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    full_env.update(env or {})
    exported = [w for name in (env or {}) for w in ("-x", name)]  # to every rank
    return subprocess.run([MPIEXEC, "--oversubscribe", "-np", str(ranks), *exported, MPI_BINARY,
                           *map(str, args)], capture_output=True, text=True, errors="replace",
                          env=full_env, timeout=timeout)


needs_mpi = pytest.mark.skipif(not (MPI_BINARY and MPIEXEC), reason="MPI not built")


@needs_mpi
@pytest.mark.parametrize("command", ["simulate", "certify"])
def test_mpi_refuses_bad_thread_counts(command, small_plant, tmp_path):
    p = mpi(*command_args(command, small_plant, tmp_path), "--threads", "100000")
    assert p.returncode == BAD_INPUT, f"exit {p.returncode}: {p.stdout[-2000:]}{p.stderr[-2000:]}"
    assert not (tmp_path / "report").exists()


# ---- sizes -------------------------------------------------------------------

@pytest.mark.parametrize("scale", ["1e20", "1e300", "1e7"])
def test_check_scale_beyond_the_limit_is_refused(scale, small_plant, tmp_path):
    # 1e20 overflowed the budgets to the SMALLEST search while the output said 1e20.
    expect_quick_bad_input(["check", small_plant, "--claims", FAST_CLAIM, "--scale", scale,
                            "--threads", "1"], tmp_path)


@pytest.mark.parametrize("scale", ["1e20", "1e300"])
def test_certify_scale_beyond_the_limit_is_refused(scale, small_plant, tmp_path):
    expect_quick_bad_input(["certify", small_plant, "--claims", FAST_CLAIM, "--scale", scale,
                            "--threads", "1", "--out", tmp_path / "report"], tmp_path)


@pytest.mark.parametrize("args", [["--scale", "1e20"], ["--trials", "1e30"],
                                  ["--trials", "99999999999999999999"], ["--batch-size", "-1"],
                                  ["--batch-size", "99999999999999999999"],
                                  ["--scale", "1000", "--batch-size", "1"]])
def test_plan_sizes_beyond_the_limits_are_refused(args, small_plant, tmp_path):
    # The planner's programme grows with the budget and the batches: both capped before any work.
    expect_quick_bad_input(["plan", small_plant, *args, "--out", tmp_path / "report"], tmp_path)


def test_a_scale_within_the_limit_still_scales_the_search(small_plant):
    counts = []
    for scale in ("0.1", "0.2"):
        j = json.loads(expect(run("check", small_plant, "--claims", FAST_CLAIM, "--scale", scale,
                                  "--threads", "1", "--json"), OK).stdout)
        counts.append(j["checks"][0]["trials"])
    assert counts[1] > counts[0]


@pytest.mark.parametrize("command,args", [
    ("simulate", ["--trials", "1000000000000", "--horizon", "10"]),
    ("simulate", ["--trials", "9000000000000000000", "--horizon", "10"]),
    ("certify", ["--trials", "1000000000000", "--horizon", "10", "--no-checks"]),
    ("check", ["--set", "simulation.trials=1000000000000",
               "--claims", "prop:estim-bound-all-time"]),
])
def test_trials_that_cannot_be_held_are_refused_at_once(command, args, small_plant, tmp_path):
    extra = ["--out", tmp_path / "report"] if command == "certify" else []
    expect_quick_bad_input([command, small_plant, *args, *extra, "--threads", "1"], tmp_path)


@pytest.mark.parametrize("trials", ["9000000000000000000", "2000000000000"])
@pytest.mark.parametrize("shard", ["1/2", "2/2", "1/1"])
def test_sharded_trials_beyond_the_shard_limit_are_refused_at_once(trials, shard, small_plant,
                                                                   tmp_path):
    # total * K overflowed int64 in the part's range (SIGSEGV), and a part the reader
    # refuses (more than 2^40 trials) was written after hours of work.
    expect_quick_bad_input(["simulate", small_plant, "--trials", trials, "--horizon", "10",
                            "--shard", shard, "--save", tmp_path / "s.h5", "--threads", "1"],
                           tmp_path)
    assert not (tmp_path / "s.h5").exists()


# ---- one exit-code rule --------------------------------------------------------

def hooked(label=FAST_CLAIM):
    return {HOOK: label}


def test_numerical_failure_in_a_check_exits_3_from_check(small_plant):
    r = expect(run("check", small_plant, "--claims", FAST_CLAIM, "--scale", "0.1",
                   "--threads", "1", "--json", env=hooked()), NUMERICAL)
    c = json.loads(r.stdout)["checks"][0]
    assert c["numerical_failure"] is True and c["verdict"] == "INCONCLUSIVE"


def test_numerical_failure_in_a_check_is_never_certified(small_plant, tmp_path):
    out = tmp_path / "report"
    expect(run("certify", small_plant, "--claims", FAST_CLAIM, "--scale", "0.1",
               "--threads", "1", "--out", out, env=hooked()), NUMERICAL)
    results = json.loads((out / "results.json").read_text())
    assert results["status"]["exit_code"] == NUMERICAL
    assert not results["status"]["verdict"].startswith("CERTIFIED")
    assert "**Certified.**" not in (out / "report.md").read_text()


LEDGER_FAST = ["--trials", "200", "--horizon", "2000", "--max-horizon", "4000", "--threads", "1"]


def test_numerical_failure_in_the_ledger_exits_3_and_writes_nothing(small_plant, tmp_path):
    out = tmp_path / "ledger"
    expect(run("ledger", small_plant, *LEDGER_FAST, "--out", out, env=hooked("ledger")), NUMERICAL)
    assert not out.exists()
    # The same run without the hook writes its files (so the hook is what failed it).
    expect(run("ledger", small_plant, *LEDGER_FAST, "--out", out), OK)
    assert (out / "ledger.json").is_file()


def test_numerical_failure_in_certify_ledger_exits_3_and_keeps_the_old_report(small_plant, tmp_path):
    out = tmp_path / "report"
    expect(run("certify", small_plant, "--no-checks", "--ledger", "--threads", "1", "--out", out), OK)
    before = digest_tree(out)
    expect(run("certify", small_plant, "--no-checks", "--ledger", "--threads", "1", "--out", out,
               env=hooked("ledger")), NUMERICAL)
    assert digest_tree(out) == before  # nothing half-written over the report


def test_a_refuted_claim_outranks_a_numerical_failure(small_plant):
    expect(run("check", small_plant, "--claims", FAST_CLAIM + ",lemma:unit-ball-error",
               "--scale", "0.1", "--threads", "1", "--perturb", FAST_CLAIM + "=0.5",
               env=hooked("lemma:unit-ball-error")), CHECK_FAILED)


@pytest.mark.parametrize("command", ["check", "certify"])
def test_numerical_failure_in_shards_exits_3_from_merge(command, small_plant, tmp_path):
    extra = ["--claims", FAST_CLAIM, "--scale", "0.1", "--threads", "1"]
    shards, codes = [], []
    for k in (1, 2):
        save = tmp_path / f"part{k}.h5"
        r = run(command, small_plant, *extra, "--shard", f"{k}/2", "--save", save, env=hooked())
        assert not r.signalled and r.returncode in (OK, NUMERICAL), r
        codes.append(r.returncode)
        shards.append(save)
    assert NUMERICAL in codes  # the part that ran the check exits 3, as the unsharded run
    out = tmp_path / "merged"
    args = ["merge", *shards] + (["--out", out] if command == "certify" else [])
    expect(run(*args), NUMERICAL)
    if command == "certify":
        results = json.loads((out / "results.json").read_text())
        assert results["status"]["exit_code"] == NUMERICAL


@needs_mpi
def test_numerical_failure_exits_3_from_mpi(small_plant, tmp_path):
    p = mpi("check", small_plant, "--claims", FAST_CLAIM, "--scale", "0.1", "--threads", "1",
            env=hooked())
    assert p.returncode == NUMERICAL, f"exit {p.returncode}: {p.stdout[-2000:]}{p.stderr[-2000:]}"


# ---- the Python module ---------------------------------------------------------

def python(code, timeout=120):
    """Runs `code` in a fresh interpreter (so that a signal is seen, not suffered);
    returns (exit status, stdout)."""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       errors="replace", timeout=timeout, env=dict(os.environ))
    assert p.returncode >= 0, f"python killed by signal {-p.returncode}: {p.stderr[-2000:]}"
    return p.returncode, p.stdout


RAISES = """
import boundcheck, sys
plant = {plant!r}
try:
    {call}
except Exception as e:
    print(type(e).__module__ + "." + type(e).__name__)
    print(",".join(c.__name__ for c in type(e).__mro__))
    sys.exit(0)
print("no exception")
"""


def raised(call, plant):
    rc, out = python(RAISES.format(plant=str(plant), call=call))
    assert rc == 0, out
    lines = out.strip().splitlines()
    assert lines[0] != "no exception", call
    return lines[0], lines[1].split(",")


@pytest.mark.parametrize("call", [
    "boundcheck.simulate(plant, trials=4, horizon=10, threads=100000)",
    "boundcheck.simulate(plant, trials=4, horizon=10, threads=-1)",
    "boundcheck.check(plant, claims=['lemma:sat-func-bound'], scale=0.1, threads=100000)",
    "boundcheck.certify(plant, {out!r}, no_checks=True, threads=100000)",
    "boundcheck.simulate(plant, trials=-5)",
    "boundcheck.simulate(plant, trials=0)",
    "boundcheck.simulate(plant, horizon=-3)",
    "boundcheck.simulate(plant, trials=10**12, horizon=10)",
    "boundcheck.certify(plant, {out!r}, trials=-5, no_checks=True)",
    "boundcheck.check(plant, claims=['lemma:sat-func-bound'], scale=1e20)",
])
def test_python_bad_values_raise_input_error(call, small_plant, tmp_path):
    name, mro = raised(call.format(out=str(tmp_path / "report")), small_plant)
    assert name == "boundcheck.InputError" and "ValueError" in mro, (name, mro)
    assert not (tmp_path / "report").exists()


@pytest.mark.parametrize("call", [
    "boundcheck.simulate(plant, trials='many')",
    "boundcheck.simulate(plant, threads=1.5)",
    "boundcheck.check(plant, claims=3)",
    "boundcheck.check(plant, alpha='x')",
    "boundcheck.certify(plant, {out!r}, trials='x', no_checks=True)",
    "boundcheck.certify(plant, {out!r}, threads=[1], no_checks=True)",
])
def test_python_wrong_types_raise_type_or_value_error(call, small_plant, tmp_path):
    name, mro = raised(call.format(out=str(tmp_path / "report")), small_plant)
    assert "TypeError" in mro or "ValueError" in mro, (name, mro)
    assert name != "builtins.RuntimeError"


def test_python_an_integer_beyond_int64_in_a_plant_dict_is_an_input_error(small_plant):
    # It was "RuntimeError: Unable to cast Python instance to C++ type".
    call = ("import tomllib; d = tomllib.load(open(plant, 'rb')); "
            "d['simulation']['trials'] = 10**30; boundcheck.load_plant(d)")
    name, mro = raised("exec(" + repr(call) + ")", small_plant)
    assert name == "boundcheck.InputError" and "ValueError" in mro, (name, mro)


def test_python_numerical_failure_in_a_check_raises_numerical_error(small_plant, monkeypatch):
    monkeypatch.setenv(HOOK, FAST_CLAIM)
    name, mro = raised("boundcheck.check(plant, claims=['lemma:sat-func-bound'], scale=0.1)",
                       small_plant)
    assert name == "boundcheck.NumericalError" and "ArithmeticError" in mro, (name, mro)


def test_python_numerical_failure_in_the_ledger_raises_numerical_error(small_plant, monkeypatch):
    monkeypatch.setenv(HOOK, "ledger")
    name, mro = raised("boundcheck.ledger(plant, trials=200, horizon=2000, max_horizon=4000, "
                       "threads=1)", small_plant)
    assert name == "boundcheck.NumericalError" and "ArithmeticError" in mro, (name, mro)


def test_python_numerical_failure_in_certify_raises_and_writes_no_certified_report(
        small_plant, tmp_path, monkeypatch):
    monkeypatch.setenv(HOOK, FAST_CLAIM)
    out = tmp_path / "report"
    name, _ = raised(f"boundcheck.certify(plant, {str(out)!r}, claims=['lemma:sat-func-bound'], "
                     "scale=0.1, threads=1)", small_plant)
    assert name == "boundcheck.NumericalError"
    # As the command: the report is written, NOT CERTIFIED, with exit code 3 in results.json.
    results = json.loads((out / "results.json").read_text())
    assert results["status"]["exit_code"] == NUMERICAL
    assert not results["status"]["verdict"].startswith("CERTIFIED")


# ---- --perturb: one value per claim, for a claim that runs ------------------------

@pytest.mark.parametrize("command", ["check", "certify"])
@pytest.mark.parametrize("perturb", [
    ["lemma:sat-func-bound=0.5", "lemma:sat-func-bound=2"],  # twice: one value was dropped
    ["lemma:sat-func-bound=2", "lemma:sat-func-bound=0.5"],
    ["eqn:combined-main-result-2=0.5"],                    # a claim that does not run
])
def test_a_perturbation_that_would_be_dropped_is_refused(command, perturb, small_plant, tmp_path):
    args = [command, small_plant, "--claims", "lemma:sat-func-bound", "--threads", "1"]
    for p in perturb:
        args += ["--perturb", p]
    if command == "certify":
        args += ["--out", tmp_path / "report"]
    expect(run(*args), BAD_INPUT)
    assert not (tmp_path / "report").exists()


def test_python_check_refuses_a_claim_perturbed_twice(small_plant):
    name, _ = raised("boundcheck.check(plant, claims=['lemma:sat-func-bound'], "
                     "perturb=['lemma:sat-func-bound=0.5', 'lemma:sat-func-bound=2'])",
                     small_plant)
    assert name == "boundcheck.InputError"


def test_python_certify_refuses_a_bool_for_an_integer_option(small_plant, tmp_path):
    # bool is an int to Python: trials=True ran a 1-trial report, exit 0.
    out = tmp_path / "report"
    name, _ = raised(f"boundcheck.certify(plant, {str(out)!r}, trials=True, no_checks=True)",
                     small_plant)
    assert name == "builtins.TypeError"
    assert not out.exists()


@pytest.mark.parametrize("call", [
    "boundcheck.check(plant, claims=[])",  # ran every claim; the command cannot say it
    "boundcheck.certify(plant, {out!r}, claims=[], threads=1)",
])
def test_python_refuses_an_empty_claim_list(call, small_plant, tmp_path):
    out = tmp_path / "report"
    name, _ = raised(call.format(out=str(out)), small_plant)
    assert name == "boundcheck.InputError"
    assert not out.exists()


def test_python_check_runs_a_claim_named_twice_once_as_the_command(small_plant):
    code = ("import boundcheck, sys\n"
            f"r = boundcheck.check({str(small_plant)!r}, claims=['lemma:sat-func-bound', "
            "'lemma:sat-func-bound'], scale=0.1, threads=1)\n"
            "print(len(r))\n")
    rc, out = python(code)
    assert rc == 0, out
    assert out.strip().splitlines()[-1] == "1"


# ---- --claims: one reading for check and certify ---------------------------------

@pytest.mark.parametrize("command", ["check", "certify"])
@pytest.mark.parametrize("claims", ["", ",", " , "])
def test_an_empty_claim_list_is_refused_before_any_work(command, claims, small_plant, tmp_path):
    # certify --claims '' ran every claim (its own comma splitter read "none" as "all").
    args = [command, small_plant, "--claims", claims, "--threads", "1"]
    if command == "certify":
        args += ["--out", tmp_path / "report"]
    expect_quick_bad_input(args, tmp_path)


@pytest.mark.parametrize("command", ["check", "certify"])
def test_claims_before_the_plant_file_do_not_take_it(command, small_plant, tmp_path):
    # check's --claims took every word after it, the plant file too ("plant is required").
    args = [command, "--claims", FAST_CLAIM, small_plant, "--scale", "0.1", "--threads", "1"]
    if command == "certify":
        args += ["--out", tmp_path / "report"]
    expect(run(*args), OK)
