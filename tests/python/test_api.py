"""The Python package as python-control users expect it (issue 30, item 1): plants that
change (set=, with_set, replace, to_dict, copy, pickle), results named as the HDF5 dump,
array_like inputs, one trial's trajectory, claims(), signatures and docstrings, errors in
Python's words, progress=, and two threads' first simulate calls (no deadlock)."""
import copy
import inspect
import json
import os
import pathlib
import pickle
import re
import subprocess
import sys
import tomllib
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import boundcheck
from conftest import BINARY, SOURCE_DIR, plant_path, run, run_json

EXAMPLE = plant_path("example")


# ---- plants that change ----------------------------------------------------------

def test_set_records_the_overrides_as_the_command_does():
    ours = boundcheck.bounds(EXAMPLE, set={"controller.u_max": 3.0})
    cli = run_json("bounds", EXAMPLE, "--set", "controller.u_max=3.0", "--json")
    assert ours == cli  # every key: quantities, source, overrides
    assert ours["overrides"] == ["controller.u_max=3.0"] and ours["source"] == EXAMPLE
    plant = boundcheck.load_plant(EXAMPLE, set={"controller.u_max": 3.0})
    assert plant.overrides == ("controller.u_max=3.0",) and plant.source == EXAMPLE
    assert plant.u_max == 3.0
    assert boundcheck.bounds(plant) == cli
    # The same through with_set, replace and the list form.
    base = boundcheck.load_plant(EXAMPLE)
    assert base.overrides == () and base.u_max == 2.48
    assert base.with_set({"controller.u_max": 3.0}) == plant
    assert base.replace(u_max=3.0) == plant
    assert base.with_set(["controller.u_max=3.0"]) == plant
    assert boundcheck.load_plant(plant) is plant
    # The plant as used names the override, as the command's copy beside a report does.
    assert "--set controller.u_max=3.0" in plant.toml.splitlines()[0]


def test_set_values_are_written_as_the_command_line_would_type_them():
    base = boundcheck.load_plant(EXAMPLE)
    p = base.with_set({"bound.delta": 0.1, "controller.kappa": 2, "bmsb.gamma_sb": 0.02,
                       "plant.x0": np.array([0.5, -0.25]), "disturbance.law": "gaussian",
                       "bmsb.certify": False})
    assert p.overrides == ("bound.delta=0.1", "controller.kappa=2", "bmsb.gamma_sb=0.02",
                           "plant.x0=[0.5, -0.25]", 'disturbance.law="gaussian"',
                           "bmsb.certify=false")
    np.testing.assert_array_equal(p.x0, [0.5, -0.25])
    cli = run_json("bounds", EXAMPLE, *sum((["--set", o] for o in p.overrides), []), "--json")
    assert boundcheck.bounds(p) == cli
    # A later value of one key replaces the earlier one (one assignment per key).
    q = p.with_set({"bound.delta": 0.2})
    assert q.overrides[-1] == "bound.delta=0.2" and "bound.delta=0.1" not in q.overrides
    assert q.delta == 0.2
    # A plant given as a dict changes the same way; its source stays "".
    d = base.to_dict()
    from_dict = boundcheck.load_plant(d, set={"controller.u_max": 3.0})
    assert from_dict.source == "" and from_dict.overrides == ("controller.u_max=3.0",)
    assert from_dict.u_max == 3.0 and from_dict.with_set({"controller.u_max": 2.0}).u_max == 2.0


def test_every_call_takes_set():
    s = {"controller.u_max": 3.0}
    sig_calls = [boundcheck.bounds, boundcheck.simulate, boundcheck.simulate_trial,
                 boundcheck.theorem_bound, boundcheck.check, boundcheck.certify,
                 boundcheck.ledger, boundcheck.load_plant]
    for f in sig_calls:
        assert "set" in inspect.signature(f).parameters, f.__name__
    r = boundcheck.simulate(EXAMPLE, trials=3, horizon=20, set=s)
    assert r["overrides"] == ["controller.u_max=3.0"]
    with pytest.raises(boundcheck.InputError, match=r"controller\.u_max"):
        boundcheck.bounds(EXAMPLE, set={"controller.u_max": -1.0})


def test_bad_overrides_are_input_errors_in_python_words():
    with pytest.raises(boundcheck.InputError) as info:
        boundcheck.load_plant(EXAMPLE, set=["u_max"])
    assert "--set" not in str(info.value) and "set 'u_max'" in str(info.value)
    with pytest.raises(boundcheck.InputError, match="umax"):
        boundcheck.load_plant(EXAMPLE, set={"controller.umax": 1.0})
    with pytest.raises(boundcheck.InputError, match="None"):
        boundcheck.load_plant(EXAMPLE, set={"controller.u_max": None})
    with pytest.raises(TypeError, match="set"):
        boundcheck.load_plant(EXAMPLE, set=3)
    with pytest.raises(TypeError, match="replace"):
        boundcheck.load_plant(EXAMPLE).replace(umax=3.0)


@pytest.mark.parametrize("overrides, match", [
    ({"controller.u_max=1\n[plant]\nA": 2.0}, "holds '='"),  # a key that would move the split
    ({"controller u_max": 2.0}, "TABLE.KEY"),
    ({"controller.u_max": 10**30}, "integer"),
    ({"controller.u_max": [[[]]] * 2}, "u_max"),
    ({"controller.u_max": object()}, "Python object"),
    ({"controller.excitation_law": "uniform-ball\n[plant]"}, "excitation_law"),
])
def test_adversarial_set_values_are_input_errors(overrides, match):
    with pytest.raises(boundcheck.InputError, match=match):
        boundcheck.load_plant(EXAMPLE, set=overrides)


def test_a_string_value_is_one_toml_string():
    # A newline or a quote inside a value stays inside the string (TomlString escapes it).
    d = boundcheck.load_plant(EXAMPLE).to_dict()
    with pytest.raises(boundcheck.InputError, match="law"):
        boundcheck.load_plant(d, set={"disturbance.law": 'gaussian"\n[x]\ny="1'})
    assert boundcheck.load_plant(EXAMPLE).replace(bmsb__p=0.1).overrides == ("bmsb.p=0.1",)


def test_toml_text_is_not_taken_for_a_path(tmp_path):
    text = pathlib.Path(EXAMPLE).read_text()
    from_text = boundcheck.load_plant(text)
    assert from_text.name == "example" and from_text.source == ""
    assert boundcheck.bounds(from_text)["quantities"] == boundcheck.bounds(EXAMPLE)["quantities"]
    with pytest.raises(boundcheck.InputError, match="not well-formed TOML"):
        boundcheck.load_plant(text.replace("[plant]", "[plant"))
    # One line that reads as TOML and names no file: said so.
    with pytest.raises(boundcheck.InputError, match="reads as TOML text"):
        boundcheck.load_plant('name = "x"')
    # A pathlib.Path and a str path are paths.
    assert boundcheck.load_plant(pathlib.Path(EXAMPLE)) == boundcheck.load_plant(EXAMPLE)
    with pytest.raises(TypeError, match="must be a path"):
        boundcheck.load_plant(3.0)


def test_to_dict_reads_back_as_the_same_plant():
    p = boundcheck.load_plant(EXAMPLE, set={"controller.u_max": 3.0})
    d = p.to_dict()
    assert d["controller"]["u_max"] == 3.0 and d["plant"]["A"] == [[0.5657, 0.5657], [-0.5657, 0.5657]]
    again = boundcheck.load_plant(d)
    assert boundcheck.bounds(again)["quantities"] == boundcheck.bounds(p)["quantities"]


def test_copy_and_pickle_keep_the_plant_and_its_record():
    p = boundcheck.load_plant(EXAMPLE, set={"controller.u_max": 3.0})
    for q in (copy.copy(p), copy.deepcopy(p), pickle.loads(pickle.dumps(p))):
        assert q == p and q.overrides == p.overrides and q.source == p.source
        assert q.toml == p.toml
        np.testing.assert_array_equal(q.A, p.A)
    # Unpickling reads no file: the plant as used travels with it.
    unpickled = pickle.loads(pickle.dumps(boundcheck.load_plant(dict(p.to_dict()))))
    assert boundcheck.bounds(unpickled)["quantities"] == boundcheck.bounds(p)["quantities"]
    assert p != boundcheck.load_plant(EXAMPLE)


def _simulate_in_a_worker(plant):
    r = boundcheck.simulate(plant, trials=8, horizon=60, seed=5, threads=1)
    return r["overrides"], r["state_norm"]


def test_a_plant_goes_to_a_process_pool():
    p = boundcheck.load_plant(EXAMPLE, set={"controller.u_max": 3.0})
    here = _simulate_in_a_worker(p)
    with ProcessPoolExecutor(max_workers=2) as pool:
        there = list(pool.map(_simulate_in_a_worker, [p, p.replace(u_max=2.9)]))
    assert there[0][0] == ["controller.u_max=3.0"] and there[1][0] == ["controller.u_max=2.9"]
    np.testing.assert_array_equal(there[0][1], here[1])


# ---- results: C order, the dump's names, array_like inputs ------------------------

def dump_writer_names():
    """The dataset and grid names app/shard/result_h5.cc writes."""
    with open(os.path.join(SOURCE_DIR, "app", "shard", "result_h5.cc")) as f:
        text = f.read()
    matrices = re.findall(r'H5Matrix::Create\(\s*group,\s*"(\w+)"', text)
    grids = re.findall(r'g\.WriteInts\("(\w+)"', text)
    return set(matrices) | set(grids)


def test_result_arrays_are_the_dump_names_both_ways(tmp_path):
    import h5py

    names = set(boundcheck.RESULT_ARRAYS)
    # The writer's names, from its source: each one is a result array, and back (the
    # per-curve first_violation is written only for --bound curves, which simulate()
    # does not take).
    assert dump_writer_names() - {"first_violation"} == names
    r = boundcheck.simulate(EXAMPLE, trials=6, horizon=120, seed=4, threads=1)
    dump = tmp_path / "d.h5"
    run("simulate", EXAMPLE, "--trials", "6", "--horizon", "120", "--seed", "4", "--dump", str(dump))
    with h5py.File(dump, "r") as f:
        [group] = [f[k] for k in f.keys()] if "t" not in f else [f]
        in_dump = {k for k in group.keys() if isinstance(group[k], h5py.Dataset)}
        assert in_dump == names
        for name in names:
            ours = r[name]
            theirs = np.asarray(group[name])
            if name == "max_abs_u":
                theirs = theirs.reshape(-1)
            assert ours.flags["C_CONTIGUOUS"], name
            np.testing.assert_array_equal(ours, theirs, err_msg=name)
    assert "subsampled_norm" not in r  # the old name


def test_arrays_are_c_ordered():
    r = boundcheck.simulate(EXAMPLE, trials=5, horizon=50, threads=1)
    for name in boundcheck.RESULT_ARRAYS:
        assert isinstance(r[name], np.ndarray) and r[name].flags["C_CONTIGUOUS"], name
    p = boundcheck.load_plant(EXAMPLE)
    assert p.A.flags["C_CONTIGUOUS"] and p.B.shape == (2, 1) and p.B.flags["C_CONTIGUOUS"]


def test_theorem_bound_takes_array_like():
    b = boundcheck.bounds(EXAMPLE)
    q = b["quantities"]

    def expected(tau):
        tau = np.asarray(tau, dtype=float)
        return np.log(2 / b["delta"]) + np.logaddexp(q["log_K"] + tau * np.log(q["lambda"]),
                                                     np.log(q["N3"]))

    scalar = boundcheck.theorem_bound(EXAMPLE, 10)
    assert np.ndim(scalar) == 0 and float(scalar) == pytest.approx(float(expected(10)), rel=1e-12)
    one = boundcheck.theorem_bound(EXAMPLE, [0, 1, 1e3])
    assert one.shape == (3,)
    np.testing.assert_allclose(one, expected([0, 1, 1e3]), rtol=1e-12)
    grid = np.array([[0.0, 1.0], [1e3, 1e18]])
    two = boundcheck.theorem_bound(EXAMPLE, grid.T)  # a non-contiguous view
    assert two.shape == (2, 2)
    np.testing.assert_allclose(two, expected(grid.T), rtol=1e-12)
    with pytest.raises(TypeError, match="tau"):
        boundcheck.theorem_bound(EXAMPLE, "soon")


def test_simulate_takes_times_as_an_array():
    r = boundcheck.simulate(EXAMPLE, trials=2, horizon=100, times=np.array([17, 33]), threads=1)
    assert 17 in r["t"] and 33 in r["t"]
    with pytest.raises(TypeError, match="times"):
        boundcheck.simulate(EXAMPLE, trials=2, horizon=100, times=[1.5])


def test_simulate_takes_the_instruction_set_and_every_choice_gives_the_same_numbers():
    base = boundcheck.simulate(EXAMPLE, trials=20, horizon=60, threads=1, isa="v3")
    assert base["isa"] == "x86-64-v3"
    flags = pathlib.Path("/proc/cpuinfo").read_text() if pathlib.Path("/proc/cpuinfo").exists() else ""
    choices = ["auto"] + (["v4"] if " avx512f" in flags and " avx512dq" in flags else [])
    for isa in choices:
        r = boundcheck.simulate(EXAMPLE, trials=20, horizon=60, threads=1, isa=isa)
        np.testing.assert_array_equal(r["state_norm"], base["state_norm"])
        assert r["grid"] == base["grid"]
    with pytest.raises(boundcheck.InputError, match="isa is 'v9', but must be auto, v3 or v4"):
        boundcheck.simulate(EXAMPLE, trials=2, horizon=10, isa="v9")


# ---- one trial's trajectory ------------------------------------------------------

def test_simulate_trial_is_the_replay_of_the_command():
    r = boundcheck.simulate_trial(EXAMPLE, 3, horizon=40, seed=7)
    out, _ = run("simulate", EXAMPLE, "--replay", "3", "--horizon", "40", "--seed", "7",
                 "--trajectory", "-")
    rows = [line.split(",") for line in out.strip().splitlines()[1:]]
    n, m = 2, 1
    assert r["X"].shape == (41, n) and r["U"].shape == (40, m) and r["W"].shape == (40, n)
    assert r["V"].shape == (40, m) and list(r["t"]) == list(range(41))
    for row in rows:
        t = int(row[0])
        np.testing.assert_array_equal(r["X"][t], [float(v) for v in row[1:1 + n]])
        if t < 40:
            np.testing.assert_array_equal(r["U"][t], [float(v) for v in row[1 + n:1 + n + m]])
            np.testing.assert_array_equal(r["W"][t], [float(v) for v in row[1 + n + m:1 + 2 * n + m]])
    # Bit for bit the batch's trial 3.
    batch = boundcheck.simulate(EXAMPLE, trials=5, horizon=40, seed=7, threads=1)
    norms = np.linalg.norm(r["X"], axis=1)
    np.testing.assert_allclose(norms[batch["t"]], batch["state_norm"][3], rtol=1e-15)
    # |X_t| as the engine computes it (the CSV's last column) is the batch's, bit for bit.
    csv_norm = {int(row[0]): float(row[-1]) for row in rows}
    np.testing.assert_array_equal([csv_norm[t] for t in batch["t"]], batch["state_norm"][3])
    assert r["max_abs_u"] == batch["max_abs_u"][3] == np.abs(r["U"]).max()
    assert np.all(np.linalg.norm(r["U"], axis=1) <= 2.48 * (1 + 1e-12))
    unc = boundcheck.simulate_trial(EXAMPLE, 0, horizon=10, uncontrolled=True)
    assert unc["V"].shape == (0, m) and np.all(unc["U"] == 0)
    with pytest.raises(boundcheck.InputError, match="trial"):
        boundcheck.simulate_trial(EXAMPLE, -1)
    with pytest.raises(TypeError, match="trial"):
        boundcheck.simulate_trial(EXAMPLE, 1.0)


@pytest.mark.parametrize("call,where", [
    (lambda: boundcheck.simulate(EXAMPLE, trials=True, horizon=10), "simulate: trials is a Python bool"),
    (lambda: boundcheck.simulate(EXAMPLE, trials=2, horizon=np.bool_(True)), "simulate: horizon is a Python bool"),
    (lambda: boundcheck.simulate(EXAMPLE, trials=2, horizon=10, seed=False), "simulate: seed is a Python bool"),
    (lambda: boundcheck.simulate(EXAMPLE, trials=2.0, horizon=10), "simulate: trials is a Python float"),
    (lambda: boundcheck.simulate_trial(EXAMPLE, 0, horizon=True), "simulate_trial: horizon"),
    (lambda: boundcheck.check(EXAMPLE, "lemma:sat-func-bound", threads=True), "check: threads is a Python bool"),
    (lambda: boundcheck.check(EXAMPLE, "lemma:sat-func-bound", scale=True), "check: scale is a Python bool"),
    (lambda: boundcheck.check(EXAMPLE, "lemma:sat-func-bound", batch_size=True), "check: batch_size"),
    (lambda: boundcheck.ledger(EXAMPLE, trials=True), "ledger: trials is a Python bool"),
    (lambda: boundcheck.ledger(EXAMPLE, tau=True), "ledger: tau is a Python bool"),
])
def test_a_bool_is_not_taken_for_a_number(call, where):
    # True is an int to Python and to pybind11: trials=True used to run one trial.
    with pytest.raises(TypeError, match=where):
        call()


def test_a_bool_is_not_taken_for_a_number_by_certify(tmp_path):
    for kwargs, where in (({"trials": True}, "certify: trials"), ({"scale": True}, "certify: scale"),
                          ({"seed": np.bool_(False)}, "certify: seed")):
        with pytest.raises(TypeError, match=where):
            boundcheck.certify(EXAMPLE, tmp_path / "r", no_checks=True, **kwargs)
    assert not (tmp_path / "r").exists()
    # numpy integers and floats are numbers.
    r = boundcheck.simulate(EXAMPLE, trials=np.int64(2), horizon=np.int32(10), threads=np.uint8(1))
    assert r["trials"] == 2 and r["horizon"] == 10


# ---- claims, signatures, docstrings, errors --------------------------------------

def test_claims_lists_the_registered_labels_with_titles():
    listed = boundcheck.claims()
    labels = [c.label for c in listed]
    assert "lemma:sat-func-bound" in labels and "theorem:stability-bound-all-epsilon" in labels
    assert len(set(labels)) == len(labels)
    assert all(c.title and c.kind in ("deterministic", "probability", "expectation") for c in listed)
    r = boundcheck.check(EXAMPLE, claims=labels[0], scale=0.1, threads=1)
    assert r[0]["claim"] == labels[0] and r[0]["title"] == listed[0].title


PUBLIC = ["load_plant", "bounds", "simulate", "simulate_trial", "theorem_bound", "check",
          "certify", "ledger", "claims"]


@pytest.mark.parametrize("name", PUBLIC + ["Plant.with_set", "Plant.replace", "Plant.to_dict"])
def test_signatures_and_numpydoc(name):
    f = boundcheck
    for part in name.split("."):
        f = getattr(f, part)
    sig = inspect.signature(f)
    doc = inspect.getdoc(f)
    assert "Returns\n-------" in doc, name
    if name != "claims" and name != "Plant.to_dict":
        assert "Parameters\n----------" in doc, name
        for p in sig.parameters:
            if p not in ("self", "changes"):
                assert re.search(rf"\b{p}\b", doc), (name, p)
    if name not in ("claims", "Plant.to_dict"):
        assert "Raises\n------" in doc, name


def test_signature_defaults_are_the_commands():
    sig = inspect.signature(boundcheck.check)
    assert sig.parameters["alpha"].default == 0.05
    assert sig.parameters["claims"].default is None
    assert inspect.signature(boundcheck.simulate).parameters["threads"].default == 0
    with pytest.raises(TypeError, match="budget"):
        boundcheck.certify(EXAMPLE, "/nonexistent/r", budget=3)


def test_errors_are_in_python_words(tmp_path):
    assert issubclass(boundcheck.InputError, ValueError)
    assert issubclass(boundcheck.NumericalError, ArithmeticError)
    assert boundcheck.InputError.__module__ == "boundcheck"
    # A folder boundcheck did not make: "choose another --out" was the command's wording.
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(boundcheck.InputError) as info:
        boundcheck.certify(EXAMPLE, out, trials=2, horizon=20, no_checks=True)
    assert "--out" not in str(info.value) and "out" in str(info.value)
    # The certify report without checks says what the caller gave (its command line to
    # reproduce the run stays the command's).
    r = boundcheck.certify(EXAMPLE, tmp_path / "rep", trials=4, horizon=40, no_checks=True,
                           deterministic=True)
    text = json.dumps(r) + (tmp_path / "rep" / "report.md").read_text()
    assert "--no-checks was given" not in text and "no_checks=True was given" in text


# ---- progress= ---------------------------------------------------------------------

def test_progress_callable_sees_fractions_in_order():
    seen = []
    boundcheck.simulate(EXAMPLE, trials=2000, horizon=4000, threads=1, progress=seen.append)
    assert seen and seen[-1] == 1.0
    assert all(0.0 <= f <= 1.0 for f in seen) and seen == sorted(seen)
    checks = []
    boundcheck.check(EXAMPLE, claims=["lemma:sat-func-bound", "lemma:unit-ball-error"],
                     scale=0.1, threads=1, progress=checks.append)
    assert 0.0 in checks and 0.5 in checks and checks[-1] == 1.0 and checks == sorted(checks)


def test_progress_true_draws_a_bar_and_an_exception_from_progress_stops_the_run(capsys):
    boundcheck.simulate(EXAMPLE, trials=200, horizon=2000, threads=1, progress=True)
    err = capsys.readouterr().err
    assert "simulate" in err and "100%" in err

    class Stop(Exception):
        pass

    def stop(fraction):
        raise Stop()

    with pytest.raises(Stop):
        boundcheck.simulate(EXAMPLE, trials=20000, horizon=1000000, threads=1, progress=stop)
    with pytest.raises(TypeError, match="progress"):
        boundcheck.simulate(EXAMPLE, trials=2, horizon=10, progress="yes")


def test_progress_on_certify_and_an_interrupt_from_progress_stops_check(tmp_path):
    seen = []
    boundcheck.certify(EXAMPLE, tmp_path / "r", trials=2000, horizon=2000, no_checks=True,
                       deterministic=True, threads=1, progress=seen.append)
    assert seen[-1] == 1.0 and seen == sorted(seen)

    def interrupt(fraction):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        boundcheck.check(EXAMPLE, claims=["lemma:sat-func-bound", "lemma:unit-ball-error"],
                         scale=0.1, threads=1, progress=interrupt)


def test_certify_progress_runs_through_the_checks_and_ctrl_c_stops_them(tmp_path):
    # The simulation takes [0, 0.1), the two checks [0.1, 0.55) and [0.55, 1]: one fraction
    # for the whole call, never going back.
    seen = []
    boundcheck.certify(EXAMPLE, tmp_path / "r", trials=200, horizon=200, scale=0.2,
                       claims=["lemma:sat-func-bound", "prop:estim-bound"], deterministic=True,
                       threads=1, progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0
    assert 0.1 in seen and 0.55 in seen
    assert any(0.55 < f < 1.0 for f in seen)  # inside prop:estim-bound's trials

    def interrupt_in_checks(fraction):
        if fraction >= 0.1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        boundcheck.certify(EXAMPLE, tmp_path / "stopped", trials=200, horizon=200, scale=0.05,
                           claims=["lemma:sat-func-bound", "prop:estim-bound"], threads=1,
                           progress=interrupt_in_checks)
    assert not (tmp_path / "stopped").exists()  # nothing committed


def test_certify_ledger_writes_the_ledger_as_the_command_does(tmp_path):
    # certify(ledger=True) is certify --ledger: the section, ledger.md, the two figures and
    # results["ledger"]; its measurements take the last tenth of the progress.
    seen = []
    r = boundcheck.certify(EXAMPLE, tmp_path / "r", trials=200, horizon=2000, no_checks=True,
                           ledger=True, deterministic=True, threads=1, progress=seen.append)
    assert isinstance(r["ledger"], dict) and r["ledger"]["links"]
    for name in ("ledger.md", "fig-ledger-waterfall.svg", "fig-ledger-tornado.svg"):
        assert (tmp_path / "r" / name).is_file(), name
    assert seen == sorted(seen) and seen[-1] == 1.0
    assert any(0.9 <= f < 1.0 for f in seen) and not any(f > 0.9 for f in seen[:1])
    with pytest.raises(TypeError, match="ledger"):
        boundcheck.certify(EXAMPLE, tmp_path / "s", no_checks=True, ledger="yes")


def test_progress_true_without_tqdm_prints_a_line():
    code = ("import sys; sys.modules['tqdm'] = None\n"
            "import boundcheck\n"
            f"boundcheck.simulate({EXAMPLE!r}, trials=200, horizon=2000, threads=1, progress=True)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "simulate: 100%" in p.stderr


# ---- two threads' first simulate calls, before numpy was imported ------------------

FIRST_CALLS = """
import sys, threading
assert "numpy" not in sys.modules
{load}
barrier = threading.Barrier(2)
results = []
def first_call():
    barrier.wait()
    results.append(simulate({plant!r}, trials=400, horizon=400, threads=1))
threads = [threading.Thread(target=first_call) for _ in range(2)]
for t in threads: t.start()
for t in threads: t.join()
print(len(results))
"""


@pytest.mark.parametrize("load", ["package", "extension"])
def test_two_threads_first_simulate_calls_do_not_deadlock(load):
    if load == "package":
        code = FIRST_CALLS.format(load="from boundcheck import simulate", plant=EXAMPLE)
    else:
        # The extension alone, without the package's __init__ (which imports numpy).
        ext = next(pathlib.Path(boundcheck._core.__file__).parent.glob("_boundcheck*"))
        code = FIRST_CALLS.format(plant=EXAMPLE, load=(
            "import importlib.util\n"
            f"spec = importlib.util.spec_from_file_location('_boundcheck', {str(ext)!r})\n"
            "core = importlib.util.module_from_spec(spec); spec.loader.exec_module(core)\n"
            "plant = core.plant_from_file({plant!r}, [])\n"
            "def simulate(path, **kw):\n"
            "    return core.simulate(plant, kw['trials'], kw['horizon'], None, kw['threads'], None, False, 'auto', None)\n"
        ).replace("{plant!r}", repr(EXAMPLE)))
    # Without the fix the "extension" case hung here every time (checked by building the
    # extension without its numpy initialisation); each run takes about a second.
    for _ in range(3):
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        assert p.returncode == 0, p.stderr
        assert p.stdout.strip() == "2"


# ---- the slack ledger (issue 27's command) -------------------------------------------

def test_ledger_equals_ledger_json():
    options = ["--trials", "200", "--horizon", "2000", "--max-horizon", "4000"]
    ours = boundcheck.ledger(EXAMPLE, trials=200, horizon=2000, max_horizon=4000, threads=1,
                             set={"controller.u_max": 2.6})
    cli = run_json("ledger", EXAMPLE, "--json", *options, "--set", "controller.u_max=2.6")
    assert ours == cli and ours["overrides"] == ["controller.u_max=2.6"]
    with pytest.raises(boundcheck.InputError, match="tau"):
        boundcheck.ledger(EXAMPLE, tau=-1.0)
