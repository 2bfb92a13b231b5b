#include "bounds/drift.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

constexpr const char* kParamLabel = "lemma:stability-deterministic-param";

void Validate(const char* function, const DriftInputs& in) {
  RequireFinitePositive(function, "norm_R", in.norm_R, kParamLabel);
  RequireFinitePositive(function, "norm_R_pinv", in.norm_R_pinv, kParamLabel);
  RequireFinitePositive(function, "M_q", in.M_q, kParamLabel);
  RequireFinitePositive(function, "m_q", in.m_q, kParamLabel);
  RequireFinitePositive(function, "D", in.D, kParamLabel);
  RequireFiniteNonnegative(function, "M_Vbar", in.M_Vbar, kParamLabel);
  RequireFiniteNonnegative(function, "M_Wbar", in.M_Wbar, kParamLabel);
}

void RequireEpsilonInLemmaRange(const char* function, const char* label, const DriftInputs& in,
                                double eps) {
  RequireInInterval(function, "epsilon", eps, {0.0, in.m_q}, label);
}

// The eps-dependent part ||R_*|| M_q D eps shared by lambda and beta.
double ControlErrorExponent(const DriftInputs& in, double eps) {
  return in.norm_R * in.M_q * in.D * eps;
}

}  // namespace

double LogLambda(const DriftInputs& in, double eps) {
  Validate("LogLambda", in);
  RequireEpsilonInLemmaRange("LogLambda", "def:lambda", in, eps);
  return ControlErrorExponent(in, eps) - Assumption3Margin(in);
}

double LogBeta(const DriftInputs& in, double eps) {
  Validate("LogBeta", in);
  RequireEpsilonInLemmaRange("LogBeta", "def:beta", in, eps);
  return ControlErrorExponent(in, eps) + in.M_Vbar + in.M_Wbar;
}

double Lambda(const DriftInputs& in, double eps) { return std::exp(LogLambda(in, eps)); }

double Beta(const DriftInputs& in, double eps) { return std::exp(LogBeta(in, eps)); }

double Assumption3Margin(const DriftInputs& in) {
  Validate("Assumption3Margin", in);
  return in.D / in.norm_R_pinv - in.M_Vbar - in.M_Wbar;
}

double EpsilonMax(const DriftInputs& in) {
  Validate("EpsilonMax", in);
  // ln lambda(eps) < 0  <=>  eps < margin / (||R_*|| M_q D); the lemma also needs eps <= m_q.
  return std::min(in.m_q, Assumption3Margin(in) / (in.norm_R * in.M_q * in.D));
}

double LogN3(const DriftInputs& in, double eps) {
  Validate("LogN3", in);
  RequireEpsilonInLemmaRange("LogN3", "theorem:simplified-bound-v3", in, eps);
  const double log_lambda = LogLambda(in, eps);
  if (!(log_lambda < 0.0)) {
    RejectValue("LogN3", "epsilon", eps,
                fmt::format("< {}, where lambda(epsilon) < 1 (here lambda = exp({}))",
                            EpsilonMax(in), log_lambda),
                "theorem:stability-bound-all-epsilon");
  }
  // 1 - lambda = -expm1(ln lambda): no cancellation when lambda is close to 1.
  return LogBeta(in, eps) - std::log(-std::expm1(log_lambda));
}

double WorstCaseGrowthExponent(const DriftInputs& in) {
  Validate("WorstCaseGrowthExponent", in);
  return in.norm_R * in.D + in.M_Vbar + in.M_Wbar;
}

}  // namespace boundcheck::bounds
