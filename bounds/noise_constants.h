#pragma once
// The noise constants of the paper (text after eqn:closed-loop-system, used in
// assump:large-sat-level, def:lambda, def:beta):
//
//   M_Wbar = ln E e^{|Wbar|},  Wbar = sum_{i<kappa} A^i W_{kappa(tau+1)-1-i}   (ERRATA E1)
//   M_Vbar = ln E e^{|Vbar|},  Vbar = R_* [V_{kappa(tau+1)-1}; ...; V_{kappa tau}]
//
// with R_* = R_kappa(A, B), together with tr Sigma_V, tr Sigma_W and the
// sub-Gaussian variance proxy of W (ERRATA E4). The law of V is not fixed by
// the paper (ERRATA F10); boundcheck knows the uniform law on the Euclidean
// ball of radius C (ExcitationLaw::kUniformBall).
//
// Every expectation is returned with the method that computed it and an error
// estimate for the returned LOGARITHM (see docs/noise-constants.md):
//   * deterministic quadrature (isotropic Gaussian, Gaussian of rank <= 3,
//     uniform excitation with kappa m <= 3): target relative accuracy 1e-12,
//     contract 1e-8 (1e-10 in the isotropic Gaussian case); error_estimate is
//     the quadrature's own absolute error estimate, which is conservative;
//   * randomised quasi-Monte Carlo beyond that (Sobol points, independent
//     random shifts from a fixed seed): error_estimate is ONE standard error of
//     the returned logarithm, estimated from the spread of the shifts.

#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <string>

#include "lib/problem.h"

namespace boundcheck::bounds {

// A logarithm of an expectation, how it was computed and how accurate it is.
struct LogExpectation {
  double value = 0.0;           // ln E[...]; +inf when the expectation is infinite
  double error_estimate = 0.0;  // absolute, on `value` (quadrature estimate or 1 std. error)
  std::string method;           // human-readable name of the method, with its parameters
};

// Which method the expectations use. kAuto picks the closed isotropic path,
// then deterministic quadrature where it is implemented, then RQMC.
// kQuadrature forces the general deterministic quadrature (never the isotropic
// shortcut; InputError where the dimension is too large); kRandomizedQmc forces
// RQMC (for cross-checks).
enum class NoiseMethod { kAuto, kQuadrature, kRandomizedQmc };

struct NoiseMethodOptions {
  NoiseMethod method = NoiseMethod::kAuto;
  int rqmc_points = 8192;  // Sobol points per random shift, >= 16
  int rqmc_shifts = 16;    // independent random shifts (replicates), >= 2
  std::uint64_t seed = 1;  // seed of the shifts (Philox counter-based: replayable)
};

// ---------------------------------------------------------------------------
// Building blocks (exposed for testing and for other bounds).

// ln E e^{a chi_n} for chi_n the chi distribution with n >= 1 degrees of
// freedom and a >= 0 (the moment generating function of |Z|, Z ~ N(0, I_n),
// at a). Power series E chi^k = (n+k-2) E chi^{k-2} for a <= 8, log-space
// Gauss-Kronrod quadrature around the mode beyond. Relative accuracy ~1e-14.
// Throws InputError for n < 1 or a < 0 / non-finite.
LogExpectation LogMgfChi(int n, double a);

// ln E e^{x rho}, rho = |U| for U uniform on the unit ball of R^m (rho has
// density m r^{m-1} on [0, 1]); m >= 1, x >= 0. m = 1: ln((e^x - 1)/x).
// Positive power series sum_k x^k m!/(m+k)! for moderate x, the exact
// integration-by-parts expansion for large x. Relative accuracy ~1e-14.
// Throws InputError for m < 1 or x < 0 / non-finite.
LogExpectation LogMgfBallRadius(int m, double x);

// ---------------------------------------------------------------------------
// The paper's quantities.

// Sigma_Wbar = sum_{i=0}^{kappa-1} A^i Sigma_W (A^i)^T, the covariance of the
// sub-sampled disturbance Wbar (ERRATA E1; eqn:closed-loop-system). A is
// n x n, Sigma_W n x n, kappa >= 1. Throws InputError on bad shapes / kappa.
Eigen::MatrixXd SubsampledDisturbanceCovariance(const Eigen::MatrixXd& A,
                                                const Eigen::MatrixXd& Sigma_W, int kappa);

// The covariance the PRINTED eqn:closed-loop-system would give,
// R_* (I_kappa (x) Sigma_W) R_*^T. It type-checks only when m = n, i.e. R_* is
// n x (kappa n); otherwise InputError. Kept so that the uncorrected form of
// ERRATA E1 is computable on request; not used by default.
Eigen::MatrixXd PrintedSubsampledDisturbanceCovariance(const Eigen::MatrixXd& R_star,
                                                       const Eigen::MatrixXd& Sigma_W, int kappa);

// ln E e^{|X|} for X ~ N(0, Sigma), Sigma n x n symmetric positive
// semidefinite (zero eigenvalues allowed: the problem is reduced to the range
// of Sigma). With Sigma = Q diag(lambda) Q^T, E e^{|X|} = E_u[M_k(|diag(sqrt
// lambda) u|)], u uniform on the sphere S^{k-1} of the range (dimension k) and
// M_k(a) = E e^{a chi_k}. Methods:
//   isotropic (all nonzero eigenvalues equal):     ln M_k(s),            rel. <= 1e-10
//   k = 1, 2, 3: adaptive Gauss-Kronrod over the positive orthant of the sphere
//                (angle, resp. polar x azimuth),  rel. <= 1e-8 (target 1e-12)
//   k > 3: RQMC over the sphere of the smooth integrand M_k(|D u|) (one s.e.)
// Throws InputError when Sigma is not square, not finite, not symmetric (to
// 1e-10 relative) or has an eigenvalue below -1e-10 lambda_max; NumericalError
// when the quadrature misses its contract.
LogExpectation LogExpNormGaussian(const Eigen::MatrixXd& Sigma);
LogExpectation LogExpNormGaussian(const Eigen::MatrixXd& Sigma, const NoiseMethodOptions& options);

// ln E e^{|R S|}, S = [S_1; ...; S_kappa] (kappa = R.cols()/m) stacked of
// independent uniform points of the closed Euclidean ball of radius C in R^m
// (m = 1: Uniform(-C, C)). R is n x (kappa m), C > 0. This is M_Vbar for
// R = R_* (the order of the blocks does not matter: they are i.i.d.). Methods:
//   kappa = 1, m <= 3: E_u[G_m(C |R u|)] over the sphere S^{m-1} (G_m =
//                      exp(LogMgfBallRadius)), as for the Gaussian;
//   m = 1, kappa <= 3: nested adaptive Gauss-Kronrod over the cube [-C, C]^kappa,
//                      each interval split where |R s| is smallest;
//   both:              rel. <= 1e-8 (target 1e-12);
//   kappa m > 3:       RQMC over the product of balls (one s.e.).
// Throws InputError for m < 1, R.cols() not a positive multiple of m, C <= 0,
// non-finite entries, or kQuadrature with kappa m > 3; NumericalError when the
// quadrature misses its contract.
LogExpectation LogExpNormUniformBallImage(const Eigen::MatrixXd& R, int m, double C);
LogExpectation LogExpNormUniformBallImage(const Eigen::MatrixXd& R, int m, double C,
                                          const NoiseMethodOptions& options);

// ln E e^{|X + R S|}, X ~ N(0, Sigma) independent of S (S as in
// LogExpNormUniformBallImage): with Sigma = Sigma_Wbar and R = R_* this is the joint
// constant M_{Vbar+Wbar} = ln E e^{|Vbar + Wbar|} of the slack ledger (link L9,
// checks/ledger_measurements.h), which needs no split of eqn:lemma-stability-
// deterministic-param-1 into e^{M_Vbar} e^{M_Wbar}. Methods: n = 1, kappa = 1: the
// closed form of E e^{|c + X|} for scalar Gaussian X, then adaptive Gauss-Kronrod over
// the excitation's coordinate (rel. <= 1e-8); otherwise RQMC over (X, S) jointly (one
// s.e.). Throws InputError for bad shapes, Sigma not symmetric or zero, C <= 0.
LogExpectation LogExpNormGaussianPlusUniformBallImage(const Eigen::MatrixXd& Sigma,
                                                      const Eigen::MatrixXd& R, int m, double C,
                                                      const NoiseMethodOptions& options = {});

// tr Sigma_V = E|V|^2 = m C^2 / (m + 2) for V uniform on the ball of radius C
// in R^m (assump:exciting-noise; m = 1: C^2/3). Throws InputError for m < 1 or
// C < 0.
double TraceSigmaVUniformBall(int m, double C);

struct NoiseConstants {
  double M_Wbar = 0.0;  // ln E e^{|Wbar|}; +inf for Student-t W (outside assump:disturbance)
  double M_Vbar = 0.0;  // ln E e^{|Vbar|}
  double tr_Sigma_V = 0.0;
  double tr_Sigma_W = 0.0;
  // Sub-Gaussian variance proxy sigma^2 of W (ERRATA E4): the given value, or
  // lambda_max(Sigma_W) for Gaussian W; nullopt for Student-t W (not sub-Gaussian).
  std::optional<double> subgaussian_proxy;
  Eigen::MatrixXd Sigma_Wbar;  // ERRATA E1
  LogExpectation w_detail, v_detail;
};

// All noise constants of `problem` (lib/problem.h: A, Sigma_W, w_law,
// w_subgaussian_proxy, kappa, m(), C, v_law), with R_star = R_kappa(A, B)
// (n x kappa m). Throws InputError when R_star has the wrong shape, or when a
// given sub-Gaussian proxy of Gaussian W is below lambda_max(Sigma_W).
NoiseConstants ComputeNoiseConstants(const Problem& problem, const Eigen::MatrixXd& R_star);

}  // namespace boundcheck::bounds
