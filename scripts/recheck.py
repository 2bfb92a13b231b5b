#!/usr/bin/env python3
"""Re-checks the probability verdicts of a boundcheck results.json from its counts.

    python3 scripts/recheck.py results.json [more.json | REPORT_FOLDER ...] [--exact]

Issue 28, item 5 (docs/checker.md, "Re-checking a verdict"). For every result with a
"sequential" record this script recomputes, from the per-batch counts and the design
alone (trials_per_batch, violations_per_batch, delta, members, alpha_stop), every batch's
mixture e-values E_pass / E_fail per member, the anytime p-values, the batch and reason of
the stop, the per-check verdict at alpha, then Holm's step-down over the file's family of
statistical results and the final verdicts, and compares each with the file. Python
standard library only, written from the contract of the method (the grids and rules
below), not from boundcheck's C++ code.

Arithmetic. The doubles of the file are converted exactly (Decimal(float) is exact) and
everything is computed in decimal floating point with PRECISION = 80 significant digits
and an exponent range that neither overflows nor underflows. Each operation is rounded
with relative error <= 10^-79; an e-value is a sum of positive terms, each a product of
at most three integer powers of such numbers, so for n <= 10^8 trials its relative
error is below 10^-70, and so are those of the p-values and Holm's adjusted p-values
(products by integers, minima, maxima). A decision could differ from the one of exact
rational arithmetic only for a value within 10^-70 relative of its threshold, inside the
1e-9 band where either decision counts as agreeing (below). Exact rationals
(fractions.Fraction) give the same decisions but numbers of about 57 n bits, seconds to
minutes per claim at 10^4 trials; `--exact` uses them anyway (the tests compare both).

Agreement. boundcheck computes in double. A recomputed p-value within a relative 1e-9 of
a threshold it is compared with (alpha_stop for the stop, alpha for the per-check verdict,
alpha for Holm's adjusted p-values) agrees with whichever way the file decided ("tie
within 1e-9"). Reported numbers (p-values, e-values, Holm's adjusted p-values) must equal
the recomputed ones within a relative 1e-9.

Exit status: 0 iff every file agrees, 1 if some recomputed value disagrees, 2 if some
input cannot be read (the message names the file and the key).
"""

import decimal
import fractions
import json
import math
import os
import sys

PRECISION = 80
METHOD = "e-process-mixture-v1"
PASS_GRID_SIZE = 10  # J of the PASS mixture
RELATIVE_TOLERANCE = 1e-9
VERDICTS = ("PASS", "FAIL", "INCONCLUSIVE", "NOT-APPLICABLE")
KINDS = ("deterministic", "probability", "expectation")
REASONS = ("pass", "fail", "budget", "not-applicable", "fixed")
STOP_OF = {"PASS": "pass", "FAIL": "fail", "INCONCLUSIVE": "continue"}
TINY = 1e-300  # below this a double may have lost its digits (subnormal or underflow)


class InputError(Exception):
    """A file that cannot be re-checked: exit status 2."""


# ---- Arithmetic: Decimal at PRECISION digits (default) or exact Fractions -----------------
class Arithmetic:
    def __init__(self, exact):
        self.exact = exact
        self.context = decimal.Context(prec=PRECISION, rounding=decimal.ROUND_HALF_EVEN,
                                       Emax=decimal.MAX_EMAX, Emin=decimal.MIN_EMIN,
                                       traps=[decimal.InvalidOperation, decimal.DivisionByZero])

    def num(self, x):
        """The exact value of an int or a double."""
        return fractions.Fraction(x) if self.exact else decimal.Decimal(x)

    def ratio(self, a, b):
        """a / b for integers a, b."""
        return fractions.Fraction(a, b) if self.exact else decimal.Decimal(a) / decimal.Decimal(b)


def to_float(x):
    """The nearest double (inf beyond the double range), for printing and tolerances."""
    try:
        return float(x)
    except OverflowError:
        return math.inf


# ---- The mixture e-processes of one Bernoulli member (the contract, issue 28) ------------
def pass_grid(ar, delta):
    """[(weight, q/delta, (1-q)/(1-delta))]: q_0 = 0 with weight 1/2, q_j = delta j / J
    (j = 1..J-1) with weight 1/(2 (J-1)). q/delta of q_0 is 0 (0^0 = 1)."""
    d = ar.num(delta)
    grid = [(ar.ratio(1, 2), ar.num(0), 1 / (1 - d))]
    for j in range(1, PASS_GRID_SIZE):
        q = d * j / PASS_GRID_SIZE
        grid.append((ar.ratio(1, 2 * (PASS_GRID_SIZE - 1)), ar.ratio(j, PASS_GRID_SIZE),
                     (1 - q) / (1 - d)))
    return grid


def fail_multipliers(delta):
    """c = 3/2, 2, 3, 4, 6, 8, 12, 16, ... (c_{2i} = 3 2^(i-1), c_{2i+1} = 2^(i+1)), kept
    while c delta < 1. Membership is decided in double, as boundcheck does (c is exact in
    double, so this differs from the exact test only when c delta rounds to 1)."""
    kept = []
    i = 0
    while True:
        for c in (fractions.Fraction(3 * 2**i, 2), fractions.Fraction(2 ** (i + 1))):
            if float(c) * delta < 1.0:
                kept.append(c)
            else:
                return kept
        i += 1


def fail_grid(ar, delta):
    """[(weight, r/delta, (1-r)/(1-delta))] with r = c delta over the kept multipliers, equal
    weights; the single r = (1 + delta)/2 when none is kept (delta >= 2/3)."""
    d = ar.num(delta)
    cs = fail_multipliers(delta)
    if not cs:
        r = (1 + d) / 2
        return [(ar.num(1), r / d, (1 - r) / (1 - d))]
    grid = []
    for c in cs:
        cc = ar.ratio(c.numerator, c.denominator)
        grid.append((ar.ratio(1, len(cs)), cc, (1 - cc * d) / (1 - d)))
    return grid


def e_value(grid, n, k):
    """sum_j w_j (q_j/delta)^k ((1-q_j)/(1-delta))^(n-k), with 0^0 = 1."""
    total = 0
    for w, a, b in grid:
        if a == 0:
            if k > 0:
                continue
            term = w
        else:
            term = w * a**k
        total += term * b ** (n - k)
    return total


def e_pass(ar, delta, n, k):
    return e_value(pass_grid(ar, delta), n, k)


def e_fail(ar, delta, n, k):
    return e_value(fail_grid(ar, delta), n, k)


def p_of(ar, running_max):
    """The anytime p-value min(1, 1/max_s E_s)."""
    one = ar.num(1)
    return min(one, one / running_max) if running_max > 0 else one


def binomial_tails(ar, delta, n, k):
    """(P(Bin(n, delta) <= k), P(Bin(n, delta) >= k)), the fixed design's p_pass, p_fail."""
    d = ar.num(delta)
    pmf = (1 - d) ** n
    below = above = 0
    for i in range(n + 1):
        if i <= k:
            below += pmf
        if i >= k:
            above += pmf
        pmf = pmf * (n - i) / (i + 1) * d / (1 - d)
    one = ar.num(1)
    return min(one, below), min(one, above)


def anytime_trace(ar, delta, trials_per_batch, violations):
    """Per batch b: (n, p_pass(b), p_fail(b), per-member running maxima of E_pass, E_fail).
    violations[g][b] counts member g's violations in batch b."""
    members = len(violations)
    pg, fg = pass_grid(ar, delta), fail_grid(ar, delta)
    max_pass = [ar.num(0)] * members
    max_fail = [ar.num(0)] * members
    n, ks = 0, [0] * members
    trace = []
    for b, t in enumerate(trials_per_batch):
        n += t
        for g in range(members):
            ks[g] += violations[g][b]
            max_pass[g] = max(max_pass[g], e_value(pg, n, ks[g]))
            max_fail[g] = max(max_fail[g], e_value(fg, n, ks[g]))
        p_pass = max(p_of(ar, m) for m in max_pass)
        p_fail = min(ar.num(1), members * min(p_of(ar, m) for m in max_fail))
        trace.append({"n": n, "k": list(ks), "p_pass": p_pass, "p_fail": p_fail,
                      "max_pass": list(max_pass), "max_fail": list(max_fail)})
    return trace


def holm_adjusted(ar, ps):
    """Holm's adjusted p-values adj_(i) = max_{j<=i} min(1, (m - j + 1) p_(j))."""
    m = len(ps)
    order = sorted(range(m), key=lambda i: ps[i])
    adjusted = [None] * m
    running = ar.num(0)
    for rank, i in enumerate(order):
        running = max(running, min(ar.num(1), (m - rank) * ps[i]))
        adjusted[i] = running
    return adjusted


# ---- Comparisons with a threshold, three-valued ------------------------------------------
def decided(ar, p, threshold, strict):
    """'yes' / 'no' for p <= threshold (p < threshold if strict), 'tie' within a relative
    1e-9 of the threshold (either decision agrees)."""
    t = ar.num(threshold)
    if abs(p - t) <= t * ar.num(RELATIVE_TOLERANCE):
        return "tie"
    return "yes" if (p < t if strict else p <= t) else "no"


def verdict_options(ar, applicable, p_fail, p_pass, alpha):
    """The verdicts VerdictOf may give (several only at a tie within 1e-9)."""
    if not applicable:
        return ["NOT-APPLICABLE"]
    passed = decided(ar, p_pass, alpha, strict=False)
    failed = decided(ar, p_fail, alpha, strict=True)
    options = []
    if passed != "no":
        options.append("PASS")
    if passed != "yes":
        if failed != "no":
            options.append("FAIL")
        if failed != "yes":
            options.append("INCONCLUSIVE")
    return options


def close(recomputed, reported):
    """reported (a double or None) equals recomputed within a relative 1e-9."""
    if reported is None:
        return False
    r = to_float(recomputed)
    if math.isinf(r):
        return math.isinf(reported) and reported > 0
    if abs(r) < TINY and abs(reported) < TINY:
        return True
    return abs(reported - r) <= RELATIVE_TOLERANCE * max(abs(r), abs(reported))


def log10_of(ar, x):
    """log10 of a positive recomputed E (a Fraction or a Decimal), as a double."""
    if isinstance(x, fractions.Fraction):
        return math.log10(x.numerator) - math.log10(x.denominator)
    return float(x.log10(ar.context))


def close_log(recomputed, reported):
    """A reported log10 equals the recomputed one within 1e-9 (relative above 1)."""
    return abs(reported - recomputed) <= RELATIVE_TOLERANCE * max(1.0, abs(recomputed))


def fmt(x):
    return f"{to_float(x):.10g}"


# ---- Reading, with messages "<file>: <key> is <value>, but must be <rule>" ----------------
class Reader:
    def __init__(self, filename):
        self.filename = filename

    def fail(self, key, value, rule):
        shown = json.dumps(value)
        if len(shown) > 60:
            shown = shown[:57] + "..."
        raise InputError(f"{self.filename}: {key} is {shown}, but must be {rule}")

    def get(self, obj, key, where):
        if not isinstance(obj, dict):
            self.fail(where, obj, "an object")
        if key not in obj:
            raise InputError(f"{self.filename}: {where}.{key} is missing, but must be present")
        return obj[key]

    def integer(self, value, key, low=0):
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, value, "an integer")
        if value < low:
            self.fail(key, value, f"an integer >= {low}")
        return value

    def number(self, value, key, low=None, high=None, open_low=True, nullable=False):
        if value is None and nullable:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, value, "a number" + (" or null" if nullable else ""))
        if low is not None and (value < low or (open_low and value == low)):
            self.fail(key, value, f"a number {'>' if open_low else '>='} {low}")
        if high is not None and value > high:
            self.fail(key, value, f"a number <= {high}")
        return float(value)

    def string(self, value, key, allowed=None):
        if not isinstance(value, str):
            self.fail(key, value, "a string")
        if allowed is not None and value not in allowed:
            self.fail(key, value, "one of " + ", ".join(allowed))
        return value

    def boolean(self, value, key):
        if not isinstance(value, bool):
            self.fail(key, value, "true or false")
        return value


def load(path):
    """(the file's name, the document, its checks (None if null), familywise, key prefix)."""
    if os.path.isdir(path):
        path = os.path.join(path, "results.json")
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot be read ({e.__class__.__name__}: {e})")
    try:
        doc = json.loads(text, parse_constant=lambda c: float(c))
    except (json.JSONDecodeError, RecursionError) as e:
        raise InputError(f"{path}: is not JSON ({e})")
    rd = Reader(path)
    if not isinstance(doc, dict):
        rd.fail("the document", doc, "an object")
    if "checks" not in doc:
        raise InputError(f"{path}: checks is missing, but must be present (a results.json or a check JSON)")
    checks = doc["checks"]
    if checks is None or (isinstance(checks, dict) and "checks" not in checks and "skipped" in checks):
        return path, doc, None, None, ""  # certify --no-checks
    if isinstance(checks, dict):  # results.json: {"checks": {"checks": [...], "familywise": ...}}
        familywise = rd.get(checks, "familywise", "checks")
        checks = rd.get(checks, "checks", "checks")
        prefix = "checks."
    else:  # a check JSON: {"checks": [...], "familywise": ...}
        familywise = rd.get(doc, "familywise", "the document")
        prefix = ""
    if not isinstance(checks, list):
        rd.fail(prefix + "checks", checks, "an array")
    if not isinstance(familywise, dict):
        rd.fail(prefix + "familywise", familywise, "an object")
    return path, doc, checks, familywise, prefix


class Claim:
    """One result of the file, read and (if sequential) re-checked."""

    def __init__(self):
        self.disagreements = []
        self.ties = []
        self.notes = []


def read_result(rd, r, key):
    c = Claim()
    c.key = key
    c.claim = rd.string(rd.get(r, "claim", key), key + ".claim")
    c.kind = rd.string(rd.get(r, "kind", key), key + ".kind", KINDS)
    c.verdict = rd.string(rd.get(r, "verdict", key), key + ".verdict", VERDICTS)
    unadjusted = r.get("verdict_unadjusted")
    if unadjusted is not None:
        rd.string(unadjusted, key + ".verdict_unadjusted", VERDICTS)
    c.per_check = unadjusted if unadjusted is not None else c.verdict
    c.applicable = rd.boolean(rd.get(r, "applicable", key), key + ".applicable")
    c.statistical = c.kind in ("probability", "expectation")
    if c.statistical:
        c.p_fail = rd.number(rd.get(r, "p_fail", key), key + ".p_fail", nullable=True)
        c.p_pass = rd.number(rd.get(r, "p_pass", key), key + ".p_pass", nullable=True)
        c.alpha = rd.number(r.get("alpha"), key + ".alpha", nullable=True)
        c.p_fail_holm = rd.number(r.get("p_fail_holm"), key + ".p_fail_holm", nullable=True)
        c.p_pass_holm = rd.number(r.get("p_pass_holm"), key + ".p_pass_holm", nullable=True)
    c.trials = r.get("trials")
    c.violations = r.get("violations")
    c.sequential = r.get("sequential")
    if c.sequential is not None and c.kind != "probability":
        rd.fail(key + ".kind", c.kind, "probability (the result has a sequential record)")
    return c


def read_sequential(rd, s, key):
    """The sequential record, with every type and count checked (InputError otherwise)."""
    get = lambda name: rd.get(s, name, key)
    q = {}
    q["method"] = rd.string(get("method"), key + ".method", (METHOD,))
    q["stopping"] = rd.string(get("stopping"), key + ".stopping", ("anytime", "fixed"))
    q["alpha"] = rd.number(get("alpha"), key + ".alpha", 0.0, 1.0)
    q["family_size"] = rd.integer(get("family_size"), key + ".family_size", 1)
    q["alpha_stop"] = rd.number(get("alpha_stop"), key + ".alpha_stop", 0.0, 1.0)
    q["delta"] = rd.number(get("delta"), key + ".delta", 0.0, None)
    if q["delta"] >= 1.0:
        rd.fail(key + ".delta", q["delta"], "a number < 1")
    q["members"] = G = rd.integer(get("members"), key + ".members", 1)
    q["batch_size"] = rd.integer(get("batch_size"), key + ".batch_size", 1)
    q["budget"] = rd.integer(get("budget"), key + ".budget", 1)
    q["batches"] = rd.integer(get("batches"), key + ".batches", 1)
    q["trials_used"] = rd.integer(get("trials_used"), key + ".trials_used", 0)
    q["reason"] = rd.string(get("reason"), key + ".reason", REASONS)
    tpb = get("trials_per_batch")
    if not isinstance(tpb, list) or not tpb:
        rd.fail(key + ".trials_per_batch", tpb, "a non-empty array of trial counts")
    q["trials_per_batch"] = [rd.integer(t, f"{key}.trials_per_batch[{b}]", 1) for b, t in enumerate(tpb)]
    vpb = get("violations_per_batch")
    if not isinstance(vpb, list):
        rd.fail(key + ".violations_per_batch", vpb, "an array (one per member)")
    if len(vpb) != G:
        rd.fail(key + ".violations_per_batch", f"{len(vpb)} arrays",
                f"one array per member (members = {G})")
    violations = []
    for g, row in enumerate(vpb):
        where = f"{key}.violations_per_batch[{g}]"
        if not isinstance(row, list) or len(row) != len(tpb):
            rd.fail(where, row, f"an array of {len(tpb)} counts (one per entry of trials_per_batch)")
        counts = []
        for b, v in enumerate(row):
            v = rd.integer(v, f"{where}[{b}]", 0)
            if v > tpb[b]:
                rd.fail(f"{where}[{b}]", v, f"at most the batch's trials ({tpb[b]})")
            counts.append(v)
        violations.append(counts)
    q["violations_per_batch"] = violations
    taus = s.get("members_tau", [])
    if not isinstance(taus, list) or not (len(taus) == G or (G == 1 and len(taus) == 0)):
        rd.fail(key + ".members_tau", taus, f"an array of {G} taus (empty allowed for one member)")
    for g, t in enumerate(taus):
        rd.number(t, f"{key}.members_tau[{g}]")
    q["members_tau"] = taus
    for name in ("e_pass", "e_fail"):
        q[name] = rd.number(s.get(name), f"{key}.{name}", nullable=True)
    # log10 of each E (written since e_pass / e_fail overflow to null; absent in older files).
    for name in ("log10_e_pass", "log10_e_fail"):
        q[name] = rd.number(s[name], f"{key}.{name}", nullable=True) if name in s else "absent"
    for name in ("p_pass", "p_fail"):
        q[name] = rd.number(get(name), f"{key}.{name}", nullable=True)
    return q


def recheck_sequential(ar, rd, c, q, n_statistical):
    """Recomputes one sequential record; sets c.p_pass_re / c.p_fail_re and c.options."""
    dis, ties = c.disagreements, c.ties
    alpha, alpha_stop, delta = q["alpha"], q["alpha_stop"], q["delta"]
    B, N, G = q["batch_size"], q["budget"], q["members"]
    tpb, vio = q["trials_per_batch"], q["violations_per_batch"]
    c.budget, c.trials_used = N, sum(tpb)

    # The design: alpha_stop = alpha / m, m the run's statistical claims; the batches.
    if c.alpha is not None and not close(ar.num(alpha), c.alpha):
        dis.append(f"sequential.alpha {alpha:g} is not the result's alpha {c.alpha:g}")
    if q["family_size"] != n_statistical:
        dis.append(f"family_size is {q['family_size']}, but the file has {n_statistical} statistical claims")
    if not close(ar.num(alpha) / q["family_size"], alpha_stop):
        dis.append(f"alpha_stop {alpha_stop:g} is not alpha / family_size = {alpha / q['family_size']:g}")
    for b, t in enumerate(tpb if q["stopping"] == "anytime" else []):
        want = min(B, N - b * B)
        if want <= 0:
            dis.append(f"batch {b} lies beyond the budget {N} (batch size {B})")
            break
        if t != want:
            dis.append(f"batch {b} has {t} trials, but the design (batch size {B}, budget {N}) gives {want}")
    if q["batches"] != len(tpb):
        dis.append(f"batches is {q['batches']}, but trials_per_batch lists {len(tpb)}")
    if q["trials_used"] != c.trials_used:
        dis.append(f"trials_used is {q['trials_used']}, but the batches sum to {c.trials_used}")
    if c.trials is not None and c.trials != c.trials_used:
        dis.append(f"the result's trials is {c.trials!r}, but the batches sum to {c.trials_used}")
    totals = [sum(row) for row in vio]
    if c.violations is not None and c.violations not in totals:
        dis.append(f"the result's violations {c.violations!r} is no member's total {totals}")
    last = len(tpb) - 1
    reason = q["reason"]
    c.stop_text = f"{len(tpb)} of {-(-N // B)} batches, {reason}"

    if q["stopping"] == "fixed":
        if reason != "fixed":
            dis.append(f"stopping is fixed, but reason is {reason}")
        if len(tpb) != 1 or c.trials_used != N:
            dis.append(f"the fixed design looks once at the budget {N}, but the record has "
                       f"{len(tpb)} batches and {c.trials_used} trials")
        if c.trials_used > 10**6:
            rd.fail(c.key + ".sequential.trials_used", c.trials_used,
                    "at most 10^6 under the fixed design (its binomial sums run over every count)")
        tails = [binomial_tails(ar, delta, c.trials_used, k) for k in totals]
        p_pass = max(t[0] for t in tails)
        p_fail = min(ar.num(1), G * min(t[1] for t in tails))
        c.notes.append("fixed design: exact binomial p-values at the budget")
    else:
        if reason == "fixed":
            dis.append("stopping is anytime, but reason is fixed")
        trace = anytime_trace(ar, delta, tpb, vio)
        stop = None  # the first batch the rule must stop at, and why
        for b, t in enumerate(trace):
            # The stop rule is VerdictOf at alpha_stop, INCONCLUSIVE meaning "go on".
            possible = {STOP_OF[v] for v in verdict_options(ar, True, t["p_fail"], t["p_pass"], alpha_stop)}
            if len(possible) > 1:
                ties.append(f"batch {b}: p_pass {fmt(t['p_pass'])}, p_fail {fmt(t['p_fail'])} "
                            f"against alpha_stop {alpha_stop:g}: tie within 1e-9")
            t["possible"] = possible
            if stop is None and "continue" not in possible:
                stop = (b, sorted(possible)[0])
        here = trace[last]["possible"]
        if reason == "not-applicable":
            if last != 0:
                dis.append(f"reason not-applicable stops after batch 0, but {len(tpb)} batches ran")
            if c.applicable:
                dis.append("reason not-applicable, but the result is applicable")
        else:
            for b in range(last):
                if "continue" not in trace[b]["possible"]:
                    t = trace[b]
                    dis.append(f"stopped after batch {last} ({c.trials_used} trials), but batch {b} "
                               f"({t['n']} trials) was already decisive (p_pass {fmt(t['p_pass'])}, "
                               f"p_fail {fmt(t['p_fail'])}, alpha_stop {alpha_stop:g}): stopped too late")
                    break
            if reason in ("pass", "fail") and reason not in here:
                t = trace[last]
                dis.append(f"reason {reason} after batch {last} ({c.trials_used} trials), but p_pass "
                           f"{fmt(t['p_pass'])}, p_fail {fmt(t['p_fail'])} against alpha_stop "
                           f"{alpha_stop:g} do not decide it: stopped too early")
            if reason == "budget":
                if c.trials_used != N:
                    dis.append(f"reason budget, but {c.trials_used} of the budget {N} trials were "
                               f"used: stopped too early")
                if "continue" not in here:
                    dis.append(f"reason budget, but batch {last} decides {sorted(here)[0]}")
        if reason == "not-applicable":
            pass
        elif stop is not None:
            c.stop_text += f" (recomputed: {stop[0] + 1} batches, {stop[1]})"
        elif reason != "not-applicable":
            c.stop_text += " (recomputed: undecided at every batch)"
        t = trace[last]
        p_pass, p_fail = t["p_pass"], t["p_fail"]
        # e_pass: max_s E_pass of the member with the largest p_pass; e_fail: of the member
        # with the smallest p_fail (any member at that p, so ties at p = 1 agree).
        pp = [p_of(ar, m) for m in t["max_pass"]]
        pf = [p_of(ar, m) for m in t["max_fail"]]
        for name, maxima, ps, extreme in (("e_pass", t["max_pass"], pp, max(pp)),
                                          ("e_fail", t["max_fail"], pf, min(pf))):
            candidates = [maxima[g] for g in range(G) if ps[g] == extreme]
            reported = q[name]
            if reported is None:
                if not any(math.isinf(to_float(m)) for m in candidates):
                    dis.append(f"{name} is null, but the recomputed {fmt(candidates[0])} is a finite double")
            elif not any(close(m, reported) for m in candidates):
                dis.append(f"{name} is {reported:.10g}, but the recomputed is {fmt(candidates[0])}")
            reported_log = q["log10_" + name]
            if reported_log == "absent":
                continue
            logs = [log10_of(ar, m) for m in candidates]
            if reported_log is None:
                dis.append(f"log10_{name} is null, but the recomputed {logs[0]:.10g} is finite")
            elif not any(close_log(x, reported_log) for x in logs):
                dis.append(f"log10_{name} is {reported_log:.10g}, but the recomputed is {logs[0]:.10g}")
    if reason == "not-applicable":
        c.notes.append("bound undefined: the p-values are not recomputed (outside the family)")
        c.p_pass_re, c.p_fail_re = None, None
    else:
        c.p_pass_re, c.p_fail_re = p_pass, p_fail
        for name, value in (("p_pass", p_pass), ("p_fail", p_fail)):
            for where, reported in (("sequential." + name, q[name]), (name, getattr(c, name))):
                if not close(value, reported):
                    shown = "null" if reported is None else f"{reported:.10g}"
                    dis.append(f"{where} is {shown}, but the recomputed anytime p-value is {fmt(value)}")
    # The per-check verdict at alpha.
    if c.p_pass_re is None:
        c.options = ["NOT-APPLICABLE"] if not c.applicable else [c.per_check]
    else:
        c.options = verdict_options(ar, c.applicable, c.p_fail_re, c.p_pass_re, alpha)
        if len(c.options) > 1:
            ties.append(f"per-check verdict at alpha {alpha:g}: tie within 1e-9 ({'/'.join(c.options)})")
    if c.per_check not in c.options:
        dis.append(f"the per-check verdict is {c.per_check}, but the recomputed p-values give {c.options[0]}")


def recheck_file(ar, path, out):
    """Prints the file's lines; returns the number of disagreements."""
    name, doc, checks, familywise, prefix = load(path)
    rd = Reader(name)
    out(f"{name}:")
    if checks is None:
        out("  no checks run (checks skipped); no sequential records: nothing to re-check")
        return 0
    claims = [read_result(rd, r, f"{prefix}checks[{i}]") for i, r in enumerate(checks)]
    sequential = [c for c in claims if c.sequential is not None]
    top = doc.get("stopping")
    if not sequential:
        rule = top.get("rule") if isinstance(top, dict) else None
        if rule == "anytime" and any(c.kind == "probability" for c in claims):
            out("  DISAGREE: stopping.rule is anytime, but no probability result has a sequential record")
            return 1
        out(f"  no sequential records ({len(claims)} results; the fixed design): nothing to re-check")
        return 0
    family_alpha = rd.number(rd.get(familywise, "alpha", prefix + "familywise"),
                             prefix + "familywise.alpha", 0.0, 1.0)
    n_statistical = sum(1 for c in claims if c.statistical)
    for c in sequential:
        q = read_sequential(rd, c.sequential, c.key + ".sequential")
        c.design = q
        recheck_sequential(ar, rd, c, q, n_statistical)
        if not close(ar.num(q["alpha"]), family_alpha):
            c.disagreements.append(f"sequential.alpha {q['alpha']:g} is not the family's alpha {family_alpha:g}")
    # Holm over the family: applicable statistical results whose verdict is not NOT-APPLICABLE.
    family = [c for c in claims if c.statistical and c.applicable and c.per_check != "NOT-APPLICABLE"]
    one = ar.num(1)

    def p_or_one(p):
        return one if p is None or math.isnan(p) else min(one, max(ar.num(0), ar.num(p)))

    ps_fail, ps_pass = [], []
    for c in family:
        recomputed = c.sequential is not None and c.p_pass_re is not None
        ps_fail.append(c.p_fail_re if recomputed else p_or_one(c.p_fail))
        ps_pass.append(c.p_pass_re if recomputed else p_or_one(c.p_pass))
        if c.sequential is None:
            c.options = [c.per_check]
    adj_fail, adj_pass = holm_adjusted(ar, ps_fail), holm_adjusted(ar, ps_pass)
    downgraded = {"FAIL": 0, "PASS": 0}
    for c, af, ap in zip(family, adj_fail, adj_pass):
        for name, value, reported in (("p_fail_holm", af, c.p_fail_holm), ("p_pass_holm", ap, c.p_pass_holm)):
            if not close(value, reported):
                shown = "null" if reported is None else f"{reported:.10g}"
                c.disagreements.append(f"{name} is {shown}, but Holm over the family gives {fmt(value)}")
        before = [v for v in c.options if v == c.per_check] or c.options
        finals = set()
        for v in before:
            if v in ("FAIL", "PASS"):
                state = decided(ar, af if v == "FAIL" else ap, family_alpha, strict=(v == "FAIL"))
                if state != "no":
                    finals.add(v)
                if state != "yes":
                    finals.add("INCONCLUSIVE")
                if state == "tie":
                    c.ties.append(f"Holm-adjusted p_{v.lower()} {fmt(af if v == 'FAIL' else ap)} "
                                  f"against alpha {family_alpha:g}: tie within 1e-9")
            else:
                finals.add(v)
        c.finals = finals
        if c.verdict not in finals:
            c.disagreements.append(f"the final verdict is {c.verdict}, but Holm over the {len(family)} "
                                   f"statistical results gives {sorted(finals)[0]}")
        if c.per_check in downgraded and c.verdict == "INCONCLUSIVE":
            downgraded[c.per_check] += 1
    file_problems = []
    fw_size = familywise.get("family_size") if isinstance(familywise, dict) else None
    if fw_size != len(family):
        file_problems.append(f"familywise.family_size is {fw_size!r}, but the family has {len(family)} results")
    for v, key in (("FAIL", "downgraded_fail"), ("PASS", "downgraded_pass")):
        if key in familywise and familywise[key] != downgraded[v]:
            file_problems.append(f"familywise.{key} is {familywise[key]!r}, but {downgraded[v]} "
                                 f"{v} verdicts became INCONCLUSIVE")
    for c in sequential:
        if c not in family:  # outside Holm: the final verdict is the per-check one
            c.finals = set(c.options)
            if c.verdict not in c.finals:
                c.disagreements.append(f"the final verdict is {c.verdict}, but the recomputed is {c.options[0]}")
    for c in claims:
        if c.sequential is None and c not in family:
            continue
        recomputed = c.verdict if c.verdict in c.finals else sorted(c.finals)[0]
        state = "DISAGREE" if c.disagreements else "agree"
        if c.sequential is not None:
            extent = f"{c.trials_used}/{c.budget} trials, {c.stop_text}"
        else:
            extent = f"{c.kind}, reported p-values"
        tie = " (tie within 1e-9)" if c.ties else ""
        holm = f" (per-check {c.per_check}, after Holm {c.verdict})" if c.per_check != c.verdict else ""
        out(f"  {c.claim}: recomputed {recomputed}, file {c.verdict}{holm}, {state}{tie}, {extent}")
        for d in c.disagreements:
            out(f"    DISAGREE: {d}")
        for t in c.ties:
            out(f"    tie within 1e-9: {t}")
        for n in c.notes:
            out(f"    note: {n}")
    for d in file_problems:
        out(f"  DISAGREE: {d}")
    stop = None
    if isinstance(top, dict):
        used = sum(c.trials_used for c in sequential)
        budget = sum(c.budget for c in sequential)
        if top.get("trials_used") != used or top.get("budget") != budget:
            stop = (f"stopping.trials_used / budget are {top.get('trials_used')!r} / {top.get('budget')!r}, "
                    f"but the sequential records sum to {used} / {budget}")
            out(f"  DISAGREE: {stop}")
    n_dis = sum(len(c.disagreements) for c in claims) + len(file_problems) + (stop is not None)
    out(f"  {len(sequential)} sequential records, Holm over {len(family)} statistical results at "
        f"alpha {family_alpha:g}: " + ("all agree" if n_dis == 0 else f"{n_dis} disagreements"))
    return n_dis


def main(argv):
    args = [a for a in argv if a != "--exact"]
    if not args or any(a.startswith("-") for a in args):
        print(__doc__.split("\n\n")[1] if args else "usage: recheck.py results.json [more.json ...] [--exact]",
              file=sys.stderr)
        return 2
    ar = Arithmetic(exact="--exact" in argv)
    unreadable = disagreeing = 0
    with decimal.localcontext(ar.context):
        for path in args:
            try:
                if recheck_file(ar, path, print) > 0:
                    disagreeing += 1
            except InputError as e:
                print(f"recheck.py: {e}", file=sys.stderr)
                unreadable += 1
            except BrokenPipeError:
                raise
            except Exception as e:  # a bug of this script, or an input it did not foresee
                print(f"recheck.py: {path}: cannot be re-checked ({e.__class__.__name__}: {e})",
                      file=sys.stderr)
                unreadable += 1
    total = len(args)
    print(f"recheck.py: {total} files, {total - unreadable - disagreeing} agree, "
          f"{disagreeing} disagree, {unreadable} unreadable")
    return 2 if unreadable else (1 if disagreeing else 0)


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except BrokenPipeError:  # the output was cut (| head): the exit status still tells
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(2)
