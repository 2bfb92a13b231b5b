#pragma once
// prop:estim-bound at one time T, as the proof of prop:estim-bound-all-time applies
// it (eqn:prop-estim-bound-all-time-12), in double precision: the threshold p(T, delta')
// and the sample-size condition, with ERRATA E4 applied (sigma^2 = the sub-Gaussian
// proxy in.sigma2, where the proof writes lambda_min(Sigma_W)). bounds/estim_bound_all_time.h
// has the all-time e(T, delta) and T_0 in quad precision; this file is what the
// checks of prop:estim-bound and prop:estim-bound-all-time evaluate at every step.

#include <cstdint>

#include "bounds/estim_bound_all_time.h"

namespace boundcheck::bounds {

// The spectrum-dependent parts of p(T, delta') and of the sample-size condition,
// computed once for one EstimationInputs (N = n + m; C_1(T) = f2(T) = a T^2 + b of
// bounds/estim_bound_all_time.h). Throws InputError for invalid inputs (GammaSbSpectrum).
class EstimBoundTerms {
 public:
  explicit EstimBoundTerms(const EstimationInputs& in);

  // p(T, delta') =
  //   (c_err sqrt(sigma2)/p) sqrt( (T lambda_min(Gamma))^{-1} ( n + N ln(c_p/p)
  //       + N ln(C_1(T)/delta') - ln det Gamma + ln(1/delta') ) ),
  // C_1(T) = 4|x0|^2 + 2(D^2 + tr Sigma_V) + 4(||B||^2 (D^2 + tr Sigma_V) + tr Sigma_W) T^2
  //          + lambda_max(Gamma);  L = ln(1/delta'). No argument checks (hot loop).
  double P(double T, double L) const;
  // (c_T k/p^2)(ln(1/delta') + 2N ln(c_p/p) + N ln(C_1(T)/delta') - ln det Gamma).
  double ConditionRhs(double T, double L) const;
  // e(T, delta) = p(T, delta/(c (T+1)^2)), c = 3(pi^2/6 - 1) (prop:estim-bound-all-time).
  double AllTimeE(double T, double log_inv_delta) const;

 private:
  int n_ = 0, N_ = 0;
  double lambda_min_ = 0, log_det_ = 0;
  double a_ = 0, b_ = 0;  // C_1(T) = a T^2 + b
  double log_cp_over_p_ = 0;
  double noise_factor_ = 0;    // (c_err sqrt(sigma2)/p)^2
  double burn_in_factor_ = 0;  // c_T k / p^2
};

// c = 3(pi^2/6 - 1), the union-bound constant of prop:estim-bound-all-time, in double.
double UnionBoundConstantDouble();

// p(T, delta', x0) above; T >= 1, log_inv_delta_prime = ln(1/delta') > 0 (InputError).
// Identity (tested): p(T, delta/(c (T+1)^2)) = e(T, delta).
double EstimBoundP(double T, double log_inv_delta_prime, const EstimationInputs& in);

// The right side of the sample-size condition of prop:estim-bound at delta'.
double EstimBoundConditionRhs(double T, double log_inv_delta_prime, const EstimationInputs& in);

// The smallest integer T >= 1 with T >= EstimBoundConditionRhs(T) (fixed-point
// iteration T <- ceil(rhs(T)) from T = 1, which increases to it because rhs is
// increasing in T). Beyond it the condition holds for every larger T, since
// rhs'(T) <= 2N c_T k/(p^2 T) < 1 there (tested). In double precision: a tie
// within rounding may move it by one. Throws NumericalError when it exceeds 9e18
// or does not settle in kRequiredTMaxIterations steps.
std::int64_t EstimBoundRequiredT(double log_inv_delta_prime, const EstimationInputs& in);

}  // namespace boundcheck::bounds
