"""Crossing 3, writing (issue 26, item 1; app/report/output_file.h): every file
boundcheck writes goes through one writer. Created under a temporary name and
renamed into place; never over an input of the run; never over a file or folder
boundcheck did not make (exit 2 before any work) unless --force; cleanup removes
only what the process created; a failed or truncated figure leaves no report.

Each case asserts the exit code and the bytes of the tree before and after
(digest_tree), never the wording of a message.
"""
import os
import stat
import subprocess
import sys
import time

import pytest

from conftest import (BAD_INPUT, BINARY, FAST, NUMERICAL, OK, SMALL_PLANT, digest_tree, expect,
                      run)

SIM = ["--trials", "4", "--horizon", "20", "--threads", "1"]
# An unstable uncontrolled plant: |X_t| overflows to inf after ~800 steps.
BLOWUP_PLANT = SMALL_PLANT.replace('name = "small"', 'name = "blowup"').replace(
    "A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]", "A  = [[1.5, 0.5657], [-0.5657, 1.5]]")


def temporaries(root):
    """Names of boundcheck's temporary files and folders left anywhere below root."""
    return sorted(p for p in digest_tree(root) if ".tmp-" in p or ".old-" in p)


def fake_gnuplot(folder, body):
    """An executable 'gnuplot' script in `folder` running `body` (sh); $1 is the script."""
    folder.mkdir(exist_ok=True)
    path = folder / "gnuplot"
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return path


# The SVG file a gnuplot script writes ("set output '...'").
SVG_OF_SCRIPT = "out=$(sed -n \"s/^set output '\\(.*\\)'$/\\1/p\" \"$1\")\n"


# ------------------------------------------------------------ simulate --dump / --save / --trajectory

def test_dump_over_the_plant_file_is_refused(small_plant, tmp_path):
    before = digest_tree(tmp_path)
    for extra in ([], ["--force"]):
        expect(run("simulate", small_plant, *SIM, "--dump", small_plant, *extra), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_dump_over_a_hard_link_of_the_plant_file_is_refused(small_plant, tmp_path):
    os.link(small_plant, tmp_path / "other-name.h5")
    before = digest_tree(tmp_path)
    for extra in ([], ["--force"]):
        expect(run("simulate", small_plant, *SIM, "--dump", tmp_path / "other-name.h5", *extra),
               BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_dump_over_a_user_file_needs_force(small_plant, tmp_path):
    user = tmp_path / "results.h5"
    user.write_text("the user's own data\n")
    before = digest_tree(tmp_path)
    expect(run("simulate", small_plant, *SIM, "--dump", user), BAD_INPUT)
    assert digest_tree(tmp_path) == before
    expect(run("simulate", small_plant, *SIM, "--dump", user, "--force"), OK)
    assert user.read_bytes()[:4] == b"\x89HDF"
    assert temporaries(tmp_path) == []


def test_dump_is_replaced_when_boundcheck_wrote_it(small_plant, tmp_path):
    dump = tmp_path / "d.h5"
    expect(run("simulate", small_plant, *SIM, "--dump", dump), OK)
    expect(run("simulate", small_plant, *SIM, "--seed", "9", "--dump", dump), OK)
    assert temporaries(tmp_path) == []


def test_a_replaced_dump_keeps_the_permissions_of_the_file_it_replaces(small_plant, tmp_path):
    dump = tmp_path / "d.h5"
    expect(run("simulate", small_plant, *SIM, "--dump", dump), OK)
    os.chmod(dump, 0o600)
    expect(run("simulate", small_plant, *SIM, "--seed", "9", "--dump", dump), OK)
    assert stat.S_IMODE(os.stat(dump).st_mode) == 0o600


def test_save_through_a_symlink_to_a_user_file_is_refused(small_plant, tmp_path):
    user = tmp_path / "notes.txt"
    user.write_text("keep me\n")
    (tmp_path / "part.h5").symlink_to(user)
    before = digest_tree(tmp_path)
    expect(run("simulate", small_plant, *SIM, "--shard", "1/1", "--save", tmp_path / "part.h5"),
           BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_save_over_the_plant_file_through_a_symlink_is_refused(small_plant, tmp_path):
    (tmp_path / "link.h5").symlink_to(small_plant)
    before = digest_tree(tmp_path)
    for command in (["simulate", small_plant, *SIM], ["certify", small_plant, *FAST, *SIM[:4]]):
        for extra in ([], ["--force"]):
            expect(run(*command, "--shard", "1/1", "--save", tmp_path / "link.h5", *extra),
                   BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_dump_and_save_naming_one_file_are_refused(small_plant, tmp_path):
    (tmp_path / "here").symlink_to(tmp_path)  # another spelling of the same folder
    before = digest_tree(tmp_path)
    expect(run("simulate", small_plant, *SIM, "--shard", "1/1", "--save", tmp_path / "y.h5",
               "--dump", tmp_path / "here" / "y.h5"), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_check_and_certify_save_over_a_user_file_are_refused(small_plant, tmp_path):
    user = tmp_path / "shard.h5"
    user.write_text("not a shard\n")
    before = digest_tree(tmp_path)
    expect(run("certify", small_plant, *FAST, "--shard", "1/1", "--save", user), BAD_INPUT)
    expect(run("check", small_plant, "--threads", "1", "--claims", "lemma:sat-func-bound",
               "--shard", "1/1", "--save", user), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_trajectory_over_the_plant_file_is_refused(small_plant, tmp_path):
    (tmp_path / "t.csv").symlink_to(small_plant)
    before = digest_tree(tmp_path)
    for target in (small_plant, tmp_path / "t.csv"):
        for extra in ([], ["--force"]):
            expect(run("simulate", small_plant, "--horizon", "20", "--replay", "0", "--trajectory",
                       target, *extra), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_trajectory_of_a_refused_replay_is_not_touched(small_plant, tmp_path):
    csv = tmp_path / "t.csv"
    expect(run("simulate", small_plant, "--horizon", "20", "--replay", "0", "--trajectory", csv),
           OK)
    before = digest_tree(tmp_path)
    # Trial 99 of 16: refused after the plant was read; the old CSV stays, no new file.
    expect(run("simulate", small_plant, "--horizon", "20", "--replay", "99", "--trajectory", csv),
           BAD_INPUT)
    expect(run("simulate", small_plant, "--horizon", "20", "--replay", "99", "--trajectory",
               tmp_path / "new.csv"), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_trajectory_over_a_user_file_needs_force(small_plant, tmp_path):
    csv = tmp_path / "mine.csv"
    csv.write_text("a,b\n1,2\n")
    before = digest_tree(tmp_path)
    expect(run("simulate", small_plant, "--horizon", "20", "--replay", "0", "--trajectory", csv),
           BAD_INPUT)
    assert digest_tree(tmp_path) == before
    expect(run("simulate", small_plant, "--horizon", "20", "--replay", "0", "--trajectory", csv,
               "--force"), OK)
    assert csv.read_text().startswith("t,x1,")


def test_outputs_that_are_not_regular_files_are_refused(small_plant, tmp_path):
    fifo = tmp_path / "fifos" / "fifo.h5"  # outside the digested folder: reading it would block
    fifo.parent.mkdir()
    os.mkfifo(fifo)
    work = tmp_path / "work"
    work.mkdir()
    (work / "folder.h5").mkdir()
    before = digest_tree(work)
    for target in (fifo, work / "folder.h5", work / "missing-folder" / "d.h5"):
        expect(run("simulate", small_plant, *SIM, "--dump", target, timeout=60), BAD_INPUT)
    assert digest_tree(work) == before
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and os.listdir(fifo.parent) == ["fifo.h5"]


def test_a_non_finite_run_leaves_no_partial_dump(tmp_path):
    plant = tmp_path / "blowup.toml"
    plant.write_text(BLOWUP_PLANT)
    before = digest_tree(tmp_path)
    for out in (["--dump", tmp_path / "d.h5"], ["--shard", "1/1", "--save", tmp_path / "s.h5"]):
        expect(run("simulate", plant, "--uncontrolled", "--horizon", "3000", "--trials", "4",
                   "--threads", "1", *out), NUMERICAL)
    assert digest_tree(tmp_path) == before


# ------------------------------------------------------------ report folders

def test_two_runs_into_one_new_parent_a_late_failure_keeps_the_other_report(small_plant, tmp_path):
    """Class 1: A (--out new/a) and B (--out new/b) both find new/ missing; A fails
    late (its gnuplot waits for B, then fails): new/ keeps B's report and the user's file."""
    sync = tmp_path / "sync"
    sync.mkdir()
    fake = fake_gnuplot(tmp_path / "fakebin",
                        f"touch '{sync}/a-waiting'\n"
                        f"i=0; while [ ! -e '{sync}/b-done' ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i+1)); done\n"
                        # A late failure of any kind: today's writer then fails on plant.toml.
                        "mkdir -p plant.toml results.json report.md checks.md\n"
                        "exit 1\n")
    env = dict(os.environ, BOUNDCHECK_GNUPLOT=str(fake))
    a = subprocess.Popen([BINARY, "certify", str(small_plant), *FAST, "--out",
                          str(tmp_path / "new" / "a")], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    try:
        for _ in range(600):
            if (sync / "a-waiting").exists():
                break
            time.sleep(0.05)
        assert (sync / "a-waiting").exists()
        expect(run("certify", small_plant, *FAST, "--out", tmp_path / "new" / "b"), OK)
        (tmp_path / "new" / "notes.txt").write_text("the user's notes\n")
        b_report = digest_tree(tmp_path / "new" / "b")
        (sync / "b-done").touch()
        a.wait(timeout=120)
    finally:
        if a.poll() is None:
            a.kill()
            a.wait()
    assert a.returncode > 0
    assert (tmp_path / "new" / "b" / "report.md").is_file()
    assert digest_tree(tmp_path / "new" / "b") == b_report
    assert (tmp_path / "new" / "notes.txt").read_text() == "the user's notes\n"
    assert not (tmp_path / "new" / "a").exists()
    assert temporaries(tmp_path / "new") == []


def test_a_failed_run_removes_the_parents_it_created_only(small_plant, tmp_path):
    fake = fake_gnuplot(tmp_path / "fakebin", "exit 1\n")
    before = digest_tree(tmp_path)
    r = run("certify", small_plant, *FAST, "--out", tmp_path / "x" / "y" / "rep",
            env={"BOUNDCHECK_GNUPLOT": str(fake)})
    assert not r.signalled and r.returncode != OK
    assert digest_tree(tmp_path) == before  # x/ and x/y/ were made by it and are empty again


@pytest.mark.parametrize("how", ["killed", "truncated-exit-0", "exit-1"])
def test_a_truncated_or_failed_figure_gives_no_certified_report(small_plant, tmp_path, how):
    """Class 11: gnuplot killed mid-write, or exiting 0 with a cut SVG, or failing:
    no SVG is committed, no report (the old one stays), exit != 0."""
    out = tmp_path / "rep"
    expect(run("certify", small_plant, *FAST, "--out", out, "--deterministic"), OK)
    body = {
        "killed": SVG_OF_SCRIPT + "printf '<?xml version=\"1.0\"?>\\n<svg>\\n<path d=\"M0' > \"$out\"\n"
                  "kill -9 $$\n",
        "truncated-exit-0": "/usr/bin/gnuplot \"$1\" || exit 1\n" + SVG_OF_SCRIPT +
                            "head -c 2000 \"$out\" > \"$out.cut\" && mv \"$out.cut\" \"$out\"\n"
                            "exit 0\n",
        "exit-1": SVG_OF_SCRIPT + "printf '<svg>' > \"$out\"\nexit 1\n",
    }[how]
    fake = fake_gnuplot(tmp_path / "fakebin", body)
    old = digest_tree(tmp_path)
    r = run("certify", small_plant, *FAST, "--out", out, "--seed", "11",
            env={"BOUNDCHECK_GNUPLOT": str(fake)})
    assert not r.signalled
    assert r.returncode not in (OK, 4)
    assert "CERTIFIED:" not in r.stdout.replace("NOT CERTIFIED", "")
    assert digest_tree(tmp_path) == old  # the old report, byte for byte; no temporaries


def test_certify_out_holding_the_plant_file_is_refused(tmp_path):
    out = tmp_path / "rep"
    plant = tmp_path / "plant.toml"
    plant.write_text(SMALL_PLANT)
    expect(run("certify", plant, *FAST, "--out", out), OK)
    before = digest_tree(tmp_path)
    # The report's own plant.toml as the input of a run replacing that folder.
    expect(run("certify", out / "plant.toml", *FAST, "--out", out), BAD_INPUT)
    assert digest_tree(tmp_path) == before


# ------------------------------------------------------------ summary

def certify_two(small_plant, tmp_path):
    for name in ("r1", "r2"):
        expect(run("certify", small_plant, *FAST, "--out", tmp_path / name), OK)


def test_summary_out_naming_one_of_its_inputs_keeps_that_report(small_plant, tmp_path):
    certify_two(small_plant, tmp_path)
    before = digest_tree(tmp_path)
    for out in (tmp_path / "r1", tmp_path / "r2" / ".." / "r2"):
        expect(run("summary", "--out", out, "--figure", f"f|T|{tmp_path / 'r1'},{tmp_path / 'r2'}"),
               BAD_INPUT)
    os.symlink(tmp_path / "r1", tmp_path / "alias")
    expect(run("summary", "--out", tmp_path / "sum", "--figure", f"f|T|{tmp_path / 'alias'}",
               "--figure", f"g|T|{tmp_path / 'r1'}"), OK)  # inputs by a link are fine
    expect(run("summary", "--out", tmp_path / "alias", "--figure", f"f|T|{tmp_path / 'r1'}"),
           BAD_INPUT)
    for inside in (tmp_path / "r1" / "sub", tmp_path / "alias" / "new" / "sub"):
        expect(run("summary", "--out", inside, "--figure", f"f|T|{tmp_path / 'r1'}"), BAD_INPUT)
    after = digest_tree(tmp_path)
    for k in ("r1", "r2"):
        assert {p: d for p, d in after.items() if p.startswith(k)} == \
               {p: d for p, d in before.items() if p.startswith(k)}


def test_summary_duplicate_figure_names_are_refused(small_plant, tmp_path):
    certify_two(small_plant, tmp_path)
    before = digest_tree(tmp_path)
    expect(run("summary", "--out", tmp_path / "sum", "--figure", f"f|A|{tmp_path / 'r1'}",
               "--figure", f"f|B|{tmp_path / 'r2'}"), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_summary_with_a_failing_gnuplot_writes_nothing(small_plant, tmp_path):
    certify_two(small_plant, tmp_path)
    fake = fake_gnuplot(tmp_path / "fakebin", SVG_OF_SCRIPT + "printf '<svg' > \"$out\"\nkill -9 $$\n")
    before = digest_tree(tmp_path)
    r = run("summary", "--out", tmp_path / "sum", "--figure", f"f|A|{tmp_path / 'r1'}",
            env={"BOUNDCHECK_GNUPLOT": str(fake)})
    assert not r.signalled and r.returncode != OK
    assert digest_tree(tmp_path) == before


# ------------------------------------------------------------ sweep --plot --out

SWEEP = ["--set", "controller.u_max=2.4:0.1:3.0", "--threads", "1", "--quantities", "T0",
         "--plot", "controller.u_max:T0"]
# 20 001 points: minutes of work on one thread, so a refusal after the work times out.
BIG_SWEEP = ["--set", "controller.u_max=2.4:0.0001:4.4", "--threads", "1"]


def test_sweep_out_keeps_the_users_dat_and_gp(small_plant, tmp_path):
    (tmp_path / "x.dat").write_text("1 2\n3 4\n")
    (tmp_path / "x.gp").write_text("plot 'x.dat'\n")
    before = digest_tree(tmp_path)
    expect(run("sweep", small_plant, *SWEEP, "--out", tmp_path / "x.svg"), BAD_INPUT)
    assert digest_tree(tmp_path) == before
    expect(run("sweep", small_plant, *SWEEP, "--out", tmp_path / "y.svg"), OK)
    expect(run("sweep", small_plant, *SWEEP, "--out", tmp_path / "y.svg"), OK)  # its own: replaced
    expect(run("sweep", small_plant, *SWEEP, "--out", tmp_path / "x.svg", "--force"), OK)
    assert (tmp_path / "x.svg").read_text().rstrip().endswith("</svg>")
    assert temporaries(tmp_path) == []


def test_sweep_out_over_the_plant_file_is_refused(tmp_path):
    plant = tmp_path / "x.gp"  # a plant file that the figure's script would replace
    plant.write_text(SMALL_PLANT)
    before = digest_tree(tmp_path)
    for extra in ([], ["--force"]):
        expect(run("sweep", plant, *SWEEP, "--out", tmp_path / "x.svg", *extra), BAD_INPUT)
    assert digest_tree(tmp_path) == before


def test_sweep_refuses_bad_plot_and_out_before_computing(small_plant, tmp_path):
    (tmp_path / "x.dat").write_text("the user's data\n")
    before = digest_tree(tmp_path)
    for args in (["--plot", "controller.u_max:no_such_column", "--out", tmp_path / "y.svg"],
                 ["--plot", "controller.u_max:T0", "--out", tmp_path / "x.svg"],
                 ["--plot", "controller.u_max:T0", "--out", tmp_path / "none" / "y.svg"]):
        start = time.monotonic()
        expect(run("sweep", small_plant, *BIG_SWEEP, *args, timeout=60), BAD_INPUT)
        assert time.monotonic() - start < 20
    assert digest_tree(tmp_path) == before


def test_sweep_out_name_starting_with_a_dash_is_a_file_not_an_option(small_plant, tmp_path):
    expect(run("sweep", small_plant, *SWEEP, "--out=-fig.svg", cwd=tmp_path), OK)
    assert (tmp_path / "-fig.svg").read_text().rstrip().endswith("</svg>")
    assert (tmp_path / "-fig.gp").is_file() and (tmp_path / "-fig.dat").is_file()
    assert temporaries(tmp_path) == []


# ------------------------------------------------------------ merge

def test_merge_of_certify_shards_never_writes_the_folder_named_inside_them(small_plant, tmp_path):
    inside = tmp_path / "named-in-the-shard"
    shards = []
    for k in (1, 2):
        shard = tmp_path / f"s{k}.h5"
        expect(run("certify", small_plant, *FAST, "--out", inside, "--shard", f"{k}/2",
                   "--save", shard), OK)
        shards.append(shard)
    before = digest_tree(tmp_path)
    expect(run("merge", *shards, cwd=tmp_path), BAD_INPUT)
    assert digest_tree(tmp_path) == before
    expect(run("merge", *shards, "--out", tmp_path / "merged"), OK)
    assert (tmp_path / "merged" / "report.md").is_file()
    assert not inside.exists()


# ------------------------------------------------------------ MPI: rank 0 alone writes

MPI_BINARY = os.environ.get("BOUNDCHECK_MPI_BINARY")
MPIEXEC = os.environ.get("MPIEXEC", "mpiexec")


@pytest.mark.skipif(not MPI_BINARY, reason="boundcheck-mpi is not built")
def test_mpi_dump_is_written_by_rank_0_alone(small_plant, tmp_path):
    """Class 9: every multi-rank --dump failed (each rank created the file)."""
    dump = tmp_path / "mpi.h5"
    single = tmp_path / "one.h5"
    args = ["simulate", str(small_plant), "--trials", "8", "--horizon", "20", "--threads", "1"]
    p = subprocess.run([MPIEXEC, "--oversubscribe", "--allow-run-as-root", "-np", "2", MPI_BINARY,
                        *args, "--dump", str(dump)], capture_output=True, text=True, timeout=300)
    assert p.returncode == OK, p.stderr
    expect(run(*args, "--dump", single), OK)
    assert temporaries(tmp_path) == []
    h5py = pytest.importorskip("h5py")
    numpy = pytest.importorskip("numpy")
    with h5py.File(dump, "r") as a, h5py.File(single, "r") as b:
        for name in ("t", "tau", "state_norm", "subsampled_state_norm", "max_abs_u",
                     "estimation_error"):  # NaN at t = 0
            assert numpy.array_equal(a[name][()], b[name][()], equal_nan=True), name
        assert a.attrs["trials_from"] == 0 and a.attrs["trials_to"] == 8


@pytest.mark.skipif(not MPI_BINARY, reason="boundcheck-mpi is not built")
@pytest.mark.parametrize("to_file", [True, False])
def test_mpi_replay_is_written_by_rank_0_alone(small_plant, tmp_path, to_file):
    """Every rank replayed: each wrote --trajectory (MPI_ABORT after the first) or printed it."""
    args = ["simulate", str(small_plant), "--horizon", "20", "--threads", "1", "--replay", "3"]
    csv = tmp_path / "t.csv"
    extra = ["--trajectory", str(csv)] if to_file else []
    p = subprocess.run([MPIEXEC, "--oversubscribe", "--allow-run-as-root", "-np", "3", MPI_BINARY,
                        *args, *extra], capture_output=True, text=True, timeout=300)
    assert p.returncode == OK, p.stderr
    single = expect(run(*args), OK).stdout
    if to_file:
        assert csv.read_text() == single
        assert temporaries(tmp_path) == []
    else:
        assert p.stdout == single


def test_python_certify_with_a_failing_gnuplot_writes_no_report(small_plant, tmp_path):
    """The module's certify follows the same rule as the command (report_figures.h)."""
    fake = fake_gnuplot(tmp_path / "fakebin", SVG_OF_SCRIPT + "printf '<svg' > \"$out\"\nexit 0\n")
    code = ("import sys, boundcheck\n"
            "try:\n"
            f"    boundcheck.certify({str(small_plant)!r}, {str(tmp_path / 'rep')!r}, no_checks=True, threads=1)\n"
            "except boundcheck.InputError:\n"
            "    sys.exit(2)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, BOUNDCHECK_GNUPLOT=str(fake)))
    assert p.returncode == BAD_INPUT, p.stderr
    assert not (tmp_path / "rep").exists()
    assert temporaries(tmp_path) == []


def test_python_certify_never_replaces_a_folder_holding_its_plant(tmp_path):
    """The module's certify plans its outputs as the command does (output_file.h)."""
    rep = tmp_path / "rep"
    rep.mkdir()
    plant = rep / "plant.toml"
    plant.write_text(SMALL_PLANT)
    before = digest_tree(tmp_path)
    code = ("import sys, boundcheck\n"
            "try:\n"
            f"    boundcheck.certify({str(plant)!r}, {str(rep)!r}, no_checks=True, threads=1)\n"
            "except boundcheck.InputError:\n"
            "    sys.exit(2)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == BAD_INPUT, p.stderr
    assert digest_tree(tmp_path) == before


@pytest.mark.parametrize("args", [
    ["simulate", "{plant}", "--shard", "1/2", "--save", ""],
    ["simulate", "{plant}", "--shard", "1/2"],  # a part saved nowhere, as check and certify
    ["simulate", "{plant}", "--dump", ""],
    ["simulate", "{plant}", "--replay", "0", "--trajectory", ""],
    ["certify", "{plant}", "--no-checks", "--out", ""],
    ["check", "{plant}", "--shard", "1/2", "--save", ""],
    ["sweep", "{plant}", "--set", "controller.u_max=2.4,2.5", "--plot", "controller.u_max:T0",
     "--out", ""],
])
def test_an_empty_output_name_is_refused_not_read_as_none(args, small_plant, tmp_path):
    """A job script whose $OUT is unset must fail, not write nothing (exit 0) or elsewhere."""
    before = digest_tree(tmp_path)
    expect(run(*[a.replace("{plant}", str(small_plant)) for a in args], "--threads", "1",
               cwd=tmp_path), BAD_INPUT)
    assert digest_tree(tmp_path) == before
