#pragma once
// The estimation-error bound e(T, delta, x0) of prop:estim-bound-all-time
// (def:e) and its burn-in time T_0(delta, x0) (def:T_0).
//
// Notation (used in every comment of this file and estim_bound_all_time.cc):
//   N = n + m (the regressor dimension d of prop:estim-bound),
//   c = 3(pi^2/6 - 1) (the union-bound constant of prop:estim-bound-all-time),
//   s(T) = c (T+1)^2 / delta,
//   f2(T) = a T^2 + b with a = 4(||B||^2 (D^2 + tr Sigma_V) + tr Sigma_W) and
//           b = 4|x0|^2 + 2(D^2 + tr Sigma_V) + lambda_max(Gamma_sb),
//   ln det(s f2 Gamma_sb^{-1}) = N ln(s f2) - ln det Gamma_sb.
//
// Exactness. T_0 and the times derived from it are integers and are computed
// exactly for the inputs as given: every double input is taken as the exact
// binary number it is, the eigenvalues of Gamma_sb are those Eigen's
// SelfAdjointEigenSolver returns, and everything after that is evaluated in
// IEEE quad precision (boost::multiprecision::cpp_bin_float_quad, 113-bit
// significand). The decision "condition holds at the integer T" is a margin of
// size ~1 against terms of size ~T; quad evaluates it with an absolute error
// below ~1e-32 T, i.e. below 1e-12 for every T < 2^64, so the integer is right
// unless a margin is that close to 0 (then NumericalError is thrown). long
// double (64-bit significand on x86, plain double elsewhere) would leave an
// error ~0.1 at T ~ 1e17 and is not enough. Note the sensitivity this implies:
// a one-ulp change of eps moves tau_0' = 2.8e17 by ~ 2 tau_0' 2^-53 = 65 blocks.
// Speed: each decision is first taken in double with a bound on its rounding error,
// and in quad only when the double margin is inside that bound (estim_bound_all_time.cc, "fast
// path"); the integers are the same, bit for bit (detail::T0CountQuad is the
// quad-only reference).

#include <cstdint>
#include <optional>

#include <Eigen/Dense>

namespace boundcheck::bounds {

// The numerical constants of prop:estim-bound (from [Simchowitz et al. 2018,
// Thm 2.4]) as one named profile, so that their effect can be studied:
//   c_err: the 90 in 90 sigma / p (def:e),
//   c_T:   the 10 in 10 k / p^2 (def:T_0),
//   c_p:   the 10 in ln(10 / p) (def:e and def:T_0).
// All must be > 0, and c_p >= p so that ln(c_p/p) >= 0 (as for the printed 10).
struct EstimConstants {
  double c_err = 90.0;
  double c_T = 10.0;
  double c_p = 10.0;
};

// Everything e and T_0 depend on.
//   n, m      state and input dimensions (>= 1)
//   k, p      the BMSB block length (>= 1) and probability (in (0, 1]) (def:bmsb)
//   Gamma_sb  the BMSB matrix, (n+m) x (n+m), symmetric positive definite
//   sigma2    the sub-Gaussian variance proxy of W (> 0). ERRATA E4: for
//             Gaussian W this is lambda_max(Sigma_W); for other sub-Gaussian
//             W it is the proxy, not the covariance.
//   tr_Sigma_V, tr_Sigma_W, norm_B (>= 0), D (> 0), norm_x0 = |x0| (>= 0)
// The second-moment bound behind f2 (ledger link L2, L3; bounds/counterfactual.h):
//   kPaperQuadratic: f2(T) = a T^2 + b (eqn:prop-estim-bound-all-time-5, the paper);
//   kGeometric:      ||A|| < 1 only: the t^2 of the open-loop sum replaced by
//                    (sum_s ||A||^s)^2 <= (1 - ||A||)^-2 (the chain of
//                    eqn:prop-estim-bound-all-time-3), f2 = a/(1 - ||A||)^2 + b for every T.
enum class MomentBound { kPaperQuadratic, kGeometric };

// The ledger's hooks into e and T_0 (bounds/counterfactual.h); defaults are the paper's.
//   moment, norm_A   the moment bound above (norm_A = ||A|| < 1 for kGeometric)
//   envelope_scale   S-hat > 0: e(T) -> e(T)/S-hat, so the accuracy counts are taken at
//                    eps' = S-hat eps (the calibrated envelope of L1-L5)
//   burn_in          T_a >= 1: replaces T_0(delta, x0) in T0Count (and so def:tau_0')
struct EstimationHooks {
  MomentBound moment = MomentBound::kPaperQuadratic;
  double norm_A = 0.0;
  double envelope_scale = 1.0;
  std::optional<std::uint64_t> burn_in;
};

struct EstimationInputs {
  int n = 0;
  int m = 0;
  int k = 0;
  double p = 0.0;
  Eigen::MatrixXd Gamma_sb;
  double sigma2 = 0.0;
  double tr_Sigma_V = 0.0;
  double tr_Sigma_W = 0.0;
  double norm_B = 0.0;
  double D = 0.0;
  double norm_x0 = 0.0;
  EstimConstants constants;
  EstimationHooks hooks;
};

// A failure probability delta in (0, 1), kept so that deltas far below the
// smallest double stay representable (ERRATA E5 needs log10 delta ~ -5e10).
// Internally ln(1/delta) is formed in quad precision: FromDelta(0.05) and
// FromDelta(0.05).Halved() are exactly delta = 0.05 and 0.025.
class FailureProbability {
 public:
  // delta in (0, 1); throws InputError otherwise.
  static FailureProbability FromDelta(double delta);
  // ln(1/delta) > 0 (finite); throws InputError otherwise.
  static FailureProbability FromLogInvDelta(double log_inv_delta);
  // delta / 2 (the theorem's delta/2), exact.
  FailureProbability Halved() const;
  // ln(1/delta) rounded to double.
  double LogInvDelta() const;
  // delta itself; 0 when it underflows a double.
  double Delta() const;

  // ln(1/delta) in extended precision is read through this (estim_bound_all_time.cc).
  friend struct FailureProbabilityAccess;

 private:
  // ln(1/delta) = (from_delta_ ? -ln(delta_) : log_inv_delta_) + halvings_ ln 2.
  bool from_delta_ = true;
  double delta_ = 0.5;
  double log_inv_delta_ = 0.0;
  int halvings_ = 0;
};

// A nonnegative integer that may exceed 2^64 - 1 (tau_0' does when eps is
// small). When fits_uint64 the integer is `value`, exact; `approx` is always
// the integer rounded to double (exact below 2^53; relative error < 1e-16
// otherwise; for crossings beyond T = 2^80 it is the real crossing rounded up,
// to the same relative accuracy).
struct ExactCount {
  bool fits_uint64 = true;
  std::uint64_t value = 0;
  double approx = 0.0;
};

// e(T, delta, x0) of def:e:
//   (c_err sqrt(sigma2) / p) sqrt( (T lambda_min(Gamma_sb))^{-1} ( n + N ln(c_p/p)
//       + ln det(s(T) f2(T) Gamma_sb^{-1}) + ln s(T) ) ).
// Domain: T >= 1 (real; the paper uses integers), delta in (0, 1). Throws
// InputError for invalid inputs (quoting the value). The radicand is > 0 on
// the whole domain (f2 >= lambda_max(Gamma_sb) and s > 1).
double E(double T, double delta, const EstimationInputs& in);
double E(double T, FailureProbability delta, const EstimationInputs& in);

// The bracket of def:e, L(T, delta) = n + N ln(c_p/p) + ln det(s(T) f2(T) Gamma_sb^{-1})
// + ln s(T), split into the parts the slack ledger's static table names (each in nats,
// evaluated in quad and rounded): covering = n + N ln(c_p/p), union_T = 2(N+1) ln(T+1),
// delta = (N+1) ln(c/delta), moment_growth = N ln f2(T), log_det_Gamma_inv =
// -ln det Gamma_sb. e(T)^2 = c_err^2 sigma2 L / (p^2 T lambda_min) (before the ledger's
// envelope_scale). Domain as E.
struct EBracketParts {
  double covering = 0, union_T = 0, delta = 0, moment_growth = 0, log_det_Gamma_inv = 0;
  double total = 0;  // L itself, rounded once from quad
  double Sum() const { return total; }
};
EBracketParts EBracket(double T, FailureProbability delta, const EstimationInputs& in);

// The right-hand side of the condition of def:T_0 at T:
//   (c_T k/p^2) ( 2N ln(c_p/p) + ln det(s(T) f2(T) Gamma_sb^{-1}) + ln s(T) ).
double T0ConditionRhs(double T, FailureProbability delta, const EstimationInputs& in);

// T_0(delta, x0) of def:T_0: the smallest integer T_0' >= 1 such that
// T >= T0ConditionRhs(T) for EVERY integer T >= T_0'. Exact (see the top of
// this file; the last-crossing argument is in estim_bound_all_time.cc). Throws
// NumericalError (best value: the count as double) if it exceeds 2^64 - 1.
std::uint64_t T0(double delta, const EstimationInputs& in);
std::uint64_t T0(FailureProbability delta, const EstimationInputs& in);
ExactCount T0Count(FailureProbability delta, const EstimationInputs& in);

// The smallest integer j >= 1 such that e(stride * i, delta, x0) <= eps for
// every integer i >= j. stride = 1 gives the time T' of
// eqn:lemma-bound-time-stable-17; stride = kappa gives the second condition of
// def:tau_0'. eps > 0, stride >= 1. Exact like T0.
ExactCount AccuracyBlocksCount(double eps, FailureProbability delta, int stride,
                               const EstimationInputs& in);
// stride = 1, as uint64 (throws NumericalError beyond 2^64 - 1).
std::uint64_t AccuracyTime(double eps, double delta, const EstimationInputs& in);

// The same counts with every decision taken in quad precision: the reference the
// fast path of T0Count / AccuracyBlocksCount (double first, quad only near a
// threshold; estim_bound_all_time.cc) must match bit for bit. For tests.
namespace detail {
ExactCount T0CountQuad(FailureProbability delta, const EstimationInputs& in);
ExactCount AccuracyBlocksCountQuad(double eps, FailureProbability delta, int stride,
                                   const EstimationInputs& in);
// How many decisions of the fast path this thread has taken in quad so far.
std::uint64_t QuadFallbackDecisions();
}  // namespace detail

// lambda_min, lambda_max and ln det of Gamma_sb as used above (validates in).
struct GammaSpectrum {
  double lambda_min = 0.0;
  double lambda_max = 0.0;
  double log_det = 0.0;
};
GammaSpectrum GammaSbSpectrum(const EstimationInputs& in);

}  // namespace boundcheck::bounds
