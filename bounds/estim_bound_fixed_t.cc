#include "bounds/estim_bound_fixed_t.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

// The fixed-point iteration for the required T increases monotonically; it settles
// in a few dozen steps for every plant seen, far below this cap.
constexpr int kRequiredTMaxIterations = 10000;
// Beyond this T the required sample size is not representable as int64 steps.
constexpr double kRequiredTLimit = 9.0e18;

void RequireArgs(const char* function, double T, double log_inv_delta_prime) {
  RequireFiniteAtLeast(function, "T", T, 1.0, "prop:estim-bound");
  RequireFinitePositive(function, "ln(1/delta')", log_inv_delta_prime, "prop:estim-bound");
}

}  // namespace

double UnionBoundConstantDouble() { return 3.0 * (M_PI * M_PI / 6.0 - 1.0); }

EstimBoundTerms::EstimBoundTerms(const EstimationInputs& in) {
  const GammaSpectrum g = GammaSbSpectrum(in);  // validates `in`
  n_ = in.n;
  N_ = in.n + in.m;
  lambda_min_ = g.lambda_min;
  log_det_ = g.log_det;
  const double u2 = in.D * in.D + in.tr_Sigma_V;
  a_ = 4.0 * (in.norm_B * in.norm_B * u2 + in.tr_Sigma_W);
  b_ = 4.0 * in.norm_x0 * in.norm_x0 + 2.0 * u2 + g.lambda_max;
  log_cp_over_p_ = std::log(in.constants.c_p / in.p);
  noise_factor_ = std::pow(in.constants.c_err * std::sqrt(in.sigma2) / in.p, 2);
  burn_in_factor_ = in.constants.c_T * in.k / (in.p * in.p);
}

double EstimBoundTerms::P(double T, double L) const {
  const double log_c1 = std::log(a_ * T * T + b_);
  const double bracket = n_ + N_ * log_cp_over_p_ + N_ * (log_c1 + L) - log_det_ + L;
  return std::sqrt(noise_factor_ * bracket / (T * lambda_min_));
}

double EstimBoundTerms::ConditionRhs(double T, double L) const {
  const double log_c1 = std::log(a_ * T * T + b_);
  return burn_in_factor_ * (L + 2.0 * N_ * log_cp_over_p_ + N_ * (log_c1 + L) - log_det_);
}

double EstimBoundTerms::AllTimeE(double T, double log_inv_delta) const {
  return P(T, log_inv_delta + std::log(UnionBoundConstantDouble()) + 2.0 * std::log1p(T));
}

double EstimBoundP(double T, double log_inv_delta_prime, const EstimationInputs& in) {
  RequireArgs("EstimBoundP", T, log_inv_delta_prime);
  return EstimBoundTerms(in).P(T, log_inv_delta_prime);
}

double EstimBoundConditionRhs(double T, double log_inv_delta_prime, const EstimationInputs& in) {
  RequireArgs("EstimBoundConditionRhs", T, log_inv_delta_prime);
  return EstimBoundTerms(in).ConditionRhs(T, log_inv_delta_prime);
}

std::int64_t EstimBoundRequiredT(double log_inv_delta_prime, const EstimationInputs& in) {
  RequireArgs("EstimBoundRequiredT", 1.0, log_inv_delta_prime);
  const EstimBoundTerms t(in);
  double T = 1.0;
  for (int iter = 0; iter < kRequiredTMaxIterations; ++iter) {
    const double next = std::max(1.0, std::ceil(t.ConditionRhs(T, log_inv_delta_prime)));
    if (!(next < kRequiredTLimit)) {
      throw NumericalError("EstimBoundRequiredT: the required T exceeds 9e18 (prop:estim-bound)",
                           next);
    }
    if (next <= T) return static_cast<std::int64_t>(T);
    T = next;
  }
  throw NumericalError("EstimBoundRequiredT: the fixed-point iteration did not settle", T);
}

}  // namespace boundcheck::bounds
