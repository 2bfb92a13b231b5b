"""The Python module boundcheck (python/, docs/python.md): each call returns what
the command's JSON output holds, for the same plant and settings."""
import _thread
import json
import os
import threading
import time
import tomllib

import numpy as np
import pytest

import boundcheck
from conftest import plant_path, run_json

EXAMPLE = plant_path("example")


def example_dict(numpy_matrices=True):
    """example.toml as a dict, its matrices as numpy arrays."""
    with open(EXAMPLE, "rb") as f:
        d = tomllib.load(f)
    if numpy_matrices:
        for table, key in [("plant", "A"), ("plant", "B"), ("plant", "x0"),
                           ("disturbance", "covariance"), ("controller", "A0"),
                           ("controller", "B0")]:
            d[table][key] = np.array(d[table][key])
    return d


def without_source(bounds_json):
    """A bounds dict without the keys that name where the plant came from."""
    return {k: v for k, v in bounds_json.items() if k not in ("source",)}


def test_load_plant_from_path_dict_and_json_file(tmp_path):
    from_path = boundcheck.load_plant(EXAMPLE)
    assert (from_path.name, from_path.n, from_path.m, from_path.kappa) == ("example", 2, 1, 2)
    np.testing.assert_array_equal(from_path.A, [[0.5657, 0.5657], [-0.5657, 0.5657]])
    from_dict = boundcheck.load_plant(example_dict())
    json_file = tmp_path / "example.json"
    json_file.write_text(json.dumps(example_dict(numpy_matrices=False)))
    from_json = boundcheck.load_plant(str(json_file))
    reference = without_source(boundcheck.bounds(from_path))
    assert without_source(boundcheck.bounds(from_dict)) == reference
    assert without_source(boundcheck.bounds(from_json)) == reference
    # A path-like object works as well.
    assert boundcheck.load_plant(json_file).name == "example"


def test_bad_input_is_a_value_error_naming_the_key():
    d = example_dict()
    d["controller"]["u_max"] = -1.0
    with pytest.raises(ValueError, match=r"key 'controller\.u_max' is -1, but must be > 0"):
        boundcheck.load_plant(d)
    with pytest.raises(boundcheck.InputError):
        boundcheck.load_plant(d)
    d = example_dict()
    d["plant"]["A"] = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match=r"key 'plant\.A' is a 2 x 3 matrix, but must be square"):
        boundcheck.load_plant(d)
    d = example_dict()
    d["controller"]["umax"] = 2.0
    with pytest.raises(ValueError, match=r"did you mean 'u_max'"):
        boundcheck.load_plant(d)
    with pytest.raises(ValueError, match="does not exist"):
        boundcheck.load_plant("no/such/plant.toml")
    assert issubclass(boundcheck.InputError, ValueError)


def test_bounds_equals_bounds_json():
    b = boundcheck.bounds(EXAMPLE)
    assert b == run_json("bounds", EXAMPLE, "--json")
    full = boundcheck.bounds(EXAMPLE, certified_alternative=True, design=True)
    assert full == run_json("bounds", EXAMPLE, "--json", "--all")
    assert full["not_computed"] == {} and b["not_computed"]
    # theorem_bound: eqn:cor-stability-bound-all-epsilon-main-bound from the same quantities.
    q = b["quantities"]
    tau = np.array([0.0, 1.0, 1e3, 1e18])
    expected = np.log(2 / b["delta"]) + np.logaddexp(q["log_K"] + tau * np.log(q["lambda"]),
                                                     np.log(q["N3"]))
    np.testing.assert_allclose(boundcheck.theorem_bound(EXAMPLE, tau), expected, rtol=1e-12)


def test_simulate_equals_simulate_json():
    r = boundcheck.simulate(EXAMPLE, trials=40, horizon=300, seed=7, threads=2, times=[17])
    cli = run_json("simulate", EXAMPLE, "--trials", "40", "--horizon", "300", "--seed", "7",
                   "--times", "17", "--json")
    assert r["grid"] == cli["grid"]
    for key in ("seed", "trials", "horizon", "mode", "kernel", "format", "version"):
        assert r[key] == cli[key]
    t = r["t"]
    assert list(t) == [row["t"] for row in cli["grid"]] and 17 in t
    assert r["state_norm"].shape == (40, len(t))
    assert r["estimation_error"].shape == (40, len(t))
    assert r["max_abs_u"].shape == (40,)
    assert np.all(r["max_abs_u"] <= boundcheck.load_plant(EXAMPLE).u_max * (1 + 1e-12))
    # The grid's quantiles are those of the arrays (inverse empirical CDF).
    for g, row in enumerate(cli["grid"]):
        column = r["state_norm"][:, g]
        assert np.quantile(column, 0.5, method="inverted_cdf") == row["median"]
        assert np.quantile(column, 0.9, method="inverted_cdf") == row["p90"]
    assert np.all(r["state_norm"][:, 0] == np.linalg.norm([1.0, 1.0]))
    # Results do not depend on the thread count.
    one = boundcheck.simulate(EXAMPLE, trials=40, horizon=300, seed=7, threads=1, times=[17])
    np.testing.assert_array_equal(one["state_norm"], r["state_norm"])
    unc = boundcheck.simulate(EXAMPLE, trials=3, horizon=50, uncontrolled=True)
    assert unc["mode"] == "uncontrolled" and np.all(unc["max_abs_u"] == 0.0)


def test_check_equals_check_json():
    claims = ["lemma:sat-func-bound", "lemma:unit-ball-error"]
    r = boundcheck.check(EXAMPLE, claims=claims, seed=3, scale=0.2)
    cli = run_json("check", EXAMPLE, "--claims", ",".join(claims), "--seed", "3", "--scale",
                   "0.2", "--json")
    assert [c["claim"] for c in r] == claims
    assert r == cli["checks"]
    # A negative control through perturb fails the claim.
    low = boundcheck.check(EXAMPLE, claims=["lemma:sat-func-bound"], perturb={"lemma:sat-func-bound": 0.5},
                           seed=3, scale=0.2)
    assert low[0]["verdict"] == "FAIL"
    with pytest.raises(ValueError, match="lemma:nope"):
        boundcheck.check(EXAMPLE, claims=["lemma:nope"])


def test_check_takes_the_stopping_design_as_the_command_does():
    claim = ["prop:stability-random-varying-param"]
    anytime = boundcheck.check(EXAMPLE, claims=claim, seed=3, scale=0.2, batch_size=20)
    cli = run_json("check", EXAMPLE, "--claims", claim[0], "--seed", "3", "--scale", "0.2",
                   "--batch-size", "20", "--json")
    assert anytime == cli["checks"]
    seq = anytime[0]["sequential"]
    assert seq["batch_size"] == 20 and seq["trials_used"] == sum(seq["trials_per_batch"])
    fixed = boundcheck.check(EXAMPLE, claims=claim, seed=3, scale=0.2, stopping="fixed")
    assert "sequential" not in fixed[0] and fixed[0]["trials"] == seq["budget"]
    with pytest.raises(ValueError, match="stopping"):
        boundcheck.check(EXAMPLE, claims=claim, stopping="sometimes")
    with pytest.raises(ValueError, match="batch_size"):
        boundcheck.check(EXAMPLE, claims=claim, batch_size=0)


def test_certify_returns_results_json(tmp_path, schemas):
    from conftest import validate

    out = tmp_path / "report"
    r = boundcheck.certify(EXAMPLE, str(out), trials=20, horizon=200, no_checks=True,
                           deterministic=True)
    with open(out / "results.json") as f:
        assert r == json.load(f)
    assert r["format"] == "boundcheck.results" and r["version"] == 1
    validate(r, schemas["results"])
    assert (out / "report.md").exists() and (out / "plant.toml").exists()
    # A real signature (issue 30): an unknown keyword is Python's TypeError.
    with pytest.raises(TypeError, match="trails"):
        boundcheck.certify(EXAMPLE, str(tmp_path / "x"), trails=3)


def test_long_calls_release_the_gil_and_stop_on_ctrl_c():
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.01)

    t = threading.Thread(target=ticker)
    t.start()
    boundcheck.simulate(EXAMPLE, trials=4000, horizon=5000, threads=1)
    stop.set()
    t.join()
    assert len(ticks) > 5  # the ticker ran while the simulation held no GIL

    # Ctrl-C (SIGINT to the main thread) during a long simulation stops it.
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        boundcheck.simulate(EXAMPLE, trials=20000, horizon=1000000, threads=1)
    timer.join()


def test_counts_and_threads_are_checked_before_any_work(tmp_path):
    # simulate(trials=-5) used to run the plant file's trials.
    for kwargs in ({"trials": -5}, {"trials": 0}, {"horizon": -1}, {"threads": -1},
                   {"threads": 100000}, {"trials": 10**12, "horizon": 10}):
        with pytest.raises(boundcheck.InputError):
            boundcheck.simulate(EXAMPLE, **kwargs)
    with pytest.raises(boundcheck.InputError):
        boundcheck.check(EXAMPLE, claims=["lemma:sat-func-bound"], threads=100000)
    with pytest.raises(boundcheck.InputError):
        boundcheck.check(EXAMPLE, claims=["lemma:sat-func-bound"], scale=1e20)
    with pytest.raises(boundcheck.InputError):
        boundcheck.certify(EXAMPLE, str(tmp_path / "r"), no_checks=True, threads=100000)
    assert not (tmp_path / "r").exists()


def test_wrong_argument_types_are_type_errors_naming_the_argument(tmp_path):
    with pytest.raises(TypeError, match="trials"):
        boundcheck.certify(EXAMPLE, str(tmp_path / "r"), trials="many", no_checks=True)
    with pytest.raises(TypeError, match="no_checks"):
        boundcheck.certify(EXAMPLE, str(tmp_path / "r"), no_checks="yes")
    with pytest.raises(TypeError):
        boundcheck.simulate(EXAMPLE, trials="many")
    with pytest.raises(TypeError, match="perturb"):
        boundcheck.check(EXAMPLE, claims=["lemma:sat-func-bound"], perturb=3)


def test_a_numerical_failure_in_a_check_raises_numerical_error(monkeypatch):
    # The test hook of checks/registry.cc (docs/checker.md, "Exit codes").
    assert issubclass(boundcheck.NumericalError, ArithmeticError)
    monkeypatch.setenv("BOUNDCHECK_TEST_NUMERICAL_FAILURE", "lemma:sat-func-bound")
    with pytest.raises(boundcheck.NumericalError) as info:
        boundcheck.check(EXAMPLE, claims=["lemma:sat-func-bound"], scale=0.1)
    [result] = info.value.results
    assert result["numerical_failure"] is True and result["verdict"] == "INCONCLUSIVE"


def test_the_options_of_the_checks_read_as_the_commands():
    # One definition per option (app/report/check_run.h): the keyword's help is the
    # command's --help line, and certify() lists every keyword it reads.
    from conftest import run
    out, _ = run("check", "--help")
    for help_text in ["per-check and family-wise error level, in (0, 0.5)",
                      "multiplies the checks' trial counts and search budgets, in (0, 1000]"]:
        assert help_text in out
        assert help_text in boundcheck.check.__doc__
    for keyword in ["trials", "horizon", "seed", "threads", "scale", "alpha", "claims",
                    "perturb", "no_checks", "uncontrolled", "deterministic"]:
        assert keyword in boundcheck.certify.__doc__
    with pytest.raises(TypeError, match="budget"):
        boundcheck.certify(EXAMPLE, "/nonexistent/r", budget=3)
