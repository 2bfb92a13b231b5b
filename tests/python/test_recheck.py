"""scripts/recheck.py (issue 28 item 5): re-checking the probability verdicts of a
results.json from its per-batch counts.

The fixtures (tests/python/recheck_fixtures/*.json, written by make_fixtures.py with the
script's own math) must pass; numbers computed by hand here pin that math; forged files
(verdict, stop batch, counts, p-values, Holm) must fail with exit 1, malformed ones exit 2
with a message naming the file and the key. Standard library and pytest only; a few seconds.
"""
import copy
import decimal
import json
import math
import os
import subprocess
import sys

import pytest

sys.dont_write_bytecode = True  # nothing written beside the script or the fixtures
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPT = os.path.join(ROOT, "scripts", "recheck.py")
FIXTURES = os.path.join(HERE, "recheck_fixtures")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
sys.path.insert(0, FIXTURES)
import make_fixtures  # noqa: E402
import recheck as R  # noqa: E402

NAMES = ["pass_batch3", "fail", "budget", "family_g3", "holm_downgrade"]
AR = R.Arithmetic(exact=False)


@pytest.fixture(autouse=True)
def decimal_context():
    with decimal.localcontext(AR.context):
        yield


def fixture(name):
    with open(os.path.join(FIXTURES, name + ".json")) as f:
        return json.load(f)


def results(doc):
    return doc["checks"]["checks"]


def run(*paths, exact=False):
    args = [sys.executable, SCRIPT, *paths] + (["--exact"] if exact else [])
    p = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert "Traceback" not in p.stderr + p.stdout, p.stderr
    return p.returncode, p.stdout, p.stderr


def write(tmp_path, doc, name="results.json"):
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return str(path)


def refresh(doc):
    """Recomputes what boundcheck would write around edited counts: each sequential
    record's p- and e-values at its last batch, the per-check verdicts, Holm, the totals.
    A forgery built with it is consistent everywhere except where the test breaks it."""
    rs = results(doc)
    for r in rs:
        if r.get("verdict_unadjusted"):
            r["verdict"] = r["verdict_unadjusted"]
        s = r.get("sequential")
        if s is None or s["reason"] == "not-applicable":
            continue
        s["batches"], s["trials_used"] = len(s["trials_per_batch"]), sum(s["trials_per_batch"])
        r["trials"] = s["trials_used"]
        r["violations"] = max(sum(row) for row in s["violations_per_batch"])
        t = R.anytime_trace(AR, s["delta"], s["trials_per_batch"], s["violations_per_batch"])[-1]
        pp = [R.p_of(AR, m) for m in t["max_pass"]]
        pf = [R.p_of(AR, m) for m in t["max_fail"]]
        s["e_pass"] = float(t["max_pass"][pp.index(max(pp))])
        s["e_fail"] = float(t["max_fail"][pf.index(min(pf))])
        s["log10_e_pass"] = R.log10_of(AR, t["max_pass"][pp.index(max(pp))])
        s["log10_e_fail"] = R.log10_of(AR, t["max_fail"][pf.index(min(pf))])
        r["p_pass"] = s["p_pass"] = float(t["p_pass"])
        r["p_fail"] = s["p_fail"] = float(t["p_fail"])
        r["verdict"] = R.verdict_options(AR, r["applicable"], t["p_fail"], t["p_pass"], s["alpha"])[0]
    return make_fixtures.results_json(rs)


# ---- Numbers computed by hand (floats, math.fsum), not by the script ---------------------
def test_e_pass_at_k0_n50_delta005_by_hand():
    # 1/2 (0.95)^-50 + sum_{j=1..9} (1/18) ((1 - 0.005 j)/0.95)^50
    hand = 0.5 * 0.95**-50 + math.fsum((1 / 18) * ((1 - 0.005 * j) / 0.95) ** 50 for j in range(1, 10))
    assert math.isclose(float(R.e_pass(AR, 0.05, 50, 0)), hand, rel_tol=1e-13)
    assert math.isclose(hand, 8.747640569, rel_tol=1e-9)


def test_e_pass_at_k1_has_no_q0_term():
    # k = 1 of n = 50: sum_{j=1..9} (1/18) (j/10) ((1 - 0.005 j)/0.95)^49
    hand = math.fsum((1 / 18) * (j / 10) * ((1 - 0.005 * j) / 0.95) ** 49 for j in range(1, 10))
    assert math.isclose(float(R.e_pass(AR, 0.05, 50, 1)), hand, rel_tol=1e-13)


def test_e_fail_grid_and_value_by_hand():
    # delta = 0.05: c = 1.5, 2, 3, 4, 6, 8, 12, 16 (24 * 0.05 >= 1), weights 1/8.
    assert [float(c) for c in R.fail_multipliers(0.05)] == [1.5, 2, 3, 4, 6, 8, 12, 16]
    cs = [1.5, 2, 3, 4, 6, 8, 12, 16]
    hand = math.fsum(c**15 * ((1 - 0.05 * c) / 0.95) ** 35 for c in cs) / 8
    assert math.isclose(float(R.e_fail(AR, 0.05, 50, 15)), hand, rel_tol=1e-12)
    # delta = 0.7 keeps no multiplier (1.5 * 0.7 >= 1): the single r = 0.85.
    assert R.fail_multipliers(0.7) == []
    hand = (0.85 / 0.7) ** 3 * (0.15 / 0.3) ** 2
    assert math.isclose(float(R.e_fail(AR, 0.7, 5, 3)), hand, rel_tol=1e-13)


def test_pass_batch3_stops_where_the_hand_values_say():
    # alpha_stop = 0.05/10 = 0.005, so PASS needs E_pass >= 200: not after 100 trials, after 150.
    e = lambda n: 0.5 * 0.95**-n + math.fsum((1 / 18) * ((1 - 0.005 * j) / 0.95) ** n for j in range(1, 10))
    assert e(50) < e(100) < 200 <= e(150)
    s = results(fixture("pass_batch3"))[1]["sequential"]
    assert (s["batches"], s["trials_used"], s["reason"]) == (3, 150, "pass")
    assert math.isclose(s["p_pass"], 1 / e(150), rel_tol=1e-12)


def test_holm_by_hand():
    adjusted = R.holm_adjusted(AR, [AR.num(0.01), AR.num(0.04), AR.num(0.03)])
    assert [float(a) for a in adjusted] == pytest.approx([0.03, 0.06, 0.06], rel=1e-15)
    # The downgrade fixture: p_pass = 1/E_pass(100, 0) = 0.0101 <= 0.05 alone; Holm over 10.
    e100 = 0.5 * 0.95**-100 + math.fsum((1 / 18) * ((1 - 0.005 * j) / 0.95) ** 100 for j in range(1, 10))
    r = results(fixture("holm_downgrade"))[0]
    assert math.isclose(r["p_pass"], 1 / e100, rel_tol=1e-12)
    assert math.isclose(r["p_pass_holm"], 10 / e100, rel_tol=1e-12)
    assert (r["verdict_unadjusted"], r["verdict"]) == ("PASS", "INCONCLUSIVE")


def test_fixed_design_binomial_by_hand(tmp_path):
    # A record of the fixed design (one look at the budget): k = 1 of 100 at delta = 0.05,
    # p_pass = P(Bin(100, 0.05) <= 1) = 0.95^100 + 100 (0.05) 0.95^99, p_fail = 1 - 0.95^100.
    doc = fixture("pass_batch3")
    r = results(doc)[1]
    s = r["sequential"]
    s.update(stopping="fixed", reason="fixed", budget=100, batch_size=50, trials_per_batch=[100],
             violations_per_batch=[[1]], batches=1, trials_used=100, e_pass=None, e_fail=None)
    r["trials"], r["violations"] = 100, 1
    r["p_pass"] = s["p_pass"] = 0.95**100 + 100 * 0.05 * 0.95**99
    r["p_fail"] = s["p_fail"] = 1 - 0.95**100
    r["verdict"] = "PASS"  # 0.037 <= alpha; Holm keeps it (the largest p_pass of the family)
    doc = make_fixtures.results_json(results(doc))
    code, out, err = run(write(tmp_path, doc))
    assert code == 0, out + err
    results(doc)[1]["p_pass"] *= 1.001
    assert run(write(tmp_path, doc))[0] == 1


# ---- The fixtures agree, in decimal and in exact rationals --------------------------------
def test_fixtures_are_what_the_generator_writes():
    for name, doc in make_fixtures.fixtures().items():
        with open(os.path.join(FIXTURES, name + ".json")) as f:
            assert f.read() == make_fixtures.text(doc), name


@pytest.mark.parametrize("name", NAMES)
def test_fixture_agrees(name):
    code, out, err = run(os.path.join(FIXTURES, name + ".json"))
    assert code == 0, out + err
    assert "all agree" in out and "DISAGREE" not in out


def test_exact_rationals_agree_on_every_fixture():
    code, out, err = run(*[os.path.join(FIXTURES, n + ".json") for n in NAMES], exact=True)
    assert code == 0, out + err


def test_a_check_json_written_by_boundcheck_agrees(tmp_path):
    # Written by the C++ implementation (issue 28 work in progress, 2026-12-25):
    #   boundcheck check reports/plants/example.toml --claims prop:stability-random-varying-param,
    #     eqn:combined-main-result-2,theorem:simplified-bound-v3,theorem:stability-bound-all-epsilon,
    #     assump:bmsb,lemma:stability-deterministic-param --scale 0.2 --threads 1
    #     --perturb eqn:combined-main-result-2=0.01 --json
    # Families of G = 16 taus that PASS after 3 batches, a negative control that FAILs after
    # one, a probability claim without a sequential record and an expectation claim.
    path = os.path.join(FIXTURES, "boundcheck_check_example.json")
    with open(path) as f:
        doc = json.load(f)
    checks = doc["checks"]  # a check JSON: the results at the top
    assert [r["sequential"]["reason"] for r in checks if "sequential" in r] == ["pass", "pass", "pass", "fail"]
    assert all(r["sequential"]["members"] == 16 for r in checks if "sequential" in r)
    code, out, err = run(path)
    assert code == 0 and "4 sequential records, Holm over 6 statistical results" in out, out + err
    # The negative control: taus 1 and 2 both have 50 of 50 violations, so one count fewer at
    # tau 1 changes no reported number (tau 2 still decides) and agrees; one fewer at both
    # changes p_fail, e_fail and Holm.
    row = checks[4]["sequential"]["violations_per_batch"]
    assert row[0] == row[1] == [50]
    row[0][0] = 49
    assert run(write(tmp_path, doc))[0] == 0
    row[1][0] = 49
    code, out, _ = run(write(tmp_path, doc))
    assert code == 1 and "p_fail is" in out, out


def test_the_fixtures_cover_pass_fail_budget_family_and_downgrade():
    seq = lambda n, i: results(fixture(n))[i]["sequential"]
    assert seq("fail", 0)["reason"] == "fail" and results(fixture("fail"))[0]["verdict"] == "FAIL"
    assert seq("budget", 0)["reason"] == "budget" and results(fixture("budget"))[0]["verdict"] == "INCONCLUSIVE"
    g3 = results(fixture("family_g3"))
    assert [r["sequential"]["reason"] for r in g3[:3]] == ["pass", "fail", "not-applicable"]
    assert all(r["sequential"]["members"] == 3 for r in g3[:3])
    assert fixture("holm_downgrade")["checks"]["familywise"]["downgraded_pass"] == 1


def test_a_report_folder_and_the_fixed_design(tmp_path):
    write(tmp_path, fixture("budget"))
    assert run(str(tmp_path))[0] == 0
    code, out, _ = run(os.path.join(ROOT, "reports", "example", "results.json"))
    if "sequential" not in open(os.path.join(ROOT, "reports", "example", "results.json")).read():
        assert code == 0 and "no sequential records" in out


def test_a_tie_within_1e9_agrees_either_way(tmp_path):
    # One claim, alpha = alpha_stop within 1e-11 of p_pass after 100 trials: stopping there
    # (pass) and running on to the budget both agree; 1e-6 away only one of them does.
    base = fixture("holm_downgrade")
    rs = results(base)[:1]
    base["checks"]["checks"] = rs
    p = rs[0]["p_pass"]
    for factor, reason, expect in ((1 + 1e-11, "pass", 0), (1 - 1e-11, "budget", 0),
                                   (1 - 1e-11, "pass", 0), (1 - 1e-6, "pass", 1)):
        doc = copy.deepcopy(base)
        r = results(doc)[0]
        s = r["sequential"]
        s.update(alpha=p * factor, alpha_stop=p * factor, family_size=1, reason=reason)
        r["alpha"] = p * factor
        r["verdict"], r["verdict_unadjusted"] = "PASS", None
        doc["checks"]["familywise"].update(alpha=p * factor, family_size=1, downgraded_pass=0)
        r["p_pass_holm"], r["p_fail_holm"] = r["p_pass"], r["p_fail"]
        code, out, err = run(write(tmp_path, doc))
        assert code == expect, (factor, reason, out, err)
        if expect == 0:
            assert "tie within 1e-9" in out


# ---- Forgeries: exit 1 ----------------------------------------------------------------------
def forge_verdict(doc):
    results(doc)[1]["verdict"] = "FAIL"


def forge_budget_verdict(doc):
    results(doc)[0]["verdict"] = "PASS"


def forge_late_stop(doc):  # one more batch (consistent p-values): stopped after the decisive batch
    s = results(doc)[1]["sequential"]
    s["trials_per_batch"].append(50)
    s["violations_per_batch"][0].append(0)
    return refresh(doc)


def forge_early_stop(doc):  # pass after 2 batches (consistent p-values): not yet decided
    s = results(doc)[1]["sequential"]
    del s["trials_per_batch"][2:], s["violations_per_batch"][0][2:]
    return refresh(doc)


def forge_early_budget(doc):  # "budget" after 3 of 4 batches
    s = results(doc)[0]["sequential"]
    del s["trials_per_batch"][3:], s["violations_per_batch"][0][3:]
    return refresh(doc)


def forge_count(doc):  # one violation fewer than observed, nothing else changed
    results(doc)[0]["sequential"]["violations_per_batch"][0][1] -= 1


def forge_member_count(doc):
    results(doc)[1]["sequential"]["violations_per_batch"][1][0] = 5


def forge_p_pass(doc):
    r = results(doc)[1]
    r["p_pass"] = r["sequential"]["p_pass"] = r["p_pass"] * 1.01


def forge_result_p_fail(doc):
    results(doc)[0]["p_fail"] = 0.5 * results(doc)[0]["p_fail"]


def forge_holm(doc):  # the downgrade undone
    r = results(doc)[0]
    r["verdict"], r["verdict_unadjusted"], r["p_pass_holm"] = "PASS", None, r["p_pass"]
    doc["checks"]["familywise"]["downgraded_pass"] = 0


def forge_e_pass(doc):
    results(doc)[1]["sequential"]["e_pass"] *= 2


def forge_log10_e_fail(doc):
    results(doc)[0]["sequential"]["log10_e_fail"] += 1e-6


def forge_log10_e_pass_null(doc):
    results(doc)[1]["sequential"]["log10_e_pass"] = None


def forge_family_size(doc):  # alpha_stop = alpha/5 although the run has 10 statistical claims
    s = results(doc)[1]["sequential"]
    s["family_size"], s["alpha_stop"] = 5, 0.01


def forge_trials_used(doc):
    results(doc)[1]["sequential"]["trials_used"] = 100


def forge_reason(doc):
    results(doc)[0]["sequential"]["reason"] = "fail"


def forge_batch_sizes(doc):  # batches of 60 and 40 trials, consistent p-values: not the design
    results(doc)[1]["sequential"]["trials_per_batch"][:2] = [60, 40]
    return refresh(doc)


def forge_total(doc):
    doc["stopping"]["trials_used"] = 50


def forge_expectation_p(doc):  # an expectation claim's p changes Holm for the probability claim
    results(doc)[2]["p_pass"] = 1e-5


@pytest.mark.parametrize("name,forge,says", [
    ("pass_batch3", forge_verdict, "the final verdict is FAIL"),
    ("budget", forge_budget_verdict, "PASS"),
    ("pass_batch3", forge_late_stop, "stopped too late"),
    ("pass_batch3", forge_early_stop, "do not decide it"),
    ("budget", forge_early_budget, "of the budget 200 trials were used"),
    ("fail", forge_count, "recomputed anytime p-value"),
    ("family_g3", forge_member_count, "DISAGREE"),
    ("pass_batch3", forge_p_pass, "p_pass is"),
    ("fail", forge_result_p_fail, "p_fail is"),
    ("holm_downgrade", forge_holm, "Holm"),
    ("pass_batch3", forge_e_pass, "e_pass is"),
    ("fail", forge_log10_e_fail, "log10_e_fail is"),
    ("pass_batch3", forge_log10_e_pass_null, "log10_e_pass is null"),
    ("pass_batch3", forge_family_size, "family_size is 5"),
    ("pass_batch3", forge_trials_used, "trials_used is 100"),
    ("budget", forge_reason, "reason fail"),
    ("pass_batch3", forge_expectation_p, "p_pass_holm"),
    ("pass_batch3", forge_batch_sizes, "batch 0 has 60 trials"),
    ("pass_batch3", forge_total, "stopping.trials_used"),
])
def test_a_forgery_disagrees(tmp_path, name, forge, says):
    doc = fixture(name)
    doc = forge(doc) or doc
    code, out, err = run(write(tmp_path, doc))
    assert code == 1, out + err
    assert "DISAGREE" in out and says in out, out


def test_a_file_without_the_log10_keys_is_checked_without_them(tmp_path):
    # Results written before log10_e_pass / log10_e_fail existed (2026-12-25) still agree.
    doc = fixture("pass_batch3")
    for r in results(doc):
        if r.get("sequential"):
            del r["sequential"]["log10_e_pass"], r["sequential"]["log10_e_fail"]
    code, out, err = run(write(tmp_path, doc))
    assert code == 0, out + err


def test_anytime_without_sequential_records_disagrees(tmp_path):
    doc = fixture("budget")
    del results(doc)[0]["sequential"]
    code, out, _ = run(write(tmp_path, doc))
    assert code == 1 and "no probability result has a sequential record" in out


def test_one_bad_file_decides_the_exit_status(tmp_path):
    good = os.path.join(FIXTURES, "fail.json")
    bad = fixture("fail")
    forge_count(bad)
    assert run(good, write(tmp_path, bad, "bad.json"))[0] == 1
    assert run(good, write(tmp_path, "{", "broken.json"))[0] == 2


# ---- Malformed files: exit 2, the file and the key named -----------------------------------
def seq_of(doc, i=1):
    return results(doc)[i]["sequential"]


def replace(text):
    """A mutation that replaces the whole file by text."""
    return lambda doc: ("text", text)


def nan_p_pass(doc):
    key = '"p_pass": %r' % seq_of(doc)["p_pass"]
    text = json.dumps(doc)
    assert key in text
    return ("text", text.replace(key, '"p_pass": NaN'))


MALFORMED = [
    ("not JSON", replace('{"checks": ['), "is not JSON"),
    ("an array", replace("[]"), "the document is []"),
    ("no checks", replace('{"format": "x"}'), "checks is missing"),
    ("no delta", lambda d: seq_of(d).pop("delta"), "sequential.delta is missing"),
    ("delta a string", lambda d: seq_of(d).update(delta="0.05"), 'sequential.delta is "0.05"'),
    ("delta 1", lambda d: seq_of(d).update(delta=1.0), "sequential.delta is 1.0, but must be a number < 1"),
    ("trials a string", lambda d: seq_of(d).update(trials_per_batch="50,50,50"), "trials_per_batch"),
    ("no batches", lambda d: seq_of(d).update(trials_per_batch=[]), "trials_per_batch is []"),
    ("negative count", lambda d: seq_of(d)["violations_per_batch"][0].__setitem__(1, -1),
     "violations_per_batch[0][1] is -1"),
    ("count beyond trials", lambda d: seq_of(d)["violations_per_batch"][0].__setitem__(0, 51),
     "violations_per_batch[0][0] is 51, but must be at most the batch's trials (50)"),
    ("a boolean count", lambda d: seq_of(d)["violations_per_batch"][0].__setitem__(0, True),
     "must be an integer"),
    ("a fractional count", lambda d: seq_of(d)["violations_per_batch"][0].__setitem__(0, 0.5),
     "must be an integer"),
    ("members mismatch", lambda d: seq_of(d).update(members=2), "one array per member (members = 2)"),
    ("counts per batch mismatch", lambda d: seq_of(d)["violations_per_batch"][0].pop(),
     "an array of 3 counts"),
    ("members_tau mismatch", lambda d: seq_of(d).update(members_tau=[1, 2]), "members_tau"),
    ("unknown method", lambda d: seq_of(d).update(method="sprt"), 'method is "sprt"'),
    ("a NaN p-value", nan_p_pass, "p_pass is NaN"),
    ("unknown verdict", lambda d: results(d)[1].update(verdict="MAYBE"), "checks.checks[1].verdict"),
    ("no familywise", lambda d: d["checks"].pop("familywise"), "checks.familywise is missing"),
    ("applicable a string", lambda d: results(d)[1].update(applicable="yes"), "applicable"),
    ("zero batch size", lambda d: seq_of(d).update(batch_size=0), "batch_size is 0"),
    ("sequential not an object", lambda d: results(d)[1].update(sequential=[1]), "sequential is [1]"),
]


@pytest.mark.parametrize("what,mutate,says", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_a_malformed_file_is_refused(tmp_path, what, mutate, says):
    doc = fixture("pass_batch3")
    out = mutate(doc)
    text = out[1] if isinstance(out, tuple) and out[:1] == ("text",) else json.dumps(doc)
    path = write(tmp_path, text)
    code, stdout, err = run(path)
    assert code == 2, stdout + err
    assert path in err and says in err, err


def test_a_folder_without_results_json_is_refused(tmp_path):
    code, _, err = run(str(tmp_path))
    assert code == 2 and "results.json" in err and "cannot be read" in err
