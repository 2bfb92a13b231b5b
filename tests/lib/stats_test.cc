#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <boost/math/distributions/binomial.hpp>

#include "lib/errors.h"
#include "lib/stats.h"

namespace boundcheck::stats {
namespace stats_test {
namespace {

// Closed forms and Boost's incomplete-beta inversion agree to a few ulps; the
// root finder inside find_*_bound_on_p is accurate to ~1e-15 relative.
constexpr double kRootTol = 1e-12;
// R's GenBinomApps printed its value to 10 decimals.
constexpr double kPrintedTol = 1e-10;

// Portable normal draws (std::normal_distribution is not specified bit-exactly
// across standard libraries; mt19937_64 is): Box-Muller on 53-bit uniforms.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53; }
  double Normal() {
    const double u1 = Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::mt19937_64 engine_;
};

// The largest number of misses of a (1 - alpha)-coverage procedure over
// `replications` that is still consistent with coverage >= 1 - alpha: the
// 0.999-quantile of Bin(replications, alpha) (so a correct procedure fails
// this test with probability <= 0.001, for the fixed seed: never).
std::int64_t AllowedMisses(std::int64_t replications, double alpha) {
  boost::math::binomial_distribution<double> bin(static_cast<double>(replications), alpha);
  return static_cast<std::int64_t>(boost::math::quantile(bin, 0.999));
}

TEST_CASE("ClopperPearsonUpperForNoViolationsIsOneMinusAlphaToTheOneOverN", "[stats]") {
  for (std::int64_t n : {1, 10, 1000, 1000000}) {
    for (double alpha : {0.01, 0.05, 0.2}) {
      // 1 - alpha^{1/N}, written without the cancellation of 1 - pow(...)
      // (which alone loses ~1e-11 relative at N = 1e6).
      const double expected = -std::expm1(std::log(alpha) / static_cast<double>(n));
      const double upper = ClopperPearsonUpper(n, 0, alpha);
      CHECK(upper == Approx(expected).epsilon(kRootTol));
      // The defining equation (1 - p_u)^N = alpha.
      CHECK(static_cast<double>(n) * std::log1p(-upper) == Approx(std::log(alpha)).epsilon(kRootTol));
      CHECK(ClopperPearsonLower(n, 0, alpha) == 0.0);
    }
  }
}

TEST_CASE("ClopperPearsonClosedFormsAgreeWithBoostsGeneralPath", "[stats]") {
  using Binomial = boost::math::binomial_distribution<double>;
  CHECK(ClopperPearsonUpper(200, 0, 0.05) ==
        Approx(Binomial::find_upper_bound_on_p(200, 0, 0.05)).epsilon(kRootTol));
  CHECK(ClopperPearsonLower(200, 200, 0.05) ==
        Approx(Binomial::find_lower_bound_on_p(200, 200, 0.05)).epsilon(kRootTol));
}

TEST_CASE("ClopperPearsonForAllViolationsIsAlphaToTheOneOverN", "[stats]") {
  for (std::int64_t n : {1, 7, 500}) {
    const double alpha = 0.05;
    CHECK(ClopperPearsonUpper(n, n, alpha) == 1.0);
    CHECK(ClopperPearsonLower(n, n, alpha) ==
          Approx(std::pow(alpha, 1.0 / static_cast<double>(n))).epsilon(kRootTol));
  }
}

TEST_CASE("ClopperPearsonUpperMatchesAnIndependentImplementation", "[stats]") {
  // GenBinomApps::clopper.pearson.ci(5, 100000, alpha = 0.05), CI = "upper"
  // (qbeta(0.95, 6, 99995)) prints 0.0001051275.
  CHECK(std::abs(ClopperPearsonUpper(100000, 5, 0.05) - 0.0001051275) < kPrintedTol);
}

TEST_CASE("ClopperPearsonBoundsInvertTheExactBinomialTests", "[stats]") {
  // The defining equations: P(Bin(N, p_u) <= k) = alpha, P(Bin(N, p_l) >= k) = alpha.
  for (std::int64_t n : {5, 40, 3000}) {
    for (std::int64_t k : {std::int64_t{1}, n / 3, n - 1}) {
      const double alpha = 0.05;
      const double up = ClopperPearsonUpper(n, k, alpha);
      const double lo = ClopperPearsonLower(n, k, alpha);
      CHECK(BinomialCdf(n, k, up) == Approx(alpha).epsilon(1e-9));
      CHECK(BinomialSurvivalAtLeast(n, k, lo) == Approx(alpha).epsilon(1e-9));
      CHECK(lo < static_cast<double>(k) / static_cast<double>(n));
      CHECK(up > static_cast<double>(k) / static_cast<double>(n));
    }
  }
}

TEST_CASE("ClopperPearsonRejectsImpossibleCounts", "[stats]") {
  CHECK_THROWS_WITH(ClopperPearsonUpper(5, 7, 0.05),
                    "ClopperPearsonUpper: violations is 7, but must be in [0, 5]");
  CHECK_THROWS_WITH(ClopperPearsonLower(0, 0, 0.05),
                    "ClopperPearsonLower: trials is 0, but must be >= 1");
  CHECK_THROWS_WITH(ClopperPearsonUpper(5, 1, 1.0),
                    "ClopperPearsonUpper: alpha is 1, but must be in (0, 1)");
  CHECK_THROWS_AS(ClopperPearsonUpper(5, -1, 0.05), InputError);
}

TEST_CASE("ProbabilityClaimVerdictsFollowTheConfidenceBounds", "[stats]") {
  const double delta = 0.05, alpha = 0.05;
  SECTION("no violations in many trials passes") {
    const ProbabilityTest t = TestProbabilityClaim(1000, 0, delta, alpha);
    CHECK(t.outcome == TestOutcome::kPass);
    CHECK(t.upper < delta);
    CHECK(t.p_pass == Approx(std::pow(1.0 - delta, 1000.0)).epsilon(1e-12));
  }
  SECTION("a rate far above delta fails") {
    const ProbabilityTest t = TestProbabilityClaim(100, 20, delta, alpha);
    CHECK(t.outcome == TestOutcome::kFail);
    CHECK(t.lower > delta);
  }
  SECTION("a rate at delta is inconclusive") {
    const ProbabilityTest t = TestProbabilityClaim(100, 5, delta, alpha);
    CHECK(t.outcome == TestOutcome::kInconclusive);
    CHECK(t.lower <= delta);
    CHECK(t.upper > delta);
  }
  SECTION("few trials cannot pass even without violations") {
    // 1 - 0.05^{1/50} = 0.058 > delta.
    CHECK(TestProbabilityClaim(50, 0, delta, alpha).outcome == TestOutcome::kInconclusive);
    CHECK(TestProbabilityClaim(59, 0, delta, alpha).outcome == TestOutcome::kPass);
  }
  SECTION("the p-value rules and the bound rules agree for every count") {
    const std::int64_t n = 400;
    for (std::int64_t k = 0; k <= n; ++k) {
      const ProbabilityTest t = TestProbabilityClaim(n, k, delta, alpha);
      CHECK((t.outcome == TestOutcome::kPass) == (t.upper <= delta));
      CHECK((t.outcome == TestOutcome::kFail) == (t.lower > delta));
      // PASS and FAIL exclude each other (p_pass + p_fail = 1 + P(Bin = k) > 1).
      CHECK(!(t.p_pass <= alpha && t.p_fail < alpha));
    }
  }
  CHECK_THROWS_WITH(TestProbabilityClaim(10, 1, 0.0, alpha),
                    "TestProbabilityClaim: delta is 0, but must be in (0, 1)");
  CHECK_THROWS_WITH(TestProbabilityClaim(10, 1, delta, 0.5),
                    "TestProbabilityClaim: alpha is 0.5, but must be in (0, 0.5)");
}

TEST_CASE("SequentialTestStopsEarlyWhenTheEvidenceIsClear", "[stats]") {
  // delta = 0.05, alpha = 0.05, 4 looks at alpha/4 each: with no violations
  // PASS needs N >= ln(0.0125)/ln(0.95) = 85.4 trials.
  SequentialProbabilityTest t(0.05, 0.05, 4);
  CHECK(t.alpha_per_look() == Approx(0.0125).epsilon(1e-12));
  CHECK(t.Look(50, 0) == TestOutcome::kInconclusive);
  CHECK(t.Look(86, 0) == TestOutcome::kPass);
  CHECK(t.decided());
  CHECK(t.looks_made() == 2);
  CHECK(t.p_pass() == Approx(4.0 * std::pow(0.95, 86.0)).epsilon(1e-12));
  CHECK_THROWS_WITH(t.Look(200, 0),
                    "SequentialProbabilityTest::Look: look 3 follows a decisive look, but the test "
                    "has stopped");
  SequentialProbabilityTest u(0.05, 0.05, 2);
  u.Look(100, 5);
  CHECK_THROWS_AS(u.Look(90, 5), InputError);  // not cumulative
  u.Look(200, 9);
  CHECK_THROWS_WITH(u.Look(300, 12),
                    "SequentialProbabilityTest::Look: the number of looks is 3, but must be <= 2");
}

TEST_CASE("SequentialTestKeepsItsErrorRatesAtTheBoundaryOfTheClaim", "[stats]") {
  // True violation rate exactly delta: the least favourable case for both a
  // false FAIL (H0 p <= delta) and a false PASS (H0 p >= delta). Looks after
  // every 100 trials, up to 5.
  const double delta = 0.1, alpha = 0.1;
  const std::int64_t reps = 400;
  Rng rng(31337);
  std::int64_t false_fail = 0, false_pass = 0;
  for (std::int64_t r = 0; r < reps; ++r) {
    SequentialProbabilityTest t(delta, alpha, 5);
    std::int64_t n = 0, k = 0;
    while (!t.decided() && t.looks_made() < t.max_looks()) {
      for (int i = 0; i < 100; ++i, ++n) k += rng.Uniform() < delta ? 1 : 0;
      t.Look(n, k);
    }
    if (t.last().outcome == TestOutcome::kFail) ++false_fail;
    if (t.last().outcome == TestOutcome::kPass) ++false_pass;
  }
  CHECK(false_fail <= AllowedMisses(reps, alpha));
  CHECK(false_pass <= AllowedMisses(reps, alpha));
}

TEST_CASE("HolmMatchesTheTextbookExample", "[stats]") {
  // Four hypotheses at alpha = 0.05: sorted 0.005 <= 0.05/4, 0.01 <= 0.05/3,
  // 0.03 > 0.05/2 stops: H1 and H4 are rejected, H2 and H3 are not.
  const std::vector<double> p = {0.01, 0.04, 0.03, 0.005};
  const std::vector<double> adjusted = HolmAdjustedPValues(p);
  CHECK(adjusted[3] == Approx(0.02).epsilon(1e-12));
  CHECK(adjusted[0] == Approx(0.03).epsilon(1e-12));
  CHECK(adjusted[2] == Approx(0.06).epsilon(1e-12));
  CHECK(adjusted[1] == Approx(0.06).epsilon(1e-12));  // max(0.06, 1 * 0.04): monotone step-down
  const std::vector<bool> reject = HolmReject(p, 0.05);
  CHECK(reject == std::vector<bool>{true, false, false, true});
  // Holm is uniformly more powerful than Bonferroni (0.05/4 = 0.0125).
  CHECK(HolmReject(std::vector<double>{0.012, 0.016}, 0.05) == std::vector<bool>{true, true});
  CHECK(HolmAdjustedPValues(std::vector<double>{0.4, 0.9}) == std::vector<double>{0.8, 0.9});
  CHECK(HolmAdjustedPValues(std::vector<double>{}).empty());
  CHECK_THROWS_WITH(HolmAdjustedPValues(std::vector<double>{0.1, 1.5}),
                    "HolmAdjustedPValues: p-value 1 is 1.5, but must be in [0, 1]");
}

TEST_CASE("HolmControlsTheFamilywiseErrorUnderTheGlobalNull", "[stats]") {
  // m = 5 independent uniform p-values, all nulls true: P(any rejection) <= alpha.
  const double alpha = 0.1;
  const std::int64_t reps = 2000;
  Rng rng(20240601);
  std::int64_t any = 0;
  for (std::int64_t r = 0; r < reps; ++r) {
    std::vector<double> p(5);
    for (double& v : p) v = rng.Uniform();
    const std::vector<bool> rej = HolmReject(p, alpha);
    for (bool b : rej) {
      if (b) {
        ++any;
        break;
      }
    }
  }
  CHECK(any <= AllowedMisses(reps, alpha));
}

TEST_CASE("EmpiricalQuantilesFollowTheirDefinitions", "[stats]") {
  const std::vector<double> x = {7, 3, 9, 1, 5, 2, 10, 4, 6, 8};  // 1..10 shuffled
  CHECK(EmpiricalQuantileLower(x, 0.5) == 5.0);    // x_(ceil 5)
  CHECK(EmpiricalQuantileLower(x, 0.51) == 6.0);   // x_(ceil 5.1)
  CHECK(EmpiricalQuantileLower(x, 0.95) == 10.0);  // x_(ceil 9.5)
  CHECK(EmpiricalQuantileLower(x, 0.0) == 1.0);    // x_(1) by convention
  CHECK(EmpiricalQuantileLower(x, 1.0) == 10.0);
  CHECK(EmpiricalQuantileType7(x, 0.5) == Approx(5.5).epsilon(1e-12));
  CHECK(EmpiricalQuantileType7(x, 0.25) == Approx(3.25).epsilon(1e-12));  // h = 2.25
  CHECK(EmpiricalQuantileType7(x, 1.0) == 10.0);
  std::vector<double> hundred(100);
  for (int i = 0; i < 100; ++i) hundred[static_cast<std::size_t>(i)] = i + 1;
  // 0.07 * 100 is 7.000000000000001 in floating point; it still means x_(7).
  CHECK(EmpiricalQuantileLower(hundred, 0.07) == 7.0);
  CHECK(EmpiricalQuantileLower(hundred, 0.95) == 95.0);
  // One definition (issue 15): the simulator's quantiles (curves, report
  // tables, shards) pick the same order statistic, at every (N, p), including
  // those where N p lands just above an integer in floating point.
  for (std::size_t n : {10u, 100u, 1000u, 10000u, 20000u}) {
    std::vector<double> sample(n);
    for (std::size_t i = 0; i < n; ++i) sample[i] = static_cast<double>((i * 7919) % n);
    for (double p : {0.0, 0.01, 0.05, 0.07, 0.1, 0.29, 0.5, 0.57, 0.9, 0.95, 0.99, 1.0}) {
      INFO("n = " << n << ", p = " << p);
      CHECK(sim::Quantile(sample, p) == EmpiricalQuantileLower(sample, p));
      CHECK(sim::Quantile(sample, p, sim::QuantileDefinition::kLinear) ==
            EmpiricalQuantileType7(sample, p));
      const double ps[1] = {p};
      CHECK(sim::Quantiles(sample, ps)[0] == EmpiricalQuantileLower(sample, p));
    }
  }
  CHECK(sim::InverseEcdfRank(100, 0.07) == 7);
  CHECK(sim::InverseEcdfRank(10000, 0.07) == 700);
  CHECK(sim::InverseEcdfRank(100, 0.071) == 8);
  CHECK_THROWS_WITH(EmpiricalQuantileLower({}, 0.5),
                    "EmpiricalQuantileLower: the sample size is 0, but must be >= 1");
  CHECK_THROWS_WITH(EmpiricalQuantileLower({1.0, NAN}, 0.5),
                    "EmpiricalQuantileLower: sample 1 is NaN, but must be a number");
}

TEST_CASE("QuantileConfidenceBoundsUseTheBinomialOrderStatistics", "[stats]") {
  std::vector<double> x(10);
  for (int i = 0; i < 10; ++i) x[static_cast<std::size_t>(i)] = 10.0 * (i + 1);
  // Bin(10, 1/2): P(<= 7) = 0.9453, P(<= 8) = 0.9893, so the 95% upper bound
  // of the median is x_(9); P(>= 2) = 0.9893, P(>= 3) = 0.9453: lower x_(2).
  const QuantileBound up = QuantileUpperConfidenceBound(x, 0.5, 0.05);
  CHECK(up.order == 9);
  CHECK(up.value == 90.0);
  CHECK(up.coverage == Approx(1013.0 / 1024.0).epsilon(1e-12));
  const QuantileBound lo = QuantileLowerConfidenceBound(x, 0.5, 0.05);
  CHECK(lo.order == 2);
  CHECK(lo.value == 20.0);
  // Too few samples for a 99.9% upper bound on the 0.9-quantile: +inf.
  const QuantileBound none = QuantileUpperConfidenceBound(x, 0.9, 0.001);
  CHECK(none.order == 11);
  CHECK(std::isinf(none.value));
  const QuantileInterval iv = QuantileConfidenceInterval(x, 0.5, 0.1);
  CHECK(iv.lo == 20.0);
  CHECK(iv.hi == 90.0);
  CHECK(iv.coverage == Approx(1.0 - 2.0 * 11.0 / 1024.0).epsilon(1e-12));  // P(2 <= Bin <= 8)
}

TEST_CASE("QuantileIntervalCoversTheTrueQuantileOnSimulatedData", "[stats]") {
  // Exponential(1) data: the 0.9-quantile is ln 10.
  const double q = 0.9, alpha = 0.1, truth = std::log(10.0);
  const std::int64_t reps = 400;
  Rng rng(7);
  std::int64_t misses = 0;
  for (std::int64_t r = 0; r < reps; ++r) {
    std::vector<double> x(60);
    for (double& v : x) v = -std::log(rng.Uniform());
    const QuantileInterval iv = QuantileConfidenceInterval(x, q, alpha);
    CHECK(iv.coverage >= 1.0 - alpha);
    if (!(iv.lo <= truth && truth <= iv.hi)) ++misses;
  }
  CHECK(misses <= AllowedMisses(reps, alpha));
}

TEST_CASE("SampleMeanAndVarianceAreTheUnbiasedEstimates", "[stats]") {
  const std::vector<double> y = {1.0, 2.0, 3.0, 6.0};
  const MeanAndVariance mv = SampleMeanAndVariance(y);
  CHECK(mv.mean == Approx(3.0).epsilon(1e-12));
  CHECK(mv.variance == Approx((4.0 + 1.0 + 0.0 + 9.0) / 3.0).epsilon(1e-12));
  CHECK(mv.count == 4);
}

// Lognormal(0, s^2): E Y = e^{s^2/2}, Var Y = (e^{s^2} - 1) e^{s^2}. With
// s = 1.5 the tail is heavy enough that samples of 300 regularly miss it.
constexpr double kLogSigma = 1.5;
std::vector<double> LognormalSample(Rng& rng, int n) {
  std::vector<double> y(static_cast<std::size_t>(n));
  for (double& v : y) v = std::exp(kLogSigma * rng.Normal());
  return y;
}

TEST_CASE("TruncatedMeanLowerBoundCoversTheMeanOfHeavyTailedData", "[stats]") {
  const double truth = std::exp(kLogSigma * kLogSigma / 2.0);  // 3.08
  const double alpha = 0.1;
  const std::vector<double> levels = {5.0, 20.0, 80.0};  // fixed before any data
  const std::int64_t reps = 200;
  Rng rng(424242);
  std::int64_t misses = 0;
  double sum_bounds = 0.0;
  for (std::int64_t r = 0; r < reps; ++r) {
    const std::vector<double> y = LognormalSample(rng, 300);
    const MeanLowerBound b = TruncatedMeanLowerBound(y, levels, alpha);
    if (!(b.value <= truth)) ++misses;
    sum_bounds += b.value;
    CHECK(b.alpha_per_level == Approx(alpha / 3.0).epsilon(1e-12));
  }
  CHECK(misses <= AllowedMisses(reps, alpha));
  // Informative, not just valid: the average bound is a sizeable part of the mean.
  CHECK(sum_bounds / static_cast<double>(reps) > 1.0);
}

TEST_CASE("CantelliUpperBoundCoversTheMeanGivenAVarianceBound", "[stats]") {
  const double s2 = kLogSigma * kLogSigma;
  const double truth = std::exp(s2 / 2.0);
  const double variance = (std::exp(s2) - 1.0) * std::exp(s2);  // 80.5
  const double alpha = 0.1;
  const std::int64_t reps = 200;
  Rng rng(99);
  std::int64_t misses = 0;
  for (std::int64_t r = 0; r < reps; ++r) {
    const std::vector<double> y = LognormalSample(rng, 300);
    if (!(CantelliMeanUpperBound(y, variance, alpha) >= truth)) ++misses;
  }
  CHECK(misses <= AllowedMisses(reps, alpha));
}

TEST_CASE("ExpectationPValuesAreTheLevelsWhereTheBoundsCrossTheClaim", "[stats]") {
  Rng rng(5);
  const std::vector<double> y = LognormalSample(rng, 2000);
  const std::vector<double> levels = {8.0, 32.0};
  // A claim well below the mean is refuted; the p-value is the crossing level.
  const double claim = 1.5;
  const double p = MeanExceedsBoundPValue(y, levels, claim);
  REQUIRE(p > 0.0);
  REQUIRE(p < 0.01);
  constexpr double kCrossing = 1e-6;  // relative step around the crossing level
  CHECK(TruncatedMeanLowerBound(y, levels, p * (1.0 + kCrossing)).value > claim);
  CHECK(TruncatedMeanLowerBound(y, levels, p * (1.0 - kCrossing)).value < claim);
  // A claim above the truncated means cannot be refuted at any level.
  CHECK(MeanExceedsBoundPValue(y, levels, 100.0) == 1.0);

  const double variance = 81.0;
  const double high_claim = 6.0;
  const double pp = MeanBelowBoundPValue(y, variance, high_claim);
  REQUIRE(pp > 0.0);
  REQUIRE(pp < 0.5);
  CHECK(CantelliMeanUpperBound(y, variance, pp * (1.0 + kCrossing)) < high_claim);
  CHECK(CantelliMeanUpperBound(y, variance, pp * (1.0 - kCrossing)) > high_claim);
  CHECK(MeanBelowBoundPValue(y, variance, 0.5) == 1.0);
}

TEST_CASE("TruncationLevelsForABoundLieAboveIt", "[stats]") {
  CHECK(TruncationLevelsForBound(2.0) == std::vector<double>{8.0, 32.0, 128.0, 512.0});
  CHECK(TruncationLevelsForBound(1.0, 1) == std::vector<double>{4.0});
  CHECK_THROWS_WITH(TruncationLevelsForBound(0.0),
                    "TruncationLevelsForBound: bound is 0, but must be finite and > 0");
}

TEST_CASE("ExpectationBoundsRejectNegativeSamples", "[stats]") {
  const std::vector<double> y = {1.0, -2.0, 3.0};
  CHECK_THROWS_WITH(TruncatedMeanLowerBound(y, 10.0, 0.05),
                    "TruncatedMeanLowerBound: sample 1 is -2, but must be >= 0");
  CHECK_THROWS_WITH(CantelliMeanUpperBound(y, 1.0, 0.05),
                    "CantelliMeanUpperBound: sample 1 is -2, but must be finite and >= 0");
  // +inf (an overflowed e^{|Z|}) is fine for the lower bound: it truncates.
  const std::vector<double> with_inf = {1.0, INFINITY, 3.0, 2.0};
  CHECK(std::isfinite(TruncatedMeanLowerBound(with_inf, 10.0, 0.05).value));
}

}  // namespace
}  // namespace stats_test
}  // namespace boundcheck::stats
