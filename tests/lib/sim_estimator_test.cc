// The least-squares estimate of eqn:parameter-estimate from streamed sums.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <span>
#include <vector>

#include "lib/linalg.h"
#include "lib/sim/estimator.h"
#include "lib/quantile.h"

namespace boundcheck::sim {
namespace sim_estimator_test {
namespace {

// Normal-equation residuals of well-conditioned 3x3 and 2x3 problems.
constexpr double kResidualRelTol = 1e-12;
// Agreement of two min-norm solutions of a well-conditioned rank-2 system.
constexpr double kMinNormRelTol = 1e-10;

TEST_CASE("EstimateSatisfiesTheNormalEquations", "[sim][eqn:parameter-estimate]") {
  Eigen::MatrixXd Z(3, 6), X(2, 6);
  Z << 1.0, -0.3, 0.7, 2.0, -1.1, 0.4, 0.2, 0.9, -1.5, 0.3, 0.8, -0.6, 0.5, 0.1, 0.3, -0.9, 0.2, 1.3;
  X << 0.3, -0.2, 1.1, 0.7, -0.4, 0.9, -1.0, 0.5, 0.2, 0.1, 0.6, -0.3;
  const Eigen::MatrixXd G = Z * Z.transpose(), S = X * Z.transpose();
  const ThetaEstimate e = EstimateTheta(G, S, 6);
  CHECK(e.rank == 3);
  CHECK(e.certified_fast);
  CHECK((e.theta * G - S).norm() <= kResidualRelTol * e.theta.norm() * G.norm());
  // Same as the eigendecomposition path.
  CHECK((e.theta - MinNormEstimate(G, S, GramRankTolerance(G.trace(), 3, 6))).norm() <=
        kMinNormRelTol * e.theta.norm());
  CHECK(e.lambda_min_lower <= SymmetricEigenvalues(G)(0) * (1 + 1e-12));
  CHECK(e.lambda_min_lower > 0.0);
}

TEST_CASE("AtTimeTwoTheEstimateIsTheMinimumNormSolutionOfTheRankTwoSystem",
          "[sim][eqn:parameter-estimate]") {
  // Two samples Z_1, Z_2 in R^3: G has rank 2, its computed third eigenvalue is
  // rounding noise (~1e-17 lambda_max).
  Eigen::MatrixXd Z(3, 2), X(2, 2);
  Z << 0.0, 0.83, 0.0, -1.27, 0.31, 0.12;
  X << -0.41, 1.9, 0.77, 0.05;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3, 3), S = Eigen::MatrixXd::Zero(2, 3);
  for (int s = 0; s < 2; ++s) {  // streamed, as in the simulator
    G += Z.col(s) * Z.col(s).transpose();
    S += X.col(s) * Z.col(s).transpose();
  }
  const Eigen::MatrixXd min_norm = X * PseudoInverse(Z);  // X Z^+, Z of full column rank
  const ThetaEstimate e = EstimateTheta(G, S, 2);
  CHECK(e.rank == 2);
  CHECK(!e.certified_fast);
  CHECK((e.theta - min_norm).norm() <= kMinNormRelTol * min_norm.norm());
  CHECK((e.theta * G - S).norm() <= kResidualRelTol * e.theta.norm() * G.norm());
  // Negative control: inverting every nonzero eigenvalue (no tolerance) returns
  // a wildly different matrix whenever the noise eigenvalue is positive, and in
  // any case the tolerance exceeds the noise eigenvalue.
  const double noise = SymmetricEigenvalues(G)(0);
  CHECK(std::abs(noise) < GramRankTolerance(G.trace(), 3, 2));
  if (noise > 0.0) {
    const Eigen::MatrixXd naive = MinNormEstimate(G, S, -1.0);
    CHECK((naive - min_norm).norm() > 1e3 * min_norm.norm());
  }
}

TEST_CASE("RankToleranceGrowsWithTheNumberOfSamples", "[sim][eqn:parameter-estimate]") {
  CHECK(GramRankTolerance(1.0, 3, 2) == GramRankTolerance(1.0, 3, 3));
  CHECK(GramRankTolerance(1.0, 3, 300) == Approx(100.0 * GramRankTolerance(1.0, 3, 3)).epsilon(1e-12));
  CHECK(GramRankTolerance(2.0, 3, 10) == Approx(2.0 * GramRankTolerance(1.0, 3, 10)).epsilon(1e-12));
  CHECK(FastGramConditionBound(3, 10) == kFastGramConditionLimit);
  CHECK(FastGramConditionBound(3, 100000000) < kFastGramConditionLimit);
}

TEST_CASE("SingularGramGivesMinimumNormEstimateOfZeroBlock", "[sim][eqn:parameter-estimate]") {
  // Uncontrolled: Z = (X, 0), the B-block of the min-norm estimate is 0.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2, 2), S = Eigen::MatrixXd::Zero(1, 2);
  const double xs[] = {0.3, -1.2, 0.8, 2.0};
  for (int s = 0; s + 1 < 4; ++s) {
    G(0, 0) += xs[s] * xs[s];
    S(0, 0) += xs[s + 1] * xs[s];
  }
  const ThetaEstimate e = EstimateTheta(G, S, 3);
  CHECK(e.rank == 1);
  CHECK(e.theta(0, 1) == 0.0);
  CHECK(e.theta(0, 0) == Approx(S(0, 0) / G(0, 0)).epsilon(1e-12));
}

// Quantiles of x at ps, both definitions, against those of the fully sorted sample
// (NaN ranked above +inf).
void CheckQuantilesAgainstSort(const std::vector<double>& x, std::span<const double> ps) {
  std::vector<double> sorted = x;
  std::sort(sorted.begin(), sorted.end(), [](double a, double b) {
    return !std::isnan(a) && (std::isnan(b) || a < b);
  });
  const std::vector<double> type1 = Quantiles(x, ps, QuantileDefinition::kInverseEcdf);
  const std::vector<double> type7 = Quantiles(x, ps, QuantileDefinition::kLinear);
  const std::size_t n = sorted.size();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    CAPTURE(ps[i]);
    const double k = std::ceil(n * ps[i]);
    const double e1 = sorted[std::min<std::size_t>(n, k < 1.0 ? 1 : static_cast<std::size_t>(k)) - 1];
    CHECK((std::isnan(e1) ? std::isnan(type1[i]) : type1[i] == e1));
    const double h = (n - 1) * ps[i];
    const std::size_t lo = static_cast<std::size_t>(std::floor(h)), hi = std::min(lo + 1, n - 1);
    const double e7 = h == lo ? sorted[lo] : sorted[lo] + (h - lo) * (sorted[hi] - sorted[lo]);
    CHECK((std::isnan(e7) ? std::isnan(type7[i]) : type7[i] == e7));
  }
}

TEST_CASE("QuantilesOfLargeSamplesEqualTheOrderStatisticsOfTheSortedSample", "[sim][quantile]") {
  // Large samples take the bracketing pass (lib/quantile.cc); every case must equal
  // the full sort: smooth data, heavy ties, sorted and reversed input (subsample bias),
  // extreme ranks, and a NaN (the copy-and-select path).
  const std::size_t n = 50001;
  std::vector<std::vector<double>> samples(5);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = std::fmod(0.6180339887498949 * static_cast<double>(i * i % 99991), 1.0);
    samples[0].push_back(-std::log1p(-u));  // exponential-like
    samples[1].push_back(std::floor(4.0 * u));  // four values, many ties
    samples[2].push_back(static_cast<double>(i));
    samples[3].push_back(static_cast<double>(n - i));
    samples[4].push_back(u);
  }
  samples[0][123] = std::numeric_limits<double>::infinity();
  samples[4][40000] = std::numeric_limits<double>::quiet_NaN();
  const double ps[] = {0.0, 1e-5, 0.1, 0.5, 0.9, 0.99999, 1.0};
  for (std::size_t c = 0; c < samples.size(); ++c) {
    CAPTURE(c);
    CheckQuantilesAgainstSort(samples[c], ps);
  }
}

TEST_CASE("QuantilesEqualTheOrderStatisticsOfTheSortedSample", "[sim][quantile]") {
  // Selection places exactly the ranks asked for: compare with a full sort, NaN
  // ranked above +inf, several p at once, both definitions.
  std::vector<double> x;
  for (int i = 0; i < 1001; ++i) x.push_back(std::fmod(37.0 * i * i + 11.0 * i, 101.0) - 50.0);
  x[17] = std::numeric_limits<double>::quiet_NaN();
  x[400] = std::numeric_limits<double>::infinity();
  const double ps[] = {0.9, 0.0, 0.5, 0.123, 1.0, 0.5};
  CheckQuantilesAgainstSort(x, ps);
  CHECK(std::isnan(Quantiles(x, std::vector<double>{1.0}, QuantileDefinition::kInverseEcdf)[0]));
}

TEST_CASE("QuantilesFollowTheirDefinitions", "[sim][quantile]") {
  const std::vector<double> x = {5.0, 1.0, 4.0, 2.0, 3.0, 6.0};
  CHECK(Quantile(x, 0.5) == 3.0);   // x_(3), k = ceil(6 * 0.5) = 3
  CHECK(Quantile(x, 0.9) == 6.0);   // k = ceil(5.4) = 6
  CHECK(Quantile(x, 0.0) == 1.0);   // k = max(1, 0)
  CHECK(Quantile(x, 1.0) == 6.0);
  CHECK(Quantile(x, 0.5, QuantileDefinition::kLinear) == 3.5);
  CHECK(Quantile(x, 0.9, QuantileDefinition::kLinear) == Approx(5.5).epsilon(1e-12));
  const std::vector<double> with_nan = {1.0, NAN, 2.0};
  CHECK(std::isnan(Quantile(with_nan, 1.0)));
  CHECK(Quantile(with_nan, 0.5) == 2.0);
  const double ps[] = {0.5, 0.9};
  CHECK(Quantiles(x, ps) == std::vector<double>{3.0, 6.0});
  CHECK_THROWS_WITH(Quantile(x, 1.5), "Quantile: p is 1.5, but must be in [0, 1]");
  CHECK_THROWS_WITH(Quantile(std::vector<double>{}, 0.5), "Quantile: the sample size is 0, but must be >= 1");
}

}  // namespace
}  // namespace sim_estimator_test
}  // namespace boundcheck::sim
