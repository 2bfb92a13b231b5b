// lib/linalg.h: each function against hand-derived values and a property.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "lib/linalg.h"

namespace boundcheck {
namespace linalg_test {
namespace {

// Rounding-level agreement for well-conditioned 2x2 and 3x3 products.
constexpr double kRoundingTol = 1e-12;
constexpr double kEps = std::numeric_limits<double>::epsilon();

TEST_CASE("PseudoInverseSatisfiesThePenroseConditions", "[linalg]") {
  Eigen::MatrixXd M(2, 3);
  M << 1.0, 2.0, 0.5, -0.3, 0.7, 1.1;
  const Eigen::MatrixXd P = PseudoInverse(M);
  CHECK((M * P * M - M).norm() < kRoundingTol);
  CHECK((P * M * P - P).norm() < kRoundingTol);
  CHECK(((M * P).transpose() - M * P).norm() < kRoundingTol);
  CHECK(((P * M).transpose() - P * M).norm() < kRoundingTol);
}

TEST_CASE("PseudoInverseOfARankOneMatrixIsItsScaledTranspose", "[linalg]") {
  // M = u v^T with |u| = 5, |v| = 1: M^dagger = v u^T / 25. The zero singular value
  // is dropped by the default tolerance.
  Eigen::MatrixXd M(2, 2);
  M << 3.0, 0.0, 4.0, 0.0;  // u = (3, 4), v = (1, 0)
  Eigen::MatrixXd expected(2, 2);
  expected << 3.0 / 25.0, 4.0 / 25.0, 0.0, 0.0;
  CHECK((PseudoInverse(M) - expected).norm() < kRoundingTol);
  // An explicit tolerance above sigma_max drops everything.
  CHECK(PseudoInverse(M, 10.0).norm() == 0.0);
}

TEST_CASE("DeadbeatGainSatisfiesReachabilityIdentity", "[linalg][eqn:control-strategy]") {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 0.5657, 0.5657, -0.5657, 0.5657;
  B << 0.5, 0.0;
  const Eigen::MatrixXd R = ReachabilityMatrix(A, B, 2);
  const Eigen::MatrixXd g = DeadbeatGain(A, B, 2);
  CHECK((R * g - MatrixPower(A, 2)).norm() < kRoundingTol);
  CHECK(ControllabilityIndex(A, B) == 2);
  CHECK(g.rows() == 2);
  CHECK(g.cols() == 2);
}

TEST_CASE("SatScalesOnlyVectorsOutsideTheBall", "[linalg]") {
  Eigen::VectorXd x(2);
  x << 3.0, 4.0;
  CHECK(Sat(x, 10.0).isApprox(x));
  CHECK(Sat(x, 5.0) == x);  // on the sphere: unchanged
  CHECK(Sat(x, 1.0).norm() == Approx(1.0).epsilon(kRoundingTol));
  CHECK(Sat(x, 1.0)(0) == Approx(0.6).epsilon(kRoundingTol));
  CHECK(Sat(x, 1.0)(1) == Approx(0.8).epsilon(kRoundingTol));
  CHECK(Sat(Eigen::VectorXd::Zero(3), 1.0) == Eigen::VectorXd::Zero(3));
}

TEST_CASE("MatrixPowerMatchesRepeatedProducts", "[linalg]") {
  Eigen::MatrixXd M(2, 2);
  M << 1.0, 1.0, 0.0, 1.0;  // M^i = [[1, i], [0, 1]]
  CHECK(MatrixPower(M, 0) == Eigen::MatrixXd::Identity(2, 2));
  CHECK(MatrixPower(M, 1) == M);
  Eigen::MatrixXd M7(2, 2);
  M7 << 1.0, 7.0, 0.0, 1.0;
  CHECK(MatrixPower(M, 7) == M7);
  Eigen::MatrixXd N(3, 3);
  N << 0.2, -0.1, 0.4, 0.3, 0.5, -0.2, 0.1, 0.0, 0.6;
  CHECK((MatrixPower(N, 5) - N * N * N * N * N).norm() < kRoundingTol);
}

TEST_CASE("ReachabilityMatrixStacksThePowersTimesB", "[linalg][assump:reachable]") {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 0.0, 1.0, 2.0, 3.0;
  B << 1.0, -1.0;
  // [B, AB, A^2 B] = [(1, -1), (-1, -1), (-1, -5)].
  Eigen::MatrixXd expected(2, 3);
  expected << 1.0, -1.0, -1.0, -1.0, -1.0, -5.0;
  CHECK(ReachabilityMatrix(A, B, 3) == expected);
  CHECK(ReachabilityMatrix(A, B, 1) == B);
}

TEST_CASE("SingularValuesOfADiagonalMatrix", "[linalg]") {
  const Eigen::MatrixXd D = Eigen::Vector3d(3.0, -4.0, 0.5).asDiagonal();
  CHECK(SpectralNorm(D) == Approx(4.0).epsilon(kRoundingTol));
  CHECK(SigmaMin(D) == Approx(0.5).epsilon(kRoundingTol));
  // The empty-matrix conventions.
  CHECK(SpectralNorm(Eigen::MatrixXd(0, 0)) == 0.0);
  CHECK(SigmaMin(Eigen::MatrixXd(0, 3)) == 0.0);
  // sigma_min of a wide matrix is sigma_{rows}: [1 0 0; 0 2 0] has 1 and 2.
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(2, 3);
  W(0, 0) = 1.0;
  W(1, 1) = 2.0;
  CHECK(SigmaMin(W) == Approx(1.0).epsilon(kRoundingTol));
  // ||M x|| <= ||M|| |x| for a few x.
  Eigen::MatrixXd M(2, 2);
  M << 1.0, 2.0, 3.0, 4.0;
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(1, 0), Eigen::Vector2d(0.3, -0.7)}) {
    CHECK((M * x).norm() <= SpectralNorm(M) * x.norm() * (1.0 + kRoundingTol));
  }
}

TEST_CASE("RankToleranceAndNumericalRankFollowTheLapackConvention", "[linalg]") {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3, 2);
  M(0, 0) = 2.0;
  M(1, 1) = 1e-20;  // far below 3 * eps * 2
  CHECK(RankTolerance(M) == Approx(3.0 * kEps * 2.0).epsilon(kRoundingTol));
  CHECK(NumericalRank(M) == 1);
  CHECK(NumericalRank(M, 0.0) == 2);  // every positive singular value counts
  CHECK(NumericalRank(M, 5.0) == 0);
  CHECK(NumericalRank(Eigen::MatrixXd::Identity(4, 4)) == 4);
}

TEST_CASE("ControllabilityIndexIsTheFirstKappaOfFullRank", "[linalg][assump:reachable]") {
  // A chain x1 <- x2 <- x3 <- u: full rank only at kappa = 3.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A(0, 1) = 1.0;
  A(1, 2) = 1.0;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3, 1);
  B(2, 0) = 1.0;
  CHECK(ControllabilityIndex(A, B) == 3);
  // Full rank with B = I at once.
  CHECK(ControllabilityIndex(A, Eigen::MatrixXd::Identity(3, 3)) == 1);
  // Not controllable: a state the input never reaches.
  Eigen::MatrixXd Bu = Eigen::MatrixXd::Zero(3, 1);
  Bu(0, 0) = 1.0;
  CHECK(ControllabilityIndex(Eigen::MatrixXd::Identity(3, 3), Bu) == 0);
}

TEST_CASE("SpectralRadiusIsTheLargestEigenvalueModulus", "[linalg]") {
  Eigen::MatrixXd R(2, 2);  // a rotation by 90 degrees scaled by 0.8: eigenvalues +-0.8i
  R << 0.0, -0.8, 0.8, 0.0;
  CHECK(SpectralRadius(R) == Approx(0.8).epsilon(kRoundingTol));
  Eigen::MatrixXd J(2, 2);  // a Jordan block: rho = 0.5 < ||J||
  J << 0.5, 1.0, 0.0, 0.5;
  CHECK(SpectralRadius(J) == Approx(0.5).epsilon(kRoundingTol));
  CHECK(SpectralRadius(J) <= SpectralNorm(J));
}

TEST_CASE("SymmetricEigenvaluesAreAscending", "[linalg]") {
  Eigen::MatrixXd S(2, 2);
  S << 2.0, 1.0, 1.0, 2.0;  // eigenvalues 1 and 3
  const Eigen::VectorXd e = SymmetricEigenvalues(S);
  REQUIRE(e.size() == 2);
  CHECK(e(0) == Approx(1.0).epsilon(kRoundingTol));
  CHECK(e(1) == Approx(3.0).epsilon(kRoundingTol));
  // Their sum is the trace, their product the determinant.
  Eigen::MatrixXd T(3, 3);
  T << 4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 1.0;
  const Eigen::VectorXd t = SymmetricEigenvalues(T);
  CHECK(t(0) <= t(1));
  CHECK(t(1) <= t(2));
  CHECK(t.sum() == Approx(T.trace()).epsilon(kRoundingTol));
  CHECK(t.prod() == Approx(T.determinant()).epsilon(kRoundingTol));
}

}  // namespace
}  // namespace linalg_test
}  // namespace boundcheck
