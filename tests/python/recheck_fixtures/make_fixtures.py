#!/usr/bin/env python3
"""Writes the results.json fixtures of tests/python/test_recheck.py (run it after a change
of the contract; the test checks that the committed files are what it writes).

Each fixture is built the way boundcheck builds a results.json (issue 28's contract): the
claim's planned violations per batch are run through the stopping rule with the script's
own math (scripts/recheck.py), the record is cut at the stop, the per-check verdict is
VerdictOf at alpha, and Holm runs over the file's family. The p-values are written as the
nearest doubles. Hand-computed values pinned in the test keep this from being circular.
"""
import decimal
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", "scripts"))
import recheck as R  # noqa: E402

ALPHA = 0.05
AR = R.Arithmetic(exact=False)


def sequential_claim(claim, delta, budget, planned, batch_size=50, taus=None, family_size=1,
                     applicable=True, bound_defined=True):
    """A probability result with its sequential record; planned[g][b] are the violations
    member g would see in batch b if the claim ran to the budget."""
    alpha_stop = ALPHA / family_size
    tpb_all = [min(batch_size, budget - b * batch_size) for b in range(-(-budget // batch_size))]
    G = len(planned)
    trace = R.anytime_trace(AR, delta, tpb_all, planned)
    stop, reason = len(tpb_all) - 1, "budget"
    if not bound_defined:
        stop, reason = 0, "not-applicable"
    else:
        for b, t in enumerate(trace):
            if R.decided(AR, t["p_pass"], alpha_stop, strict=False) == "yes":
                stop, reason = b, "pass"
                break
            if R.decided(AR, t["p_fail"], alpha_stop, strict=True) == "yes":
                stop, reason = b, "fail"
                break
    t = trace[stop]
    tpb = tpb_all[: stop + 1]
    vpb = [row[: stop + 1] for row in planned]
    pp = [R.p_of(AR, m) for m in t["max_pass"]]
    pf = [R.p_of(AR, m) for m in t["max_fail"]]
    e_pass = t["max_pass"][pp.index(max(pp))]
    e_fail = t["max_fail"][pf.index(min(pf))]
    p_pass, p_fail = float(t["p_pass"]), float(t["p_fail"])
    if not bound_defined:
        p_pass = p_fail = 1.0
    verdict = R.verdict_options(AR, applicable, AR.num(p_fail), AR.num(p_pass), ALPHA)[0]
    totals = [sum(row) for row in vpb]
    seq = {
        "method": R.METHOD, "stopping": "anytime", "alpha": ALPHA, "family_size": family_size,
        "alpha_stop": alpha_stop, "delta": delta, "members": G, "batch_size": batch_size,
        "budget": budget, "batches": stop + 1, "trials_used": sum(tpb), "reason": reason,
        "trials_per_batch": tpb, "violations_per_batch": vpb, "members_tau": taus or [],
        "e_pass": float(e_pass), "e_fail": float(e_fail),
        "log10_e_pass": R.log10_of(AR, e_pass), "log10_e_fail": R.log10_of(AR, e_fail),
        "p_pass": p_pass, "p_fail": p_fail,
        "fixed_design": {"trials": budget, "method": "exact binomial (Clopper-Pearson), one look"},
    }
    return {"claim": claim, "kind": "probability", "applicable": applicable, "verdict": verdict,
            "alpha": ALPHA, "delta": delta, "p_pass": p_pass, "p_fail": p_fail,
            "trials": sum(tpb), "violations": max(totals), "sequential": seq}


def expectation_claim(claim, p_pass, p_fail):
    verdict = R.verdict_options(AR, True, AR.num(p_fail), AR.num(p_pass), ALPHA)[0]
    return {"claim": claim, "kind": "expectation", "applicable": True, "verdict": verdict,
            "alpha": ALPHA, "delta": None, "p_pass": p_pass, "p_fail": p_fail,
            "trials": 1000, "violations": 0}


def deterministic_claim(claim):
    return {"claim": claim, "kind": "deterministic", "applicable": True, "verdict": "PASS",
            "alpha": None, "delta": None, "p_pass": None, "p_fail": None, "trials": 4000,
            "violations": 0}


def results_json(results):
    """Holm over the family, as ApplyFamilywiseControl does, and the file around it."""
    family = [r for r in results if r["kind"] != "deterministic" and r["applicable"]
              and r["verdict"] != "NOT-APPLICABLE"]
    one = AR.num(1)
    p = lambda x: one if x is None else AR.num(x)
    adj_fail = R.holm_adjusted(AR, [p(r["p_fail"]) for r in family])
    adj_pass = R.holm_adjusted(AR, [p(r["p_pass"]) for r in family])
    down = {"FAIL": 0, "PASS": 0}
    for r in results:
        r.update({"p_fail_holm": None, "p_pass_holm": None, "verdict_unadjusted": None,
                  "familywise": ""})
    for r, af, ap in zip(family, adj_fail, adj_pass):
        r["p_fail_holm"], r["p_pass_holm"] = float(af), float(ap)
        before = r["verdict"]
        if (before == "FAIL" and R.decided(AR, af, ALPHA, True) == "no") or \
           (before == "PASS" and R.decided(AR, ap, ALPHA, False) == "no"):
            r["verdict"], r["verdict_unadjusted"] = "INCONCLUSIVE", before
            down[before] += 1
    seq = [r["sequential"] for r in results if "sequential" in r]
    return {
        "format": "boundcheck-results", "version": 1,
        "checks": {"checks": results, "notes": [],
                   "familywise": {"method": "holm", "alpha": ALPHA, "family_size": len(family),
                                  "downgraded_fail": down["FAIL"], "downgraded_pass": down["PASS"]}},
        "stopping": {"rule": "anytime", "batch_size": 50,
                     "trials_used": sum(s["trials_used"] for s in seq),
                     "budget": sum(s["budget"] for s in seq)},
    }


def fixtures():
    z = lambda batches: [0] * batches
    out = {}
    # PASS at batch 3 with zero violations: delta 0.05, m = 10 (alpha_stop = 0.005, 1/0.005 = 200;
    # E_pass = 8.75, 98.6, 1205.6 after 50, 100, 150 trials).
    out["pass_batch3"] = results_json(
        [deterministic_claim("lemma:perturb-bound-matrix-product"),
         sequential_claim("prop:estim-bound-all-time", 0.05, 1000, [z(20)], family_size=10)]
        + [expectation_claim(f"eqn:expectation-{i}", 1e-4 * (i + 1), 1.0) for i in range(9)])
    # FAIL: 8 violations in each batch of 50 against delta = 0.05, m = 3 (stops at batch 2).
    out["fail"] = results_json(
        [sequential_claim("prop:estim-bound", 0.05, 500, [[8] * 10], family_size=3),
         expectation_claim("lemma:stability-deterministic-param", 0.001, 1.0),
         expectation_claim("eqn:deterministic-param-bounds", 1.0, 1.0)])
    # At the budget undecided: a rate of about delta (2, 3, 2, 3 of 50 at delta = 0.05).
    out["budget"] = results_json(
        [sequential_claim("prop:estim-bound", 0.05, 200, [[2, 3, 2, 3]], family_size=2),
         expectation_claim("lemma:stability-deterministic-param", 0.001, 1.0)])
    # A family of G = 3 taus (PASS only when every tau passes) and a G = 3 FAIL (Bonferroni),
    # beside a claim whose bound is undefined (not applicable, outside Holm); m = 4.
    out["family_g3"] = results_json(
        [sequential_claim("theorem:stability-bound-all-epsilon", 0.1, 500,
                          [z(10), [0, 1] + z(8), [1] + z(9)], taus=[1, 3, 10], family_size=4),
         sequential_claim("eqn:combined-main-result-2", 0.1, 500,
                          [z(10), [15, 15, 15] + z(7), [1, 2] + z(8)], taus=[1, 3, 10], family_size=4),
         sequential_claim("theorem:simplified-bound-v3", 0.1, 500, [z(10), z(10), z(10)],
                          taus=[1, 3, 10], family_size=4, applicable=False, bound_defined=False),
         expectation_claim("lemma:stability-deterministic-param", 0.2, 0.5)])
    # Holm downgrade: at the budget of 100 trials with no violation, p_pass = 1/E_pass(100, 0)
    # = 0.0101 passes alone at alpha = 0.05 but not alpha_stop = 0.005, and Holm over 10
    # (adjusted 0.101) makes it INCONCLUSIVE.
    out["holm_downgrade"] = results_json(
        [sequential_claim("prop:estim-bound", 0.05, 100, [z(2)], family_size=10)]
        + [expectation_claim(f"eqn:expectation-{i}", 1.0, 1.0) for i in range(9)])
    return out


def text(doc):
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


if __name__ == "__main__":
    with decimal.localcontext(AR.context):
        for name, doc in fixtures().items():
            with open(os.path.join(HERE, name + ".json"), "w") as f:
                f.write(text(doc))
            print("wrote", name + ".json")
