"""scripts/recheck.py against boundcheck's own output where an e-value leaves the double
range (issue 28 item 3): e_fail is then null in the JSON, and log10_e_fail carries it.

A negative control at delta = 1e-7 in one batch of 50 trials, all violating, gives
E_fail ~ 10^344. The C++ statistics write its log; the script recomputes it in decimal
arithmetic and must agree, and must disagree with a forged or missing log. Needs the
built binary (BOUNDCHECK_BINARY, set by ctest) and pytest; about 1 s.
"""
import json
import os
import subprocess
import sys

sys.dont_write_bytecode = True
SOURCE = os.environ["BOUNDCHECK_SOURCE_DIR"]
BINARY = os.environ["BOUNDCHECK_BINARY"]
SCRIPT = os.path.join(SOURCE, "scripts", "recheck.py")
CLAIM = "prop:stability-random-varying-param"


def overflowing_check_json():
    cmd = [BINARY, "check", os.path.join(SOURCE, "reports", "plants", "example.toml"),
           "--set", "bound.delta=1e-7", "--claims", CLAIM, "--perturb", CLAIM + "=1e-6",
           "--batch-size", "50", "--scale", "0.1", "--threads", "2", "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 1, p.stderr  # the negative control fails: exit 1
    return json.loads(p.stdout)


def recheck(tmp_path, doc):
    path = tmp_path / "check.json"
    path.write_text(json.dumps(doc))
    p = subprocess.run([sys.executable, SCRIPT, str(path)], capture_output=True, text=True,
                       timeout=120)
    assert "Traceback" not in p.stdout + p.stderr, p.stderr
    return p.returncode, p.stdout


def test_an_e_value_past_the_double_range_is_written_as_its_log_and_rechecked(tmp_path):
    doc = overflowing_check_json()
    (result,) = doc["checks"]
    s = result["sequential"]
    assert result["verdict"] == "FAIL" and s["reason"] == "fail" and s["batches"] == 1
    assert s["e_fail"] is None  # 10^344 is not a double
    assert 308.5 < s["log10_e_fail"] < 1000
    assert "(e = 10^%.1f)" % s["log10_e_fail"] in result["notes"]
    assert s["e_pass"] is not None and s["log10_e_pass"] < 0
    code, out = recheck(tmp_path, doc)
    assert code == 0 and "all agree" in out, out

    forged = json.loads(json.dumps(doc))
    forged["checks"][0]["sequential"]["log10_e_fail"] += 0.01
    code, out = recheck(tmp_path, forged)
    assert code == 1 and "log10_e_fail is" in out, out

    forged["checks"][0]["sequential"]["log10_e_fail"] = None
    code, out = recheck(tmp_path, forged)
    assert code == 1 and "log10_e_fail is null" in out, out
