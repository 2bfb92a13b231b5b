#include "bounds/perturbation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>

#include <boost/math/tools/toms748_solve.hpp>
#include <fmt/format.h>

#include "lib/constants.h"
#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

// Root finding: toms748 stops when the bracket is this many bits narrow
// (relative), i.e. about 4 ulps of double; well within any use of q_3, q_4.
constexpr int kRootBits = 50;
// toms748 converges superlinearly; 200 evaluations is far more than the ~10-20
// an increasing smooth function on a good bracket needs.
constexpr std::uintmax_t kRootMaxIterations = 200;
// Steps b_k = q_3 (1 - 2^-k) towards q_3 when bracketing q_4 from above; q_5 ->
// inf as eps -> q_3 (F4) so some k works, long before 2^-k reaches machine epsilon.
constexpr int kMaxBracketSteps = 60;
// Geometric shrinking of a bracket that spans many decades (IncreasingRoot):
// 4 decades a step, at most 160 steps (from 1e308 down to the subnormals and
// back up by bisection of the exponent).
constexpr double kDecadeStep = 1e-4;
constexpr int kMaxDecadeSteps = 160;

std::string Format6g(double x) { return fmt::format("{:.6g}", x); }

// a * b for a, b >= 0 with the convention 0 * inf = 0 (used where +inf stands
// for "no finite bound" but the other factor is an exact zero, e.g. eps = 0).
double MulNonneg(double a, double b) { return (a == 0.0 || b == 0.0) ? 0.0 : a * b; }

// [0, inf): a finite, nonnegative epsilon or delta.
constexpr Interval kNonnegative{0.0, std::numeric_limits<double>::infinity(), false, true};

void CheckDelta(const char* name, const char* label, double delta) {
  RequireInInterval(name, "delta", delta, kNonnegative, label);
}

// ||M^k|| for k = 0..i_max.
Eigen::VectorXd PowerNorms(const Eigen::MatrixXd& M, int i_max) {
  Eigen::VectorXd norms(i_max + 1);
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(M.rows(), M.cols());
  for (int k = 0; k <= i_max; ++k) {
    norms(k) = SpectralNorm(power);
    power = power * M;
  }
  return norms;
}

// def:q_10 from cached norms: power_norms(k) = ||M_1^k||, k = 0..i-1 at least.
// The recursion is the product lemma applied to M^i = M^{i-1} M
// (eqn:lemma-perturb-bound-matrix-power-1), so step i uses ||M_1^{i-1}||.
double Q10FromNorms(double delta, int i, const Eigen::VectorXd& power_norms) {
  const double norm_M = power_norms(1);
  double q = delta;  // i = 1
  for (int k = 2; k <= i; ++k) q = q * delta + power_norms(k - 1) * delta + norm_M * q;
  return q;
}

// def:q_9 from cached norms: power_norms(k) = ||M_1^k||, k = 0..i at least.
double Q9FromNorms(double delta, int i, const Eigen::VectorXd& power_norms, double norm_N) {
  if (i == 0) return delta;
  const double q10 = Q10FromNorms(delta, i, power_norms);
  return q10 * delta + power_norms(i) * delta + norm_N * q10;
}

// Root of an increasing function f on [lo, hi] with f(lo) < 0 < f(hi). Returns
// the lower end of the final bracket, where f <= 0. f(hi) may be +inf (q_5 next
// to q_3): bisection first shrinks the bracket until f(hi) is finite, because
// toms748 interpolates through f values.
double IncreasingRoot(const std::function<double(double)>& f, double lo, double hi, double f_lo,
                      double f_hi, const char* what, bool wide_bracket = false) {
  // Reachable from extreme but valid plant files (B = [[1e-300], [0]]: every
  // value underflows or overflows), so a typed error, not an assertion.
  if (!(lo < hi && f_lo < 0.0 && f_hi > 0.0)) {
    throw NumericalError(fmt::format("{}: no root bracket, f({}) = {} and f({}) = {} (must be < 0 "
                                     "and > 0: the values under- or overflow for this plant)",
                                     what, Format6g(lo), Format6g(f_lo), Format6g(hi), Format6g(f_hi)),
                         lo);
  }
  // With wide_bracket (q_3's [0, sigma_n(R)]; q_4's bracket is already
  // within a factor 2 of q_3), from lo = 0 the first steps go down
  // kDecadeStep at a time: f(hi) overflows there only for plants of extreme
  // scale (B = [[1e100], [0]]: hi ~ 1e100), whose root is many decades lower.
  for (int step = 0, decades = 0; !std::isfinite(f_hi);) {
    const bool geometric = wide_bracket && lo == 0.0 && decades < kMaxDecadeSteps;
    if (!geometric && step == kMaxBracketSteps) {
      throw NumericalError(fmt::format("{}: could not find a bracket with a finite upper value "
                                       "after {} bisections",
                                       what, kMaxBracketSteps),
                           lo);
    }
    const double mid = geometric ? hi * kDecadeStep : lo + 0.5 * (hi - lo);
    ++(geometric ? decades : step);
    const double f_mid = f(mid);
    if (f_mid <= 0.0) {
      lo = mid;
      f_lo = f_mid;
      if (f_mid == 0.0) return mid;
    } else {
      hi = mid;
      f_hi = f_mid;
    }
  }
  // With wide_bracket, a root many decades below hi (B = [[1e50], [0]]: q_3 ~
  // 0.09 in [0, 1e50]) is beyond toms748, whose steps are linear in eps: first
  // shrink the bracket geometrically, 4 decades (kDecadeStep) at a time, until
  // it spans fewer. A bracket whose root lies within 4 decades of hi (every
  // plant of ordinary scale) is left exactly as it was.
  for (int step = 0; wide_bracket && step < kMaxDecadeSteps; ++step) {
    const double mid = lo > 0.0 ? std::sqrt(lo) * std::sqrt(hi) : hi * kDecadeStep;
    if (!(mid > lo && mid < hi && hi > lo / kDecadeStep)) break;
    const double f_mid = f(mid);
    if (!std::isfinite(f_mid)) break;
    if (f_mid > 0.0) {
      hi = mid;
      f_hi = f_mid;
    } else {
      if (f_mid == 0.0) return mid;
      if (lo == 0.0 && step == 0) break;  // the root is within reach of toms748
      lo = mid;
      f_lo = f_mid;
    }
  }
  boost::math::tools::eps_tolerance<double> tolerance(kRootBits);
  std::uintmax_t iterations = kRootMaxIterations;
  const std::pair<double, double> bracket =
      boost::math::tools::toms748_solve(f, lo, hi, f_lo, f_hi, tolerance, iterations);
  const bool converged = tolerance(bracket.first, bracket.second) ||
                         bracket.first == bracket.second;
  if (!converged) {
    throw NumericalError(fmt::format("{}: toms748 did not converge in {} iterations (bracket "
                                     "[{}, {}])",
                                     what, kRootMaxIterations, Format6g(bracket.first),
                                     Format6g(bracket.second)),
                         bracket.first);
  }
  return bracket.first;
}

}  // namespace

constexpr auto kQ7FormNames =
    MakeEnumNames<Q7Form>({{Q7Form::kCorrected, "corrected"}, {Q7Form::kPrinted, "printed"}});

const char* ToString(Q7Form form) { return kQ7FormNames.Name(form); }

double Q10(double delta, int i, const Eigen::MatrixXd& M1) {
  CheckDelta("Q10", "def:q_10", delta);
  RequireAtLeast("Q10", "i", i, 1, "def:q_10");
  RequireSquare("Q10", "M1", M1, "def:q_10");
  return Q10FromNorms(delta, i, PowerNorms(M1, std::max(i - 1, 1)));
}

double Q9(double delta, int i, const Eigen::MatrixXd& M1, const Eigen::MatrixXd& N1) {
  CheckDelta("Q9", "def:q_9", delta);
  RequireAtLeast("Q9", "i", i, 0, "def:q_9");
  RequireSquare("Q9", "M1", M1, "def:q_9");
  RequireRows("Q9", "N1", N1, M1.rows(), "def:q_9", " like M1");
  if (i == 0) return delta;
  return Q9FromNorms(delta, i, PowerNorms(M1, std::max(i, 1)), SpectralNorm(N1));
}

PerturbationBounds::PerturbationBounds(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                       int kappa, Q7Form form)
    : reach_(ComputeReachability(A, B, kappa)), form_(form) {
  if (!reach_.reachable) {
    RejectValue("PerturbationBounds", "rank R_kappa(A, B)", reach_.rank,
                fmt::format("n = {} ((A, B) must be kappa-step reachable, kappa = {})", reach_.n,
                            kappa),
                "assump:reachable");
  }
  q7_norm_ = (form_ == Q7Form::kCorrected) ? reach_.norm_RRt_inv : reach_.norm_RtR_inv;
  norm_A_powers_ = PowerNorms(A, std::max(kappa, 1));
  norm_B_ = SpectralNorm(B);

  // --- q_3 (lemma:control-error) ---------------------------------------------
  // q_6 is a polynomial in eps with nonnegative coefficients: each q_9(eps, i)
  // and q_10(eps, i) is one (by their recursions, which add and multiply
  // nonnegative terms), and so are S_9 and q_6 = S_9^2 + 2||R|| S_9. It is
  // strictly increasing, since S_9(eps) >= q_9(eps, 0) = eps and ||R|| > 0, with
  // q_6(0) = 0 < sigma_min(R R^T). Hence {a : q_6 < sigma_min(R R^T) on [0, a]}
  // is the interval [0, eps*) with eps* the unique root of
  // q_6(eps) = sigma_min(R R^T), and q_3 = eps*. Bracket: q_6(eps) >= eps^2 +
  // 2||R|| eps > eps^2, so at eps = sqrt(sigma_min(R R^T)) = sigma_n(R) q_6 is
  // already above sigma_min(R R^T).
  const double sigma_RRt = reach_.sigma_min_RRt;
  const auto f3 = [this, sigma_RRt](double eps) { return Q6(eps) - sigma_RRt; };
  const double hi3 = std::sqrt(sigma_RRt);
  q3_ = IncreasingRoot(f3, 0.0, hi3, -sigma_RRt, f3(hi3), "PerturbationBounds: q_3",
                       /*wide_bracket=*/true);

  // --- q_4, q_1, m_q, M_q ------------------------------------------------------
  const double sigma_g = reach_.sigma_min_g;
  if (reach_.A_singular || !(sigma_g > 0.0)) {
    reason_ = fmt::format(
        "sigma_min(g(A, B)) = 0 because A is singular (sigma_min(A) = {} <= tolerance {}), so "
        "q_4 = sup{{a > 0 : q_5 < sigma_min(g) on [0, a]}} is a sup over an empty set and q_1, "
        "m_q, M_q are undefined (ERRATA F5)",
        Format6g(reach_.sigma_min_A), Format6g(reach_.singular_tolerance));
    return;
  }
  if (!std::isfinite(q7_norm_)) {
    reason_ = fmt::format(
        "the printed def:q_7 norm ||(R^T R)^{{-1}}|| is +inf (R^T R is {0} x {0} of rank {1}; "
        "kappa m = {0} > n = {2}), so q_5(eps) = +inf for every eps > 0 and q_4, q_1, m_q, M_q "
        "are undefined (ERRATA E2; the corrected form uses ||(R R^T)^{{-1}}||)",
        reach_.kappa * reach_.m, reach_.rank, reach_.n);
    return;
  }
  // On [0, q_3): q_8 = N^2 q_6 / (1 - N q_6), N = ||(R R^T)^{-1}|| = 1/sigma_min(R R^T),
  // is increasing (y -> N^2 y/(1 - N y) increases on [0, 1/N) and q_6 increases)
  // and tends to +inf as eps -> q_3 (the denominator vanishes exactly when
  // q_6 = sigma_min(R R^T)). q_7 = (S_9 + ||R||) q_8 + N_7 S_9 and
  // q_5 = (q_7 + ||R^dagger||) q_10(eps, kappa) + ||A^kappa|| q_7 are sums of
  // products of nonnegative increasing functions, hence increasing; q_5 is
  // strictly increasing (||R^dagger|| > 0 and q_10(eps, kappa) strictly
  // increases) and q_5 >= ||R|| q_8 q_10 -> +inf as eps -> q_3 (ERRATA F4).
  // With q_5(0) = 0 < sigma_min(g), the set in the sup defining q_4 is [0, eps**)
  // with eps** the unique root of q_5(eps) = sigma_min(g) in (0, q_3): q_4 =
  // eps** < q_3, so q_1 = min(q_3, q_4) = q_4.
  const auto f4 = [this, sigma_g](double eps) { return Q5(eps) - sigma_g; };
  double lo4 = 0.0, f_lo4 = -sigma_g, hi4 = q3_, f_hi4 = 0.0;
  bool bracketed = false;
  for (int k = 1; k <= kMaxBracketSteps; ++k) {
    const double b = q3_ * (1.0 - std::ldexp(1.0, -k));
    if (!(b > lo4)) break;
    const double fb = f4(b);
    if (fb > 0.0) {
      hi4 = b;
      f_hi4 = fb;
      bracketed = true;
      break;
    }
    if (fb == 0.0) {  // hit the root exactly
      lo4 = b;
      f_lo4 = fb;
      break;
    }
    lo4 = b;
    f_lo4 = fb;
  }
  double q4 = 0.0;
  if (f_lo4 == 0.0) {
    q4 = lo4;
  } else if (bracketed) {
    q4 = IncreasingRoot(f4, lo4, hi4, f_lo4, f_hi4, "PerturbationBounds: q_4");
  } else {
    throw NumericalError(
        fmt::format("PerturbationBounds: q_4: q_5(eps) stayed below sigma_min(g) = {} up to "
                    "eps = {} < q_3 = {}, although q_5 -> inf as eps -> q_3 (ERRATA F4)",
                    Format6g(sigma_g), Format6g(lo4), Format6g(q3_)),
        lo4);
  }
  q4_ = q4;
  // ERRATA F4: q_1 = q_4 always; computed as the printed min all the same.
  q1_ = std::min(q3_, q4);
  m_q_ = *q1_ / 2.0;
  const double q5_half = Q5(*m_q_);
  M_q_ = 4.0 * q5_half / (*q1_ * (sigma_g - q5_half));
}

void PerturbationBounds::CheckBelowQ3(const char* name, const char* label, double eps) const {
  if (!(eps >= 0.0 && eps < q3_)) {
    RejectArgument(name, "epsilon", Format6g(eps), fmt::format("in [0, {})", Format6g(q3_)), label);
  }
}

double PerturbationBounds::SumQ9(double eps) const {
  RequireInInterval("SumQ9", "epsilon", eps, kNonnegative, "eqn:lemma-control-error-2");
  double sum = 0.0;
  for (int i = 0; i < reach_.kappa; ++i) sum += Q9FromNorms(eps, i, norm_A_powers_, norm_B_);
  return sum;
}

double PerturbationBounds::Q10Kappa(double eps) const {
  RequireInInterval("Q10Kappa", "epsilon", eps, kNonnegative, "def:q_10");
  return Q10FromNorms(eps, reach_.kappa, norm_A_powers_);
}

double PerturbationBounds::Q6(double eps) const {
  RequireInInterval("Q6", "epsilon", eps, kNonnegative, "def:q_6");
  const double s9 = SumQ9(eps);
  return s9 * s9 + 2.0 * reach_.norm_R * s9;
}

double PerturbationBounds::Q8(double eps) const {
  CheckBelowQ3("Q8", "def:q_8", eps);
  // ERRATA E3: def:q_8 writes q_6(kappa, eps, ...) for q_6(eps, kappa, ...).
  const double N = reach_.norm_RRt_inv;
  const double q6 = Q6(eps);
  const double denominator = 1.0 - N * q6;
  // For eps < q_3, q_6(eps) < sigma_min(R R^T) = 1/N, so the denominator is > 0;
  // only rounding within ulps of q_3 could break that, and then no finite bound
  // is claimed.
  if (!(denominator > 0.0)) return kInf;
  // N (N q_6) rather than N^2 q_6: N q_6 < 1 here, so the product stays below
  // N and is finite whenever N is (N^2 overflows from N ~ 1e154 on, e.g.
  // B = [[1e-99], [0]], where q_8 is finite all the same).
  return N * (N * q6) / denominator;
}

double PerturbationBounds::Q7(double eps) const {
  CheckBelowQ3("Q7", "def:q_7", eps);
  const double s9 = SumQ9(eps);
  const double q8 = Q8(eps);
  // ERRATA E2: N_7 = ||(R R^T)^{-1}|| (corrected) or ||(R^T R)^{-1}|| (printed).
  return MulNonneg(s9, q8) + MulNonneg(reach_.norm_R, q8) + MulNonneg(q7_norm_, s9);
}

double PerturbationBounds::Q5(double eps) const {
  CheckBelowQ3("Q5", "def:q_5", eps);
  const double q7 = Q7(eps);
  const double q10 = Q10Kappa(eps);
  return MulNonneg(q7, q10) + MulNonneg(reach_.norm_R_pinv, q10) +
         MulNonneg(reach_.norm_A_kappa, q7);
}

double PerturbationBounds::Q2(double eps, double r) const {
  if (!defined()) {
    RejectArguments(
        "Q2", fmt::format("epsilon is {}, but the domain [0, q_1) is empty: {}", Format6g(eps), reason_),
        "def:q_2");
  }
  if (!(eps >= 0.0 && eps < *q1_)) {
    RejectArgument("Q2", "epsilon", Format6g(eps), fmt::format("in [0, {})", Format6g(*q1_)), "def:q_2");
  }
  RequireInInterval("Q2", "r", r, {0.0, std::numeric_limits<double>::infinity(), true, true},
                    "def:q_2");
  const double q5 = Q5(eps);
  return 2.0 * r * q5 / (reach_.sigma_min_g - q5);
}

PerturbationConstants ComputePerturbationConstants(const Eigen::MatrixXd& A,
                                                   const Eigen::MatrixXd& B, int kappa,
                                                   Q7Form form) {
  const PerturbationBounds bounds(A, B, kappa, form);
  PerturbationConstants c;
  c.form = form;
  c.q3 = bounds.q3();
  c.defined = bounds.defined();
  c.reason = bounds.reason();
  c.q4 = bounds.q4().value_or(kNaN);
  c.q1 = bounds.q1().value_or(kNaN);
  c.m_q = bounds.m_q().value_or(kNaN);
  c.M_q = bounds.M_q().value_or(kNaN);
  return c;
}

double ControlErrorBoundSimplified(const PerturbationConstants& constants, double D, double eps) {
  constexpr const char* kWho = "ControlErrorBoundSimplified";
  constexpr const char* kLabel = "lemma:control-error-simplified";
  if (!constants.defined) {
    RejectArguments(
        kWho, fmt::format("m_q and M_q are undefined, but must be defined: {}", constants.reason),
        kLabel);
  }
  if (!(D > 0.0) || !std::isfinite(D)) RejectArgument(kWho, "D", Format6g(D), "in (0, inf)", kLabel);
  if (!(eps >= 0.0 && eps <= constants.m_q)) {
    RejectArgument(kWho, "epsilon", Format6g(eps), fmt::format("in [0, {}]", Format6g(constants.m_q)),
                   kLabel);
  }
  // ERRATA F1: q_2(eps, D) <= (2 q_2(q_1/2, D)/q_1) eps = M_q D eps on [0, q_1/2],
  // the chord of the convex q_2(., D) with q_2(0, D) = 0.
  return constants.M_q * D * eps;
}

}  // namespace boundcheck::bounds
