#include "bounds/stability.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <boost/math/constants/constants.hpp>
#include <boost/math/tools/minima.hpp>
#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/numerics.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

constexpr double kUint64Max = 18446744073709551615.0;  // rounds to 2^64

void RequireKappa(const char* function, const char* label, int kappa, const EstimationInputs& in) {
  if (!(kappa >= 1 && kappa <= in.n)) {
    RejectValue(function, "kappa", kappa, fmt::format("in [1, n] = [1, {}]", in.n), label);
  }
}

void RequireConsistent(const char* function, const char* label, const DriftInputs& drift,
                       const EstimationInputs& estim) {
  if (drift.D != estim.D) {
    RejectArguments(
        function,
        fmt::format("drift.D is {}, but estim.D is {}; they must agree", drift.D, estim.D), label);
  }
}

void RequireAdmissibleEpsilon(const char* function, const DriftInputs& drift, double eps) {
  const double eps_max = EpsilonMax(drift);
  if (!(eps > 0.0 && eps < eps_max)) {
    RejectValue(function, "epsilon", eps, fmt::format("in (0, {})", eps_max),
                fmt::format("theorem:stability-bound-all-epsilon; assump:large-sat-level margin {}",
                            LargeSatLevelMargin(drift)));
  }
}

void RequireTau(const char* function, double tau) {
  RequireFiniteNonnegative(function, "tau", tau, "eqn:cor-stability-bound-all-epsilon-main-bound");
}

// ceil(value / kappa) for an exact count (value >= 1).
ExactCount CeilDiv(const ExactCount& count, int kappa) {
  ExactCount out;
  if (count.fits_uint64) {
    const std::uint64_t k = static_cast<std::uint64_t>(kappa);
    out.value = count.value / k + (count.value % k != 0 ? 1 : 0);
    out.fits_uint64 = true;
    out.approx = static_cast<double>(out.value);
  } else {
    // T_0 beyond 2^64 (ln(1/delta) > ~1e14): only the approximation survives.
    out.fits_uint64 = false;
    out.approx = std::ceil(count.approx / kappa);
  }
  return out;
}

ExactCount Max(const ExactCount& x, const ExactCount& y) {
  if (x.fits_uint64 && y.fits_uint64) return x.value >= y.value ? x : y;
  ExactCount out;
  out.fits_uint64 = false;
  out.approx = std::max(x.fits_uint64 ? 0.0 : x.approx, y.fits_uint64 ? 0.0 : y.approx);
  // A count that fits is below 2^64 <= any count that does not.
  return out;
}

// x ln x - x + 1 at x = 2K: the K ln(2K) part of the tangent-line bounds
// (eqn:lemma-bound-time-stable-7 and -14), times 2: 2K ln(2K) - 2K + 1.
double TangentConstant(double K) { return 2.0 * K * std::log(2.0 * K) - 2.0 * K + 1.0; }

double CeilAtLeastOne(double x) { return std::max(1.0, std::ceil(x)); }

// The initial term of the worst-case growth, |x0| (or the ledger's hooked one).
double InitialGrowthTerm(const DriftInputs& drift, double norm_x0) {
  return drift.hooks.growth_initial ? *drift.hooks.growth_initial : norm_x0;
}

}  // namespace

// ---------------------------------------------------------------- tau_0' ---

ExactCount Tau0PrimeCount(double eps, FailureProbability delta, int kappa,
                          const EstimationInputs& in) {
  RequireFinitePositive("Tau0Prime", "epsilon", eps, "def:tau_0'");
  RequireKappa("Tau0Prime", "def:tau_0'", kappa, in);
  // The first condition kappa tau >= T_0 is tau >= ceil(T_0/kappa). The second,
  // "e(kappa i) <= eps for all i >= tau", holds for tau exactly on
  // [AccuracyBlocksCount, oo) (an upward-closed set whose least element the
  // last-crossing search of estim_bound_all_time.cc returns). Their intersection is
  // [max of the two, oo), and tau >= 1 holds since both are >= 1.
  const ExactCount burn_in = CeilDiv(T0Count(delta, in), kappa);
  const ExactCount accuracy = AccuracyBlocksCount(eps, delta, kappa, in);
  return Max(burn_in, accuracy);
}

std::uint64_t Tau0Prime(double eps, FailureProbability delta, int kappa,
                        const EstimationInputs& in) {
  const ExactCount count = Tau0PrimeCount(eps, delta, kappa, in);
  if (!count.fits_uint64) {
    throw NumericalError(fmt::format("Tau0Prime: tau_0' is about {:.6e}, beyond 2^64 - 1; use "
                                     "Tau0PrimeCount (def:tau_0')",
                                     count.approx),
                         count.approx);
  }
  return count.value;
}

std::uint64_t Tau0Prime(double eps, double delta, int kappa, const EstimationInputs& in) {
  return Tau0Prime(eps, FailureProbability::FromDelta(delta), kappa, in);
}

std::uint64_t Tau0PrimeAtHalfDelta(double eps, double delta, int kappa,
                                   const EstimationInputs& in) {
  return Tau0Prime(eps, FailureProbability::FromDelta(delta).Halved(), kappa, in);
}

// --------------------------------------------------------------------- K ---

double LogK(double eps, FailureProbability delta, int kappa, double norm_x0,
            const DriftInputs& drift, const EstimationInputs& estim) {
  RequireConsistent("LogK", "theorem:stability-bound-all-epsilon", drift, estim);
  if (norm_x0 != estim.norm_x0) {
    RejectArguments("LogK",
                    fmt::format("norm_x0 is {}, but estim.norm_x0 is {}; they must agree",
                                norm_x0, estim.norm_x0),
                    "theorem:stability-bound-all-epsilon");
  }
  RequireFinitePositive("LogK", "epsilon", eps, "theorem:stability-bound-all-epsilon");
  // Per-block exponent of K: ||R|| D + M_Vbar + M_Wbar - ln lambda(eps) (E6).
  const double per_block = WorstCaseGrowthExponent(drift) - LogLambda(drift, eps);
  const ExactCount tau = Tau0PrimeCount(eps, delta, kappa, estim);
  return InitialGrowthTerm(drift, norm_x0) + tau.approx * per_block;
}

double LogK(double eps, double delta, int kappa, double norm_x0, const DriftInputs& drift,
            const EstimationInputs& estim) {
  return LogK(eps, FailureProbability::FromDelta(delta), kappa, norm_x0, drift, estim);
}

double LogKAtHalfDelta(double eps, double delta, int kappa, double norm_x0,
                       const DriftInputs& drift, const EstimationInputs& estim) {
  return LogK(eps, FailureProbability::FromDelta(delta).Halved(), kappa, norm_x0, drift, estim);
}

// ------------------------------------------------------- the theorem bound ---

double LogTheoremBoundFromParts(double tau, double log_2_over_delta, double log_K,
                                double log_lambda, double log_N3) {
  RequireTau("LogTheoremBoundFromParts", tau);
  if (!(log_lambda < 0.0)) {
    RejectValue("LogTheoremBoundFromParts", "ln lambda", log_lambda, "< 0",
                "theorem:stability-bound-all-epsilon");
  }
  // ln(K lambda^tau) = ln K + tau ln lambda: finite for tau up to ~1e300.
  return log_2_over_delta + LogSumExp(log_K + tau * log_lambda, log_N3);
}

double StabilityBoundParts::At(double tau) const {
  return LogTheoremBoundFromParts(tau, log_2_over_delta, log_K, log_lambda, log_N3);
}

double StabilityBoundParts::Limit() const { return log_2_over_delta + log_N3; }

double StabilityBoundParts::Sup() const { return At(0.0); }

double StabilityBoundParts::InformativeTime() const {
  // At is decreasing in tau; At(tau) <= Limit() + 1  <=>  ln(K lambda^tau + N3) <= ln N3 + 1
  //   <=>  ln K + tau ln lambda <= ln N3 + ln(e - 1).
  const double log_e_minus_1 = std::log(std::expm1(1.0));
  const double tau = (log_K - log_N3 - log_e_minus_1) / -log_lambda;
  return std::max(0.0, tau);
}

double LogWorstCaseGrowthBound(double tau, double log_2_over_delta, const DriftInputs& drift,
                               double norm_x0) {
  RequireTau("LogWorstCaseGrowthBound", tau);
  return log_2_over_delta + InitialGrowthTerm(drift, norm_x0) + WorstCaseGrowthExponent(drift) * tau;
}

StabilityBoundParts TheoremBoundParts(double eps, FailureProbability delta, int kappa,
                                      const DriftInputs& drift, const EstimationInputs& estim) {
  RequireConsistent("TheoremBoundParts", "theorem:stability-bound-all-epsilon", drift, estim);
  RequireAdmissibleEpsilon("TheoremBoundParts", drift, eps);
  StabilityBoundParts out;
  out.epsilon = eps;
  const FailureProbability half = delta.Halved();
  out.log_2_over_delta = half.LogInvDelta();
  out.tau0_prime = Tau0PrimeCount(eps, half, kappa, estim);
  out.log_lambda = LogLambda(drift, eps);
  out.log_K = InitialGrowthTerm(drift, estim.norm_x0) +
              out.tau0_prime.approx * (WorstCaseGrowthExponent(drift) - out.log_lambda);
  out.log_N3 = LogN3(drift, eps);
  return out;
}

double LogTheoremBound(double tau, double eps, double delta, int kappa, const DriftInputs& drift,
                       const EstimationInputs& estim) {
  RequireTau("LogTheoremBound", tau);
  return TheoremBoundParts(eps, FailureProbability::FromDelta(delta), kappa, drift, estim).At(tau);
}

double BoundLimit(double eps, double delta, const DriftInputs& drift) {
  RequireAdmissibleEpsilon("BoundLimit", drift, eps);
  return FailureProbability::FromDelta(delta).Halved().LogInvDelta() + LogN3(drift, eps);
}

// -------------------------------------------------- lemma:bound-time-stable ---

BoundTimeConstants BoundTimeStableConstants(double eps, int kappa, const EstimationInputs& in,
                                            ErrataForm form) {
  RequireFinitePositive("BoundTimeStableConstants", "epsilon", eps, "lemma:bound-time-stable");
  RequireKappa("BoundTimeStableConstants", "lemma:bound-time-stable", kappa, in);
  const GammaSpectrum spectrum = GammaSbSpectrum(in);  // validates in
  BoundTimeConstants c;
  c.form = form;
  c.kappa = kappa;
  c.N = in.n + in.m;
  const double N = c.N;
  const double p = in.p;
  const double log_cp_over_p = std::log(in.constants.c_p / p);
  const double pi = boost::math::constants::pi<double>();
  c.log_c = std::log(3.0 * (pi * pi / 6.0 - 1.0));
  c.K1 = in.constants.c_T * in.k / (p * p);
  c.K2 = 2.0 * N * log_cp_over_p;
  c.K3 = c.K1 * (4.0 * N + 2.0);
  c.K4 = in.constants.c_err * std::sqrt(in.sigma2) / p;
  c.K5 = in.n + N * log_cp_over_p;
  c.Ke = c.K4 * c.K4 / (eps * eps * spectrum.lambda_min);
  c.K6 = c.Ke * (4.0 * N + 2.0);
  const double D2 = in.D * in.D;
  c.f3 = 4.0 * in.norm_x0 * in.norm_x0 + 2.0 * (D2 + in.tr_Sigma_V) +
         4.0 * (in.norm_B * in.norm_B * (D2 + in.tr_Sigma_V) + in.tr_Sigma_W) +
         spectrum.lambda_max;
  c.log_det_Gamma_inv = -spectrum.log_det;
  c.L3 = std::max(TangentConstant(c.K3), TangentConstant(c.K6));
  const double K_max = std::max(c.K1, c.Ke);
  c.L5 = K_max * (N + 1.0);
  const double L4_printed = K_max * ((N + 1.0) * c.log_c + N * std::log(c.f3) + std::max(c.K5, c.K2));
  if (form == ErrataForm::kPrinted) {
    c.L4 = L4_printed;
    c.L2 = (c.L3 + c.L4) / kappa;
    c.L1 = c.L5 / kappa;
  } else {
    c.L4 = L4_printed + K_max * c.log_det_Gamma_inv;  // F2
    c.L2 = (c.L3 + 2.0 * c.L4) / kappa + 1.0;          // E5 (2 L4), F3 (+1 for the ceiling)
    c.L1 = 2.0 * c.L5 / kappa;                          // E5
  }
  return c;
}

double BoundTimeConstants::F4(double log_inv_delta) const {
  return K1 * ((N + 1.0) * (log_c + log_inv_delta) + K2 + N * std::log(f3) + log_det_Gamma_inv);
}

double BoundTimeConstants::F5(double log_inv_delta) const {
  return Ke * (K5 + (N + 1.0) * (log_c + log_inv_delta) + N * std::log(f3) + log_det_Gamma_inv);
}

double BoundTimeConstants::T0Bound(double log_inv_delta) const {
  if (form == ErrataForm::kPrinted) return TangentConstant(K3) + F4(log_inv_delta);
  return CeilAtLeastOne(TangentConstant(K3) + 2.0 * F4(log_inv_delta));
}

double BoundTimeConstants::AccuracyTimeBound(double log_inv_delta) const {
  if (form == ErrataForm::kPrinted) return TangentConstant(K6) + F5(log_inv_delta);
  return CeilAtLeastOne(TangentConstant(K6) + 2.0 * F5(log_inv_delta));
}

double BoundTimeConstants::Tau0PrimeChainBound(double log_inv_delta) const {
  if (form == ErrataForm::kPrinted) {
    return std::max(T0Bound(log_inv_delta), AccuracyTimeBound(log_inv_delta)) / kappa;
  }
  const double B0 = TangentConstant(K3) + 2.0 * F4(log_inv_delta);
  const double Be = TangentConstant(K6) + 2.0 * F5(log_inv_delta);
  return CeilAtLeastOne(std::max(B0, Be) / kappa);
}

double BoundTimeConstants::Tau0PrimeBound(double log_inv_delta) const {
  return L2 + L1 * log_inv_delta;
}

BoundTimeStableCheck CheckBoundTimeStable(double eps, FailureProbability delta, int kappa,
                                          const EstimationInputs& in, ErrataForm form) {
  const BoundTimeConstants c = BoundTimeStableConstants(eps, kappa, in, form);
  BoundTimeStableCheck out;
  out.tau0_prime = Tau0PrimeCount(eps, delta, kappa, in);
  out.bound = c.Tau0PrimeBound(delta.LogInvDelta());
  if (out.tau0_prime.fits_uint64) {
    // value <= bound  <=>  value <= floor(bound) for an integer value: exact.
    out.holds = out.bound >= kUint64Max ||
                (out.bound >= 0.0 &&
                 out.tau0_prime.value <= static_cast<std::uint64_t>(std::floor(out.bound)));
  } else {
    out.holds = out.tau0_prime.approx <= out.bound;
  }
  return out;
}

// ------------------------------------------- theorem:simplified-bound-v3 ---

double SimplifiedBoundConstants::LogBound(double tau, FailureProbability delta) const {
  const double log_2_over_delta = delta.Halved().LogInvDelta();
  return LogTheoremBoundFromParts(tau, log_2_over_delta, log_N2 + N1 * log_2_over_delta,
                                  log_lambda, log_N3);
}

SimplifiedBoundConstants SimplifiedBound(double eps, int kappa, const DriftInputs& drift,
                                         const EstimationInputs& estim, ErrataForm form) {
  RequireConsistent("SimplifiedBound", "theorem:simplified-bound-v3", drift, estim);
  RequireAdmissibleEpsilon("SimplifiedBound", drift, eps);
  const BoundTimeConstants c = BoundTimeStableConstants(eps, kappa, estim, form);
  SimplifiedBoundConstants out;
  out.form = form;
  out.epsilon = eps;
  out.log_lambda = LogLambda(drift, eps);
  const double per_block = WorstCaseGrowthExponent(drift) - out.log_lambda;
  out.N1 = per_block * c.L1;
  out.log_N2 = estim.norm_x0 + per_block * c.L2;
  out.log_N3 = LogN3(drift, eps);
  return out;
}

// ------------------------------------------------------- design queries ---

namespace {

// Upper end of the logit range: eps = EpsilonMax / (1 + e^-28), a gap of 7e-13 EpsilonMax.
constexpr double kLogitHigh = 28.0;
// Lower end before the tau-dependent extension: eps ~ 4e-18 EpsilonMax.
constexpr double kLogitLow = -40.0;
// Brent's tolerance in w: 2^-30 ~ 1e-9 relative, far coarser than the
// relative size (~1e-12) of the steps tau_0' puts into the objective.
constexpr int kBrentBits = 30;
constexpr std::uintmax_t kBrentMaxIterations = 200;

double EpsilonMinimising(const char* function, double tau, double delta, int kappa,
                         const DriftInputs& drift, const EstimationInputs& estim) {
  RequireTau(function, tau);
  RequireConsistent(function, "theorem:stability-bound-all-epsilon", drift, estim);
  const double eps_max = EpsilonMax(drift);
  if (!(eps_max > 0.0)) {
    RejectValue(function, "EpsilonMax", eps_max, "> 0",
                fmt::format("assump:large-sat-level: margin {}", LargeSatLevelMargin(drift)));
  }
  const FailureProbability fp = FailureProbability::FromDelta(delta);
  auto eps_of = [&](double w) { return eps_max / (1.0 + std::exp(-w)); };
  auto objective = [&](double w) {
    return TheoremBoundParts(eps_of(w), fp, kappa, drift, estim).At(tau);
  };
  // The minimiser moves like tau^{-1/2} for large tau (ln K ~ 1/eps^2 must be
  // ~ tau |ln lambda|), so the range extends by ln(1 + tau)/2.
  const double w_low = kLogitLow - 0.5 * std::log1p(tau);
  const int cells = static_cast<int>(std::ceil(kLogitHigh - w_low));
  std::vector<double> w(cells + 1), f(cells + 1);
  int best = 0;
  for (int i = 0; i <= cells; ++i) {
    w[i] = w_low + (kLogitHigh - w_low) * i / cells;
    f[i] = objective(w[i]);
    if (f[i] < f[best]) best = i;
  }
  const double lo = w[std::max(0, best - 1)];
  const double hi = w[std::min(cells, best + 1)];
  std::uintmax_t iterations = kBrentMaxIterations;
  const auto result =
      boost::math::tools::brent_find_minima(objective, lo, hi, kBrentBits, iterations);
  // Brent never returns worse than what it was given a bracket around.
  const double w_star = result.second <= f[best] ? result.first : w[best];
  return eps_of(w_star);
}

}  // namespace

double EpsilonMinimisingBoundAt(double tau, double delta, int kappa, const DriftInputs& drift,
                                const EstimationInputs& estim) {
  return EpsilonMinimising("EpsilonMinimisingBoundAt", tau, delta, kappa, drift, estim);
}

double EpsilonMinimisingSupBound(double delta, int kappa, const DriftInputs& drift,
                                 const EstimationInputs& estim) {
  return EpsilonMinimising("EpsilonMinimisingSupBound", 0.0, delta, kappa, drift, estim);
}

double FrozenStabilityBound(double tau, double log_inv_gamma, double norm_x0, double log_lambda,
                            double log_beta) {
  RequireGreaterOrEqual("FrozenStabilityBound", "tau", tau, 0.0,
                        "prop:stability-random-varying-param");
  // ln sum_{k=0}^{tau-1} lambda^k, stable for lambda on either side of 1.
  double log_sum = -std::numeric_limits<double>::infinity();
  if (tau >= 1.0) {
    if (log_lambda == 0.0) {
      log_sum = std::log(tau);
    } else if (log_lambda < 0.0) {
      log_sum = std::log(-std::expm1(tau * log_lambda)) - std::log(-std::expm1(log_lambda));
    } else {
      // (lambda^tau - 1)/(lambda - 1): tau ln(lambda) + ln(1 - lambda^-tau) - ln(lambda - 1).
      log_sum = tau * log_lambda + std::log(-std::expm1(-tau * log_lambda)) -
                std::log(std::expm1(log_lambda));
    }
  }
  return log_inv_gamma + LogSumExp(norm_x0 + tau * log_lambda, log_beta + log_sum);
}

}  // namespace boundcheck::bounds
