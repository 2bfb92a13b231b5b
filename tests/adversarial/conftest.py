"""Shared fixtures of the adversarial suite (docs/architecture.md, "Trust
boundaries"; ../shared/design/trust-boundaries.md).

The suite is organised by crossing, one file each: test_reading.py (plant
files, --set, shard files, summary inputs, Python arguments), test_rendering.py
(report.md, checks.md, report.html, SVG, gnuplot, plant.toml), test_writing.py
(report folders, --dump, --save, --trajectory, sweep plots, summary folders)
and test_running.py (threads, sizes, exceptions, exit codes). Each case runs
the built command as a hostile or unlucky user would and asserts behaviour:
the exit code, files byte-identical, no injected element, no signal; never
the wording of a message.

Environment (set by CMakeLists.txt): BOUNDCHECK_SOURCE_DIR, BOUNDCHECK_BINARY,
PYTHONPATH (the built module), BOUNDCHECK_MPI_BINARY and MPIEXEC when MPI is
built.
"""
import hashlib
import os
import signal
import subprocess

import pytest

SOURCE_DIR = os.environ["BOUNDCHECK_SOURCE_DIR"]
BINARY = os.environ["BOUNDCHECK_BINARY"]
PLANTS = os.path.join(SOURCE_DIR, "reports", "plants")

# Exit codes (lib/errors.h): a contract.
OK, CHECK_FAILED, BAD_INPUT, NUMERICAL, NOT_APPLICABLE = 0, 1, 2, 3, 4

# A small plant that the theorem covers (tests/test_support.h, SmallExamplePlant):
# a few hundred trial-steps, so that a certify --no-checks takes about a second.
SMALL_PLANT = """name = "small"
[plant]
A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]
B  = [[0.5], [0.0]]
x0 = [1.0, 1.0]
[disturbance]
law = "gaussian"
covariance = [[0.01, 0.0], [0.0, 0.01]]
[controller]
u_max = 2.48
excitation = 0.4
kappa = 2
excitation_law = "uniform-ball"
A0 = [[1.03, 1.64], [-0.97, -1.39]]
B0 = [[1.15], [0.07]]
[bmsb]
k = 2
gamma_sb = 0.01
p = 0.05
[bound]
delta = 0.05
epsilon = 5.98e-5
[simulation]
trials = 16
horizon = 100
seed = 3
"""

# Options that keep a certify short: no checks, one thread.
FAST = ["--no-checks", "--threads", "1"]


class Result:
    def __init__(self, p):
        self.returncode = p.returncode
        self.stdout = p.stdout
        self.stderr = p.stderr

    @property
    def signalled(self):
        return self.returncode < 0

    def __repr__(self):
        return f"exit {self.returncode}\nstdout:\n{self.stdout[-3000:]}\nstderr:\n{self.stderr[-3000:]}"


def run(*args, cwd=None, env=None, timeout=300, input=None, binary=None):
    """Runs the command (never through a shell); returns a Result."""
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    p = subprocess.run([binary or BINARY, *map(str, args)], capture_output=True, text=True,
                       cwd=cwd, env=full_env, timeout=timeout, input=input,
                       errors="replace")
    return Result(p)


def expect(result, code):
    """Asserts the exit code, and that no signal ended the process."""
    assert not result.signalled, f"killed by signal {-result.returncode}: {result!r}"
    assert result.returncode == code, f"expected exit {code}: {result!r}"
    return result


def digest_tree(root):
    """{relative path: sha256 of content (or 'dir' / 'link -> target')} of everything below root."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        for d in dirnames:
            p = os.path.join(dirpath, d)
            rel = os.path.relpath(p, root)
            out[rel] = "link -> " + os.readlink(p) if os.path.islink(p) else "dir"
        for f in filenames:
            p = os.path.join(dirpath, f)
            rel = os.path.relpath(p, root)
            if os.path.islink(p):
                out[rel] = "link -> " + os.readlink(p)
            else:
                with open(p, "rb") as fh:
                    out[rel] = hashlib.sha256(fh.read()).hexdigest()
    return out


@pytest.fixture
def small_plant(tmp_path):
    """The path of SMALL_PLANT written as plant.toml in a fresh folder."""
    p = tmp_path / "plant.toml"
    p.write_text(SMALL_PLANT)
    return p
