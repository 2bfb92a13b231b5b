#include "bounds/estimation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <boost/math/constants/constants.hpp>
#include <boost/multiprecision/cpp_bin_float.hpp>
#include <fmt/format.h>

#include "lib/errors.h"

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

[[noreturn]] void Fail(const char* function, const std::string& what, const char* label) {
  throw InputError(fmt::format("{}: {} ({})", function, what, label));
}

void RequireFinite(const char* function, const char* label, const char* name, double v,
                   double lo, bool lo_open) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo);
  if (!ok) {
    Fail(function, fmt::format("{} is {}, but must be finite and {} {}", name, v,
                               lo_open ? ">" : ">=", lo),
         label);
  }
}

Prepared Prepare(const char* function, const char* label, const EstimationInputs& in) {
  if (in.n < 1) Fail(function, fmt::format("n is {}, but must be >= 1", in.n), label);
  if (in.m < 1) Fail(function, fmt::format("m is {}, but must be >= 1", in.m), label);
  if (in.k < 1) Fail(function, fmt::format("k is {}, but must be >= 1", in.k), label);
  if (!(in.p > 0.0 && in.p <= 1.0)) {
    Fail(function, fmt::format("p is {}, but must be in (0, 1]", in.p), label);
  }
  RequireFinite(function, label, "sigma2", in.sigma2, 0.0, true);
  RequireFinite(function, label, "tr_Sigma_V", in.tr_Sigma_V, 0.0, false);
  RequireFinite(function, label, "tr_Sigma_W", in.tr_Sigma_W, 0.0, false);
  RequireFinite(function, label, "norm_B", in.norm_B, 0.0, false);
  RequireFinite(function, label, "D", in.D, 0.0, true);
  RequireFinite(function, label, "norm_x0", in.norm_x0, 0.0, false);
  RequireFinite(function, label, "constants.c_err", in.constants.c_err, 0.0, true);
  RequireFinite(function, label, "constants.c_T", in.constants.c_T, 0.0, true);
  if (!(std::isfinite(in.constants.c_p) && in.constants.c_p >= in.p)) {
    Fail(function,
         fmt::format("constants.c_p is {}, but must be finite and >= p = {}", in.constants.c_p,
                     in.p),
         label);
  }
  const int N = in.n + in.m;
  const Eigen::MatrixXd& G = in.Gamma_sb;
  if (G.rows() != N || G.cols() != N) {
    Fail(function,
         fmt::format("Gamma_sb is {}x{}, but must be (n+m)x(n+m) = {}x{}", G.rows(), G.cols(), N,
                     N),
         label);
  }
  if (!G.allFinite()) Fail(function, "Gamma_sb has a non-finite entry", label);
  const double asym = (G - G.transpose()).cwiseAbs().maxCoeff();
  const double scale = G.cwiseAbs().maxCoeff();
  // Symmetric up to rounding of whoever formed it (16 ulps of the largest entry).
  if (asym > 16.0 * std::numeric_limits<double>::epsilon() * scale) {
    Fail(function, fmt::format("Gamma_sb is not symmetric (max |G - G^T| = {})", asym), label);
  }
  const Eigen::MatrixXd S = 0.5 * (G + G.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(S, Eigen::EigenvaluesOnly);
  if (solver.info() != Eigen::Success) {
    throw NumericalError(fmt::format("{}: eigenvalues of Gamma_sb did not converge ({})", function,
                                     label),
                         0.0);
  }
  const Eigen::VectorXd ev = solver.eigenvalues();  // ascending
  if (!(ev(0) > 0.0)) {
    Fail(function, fmt::format("Gamma_sb has eigenvalue {}, but must be positive definite", ev(0)),
         label);
  }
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
  out.log_cp_over_p = log(Quad(in.constants.c_p) / Quad(in.p));
  out.log_c = log(UnionBoundConstant());
  const Quad p2 = Quad(in.p) * Quad(in.p);
  out.noise_factor = Quad(in.constants.c_err) * Quad(in.constants.c_err) * Quad(in.sigma2) / p2;
  out.burn_in_factor = Quad(in.constants.c_T) * Quad(in.k) / p2;
  return out;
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

// ln phi(e^x) in double, overflow-free for any x >= 0 (T = e^x >= 1).
double LogPhiAtLogT(const Crossing& c, double x) {
  const double a = static_cast<double>(c.a), b = static_cast<double>(c.b);
  const double log_t_plus_1 = x + std::log1p(std::exp(-x));
  const double log_f2 = a > 0.0 ? 2.0 * x + std::log(a) + std::log1p(b / a * std::exp(-2.0 * x))
                                : std::log(b);
  const double phi =
      static_cast<double>(c.c0) + 2.0 * (c.N + 1) * log_t_plus_1 + c.N * log_f2;
  return std::log(phi);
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
  // Double-precision estimate of the real crossing t*: psi(x) = x - ln K - ln phi(e^x)
  // is strictly increasing for x >= ln T_1 (Claim 1) and psi(ln T_1) < 0.
  const double log_K = std::log(static_cast<double>(c.K));
  auto psi = [&](double x) { return x - log_K - LogPhiAtLogT(c, x); };
  const double x_lo0 = std::log(static_cast<double>(c.stride * j1));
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

void RequireT(const char* function, const char* label, double T) {
  if (!(std::isfinite(T) && T >= 1.0)) {
    Fail(function, fmt::format("T is {}, but must be finite and >= 1", T), label);
  }
}

}  // namespace

FailureProbability FailureProbability::FromDelta(double delta) {
  if (!(delta > 0.0 && delta < 1.0)) {
    throw InputError(fmt::format(
        "FailureProbability: delta is {}, but must be in (0, 1) (prop:estim-bound-all-time)",
        delta));
  }
  FailureProbability out;
  out.from_delta_ = true;
  out.delta_ = delta;
  return out;
}

FailureProbability FailureProbability::FromLogInvDelta(double log_inv_delta) {
  if (!(std::isfinite(log_inv_delta) && log_inv_delta > 0.0)) {
    throw InputError(fmt::format("FailureProbability: ln(1/delta) is {}, but must be finite and "
                                 "> 0 (prop:estim-bound-all-time)",
                                 log_inv_delta));
  }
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
  RequireT("E", "def:e", T);
  const Quad L = FailureProbabilityAccess::LogInvDelta(delta);
  const Quad TQ(T);
  // Radicand of def:e: (T lambda_min)^{-1} (n + N ln(c_p/p) + ln det(s f2 Gamma^{-1}) + ln s).
  const Quad bracket = P.n + P.N * P.log_cp_over_p + LogDetTerm(P, TQ, L) + LogS(P, TQ, L);
  const Quad e2 = P.noise_factor * bracket / (TQ * P.lambda_min);
  return static_cast<double>(sqrt(e2));
}

double T0ConditionRhs(double T, FailureProbability delta, const EstimationInputs& in) {
  const Prepared P = Prepare("T0ConditionRhs", "def:T_0", in);
  RequireT("T0ConditionRhs", "def:T_0", T);
  const Quad L = FailureProbabilityAccess::LogInvDelta(delta);
  const Quad TQ(T);
  const Quad bracket = 2 * P.N * P.log_cp_over_p + LogDetTerm(P, TQ, L) + LogS(P, TQ, L);
  return static_cast<double>(P.burn_in_factor * bracket);
}

ExactCount T0Count(FailureProbability delta, const EstimationInputs& in) {
  const Prepared P = Prepare("T0", "def:T_0", in);
  const Crossing c = T0Crossing(P, FailureProbabilityAccess::LogInvDelta(delta));
  return LastCrossing(c, "T0", "def:T_0");
}

std::uint64_t T0(FailureProbability delta, const EstimationInputs& in) {
  return RequireFits(T0Count(delta, in), "T0", "def:T_0");
}

std::uint64_t T0(double delta, const EstimationInputs& in) {
  return T0(FailureProbability::FromDelta(delta), in);
}

ExactCount AccuracyBlocksCount(double eps, FailureProbability delta, int stride,
                               const EstimationInputs& in) {
  const Prepared P = Prepare("AccuracyBlocksCount", "def:tau_0'", in);
  if (!(std::isfinite(eps) && eps > 0.0)) {
    Fail("AccuracyBlocksCount", fmt::format("epsilon is {}, but must be finite and > 0", eps),
         "def:tau_0'");
  }
  if (stride < 1) {
    Fail("AccuracyBlocksCount", fmt::format("stride is {}, but must be >= 1", stride),
         "def:tau_0'");
  }
  const Crossing c = AccuracyCrossing(P, FailureProbabilityAccess::LogInvDelta(delta), eps, stride);
  return LastCrossing(c, "AccuracyBlocksCount", "def:tau_0'");
}

std::uint64_t AccuracyTime(double eps, double delta, const EstimationInputs& in) {
  return RequireFits(AccuracyBlocksCount(eps, FailureProbability::FromDelta(delta), 1, in),
                     "AccuracyTime", "eqn:lemma-bound-time-stable-17");
}

}  // namespace boundcheck::bounds
