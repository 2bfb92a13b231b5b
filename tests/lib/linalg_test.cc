#include <catch2/catch.hpp>

#include "lib/linalg.h"

namespace boundcheck {
namespace {

// Rounding-level agreement for well-conditioned 2x2 and 3x3 products.
constexpr double kRoundingTol = 1e-12;

TEST_CASE("PseudoInverseSatisfiesThePenroseConditions", "[linalg]") {
  Eigen::MatrixXd M(2, 3);
  M << 1.0, 2.0, 0.5, -0.3, 0.7, 1.1;
  const Eigen::MatrixXd P = PseudoInverse(M);
  CHECK((M * P * M - M).norm() < kRoundingTol);
  CHECK((P * M * P - P).norm() < kRoundingTol);
  CHECK(((M * P).transpose() - M * P).norm() < kRoundingTol);
  CHECK(((P * M).transpose() - P * M).norm() < kRoundingTol);
}

TEST_CASE("DeadbeatGainSatisfiesReachabilityIdentity", "[linalg][eqn:control-strategy]") {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 0.5657, 0.5657, -0.5657, 0.5657;
  B << 0.5, 0.0;
  const Eigen::MatrixXd R = ReachabilityMatrix(A, B, 2);
  const Eigen::MatrixXd g = DeadbeatGain(A, B, 2);
  CHECK((R * g - MatrixPower(A, 2)).norm() < kRoundingTol);
  CHECK(ControllabilityIndex(A, B) == 2);
}

TEST_CASE("SatScalesOnlyVectorsOutsideTheBall", "[linalg]") {
  Eigen::VectorXd x(2);
  x << 3.0, 4.0;
  CHECK(Sat(x, 10.0).isApprox(x));
  CHECK(Sat(x, 1.0).norm() == Approx(1.0));
  CHECK(Sat(x, 1.0)(0) == Approx(0.6));
}

}  // namespace
}  // namespace boundcheck
