#pragma once
// The measured and certified substitutes of the slack ledger (issue 27;
// ../shared/design/slack-ledger.md §2.2, §2.3; the composition is bounds/counterfactual.h
// and app/report/ledger.h). Each function returns a ledger::Substitute whose `apply`
// writes the substitute into a ChainOverrides; its class says what it rests on:
//
//   CalibrateEnvelope      C on [T_a, H] (X beyond, assumption A-ext): links L1-L5 together
//                          (prop:estim-bound-all-time). S-hat = 1 / UCB_{1 - alpha_E} of the
//                          (1 - delta/2)-quantile of R = max_{T in [T_a, H]} ||thetahat_T -
//                          theta_*|| / e_cf(T, delta/2), by a distribution-free order
//                          statistic over pilot trials, then validated on fresh trials
//                          (stream "ledger/validate"): Clopper-Pearson against delta/2 at
//                          alpha_E; FAIL when the violation rate is shown above delta/2.
//   CertifiedControlError  S: links L6-L8 (lemma:control-error-simplified). A certified
//                          Delta(eps) >= sup |sat_D(-g(Abar, Bbar) x) - sat_D(-g(A, B) x)|
//                          over ||Abar - A||, ||Bbar - B|| <= eps and every x, from a
//                          Taylor model of g with its exact Jacobian (below).
//   JointNoiseExponent     S: link L9 (eqn:lemma-stability-deterministic-param-1). M_{V+W} =
//                          ln E e^{|Vbar + Wbar|} <= M_Vbar + M_Wbar
//                          (bounds::LogExpNormGaussianPlusUniformBallImage).
//   GrowthUcb              X: link L15 (eqn:theorem-stability-final-5), when kappa tau_0' is
//                          simulable: a Cantelli UCB of E e^{|Xbar_tau|} under a stated
//                          variance model.
//
// Determinism: every random number derives from (settings.seed, a stream label, trial
// index) through checks/random.h and the simulator's per-trial streams, so the results
// are bit-identical for any settings.threads.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "bounds/counterfactual.h"
#include "bounds/quantities.h"
#include "lib/problem.h"

namespace boundcheck::ledger {

struct MeasurementSettings {
  std::int64_t trials = 2000;             // pilot trials; validation uses as many fresh ones
  std::int64_t horizon = 0;               // first H (steps); <= 0: max(4 T_a, plant horizon)
  std::int64_t max_horizon = 20'000'000;  // HMAX (design §4.1)
  // The adaptive H of CalibrateEnvelope stays <= step_budget / trials (trial-steps per run;
  // 5e8: H = 2.5e5 at 2000 trials, ~25 s a run on 2 cores): beyond it the envelope is X
  // with its extrapolation factor, not hours of simulation.
  std::int64_t step_budget = 500'000'000;
  std::int64_t calibration_start = 0;     // T_a; <= 0: max(1000, 100 (n + m))
  double alpha_envelope = 0.025;          // alpha_E
  double alpha_growth = 0.025;            // alpha_G
  std::uint64_t seed = 1;
  int threads = 1;
  std::function<void(double)> progress;
  // Negative control (ledger --perturb estim-envelope=F): the calibrated S-hat multiplied by
  // F before its fresh-trial validation, so that F well above 1 must FAIL it (exit 1); 1: none.
  double envelope_perturb = 1.0;
};

// ---------------------------------------------------------------------------
// L1-L5: the calibrated estimation envelope
// ---------------------------------------------------------------------------

// confidence.extrapolation of the ledger JSON (design §4.3).
struct Extrapolation {
  bool needed = false;     // kappa tau_0'_cf > H: the envelope is used beyond the simulation
  double factor = 1.0;     // kappa tau_0'_cf / H (1 when not needed)
  std::string assumption;  // A-ext, when needed
  // The A-ext window diagnostic: the median over the pilot trials of the ratio's maximum on
  // the windows [H/2^{j+1}, H/2^j], j = 0, 1, ... (window_max[0] is the last window; grid
  // values), passed iff the level does not rise toward H: window_max[j] <= 1.05
  // window_max[j + 1] for every j (DiagnoseWindows). The median, not the upper quantile:
  // the diagnostic is about the ratio's trend, and the median's Monte Carlo noise is small.
  std::vector<double> window_max;
  std::vector<std::int64_t> window_lo;  // the windows' first times
  bool diagnostic_passed = true;
  std::string diagnostic;  // one sentence
};

// What CalibrateEnvelope measured, beside the Substitute (for tests and the report).
struct EnvelopeCalibration {
  double s_hat = 0.0;          // the substitute's value
  double ratio_ucb = 0.0;      // 1 / s_hat: the order statistic (a scale-grid upper value)
  std::int64_t order = 0;      // which order statistic (1-based) of the pilot's ratios
  std::int64_t calibration_start = 0, horizon = 0;
  std::int64_t pilot_trials = 0;
  ledger::Validation validation;
  Extrapolation extrapolation;
  std::vector<double> pilot_ratio_upper;  // per pilot trial, the upper value of R
};

// The counterfactual shape e_cf(T, delta/2) of def:e with the upstream substitutes applied.
using EnvelopeShape = std::function<double(double T)>;

// The calibration on a given shape (the engine of CalibrateEnvelope; exposed for the
// negative controls). scale_override > 0: validate that S-hat instead of the measured one.
// kappa_tau0 (steps) decides the extrapolation: <= horizon means none.
EnvelopeCalibration CalibrateEnvelopeOnShape(const Problem& problem, const EnvelopeShape& e_cf,
                                             std::int64_t calibration_start,
                                             std::int64_t horizon,
                                             const MeasurementSettings& settings,
                                             double scale_override = 0.0);

// The A-ext diagnostic on per-window ratio maxima (window 0 = [H/2, H], j = 1 the one
// before, ...): passes iff window_max[j] <= 1.05 window_max[j + 1] for every j (the ratio's
// level does not rise toward H). Exposed for the negative control.
void DiagnoseWindows(Extrapolation& x);

// e_cf = bounds::E(T, delta/2) on ChainEstimationInputs(upstream) (envelope hooks reset);
// T_a = settings.calibration_start (default max(1000, 100 (n + m))); H starts at
// settings.horizon (default max(4 T_a, plant horizon)) and grows to min(1.5 kappa tau_0'_cf,
// HMAX, step_budget / trials) (at most three rounds; tau_0'_cf = EvaluateChain(upstream + this substitute)).
// Class C when kappa tau_0'_cf <= H, else X with the A-ext assumption. `details` (when
// not null) receives the calibration with its extrapolation record.
Substitute CalibrateEnvelope(const Problem& problem, const bounds::Quantities& q,
                             const ChainOverrides& upstream, const MeasurementSettings& settings,
                             EnvelopeCalibration* details = nullptr);

// ---------------------------------------------------------------------------
// L6-L8: the certified control error
// ---------------------------------------------------------------------------

// Delta(eps) certified for one plant (A, B, kappa) and saturation level D.
// G(eps) >= sup ||g(Abar, Bbar) - g(A, B)|| over the eps-balls is
//   eps ||J||_op + r_2(eps),
// with J the exact Jacobian of g at (A, B) and ||J||_op = sup over ||dA||, ||dB|| <= 1 of
// ||J[dA, dB]|| (spectral norms) certified as follows:
//   * dual form: ||J||_op = sup_{|w| = |v| = 1} h(w, v), h = ||P(w, v)||_* + ||Q(w, v)||_*,
//     P, Q the gradients of w^T g v with respect to A and B (nuclear norm: the dual of the
//     spectral), and |h(w, v) - h(w', v')| <= ||J||_op (|w - w'| + |v - v'|), so the maximum
//     over a grid of covering radius r_w, r_v certifies ||J||_op <= max_grid / (1 - r_w - r_v);
//     the grid is the cube-surface grid of each sphere (kappa m + n - 2 dimensions; used
//     when it fits kMaxGridPoints with r_w + r_v <= 0.05);
//   * otherwise ||J[dA, dB]|| <= ||J[.]||_F <= sigma_max(J) sqrt(n + min(n, m)) (the
//     Frobenius norm of a spectral-unit n x n and n x m pair).
// r_2 is the second-order remainder of a Taylor model of the chain A^j, R = [A^j B],
// R^dagger, g = R^dagger A^kappa: each product carries (||X_0||, first-order bound,
// remainder bound) with the ||dM|| ||dN|| terms of ||M_2 N_2 - M_1 N_1 - (first order)||,
// the pseudo-inverse Wedin's identity for full row rank (checks/ledger_measurements.cc).
// Then, as eqn:lemma-control-error-11 ... -15 (lemma:sat-func-bound, lemma:unit-ball-error)
// with G in place of q_5:
//   Delta(eps) = min(2 D, 2 D G / (sigma_min(g) - G)) (2 D when G >= sigma_min(g)).
struct ControlErrorCertificate {
  int n = 0, m = 0, kappa = 0;
  double D = 0.0;
  double sigma_min_g = 0.0;
  Eigen::MatrixXd jacobian;     // vec(dg) (column-major, kappa m x n) by [vec(dA); vec(dB)]
  double op_norm = 0.0;         // certified ||J||_op
  double op_norm_grid = 0.0;    // the grid's maximum (a lower bound), 0 when no grid
  double op_norm_frobenius = 0.0;  // sigma_max(J) sqrt(n + min(n, m))
  std::string op_norm_method;
  std::int64_t grid_points = 0;
  double slope = 0.0;           // Delta'(0) = 2 D ||J||_op / sigma_min(g)
  // The curve for ChainOverrides::ce_error: eps ascending from 0, values nondecreasing,
  // constant 2 D beyond the last node; linear between nodes. An upper bound on Delta:
  // Delta is convex in eps where G < sigma_min(g)/2 (G is a sum of products of
  // nonnegative increasing convex functions of eps), so its chords lie above it; the
  // last node before the cap carries 2 D.
  std::vector<double> eps, delta;

  // G(eps) and Delta(eps) of the Taylor model at one eps >= 0 (not the curve).
  double GainError(double eps) const;
  double Delta(double eps) const;
  // The curve at eps >= 0 (linear interpolation; 2 D beyond the last node).
  double Curve(double eps) const;

  // Norms of the Taylor model's centre (cached at construction).
  std::vector<double> norm_A_pow, norm_A_pow_B;  // ||A^j||, ||A^j B||, j = 0..kappa
  double norm_R = 0.0, norm_RRt = 0.0, mu = 0.0, norm_Rdag = 0.0, norm_g = 0.0;
};

inline constexpr std::int64_t kMaxGridPoints = 400'000;

// Throws InputError when (A, B) is not kappa-step reachable or g(A, B) lacks full column
// rank (sigma_min(g) = 0, ERRATA F5), or D <= 0.
ControlErrorCertificate CertifyControlError(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                            int kappa, double D);

// The exact Jacobian of g(A, B) = R_kappa(A, B)^dagger A^kappa at (A, B) (full row rank R).
Eigen::MatrixXd DeadbeatGainJacobian(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                     int kappa);

// A proposed CE-error curve (eps ascending, values) checked against found points: the
// largest found LHS at each eps (e.g. the adversarial search of
// lemma:control-error-simplified). Rejected when some found value exceeds the curve there;
// `message` then names that point.
struct CurveCheck {
  bool accepted = true;
  double eps = 0.0, found = 0.0, curve = 0.0;
  std::string message;
};
CurveCheck CheckCurveAgainstFound(const std::vector<double>& curve_eps,
                                  const std::vector<double>& curve_delta,
                                  const std::vector<double>& found_eps,
                                  const std::vector<double>& found_value);

Substitute CertifiedControlError(const Problem& problem, const bounds::Quantities& q);

// ---------------------------------------------------------------------------
// L9: the joint noise exponent
// ---------------------------------------------------------------------------

struct JointNoise {
  double value = 0.0;           // ln E e^{|Vbar + Wbar|} (estimate)
  double error_estimate = 0.0;  // of the method (quadrature estimate or 1 s.e.)
  double upper = 0.0;           // value + 3 error_estimate: what the substitute uses
  std::string method;
};
// +inf for Student-t W (no exponential moment). Throws as ComputeNoiseConstants.
JointNoise ComputeJointNoise(const Problem& problem);

Substitute JointNoiseExponent(const Problem& problem, const bounds::Quantities& q);

// ---------------------------------------------------------------------------
// L15: the growth UCB
// ---------------------------------------------------------------------------

// ln of a Cantelli upper confidence bound of E e^{|Xbar_tau|} at tau = tau_blocks, from
// settings.trials trials of Algorithm 1 (stream "ledger/growth"), under the variance model
// Var e^{|Xbar_tau|} <= 4 x the sample variance (the stated tail assumption). nullopt when
// kappa tau_blocks exceeds settings.max_horizon or trials x kappa tau_blocks the step budget.
std::optional<Substitute> GrowthUcb(const Problem& problem, const bounds::Quantities& q,
                                    double tau_blocks, const MeasurementSettings& settings);

// The negative control of a growth value: FAIL when ln of the truncated-mean lower
// confidence bound of E e^{|Xbar|} (valid for any tail) exceeds `log_value`.
struct GrowthCheck {
  double log_lower = 0.0;
  std::string verdict;  // "PASS" / "FAIL"
};
GrowthCheck CheckGrowthValue(const std::vector<double>& exp_norms, double log_value,
                             double alpha);

}  // namespace boundcheck::ledger
