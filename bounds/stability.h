#pragma once
// The stability quantities of theorem:stability-bound-all-epsilon (tau_0', K,
// the bound eqn:cor-stability-bound-all-epsilon-main-bound and its limit),
// the constants L_1..L_5 of lemma:bound-time-stable and N_1, N_2, N_3 of
// theorem:simplified-bound-v3, and two design queries over epsilon.
//
// Overflowing quantities are logarithms (log_K ~ 1e12..1e17 in realistic
// cases). Integers (tau_0') are exact; see estim_bound_all_time.h for what "exact" means
// and for the precision used.
//
// Consistency: functions taking both DriftInputs and EstimationInputs require
// drift.D == estim.D (the same saturation level), and those taking norm_x0
// require norm_x0 == estim.norm_x0; otherwise InputError.

#include <cstdint>

#include "bounds/drift.h"
#include "bounds/estim_bound_all_time.h"

namespace boundcheck::bounds {

// ---------------------------------------------------------------- tau_0' ---

// tau_0'(eps, delta, x0) of def:tau_0':
//   min{ tau in N, tau >= 1 : kappa tau >= T_0(delta, x0) and
//        e(kappa i, delta, x0) <= eps for all integers i >= tau }
// = max( ceil(T_0/kappa), AccuracyBlocksCount(eps, delta, kappa) ), because the
// second condition's set of valid tau is upward closed (estim_bound_all_time.cc proves
// the last crossing). eps > 0, 1 <= kappa <= n (assump:reachable).
// The count form is exact when fits_uint64 (and T_0 fits, always in practice);
// beyond 2^64 - 1 only `approx` is set. Tau0Prime throws NumericalError (best
// value: the count as double) there.
ExactCount Tau0PrimeCount(double eps, FailureProbability delta, int kappa,
                          const EstimationInputs& in);
std::uint64_t Tau0Prime(double eps, double delta, int kappa, const EstimationInputs& in);
std::uint64_t Tau0Prime(double eps, FailureProbability delta, int kappa,
                        const EstimationInputs& in);
// tau_0'(eps, delta/2, x0): the one theorem:stability-bound-all-epsilon uses.
std::uint64_t Tau0PrimeAtHalfDelta(double eps, double delta, int kappa,
                                   const EstimationInputs& in);

// --------------------------------------------------------------------- K ---

// ln K(eps, delta, x0) = |x0| + tau_0'(eps, delta, x0) (||R_*|| D + M_Vbar + M_Wbar
//                        - ln lambda(eps))   (theorem:stability-bound-all-epsilon;
// ERRATA E6: the lambda^{-1} inside K is lambda(eps)^{-1}). eps in (0, m_q].
// |x0| and the growth exponent are drift.hooks' when hooked (the slack ledger).
// Never overflows (tau_0' beyond 2^64 enters as a double).
double LogK(double eps, double delta, int kappa, double norm_x0, const DriftInputs& drift,
            const EstimationInputs& estim);
double LogK(double eps, FailureProbability delta, int kappa, double norm_x0,
            const DriftInputs& drift, const EstimationInputs& estim);
// ln K(eps, delta/2, x0): the K of eqn:cor-stability-bound-all-epsilon-main-bound.
double LogKAtHalfDelta(double eps, double delta, int kappa, double norm_x0,
                       const DriftInputs& drift, const EstimationInputs& estim);

// ------------------------------------------------------- the theorem bound ---

// eqn:cor-stability-bound-all-epsilon-main-bound from its parts:
//   ln(2/delta) + ln( K lambda^tau + N3 ) = log_2_over_delta
//       + LogSumExp(log_K + tau log_lambda, log_N3).
// tau >= 0 (a double: 1e30 is fine), log_lambda < 0, any finite log_K (1e300 is fine).
double LogTheoremBoundFromParts(double tau, double log_2_over_delta, double log_K,
                                double log_lambda, double log_N3);

// The parts of theorem:stability-bound-all-epsilon for one (eps, delta).
struct StabilityBoundParts {
  double epsilon = 0.0;
  double log_2_over_delta = 0.0;  // ln(2/delta)
  ExactCount tau0_prime;          // tau_0'(eps, delta/2, x0)
  double log_K = 0.0;             // ln K(eps, delta/2, x0)
  double log_lambda = 0.0;        // ln lambda(eps) < 0
  double log_N3 = 0.0;            // ln(beta(eps) / (1 - lambda(eps)))
  // The bound at block tau >= 0.
  double At(double tau) const;
  // Its limit tau -> oo: ln(2/delta) + ln N3.
  double Limit() const;
  // Its supremum over tau >= 0, attained at tau = 0 since lambda < 1:
  // ln(2/delta) + ln(K + N3).
  double Sup() const;
  // The first informative block time (the slack ledger's tau_informative): the least
  // real tau >= 0 with At(t) <= Limit() + 1 for every t >= tau,
  //   max(0, (ln K - ln N3 - ln(e - 1)) / |ln lambda|)   (At is decreasing).
  double InformativeTime() const;
};

// Case 2 of the proof of theorem:stability-bound-all-epsilon (eqn:combined-main-result-2 with
// gamma = delta/2, eqn:theorem-stability-final-5): ln(2/delta) + |x0| + G tau, G =
// WorstCaseGrowthExponent(drift) (|x0| and G as hooked: DriftHooks). Valid for every tau;
// the slack ledger's min-of-cases assembly takes the smaller of it and At(tau).
double LogWorstCaseGrowthBound(double tau, double log_2_over_delta, const DriftInputs& drift,
                               double norm_x0);

// Requires eps in (0, EpsilonMax(drift)) (so Assumption 4, assump:large-sat-level, must hold) and
// delta in (0, 1); throws InputError otherwise.
StabilityBoundParts TheoremBoundParts(double eps, FailureProbability delta, int kappa,
                                      const DriftInputs& drift, const EstimationInputs& estim);

// ln(2/delta) + ln(K(eps, delta/2, x0) lambda(eps)^tau + beta/(1 - lambda))
// (eqn:cor-stability-bound-all-epsilon-main-bound): |Xbar_tau| is below this
// with probability >= 1 - delta, for each fixed tau >= 0 (ERRATA F14).
double LogTheoremBound(double tau, double eps, double delta, int kappa, const DriftInputs& drift,
                       const EstimationInputs& estim);

// ln(2/delta) + ln N3(eps): the limit of LogTheoremBound as tau -> oo.
// eps in (0, EpsilonMax), delta in (0, 1).
double BoundLimit(double eps, double delta, const DriftInputs& drift);

// -------------------------------------------------- lemma:bound-time-stable ---

// Which form of lemma:bound-time-stable's constants to compute.
//   kPrinted:   as printed: eqn:lemma-bound-time-stable-16/-17 with f_4, f_5,
//               L_4 without ln det Gamma_sb^{-1}, no integer rounding.
//   kCorrected: ERRATA E5 (2 f_4, 2 f_5), F2 (L_4 gets + ln det Gamma_sb^{-1}),
//               F3 (integer ceilings; absorbed by the "+ 1" in L_2 below).
enum class ErrataForm { kPrinted, kCorrected };

// The constants of the proof of lemma:bound-time-stable for one eps, with
// N = n + m, c = 3(pi^2/6 - 1), f_1(delta) = c/delta, lambda_min = lambda_min(Gamma_sb):
//   K1 = c_T k/p^2             K2 = 2N ln(c_p/p)         K3 = K1 (4N + 2)
//   K4 = c_err sqrt(sigma2)/p  K5 = n + N ln(c_p/p)      K6 = Ke (4N + 2)
//   Ke = K4^2 / (eps^2 lambda_min)   (the factor in front of f_5 and K6)
//   f3 = 4|x0|^2 + 2(D^2 + tr Sigma_V) + 4(||B||^2 (D^2 + tr Sigma_V) + tr Sigma_W)
//        + lambda_max(Gamma_sb)
//   f4(delta) = K1 ((N+1) ln f_1 + K2 + N ln f3 + ln det Gamma^{-1})
//   f5(delta) = Ke (K5 + (N+1) ln f_1 + N ln f3 + ln det Gamma^{-1})
//   L3 = max(2K3 ln(2K3) - 2K3 + 1, 2K6 ln(2K6) - 2K6 + 1)
//   L5 = max(K1, Ke) (N + 1)
//   L4 = max(K1, Ke) ((N+1) ln c + N ln f3 + max(K5, K2) [+ ln det Gamma^{-1}: F2])
//   printed:   L2 = (L3 + L4)/kappa,       L1 = L5/kappa
//   corrected: L2 = (L3 + 2 L4)/kappa + 1, L1 = 2 L5/kappa
// The corrected chain: T_0 <= ceil(B0), T' <= ceil(Be) with
// B0 = 2K3 ln(2K3) - 2K3 + 1 + 2 f4, Be = the same with K6, f5; then
// tau_0' <= max(1, ceil(max(B0, Be)/kappa)) < max(B0, Be)/kappa + 1
//        <= (L3 + 2 max(f4, f5))/kappa + 1 <= L2 + L1 ln(1/delta),
// the last step using max(K1 X1, Ke X2) <= max(K1, Ke) max(X1, X2), valid
// because both brackets X are > 0 (ln f_1 > 0, K2 >= 0, N ln f3 >= ln det Gamma).
struct BoundTimeConstants {
  ErrataForm form = ErrataForm::kCorrected;
  int kappa = 0;
  int N = 0;
  double K1 = 0, K2 = 0, K3 = 0, K4 = 0, K5 = 0, K6 = 0, Ke = 0;
  double log_c = 0;              // ln c, c = 3(pi^2/6 - 1); ln f_1(delta) = ln c + ln(1/delta)
  double f3 = 0;
  double log_det_Gamma_inv = 0;  // ln det Gamma_sb^{-1}
  double L1 = 0, L2 = 0, L3 = 0, L4 = 0, L5 = 0;

  double F4(double log_inv_delta) const;
  double F5(double log_inv_delta) const;
  // Upper bound on T_0(delta): printed eqn:lemma-bound-time-stable-16
  // (2K3 ln(2K3) - 2K3 + 1 + f4), or corrected max(1, ceil(... + 2 f4)).
  double T0Bound(double log_inv_delta) const;
  // Upper bound on min{T : e(t) <= eps for all t >= T}: eqn:lemma-bound-time-stable-17
  // printed (... + f5) or corrected (max(1, ceil(... + 2 f5))).
  double AccuracyTimeBound(double log_inv_delta) const;
  // printed: max(T0Bound, AccuracyTimeBound)/kappa (eqn:lemma-bound-time-stable-18);
  // corrected: max(1, ceil(max(B0, Be)/kappa)) (F3).
  double Tau0PrimeChainBound(double log_inv_delta) const;
  // The lemma's conclusion L2 + L1 ln(1/delta).
  double Tau0PrimeBound(double log_inv_delta) const;
};

// eps > 0, 1 <= kappa <= n. Throws InputError for invalid inputs.
BoundTimeConstants BoundTimeStableConstants(double eps, int kappa, const EstimationInputs& in,
                                            ErrataForm form = ErrataForm::kCorrected);

// Both sides of lemma:bound-time-stable's conclusion tau_0'(eps, delta) <= L2 + L1 ln(1/delta).
struct BoundTimeStableCheck {
  ExactCount tau0_prime;  // the left side, exact
  double bound = 0.0;     // the right side
  bool holds = false;     // decided exactly when tau0_prime fits uint64
};
BoundTimeStableCheck CheckBoundTimeStable(double eps, FailureProbability delta, int kappa,
                                          const EstimationInputs& in,
                                          ErrataForm form = ErrataForm::kCorrected);

// ------------------------------------------- theorem:simplified-bound-v3 ---

// The constants of the proof of theorem:simplified-bound-v3 for one eps:
//   lambda_o = lambda(eps), N3 = beta/(1 - lambda),
//   N1 = (||R_*|| D + M_Vbar + M_Wbar - ln lambda(eps)) L1,
//   ln N2(x0) = |x0| + (||R_*|| D + M_Vbar + M_Wbar - ln lambda(eps)) L2,
// so that ln K(eps, delta/2, x0) <= ln N2 + N1 ln(2/delta) whenever
// tau_0'(eps, delta/2) <= L2 + L1 ln(2/delta) (true for the corrected form).
struct SimplifiedBoundConstants {
  ErrataForm form = ErrataForm::kCorrected;
  double epsilon = 0.0;
  double log_lambda = 0.0;
  double N1 = 0.0;
  double log_N2 = 0.0;
  double log_N3 = 0.0;
  // eqn:theorem-simplified-bound: ln(N2 (2/delta)^N1 lambda^tau + N3) + ln(2/delta).
  double LogBound(double tau, FailureProbability delta) const;
};
// eps in (0, EpsilonMax(drift)), 1 <= kappa <= n.
SimplifiedBoundConstants SimplifiedBound(double eps, int kappa, const DriftInputs& drift,
                                         const EstimationInputs& estim,
                                         ErrataForm form = ErrataForm::kCorrected);

// ------------------------------------------------------- design queries ---

// The eps in (0, EpsilonMax) minimising LogTheoremBound(tau, eps, delta) at one tau >= 0.
// Method: the objective is evaluated exactly (with the integer tau_0'(eps, delta/2));
// eps is parametrised by w = logit(eps / EpsilonMax), which is ln(eps/EpsilonMax)
// for small eps and resolves the approach to EpsilonMax (down to a gap of
// 7e-13 EpsilonMax). A grid of unit steps in w from -40 - ln(1+tau)/2 to 28
// guards against several local minima; Brent's method
// (boost::math::tools::brent_find_minima) then refines the best grid cell.
// tau_0'(eps) is a decreasing step function of eps, so the objective is only
// piecewise smooth; but a step of tau_0' changes ln K by one block's exponent
// (~ 1e-12 of ln K in realistic cases), far below Brent's tolerance, so the
// steps cannot trap it. When the infimum is approached as eps -> EpsilonMax
// (typical at tau = 0: ln K decreases in eps), the upper end of the range is
// returned. Throws InputError if EpsilonMax <= 0 (Assumption 4, assump:large-sat-level, fails).
double EpsilonMinimisingBoundAt(double tau, double delta, int kappa, const DriftInputs& drift,
                                const EstimationInputs& estim);

// The eps minimising the supremum over tau >= 0 of the bound, which is its value
// at tau = 0 (lambda < 1): ln(2/delta) + ln(K(eps, delta/2) + N3(eps)).
// Same method as EpsilonMinimisingBoundAt(0, ...).
double EpsilonMinimisingSupBound(double delta, int kappa, const DriftInputs& drift,
                                 const EstimationInputs& estim);

// prop:stability-random-varying-param with constant h and tau_0 = 0 from a
// deterministic x0 (E e^{|Xbar_0|} = e^{|x0|}):
//   ln(1/gamma) + ln( e^{|x0|} lambda^tau + beta sum_{k=0}^{tau-1} lambda^k ),
// in logs (log_lambda = ln lambda(h), log_beta = ln beta(h); any sign of
// log_lambda). tau >= 0, else InputError.
double FrozenStabilityBound(double tau, double log_inv_gamma, double norm_x0, double log_lambda,
                            double log_beta);

}  // namespace boundcheck::bounds
