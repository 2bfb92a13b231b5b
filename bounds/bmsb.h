#pragma once
// A certificate of Assumption 5 (assump:bmsb): numbers (k, Gamma_sb, p) for which
// the state-input data Z_t = (X_{t-1}, U_{t-1}) of the closed loop of Algorithm 1
// (alg:control-algorithm, eqn:control-strategy) satisfy the block martingale
// small-ball condition of def:bmsb. The paper leaves the vector case open; the
// proof behind this file is in docs/bmsb-certificate.md.
//
// Setting (all of it is used by the proof):
//   W_t ~ N(0, Sigma_W) i.i.d. (symmetric and unimodal along every direction);
//   V_t i.i.d. uniform on the closed Euclidean ball of radius C in R^m, independent
//   of W (m = 1: Uniform(-C, C)); D = u_max - C >= 0 is the saturation level of the
//   certainty-equivalent part c_t of U_t = c_t + V_t, |c_t| <= D;
//   kappa is the block length of Algorithm 1 (a block starts at every multiple of kappa);
//   Gamma_sb = diag(gamma_x^2 I_n, gamma_u^2 I_m).
//
// The certified p is a lower bound of
//   p*(k, Gamma_sb) = inf_{b in [0,1]} (f/k) [ psi(b) + n_b phi_b(b) + (k-1-n_b) phi_n(b) ]
// with b = |zeta_u|, a = sqrt(1 - b^2), sigma = sqrt(lambda_min(Sigma_W)),
//   s(b)^2   = gamma_x^2 a^2 + gamma_u^2 b^2,
//   psi(b)   = P(|b C Y| >= s(b)),
//   phi_b(b) = max{ psi(b), P(|a sigma Z + b C Y| >= s(b) + b D) }   (t-1 a block start),
//   phi_n(b) = max{ psi(b), P(|a sigma Z + b C Y| >= s(b)) }         (t-1 not a block start),
//   Z ~ N(0,1) independent of Y, Y on [-1,1] with density proportional to (1-y^2)^{(m-1)/2}.
// By default (the design note's formula) f = 1/2 and n_b = k-1, i.e.
//   p*(k, Gamma_sb) = inf_b (1/(2k)) [ psi(b) + (k-1) phi_b(b) ].
// The propagated directions ([bmsb] directions = "propagated", docs/bmsb-certificate.md
// section 13; BmsbPlant::sigma_B > 0) keep zeta_x^T B V_{t-2} in the noise of the terms
// i >= 2 (condition on F_{t-2} instead of F_{t-2} v sigma(V_{t-2})): with s_B <= sigma_n(B)
// (B of rank n), every Q(a sigma, b C, r) above becomes
//   max{ Q(a sigma, b C, r), Q(a sigma, a s_B C, r) }
// (the three-term noise a sigma Z + a s_B C Y' + b C Y with one excitation term dropped,
// which only lowers the tail: M1), so p no longer vanishes with Sigma_W. sigma_B = 0 is
// the noise form, bit for bit.
// Two sharper forms, both proved in docs/bmsb-certificate.md, are opt-in:
//   count_block_starts: n_b = ceil((k-1)/kappa) (the most block starts that k-1
//     consecutive times can contain: the worst j);
//   unimodal_shift: f = 1 instead of 1/2 (Anderson's inequality for the symmetric
//     unimodal noise replaces the symmetric-shift fact P(|c+N| >= s) >= P(|N| >= s)/2).
//
// Rigour: [0, pi/2] is cut into cells of the angle theta (b = sin theta); on each
// cell every occurrence of a probability is bounded below by its worst case over
// the cell (docs/bmsb-certificate.md lists the monotonicity facts used), and every
// probability is a certified lower end of an enclosure [lower, upper] (closed form
// for m = 1; for m >= 2 an adaptive quadrature whose both ends are bounds; a
// conservatively stated floating-point margin is subtracted). Cells are bisected
// until the certified p is within rel_tol (or abs_tol) of a certified upper bound of p*.
// k = 1 never works: psi(0) = 0 and the formula gives p = 0 (the state part of
// Z_{j+1} is F_j-measurable). gamma_u >= C gives p = 0 (psi(1) = 0): not refused,
// the certificate says so in `note`.

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "lib/problem.h"

namespace boundcheck::bounds {

// An enclosure lower <= P <= upper of a probability P.
struct ProbabilityEnclosure {
  double lower = 0.0;
  double upper = 0.0;
  double width() const { return upper - lower; }
};

// P(|Y| >= rho) for Y on [-1,1] with density proportional to (1-y^2)^{(m-1)/2}
// (the law of zeta_u^T V / (|zeta_u| C) for V uniform on the ball of radius C in R^m).
// m = 1: max(0, 1 - rho). rho <= 0 gives 1, rho >= 1 gives 0. Throws InputError for m < 1
// or a NaN rho.
double BallProjectionTail(double rho, int m);

// Enclosure of P(|alpha Z + beta Y| >= r), Z ~ N(0,1) independent of Y (as above).
// Domain: alpha >= 0, beta >= 0, r >= 0, m >= 1 (InputError otherwise).
// m = 1: closed form P = max(beta - r, 0)/beta + (alpha/beta)[L(|r-beta|/alpha) - L((r+beta)/alpha)],
// L(x) = phi(x) - x Phi^c(x) the normal loss function; m >= 2: adaptive quadrature in y
// whose both ends are bounds (Jensen/chord and second-order Taylor enclosures per
// interval), refined until the width is <= quad_tol. Floating-point margins included.
ProbabilityEnclosure GaussianPlusBallTail(double alpha, double beta, double r, int m,
                                          double quad_tol = 1e-7);

struct BmsbCertifyOptions {
  double rel_tol = 0.005;        // stop when p >= (1 - rel_tol) * p_upper - abs_tol
  double abs_tol = 1e-12;        // (the floating-point margins are ~1e-13)
  int initial_cells = 64;        // uniform cells in theta = asin(b) on [0, pi/2]
  int max_cells = 200000;        // give up refining (converged = false; p still valid)
  double quad_tol = 1e-7;        // m >= 2: width of each probability enclosure
  bool count_block_starts = false;  // n_b = ceil((k-1)/kappa) instead of k-1
  bool unimodal_shift = false;      // factor 1 instead of 1/2 (Anderson)
};

struct BmsbCertificate {
  // The result: the (k, Gamma_sb, p)-BMSB condition of def:bmsb holds.
  int k = 0;
  double gamma_x = 0.0, gamma_u = 0.0, p = 0.0;

  // Inputs.
  double lambda_min_Sigma_W = 0.0;
  int m = 0;
  double C = 0.0, D = 0.0;
  int kappa = 0;
  // The state directions: kNoise (sigma_B = 0) or kPropagated (sigma_B > 0, a lower bound
  // of sigma_n(B); see the top of this file).
  BmsbDirections directions = BmsbDirections::kNoise;
  double sigma_B = 0.0;
  BmsbCertifyOptions options;

  // Diagnostics.
  double p_upper = 0.0;       // certified upper bound of p*: p <= p* <= p_upper
  double b_lo = 0.0, b_hi = 0.0;  // the cell of b = |zeta_u| where the minimum bound sits
  int cells = 0;              // cells of the final grid
  double min_cell_width = 0.0;  // narrowest cell, in theta
  double error_accounted = 0.0;  // in the minimising cell: the part of p given away to
                                 // quadrature and floating-point enclosures
  double max_error_accounted = 0.0;  // the same, largest over all cells
  int block_starts = 0;       // n_b: how many of the k-1 later terms carry + b D
  double shift_factor = 0.5;  // f
  bool converged = false;     // rel_tol/abs_tol reached (else max_cells or a minimum width hit)
  std::string note = {};      // why p = 0, when it is

  // Gamma_sb = diag(gamma_x^2 I_n, gamma_u^2 I_m).
  Eigen::MatrixXd GammaSb(int n) const;
};

// Certified p for (k, Gamma_sb = diag(gamma_x^2 I_n, gamma_u^2 I_m)) (assump:bmsb).
// Throws InputError when k < 1, kappa < 1, m < 1, gamma_x, gamma_u, lambda_min_Sigma_W or
// C are not positive and finite, D is negative or not finite, or an option is out of range.
BmsbCertificate CertifyBmsb(int k, double gamma_x, double gamma_u, double lambda_min_Sigma_W,
                            int m, double C, double D, int kappa,
                            const BmsbCertifyOptions& options = {});

// The plant numbers the certificate needs.
struct BmsbPlant {
  double lambda_min_Sigma_W = 0.0;
  int m = 0;
  double C = 0.0;
  double D = 0.0;
  int kappa = 0;
  // 0: the noise directions; > 0: the propagated directions with this lower bound of
  // sigma_n(B) = sqrt(lambda_min(B B^T)) (B of rank n).
  double sigma_B = 0.0;
};

// The same certificate with the plant's numbers (the propagated directions when
// plant.sigma_B > 0). Throws InputError as above, and for sigma_B negative or not finite.
BmsbCertificate CertifyBmsb(int k, double gamma_x, double gamma_u, const BmsbPlant& plant,
                            const BmsbCertifyOptions& options = {});

// A certified lower bound of sigma_n(B) = sqrt(lambda_min(B B^T)) for an n x m B: the
// computed eigenvalue less a stated rounding margin (64 n (n + m) eps ||B||^2), 0 when that is
// not positive (n > m, or B numerically of rank < n).
double SigmaNLowerBound(const Eigen::MatrixXd& B);

// The plant numbers of a Problem. Refuses (InputError) a disturbance that is not
// Gaussian or an excitation that is not uniform on a ball: the certificate uses the
// symmetry and unimodality of both laws and the Gaussian and ball formulas. With
// [bmsb] directions = "propagated" it refuses B of rank < n (SigmaNLowerBound = 0): the
// kappa-step form is not proved (docs/bmsb-certificate.md section 13, docs/paper-findings.md).
BmsbPlant BmsbPlantOf(const Problem& problem);

// CertifyBmsb with the numbers of BmsbPlantOf(problem).
BmsbCertificate CertifyBmsbForProblem(const Problem& problem, int k, double gamma_x,
                                      double gamma_u, const BmsbCertifyOptions& options = {});

// Search over (k, gamma_x, gamma_u).
struct BmsbOptimiseOptions {
  BmsbCertifyOptions certify;  // used for every evaluation
  int algorithm = 0;           // 0: LN_NELDERMEAD, 1: LN_BOBYQA, 2: LN_SBPLX
  int max_evaluations_per_k = 300;
  double xtol_rel = 1e-4;
  double ftol_rel = 1e-6;
  // Search box, relative to sigma = sqrt(lambda_min(Sigma_W)) (with the propagated
  // directions max(sigma, sigma_B C)) and C.
  double gamma_x_min_over_sigma = 1e-6, gamma_x_max_over_sigma = 10.0;
  double logit_min = -15.0, logit_max = 15.0;  // logit(gamma_u / C)
  // Set when the target reads only k, gamma_x, gamma_u and p of the certificate and is
  // non-increasing in p (T_0 is: bounds/bmsb_select.cc). Each candidate is then first
  // evaluated fast: an enclosure [lo, hi] of the p CertifyBmsb gives (same operations,
  // std::erfc enclosed instead of Boost's long-double erfc; bounds/detail/bmsb_fast.h);
  // when target(lo) == target(hi) that is the target at p, else CertifyBmsb runs. The
  // search, its best certificates (computed exactly at the end of each k) and its targets
  // are the same as without it; only the log's p of a fast step is the lower end lo.
  bool target_monotone_in_p = false;
};

struct BmsbSearchStep {
  int k = 0;
  double gamma_x = 0.0, gamma_u = 0.0, p = 0.0, target = 0.0;
};

struct BmsbOptimum {
  BmsbCertificate best;          // certificate with the smallest target
  double target = 0.0;           // target(best)
  std::vector<BmsbCertificate> best_per_k;  // k_min..k_max
  std::vector<double> target_per_k;
  std::vector<BmsbSearchStep> log;          // every evaluation, in order
  int fast_evaluations = 0;   // steps decided by the fast evaluation (target_monotone_in_p)
  int exact_evaluations = 0;  // CertifyBmsb runs (fallbacks and best certificates included)
};

// Minimises target(CertifyBmsb(k, gamma_x, gamma_u, plant)) over k in [k_min, k_max] and,
// for each k, over (log gamma_x, logit(gamma_u / C)) with an NLopt derivative-free
// method from three starting points. A non-finite target (e.g. p = 0) counts as
// +infinity. Throws InputError for k_min < 1, k_max < k_min or bad plant numbers;
// NumericalError (best value +inf) when no evaluation gave a finite target; an
// exception thrown by `target` propagates.
BmsbOptimum OptimiseBmsb(const std::function<double(const BmsbCertificate&)>& target,
                         const BmsbPlant& plant, int k_min = 2, int k_max = 8,
                         const BmsbOptimiseOptions& options = {});

}  // namespace boundcheck::bounds
