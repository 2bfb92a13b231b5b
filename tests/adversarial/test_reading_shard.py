"""Crossing 1b, reading shard files and summary inputs: `boundcheck merge`
(app/shard/, app/cli/merge_command.cc) and the results.json that `summary`
reads (app/report/summary_page_input.cc); docs/cluster.md, "What merge checks".
Issue 26, classes 3, 4, 7, 8, 10 and 12 as they concern shards, merge and
summary.

A shard file is as untrusted as a plant file: a node can crash mid-write, a
file can be copied from elsewhere or forged. Each case starts from valid shards
made by the built command, forges a copy with h5py, and asserts behaviour:
exit 2 for anything the unsharded run could not have produced (3 for NaN or
inf simulation data, as the unsharded run ends), no signal, nothing written,
bounded time and memory. No case asserts wording.
"""
import json
import os
import resource
import shutil
import subprocess
import threading

import pytest

from conftest import (BAD_INPUT, BINARY, FAST, NUMERICAL, OK, SMALL_PLANT, Result, expect, run)

h5py = pytest.importorskip("h5py")
import numpy as np  # noqa: E402  (h5py needs numpy)

MEMORY_LIMIT = 2 << 30  # bytes of address space a merge may use here
TRIALS = 10
# A Monte Carlo probability check (a simulation part), a sample-based check
# (samples parts) and a deterministic search (a whole part).
CHECK_CLAIMS = ["--claims", "lemma:sat-func-bound,prop:stability-random-varying-param,"
                "lemma:stability-deterministic-param", "--scale", "0.02"]


def digest_tree(root):
    """{relative path: (kind, size, mtime_ns, inode)} of everything below root; never opens
    a file (conftest's digest_tree reads files, which blocks on a FIFO)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        for name in dirnames + filenames:
            p = os.path.join(dirpath, name)
            st = os.lstat(p)
            out[os.path.relpath(p, root)] = (st.st_mode, st.st_size, st.st_mtime_ns, st.st_ino)
    return out


def limited():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def run_limited(*args, cwd, timeout=60):
    """The command under a memory limit and a timeout (a hang fails the case)."""
    p = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                       timeout=timeout, preexec_fn=limited, errors="replace",
                       stdin=subprocess.DEVNULL)
    return Result(p)


@pytest.fixture(scope="module")
def shards(tmp_path_factory):
    """Valid shards 1/2 and 2/2 of a simulate, a check and a certify run of SMALL_PLANT,
    and the simulate shard 2/2 of another plant."""
    d = tmp_path_factory.mktemp("shards")
    (d / "plant.toml").write_text(SMALL_PLANT)
    (d / "other.toml").write_text(SMALL_PLANT.replace("x0 = [1.0, 1.0]", "x0 = [1.0, 0.5]"))
    out = {}
    for k in (1, 2):
        for cmd, extra in (("simulate", []), ("check", CHECK_CLAIMS),
                           ("certify", FAST + ["--out", "rep"])):
            f = f"{cmd}{k}.h5"
            trials = ["--trials", TRIALS] if cmd != "check" else []
            threads = [] if cmd == "certify" else ["--threads", "1"]  # FAST has it
            expect(run(cmd, "plant.toml", *trials, *threads, *extra,
                       "--shard", f"{k}/2", "--save", f, cwd=d, timeout=120), OK)
            out[(cmd, k)] = d / f
    expect(run("simulate", "other.toml", "--trials", TRIALS, "--threads", "1", "--shard", "2/2",
               "--save", "other2.h5", cwd=d), OK)
    out["other"] = d / "other2.h5"
    return out


def forge(tmp_path, src, name, change):
    """A copy of shard `src` as tmp_path/name, changed by change(h5py.File)."""
    dst = tmp_path / name
    shutil.copyfile(src, dst)
    with h5py.File(dst, "r+") as f:
        change(f)
    return dst


def merge(tmp_path, *files, code, extra=()):
    """`merge FILES` in a folder of its own: the exit code, no signal, nothing written."""
    work = tmp_path / "work"
    work.mkdir(exist_ok=True)
    before = digest_tree(tmp_path)
    r = expect(run_limited("merge", *files, *extra, cwd=work), code)
    if code != OK:
        assert digest_tree(tmp_path) == before, "a refused merge wrote or changed files"
    return r


def part(f, i=0):
    return f["parts"][str(i)]


def parts_of_kind(f, kind):
    return [g for g in f["parts"].values() if g.attrs["kind"] == kind]


def set_string_array(obj, name, count=64):
    """An array of strings where one string is expected (issue 26, class 3)."""
    del obj.attrs[name]
    obj.attrs.create(name, np.array(["A" * 200] * count, dtype=h5py.string_dtype()))


# ---- the valid shards merge (the fixture and the checks below let them through) ----

def test_valid_shards_of_each_command_merge(shards, tmp_path):
    merge(tmp_path, shards[("simulate", 2)], shards[("simulate", 1)], code=OK)
    merge(tmp_path, shards[("check", 1)], shards[("check", 2)], code=OK)
    r = merge(tmp_path, shards[("certify", 1)], shards[("certify", 2)], code=OK,
              extra=["--out", tmp_path / "merged"])
    assert (tmp_path / "merged" / "results.json").is_file(), r


# ---- class 3: forged attribute types never reach a buffer ----

@pytest.mark.parametrize("cmd", ["simulate", "check", "certify"])
@pytest.mark.parametrize("where,name", [("root", "command"), ("root", "plant"),
                                        ("root", "options"), ("part", "key"),
                                        ("part", "kind"), ("part", "plant_name")])
def test_string_attribute_forged_as_an_array_is_refused(shards, tmp_path, cmd, where, name):
    def change(f):
        obj = f if where == "root" else part(f)
        if name not in obj.attrs:  # a check shard's first part is whole: its simulation's
            obj = parts_of_kind(f, "simulation")[0]
        set_string_array(obj, name)
    bad = forge(tmp_path, shards[(cmd, 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[(cmd, 2)], code=BAD_INPUT)


@pytest.mark.parametrize("name,value", [("seed", "3"), ("shard_k", 1.5), ("shard_n", "2"),
                                        ("shard_k", np.array([1, 1, 1]))])
def test_root_attribute_of_another_type_is_refused(shards, tmp_path, name, value):
    def change(f):
        del f.attrs[name]
        f.attrs[name] = value
    bad = forge(tmp_path, shards[("check", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("check", 2)], code=BAD_INPUT)


@pytest.mark.parametrize("name,value", [("from", 0.5), ("trials", "5"), ("horizon", -100),
                                        ("curve_names", "not json"), ("curve_names", '[1, 2]'),
                                        ("curve_starts", np.array([1.5]))])
def test_part_attribute_of_another_type_is_refused(shards, tmp_path, name, value):
    def change(f):
        g = part(f)
        if name in g.attrs:
            del g.attrs[name]
        g.attrs[name] = value
    bad = forge(tmp_path, shards[("simulate", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("simulate", 2)], code=BAD_INPUT)


def test_options_with_a_duplicate_key_are_refused(shards, tmp_path):
    def change(f):
        text = f.attrs["options"]
        text = text if isinstance(text, str) else text.decode()
        f.attrs["options"] = text[:-1] + ', "trials": 10}'
    a = forge(tmp_path, shards[("simulate", 1)], "a.h5", change)
    b = forge(tmp_path, shards[("simulate", 2)], "b.h5", change)
    merge(tmp_path, a, b, code=BAD_INPUT)


@pytest.mark.parametrize("cmd,key,value", [("check", "claims", 5), ("check", "alpha", "x"),
                                           ("certify", "source", [1]),
                                           ("certify", "trials", "10"),
                                           ("simulate", "example", 3),
                                           ("simulate", "overrides", [1])])
def test_options_of_another_type_are_refused(shards, tmp_path, cmd, key, value):
    """A forged option type was a library exception's text and exit 3 (class 10)."""
    def change(f):
        options = json.loads(f.attrs["options"])
        options[key] = value
        f.attrs["options"] = json.dumps(options)
    a = forge(tmp_path, shards[(cmd, 1)], "a.h5", change)
    b = forge(tmp_path, shards[(cmd, 2)], "b.h5", change)
    merge(tmp_path, a, b, code=BAD_INPUT,
          extra=["--out", tmp_path / "merged"] if cmd == "certify" else [])


def test_dataset_of_strings_where_numbers_are_expected_is_refused(shards, tmp_path):
    def change(f):
        g = part(f)
        del g["max_abs_u"]
        g.create_dataset("max_abs_u", data=np.array(["x"] * 5, dtype=h5py.string_dtype()))
    bad = forge(tmp_path, shards[("certify", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("certify", 2)], code=BAD_INPUT,
          extra=["--out", tmp_path / "merged"])


# ---- class 4: what no unsharded run produces never merges into a verdict ----

@pytest.mark.parametrize("value", [np.nan, np.inf])
@pytest.mark.parametrize("cmd", ["simulate", "certify"])
def test_non_finite_simulation_data_end_the_merge_as_numerical_failure(shards, tmp_path, cmd,
                                                                       value):
    def change(f):
        ds = parts_of_kind(f, "simulation")[0]["state_norm"]
        a = ds[...]
        a[2, -1] = value
        ds[...] = a
    bad = forge(tmp_path, shards[(cmd, 2)], "bad.h5", change)
    merge(tmp_path, shards[(cmd, 1)], bad, code=NUMERICAL,
          extra=["--out", tmp_path / "merged"] if cmd == "certify" else [])
    assert not (tmp_path / "merged").exists()


def test_non_finite_data_of_a_check_is_never_a_pass(shards, tmp_path):
    def change(f):
        ds = parts_of_kind(f, "simulation")[0]["max_abs_u"]
        a = ds[...]
        a[0] = np.nan
        ds[...] = a
    bad = forge(tmp_path, shards[("check", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("check", 2)], code=NUMERICAL)


def forge_result(f, **changes):
    for g in parts_of_kind(f, "whole"):
        r = json.loads(g.attrs["result"])
        r.update(changes)
        g.attrs["result"] = json.dumps(r)


@pytest.mark.parametrize("changes", [
    {"violations": 1000, "trials": 10},          # issue 26: 1000 violations in 10 trials
    {"violations": -1},
    {"violation_trials": [5, 3]},                 # more indices than violations, unordered
    {"claim": "lemma:control-error"},            # another check's result under this key
    {"p_fail": 7.5},
])
def test_a_stored_check_result_that_no_run_writes_is_refused(shards, tmp_path, changes):
    bad = forge(tmp_path, shards[("check", 1)], "bad.h5", lambda f: forge_result(f, **changes))
    merge(tmp_path, bad, shards[("check", 2)], code=BAD_INPUT)


def test_negative_norms_are_refused(shards, tmp_path):
    def change(f):
        ds = part(f)["subsampled_state_norm"]
        a = ds[...]
        a[0, 3] = -1.0
        ds[...] = a
    bad = forge(tmp_path, shards[("simulate", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("simulate", 2)], code=BAD_INPUT)


def test_first_violation_outside_the_horizon_is_refused(shards, tmp_path):
    def change(f):
        g = part(f)  # a bound curve added to the simulate part, violated at t = 10^12
        rows = g["max_abs_u"].shape[0]
        g.attrs["curve_names"] = '["b"]'
        g.attrs["curve_quantities"] = '["state_norm"]'
        del g.attrs["curve_starts"]
        g.attrs["curve_starts"] = np.array([1], dtype=np.int64)
        g.create_dataset("first_violation", data=np.full((rows, 1), 10**12, dtype=np.int64))
    bad = forge(tmp_path, shards[("simulate", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("simulate", 2)], code=BAD_INPUT)


# ---- class 7: sizes checked against the options, the other shards and the file ----

def claim_trials(f, trials, k):
    """Part k of 2 of `trials` trials, its datasets declared that long but never written."""
    g = part(f)
    lo, hi = trials * (k - 1) // 2, trials * k // 2
    for name, value in (("trials", trials), ("total", trials), ("from", lo), ("to", hi),
                        ("trials_from", lo), ("trials_to", hi)):
        g.attrs[name] = np.int64(value)
    for name in ("state_norm", "subsampled_state_norm", "max_abs_u"):
        shape = g[name].shape
        del g[name]
        g.create_dataset(name, shape=(hi - lo,) + shape[1:], dtype="f8",
                         chunks=(16384,) + (1,) * (len(shape) - 1))
    options = json.loads(f.attrs["options"])
    options["trials"] = trials
    f.attrs["options"] = json.dumps(options)


def test_shards_claiming_2e8_trials_are_refused_in_bounded_time_and_memory(shards, tmp_path):
    a = forge(tmp_path, shards[("simulate", 1)], "a.h5", lambda f: claim_trials(f, 2 * 10**8, 1))
    b = forge(tmp_path, shards[("simulate", 2)], "b.h5", lambda f: claim_trials(f, 2 * 10**8, 2))
    assert os.path.getsize(a) < 1 << 20
    merge(tmp_path, a, b, code=BAD_INPUT)


def test_a_shard_cut_off_mid_write_is_refused(shards, tmp_path):
    """Declared rows that were never written (the node crashed): refused, not read as zeros."""
    def change(f):
        g = part(f)
        shape = g["state_norm"].shape
        data = g["state_norm"][...]
        del g["state_norm"]
        ds = g.create_dataset("state_norm", shape=shape, dtype="f8", chunks=(1, 1))
        ds[0, :] = data[0, :]  # the first trial only
    bad = forge(tmp_path, shards[("simulate", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("simulate", 2)], code=BAD_INPUT)


@pytest.mark.parametrize("n", [2**31 - 1, 2**62])
def test_huge_shard_n_is_refused(shards, tmp_path, n):
    def change(f):
        f.attrs["shard_n"] = np.int64(n)
    a = forge(tmp_path, shards[("check", 1)], "a.h5", change)
    b = forge(tmp_path, shards[("check", 2)], "b.h5", change)
    merge(tmp_path, a, b, code=BAD_INPUT)


@pytest.mark.parametrize("width", [2**31 - 1, 0, -5])
def test_huge_or_empty_sample_width_is_refused(shards, tmp_path, width):
    def change(f):
        for g in parts_of_kind(f, "samples"):
            g.attrs["width"] = np.int64(width)
    bad = forge(tmp_path, shards[("check", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("check", 2)], code=BAD_INPUT)


def test_huge_declared_sample_dataset_is_refused(shards, tmp_path):
    def change(f):
        g = parts_of_kind(f, "samples")[0]
        rows = int(g.attrs["to"] - g.attrs["from"])
        g.attrs["width"] = np.int64(2**24)
        del g["samples"]
        g.create_dataset("samples", shape=(rows, 2**24), dtype="f8", chunks=(rows, 1))
    bad = forge(tmp_path, shards[("check", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("check", 2)], code=BAD_INPUT)


@pytest.mark.parametrize("cmd", ["simulate", "check"])
def test_overlapping_ranges_are_refused(shards, tmp_path, cmd):
    def change(f):
        g = parts_of_kind(f, "simulation")[0]
        g.attrs["from"] = np.int64(g.attrs["from"] - 1)
        g.attrs["trials_from"] = np.int64(g.attrs["trials_from"] - 1)
    bad = forge(tmp_path, shards[(cmd, 2)], "bad.h5", change)
    merge(tmp_path, shards[(cmd, 1)], bad, code=BAD_INPUT)


@pytest.mark.parametrize("cmd", ["simulate", "check", "certify"])
def test_a_missing_or_twice_given_shard_is_refused(shards, tmp_path, cmd):
    merge(tmp_path, shards[(cmd, 1)], code=BAD_INPUT)
    merge(tmp_path, shards[(cmd, 1)], shards[(cmd, 1)], code=BAD_INPUT)


def test_a_shard_with_an_extra_part_name_is_refused(shards, tmp_path):
    def change(f):
        f["parts"].create_group("999")
    bad = forge(tmp_path, shards[("check", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("check", 2)], code=BAD_INPUT)


def test_a_shard_of_another_plant_is_refused(shards, tmp_path):
    merge(tmp_path, shards[("simulate", 1)], shards["other"], code=BAD_INPUT)


def test_a_shard_whose_part_disagrees_with_its_options_is_refused(shards, tmp_path):
    def change(f):
        options = json.loads(f.attrs["options"])
        options["horizon"] = 50
        f.attrs["options"] = json.dumps(options)
    a = forge(tmp_path, shards[("simulate", 1)], "a.h5", change)
    b = forge(tmp_path, shards[("simulate", 2)], "b.h5", change)
    merge(tmp_path, a, b, code=BAD_INPUT)


def test_merge_on_a_fifo_or_a_folder_is_refused_without_hanging(shards, tmp_path):
    fifo = tmp_path / "fifo.h5"
    os.mkfifo(fifo)
    folder = tmp_path / "folder.h5"
    folder.mkdir()
    merge(tmp_path, fifo, shards[("simulate", 2)], code=BAD_INPUT)
    merge(tmp_path, shards[("simulate", 1)], folder, code=BAD_INPUT)


def test_a_truncated_shard_is_refused(shards, tmp_path):
    for cmd in ("simulate", "certify"):
        data = shards[(cmd, 1)].read_bytes()
        cut = tmp_path / f"cut-{cmd}.h5"
        cut.write_bytes(data[:len(data) // 2])
        merge(tmp_path, cut, shards[(cmd, 2)], code=BAD_INPUT,
              extra=["--out", tmp_path / "merged"] if cmd == "certify" else [])


# ---- class 8: links are never followed ----

def test_an_external_link_is_never_followed(shards, tmp_path):
    # A file holding a dataset like the one the link replaces: the merge would go
    # through if the link were followed.
    with h5py.File(shards[("simulate", 1)], "r") as f:
        data = part(f)["t"][...]
    with h5py.File(tmp_path / "elsewhere.h5", "w") as e:
        e.create_dataset("t", data=data)

    def change(f):
        g = part(f)
        del g["t"]
        g["t"] = h5py.ExternalLink(str(tmp_path / "elsewhere.h5"), "/t")
    bad = forge(tmp_path, shards[("simulate", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("simulate", 2)], code=BAD_INPUT)


def test_an_external_link_to_a_system_file_is_never_followed(shards, tmp_path):
    def change(f):
        del f["parts"]
        f["parts"] = h5py.ExternalLink("/etc/passwd", "/")
    bad = forge(tmp_path, shards[("check", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("check", 2)], code=BAD_INPUT)


def test_a_soft_link_is_never_followed(shards, tmp_path):
    def change(f):
        g = part(f)
        del g["subsampled_state_norm"]
        g["subsampled_state_norm"] = h5py.SoftLink(g.name + "/state_norm")
    bad = forge(tmp_path, shards[("simulate", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("simulate", 2)], code=BAD_INPUT)


def test_a_dataset_stored_in_an_external_file_is_refused(shards, tmp_path):
    def change(f):
        g = part(f)
        rows = g["max_abs_u"].shape[0]
        del g["max_abs_u"]
        g.create_dataset("max_abs_u", shape=(rows,), dtype="f8",
                         external=[("/etc/passwd", 0, 8 * rows)])
    bad = forge(tmp_path, shards[("simulate", 1)], "bad.h5", change)
    merge(tmp_path, bad, shards[("simulate", 2)], code=BAD_INPUT)


# ---- class 12: one rule for --shard K/N ----

@pytest.mark.parametrize("spec", ["1/21", "21/21", "11/21"])
def test_more_shards_than_trials_is_refused_for_every_k(tmp_path, small_plant, spec):
    before = digest_tree(tmp_path)
    expect(run("simulate", small_plant, "--trials", 20, "--threads", 1, "--shard", spec,
               "--save", tmp_path / "s.h5", cwd=tmp_path, timeout=60), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_as_many_shards_as_trials_run(tmp_path, small_plant):
    expect(run("simulate", small_plant, "--trials", 20, "--threads", 1, "--shard", "20/20",
               "--save", tmp_path / "s.h5", cwd=tmp_path, timeout=60), OK)


# ---- summary inputs: results.json of report folders ----

@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    (d / "plant.toml").write_text(SMALL_PLANT)
    expect(run("certify", "plant.toml", *FAST, "--out", "rep", cwd=d, timeout=120), OK)
    return d / "rep"


def summary(tmp_path, folder, code):
    out = tmp_path / "summary"
    before = digest_tree(tmp_path)
    r = run_limited("summary", "--out", out, "--figure", f"fig|Title|{folder}", cwd=tmp_path)
    expect(r, code)
    if code != OK:
        assert digest_tree(tmp_path) == before
    return r


def forged_report(tmp_path, report, text):
    folder = tmp_path / "forged"
    shutil.copytree(report, folder)
    (folder / "results.json").write_text(text)
    return folder


def test_a_valid_report_summarises(report, tmp_path):
    summary(tmp_path, report, OK)


def results(report):
    return json.loads((report / "results.json").read_text())


@pytest.mark.parametrize("change", [
    lambda r: r["plant"].__setitem__("D", "1"),
    lambda r: r["plant"].__setitem__("x0", "[1, 1]"),
    lambda r: r["simulation"].__setitem__("trials", [10]),
    lambda r: r["simulation"]["state_norm"].__setitem__("median", {"0": 1}),
    lambda r: r["status"].__setitem__("exit_code", "0"),
    lambda r: r["status"].__setitem__("paper_findings", [{"claim": 5, "verdict": []}]),
    lambda r: r["bounds"]["quantities"].__setitem__("norm_R_pinv", None),
    lambda r: r.__setitem__("simulation", []),
])
def test_summary_input_of_wrong_types_is_refused(report, tmp_path, change):
    r = results(report)
    change(r)
    summary(tmp_path, forged_report(tmp_path, report, json.dumps(r)), BAD_INPUT)


def test_summary_input_with_huge_arrays_is_refused(report, tmp_path):
    r = results(report)
    n = 3 * 10**6
    sn = r["simulation"]["state_norm"]
    sn["t"], sn["median"], sn["p90"] = list(range(n)), [1.0] * n, [1.0] * n
    summary(tmp_path, forged_report(tmp_path, report, json.dumps(r)), BAD_INPUT)


def test_summary_input_nested_deep_is_refused(report, tmp_path):
    r = results(report)
    text = json.dumps(r)
    deep = "[" * 50000 + "]" * 50000
    text = text[:-1] + ', "extra": ' + deep + "}"
    summary(tmp_path, forged_report(tmp_path, report, text), BAD_INPUT)


def test_summary_input_with_a_duplicate_key_is_refused(report, tmp_path):
    text = json.dumps(results(report))
    # The same value twice: last-wins would accept it; one reader refuses any duplicate.
    text = text[:-1] + ', "format": ' + json.dumps(results(report)["format"]) + "}"
    summary(tmp_path, forged_report(tmp_path, report, text), BAD_INPUT)


@pytest.mark.parametrize("number", ["NaN", "1e400", "-Infinity"])
def test_summary_input_with_a_non_finite_number_is_refused(report, tmp_path, number):
    r = results(report)
    r["simulation"]["max_control_norm"] = "__N__"
    text = json.dumps(r).replace('"__N__"', number)
    summary(tmp_path, forged_report(tmp_path, report, text), BAD_INPUT)


def test_summary_input_that_is_a_fifo_is_refused_without_hanging(report, tmp_path):
    folder = tmp_path / "forged"
    shutil.copytree(report, folder)
    (folder / "results.json").unlink()
    os.mkfifo(folder / "results.json")
    summary(tmp_path, folder, BAD_INPUT)


# ---- a shard run reads only its own part (class 3: a check read past its part) ----

def test_a_shard_of_the_multi_step_drift_check_runs(tmp_path, small_plant):
    """eqn:deterministic-param-bounds read N rows of a part that holds N/64: SIGSEGV."""
    expect(run("check", small_plant, "--claims", "eqn:deterministic-param-bounds", "--scale", "0.2",
               "--threads", 1, "--shard", "1/64", "--save", tmp_path / "s.h5", cwd=tmp_path,
               timeout=60), OK)
