#pragma once
// One claim of the paper = one check. A check sets the claim's bound against
// what simulation or adversarial search observed, and reports a verdict, how
// loose the bound was (slack), and enough detail to replay a violation.
// docs/checker.md is the user's account of verdicts, slack and family-wise
// control; this header is the contract for whoever writes a check (with
// checks/registry.h: what the framework does around every check).
//
// Kinds of claim and how each is decided (per check, at level ctx.alpha; the one rule
// from the p-values, ties included, is checks/verdict.h):
//   kDeterministic  an inequality for all admissible points (the matrix
//                   lemmas, lemma:control-error, ...): adversarial search.
//                   FAIL iff a violating point was found (a certificate, up
//                   to the stated floating-point tolerance); PASS means none
//                   was found, which is evidence, not proof. No p-values:
//                   these checks are outside the family-wise control.
//   kProbability    "P(violation) <= delta": exact binomial test
//                   (stats::TestProbabilityClaim), PASS iff the one-sided
//                   Clopper-Pearson upper bound <= delta, FAIL iff the lower
//                   bound > delta.
//   kExpectation    "E[Y] <= bound" with Y >= 0: FAIL iff the truncated-mean
//                   lower confidence bound > bound (valid for any tail); PASS
//                   iff the Cantelli upper bound <= bound, which needs an
//                   analytic variance bound (without one a check cannot PASS).
//
// Slack (how loose the bound is; >= 1 means the bound held where observed):
//   kDeterministic  slack = bound / worst LHS found (for checks over several
//                   instances: the instance with the largest LHS/RHS).
//   kProbability    slack = bound / empirical (1 - delta)-quantile of the
//                   statistic (stats::EmpiricalQuantileLower), i.e. how far
//                   the threshold could shrink before the observed violation
//                   rate reached delta. For a claim about an event without a
//                   threshold statistic: slack = delta / (k/N).
//   kExpectation    slack = bound / sample mean.
// A non-positive observed value gives slack +inf (bound > 0) or NaN.
//
// The BMSB checks (assump:bmsb, assump:bmsb/certificate; checks/bmsb_checks.h) test a
// LOWER bound, "P(|zeta^T Z_{j+I}| >= sqrt(zeta^T Gamma_sb zeta)) >= p" for every
// history j and direction zeta, over H histories, and fill the fields so:
//   trials      H x the stage-2 continuations per history (Bernoulli draws in all);
//   violations  the HISTORIES whose Clopper-Pearson upper bound (at alpha/H) is < p
//               (violation_trials: their history indices);
//   observed    the worst history's stage-2 frequency; bound = p (x factor);
//   interval    [lower at alpha, upper at alpha/H] of that history (the two one-sided
//               bounds the verdict uses: PASS needs every lower > p, FAIL one upper < p);
//   slack       observed / bound (>= 1: the lower bound held where observed), the
//               inverse of the upper-bound claims' convention.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "checks/sequential.h"
#include "checks/verdict.h"
#include "lib/problem.h"

namespace boundcheck::bounds {
struct Quantities;
}  // namespace boundcheck::bounds

namespace boundcheck::checks {

// The quantities of one run, computed on first use (CheckContext::quantities_once).
struct QuantitiesOnce;
std::shared_ptr<QuantitiesOnce> MakeQuantitiesOnce();

enum class ClaimKind { kDeterministic, kProbability, kExpectation };
// enum class Verdict and the one verdict rule: checks/verdict.h.

// "deterministic" | "probability" | "expectation".
const char* ToString(ClaimKind kind);
// "PASS" | "FAIL" | "INCONCLUSIVE" | "NOT-APPLICABLE".
const char* ToString(Verdict verdict);
// Inverses of ToString; throw InputError on an unknown string.
ClaimKind ClaimKindFromString(std::string_view text);
Verdict VerdictFromString(std::string_view text);

// At most this many violating trial indices are kept in violation_trials
// (violations always counts all of them), to keep reports small.
inline constexpr std::size_t kMaxRecordedViolations = 100;

struct CheckResult {
  std::string claim;  // the paper's LaTeX label, e.g. "lemma:perturb-bound-matrix-inverse"
  std::string title;
  ClaimKind kind = ClaimKind::kDeterministic;
  Verdict verdict = Verdict::kInconclusive;

  double bound = std::numeric_limits<double>::quiet_NaN();     // the claim's bound (x perturb_factor)
  double observed = std::numeric_limits<double>::quiet_NaN();  // see "Slack" above
  std::int64_t trials = 0;      // simulated trials, or evaluated points (deterministic)
  std::int64_t violations = 0;  // trials / points violating the (perturbed) bound
  // kProbability: [Clopper-Pearson lower, upper] on the violation probability,
  //   each one-sided at alpha. kExpectation: [lower, upper] confidence bounds
  //   on E[Y] (upper +inf without a variance bound). kDeterministic:
  //   [observed, observed] (an exact evaluation has no sampling error).
  double interval_lo = std::numeric_limits<double>::quiet_NaN();
  double interval_hi = std::numeric_limits<double>::quiet_NaN();
  double slack = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::int64_t> violation_trials;  // first kMaxRecordedViolations indices
  std::optional<Eigen::VectorXd> violating_point;  // deterministic: a counterexample
  std::string violating_point_note;  // how to read violating_point
  bool applicable = true;            // false: an assumption fails (NOT-APPLICABLE)
  // Why the claim does not apply to this plant beyond the assumptions its spec needs
  // (e.g. "no admissible epsilon"): set by a check, read by RunCheck (checks/registry.h),
  // which makes the result NOT-APPLICABLE and writes them into the one note line
  // "NOT-APPLICABLE: ..." after the failing required assumptions. Not in the JSON.
  std::vector<std::string> not_applicable_because;
  std::string notes;
  double perturb_factor = 1.0;  // the factor the bound was multiplied by (--perturb)
  // A check of a form as printed in the paper (CheckSpec::printed_form, filled by
  // RunChecks): its verdict is a finding about the paper, never the plant's verdict.
  bool finding = false;
  // A NumericalError ended the check (set by RunChecks, which keeps the message and the
  // best value in notes): its verdict is INCONCLUSIVE because nothing was decided, and
  // the run is never CERTIFIED and exits 3 (ExitCodeOf below).
  bool numerical_failure = false;

  // Statistical claims (kProbability, kExpectation). p_fail is the p-value of
  // "the claim holds" (small: evidence of a violation), p_pass that of "the
  // claim fails" (small: evidence it holds). ApplyFamilywiseControl needs both.
  double alpha = std::numeric_limits<double>::quiet_NaN();  // per-check level used
  double delta = std::numeric_limits<double>::quiet_NaN();  // kProbability: claimed delta
  double p_fail = std::numeric_limits<double>::quiet_NaN();
  double p_pass = std::numeric_limits<double>::quiet_NaN();
  // Filled by ApplyFamilywiseControl.
  double p_fail_holm = std::numeric_limits<double>::quiet_NaN();
  double p_pass_holm = std::numeric_limits<double>::quiet_NaN();
  std::optional<Verdict> verdict_unadjusted;  // the per-check verdict, when Holm changed it
  std::string familywise;                     // what family-wise control did, in words
  // A probability claim run under the anytime design (checks/sequential.h): its design,
  // the trials it used, why it stopped and its per-batch counts, the JSON object
  // "sequential" of docs/checker.md (scripts/recheck.py recomputes the verdict from it).
  // Null under `--stopping fixed` and for every other claim (then absent from the JSON).
  nlohmann::json sequential;
};

// A NOT-APPLICABLE result in which nothing was evaluated (applicable = false):
// claim, title, kind and notes as given (claim and title may be empty inside a
// registered check: RunCheck fills them), every number at its default.
CheckResult NotApplicableResult(std::string claim, std::string title, ClaimKind kind,
                                std::string notes);

class TrialSplit;  // checks/trial_split.h

// Everything a check may use. ctx.problem may be null for checks that need no
// plant (the matrix lemmas then use seeded random instances only).
struct CheckContext {
  const Problem* problem = nullptr;
  double alpha = 0.05;     // per-check and family-wise error level, in (0, 0.5)
  std::uint64_t seed = 1;  // every random choice of every check derives from it
  int threads = 1;
  double size_scale = 1.0;  // multiplies trial counts / search budgets (> 0)
  // --perturb LABEL=FACTOR: that claim's bound is multiplied by FACTOR (> 0),
  // the negative control: a check must FAIL once its bound is scaled below
  // what is observed.
  std::map<std::string, double> perturb;
  // Optional: a long-running check may report the fraction of it done (called
  // on the calling thread; may be empty). Never changes a result.
  std::function<void(double)> progress;
  // The plant's quantities (bounds::ComputeQuantities with the certified alternative),
  // when the caller already has them (certify does): never recomputed by a check.
  const bounds::Quantities* quantities = nullptr;
  // Set by RunChecks when `quantities` is null: computes them on the first use and keeps
  // them (or the exception they threw) for the rest of the run.
  std::shared_ptr<QuantitiesOnce> quantities_once;
  // Optional: splits the Monte Carlo ranges over shards or MPI ranks
  // (checks/trial_split.h); null runs everything here. Never changes a result.
  TrialSplit* split = nullptr;
  // How the probability claims stop (checks/sequential.h): anytime-valid, at the first
  // batch of batch_size trials where the verdict is decided at alpha / family_size, or
  // at their budget; kFixed: one look at the budget (the design before issue 28).
  Stopping stopping = Stopping::kAnytime;
  std::int64_t batch_size = kDefaultBatchSize;
  // m, the statistical claims of the run (their stopping level is alpha / m); 0: RunChecks
  // counts them among the claims it runs (StatisticalFamilySize, checks/registry.h), and a
  // check called on its own takes 1.
  int family_size = 0;

  // The factor for `label` (1 when absent).
  double PerturbFactor(const std::string& label) const;
  // The plant's quantities: `quantities`, else the run's (quantities_once), else
  // computed now (a check called on its own, e.g. by a test). Requires problem.
  // Throws what bounds::ComputeQuantities throws.
  std::shared_ptr<const bounds::Quantities> PlantQuantities() const;
};

// A result about to be filled by a check that reports directly (not only through
// RunCheck, which sets the same fields): claim = label, title, kind and
// perturb_factor = ctx.PerturbFactor(label); every other field at its default.
CheckResult ResultFor(const CheckContext& ctx, const std::string& label, const std::string& title,
                      ClaimKind kind);

// The eps a claim is evaluated at: one rule, and each check declares how far it may fall
// back (the notes then say which source was used):
//   kTheorem            the theorem's eps of the plant, bounds::Quantities::epsilon (the
//                       plant's bound.epsilon, else epsilon_max/2; defined only when
//                       assump:large-sat-level holds); else none (the theorems);
//   kTheoremElseHalfMq  that, else m_q/2 (claims for every eps in [0, m_q]:
//                       prop:stability-random-varying-param, the drift claims);
//   kAnyPositive        that, else the plant's bound.epsilon, else m_q/2, else 1e-3
//                       (lemma:bound-time-stable holds for every eps > 0).
enum class EpsilonRule { kTheorem, kTheoremElseHalfMq, kAnyPositive };
struct ClaimEpsilon {
  enum class Source { kTheorem, kPlantFile, kHalfMq, kDefault };
  double value = 0.0;
  Source source = Source::kTheorem;
};
inline constexpr double kDefaultClaimEpsilon = 1e-3;  // kAnyPositive without m_q
std::optional<ClaimEpsilon> EpsilonOf(EpsilonRule rule, const bounds::Quantities& q,
                                      const Problem& problem);

// Parses "LABEL=FACTOR" (one --perturb argument). Throws InputError, e.g.
//   "--perturb: 'lemma:x=abc' must be LABEL=FACTOR with FACTOR a number > 0".
std::pair<std::string, double> ParsePerturbation(std::string_view text);

// The largest --scale (CheckContext::size_scale): every check's budget is
// max(floor, round(base x scale)), and at this scale the largest base (the drift
// checks' 10^5 samples) becomes 10^8 points while every budget still fits an int;
// beyond it the products overflowed (--scale 1e20 ran the SMALLEST search while the
// output said 1e20). Memory is checked apart, before a Monte Carlo allocates
// (Simulate refuses statistics over half of the machine's memory, lib/sim/simulator.cc).
inline constexpr double kMaxSizeScale = 1000.0;

// The one budget rule of the checks: a count that is `base` at size_scale 1 is
// max(floor, round(base x factor)), where factor is ctx.size_scale, or min(1, size_scale)
// for a count that must not grow (local-search starts), or sqrt(size_scale) (the BMSB
// histories). Each check names its base and floor beside its search or sample.
std::int64_t ScaledCount(double base, double factor, std::int64_t floor);

// Throws InputError "<option> is <scale>, but must be finite and > 0", or "..., but must
// be <= 1000 (the documented limit ...)", unless 0 < scale <= kMaxSizeScale.
void RequireSizeScale(const std::string& option, double scale);

// Throws InputError "<option> is <alpha>, but must be in (0, 0.5)" unless 0 < alpha < 0.5:
// the one alpha rule of check, certify, sweep and the Python module.
void RequireAlpha(const std::string& option, double alpha);

// Throws InputError when alpha is outside (0, 0.5), size_scale is not in
// (0, kMaxSizeScale], threads is not in [1, MaxThreads()] (lib/parallel.h), or a
// perturbation factor is not finite and > 0.
void ValidateContext(const CheckContext& ctx);

// ---------------------------------------------------------------------------
// Helpers that fill a CheckResult for the statistical kinds
// ---------------------------------------------------------------------------

// Whether statistic == bound counts as a violation.
enum class ViolationRule {
  kAtOrAbove,  // claim "S < bound" (strict): violation iff S >= bound
  kAbove,      // claim "S <= bound": violation iff S > bound
};

// Whether one value of the statistic violates the bound under `rule` (false for a NaN
// bound): the one rule of EvaluateProbabilityClaim, EvaluateTauFamily and the anytime
// design's per-batch counts.
bool Violates(double statistic, double bound, ViolationRule rule);

// A probability claim "P(S violates bound) <= delta" from per-trial values of
// the statistic S (trial index = position). Fills kind, bound, delta, alpha,
// trials, violations, violation_trials, interval (Clopper-Pearson), observed
// (the empirical (1 - delta)-quantile of S), slack, p_pass, p_fail and the
// verdict (stats::TestProbabilityClaim). Leaves claim, title, notes,
// perturb_factor and applicable alone; when !applicable the verdict is
// NOT-APPLICABLE whatever was observed. NaN statistics throw InputError.
void EvaluateProbabilityClaim(CheckResult& result, std::span<const double> statistic,
                              double bound, double delta, double alpha,
                              ViolationRule rule = ViolationRule::kAtOrAbove);

// An expectation claim "E[Y] <= bound" from samples of Y >= 0.
// truncation_levels: fixed before the data were seen (empty:
// stats::TruncationLevelsForBound(bound)). variance_bound: an analytic bound
// on Var(Y) (e.g. on E[Y^2]); without it the check cannot PASS. Fills kind,
// bound, alpha, trials, observed (sample mean), interval [lower, upper],
// slack, p_fail, p_pass and the verdict. Requires bound > 0.
struct ExpectationOptions {
  std::vector<double> truncation_levels;
  std::optional<double> variance_bound;
};
void EvaluateExpectationClaim(CheckResult& result, std::span<const double> y, double bound,
                              double alpha, const ExpectationOptions& options = {});

// Slack = bound / observed with the conventions above.
double Slack(double bound, double observed);

// result.verdict = VerdictOf(result.applicable, p_fail, p_pass, alpha) (checks/verdict.h),
// for a statistical result whose p-values are filled.
void SetStatisticalVerdict(CheckResult& result, double alpha);

// ---------------------------------------------------------------------------
// A family of per-tau probability claims in one result
// ---------------------------------------------------------------------------
// The theorems hold for each fixed tau (ERRATA F14); a check of one is G claims
// "P(S_tau violates bound_tau) <= delta" on a grid of block times tau >= 1, in ONE
// result: per tau an exact binomial test at level alpha/G (Bonferroni) for the FAIL
// direction, so p_fail = min(1, G min_tau p_fail(tau)); PASS needs every tau to pass (an
// intersection-union test, valid without correction): p_pass = max_tau p_pass(tau).
struct TauClaim {
  std::int64_t tau = 0;
  std::vector<double> statistic;  // one value per trial (trial index = position)
  double bound = 0.0;             // already perturbed
};
// Fills `result` (kind, bound, observed, trials, violations, violation_trials, interval,
// slack, delta, alpha, p_fail, p_pass, verdict) from the family: the numbers are those
// of the tau with the smallest slack, and one notes line per tau is appended. Honours
// result.applicable. Throws InputError for an empty family.
void EvaluateTauFamily(CheckResult& result, const std::vector<TauClaim>& family, double delta,
                       double alpha, ViolationRule rule);

// ---------------------------------------------------------------------------
// Family-wise control across one run
// ---------------------------------------------------------------------------
// The family is every applicable statistical result (kind kProbability or
// kExpectation, applicable, verdict not NOT-APPLICABLE). Holm's procedure is
// applied twice, at alpha each:
//   FAIL family: on the p_fail; a FAIL stays FAIL iff Holm rejects it, and
//     otherwise becomes INCONCLUSIVE. Controls P(any false FAIL) <= alpha,
//     a false FAIL being one whose claim holds.
//   PASS family: on the p_pass; a PASS stays PASS iff Holm rejects it, and
//     otherwise becomes INCONCLUSIVE. Controls P(any false PASS) <= alpha.
// "Holm rejects" is the per-check rule of checks/verdict.h on the adjusted p-value
// (PassDecided / FailDecided), so a tie is judged the same way in both places.
// Holm is valid under any dependence between checks, and its adjusted
// p-values are >= the raw ones, so it only ever downgrades a verdict to
// INCONCLUSIVE. A missing (NaN) p-value counts as 1. Deterministic and
// NOT-APPLICABLE results are untouched (their p_*_holm stay NaN). Each changed
// result keeps its per-check verdict in verdict_unadjusted, and every family
// member says in `familywise` what was done. Idempotent: a result that has a
// verdict_unadjusted is judged from that per-check verdict again, so the
// control can be re-applied to a merged list of results. RunChecks applies it.
struct FamilywiseSummary {
  std::string method = "holm";
  double alpha = 0.0;
  int family_size = 0;     // statistical results in the family
  int downgraded_fail = 0;  // FAIL -> INCONCLUSIVE
  int downgraded_pass = 0;  // PASS -> INCONCLUSIVE
};
FamilywiseSummary ApplyFamilywiseControl(std::vector<CheckResult>& results, double alpha);

// ---------------------------------------------------------------------------
// The exit code (lib/errors.h): one rule for check, certify, merge, boundcheck-mpi
// ---------------------------------------------------------------------------
// In this order:
//   1 (kExitCheckFailed)   a check of a corrected claim FAILed (paper findings,
//                          CheckSpec::printed_form, never decide it);
//   3 (kExitNumerical)     a check ended in a numerical failure (any check, findings
//                          included: that run is incomplete and never CERTIFIED);
//   4 (kExitNotApplicable) the theorem does not apply (`theorem_applies` false;
//                          `boundcheck check` does not evaluate it and passes true);
//   0 (kExitOk)            otherwise.
// A refuted claim outranks a numerical failure (it is a finding whatever else failed),
// and an incomplete run outranks an inapplicable theorem (it was not fully examined).
// Exceptions that reach the command boundary map by type (InputError 2,
// NumericalError and every other exception 3; cli::ExitCodeOfException, app/cli/options.h).
int ExitCodeOf(std::span<const CheckResult> results, bool theorem_applies = true);
// The claims among `results` whose checks ended in a numerical failure.
std::vector<std::string> NumericalFailures(std::span<const CheckResult> results);

// ---------------------------------------------------------------------------
// JSON
// ---------------------------------------------------------------------------
// Keys of one check (pinned by a test): claim, verdict, bound, observed,
// trials, violations, interval ([lo, hi]), slack, violation_trials; extras:
// title, kind, applicable, notes, perturb_factor, alpha, delta, p_fail,
// p_pass, p_fail_holm, p_pass_holm, verdict_unadjusted (string or null),
// familywise, violating_point (array or null), violating_point_note, and
// numerical_failure (true; the key is present only when it is set).
// Non-finite numbers are null (JSON has no such numbers), and the key
// non_finite ({"bound": "+inf", "interval[1]": "+inf", ...}) names what each was;
// CheckResultFromJson reads them back (and the strings "inf", "-inf", "nan" of
// earlier versions).
nlohmann::json ToJson(const CheckResult& result);
CheckResult CheckResultFromJson(const nlohmann::json& json);

// {"familywise": {method, alpha, family_size, downgraded_fail,
//  downgraded_pass}, "checks": [ToJson(result)...], "notes": [...]} in the
// given order; notes: one line per null number, "checks[3] (lemma:x): bound is
// +inf (not a JSON number): null".
nlohmann::json ReportToJson(const std::vector<CheckResult>& results,
                            const FamilywiseSummary& familywise);
// A JSON number as a double; null is NaN; "inf", "+inf", "-inf", "nan" are read too.
double NumberFromJson(const nlohmann::json& value);

}  // namespace boundcheck::checks
