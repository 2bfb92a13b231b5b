"""simulate --dump read with h5py (Debian's python3-h5py): the datasets and
attributes of the dump, and the quantiles recomputed from it equal --json's
grid exactly (the inverse empirical CDF of lib/quantile.h).

Run by ctest with /usr/bin/python3; BOUNDCHECK_BINARY names the command."""
import json
import math
import os
import subprocess

import h5py
import numpy as np

BINARY = os.environ["BOUNDCHECK_BINARY"]


def run(args):
    out = subprocess.run([BINARY] + args, check=True, capture_output=True, text=True)
    return out.stdout


def inverse_ecdf(values, p):
    """Q(p) = x_(max(1, ceil(N p))), NaN ranked above +inf (docs/simulator.md)."""
    finite_first = sorted(values, key=lambda v: (math.isnan(v), v))
    return finite_first[max(1, math.ceil(len(values) * p)) - 1]


def test_dump_matches_json_grid(tmp_path):
    dump = tmp_path / "trials.h5"
    args = ["simulate", "--example", "plant1", "--trials", "40", "--horizon", "300",
            "--seed", "7", "--times", "5,55", "--json"]
    grid = json.loads(run(args + ["--dump", str(dump)]))["grid"]
    with h5py.File(dump, "r") as f:
        assert f.attrs["plant_name"] == "plant1"
        assert int(f.attrs["seed"]) == 7
        assert f.attrs["version"]
        assert int(f.attrs["trials_from"]) == 0 and int(f.attrs["trials_to"]) == 40
        assert f.attrs["quantile_definition"] == "inverse-ecdf (type 1)"
        t = f["t"][:]
        state = f["state_norm"][:]
        assert state.shape == (40, len(t))
        assert f["tau"].shape[0] == f["subsampled_state_norm"].shape[1]
        assert f["subsampled_state_norm"].shape[0] == 40
        err = f["estimation_error"][:]
        assert err.shape == state.shape
        assert np.all(np.isnan(err[:, 0]))  # no estimate at t = 0
        assert np.all(np.isfinite(err[:, 1:]))
        assert f["max_abs_u"].shape == (40,)
        assert np.all(f["max_abs_u"][:] > 0)
        assert np.all(state[:, 0] == state[0, 0])  # every trial starts at x0
    assert [g["t"] for g in grid] == list(t)
    for g, row in zip(range(len(t)), grid):
        column = list(state[:, g])
        assert row["median"] == inverse_ecdf(column, 0.5)
        assert row["p90"] == inverse_ecdf(column, 0.9)
    # The negative control: the linear (type 7) quantile differs somewhere.
    assert any(row["median"] != float(np.quantile(state[:, g], 0.5))
               for g, row in enumerate(grid) if g > 0)
