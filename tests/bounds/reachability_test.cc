#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "bounds/reachability.h"
#include "lib/errors.h"
#include "lib/linalg.h"

namespace boundcheck::bounds {
namespace reachability_test {
namespace {

// Closed forms and the computed quantities agree to rounding: every quantity
// here is a few SVDs / products of 2x2 matrices with norms of order 1.
constexpr double kRoundingTol = 1e-12;

Eigen::MatrixXd Rotation(double angle) {
  Eigen::MatrixXd M(2, 2);
  M << std::cos(angle), std::sin(angle), -std::sin(angle), std::cos(angle);
  return M;
}

// The paper's plant 3 (Section 5): A = 0.8 rot(pi/4), B = [0.5; 0], kappa = 2.
Eigen::MatrixXd Plant3A() { return 0.8 * Rotation(M_PI / 4); }
Eigen::MatrixXd Plant3B() {
  Eigen::MatrixXd B(2, 1);
  B << 0.5, 0.0;
  return B;
}

TEST_CASE("ScalarPlantHasClosedFormReachabilityQuantities",
          "[assump:reachable][eqn:control-strategy]") {
  // n = m = kappa = 1, A = a, B = b: R = b, R^dagger = 1/b, g = a/b.
  const double a = 0.7, b = -2.0;
  const Reachability r =
      ComputeReachability(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b), 1);
  CHECK(r.n == 1);
  CHECK(r.m == 1);
  CHECK(r.R(0, 0) == b);
  CHECK(r.R_pinv(0, 0) == Approx(1.0 / b).epsilon(kRoundingTol));
  CHECK(r.g(0, 0) == Approx(a / b).epsilon(kRoundingTol));
  CHECK(r.rank == 1);
  CHECK(r.rank_tolerance == Approx(std::numeric_limits<double>::epsilon() * 2.0).epsilon(1e-12));
  CHECK(r.controllability_index == 1);
  CHECK(r.reachable);
  CHECK(r.norm_R == Approx(2.0).epsilon(kRoundingTol));
  CHECK(r.norm_R_pinv == Approx(0.5).epsilon(kRoundingTol));
  CHECK(r.sigma_min_RRt == Approx(4.0).epsilon(kRoundingTol));
  CHECK(r.norm_RRt_inv == Approx(0.25).epsilon(kRoundingTol));
  CHECK(r.norm_RtR_inv == Approx(0.25).epsilon(kRoundingTol));
  CHECK(r.sigma_min_g == Approx(0.35).epsilon(kRoundingTol));
  CHECK(r.norm_A_kappa == Approx(0.7).epsilon(kRoundingTol));
  CHECK(r.norm_A == Approx(0.7).epsilon(kRoundingTol));
  CHECK(r.spectral_radius_A == Approx(0.7).epsilon(kRoundingTol));
  CHECK_FALSE(r.A_singular);
}

TEST_CASE("RotationPlantSatisfiesReachabilityIdentities",
          "[assump:reachable][eqn:control-strategy]") {
  const Eigen::MatrixXd A = Plant3A(), B = Plant3B();
  const Reachability r = ComputeReachability(A, B, 2);
  REQUIRE(r.reachable);
  CHECK(r.rank == 2);
  CHECK(r.controllability_index == 2);
  // R g = A^kappa: g solves the deadbeat equation exactly when R has full row rank.
  CHECK((r.R * r.g - MatrixPower(A, 2)).norm() < kRoundingTol);
  // Penrose conditions for R^dagger.
  const Eigen::MatrixXd& R = r.R;
  const Eigen::MatrixXd& P = r.R_pinv;
  CHECK((R * P * R - R).norm() < kRoundingTol);
  CHECK((P * R * P - P).norm() < kRoundingTol);
  CHECK(((R * P).transpose() - R * P).norm() < kRoundingTol);
  CHECK(((P * R).transpose() - P * R).norm() < kRoundingTol);
  // ||R|| ||R^dagger|| = cond(R) >= 1.
  CHECK(r.norm_R * r.norm_R_pinv >= 1.0);
  // ||(R R^T)^{-1}|| against an explicit inverse, and = 1/sigma_min(R R^T).
  const Eigen::MatrixXd RRt = R * R.transpose();
  CHECK(r.norm_RRt_inv == Approx(SpectralNorm(RRt.inverse())).epsilon(kRoundingTol));
  CHECK(r.norm_RRt_inv == Approx(1.0 / r.sigma_min_RRt).epsilon(kRoundingTol));
  // kappa m = n = 2: R is square and the printed form equals the corrected one (E2).
  CHECK(r.norm_RtR_inv == r.norm_RRt_inv);

  // Independent closed forms. R = [[0.5, 0.2 sqrt 2], [0, -0.2 sqrt 2]], so
  // R R^T = [[0.33, -0.08], [-0.08, 0.08]] with trace 0.41 and det 0.02.
  const double root = std::sqrt(0.41 * 0.41 - 4.0 * 0.02);
  const double lambda_min = (0.41 - root) / 2.0, lambda_max = (0.41 + root) / 2.0;
  CHECK(r.sigma_min_RRt == Approx(lambda_min).epsilon(kRoundingTol));
  CHECK(r.norm_R == Approx(std::sqrt(lambda_max)).epsilon(kRoundingTol));
  CHECK(r.norm_R_pinv == Approx(1.0 / std::sqrt(lambda_min)).epsilon(kRoundingTol));
  // g = R^{-1} A^2 by the 2x2 adjugate formula; sigma_min(g)^2 from
  // sigma_1^2 + sigma_2^2 = ||g||_F^2 and sigma_1 sigma_2 = |det g|.
  const double det_R = R(0, 0) * R(1, 1) - R(0, 1) * R(1, 0);
  Eigen::MatrixXd R_inv(2, 2);
  R_inv << R(1, 1), -R(0, 1), -R(1, 0), R(0, 0);
  R_inv /= det_R;
  const Eigen::MatrixXd g = R_inv * (A * A);
  const double frob2 = g.squaredNorm();
  const double det_g = std::abs(g(0, 0) * g(1, 1) - g(0, 1) * g(1, 0));
  CHECK(det_g == Approx(0.64 * 0.64 / (0.1 * std::sqrt(2.0))).epsilon(kRoundingTol));
  const double sigma_min_g = std::sqrt((frob2 - std::sqrt(frob2 * frob2 - 4.0 * det_g * det_g)) / 2.0);
  CHECK(r.sigma_min_g == Approx(sigma_min_g).epsilon(1e-10));
  CHECK(r.norm_A == Approx(0.8).epsilon(kRoundingTol));
  CHECK(r.norm_A_kappa == Approx(0.64).epsilon(kRoundingTol));
  CHECK(r.spectral_radius_A == Approx(0.8).epsilon(kRoundingTol));
  CHECK_FALSE(r.A_singular);
}

// What ComputeReachability reports for a reachable (A, B) with A singular
// (ERRATA F5): A flagged, and g = R^dagger A^kappa singular with it.
void CheckReachableWithSingularA(const Reachability& r) {
  CHECK(r.reachable);
  CHECK(r.A_singular);
  CHECK(r.sigma_min_g == 0.0);
}

TEST_CASE("SingularAIsReportedWithZeroSigmaMinOfG", "[assump:reachable][eqn:control-strategy]") {
  // ERRATA F5: A nilpotent, (A, B) reachable in 2 steps, A^2 = 0 so g = 0.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, 2), B(2, 1);
  A(0, 1) = 1.0;
  B << 0.0, 1.0;
  const Reachability r = ComputeReachability(A, B, 2);
  CheckReachableWithSingularA(r);
  CHECK(r.sigma_min_A == 0.0);
  // A singular but A^kappa nonzero: still sigma_min(g) = 0, and A nonsingular
  // nearby is not flagged.
  Eigen::MatrixXd A2 = Eigen::MatrixXd::Zero(2, 2), B2(2, 1);
  A2(0, 0) = 0.5;
  B2 << 1.0, 1.0;
  CheckReachableWithSingularA(ComputeReachability(A2, B2, 2));
  A2(1, 1) = 1e-6;
  CHECK_FALSE(ComputeReachability(A2, B2, 2).A_singular);
  CHECK(ComputeReachability(A2, B2, 2).sigma_min_g > 0.0);
}

TEST_CASE("UnreachablePlantIsReportedNotReachable", "[assump:reachable]") {
  // A = I, B = e_1: R_kappa = [e_1, e_1, ...] has rank 1 for every kappa.
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2);
  Eigen::MatrixXd B(2, 1);
  B << 1.0, 0.0;
  const Reachability r = ComputeReachability(A, B, 2);
  CHECK_FALSE(r.reachable);
  CHECK(r.rank == 1);
  CHECK(r.controllability_index == 0);
  CHECK(r.sigma_min_RRt == 0.0);
  CHECK(std::isinf(r.norm_RRt_inv));
  CHECK(std::isinf(r.norm_RtR_inv));
  CHECK(r.sigma_min_g == 0.0);
  // Plant 3 with kappa = 1 is not 1-step reachable (m = 1 < n = 2).
  CHECK_FALSE(ComputeReachability(Plant3A(), Plant3B(), 1).reachable);
}

TEST_CASE("WideReachabilityMatrixHasInfinitePrintedQ7Norm", "[assump:reachable][def:q_7]") {
  // ERRATA E2: kappa m = 4 > n = 2, R^T R is 4 x 4 of rank 2.
  const Eigen::MatrixXd A = 0.5 * Rotation(0.3), B = Eigen::MatrixXd::Identity(2, 2);
  const Reachability r = ComputeReachability(A, B, 2);
  CHECK(r.reachable);
  CHECK(r.controllability_index == 1);
  CHECK(std::isinf(r.norm_RtR_inv));
  CHECK(std::isfinite(r.norm_RRt_inv));
  CHECK(r.norm_RRt_inv == Approx(SpectralNorm((r.R * r.R.transpose()).inverse())).epsilon(kRoundingTol));
  // g is tall (4 x 2); sigma_min(g) is its 2nd singular value, min |g x|/|x|.
  CHECK(r.g.rows() == 4);
  CHECK(r.sigma_min_g == Approx(SigmaMin(r.g)).epsilon(kRoundingTol));
  CHECK((r.R * r.g - MatrixPower(A, 2)).norm() < kRoundingTol);
}

TEST_CASE("ComputeReachabilityRejectsMalformedInput", "[assump:reachable]") {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(2, 1);
  CHECK_THROWS_WITH(ComputeReachability(A, B, 0),
                    "ComputeReachability: kappa is 0, but must be >= 1 (assump:reachable)");
  CHECK_THROWS_WITH(ComputeReachability(Eigen::MatrixXd::Ones(2, 3), B, 1),
                    "ComputeReachability: A is 2x3, but must be square and nonempty "
                    "(assump:reachable)");
  CHECK_THROWS_WITH(ComputeReachability(A, Eigen::MatrixXd::Ones(3, 1), 1),
                    "ComputeReachability: B is 3x1, but must be n x m with n = 2 and m >= 1 "
                    "(assump:reachable)");
  Eigen::MatrixXd bad = A;
  bad(0, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(ComputeReachability(bad, B, 1), InputError);
}

}  // namespace
}  // namespace reachability_test
}  // namespace boundcheck::bounds
