"""docs/python.md as a user meets it (issue 30, item 1): its walk-through runs as
written, and `pip install --no-build-isolation .` installs the package into a venv."""
import os
import pathlib
import re
import subprocess
import sys

from conftest import BINARY, SOURCE_DIR

DOC = pathlib.Path(SOURCE_DIR) / "docs" / "python.md"


def walkthrough_blocks():
    """The ```python blocks of the section "## Walk-through", in order."""
    text = DOC.read_text()
    section = re.search(r"^## Walk-through\n(.*?)(?=^## )", text, re.S | re.M).group(1)
    return re.findall(r"^```python\n(.*?)^```", section, re.S | re.M)


def test_the_walkthrough_runs_as_written(tmp_path):
    blocks = walkthrough_blocks()
    assert len(blocks) >= 5
    # As a script (the process pool needs a __main__ module), from a folder that looks
    # like the repository's top (its reports/), so that the figures land in tmp_path.
    (tmp_path / "reports").symlink_to(pathlib.Path(SOURCE_DIR) / "reports")
    script = tmp_path / "walkthrough.py"
    script.write_text("\n".join(blocks))
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "controller.u_max=3.0" in p.stdout
    assert "theorem applies:" in p.stdout
    assert re.search(r"lemma:sat-func-bound\s+PASS", p.stdout), p.stdout
    assert "simulate" in p.stderr  # the progress bar
    for figure in ("walkthrough-bound.png", "walkthrough-trajectory.png"):
        assert (tmp_path / figure).stat().st_size > 1000, figure


def test_pip_install_into_a_venv(tmp_path):
    # A venv that sees Debian's numpy, setuptools, wheel and pip; the extension is built
    # in the tests' build folder (BOUNDCHECK_CMAKE_BUILD_DIR: up to date, so nothing is
    # compiled); --no-index: nothing may be downloaded.
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip",
                    str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["BOUNDCHECK_CMAKE_BUILD_DIR"] = str(pathlib.Path(BINARY).parent)
    env["BOUNDCHECK_SETUPTOOLS_BUILD"] = str(tmp_path / "setuptools")
    env["CMAKE_BUILD_PARALLEL_LEVEL"] = "1"
    p = subprocess.run([str(python), "-m", "pip", "install", "--no-build-isolation", "--no-index",
                        "--no-cache-dir", "--disable-pip-version-check", "-q", SOURCE_DIR],
                       capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    # The source tree gained nothing (setuptools' files went to tmp_path).
    assert not list(pathlib.Path(SOURCE_DIR, "python").glob("*.egg-info"))
    code = ("import boundcheck, inspect, sys\n"
            "print(boundcheck.__file__)\n"
            f"print(boundcheck.bounds({os.path.join(SOURCE_DIR, 'reports', 'plants', 'example.toml')!r},"
            " set={'controller.u_max': 3.0})['overrides'])\n")
    p = subprocess.run([str(python), "-c", code], capture_output=True, text=True, timeout=120,
                       env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    where, overrides = p.stdout.strip().splitlines()
    assert where.startswith(str(venv)), where
    assert overrides == "['controller.u_max=3.0']"
