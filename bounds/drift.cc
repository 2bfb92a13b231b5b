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
  // The ledger's hooks (bounds/counterfactual.h): absent in every paper evaluation.
  const DriftHooks& h = in.hooks;
  if (h.nominal_drift) {
    RequireFinitePositive(function, "hooks.nominal_drift", *h.nominal_drift, kParamLabel);
  }
  for (double t : h.noise_terms) {
    RequireFiniteNonnegative(function, "hooks.noise_terms[i]", t, kParamLabel);
  }
  if (h.growth_exponent) {
    RequireFiniteNonnegative(function, "hooks.growth_exponent", *h.growth_exponent,
                             "eqn:theorem-stability-final-5");
  }
  if (h.growth_initial) {
    RequireFiniteNonnegative(function, "hooks.growth_initial", *h.growth_initial,
                             "eqn:theorem-stability-final-5");
  }
  if (h.control_error) h.control_error->Domain();  // validates the curve
}

// x - M_Vbar - M_Wbar (or x minus each hooked noise term, in order).
double SubtractNoise(const DriftInputs& in, double x) {
  if (in.hooks.noise_terms.empty()) return x - in.M_Vbar - in.M_Wbar;
  for (double t : in.hooks.noise_terms) x = x - t;
  return x;
}

// x + M_Vbar + M_Wbar (or plus each hooked noise term, in order).
double AddNoise(const DriftInputs& in, double x) {
  if (in.hooks.noise_terms.empty()) return x + in.M_Vbar + in.M_Wbar;
  for (double t : in.hooks.noise_terms) x = x + t;
  return x;
}

// The upper end of the eps range of lemma:stability-deterministic-param: m_q, or the
// domain of a hooked control-error curve.
double ControlErrorDomain(const DriftInputs& in) {
  return in.hooks.control_error ? in.hooks.control_error->Domain() : in.m_q;
}

void RequireEpsilonInLemmaRange(const char* function, const char* label, const DriftInputs& in,
                                double eps) {
  RequireInInterval(function, "epsilon", eps, {0.0, ControlErrorDomain(in)}, label);
}

// The eps-dependent part ||R_*|| M_q D eps shared by lambda and beta (or ||R_*|| Delta(eps)
// with a hooked curve; its linear form keeps this operation order).
double ControlErrorExponent(const DriftInputs& in, double eps) {
  if (const auto& c = in.hooks.control_error) {
    if (c->eps_grid.empty()) return in.norm_R * c->slope * in.D * eps;
    return in.norm_R * c->At(eps);
  }
  return in.norm_R * in.M_q * in.D * eps;
}

}  // namespace

double LogLambda(const DriftInputs& in, double eps) {
  Validate("LogLambda", in);
  RequireEpsilonInLemmaRange("LogLambda", "def:lambda", in, eps);
  return ControlErrorExponent(in, eps) - LargeSatLevelMargin(in);
}

double LogBeta(const DriftInputs& in, double eps) {
  Validate("LogBeta", in);
  RequireEpsilonInLemmaRange("LogBeta", "def:beta", in, eps);
  return AddNoise(in, ControlErrorExponent(in, eps));
}

double Lambda(const DriftInputs& in, double eps) { return std::exp(LogLambda(in, eps)); }

double Beta(const DriftInputs& in, double eps) { return std::exp(LogBeta(in, eps)); }

double LargeSatLevelMargin(const DriftInputs& in) {
  Validate("LargeSatLevelMargin", in);
  return SubtractNoise(in, in.hooks.nominal_drift ? *in.hooks.nominal_drift
                                                    : in.D / in.norm_R_pinv);
}

double EpsilonMax(const DriftInputs& in) {
  Validate("EpsilonMax", in);
  // ln lambda(eps) < 0  <=>  eps < margin / (||R_*|| M_q D); the lemma also needs eps <= m_q.
  const double margin = LargeSatLevelMargin(in);
  if (const auto& c = in.hooks.control_error) {
    if (c->eps_grid.empty()) return std::min(c->domain, margin / (in.norm_R * c->slope * in.D));
    // ||R_*|| Delta(eps) < margin: Delta is non-decreasing and piecewise linear, so the
    // set is [0, e) with e where the curve first reaches margin/||R_*||, or the domain.
    const double target = margin / in.norm_R;
    if (!(margin > 0.0)) return margin;
    for (std::size_t i = 0; i + 1 < c->eps_grid.size(); ++i) {
      if (c->delta[i + 1] >= target) {
        if (c->delta[i] >= target) return c->eps_grid[i];
        const double w = (target - c->delta[i]) / (c->delta[i + 1] - c->delta[i]);
        return c->eps_grid[i] + w * (c->eps_grid[i + 1] - c->eps_grid[i]);
      }
    }
    return c->Domain();
  }
  return std::min(in.m_q, margin / (in.norm_R * in.M_q * in.D));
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
  if (in.hooks.growth_exponent) return *in.hooks.growth_exponent;
  return AddNoise(in, in.norm_R * in.D);
}

double ControlErrorCurve::Domain() const {
  constexpr const char* kLabel = "lemma:control-error-simplified";
  if (eps_grid.empty()) {
    RequireFinitePositive("ControlErrorCurve", "slope", slope, kLabel);
    RequireFinitePositive("ControlErrorCurve", "domain", domain, kLabel);
    return domain;
  }
  if (eps_grid.size() < 2 || delta.size() != eps_grid.size()) {
    RejectArguments("ControlErrorCurve",
                    fmt::format("eps_grid has {} points and delta {}, but they must have the same "
                                "number, at least 2",
                                eps_grid.size(), delta.size()),
                    kLabel);
  }
  if (eps_grid[0] != 0.0) RejectValue("ControlErrorCurve", "eps_grid[0]", eps_grid[0], "0", kLabel);
  RequireFiniteNonnegative("ControlErrorCurve", "delta[0]", delta[0], kLabel);
  for (std::size_t i = 1; i < eps_grid.size(); ++i) {
    if (!(std::isfinite(eps_grid[i]) && eps_grid[i] > eps_grid[i - 1])) {
      RejectValue("ControlErrorCurve", fmt::format("eps_grid[{}]", i), eps_grid[i],
                  fmt::format("finite and > eps_grid[{}] = {}", i - 1, eps_grid[i - 1]), kLabel);
    }
    if (!(std::isfinite(delta[i]) && delta[i] >= delta[i - 1])) {
      RejectValue("ControlErrorCurve", fmt::format("delta[{}]", i), delta[i],
                  fmt::format("finite and >= delta[{}] = {} (monotone)", i - 1, delta[i - 1]),
                  kLabel);
    }
  }
  return eps_grid.back();
}

double ControlErrorCurve::At(double eps) const {
  const double dom = Domain();
  RequireInInterval("ControlErrorCurve", "epsilon", eps, {0.0, dom}, "lemma:control-error-simplified");
  if (eps_grid.empty()) {
    RejectArguments("ControlErrorCurve::At",
                    "the curve is in linear form (Delta = slope D eps needs D); At needs the "
                    "piecewise-linear form",
                    "lemma:control-error-simplified");
  }
  std::size_t i = 1;
  while (i + 1 < eps_grid.size() && eps_grid[i] < eps) ++i;
  const double w = (eps - eps_grid[i - 1]) / (eps_grid[i] - eps_grid[i - 1]);
  return delta[i - 1] + w * (delta[i] - delta[i - 1]);
}

}  // namespace boundcheck::bounds
