#pragma once
// The least-squares estimate of eqn:parameter-estimate from streamed sums.
//
// With Z_s = (X_{s-1}, U_{s-1}) in R^d, d = n + m, and the sums
//   G_t = sum_{s=1}^t Z_s Z_s^T  (d x d, the Gram matrix),
//   S_t = sum_{s=1}^t X_s Z_s^T  (n x d),
// every minimiser of sum_s |X_s - theta Z_s|^2 solves theta G_t = S_t (the normal
// equations); the estimate used is the minimum-norm one, thetahat_t = S_t G_t^+.
// (Z^+ = Z^T (Z Z^T)^+ for the data matrix, so S G^+ = X Z^+ is the minimum-norm
// least-squares solution.) G_t is singular for t < d and, in the uncontrolled
// mode, always.
//
// Rank tolerance. An eigenvalue lambda of G_t counts as zero when
//   lambda <= GramRankTolerance(G_t, t) = kGramToleranceSafety * max(d, t) * eps * tr(G_t),
// eps = 2^-52. Why: G_t is formed by t rank-one updates; recursive summation
// gives |fl(G)_ij - G_ij| <= t (eps/2) sum_s |Z_s,i| |Z_s,j| to first order, hence
// ||fl(G) - G||_2 <= t (eps/2) sum_s |Z_s|^2 = t (eps/2) tr(G); the symmetric
// eigen-solver adds a backward error of a small multiple of d eps ||G||. An exactly
// singular G therefore shows "eigenvalues" of size up to about
// (t/2 + c d) eps tr(G) <= max(d, t) eps tr(G) (1/2 + c); the safety factor 4
// covers c <= 3.5. (At t = 2 in R^3 the third computed eigenvalue is ~1e-17
// lambda_max, far below the tolerance ~2.7e-15 tr(G); a tolerance near 0 would
// invert it and return an estimate of norm ~1e16 instead of the minimum-norm one.)
// tr(G) is used instead of lambda_max(G) because the rounding bound is in tr(G)
// (tr(G) <= d lambda_max(G)).
//
// Fast certified path. When the unpivoted LDL^T factorisation of G_t has all
// pivots > 0 and tr(G) tr(G^{-1}) < min(kFastGramConditionLimit,
// 1 / (2 kGramToleranceSafety max(d, t) eps)), then lambda_min(G) >= 1/tr(G^{-1})
// > 2 GramRankTolerance, G is of full rank by the rule above, and thetahat =
// S G^{-1} is computed from the factorisation; otherwise from the symmetric
// eigendecomposition with the tolerance. The two agree to rounding (cond(G) eps).
// The lane kernels (lib/sim/detail/lane_kernel.inc) evaluate the same certificate for 16
// trials at once, for d <= 3 from the adjugate (pivots > 0 as leading principal
// minors > 0, tr(G^{-1}) = tr(adj G) / det G); for t < d, where G is singular, they
// keep the t samples and certify K = Z Z^T (t x t) the same way, which gives rank t
// by the rule above and thetahat = X^T K^{-1} Z, the same minimum-norm estimate up
// to rounding (FewSamplesEstimate). They call EstimateTheta for the trials where
// the certificate fails.

#include <algorithm>
#include <cstdint>
#include <limits>

#include <Eigen/Dense>

namespace boundcheck::sim {

inline constexpr double kGramToleranceSafety = 4.0;
// Largest certified condition number bound tr(G) tr(G^{-1}) for the LDL^T path:
// with cond <= 1e10 the factorisation loses at most ~1e-6 relative accuracy.
inline constexpr double kFastGramConditionLimit = 1e10;

// kGramToleranceSafety * max(d, t) * eps * trace_G (see top).
inline double GramRankTolerance(double trace_G, int d, std::int64_t t) {
  return kGramToleranceSafety * static_cast<double>(std::max<std::int64_t>(d, t)) *
         std::numeric_limits<double>::epsilon() * trace_G;
}

// Largest tr(G) tr(G^{-1}) accepted by the certified fast path at time t.
inline double FastGramConditionBound(int d, std::int64_t t) {
  const double rule = 1.0 / (2.0 * kGramToleranceSafety * static_cast<double>(std::max<std::int64_t>(d, t)) *
                             std::numeric_limits<double>::epsilon());
  return std::min(kFastGramConditionLimit, rule);
}

struct ThetaEstimate {
  Eigen::MatrixXd theta;      // n x d, [Abar, Bbar]
  int rank = 0;               // numerical rank of G used
  bool certified_fast = false;  // true: LDL^T path (full rank certified)
  double lambda_min_lower = 0.0;  // a lower bound on lambda_min(G) (0 if rank < d)
};

// thetahat_t = S G^+ with the rank tolerance above (eqn:parameter-estimate).
// G symmetric d x d (only the upper triangle is read), S n x d, t >= 0 samples.
ThetaEstimate EstimateTheta(const Eigen::Ref<const Eigen::MatrixXd>& G,
                            const Eigen::Ref<const Eigen::MatrixXd>& S, std::int64_t t);

// S G^+ by the eigendecomposition, eigenvalues <= tolerance treated as zero
// (tolerance < 0: invert every eigenvalue != 0; for negative controls).
Eigen::MatrixXd MinNormEstimate(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                const Eigen::Ref<const Eigen::MatrixXd>& S, double tolerance,
                                int* rank = nullptr);

// ||thetahat_t - theta_*|| (spectral norm) with thetahat_t = EstimateTheta(G, S, t).
double EstimationError(const Eigen::Ref<const Eigen::MatrixXd>& G,
                       const Eigen::Ref<const Eigen::MatrixXd>& S, std::int64_t t,
                       const Eigen::Ref<const Eigen::MatrixXd>& theta_star,
                       double* lambda_min = nullptr);

}  // namespace boundcheck::sim
