#include "bounds/reachability.h"

#include <cmath>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

void ValidatePlant(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int kappa) {
  constexpr const char* kWho = "ComputeReachability";
  constexpr const char* kLabel = "assump:reachable";
  RequireSquare(kWho, "A", A, kLabel);
  if (B.rows() != A.rows() || B.cols() == 0) {
    RejectShape(kWho, "B", B.rows(), B.cols(),
                fmt::format("n x m with n = {} and m >= 1", A.rows()), kLabel);
  }
  RequireAtLeast(kWho, "kappa", kappa, 1, kLabel);
  RequireAllFinite(kWho, "A", A, kLabel);
  RequireAllFinite(kWho, "B", B, kLabel);
}

}  // namespace

Reachability ComputeReachability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int kappa) {
  ValidatePlant(A, B, kappa);
  Reachability r;
  r.n = static_cast<int>(A.rows());
  r.m = static_cast<int>(B.cols());
  r.kappa = kappa;
  const int cols = kappa * r.m;

  r.R = ReachabilityMatrix(A, B, kappa);
  r.rank_tolerance = RankTolerance(r.R);
  r.rank = NumericalRank(r.R, r.rank_tolerance);
  r.reachable = (r.rank == r.n);
  r.controllability_index = ControllabilityIndex(A, B);
  r.R_pinv = PseudoInverse(r.R, r.rank_tolerance);
  r.A_kappa = MatrixPower(A, kappa);
  r.g = r.R_pinv * r.A_kappa;

  r.norm_R = SpectralNorm(r.R);
  r.norm_R_pinv = SpectralNorm(r.R_pinv);
  // SigmaMin(R) is sigma_{min(n, kappa m)}(R): it is sigma_n(R) when the matrix is
  // fat (kappa m >= n), and sigma_{kappa m}(R) when it is tall or square.
  const double sigma_last_R = SigmaMin(r.R);
  // R R^T = U S^2 U^T, so sigma_min(R R^T) = sigma_n(R)^2 when rank R = n.
  r.sigma_min_RRt = r.reachable ? sigma_last_R * sigma_last_R : 0.0;
  r.norm_RRt_inv = r.reachable ? 1.0 / r.sigma_min_RRt : kInf;
  // R^T R (kappa m x kappa m) has rank = rank R, so it is invertible only when
  // rank R = kappa m (which for a reachable plant forces kappa m = n).
  r.norm_RtR_inv = (r.rank == cols) ? 1.0 / (sigma_last_R * sigma_last_R) : kInf;

  r.norm_A = SpectralNorm(A);
  r.norm_A_kappa = SpectralNorm(r.A_kappa);
  r.spectral_radius_A = SpectralRadius(A);
  r.sigma_min_A = SigmaMin(A);
  r.singular_tolerance = RankTolerance(A);
  r.A_singular = !(r.sigma_min_A > r.singular_tolerance);

  // g is (kappa m) x n; when reachable kappa m >= n and SigmaMin(g) = sigma_n(g).
  // If A is singular, g = R^dagger A^kappa has rank < n, so its n-th singular
  // value is exactly 0 (ERRATA F5); likewise when R has rank < n.
  r.sigma_min_g = (r.reachable && !r.A_singular) ? SigmaMin(r.g) : 0.0;
  return r;
}

}  // namespace boundcheck::bounds
