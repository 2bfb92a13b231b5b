#pragma once
// Statistics of the empirical checker (namespace boundcheck::stats): exact
// binomial tests and Clopper-Pearson bounds for probability claims, Holm's
// step-down procedure for a family of claims, empirical quantiles with
// distribution-free confidence bounds, and confidence bounds for the mean of a
// nonnegative, possibly heavy-tailed variable (expectation claims such as
// E[e^{|X_tau|}] <= bound of prop:stability-random-varying-param).
//
// Nothing here knows the paper's claims: checks/ maps claims onto these tools.
// docs/checker.md explains the choices (what is controlled, and why the
// expectation bounds are one-sided the way they are).
//
// Conventions. alpha is always an error probability in (0, 1): a one-sided
// bound "at level alpha" holds with probability >= 1 - alpha. Every function
// assumes i.i.d. samples (Monte Carlo trials with independent random streams).
// Bad arguments throw boundcheck::InputError with the message shape
//   "ClopperPearsonUpper: violations is 7, but must be in [0, 5]".

#include <cstdint>
#include <span>
#include <vector>

#include "lib/quantile.h"

namespace boundcheck::stats {

// ---------------------------------------------------------------------------
// Binomial tails and Clopper-Pearson bounds
// ---------------------------------------------------------------------------

// P(Bin(trials, p) <= k). trials >= 0, k any integer (k < 0 gives 0, k >= trials
// gives 1), p in [0, 1].
double BinomialCdf(std::int64_t trials, std::int64_t k, double p);

// P(Bin(trials, p) >= k) (k <= 0 gives 1, k > trials gives 0), p in [0, 1].
// Computed as a complement inside Boost (no cancellation for tiny tails).
double BinomialSurvivalAtLeast(std::int64_t trials, std::int64_t k, double p);

// One-sided exact (Clopper-Pearson) upper confidence bound on the violation
// probability p after `violations` = k of `trials` = N: the p_u with
// P(Bin(N, p_u) <= k) = alpha, so P(p <= p_u) >= 1 - alpha for every p.
// k = N gives 1; k = 0 gives 1 - alpha^{1/N}. Requires N >= 1, 0 <= k <= N,
// alpha in (0, 1). (Boost.Math binomial_distribution::find_upper_bound_on_p,
// clopper_pearson_exact_interval.)
double ClopperPearsonUpper(std::int64_t trials, std::int64_t violations, double alpha);

// One-sided exact lower bound p_l with P(Bin(N, p_l) >= k) = alpha, so
// P(p >= p_l) >= 1 - alpha. k = 0 gives 0; k = N gives alpha^{1/N}.
double ClopperPearsonLower(std::int64_t trials, std::int64_t violations, double alpha);

// Outcome of a one-sided test (checks:: maps it onto its Verdict).
enum class TestOutcome {
  kPass,          // the claim is supported at level alpha
  kFail,          // the claim is refuted at level alpha
  kInconclusive,  // neither
};
const char* ToString(TestOutcome outcome);

// A probability claim "P(violation) <= delta", tested from k violations in N
// i.i.d. trials at level alpha.
//   PASS          iff upper <= delta  iff p_pass <= alpha, where
//                 p_pass = P(Bin(N, delta) <= k): the exact one-sided p-value of
//                 H0 "p >= delta" (the claim is false or at its edge);
//   FAIL          iff lower >  delta  iff p_fail <  alpha, where
//                 p_fail = P(Bin(N, delta) >= k): the exact p-value of
//                 H0 "p <= delta" (the claim holds);
//   INCONCLUSIVE  otherwise.
// upper/lower are the one-sided Clopper-Pearson bounds at level alpha each
// (so [lower, upper] is a two-sided interval of level 1 - 2 alpha). The two
// forms of each rule are the same event (the Clopper-Pearson bounds invert
// exactly these tests); the implementation decides by the p-values and the
// tests check the bounds agree. PASS and FAIL exclude each other for
// alpha < 1/2 because p_pass + p_fail = 1 + P(Bin(N, delta) = k) > 1.
// Requires N >= 1, 0 <= k <= N, delta in (0, 1), alpha in (0, 1/2).
struct ProbabilityTest {
  std::int64_t trials = 0;
  std::int64_t violations = 0;
  double delta = 0.0;
  double alpha = 0.0;
  double rate = 0.0;   // k / N
  double lower = 0.0;  // ClopperPearsonLower(N, k, alpha)
  double upper = 1.0;  // ClopperPearsonUpper(N, k, alpha)
  double p_pass = 1.0;
  double p_fail = 1.0;
  TestOutcome outcome = TestOutcome::kInconclusive;
};
ProbabilityTest TestProbabilityClaim(std::int64_t trials, std::int64_t violations, double delta,
                                     double alpha);

// Group-sequential version for stopping a Monte Carlo run early: at most
// max_looks interim analyses of the cumulative counts, each the test above at
// level alpha / max_looks (Bonferroni over the looks). The look times (the trial
// counts n_1 < ... < n_K) must be fixed before any data is seen: then stopping at the
// first decisive look keeps P(false FAIL) <= alpha and P(false PASS) <= alpha, because
// the error event at the stopping look is contained in "an error at one of the K
// planned looks". Choosing when to look from the data does not keep alpha (looking
// whenever a PASS would be reached gives P(false PASS) ~ 0.1-0.3 at alpha = 0.05).
// No check uses it: every check runs a fixed, pre-planned number of trials. Counts must be cumulative and nondecreasing; a look after a decisive
// one, or beyond max_looks, throws InputError. The p-values reported for the
// family-wise control are the current look's, times max_looks (capped at 1).
class SequentialProbabilityTest {
 public:
  // delta in (0, 1), alpha in (0, 1/2), max_looks >= 1.
  SequentialProbabilityTest(double delta, double alpha, int max_looks);

  // Tests the cumulative counts; returns the outcome at this look.
  TestOutcome Look(std::int64_t trials, std::int64_t violations);

  bool decided() const { return last_.outcome != TestOutcome::kInconclusive; }
  int looks_made() const { return looks_made_; }
  int max_looks() const { return max_looks_; }
  double alpha_per_look() const { return alpha_ / max_looks_; }
  // The last look's test (at alpha / max_looks), and its p-values x max_looks.
  const ProbabilityTest& last() const { return last_; }
  double p_pass() const;
  double p_fail() const;

 private:
  double delta_, alpha_;
  int max_looks_;
  int looks_made_ = 0;
  std::int64_t last_trials_ = 0, last_violations_ = 0;
  ProbabilityTest last_;
};

// ---------------------------------------------------------------------------
// Holm-Bonferroni step-down procedure
// ---------------------------------------------------------------------------

// Holm-adjusted p-values: with p_(1) <= ... <= p_(m) the sorted p-values,
//   adj_(i) = min(1, max_{j <= i} (m - j + 1) p_(j)),
// returned in the input order (ties keep input order, which does not change
// any value). Rejecting every hypothesis with adj <= alpha is Holm's
// procedure: it controls the family-wise error rate (the probability of
// rejecting at least one true null) at alpha under ANY dependence between the
// tests. Requires every p in [0, 1]. An empty input gives an empty output.
std::vector<double> HolmAdjustedPValues(std::span<const double> p_values);

// Holm's decisions at family-wise level alpha in (0, 1): reject[i] iff
// HolmAdjustedPValues(p)[i] <= alpha, i.e. the step-down rule "reject p_(j)
// while p_(j) <= alpha / (m - j + 1)".
std::vector<bool> HolmReject(std::span<const double> p_values, double alpha);

// ---------------------------------------------------------------------------
// Empirical quantiles and distribution-free confidence bounds
// ---------------------------------------------------------------------------
// x_(1) <= ... <= x_(N) are the order statistics of the sample. Every function
// copies its input; NaN samples throw InputError. For q given as a decimal
// (0.95), q N is rounded to an integer when it is within kQuantileIndexSlack
// of one, so that 0.07 * 100 counts as 7, not 7.000000001. The two empirical
// quantiles are lib/quantile.h's, the project's one definition of each.
using sim::kQuantileIndexSlack;

// Lower empirical quantile (the inverse of the empirical CDF, Hyndman-Fan
// type 1): x_(max(1, ceil(q N))), q in [0, 1], N >= 1. It is the smallest
// sample value v with (#{x_i <= v}) / N >= q. This is the quantile used for
// slack (the claim's bound against the empirical (1 - delta)-quantile).
double EmpiricalQuantileLower(std::vector<double> x, double q);

// Linearly interpolated quantile (Hyndman-Fan type 7, the default of R and
// NumPy): with h = (N - 1) q (0-based), x_[floor h] + (h - floor h)
// (x_[floor h + 1] - x_[floor h]). q in [0, 1], N >= 1. For plots only: it has
// no exact coverage statement.
double EmpiricalQuantileType7(std::vector<double> x, double q);

// A one-sided distribution-free confidence bound for the q-quantile
// xi_q = inf{v : F(v) >= q}, valid for every distribution F (continuous or
// not) by the binomial coverage of order statistics:
//   P(x_(l) <= xi_q) >= P(Bin(N, q) >= l),   P(x_(u) >= xi_q) >= P(Bin(N, q) <= u - 1).
// `order` is the order statistic used (1-based); order 0 means no order
// statistic has enough coverage and value is -inf (lower bound), order N + 1
// means value is +inf (upper bound). coverage is the guaranteed coverage
// (>= 1 - alpha).
struct QuantileBound {
  double value = 0.0;
  std::int64_t order = 0;
  double coverage = 0.0;
};

// Largest l in 1..N with P(Bin(N, q) >= l) >= 1 - alpha. q in (0, 1), alpha in (0, 1).
QuantileBound QuantileLowerConfidenceBound(std::vector<double> x, double q, double alpha);
// Smallest u in 1..N with P(Bin(N, q) <= u - 1) >= 1 - alpha.
QuantileBound QuantileUpperConfidenceBound(std::vector<double> x, double q, double alpha);

// Two-sided interval [x_(l), x_(u)] from the two one-sided bounds at alpha/2
// each; coverage = P(l <= Bin(N, q) <= u - 1) >= 1 - alpha for every F.
struct QuantileInterval {
  double lo = 0.0, hi = 0.0;
  std::int64_t lo_order = 0, hi_order = 0;
  double coverage = 0.0;
};
QuantileInterval QuantileConfidenceInterval(std::vector<double> x, double q, double alpha);

// ---------------------------------------------------------------------------
// The mean of a nonnegative, possibly heavy-tailed variable Y (e.g. e^{|Z|})
// ---------------------------------------------------------------------------

// Sample mean and unbiased sample variance (1/(N-1)); variance 0 for N = 1.
struct MeanAndVariance {
  double mean = 0.0;
  double variance = 0.0;
  std::int64_t count = 0;
};
MeanAndVariance SampleMeanAndVariance(std::span<const double> y);

// LOWER confidence bound for E[Y], Y >= 0, valid with no assumption on the
// tail of Y. For a truncation level c > 0 fixed before the data are seen,
// E[Y] >= E[min(Y, c)] and min(Y, c) lies in [0, c], so the empirical-Bernstein
// bound of Maurer & Pontil (2009, Thm 4), applied to 1 - min(Y, c)/c, gives
// with probability >= 1 - alpha
//   E[Y] >= mean_c - sqrt(2 V_c L / N) - 7 c L / (3 (N - 1)),  L = ln(2/alpha),
// where mean_c, V_c are the sample mean and unbiased sample variance of
// min(Y_i, c). The bound is clipped at 0 (E[Y] >= 0 anyway).
// Requires N >= 2, every y_i >= 0 and not NaN (+inf is allowed: it truncates to c),
// c > 0 finite, alpha in (0, 1).
struct MeanLowerBound {
  double value = 0.0;       // the lower bound on E[Y]
  double truncation = 0.0;  // the level c that attains it
  double truncated_mean = 0.0;
  double truncated_variance = 0.0;
  double alpha_per_level = 0.0;  // alpha / (number of levels)
};
MeanLowerBound TruncatedMeanLowerBound(std::span<const double> y, double truncation, double alpha);

// The same over a small set of levels c_1..c_L fixed before the data are
// seen: each at alpha / L (Bonferroni), the largest of the L bounds is
// returned; it holds with probability >= 1 - alpha. Requires L >= 1.
MeanLowerBound TruncatedMeanLowerBound(std::span<const double> y, std::span<const double> levels,
                                       double alpha);

// A data-independent set of levels for testing a claim E[Y] <= bound: the
// claim can only be refuted through a level above the bound, so
// c_j = bound * 4^j, j = 1..count (default 4: 4b, 16b, 64b, 256b). bound > 0.
std::vector<double> TruncationLevelsForBound(double bound, int count = 4);

// p-value of H0 "E[Y] <= bound" from the truncated-mean lower bounds:
// the smallest alpha at which TruncatedMeanLowerBound(y, levels, alpha) > bound,
// i.e. min_j L * alpha_j with alpha_j the single-level value; 1 when no level's
// truncated mean exceeds the bound. (Closed form: the bound is a quadratic in
// sqrt(ln(2/alpha)).)
double MeanExceedsBoundPValue(std::span<const double> y, std::span<const double> levels,
                              double bound);

// UPPER confidence bound for E[Y] given an analytic bound on its variance
// (any bound v >= Var(Y) works, e.g. v = an upper bound on E[Y^2]): by
// Cantelli's one-sided inequality applied to the sample mean (variance <= v/N),
//   E[Y] <= mean + sqrt((v / N) (1 - alpha) / alpha)   with probability >= 1 - alpha.
// Without such an assumption no finite upper bound is valid: a tail mass
// epsilon at height 1/epsilon^2 is unseen by N samples with probability
// (1 - epsilon)^N yet moves the mean by 1/epsilon.
// Requires N >= 1, finite nonnegative samples, v >= 0 finite, alpha in (0, 1).
double CantelliMeanUpperBound(std::span<const double> y, double variance_bound, double alpha);

// p-value of H0 "E[Y] >= bound" (the claim E[Y] <= bound false or at its edge)
// from the Cantelli bound: the smallest alpha with CantelliMeanUpperBound <= bound,
//   1 / (1 + N (bound - mean)^2 / v)  if mean < bound, else 1
// (v = 0 and mean < bound give 0).
double MeanBelowBoundPValue(std::span<const double> y, double variance_bound, double bound);

}  // namespace boundcheck::stats
