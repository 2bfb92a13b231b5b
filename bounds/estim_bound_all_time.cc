#include "bounds/estim_bound_all_time.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include <boost/math/constants/constants.hpp>
#include <boost/multiprecision/cpp_bin_float.hpp>
#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/require.h"

// How T_0 (def:T_0) and the accuracy times of def:tau_0' are found exactly.
//
// Both conditions have one shape. With N = n + m and s, f2 as in the header,
//   def:T_0:  T >= K phi(T),  K = c_T k / p^2,
//             c0 = 2N ln(c_p/p) - ln det Gamma + (N+1) ln(c/delta);
//   def:e:    e(T) <= eps  <=>  T >= K phi(T),  K = c_err^2 sigma2 / (p^2 lambda_min eps^2),
//             c0 = n + N ln(c_p/p) - ln det Gamma + (N+1) ln(c/delta);
// where in both
//   phi(T) = c0 + 2(N+1) ln(T+1) + N ln(a T^2 + b)        (a >= 0, b > 0),
// because ln det(s f2 Gamma^{-1}) + ln s = (N+1) ln s + N ln f2 - ln det Gamma
// and ln s = ln(c/delta) + 2 ln(T+1). (For e, squaring e <= eps is an
// equivalence since both sides are >= 0.)
//
// Claim 1: rho(T) = phi(T)/T is strictly decreasing wherever phi(T) >= 4N+2.
//   rho'(T) = (T phi'(T) - phi(T)) / T^2 and
//   T phi'(T) = 2(N+1) T/(T+1) + 2N a T^2/(a T^2 + b) < 2(N+1) + 2N = 4N+2.
// Claim 2: phi is increasing (every T-term is), so once phi(T_1) >= 4N+2 it
//   stays so: rho is strictly decreasing on [T_1, oo). Hence on [T_1, oo) the
//   condition, which is rho(T) <= 1/K, holds exactly on a terminal interval
//   [t*, oo): past t* nothing crosses back. (The function g(T) = T - K phi(T)
//   itself need not be monotone there -- ln(a T^2 + b) is convex for
//   T < sqrt(b/a) -- but its sign is that of 1/K - rho, which is monotone.)
// Claim 3: T_1 <= 5 always. f2 >= lambda_max(Gamma) gives
//   N ln f2 - ln det Gamma >= N ln lambda_max - sum ln lambda_i >= 0, and
//   ln(c_p/p) >= 0 (validated), n >= 0, ln(1/delta) > 0, so
//   phi(T) >= (N+1)(ln c + 2 ln(T+1)); at T = 5 this is (N+1)(0.660 + 3.584)
//   = 4.24 (N+1) > 4N + 2.
// Algorithm (integers j, T = stride j; stride = 1 for T_0, kappa for tau_0'):
//   j1 = the first j with phi(stride j) >= 4N+2 (at most 5 evaluations).
//   If the condition holds at j1, it holds on all j >= j1 (Claim 2), and the
//   answer is 1 + the largest failing j < j1 (at most 4 direct checks), or 1.
//   Otherwise the answer is the first j > j1 at which it holds (all j in
//   [j1, answer) fail): a double-precision root of ln K + ln phi(T) - ln T = 0
//   (strictly increasing in ln T on [ln T_1, oo)) gives it to ~1e-15
//   relative; quad-precision integer bisection in a verified bracket around
//   it gives the exact integer. No scan over the integers is ever needed.

namespace boundcheck::bounds {

using Quad = boost::multiprecision::cpp_bin_float_quad;

struct FailureProbabilityAccess {
  // ln(1/delta) in quad: exact log of the double delta (or the double
  // ln(1/delta) as given), plus halvings ln 2.
  static Quad LogInvDelta(const FailureProbability& d) {
    const Quad ln2 = boost::math::constants::ln_two<Quad>();
    const Quad base = d.from_delta_ ? Quad(-log(Quad(d.delta_))) : Quad(d.log_inv_delta_);
    return base + Quad(d.halvings_) * ln2;
  }
  // The parts, for the fast path of LastCrossing.
  struct Parts {
    bool from_delta;
    double delta, log_inv_delta;
    int halvings;
  };
  static Parts PartsOf(const FailureProbability& d) {
    return {d.from_delta_, d.delta_, d.log_inv_delta_, d.halvings_};
  }
};

namespace {

// The integer answers are exact when every margin used for a decision is
// farther from 0 than quad rounding could move it. The margin T - K phi(T) is
// formed from a few dozen operations on terms whose absolute values sum to
// `scale` = T + K (|c0 parts| + 2(N+1) ln(T+1) + N |ln(a T^2 + b)|); each
// operation and each boost log is good to a few ulps of 2^-113 (~1e-34), so
// the error is below ~5e-33 scale. 1e-31 scale leaves a factor of ~20.
const Quad kQuadDecisionRelTol("1e-31");

// Crossings beyond T = 2^80 (~1.2e24) are not resolved to the integer (the
// decision tolerance there is ~2.4e-7 absolute and grows with T): the real
// crossing rounded up is returned as an approximation. uint64 ends at 1.8e19.
const double kExactTimeLimit = 1.2089258196146292e24;  // 2^80

// Width of the verified bracket around the double-precision crossing
// estimate, relative: the estimate is good to ~1e-15, this is 1e6 times wider.
constexpr double kBracketRelWidth = 1e-9;

Quad UnionBoundConstant() {  // c = 3 (pi^2/6 - 1)
  const Quad pi = boost::math::constants::pi<Quad>();
  return 3 * (pi * pi / 6 - 1);
}

// Everything of EstimationInputs in the form the formulas use, validated.
struct Prepared {
  int n = 0;
  int N = 0;
  Quad lambda_min, lambda_max, log_det;
  Quad a, b;               // f2(T) = a T^2 + b
  Quad log_cp_over_p;      // ln(c_p / p) >= 0
  Quad log_c;              // ln(3 (pi^2/6 - 1))
  Quad noise_factor;       // c_err^2 sigma2 / p^2  (the square of c_err sqrt(sigma2)/p)
  Quad burn_in_factor;     // c_T k / p^2
};

// Validates `in` and returns the eigenvalues of Gamma_sb (ascending), as every
// evaluation uses them.
Eigen::VectorXd ValidatedSpectrum(const char* function, const char* label,
                                  const EstimationInputs& in) {
  RequireAtLeast(function, "n", in.n, 1, label);
  RequireAtLeast(function, "m", in.m, 1, label);
  RequireAtLeast(function, "k", in.k, 1, label);
  RequireInInterval(function, "p", in.p, {0.0, 1.0, true, false}, label);
  RequireFinitePositive(function, "sigma2", in.sigma2, label);
  RequireFiniteNonnegative(function, "tr_Sigma_V", in.tr_Sigma_V, label);
  RequireFiniteNonnegative(function, "tr_Sigma_W", in.tr_Sigma_W, label);
  RequireFiniteNonnegative(function, "norm_B", in.norm_B, label);
  RequireFinitePositive(function, "D", in.D, label);
  RequireFiniteNonnegative(function, "norm_x0", in.norm_x0, label);
  RequireFinitePositive(function, "constants.c_err", in.constants.c_err, label);
  RequireFinitePositive(function, "constants.c_T", in.constants.c_T, label);
  // The ledger's hooks (bounds/counterfactual.h); the defaults are the paper's.
  RequireFinitePositive(function, "hooks.envelope_scale", in.hooks.envelope_scale, label);
  if (in.hooks.moment == MomentBound::kGeometric) {
    RequireInInterval(function, "hooks.norm_A", in.hooks.norm_A, {0.0, 1.0, true, false},
                      "eqn:prop-estim-bound-all-time-3 (the geometric moment bound needs ||A|| < 1)");
  }
  if (in.hooks.burn_in && *in.hooks.burn_in < 1) {
    RejectValue(function, "hooks.burn_in", *in.hooks.burn_in, ">= 1", label);
  }
  if (!(std::isfinite(in.constants.c_p) && in.constants.c_p >= in.p)) {
    RejectValue(function, "constants.c_p", in.constants.c_p,
                fmt::format("finite and >= p = {}", in.p), label);
  }
  const int N = in.n + in.m;
  const Eigen::MatrixXd& G = in.Gamma_sb;
  RequireShape(function, "Gamma_sb", G, N, N, label, " = (n+m)x(n+m)");
  // The library's one symmetry rule (lib/require.h); S = (G + G^T) / 2.
  const Eigen::MatrixXd S = RequireSymmetric(function, "Gamma_sb", G, label);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(S, Eigen::EigenvaluesOnly);
  if (solver.info() != Eigen::Success) {
    throw NumericalError(fmt::format("{}: eigenvalues of Gamma_sb did not converge ({})", function,
                                     label),
                         0.0);
  }
  Eigen::VectorXd ev = solver.eigenvalues();  // ascending
  if (!(ev(0) > 0.0)) {
    RejectArguments(function,
                    fmt::format("Gamma_sb has eigenvalue {}, but must be positive definite", ev(0)),
                    label);
  }
  return ev;
}

Prepared PrepareQuad(const EstimationInputs& in, const Eigen::VectorXd& ev) {
  const int N = in.n + in.m;
  Prepared out;
  out.n = in.n;
  out.N = N;
  out.lambda_min = ev(0);
  out.lambda_max = ev(N - 1);
  out.log_det = 0;
  for (int i = 0; i < N; ++i) out.log_det += log(Quad(ev(i)));
  const Quad D2 = Quad(in.D) * Quad(in.D);
  const Quad B2 = Quad(in.norm_B) * Quad(in.norm_B);
  const Quad x2 = Quad(in.norm_x0) * Quad(in.norm_x0);
  out.a = 4 * (B2 * (D2 + Quad(in.tr_Sigma_V)) + Quad(in.tr_Sigma_W));
  out.b = 4 * x2 + 2 * (D2 + Quad(in.tr_Sigma_V)) + out.lambda_max;
  if (in.hooks.moment == MomentBound::kGeometric) {
    // t^2 -> (1 - ||A||)^-2: f2 = a/(1 - ||A||)^2 + b, the same for every T (a = 0 keeps
    // Claims 1-3 of the top of this file).
    const Quad gap = 1 - Quad(in.hooks.norm_A);
    out.b = out.b + out.a / (gap * gap);
    out.a = 0;
  }
  out.log_cp_over_p = log(Quad(in.constants.c_p) / Quad(in.p));
  out.log_c = log(UnionBoundConstant());
  const Quad p2 = Quad(in.p) * Quad(in.p);
  out.noise_factor = Quad(in.constants.c_err) * Quad(in.constants.c_err) * Quad(in.sigma2) / p2;
  out.burn_in_factor = Quad(in.constants.c_T) * Quad(in.k) / p2;
  return out;
}

Prepared Prepare(const char* function, const char* label, const EstimationInputs& in) {
  return PrepareQuad(in, ValidatedSpectrum(function, label, in));
}

// The shared shape T >= K phi(T), phi(T) = c0 + 2(N+1) ln(T+1) + N ln(a T^2 + b).
struct Crossing {
  Quad K;
  Quad c0;
  Quad c0_scale;  // sum of the absolute values of the parts of c0 (for the rounding bound)
  int N = 0;
  Quad a, b;
  Quad stride;
};

Quad Phi(const Crossing& c, const Quad& T) {
  return c.c0 + 2 * (c.N + 1) * log(T + 1) + c.N * log(c.a * T * T + c.b);
}

// The constants of a crossing in double, as the root estimate reads them.
struct CrossingEstimateInputs {
  double K, c0, a, b;
  int N;
  double stride;
};

// ln phi(e^x) in double, overflow-free for any x >= 0 (T = e^x >= 1).
double LogPhiAtLogT(const CrossingEstimateInputs& c, double x) {
  const double log_t_plus_1 = x + std::log1p(std::exp(-x));
  const double log_f2 = c.a > 0.0
                            ? 2.0 * x + std::log(c.a) + std::log1p(c.b / c.a * std::exp(-2.0 * x))
                            : std::log(c.b);
  const double phi = c.c0 + 2.0 * (c.N + 1) * log_t_plus_1 + c.N * log_f2;
  return std::log(phi);
}

// The real crossing t* past T_1 = stride j1 where the condition fails: ln t* to ~1e-15
// relative (an upper end of a bisection bracket in ln T).
// psi(x) = x - ln K - ln phi(e^x) is strictly increasing for x >= ln T_1 (Claim 1) and
// psi(ln T_1) < 0.
double LogCrossingEstimate(const CrossingEstimateInputs& c, double j1, const char* function,
                           const char* label) {
  const double log_K = std::log(c.K);
  auto psi = [&](double x) { return x - log_K - LogPhiAtLogT(c, x); };
  const double x_lo0 = std::log(c.stride * j1);
  double x_lo = x_lo0, x_hi = x_lo0 + 1.0;
  while (psi(x_hi) <= 0.0) {
    x_lo = x_hi;
    x_hi = x_lo0 + 2.0 * (x_hi - x_lo0);
    if (!(x_hi < 1e6)) {
      throw NumericalError(fmt::format("{}: no crossing below T = exp(1e6) ({})", function, label),
                           std::numeric_limits<double>::infinity());
    }
  }
  for (int it = 0; it < 200 && x_hi - x_lo > 4e-16 * x_hi; ++it) {
    const double mid = 0.5 * (x_lo + x_hi);
    (psi(mid) > 0.0 ? x_hi : x_lo) = mid;
  }
  return x_hi;
}

Crossing T0Crossing(const Prepared& P, const Quad& log_inv_delta) {
  Crossing c;
  c.K = P.burn_in_factor;
  c.c0 = 2 * P.N * P.log_cp_over_p - P.log_det + (P.N + 1) * (P.log_c + log_inv_delta);
  c.c0_scale = 2 * P.N * P.log_cp_over_p + abs(P.log_det) + (P.N + 1) * (P.log_c + log_inv_delta);
  c.N = P.N;
  c.a = P.a;
  c.b = P.b;
  c.stride = 1;
  return c;
}

Crossing AccuracyCrossing(const Prepared& P, const Quad& log_inv_delta, double eps, int stride) {
  Crossing c;
  c.K = P.noise_factor / (P.lambda_min * Quad(eps) * Quad(eps));
  c.c0 = P.n + P.N * P.log_cp_over_p - P.log_det + (P.N + 1) * (P.log_c + log_inv_delta);
  c.c0_scale = P.n + P.N * P.log_cp_over_p + abs(P.log_det) + (P.N + 1) * (P.log_c + log_inv_delta);
  c.N = P.N;
  c.a = P.a;
  c.b = P.b;
  c.stride = stride;
  return c;
}

// true iff the condition T >= K phi(T) holds at T = stride j; throws when the
// margin is inside quad rounding (the integer answer would be undecidable).
bool Holds(const Crossing& c, const Quad& j, const char* function, const char* label) {
  const Quad T = c.stride * j;
  const Quad log_t1 = log(T + 1);
  const Quad log_f2 = log(c.a * T * T + c.b);
  const Quad rhs = c.K * (c.c0 + 2 * (c.N + 1) * log_t1 + c.N * log_f2);
  const Quad margin = T - rhs;
  const Quad scale = T + c.K * (c.c0_scale + 2 * (c.N + 1) * log_t1 + c.N * abs(log_f2));
  if (abs(margin) <= kQuadDecisionRelTol * scale) {
    throw NumericalError(
        fmt::format("{}: the condition at T = {} is within quad rounding of equality; the "
                    "integer answer is undecidable ({})",
                    function, T.str(36), label),
        static_cast<double>(j));
  }
  return margin >= 0;
}

ExactCount ToCount(const Quad& j) {
  ExactCount out;
  out.approx = static_cast<double>(j);
  const Quad max64 = Quad(std::numeric_limits<std::uint64_t>::max());
  out.fits_uint64 = j <= max64;
  out.value = out.fits_uint64 ? j.convert_to<std::uint64_t>() : 0;
  return out;
}

// The smallest integer j >= 1 such that the condition holds at stride i for
// every integer i >= j (see the top of this file for why this is right).
ExactCount LastCrossing(const Crossing& c, const char* function, const char* label) {
  const Quad threshold = 4 * c.N + 2;
  // Claim 3: j1 <= 5 (stride >= 1). A violation is a bug, not bad input.
  Quad j1 = 1;
  while (Phi(c, c.stride * j1) < threshold) {
    j1 += 1;
    if (c.stride * j1 > 5) {  // NaN or overflowed constants (Claim 3 holds for finite ones)
      throw NumericalError(fmt::format("{} ({}): phi(5) < 4N + 2 contradicts Claim 3; the constants "
                                       "are not finite for this plant",
                                       function, label),
                           std::nan(""));
    }
  }
  if (Holds(c, j1, function, label)) {
    // Holds on all of [j1, oo); look for the last failure below j1 (<= 4 checks).
    for (Quad j = j1 - 1; j >= 1; j -= 1) {
      if (!Holds(c, j, function, label)) return ToCount(j + 1);
    }
    return ToCount(Quad(1));
  }
  // Fails at j1: the answer is the unique first success on (j1, oo).
  const double x_hi = LogCrossingEstimate(
      {static_cast<double>(c.K), static_cast<double>(c.c0), static_cast<double>(c.a),
       static_cast<double>(c.b), c.N, static_cast<double>(c.stride)},
      static_cast<double>(j1), function, label);
  const double j_est = std::exp(x_hi) / static_cast<double>(c.stride);
  if (!(std::exp(x_hi) < kExactTimeLimit)) {
    ExactCount out;
    out.fits_uint64 = false;
    out.approx = std::ceil(j_est);
    if (!std::isfinite(out.approx)) {
      throw NumericalError(
          fmt::format("{}: the crossing exceeds the double range ({})", function, label),
          out.approx);
    }
    return out;
  }
  // Verified integer bracket: Holds(hi) and (lo == j1 or !Holds(lo)).
  Quad lo = floor(Quad(j_est) * (1 - kBracketRelWidth)) - 2;
  if (lo < j1) lo = j1;
  while (lo > j1 && Holds(c, lo, function, label)) lo = j1 + floor((lo - j1) / 2);
  Quad hi = ceil(Quad(j_est) * (1 + kBracketRelWidth)) + 2;
  if (hi < lo + 1) hi = lo + 1;
  while (!Holds(c, hi, function, label)) {
    lo = hi;
    hi = 2 * hi;
  }
  while (hi - lo > 1) {
    const Quad mid = floor((lo + hi) / 2);
    (Holds(c, mid, function, label) ? hi : lo) = mid;
  }
  return ToCount(hi);
}

// ---- The fast path -------------------------------------------------------------
//
// LastCrossing decides every "condition holds at T" in quad. Almost every decision is
// far from its threshold, so the fast path below decides it in hardware floating point
// first (double; long double, 64-bit significand on x86, for the bisection of
// crossings beyond kLongDoubleTime), with a bound on the rounding error, and evaluates
// that one decision in quad (the code above, constants prepared on first need) only
// when the margin is within the bound of 0. A decision taken in hardware precision is
// then the one quad takes, and quad never throws on it: the true margin is farther from
// 0 than the hardware bound (~1e-13 scale in double), hence than the quad tolerance
// (1e-31 scale). The answer, the search path aside, is unique (the last crossing), so
// T_0 and the accuracy counts are the same integers, bit for bit
// (tests/bounds/estimation_test.cc compares both paths). Integers j are 128-bit; a
// search that would leave kFastMaxTime (crossings beyond 2^78, and the approximate
// counts beyond 2^80) runs the quad path from the start, as before.

// Rounding error of the margin. Each of the terms (T, K c0, K 2(N+1) ln(T+1),
// K N ln f2) is formed through at most N + 16 roundings of relative size u (the
// unit roundoff of the type): the ln det sum has N terms, the rest (including the
// rounding of T = stride j itself) is at most a dozen operations deep, and every log
// is good to one ulp and turns the relative error of its argument, at most ~16u for
// f2 = a T^2 + b, into an absolute one (hence the + 1 beside |ln f2|). So the error is
// below (N + 16) u times the sum of the absolute values of the terms; the tolerance is
// kFastSafetyFactor times that.
constexpr double kFastSafetyFactor = 8.0;
constexpr double kFastMaxTime = 0x1p80;
// Integers j of the fast path (GCC and Clang; __extension__: no -Wpedantic warning).
__extension__ typedef unsigned __int128 Index;
// Crossings beyond this are bisected in long double (in double the last ~10 steps
// would fall back to quad).
constexpr double kLongDoubleTime = 0x1p40;

template <class F>
struct FastCrossing {
  F K, c0, a, b, stride;
  int N = 0;
  F c0_abs;  // sum of the absolute values of the parts of c0, + 1 (the error bound)
  F tol;     // (N + 16) u kFastSafetyFactor
};

// ln(1/delta) in F: -ln(delta) (or ln(1/delta) as given) + halvings ln 2.
template <class F>
FastCrossing<F> MakeFastCrossing(const EstimationInputs& in, const Eigen::VectorXd& ev,
                                 const FailureProbability& delta, bool burn_in, double eps,
                                 int stride) {
  using std::abs;
  using std::log;
  static const F log_c = static_cast<F>(log(UnionBoundConstant()));
  static const F ln2 = static_cast<F>(boost::math::constants::ln_two<Quad>());
  const int n = in.n, N = in.n + in.m;
  F log_det = 0, sum_abs_log_ev = 0;
  for (int i = 0; i < N; ++i) {
    const F l = log(F(ev(i)));
    log_det += l;
    sum_abs_log_ev += abs(l);
  }
  const F D2 = F(in.D) * F(in.D), B2 = F(in.norm_B) * F(in.norm_B);
  const F x2 = F(in.norm_x0) * F(in.norm_x0);
  const F log_cp_over_p = log(F(in.constants.c_p) / F(in.p));
  const F p2 = F(in.p) * F(in.p);
  const FailureProbabilityAccess::Parts parts = FailureProbabilityAccess::PartsOf(delta);
  const F log_inv_delta =
      (parts.from_delta ? -log(F(parts.delta)) : F(parts.log_inv_delta)) + F(parts.halvings) * ln2;
  const F log_c_delta = log_c + log_inv_delta;
  FastCrossing<F> f;
  f.N = N;
  f.a = 4 * (B2 * (D2 + F(in.tr_Sigma_V)) + F(in.tr_Sigma_W));
  f.b = 4 * x2 + 2 * (D2 + F(in.tr_Sigma_V)) + F(ev(N - 1));
  if (in.hooks.moment == MomentBound::kGeometric) {  // as PrepareQuad
    const F gap = 1 - F(in.hooks.norm_A);
    f.b = f.b + f.a / (gap * gap);
    f.a = 0;
  }
  if (burn_in) {
    f.K = F(in.constants.c_T) * F(in.k) / p2;
    f.c0 = 2 * N * log_cp_over_p - log_det + (N + 1) * log_c_delta;
    f.c0_abs = 2 * N * log_cp_over_p + sum_abs_log_ev + (N + 1) * abs(log_c_delta) + 1;
    f.stride = 1;
  } else {
    const F noise_factor = F(in.constants.c_err) * F(in.constants.c_err) * F(in.sigma2) / p2;
    f.K = noise_factor / (F(ev(0)) * F(eps) * F(eps));
    f.c0 = n + N * log_cp_over_p - log_det + (N + 1) * log_c_delta;
    f.c0_abs = n + N * log_cp_over_p + sum_abs_log_ev + (N + 1) * abs(log_c_delta) + 1;
    f.stride = stride;
  }
  f.tol = (N + 16) * (std::numeric_limits<F>::epsilon() / 2) * F(kFastSafetyFactor);
  return f;
}

// The condition at T = stride j decided in F, or nullopt when the margin is within
// the rounding bound (stride j <= kFastMaxTime).
template <class F>
std::optional<bool> FastHolds(const FastCrossing<F>& f, Index j) {
  using std::abs;
  using std::log;
  const F T = F(static_cast<Index>(f.stride) * j);
  const F log_t1 = log(T + 1);
  const F log_f2 = log(f.a * T * T + f.b);
  const F margin = T - f.K * (f.c0 + 2 * (f.N + 1) * log_t1 + f.N * log_f2);
  const F scale = T + f.K * (f.c0_abs + 2 * (f.N + 1) * log_t1 + f.N * (abs(log_f2) + 1));
  if (!(abs(margin) > f.tol * scale)) return std::nullopt;
  return margin >= 0;
}

// phi(stride j) < threshold decided in double, or nullopt (as FastHolds).
std::optional<bool> FastPhiBelow(const FastCrossing<double>& f, Index j, double threshold) {
  const double T = f.stride * static_cast<double>(j);
  const double log_t1 = std::log(T + 1.0);
  const double log_f2 = std::log(f.a * T * T + f.b);
  const double phi = f.c0 + 2.0 * (f.N + 1) * log_t1 + f.N * log_f2;
  const double scale = f.c0_abs + 2.0 * (f.N + 1) * log_t1 + f.N * (std::abs(log_f2) + 1);
  if (!(std::abs(phi - threshold) > f.tol * scale)) return std::nullopt;
  return phi < threshold;
}

thread_local std::uint64_t quad_fallback_decisions = 0;

// j exactly as a Quad.
Quad ToQuad(Index j) {
  return Quad(static_cast<std::uint64_t>(j >> 64)) * Quad(0x1p64) +
         Quad(static_cast<std::uint64_t>(j));
}

// ToCount(ToQuad(j)): both conversions to double round to nearest.
ExactCount ToCountFast(Index j) {
  ExactCount out;
  out.approx = static_cast<double>(j);
  out.fits_uint64 = j <= std::numeric_limits<std::uint64_t>::max();
  out.value = out.fits_uint64 ? static_cast<std::uint64_t>(j) : 0;
  return out;
}

// LastCrossing with the decisions of the fast path: `fd` in double, `make_ld` the
// crossing in long double, `quad` the quad crossing (both made on first call).
// nullopt: the search leaves the fast range (run LastCrossing).
template <class MakeLongDouble, class QuadCrossing>
std::optional<ExactCount> FastLastCrossing(const FastCrossing<double>& fd,
                                           const MakeLongDouble& make_ld, QuadCrossing& quad,
                                           const char* function, const char* label) {
  const auto stride = static_cast<Index>(fd.stride);
  const Index j_max = static_cast<Index>(kFastMaxTime) / stride;
  auto quad_holds = [&](Index j) {
    ++quad_fallback_decisions;
    return Holds(quad(), ToQuad(j), function, label);
  };
  auto holds_d = [&](Index j) {
    if (const std::optional<bool> d = FastHolds(fd, j)) return *d;
    return quad_holds(j);
  };
  const double threshold = 4.0 * fd.N + 2.0;
  Index j1 = 1;
  for (;;) {
    const std::optional<bool> below = FastPhiBelow(fd, j1, threshold);
    if (!below) ++quad_fallback_decisions;
    if (below ? !*below : !(Phi(quad(), quad().stride * ToQuad(j1)) < Quad(threshold))) break;
    j1 += 1;
    if (stride * j1 > 5) return std::nullopt;  // LastCrossing throws the Claim 3 error
  }
  if (holds_d(j1)) {
    for (Index j = j1 - 1; j >= 1; j -= 1) {
      if (!holds_d(j)) return ToCountFast(j + 1);
    }
    return ToCountFast(1);
  }
  const double x_hi = LogCrossingEstimate({fd.K, fd.c0, fd.a, fd.b, fd.N, fd.stride},
                                          static_cast<double>(j1), function, label);
  const double j_est = std::exp(x_hi) / fd.stride;
  if (!(j_est * (1 + kBracketRelWidth) + 2 < 0.25 * static_cast<double>(j_max))) {
    return std::nullopt;
  }
  // The bisection, in double or long double (see kLongDoubleTime).
  auto bisect = [&](const auto& holds) {
    Index lo = static_cast<Index>(std::max(0.0, std::floor(j_est * (1 - kBracketRelWidth)) - 2));
    if (lo < j1) lo = j1;
    while (lo > j1 && holds(lo)) lo = j1 + (lo - j1) / 2;
    Index hi = static_cast<Index>(std::ceil(j_est * (1 + kBracketRelWidth))) + 2;
    if (hi < lo + 1) hi = lo + 1;
    while (!holds(hi)) {
      lo = hi;
      hi = 2 * hi;
      if (hi > j_max) return std::optional<ExactCount>();
    }
    while (hi - lo > 1) {
      const Index mid = lo + (hi - lo) / 2;
      (holds(mid) ? hi : lo) = mid;
    }
    return std::optional<ExactCount>(ToCountFast(hi));
  };
  if (j_est * fd.stride < kLongDoubleTime) return bisect(holds_d);
  const FastCrossing<long double> fld = make_ld();
  return bisect([&](Index j) {
    if (const std::optional<bool> d = FastHolds(fld, j)) return *d;
    return quad_holds(j);
  });
}

std::uint64_t RequireFits(const ExactCount& count, const char* function, const char* label) {
  if (!count.fits_uint64) {
    throw NumericalError(fmt::format("{}: the value is about {:.6e}, beyond 2^64 - 1; use the "
                                     "ExactCount form ({})",
                                     function, count.approx, label),
                         count.approx);
  }
  return count.value;
}

// ln det(s f2 Gamma^{-1}) + ln s and its companions at real T, in quad.
Quad LogDetTerm(const Prepared& P, const Quad& T, const Quad& log_inv_delta) {
  const Quad log_s = P.log_c + log_inv_delta + 2 * log(T + 1);
  const Quad log_f2 = log(P.a * T * T + P.b);
  return P.N * (log_s + log_f2) - P.log_det;  // ln det(s f2 Gamma_sb^{-1})
}

Quad LogS(const Prepared& P, const Quad& T, const Quad& log_inv_delta) {
  return P.log_c + log_inv_delta + 2 * log(T + 1);
}

}  // namespace

FailureProbability FailureProbability::FromDelta(double delta) {
  RequireInInterval("FailureProbability", "delta", delta, {0.0, 1.0, true, true},
                    "prop:estim-bound-all-time");
  FailureProbability out;
  out.from_delta_ = true;
  out.delta_ = delta;
  return out;
}

FailureProbability FailureProbability::FromLogInvDelta(double log_inv_delta) {
  RequireFinitePositive("FailureProbability", "ln(1/delta)", log_inv_delta,
                        "prop:estim-bound-all-time");
  FailureProbability out;
  out.from_delta_ = false;
  out.log_inv_delta_ = log_inv_delta;
  return out;
}

FailureProbability FailureProbability::Halved() const {
  FailureProbability out = *this;
  out.halvings_ += 1;
  return out;
}

double FailureProbability::LogInvDelta() const {
  return static_cast<double>(FailureProbabilityAccess::LogInvDelta(*this));
}

double FailureProbability::Delta() const {
  if (from_delta_) return std::ldexp(delta_, -halvings_);
  return std::exp(-LogInvDelta());
}

GammaSpectrum GammaSbSpectrum(const EstimationInputs& in) {
  const Prepared P = Prepare("GammaSbSpectrum", "assump:bmsb", in);
  GammaSpectrum out;
  out.lambda_min = static_cast<double>(P.lambda_min);
  out.lambda_max = static_cast<double>(P.lambda_max);
  out.log_det = static_cast<double>(P.log_det);
  return out;
}

double E(double T, double delta, const EstimationInputs& in) {
  return E(T, FailureProbability::FromDelta(delta), in);
}

double E(double T, FailureProbability delta, const EstimationInputs& in) {
  const Prepared P = Prepare("E", "def:e", in);
  RequireFiniteAtLeast("E", "T", T, 1.0, "def:e");
  const Quad L = FailureProbabilityAccess::LogInvDelta(delta);
  const Quad TQ(T);
  // Radicand of def:e: (T lambda_min)^{-1} (n + N ln(c_p/p) + ln det(s f2 Gamma^{-1}) + ln s).
  const Quad bracket = P.n + P.N * P.log_cp_over_p + LogDetTerm(P, TQ, L) + LogS(P, TQ, L);
  const Quad e2 = P.noise_factor * bracket / (TQ * P.lambda_min);
  // The ledger's calibrated envelope e/S-hat (S-hat = 1: the paper, exactly).
  return static_cast<double>(sqrt(e2) / Quad(in.hooks.envelope_scale));
}

EBracketParts EBracket(double T, FailureProbability delta, const EstimationInputs& in) {
  const Prepared P = Prepare("EBracket", "def:e", in);
  RequireFiniteAtLeast("EBracket", "T", T, 1.0, "def:e");
  const Quad L = FailureProbabilityAccess::LogInvDelta(delta);
  const Quad TQ(T);
  // (N+1) ln s + N ln f2 - ln det Gamma + n + N ln(c_p/p), ln s = ln(c/delta) + 2 ln(T+1):
  // the bracket of E, regrouped.
  const Quad covering = P.n + P.N * P.log_cp_over_p;
  const Quad union_T = (P.N + 1) * (2 * log(TQ + 1));
  const Quad delta_part = (P.N + 1) * (P.log_c + L);
  const Quad moment = P.N * log(P.a * TQ * TQ + P.b);
  const Quad total = P.n + P.N * P.log_cp_over_p + LogDetTerm(P, TQ, L) + LogS(P, TQ, L);
  EBracketParts out;
  out.covering = static_cast<double>(covering);
  out.union_T = static_cast<double>(union_T);
  out.delta = static_cast<double>(delta_part);
  out.moment_growth = static_cast<double>(moment);
  out.log_det_Gamma_inv = static_cast<double>(-P.log_det);
  out.total = static_cast<double>(total);
  return out;
}

double T0ConditionRhs(double T, FailureProbability delta, const EstimationInputs& in) {
  const Prepared P = Prepare("T0ConditionRhs", "def:T_0", in);
  RequireFiniteAtLeast("T0ConditionRhs", "T", T, 1.0, "def:T_0");
  const Quad L = FailureProbabilityAccess::LogInvDelta(delta);
  const Quad TQ(T);
  const Quad bracket = 2 * P.N * P.log_cp_over_p + LogDetTerm(P, TQ, L) + LogS(P, TQ, L);
  return static_cast<double>(P.burn_in_factor * bracket);
}

namespace {

// The quad crossing of the reference path, made on first need.
template <class Make>
class LazyQuadCrossing {
 public:
  explicit LazyQuadCrossing(Make make) : make_(std::move(make)) {}
  const Crossing& operator()() {
    if (!crossing_) crossing_ = make_();
    return *crossing_;
  }

 private:
  Make make_;
  std::optional<Crossing> crossing_;
};

// The count by the fast path, else by the quad path (LastCrossing). make_fast(tag)
// makes the crossing in the tag's type.
template <class MakeFast, class MakeQuad>
ExactCount CrossingCount(const MakeFast& make_fast, MakeQuad make_quad, const char* function,
                         const char* label) {
  LazyQuadCrossing<MakeQuad> quad(std::move(make_quad));
  const auto make_ld = [&] { return make_fast(static_cast<long double>(0)); };
  if (const std::optional<ExactCount> fast =
          FastLastCrossing(make_fast(0.0), make_ld, quad, function, label)) {
    return *fast;
  }
  return LastCrossing(quad(), function, label);
}

}  // namespace

namespace {
// The ledger's burn-in T_a in place of T_0 (EstimationHooks::burn_in).
ExactCount BurnInCount(std::uint64_t t_a) {
  ExactCount out;
  out.value = t_a;
  out.approx = static_cast<double>(t_a);
  return out;
}
}  // namespace

ExactCount T0Count(FailureProbability delta, const EstimationInputs& in) {
  const Eigen::VectorXd ev = ValidatedSpectrum("T0", "def:T_0", in);
  if (in.hooks.burn_in) return BurnInCount(*in.hooks.burn_in);
  return CrossingCount(
      [&](auto tag) { return MakeFastCrossing<decltype(tag)>(in, ev, delta, true, 0.0, 1); },
      [&] { return T0Crossing(PrepareQuad(in, ev), FailureProbabilityAccess::LogInvDelta(delta)); },
      "T0", "def:T_0");
}

namespace detail {
std::uint64_t QuadFallbackDecisions() { return quad_fallback_decisions; }

ExactCount T0CountQuad(FailureProbability delta, const EstimationInputs& in) {
  const Prepared P = Prepare("T0", "def:T_0", in);
  if (in.hooks.burn_in) return BurnInCount(*in.hooks.burn_in);
  return LastCrossing(T0Crossing(P, FailureProbabilityAccess::LogInvDelta(delta)), "T0", "def:T_0");
}
}  // namespace detail

std::uint64_t T0(FailureProbability delta, const EstimationInputs& in) {
  return RequireFits(T0Count(delta, in), "T0", "def:T_0");
}

std::uint64_t T0(double delta, const EstimationInputs& in) {
  return T0(FailureProbability::FromDelta(delta), in);
}

ExactCount AccuracyBlocksCount(double eps_in, FailureProbability delta, int stride,
                               const EstimationInputs& in) {
  const Eigen::VectorXd ev = ValidatedSpectrum("AccuracyBlocksCount", "def:tau_0'", in);
  RequireFinitePositive("AccuracyBlocksCount", "epsilon", eps_in, "def:tau_0'");
  // e(T)/S-hat <= eps  <=>  e(T) <= S-hat eps (S-hat = 1: eps itself, exactly).
  const double eps = in.hooks.envelope_scale * eps_in;
  RequireAtLeast("AccuracyBlocksCount", "stride", stride, 1, "def:tau_0'");
  return CrossingCount(
      [&](auto tag) { return MakeFastCrossing<decltype(tag)>(in, ev, delta, false, eps, stride); },
      [&] {
        return AccuracyCrossing(PrepareQuad(in, ev), FailureProbabilityAccess::LogInvDelta(delta),
                                eps, stride);
      },
      "AccuracyBlocksCount", "def:tau_0'");
}

namespace detail {
ExactCount AccuracyBlocksCountQuad(double eps_in, FailureProbability delta, int stride,
                                   const EstimationInputs& in) {
  const Prepared P = Prepare("AccuracyBlocksCount", "def:tau_0'", in);
  const double eps = in.hooks.envelope_scale * eps_in;
  return LastCrossing(
      AccuracyCrossing(P, FailureProbabilityAccess::LogInvDelta(delta), eps, stride),
      "AccuracyBlocksCount", "def:tau_0'");
}
}  // namespace detail

std::uint64_t AccuracyTime(double eps, double delta, const EstimationInputs& in) {
  return RequireFits(AccuracyBlocksCount(eps, FailureProbability::FromDelta(delta), 1, in),
                     "AccuracyTime", "eqn:lemma-bound-time-stable-17");
}

}  // namespace boundcheck::bounds
