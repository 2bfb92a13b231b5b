#include "lib/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include <boost/math/distributions/binomial.hpp>
#include <fmt/format.h>

#include "lib/constants.h"
#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/require.h"
#include "lib/quantile.h"

namespace boundcheck::stats {
namespace {

using Binomial = boost::math::binomial_distribution<double>;

// Error messages: RejectArgument's one shape (lib/require.h).

void RequireAlpha(const char* function, double alpha, double upper = 1.0) {
  RequireInInterval(function, "alpha", alpha, {0.0, upper, true, true});
}

void RequireCounts(const char* function, std::int64_t trials, std::int64_t violations) {
  RequireAtLeast(function, "trials", trials, 1);
  if (violations < 0 || violations > trials) {
    RejectArgument(function, "violations", std::to_string(violations),
                   fmt::format("in [0, {}]", trials).c_str());
  }
}

void RequireProbability(const char* function, const char* name, double p) {
  RequireInInterval(function, name, p, {0.0, 1.0});
}

void RequireNoNaN(const char* function, std::span<const double> x) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i]))
      RejectArgument(function, fmt::format("sample {}", i).c_str(), "NaN", "a number");
  }
}

// A sample the quantile functions accept: nonempty, no NaN.
void RequireSample(const char* function, std::span<const double> x) {
  if (x.empty()) RejectArgument(function, "the sample size", "0", ">= 1");
  RequireNoNaN(function, x);
}

std::vector<double> SortedSample(const char* function, std::vector<double> x) {
  RequireSample(function, x);
  std::sort(x.begin(), x.end());
  return x;
}

}  // namespace

double BinomialCdf(std::int64_t trials, std::int64_t k, double p) {
  RequireAtLeast("BinomialCdf", "trials", trials, 0);
  RequireProbability("BinomialCdf", "p", p);
  if (k < 0) return 0.0;
  if (k >= trials) return 1.0;
  return boost::math::cdf(Binomial(static_cast<double>(trials), p), static_cast<double>(k));
}

double BinomialSurvivalAtLeast(std::int64_t trials, std::int64_t k, double p) {
  RequireAtLeast("BinomialSurvivalAtLeast", "trials", trials, 0);
  RequireProbability("BinomialSurvivalAtLeast", "p", p);
  if (k <= 0) return 1.0;
  if (k > trials) return 0.0;
  // P(X >= k) = P(X > k - 1), the complement form keeps tiny tails accurate.
  return boost::math::cdf(
      boost::math::complement(Binomial(static_cast<double>(trials), p), static_cast<double>(k - 1)));
}

double ClopperPearsonUpper(std::int64_t trials, std::int64_t violations, double alpha) {
  RequireCounts("ClopperPearsonUpper", trials, violations);
  RequireAlpha("ClopperPearsonUpper", alpha);
  if (violations == trials) return 1.0;
  if (violations == 0) {
    // P(Bin(N, p) <= 0) = (1 - p)^N = alpha; expm1/log1p keep it accurate for large N.
    return -std::expm1(std::log(alpha) / static_cast<double>(trials));
  }
  return Binomial::find_upper_bound_on_p(static_cast<double>(trials),
                                         static_cast<double>(violations), alpha,
                                         Binomial::clopper_pearson_exact_interval);
}

double ClopperPearsonLower(std::int64_t trials, std::int64_t violations, double alpha) {
  RequireCounts("ClopperPearsonLower", trials, violations);
  RequireAlpha("ClopperPearsonLower", alpha);
  if (violations == 0) return 0.0;
  if (violations == trials) {
    // P(Bin(N, p) >= N) = p^N = alpha.
    return std::exp(std::log(alpha) / static_cast<double>(trials));
  }
  return Binomial::find_lower_bound_on_p(static_cast<double>(trials),
                                         static_cast<double>(violations), alpha,
                                         Binomial::clopper_pearson_exact_interval);
}

constexpr auto kOutcomeNames = MakeEnumNames<TestOutcome>({{TestOutcome::kPass, "PASS"},
                                                           {TestOutcome::kFail, "FAIL"},
                                                           {TestOutcome::kInconclusive, "INCONCLUSIVE"}});

const char* ToString(TestOutcome outcome) { return kOutcomeNames.Name(outcome); }

ProbabilityTest TestProbabilityClaim(std::int64_t trials, std::int64_t violations, double delta,
                                     double alpha) {
  RequireCounts("TestProbabilityClaim", trials, violations);
  RequireInInterval("TestProbabilityClaim", "delta", delta, {0.0, 1.0, true, true});
  RequireAlpha("TestProbabilityClaim", alpha, 0.5);
  ProbabilityTest t;
  t.trials = trials;
  t.violations = violations;
  t.delta = delta;
  t.alpha = alpha;
  t.rate = static_cast<double>(violations) / static_cast<double>(trials);
  t.lower = ClopperPearsonLower(trials, violations, alpha);
  t.upper = ClopperPearsonUpper(trials, violations, alpha);
  t.p_pass = BinomialCdf(trials, violations, delta);
  t.p_fail = BinomialSurvivalAtLeast(trials, violations, delta);
  if (t.p_pass <= alpha) {
    t.outcome = TestOutcome::kPass;
  } else if (t.p_fail < alpha) {
    t.outcome = TestOutcome::kFail;
  } else {
    t.outcome = TestOutcome::kInconclusive;
  }
  return t;
}

SequentialProbabilityTest::SequentialProbabilityTest(double delta, double alpha, int max_looks)
    : delta_(delta), alpha_(alpha), max_looks_(max_looks) {
  constexpr const char* kFn = "SequentialProbabilityTest";
  RequireInInterval(kFn, "delta", delta, {0.0, 1.0, true, true});
  RequireAlpha(kFn, alpha, 0.5);
  RequireAtLeast(kFn, "max_looks", max_looks, 1);
  last_.delta = delta;
  last_.alpha = alpha / max_looks;
}

TestOutcome SequentialProbabilityTest::Look(std::int64_t trials, std::int64_t violations) {
  constexpr const char* kFn = "SequentialProbabilityTest::Look";
  if (decided()) {
    RejectArguments(
        kFn, fmt::format("look {} follows a decisive look, but the test has stopped",
                         looks_made_ + 1));
  }
  if (looks_made_ >= max_looks_) {
    RejectArgument(kFn, "the number of looks", std::to_string(looks_made_ + 1),
                   fmt::format("<= {}", max_looks_).c_str());
  }
  if (trials < last_trials_ || violations < last_violations_ ||
      trials - violations < last_trials_ - last_violations_) {
    RejectArguments(kFn, fmt::format("counts ({} trials, {} violations) are below the previous "
                                     "look's ({}, {}), but must be cumulative",
                                     trials, violations, last_trials_, last_violations_));
  }
  last_ = TestProbabilityClaim(trials, violations, delta_, alpha_ / max_looks_);
  ++looks_made_;
  last_trials_ = trials;
  last_violations_ = violations;
  return last_.outcome;
}

double SequentialProbabilityTest::p_pass() const {
  return looks_made_ == 0 ? 1.0 : std::min(1.0, max_looks_ * last_.p_pass);
}

double SequentialProbabilityTest::p_fail() const {
  return looks_made_ == 0 ? 1.0 : std::min(1.0, max_looks_ * last_.p_fail);
}

std::vector<double> HolmAdjustedPValues(std::span<const double> p_values) {
  for (std::size_t i = 0; i < p_values.size(); ++i) {
    RequireProbability("HolmAdjustedPValues", fmt::format("p-value {}", i).c_str(), p_values[i]);
  }
  const std::size_t m = p_values.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return p_values[a] < p_values[b]; });
  std::vector<double> adjusted(m);
  double running_max = 0.0;
  for (std::size_t j = 0; j < m; ++j) {  // j is 0-based: multiplier m - j
    const double scaled = std::min(1.0, static_cast<double>(m - j) * p_values[order[j]]);
    running_max = std::max(running_max, scaled);
    adjusted[order[j]] = running_max;
  }
  return adjusted;
}

std::vector<bool> HolmReject(std::span<const double> p_values, double alpha) {
  RequireAlpha("HolmReject", alpha);
  const std::vector<double> adjusted = HolmAdjustedPValues(p_values);
  std::vector<bool> reject(adjusted.size());
  for (std::size_t i = 0; i < adjusted.size(); ++i) reject[i] = adjusted[i] <= alpha;
  return reject;
}

double EmpiricalQuantileLower(std::vector<double> x, double q) {
  RequireInInterval("EmpiricalQuantileLower", "q", q, {0.0, 1.0});
  RequireSample("EmpiricalQuantileLower", x);
  return sim::Quantile(x, q, sim::QuantileDefinition::kInverseEcdf);
}

double EmpiricalQuantileType7(std::vector<double> x, double q) {
  RequireInInterval("EmpiricalQuantileType7", "q", q, {0.0, 1.0});
  RequireSample("EmpiricalQuantileType7", x);
  return sim::Quantile(x, q, sim::QuantileDefinition::kLinear);
}

namespace {

void RequireQuantileArgs(const char* function, double q, double alpha) {
  RequireInInterval(function, "q", q, {0.0, 1.0, true, true});
  RequireAlpha(function, alpha);
}

// Largest l in 1..n with P(Bin(n, q) >= l) >= 1 - alpha (0 if none).
// P(Bin >= l) decreases in l, so bisect.
std::int64_t LowerOrder(std::int64_t n, double q, double alpha) {
  std::int64_t lo = 0, hi = n;  // invariant: lo satisfies (0 trivially), answer <= hi
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo + 1) / 2;
    if (BinomialSurvivalAtLeast(n, mid, q) >= 1.0 - alpha) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

// Smallest u in 1..n with P(Bin(n, q) <= u - 1) >= 1 - alpha (n + 1 if none).
std::int64_t UpperOrder(std::int64_t n, double q, double alpha) {
  std::int64_t lo = 1, hi = n + 1;  // answer in [lo, hi]; hi = n + 1 means none
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo) / 2;
    if (BinomialCdf(n, mid - 1, q) >= 1.0 - alpha) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  return lo;
}

}  // namespace

namespace {

// The order statistics x_(l) and x_(u) of a sorted sample (-inf for l = 0, +inf for
// u = n + 1).
double LowerOrderValue(const std::vector<double>& sorted, std::int64_t order) {
  return order == 0 ? -kInf : sorted[static_cast<std::size_t>(order - 1)];
}
double UpperOrderValue(const std::vector<double>& sorted, std::int64_t order) {
  return order == static_cast<std::int64_t>(sorted.size()) + 1
             ? kInf
             : sorted[static_cast<std::size_t>(order - 1)];
}

}  // namespace

QuantileBound QuantileLowerConfidenceBound(std::vector<double> x, double q, double alpha) {
  RequireQuantileArgs("QuantileLowerConfidenceBound", q, alpha);
  x = SortedSample("QuantileLowerConfidenceBound", std::move(x));
  const auto n = static_cast<std::int64_t>(x.size());
  const std::int64_t order = LowerOrder(n, q, alpha);
  return {LowerOrderValue(x, order), order, BinomialSurvivalAtLeast(n, order, q)};
}

QuantileBound QuantileUpperConfidenceBound(std::vector<double> x, double q, double alpha) {
  RequireQuantileArgs("QuantileUpperConfidenceBound", q, alpha);
  x = SortedSample("QuantileUpperConfidenceBound", std::move(x));
  const auto n = static_cast<std::int64_t>(x.size());
  const std::int64_t order = UpperOrder(n, q, alpha);
  return {UpperOrderValue(x, order), order, BinomialCdf(n, order - 1, q)};
}

QuantileInterval QuantileConfidenceInterval(std::vector<double> x, double q, double alpha) {
  RequireQuantileArgs("QuantileConfidenceInterval", q, alpha);
  x = SortedSample("QuantileConfidenceInterval", std::move(x));
  const auto n = static_cast<std::int64_t>(x.size());
  QuantileInterval iv;
  iv.lo_order = LowerOrder(n, q, alpha / 2.0);
  iv.hi_order = UpperOrder(n, q, alpha / 2.0);
  iv.lo = LowerOrderValue(x, iv.lo_order);
  iv.hi = UpperOrderValue(x, iv.hi_order);
  // P(l <= Bin <= u - 1) = P(Bin <= u - 1) - P(Bin <= l - 1).
  iv.coverage =
      std::max(0.0, BinomialCdf(n, iv.hi_order - 1, q) - BinomialCdf(n, iv.lo_order - 1, q));
  return iv;
}

MeanAndVariance SampleMeanAndVariance(std::span<const double> y) {
  MeanAndVariance mv;
  mv.count = static_cast<std::int64_t>(y.size());
  if (y.empty()) RejectArgument("SampleMeanAndVariance", "the sample size", "0", ">= 1");
  // Welford's update: stable for large N and widely spread values.
  double mean = 0.0, m2 = 0.0;
  std::int64_t k = 0;
  for (double v : y) {
    ++k;
    const double d = v - mean;
    mean += d / static_cast<double>(k);
    m2 += d * (v - mean);
  }
  mv.mean = mean;
  mv.variance = k > 1 ? std::max(0.0, m2 / static_cast<double>(k - 1)) : 0.0;
  return mv;
}

namespace {

void RequireNonnegativeSample(const char* function, std::span<const double> y, bool allow_inf) {
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double v = y[i];
    if (std::isnan(v) || v < 0.0 || (!allow_inf && std::isinf(v))) {
      RejectArgument(function, fmt::format("sample {}", i).c_str(), fmt::format("{}", v),
                     allow_inf ? ">= 0" : "finite and >= 0");
    }
  }
}

MeanAndVariance TruncatedMoments(std::span<const double> y, double c) {
  std::vector<double> t(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) t[i] = std::min(y[i], c);
  return SampleMeanAndVariance(t);
}

// Maurer-Pontil terms for data in [0, c]: a sqrt(L) + b L with L = ln(2/alpha).
struct BernsteinTerms {
  double a, b;
};
BernsteinTerms Terms(const MeanAndVariance& mv, double c) {
  const auto n = static_cast<double>(mv.count);
  return {std::sqrt(2.0 * mv.variance / n), 7.0 * c / (3.0 * (n - 1.0))};
}

void RequireLevel(const char* function, double c) {
  RequireFinitePositive(function, "truncation level", c);
}

}  // namespace

MeanLowerBound TruncatedMeanLowerBound(std::span<const double> y, double truncation, double alpha) {
  const double levels[] = {truncation};
  return TruncatedMeanLowerBound(y, std::span<const double>(levels), alpha);
}

MeanLowerBound TruncatedMeanLowerBound(std::span<const double> y, std::span<const double> levels,
                                       double alpha) {
  constexpr const char* kFn = "TruncatedMeanLowerBound";
  if (y.size() < 2) RejectArgument(kFn, "the sample size", std::to_string(y.size()), ">= 2");
  if (levels.empty()) RejectArgument(kFn, "the number of truncation levels", "0", ">= 1");
  RequireAlpha(kFn, alpha);
  RequireNonnegativeSample(kFn, y, /*allow_inf=*/true);
  for (double c : levels) RequireLevel(kFn, c);
  const double alpha_j = alpha / static_cast<double>(levels.size());
  const double L = std::log(2.0 / alpha_j);
  MeanLowerBound best;
  best.value = -kInf;
  for (double c : levels) {
    const MeanAndVariance mv = TruncatedMoments(y, c);
    const BernsteinTerms t = Terms(mv, c);
    const double value = std::max(0.0, mv.mean - t.a * std::sqrt(L) - t.b * L);
    if (value > best.value) {
      best.value = value;
      best.truncation = c;
      best.truncated_mean = mv.mean;
      best.truncated_variance = mv.variance;
    }
  }
  best.alpha_per_level = alpha_j;
  return best;
}

std::vector<double> TruncationLevelsForBound(double bound, int count) {
  RequireFinitePositive("TruncationLevelsForBound", "bound", bound);
  RequireAtLeast("TruncationLevelsForBound", "count", count, 1);
  std::vector<double> levels;
  double c = bound;
  for (int j = 1; j <= count; ++j) {
    c *= 4.0;
    levels.push_back(c);
  }
  return levels;
}

double MeanExceedsBoundPValue(std::span<const double> y, std::span<const double> levels,
                              double bound) {
  constexpr const char* kFn = "MeanExceedsBoundPValue";
  if (y.size() < 2) RejectArgument(kFn, "the sample size", std::to_string(y.size()), ">= 2");
  if (levels.empty()) RejectArgument(kFn, "the number of truncation levels", "0", ">= 1");
  if (std::isnan(bound)) RejectArgument(kFn, "bound", "NaN", "a number");
  RequireNonnegativeSample(kFn, y, /*allow_inf=*/true);
  for (double c : levels) RequireLevel(kFn, c);
  if (bound < 0.0) return 0.0;  // E[Y] >= 0 > bound: refuted with certainty
  double best = 1.0;            // min over levels of the single-level p-value
  for (double c : levels) {
    const MeanAndVariance mv = TruncatedMoments(y, c);
    const double gap = mv.mean - bound;
    if (!(gap > 0.0)) continue;
    const BernsteinTerms t = Terms(mv, c);
    // Largest s = sqrt(L) with a s + b s^2 < gap; the bound exceeds `bound`
    // for every alpha_j > 2 exp(-s^2).
    const double s = (-t.a + std::sqrt(t.a * t.a + 4.0 * t.b * gap)) / (2.0 * t.b);
    best = std::min(best, 2.0 * std::exp(-s * s));
  }
  return std::min(1.0, static_cast<double>(levels.size()) * best);
}

double CantelliMeanUpperBound(std::span<const double> y, double variance_bound, double alpha) {
  constexpr const char* kFn = "CantelliMeanUpperBound";
  if (y.empty()) RejectArgument(kFn, "the sample size", "0", ">= 1");
  RequireFiniteNonnegative(kFn, "variance_bound", variance_bound);
  RequireAlpha(kFn, alpha);
  RequireNonnegativeSample(kFn, y, /*allow_inf=*/false);
  const MeanAndVariance mv = SampleMeanAndVariance(y);
  const auto n = static_cast<double>(mv.count);
  return mv.mean + std::sqrt(variance_bound / n * (1.0 - alpha) / alpha);
}

double MeanBelowBoundPValue(std::span<const double> y, double variance_bound, double bound) {
  constexpr const char* kFn = "MeanBelowBoundPValue";
  if (y.empty()) RejectArgument(kFn, "the sample size", "0", ">= 1");
  RequireFiniteNonnegative(kFn, "variance_bound", variance_bound);
  if (std::isnan(bound)) RejectArgument(kFn, "bound", "NaN", "a number");
  RequireNonnegativeSample(kFn, y, /*allow_inf=*/false);
  const MeanAndVariance mv = SampleMeanAndVariance(y);
  if (!(mv.mean < bound)) return 1.0;
  if (variance_bound == 0.0) return 0.0;
  const double gap = bound - mv.mean;
  const double ratio = static_cast<double>(mv.count) * gap * gap / variance_bound;
  return 1.0 / (1.0 + ratio);
}

}  // namespace boundcheck::stats
