#include "bounds/noise.h"

#include <Random123/philox.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/special_functions/erf.hpp>
#include <boost/math/special_functions/gamma.hpp>
#include <boost/random/sobol.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "bounds/noise_rqmc.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/noise_law.h"

namespace boundcheck::bounds {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

// Target relative tolerance of the innermost adaptive Gauss-Kronrod integrals;
// each enclosing level of a nested integral uses 10x the tolerance of the level
// inside it, since its integrand is only known to that accuracy. The contracts
// (1e-8, 1e-10 isotropic) leave three orders of magnitude of slack for the
// (pessimistic) |Gauss - Kronrod| error estimate.
constexpr double kQuadratureTol = 1e-13;
// Contract of the deterministic paths: a larger error estimate is a failure.
constexpr double kDeterministicContract = 1e-8;
// Eigenvalues of a covariance below this fraction of the largest are rounding
// noise of the eigen-decomposition (~n eps lambda_max) and are dropped: the
// problem is solved on the range of Sigma. The effect of a dropped eigenvalue
// delta on ln E e^{|X|} is ~ delta/(2 sqrt(lambda_max)) ln(lambda_max/delta).
constexpr double kDropRelative = 1e-14;
// Nonzero eigenvalues this close (relative) count as equal: isotropic path.
// Treating them as equal moves ln E e^{|X|} by less than this relative amount.
constexpr double kIsotropicRelative = 1e-14;
// Tolerances of the input checks on covariances.
constexpr double kSymmetryRelative = 1e-10;
constexpr double kPsdRelative = 1e-10;
// The chi power series is used up to this argument (terms peak at k ~ a^2).
constexpr double kChiSeriesMaxA = 8.0;
// Window half-width (in units of the <= 1 curvature width) of the log-space
// chi quadrature: the log-integrand is 1-strongly concave, so the mass
// outside is below e^{-128} of the total.
constexpr double kChiWindow = 16.0;

using GK = boost::math::quadrature::gauss_kronrod<double, 21>;
using GK31 = boost::math::quadrature::gauss_kronrod<double, 31>;

[[noreturn]] void ThrowInput(const std::string& message) { throw InputError(message); }

std::string Shape(const Eigen::MatrixXd& M) { return fmt::format("{}x{}", M.rows(), M.cols()); }

void RequireFinite(const char* where, const char* name, const Eigen::MatrixXd& M,
                   const char* label) {
  if (!M.allFinite()) {
    ThrowInput(
        fmt::format("{}: {} has a non-finite entry, but must be finite ({})", where, name, label));
  }
}

// Globally adaptive Gauss-Kronrod (the QUADPACK QAG strategy): keep a heap of
// panels, bisect the one with the largest |Gauss - Kronrod| estimate until the
// summed estimate is below tol * |integral| or kMaxPanels bisections are done.
// The work is bounded (unlike depth-first recursion with a halving absolute
// tolerance, which never stops on an integrand computed to finite accuracy),
// and the summed |G - K| is a conservative error estimate for the smooth
// pieces. Adds the error estimate to *error.
//
// `efolds` is an upper bound on how many e-folds the integrand falls over
// [a, b] from its peak (the range of its logarithm), and `peak` says at which
// end the peak is: every caller integrates the exponential of a function that
// is monotone there, or convex with its minimum at a split point. When
// efolds is large, a peak of width ~(b - a) / efolds at an end would fall
// between the 21 nodes of one panel (at efolds ~ 1e4 the rule sees a smooth
// near-zero function, and at ~1e6 exactly zero, so that ln E = -inf), so the
// first panels are graded geometrically, by factors of 4, towards the peak's
// end(s), down to a width of about (b - a) / efolds, before the adaptive
// bisection starts. Below kGradeFromEfolds nothing changes: one first panel.
enum class Peak { kLow, kHigh, kBoth };
constexpr int kMaxPanels = 200;
constexpr double kGradeFromEfolds = 16.0;
constexpr int kMaxGradeLevels = 26;  // widths down to 4^-26 ~ 2e-16 of (b - a): no finer nodes

struct Panel {
  double lo, hi, value, error;
  bool operator<(const Panel& other) const { return error < other.error; }
};

template <class Rule = GK, class F>
double Integrate(F&& f, double a, double b, double* error, double tol, double abs_floor = 0.0,
                 double efolds = 0.0, Peak peak = Peak::kBoth) {
  if (!(b > a)) return 0.0;
  // Boost 1.74's gauss_kronrod<...>::integrate returns as its error the
  // |Kronrod - Gauss| of the integral mapped to [-1, 1], without the factor
  // (hi - lo) / 2 that it applies to the value (gauss_kronrod.hpp,
  // recursive_adaptive_integrate), so the panel's own estimate is that times
  // the half-width. Unscaled, a narrow panel's error stays at the size of its
  // integrand, however narrow, and a sharp peak can never be resolved.
  auto eval = [&](double lo, double hi) {
    double e = 0.0;
    const double v = Rule::integrate(f, lo, hi, 0, 0.0, &e);
    return Panel{lo, hi, v, e * (0.5 * (hi - lo))};
  };
  std::vector<Panel> heap;
  if (efolds > kGradeFromEfolds) {
    const int levels =
        std::min(kMaxGradeLevels, static_cast<int>(std::ceil(0.5 * std::log2(efolds))));
    heap.reserve(2 * levels + 2 + kMaxPanels);
    // Graded ends: [a, a + L 4^-levels], [a + L 4^-levels, a + L 4^{1-levels}], ...
    // up to a + L/4 (L the length that end covers), mirrored at b.
    const bool low = peak != Peak::kHigh, high = peak != Peak::kLow;
    const double length = (low && high) ? 0.5 * (b - a) : (b - a);
    double inner_lo = a, inner_hi = b;
    for (int k = levels; k >= 1; --k) {
      const double w = std::ldexp(length, -2 * k);
      if (low) {
        heap.push_back(eval(inner_lo, a + w));
        inner_lo = a + w;
      }
      if (high) {
        heap.push_back(eval(b - w, inner_hi));
        inner_hi = b - w;
      }
    }
    if (low && high) {
      const double mid = a + length;
      heap.push_back(eval(inner_lo, mid));
      heap.push_back(eval(mid, inner_hi));
    } else {
      heap.push_back(eval(inner_lo, inner_hi));
    }
    std::make_heap(heap.begin(), heap.end());
  } else {
    heap.reserve(kMaxPanels + 1);
    heap.push_back(eval(a, b));
  }
  const std::size_t max_panels = heap.size() + kMaxPanels - 1;
  double total = 0.0, total_error = 0.0;
  for (const Panel& p : heap) {
    total += p.value;
    total_error += p.error;
  }
  while (total_error > std::max(tol * std::abs(total), abs_floor) && heap.size() < max_panels) {
    std::pop_heap(heap.begin(), heap.end());
    const Panel worst = heap.back();
    const double mid = 0.5 * (worst.lo + worst.hi);
    if (!(mid > worst.lo && mid < worst.hi)) {  // cannot bisect further
      std::push_heap(heap.begin(), heap.end());
      break;
    }
    heap.pop_back();
    const Panel left = eval(worst.lo, mid), right = eval(mid, worst.hi);
    heap.push_back(left);
    std::push_heap(heap.begin(), heap.end());
    heap.push_back(right);
    std::push_heap(heap.begin(), heap.end());
    total += left.value + right.value - worst.value;
    total_error += left.error + right.error - worst.error;
  }
  // Re-sum (no drift from the running updates).
  total = 0.0;
  total_error = 0.0;
  for (const Panel& p : heap) {
    total += p.value;
    total_error += p.error;
  }
  *error += total_error;
  return total;
}

// ---------------------------------------------------------------------------
// Mode of a log-average: for a small answer (ln E <= 1) average expm1 of the
// log-integrand so that ln E = log1p(avg) keeps full relative accuracy; for a
// large one average exp(log-integrand - top) with `top` its maximum, so that
// nothing overflows, and ln E = top + ln(avg).
struct LogMode {
  double top;
  bool small;
  double Integrand(double log_value) const {
    return small ? std::expm1(log_value) : std::exp(log_value - top);
  }
  // (value, error) of ln E from the average and its absolute error.
  LogExpectation Finish(double average, double average_error, std::string method) const {
    LogExpectation out;
    if (small) {
      out.value = std::log1p(average);
      out.error_estimate = average_error / (1.0 + average);
    } else {
      out.value = top + std::log(average);
      out.error_estimate = average_error / average + kEps * std::abs(top);
    }
    out.method = std::move(method);
    return out;
  }
};

LogMode MakeLogMode(double top) { return LogMode{top, top <= 1.0}; }

// The relative tolerance an integral of mode.Integrand can reach: the
// log-integrand is known to ~eps |top| absolute, hence the integrand to that
// relative accuracy; asking for less would only make the rule bisect noise.
double ReachableTol(const LogMode& mode) {
  return std::max(kQuadratureTol, 64.0 * kEps * std::abs(mode.top));
}

// Absolute error floor of the integrals of mode.Integrand: in the shifted
// mode the integrand is <= 1 and its integral is not astronomically small, so
// pieces below 1e-100 (e.g. e^{-400} corners of a strongly peaked integrand)
// need no relative accuracy of their own.
double AbsoluteFloor(const LogMode& mode, double tol) { return mode.small ? 0.0 : 1e-100 * tol; }

// Error that the inner integrals of a nested quadrature carry into the outer
// one. The outer rule's weights are positive (Gauss-Kronrod), so if every
// inner value v_i has |error| <= rel v_i + abs, the outer sum carries at most
// rel |outer value| + abs (total weight). Inner integrals resolved to a
// relative accuracy go into `rel`; those that are not (zero or tiny values,
// errors at the absolute floor) into `abs`. Bounded by the plain
// (worst error) x (total weight) as well, and the smaller of the two is used:
// for a peaked integrand the worst inner error sits where the inner values
// are largest, and x (total weight) overstates it by the peak's width.
class InnerErrors {
 public:
  void Add(double value, double error) {
    worst_ = std::max(worst_, error);
    if (value > 0.0 && error <= 1e-3 * value) {
      rel_ = std::max(rel_, error / value);
    } else {
      abs_ = std::max(abs_, error);
    }
  }
  double Bound(double outer_value, double total_weight) const {
    return std::min(worst_ * total_weight, rel_ * std::abs(outer_value) + abs_ * total_weight);
  }

 private:
  double worst_ = 0.0, rel_ = 0.0, abs_ = 0.0;
};

// ---------------------------------------------------------------------------
// Average over the unit sphere S^{k-1} (k = lambda.size() in 1..3) of
// exp(logf(sqrt(sum_i lambda_i u_i^2))), lambda descending and >= 0, logf
// increasing. The integrand is even in every u_i, so the positive orthant
// suffices; with the largest eigenvalue on u_1 and the smallest on the pole,
// every zero (or near-zero) of the radius a(u) lies on the orthant's boundary,
// where the adaptive rule refines, and a(u) is smooth inside.
//   k = 2: u = (cos phi, sin phi), phi in [0, pi/2], weight 2/pi;
//   k = 3: u = (sin t cos p, sin t sin p, cos t), weight (2/pi) sin t dt dp.
template <class LogF>
LogExpectation SphereLogAverage(const Eigen::VectorXd& lambda, LogF&& logf,
                                const std::string& method) {
  const Eigen::Index k = lambda.size();
  BOUNDCHECK_ASSERT(k >= 1 && k <= 3, "SphereLogAverage: dimension must be 1..3");
  const LogMode mode = MakeLogMode(logf(std::sqrt(lambda(0))));
  const double tol = ReachableTol(mode);
  auto F = [&](double a2) { return mode.Integrand(logf(std::sqrt(std::max(a2, 0.0)))); };
  // The radius a(u) is monotone along each coordinate of the orthant (the
  // eigenvalues descend): largest at phi = 0 (and p = 0) and at t = pi/2, so
  // the log-integrand falls from a peak there by at most ln E's range over
  // the sphere: the grading of Integrate.
  const double efolds = mode.small ? 0.0 : mode.top - logf(std::sqrt(lambda(k - 1)));
  double average = 0.0, error = 0.0;
  if (k == 1) {
    average = F(lambda(0));
  } else if (k == 2) {
    const double l0 = lambda(0), l1 = lambda(1);
    auto g = [&](double phi) {
      const double c = std::cos(phi), s = std::sin(phi);
      return F(l0 * c * c + l1 * s * s);
    };
    average = (2.0 / kPi) *
              Integrate(g, 0.0, kPi / 2, &error, tol, AbsoluteFloor(mode, tol), efolds, Peak::kLow);
    error *= 2.0 / kPi;
  } else {
    const double l0 = lambda(0), l1 = lambda(1), l2 = lambda(2);
    InnerErrors inner_errors;
    auto outer = [&](double t) {
      const double st = std::sin(t), ct = std::cos(t);
      auto g = [&](double p) {
        const double c = std::cos(p), s = std::sin(p);
        return F(st * st * (l0 * c * c + l1 * s * s) + l2 * ct * ct);
      };
      double inner_error = 0.0;
      const double inner =
          Integrate(g, 0.0, kPi / 2, &inner_error, tol, AbsoluteFloor(mode, tol), efolds,
                    Peak::kLow);
      inner_errors.Add(inner, inner_error);
      return st * inner;
    };
    average =
        (2.0 / kPi) *
        Integrate(outer, 0.0, kPi / 2, &error, 10.0 * tol, AbsoluteFloor(mode, tol), efolds,
                  Peak::kHigh);
    // The inner errors enter with the weights sin t: int_0^{pi/2} sin t dt = 1.
    error = (2.0 / kPi) * (error + inner_errors.Bound(average * kPi / 2, 1.0));
  }
  return mode.Finish(average, error, method);
}

// ---------------------------------------------------------------------------
// Randomised quasi-Monte Carlo: `shifts` independent random digital shifts
// (XOR of the 64-bit coordinates with Philox4x32 words keyed by `seed`,
// counter (shift, coordinate)) of the first `points` points of Boost's Sobol
// sequence in [0,1)^dim. A digital shift keeps the net structure and makes
// each replicate an unbiased estimate; the replicates are i.i.d., so their
// spread gives the standard error. Replayable from (seed, shift).
struct MeanAndError {
  double mean;
  double standard_error;
  int points = 0;  // per shift
};

std::uint64_t PhiloxBits(std::uint64_t seed, std::uint32_t shift, std::uint32_t coordinate) {
  using Philox = r123::Philox4x32;
  Philox rng;
  Philox::ctr_type counter = {{shift, coordinate, 0x6e6f6973u /* "nois" */, 0}};
  Philox::key_type key = {
      {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)}};
  const Philox::ctr_type out = rng(counter, key);
  return (static_cast<std::uint64_t>(out[0]) << 32) | out[1];
}

// RQMC stops at the first doubling of the points per shift (from kRqmcFirstPoints)
// where the error estimate of ln E (one standard error over the shifts) is below
// kRqmcTargetRel |ln E|, or at options.rqmc_points. The target is 4 times below the
// accuracy the tests ask of RQMC (1e-4 relative, tests/bounds/noise_test.cc); the
// plants of bench_bounds reach 1e-5..7e-5 at the full 8192 points, so the small ones
// stop after 2048..4096 and the large ones use the whole budget, as before.
constexpr double kRqmcTargetRel = 2.5e-5;
constexpr int kRqmcFirstPoints = 1024;

// mean, standard error over the shifts and points per shift of f over the randomly
// shifted Sobol net; `finish` maps (mean, standard error) to the LogExpectation whose
// error decides when to stop (above). The first 2^j points of the net form a digital
// net, so every stage is a proper RQMC estimate; each shift's sum runs over its points
// in order, so a run to options.rqmc_points gives the bits of one without stages.
template <class F, class Finish>
MeanAndError Rqmc(int dim, const NoiseMethodOptions& options, F&& f, const Finish& finish) {
  const int points = options.rqmc_points, shifts = options.rqmc_shifts;
  // The Sobol points as 64-bit integers, computed once; point 0 is the origin
  // (the engine starts after it), so the first 2^j points form a digital net.
  std::vector<std::uint64_t> base(static_cast<std::size_t>(points) * dim, 0);
  boost::random::sobol engine(static_cast<std::size_t>(dim));
  for (int i = 1; i < points; ++i) {
    for (int d = 0; d < dim; ++d) base[static_cast<std::size_t>(i) * dim + d] = engine();
  }
  std::vector<double> sums(shifts, 0.0), x(dim);
  std::vector<std::uint64_t> shift(static_cast<std::size_t>(shifts) * dim);
  for (int r = 0; r < shifts; ++r) {
    for (int d = 0; d < dim; ++d) {
      shift[static_cast<std::size_t>(r) * dim + d] =
          PhiloxBits(options.seed, static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(d));
    }
  }
  int evaluated = 0;
  int next = std::min(points, kRqmcFirstPoints);
  for (;;) {
    for (int r = 0; r < shifts; ++r) {
      const std::uint64_t* sh = shift.data() + static_cast<std::size_t>(r) * dim;
      double sum = sums[r];
      for (int i = evaluated; i < next; ++i) {
        for (int d = 0; d < dim; ++d) {
          const std::uint64_t bits = base[static_cast<std::size_t>(i) * dim + d] ^ sh[d];
          // midpoint of the 2^-53 cell: never exactly 0 or 1
          x[d] = (static_cast<double>(bits >> 11) + 0.5) * 0x1p-53;
        }
        sum += f(x.data());
      }
      sums[r] = sum;
    }
    evaluated = next;
    double mean = 0.0;
    for (double v : sums) mean += v / evaluated;
    mean /= shifts;
    double var = 0.0;
    for (double v : sums) var += (v / evaluated - mean) * (v / evaluated - mean);
    var /= (shifts - 1);
    const MeanAndError out{mean, std::sqrt(var / shifts), evaluated};
    if (evaluated == points) return out;
    const LogExpectation e = finish(out.mean, out.standard_error);
    if (std::isfinite(e.value) && e.error_estimate <= kRqmcTargetRel * std::abs(e.value))
      return out;
    next = std::min(points, 2 * evaluated);
  }
}

void ValidateRqmcOptions(const char* where, const NoiseMethodOptions& options) {
  if (options.rqmc_points < 16) {
    ThrowInput(fmt::format("{}: rqmc_points is {}, but must be >= 16", where, options.rqmc_points));
  }
  if (options.rqmc_shifts < 2) {
    ThrowInput(fmt::format("{}: rqmc_shifts is {}, but must be >= 2", where, options.rqmc_shifts));
  }
}

std::string RqmcName(const NoiseMethodOptions& options, int points, const std::string& what) {
  return fmt::format(
      "randomized QMC ({}): Sobol, {} random digital shifts x {} points, seed {}; error = 1 "
      "standard error",
      what, options.rqmc_shifts, points, options.seed);
}

// Standard normal quantile, used to map Sobol coordinates to Gaussians. In double
// (Boost's default promotes to long double: ~60% of `bounds` at n = 50,
// docs/bounds-cost.md); its error is a few ulp of each coordinate, far below the
// RQMC standard error the estimates carry (~1e-5 relative).
double NormalQuantile(double p) {
  using DoublePolicy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;
  return -std::numbers::sqrt2 * boost::math::erfc_inv(2.0 * p, DoublePolicy());
}

// The table of SinCosTwoPi (bounds/noise_rqmc.h): sin and cos of 2 pi j/256, computed in
// long double and rounded once.
struct TwoPiTable {
  static constexpr int kSize = 256;
  std::array<double, kSize> sin, cos;
  TwoPiTable() {
    for (int j = 0; j < kSize; ++j) {
      const long double t = 2.0L * std::numbers::pi_v<long double> * j / kSize;
      sin[j] = static_cast<double>(std::sin(t));
      cos[j] = static_cast<double>(std::cos(t));
    }
  }
};
const TwoPiTable kTwoPiTable;

// x = (j + f)/256 with j integer and f in [0, 1) (both exact: scaling by a power of
// 2), sin and cos of 2 pi j/256 from the table, those of d = 2 pi f/256 < 0.0246 from
// their Taylor polynomials (the first term left out is below d^9/9! ~ 1e-20), combined
// by the addition theorem. Inline: the RQMC of M_Vbar calls it per point.
inline void SinCosTwoPiInline(double x, double* sin_out, double* cos_out) {
  const TwoPiTable& table = kTwoPiTable;
  const double u = x * TwoPiTable::kSize;
  const int j = std::clamp(static_cast<int>(u), 0, TwoPiTable::kSize - 1);
  const double d = (u - j) * (2.0 * kPi / TwoPiTable::kSize);
  const double d2 = d * d;
  const double sin_d = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
  const double cos_d_m1 = -0.5 * d2 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
  const double S = table.sin[j], C = table.cos[j];
  *sin_out = S + (S * cos_d_m1 + C * sin_d);
  *cos_out = C + (C * cos_d_m1 - S * sin_d);
}

void CheckContract(const char* where, const LogExpectation& result) {
  if (!std::isfinite(result.value) ||
      !(result.error_estimate <= kDeterministicContract * std::abs(result.value))) {
    throw NumericalError(
        fmt::format("{}: {} reached error estimate {:.3g} on the value {:.17g}, above the "
                    "contract {:.0e} relative",
                    where, result.method, result.error_estimate, result.value,
                    kDeterministicContract),
        result.value);
  }
}

// An RQMC estimate is an average of e^(log-integrand - shift) over the
// points; for an integrand peaked far more sharply than the points are
// spaced (a scale of ~1e4 in |R s|, or a noise standard deviation of ~1e5,
// far from the unit scale) every point can underflow and ln E come out -inf.
// That is refused, never returned.
void RequireFiniteRqmc(const char* where, const LogExpectation& result, const char* integrand,
                       double scale) {
  if (std::isfinite(result.value) && std::isfinite(result.error_estimate)) return;
  throw NumericalError(
      fmt::format("{}: {} gave {:.17g} (error estimate {:.3g}): the integrand {} is too sharply "
                  "peaked at this scale ({:.6g}) for the points to resolve",
                  where, result.method, result.value, result.error_estimate, integrand, scale),
      result.value);
}

}  // namespace

// ===========================================================================
// Building blocks

LogExpectation LogMgfChi(int n, double a) {
  if (n < 1) ThrowInput(fmt::format("LogMgfChi: n is {}, but must be >= 1", n));
  if (!(a >= 0.0) || !std::isfinite(a)) {
    ThrowInput(fmt::format("LogMgfChi: a is {}, but must be finite and >= 0", a));
  }
  if (a == 0.0) return {0.0, 0.0, "exact (a = 0)"};
  const double nd = n;
  if (a <= kChiSeriesMaxA) {
    // E e^{a chi} = sum_k a^k E[chi^k]/k!, all terms positive, with
    // E chi^0 = 1, E chi^1 = sqrt(2) Gamma((n+1)/2)/Gamma(n/2) and
    // E chi^k = (n + k - 2) E chi^{k-2}: t_k = t_{k-2} a^2 (n+k-2)/(k(k-1)).
    // Partial sums are rescaled by 2^-800 when they grow past 2^800.
    const double c1 = std::numbers::sqrt2 / boost::math::tgamma_delta_ratio(nd / 2.0, 0.5);
    double t_prev2 = 1.0, t_prev = a * c1, sum = t_prev;  // sum of k >= 1
    double log_scale = 0.0;
    int k = 1;
    for (k = 2; k < 1000000; ++k) {
      const double ratio = a * a * (nd + k - 2.0) / (static_cast<double>(k) * (k - 1.0));
      const double t = t_prev2 * ratio;
      sum += t;
      t_prev2 = t_prev;
      t_prev = t;
      if (sum > 0x1p800) {
        sum *= 0x1p-800;
        t_prev *= 0x1p-800;
        t_prev2 *= 0x1p-800;
        log_scale += 800.0 * std::numbers::ln2;
      }
      // Past the peak the ratios decrease below 1/2: the tail of both
      // interleaved subsequences is below 2 (t_k + t_{k-1}).
      if (ratio < 0.5 && t_prev + t_prev2 <= 1e-18 * sum) break;
    }
    const double value =
        log_scale == 0.0 ? std::log1p(sum) : log_scale + std::log(sum + std::exp(-log_scale));
    return {value, (4.0 + std::log2(static_cast<double>(k))) * kEps * value,
            fmt::format("power series of E e^(a chi_{}) ({} terms)", n, k)};
  }
  // ln E e^{a chi} = ln int_0^inf exp(g(r)) dr - ln(2^{n/2-1} Gamma(n/2)),
  // g(r) = (n-1) ln r - r^2/2 + a r, strictly concave with g'' <= -1, maximal
  // at r* = (a + sqrt(a^2 + 4(n-1)))/2. In d = r - r*,
  //   g(r) - g(r*) = (n-1) log1p(d/r*) + d (a - r*) - d^2/2,
  // free of the cancellation of g(r) - g(r*) for large a; the window
  // d in [max(-r*, -16), 16] holds all but e^{-128} of the mass.
  const double r_star = 0.5 * (a + std::sqrt(a * a + 4.0 * (nd - 1.0)));
  const double g_star = (nd - 1.0) * std::log(r_star) - 0.5 * r_star * r_star + a * r_star;
  auto integrand = [&](double d) {
    const double ratio = d / r_star;
    if (ratio <= -1.0) return 0.0;
    return std::exp((nd - 1.0) * std::log1p(ratio) + d * (a - r_star) - 0.5 * d * d);
  };
  double err = 0.0;
  const double integral =
      Integrate<GK31>(integrand, std::max(-r_star, -kChiWindow), kChiWindow, &err, kQuadratureTol);
  const double log_norm = (nd / 2.0 - 1.0) * std::numbers::ln2 + std::lgamma(nd / 2.0);
  const double value = g_star + std::log(integral) - log_norm;
  const double error =
      err / integral + 4.0 * kEps * (std::abs(g_star) + std::abs(log_norm) + std::abs(value));
  return {value, error,
          fmt::format("Gauss-Kronrod (31-point, adaptive) of the chi_{} density in log space", n)};
}

void SinCosTwoPi(double x, double* sin_out, double* cos_out) {
  SinCosTwoPiInline(x, sin_out, cos_out);
}

// The interpolant of LogMgfChi for the RQMC of M_Wbar (bounds/noise_rqmc.h). On a piece
// with x = (a - mid)/half in [-1, 1], g interpolated at the Chebyshev-Lobatto nodes
// x_j = cos(pi j/N) has the coefficients c_k = (2/N) sum''_j g(x_j) cos(pi j k/N)
// (first and last terms halved, and c_0, c_N halved), p = sum_k c_k T_k(x).
LogMgfChiInterpolant::LogMgfChiInterpolant(int n, double lo, double hi) : n_(n) {
  if (n < 1) ThrowInput(fmt::format("LogMgfChiInterpolant: n is {}, but must be >= 1", n));
  if (!(lo > 0.0) || !std::isfinite(lo) || !(hi >= lo) || !std::isfinite(hi)) {
    ThrowInput(fmt::format(
        "LogMgfChiInterpolant: [lo, hi] is [{}, {}], but must be finite with 0 < lo <= hi", lo,
        hi));
  }
  // A (nearly) single point: a width of 1e-8 relative keeps the pieces well-posed.
  const double width = std::max(hi - lo, 1e-8 * hi);
  if (!Build(lo, lo + width, 0)) {
    exact_ = true;
    pieces_.clear();
    edges_.clear();
    checked_error_ = 0.0;
  }
}

int LogMgfChiInterpolant::max_degree() const {
  int degree = 0;
  for (const Piece& piece : pieces_) degree = std::max(degree, piece.degree);
  return degree;
}

bool LogMgfChiInterpolant::Build(double lo, double hi, int depth) {
  constexpr int N = kNodes;
  const double tol = kRelativeTolerance;
  Piece piece;
  piece.mid = 0.5 * (lo + hi);
  piece.inv_half = 2.0 / (hi - lo);
  const double half = 0.5 * (hi - lo);
  auto at = [&](double x) { return x == -1.0 ? lo : (x == 1.0 ? hi : piece.mid + half * x); };
  std::array<double, N + 1> g{};
  double g_min = kInf;
  for (int j = 0; j <= N; ++j) {
    const double x = j == 0 ? 1.0 : (j == N ? -1.0 : std::cos(kPi * j / N));
    const double a = at(x);
    g[j] = LogMgfChi(n_, a).value / a;
    g_min = std::min(g_min, g[j]);
  }
  for (int k = 0; k <= N; ++k) {
    double sum = 0.0;
    for (int j = 0; j <= N; ++j) {
      const double term = g[j] * std::cos(kPi * ((j * k) % (2 * N)) / N);
      sum += (j == 0 || j == N) ? 0.5 * term : term;
    }
    piece.c[k] = (k == 0 || k == N ? 1.0 : 2.0) * sum / N;
  }
  // Truncate: drop the trailing coefficients while their sum stays below tol/4 of min g.
  int degree = N;
  double dropped = 0.0;
  while (degree > 0 && dropped + std::abs(piece.c[degree]) <= 0.25 * tol * g_min) {
    dropped += std::abs(piece.c[degree]);
    --degree;
  }
  piece.degree = degree;
  bool ok = degree <= N - 4;
  double worst = 0.0;
  if (ok) {
    // The ends and the points halfway in angle between the nodes.
    for (int j = -1; j <= N && ok; ++j) {
      const double x = j == -1 ? -1.0 : (j == N ? 1.0 : std::cos(kPi * (j + 0.5) / N));
      const double a = at(x);
      const double exact = LogMgfChi(n_, a).value;
      const double error = std::abs(Evaluate(piece, a) - exact) / exact;
      worst = std::max(worst, error);
      ok = error <= tol;
    }
  }
  if (ok) {
    if (!pieces_.empty()) edges_.push_back(lo);
    pieces_.push_back(piece);
    checked_error_ = std::max(checked_error_, worst);
    return true;
  }
  if (depth >= kMaxDepth) return false;
  const double mid = 0.5 * (lo + hi);
  return Build(lo, mid, depth + 1) && Build(mid, hi, depth + 1);
}

LogExpectation LogMgfBallRadius(int m, double x) {
  if (m < 1) ThrowInput(fmt::format("LogMgfBallRadius: m is {}, but must be >= 1", m));
  if (!(x >= 0.0) || !std::isfinite(x)) {
    ThrowInput(fmt::format("LogMgfBallRadius: x is {}, but must be finite and >= 0", x));
  }
  if (x == 0.0) return {0.0, 0.0, "exact (x = 0)"};
  const double md = m;
  if (x > 40.0 && x >= 4.0 * md) {
    // Integration by parts m times: G_m(x) = m int_0^1 t^{m-1} e^{xt} dt
    //   = e^x m [sum_{j<m} (-1)^j (m-1)!/(m-1-j)! x^{-j-1}] + m (-1)^m (m-1)! x^{-m}.
    // With x >= 4m the alternating terms shrink by >= 4 each: no cancellation.
    double term = 1.0 / x, h = 0.0;
    for (int j = 0; j < m; ++j) {
      h += (j % 2 == 0 ? 1.0 : -1.0) * term;
      term *= (md - 1.0 - j) / x;
    }
    // The last term carries e^{-x} relative to the others (below 4e-18 for x > 40).
    double last = (m % 2 == 0 ? 1.0 : -1.0) * std::exp(-x);
    for (int j = 1; j <= m; ++j) last *= static_cast<double>(j) / x;  // m! / x^m
    h += last / md;  // m * H = m*(sum) + m*(last/m): keep the factor m outside
    const double value = x + std::log(md * h);
    return {value, 8.0 * kEps * value, fmt::format("integration by parts of G_{}(x)", m)};
  }
  // G_m(x) = sum_k x^k E[rho^k]/k! = sum_k x^k m/((m+k) k!), positive terms,
  // t_k = t_{k-1} x (m+k-1)/((m+k) k).
  double t = 1.0, sum = 0.0, log_scale = 0.0;
  int k = 0;
  for (k = 1; k < 1000000; ++k) {
    const double ratio = x * (md + k - 1.0) / ((md + k) * k);
    t *= ratio;
    sum += t;
    if (sum > 0x1p800) {
      sum *= 0x1p-800;
      t *= 0x1p-800;
      log_scale += 800.0 * std::numbers::ln2;
    }
    if (ratio < 0.5 && t <= 1e-18 * sum) break;
  }
  const double value =
      log_scale == 0.0 ? std::log1p(sum) : log_scale + std::log(sum + std::exp(-log_scale));
  return {value, (4.0 + std::log2(static_cast<double>(k))) * kEps * value,
          fmt::format("power series of G_{}(x) ({} terms)", m, k)};
}

// ===========================================================================
// Covariances

Eigen::MatrixXd SubsampledDisturbanceCovariance(const Eigen::MatrixXd& A,
                                                const Eigen::MatrixXd& Sigma_W, int kappa) {
  constexpr const char* kWhere = "SubsampledDisturbanceCovariance";
  if (A.rows() != A.cols() || A.rows() == 0) {
    ThrowInput(fmt::format("{}: A is {}, but must be square and nonempty (eqn:closed-loop-system)",
                           kWhere, Shape(A)));
  }
  if (Sigma_W.rows() != A.rows() || Sigma_W.cols() != A.rows()) {
    ThrowInput(fmt::format("{}: Sigma_W is {}, but must be {}x{} like A (eqn:closed-loop-system)",
                           kWhere, Shape(Sigma_W), A.rows(), A.rows()));
  }
  if (kappa < 1) {
    ThrowInput(
        fmt::format("{}: kappa is {}, but must be >= 1 (eqn:closed-loop-system)", kWhere, kappa));
  }
  RequireFinite(kWhere, "A", A, "eqn:closed-loop-system");
  RequireFinite(kWhere, "Sigma_W", Sigma_W, "eqn:closed-loop-system");
  // Wbar = sum_i A^i W_{kappa(tau+1)-1-i} with independent W (ERRATA E1).
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(A.rows(), A.cols());
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(A.rows(), A.cols());
  for (int i = 0; i < kappa; ++i) {
    sum += power * Sigma_W * power.transpose();
    power = A * power;
  }
  return 0.5 * (sum + sum.transpose());
}

Eigen::MatrixXd PrintedSubsampledDisturbanceCovariance(const Eigen::MatrixXd& R_star,
                                                       const Eigen::MatrixXd& Sigma_W, int kappa) {
  constexpr const char* kWhere = "PrintedSubsampledDisturbanceCovariance";
  const Eigen::Index n = R_star.rows();
  if (Sigma_W.rows() != n || Sigma_W.cols() != n || n == 0) {
    ThrowInput(fmt::format("{}: Sigma_W is {}, but must be {}x{} (eqn:closed-loop-system)", kWhere,
                           Shape(Sigma_W), n, n));
  }
  if (kappa < 1) {
    ThrowInput(
        fmt::format("{}: kappa is {}, but must be >= 1 (eqn:closed-loop-system)", kWhere, kappa));
  }
  if (R_star.cols() != static_cast<Eigen::Index>(kappa) * n) {
    ThrowInput(fmt::format(
        "{}: R_star is {}, but the printed Wbar = R_* [W; ...; W] type-checks only when m = n, "
        "i.e. R_* is {}x{} (ERRATA E1)",
        kWhere, Shape(R_star), n, kappa * n));
  }
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < kappa; ++j) {
    const Eigen::MatrixXd block = R_star.middleCols(j * n, n);
    sum += block * Sigma_W * block.transpose();
  }
  return 0.5 * (sum + sum.transpose());
}

// ===========================================================================
// Gaussian

LogExpectation LogExpNormGaussian(const Eigen::MatrixXd& Sigma) {
  return LogExpNormGaussian(Sigma, NoiseMethodOptions{});
}

LogExpectation LogExpNormGaussian(const Eigen::MatrixXd& Sigma, const NoiseMethodOptions& options) {
  constexpr const char* kWhere = "LogExpNormGaussian";
  if (Sigma.rows() != Sigma.cols() || Sigma.rows() == 0) {
    ThrowInput(
        fmt::format("{}: Sigma is {}, but must be square and nonempty "
                    "(eqn:closed-loop-system)",
                    kWhere, Shape(Sigma)));
  }
  RequireFinite(kWhere, "Sigma", Sigma, "eqn:closed-loop-system");
  const double scale = Sigma.cwiseAbs().maxCoeff();
  const double asymmetry = (Sigma - Sigma.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > kSymmetryRelative * scale) {
    ThrowInput(
        fmt::format("{}: Sigma has asymmetry {:.3g}, but must be symmetric "
                    "(eqn:closed-loop-system)",
                    kWhere, asymmetry));
  }
  const Eigen::MatrixXd S = 0.5 * (Sigma + Sigma.transpose());
  Eigen::VectorXd eig = SymmetricEigenvalues(S).reverse();  // descending
  const double lambda_max = eig(0);
  if (eig(eig.size() - 1) < -kPsdRelative * std::max(lambda_max, 0.0) || lambda_max < 0.0) {
    ThrowInput(
        fmt::format("{}: Sigma has eigenvalue {:.6g}, but must be positive semidefinite "
                    "(eqn:closed-loop-system)",
                    kWhere, eig(eig.size() - 1)));
  }
  if (lambda_max == 0.0) return {0.0, 0.0, "exact (Sigma = 0)"};
  // Solve on the range of Sigma: keep the eigenvalues above the rounding level.
  Eigen::Index k = 0;
  double dropped_sum = 0.0, dropped_max = 0.0;
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    if (eig(i) > kDropRelative * lambda_max) {
      ++k;
    } else {
      dropped_sum += std::max(eig(i), 0.0);
      dropped_max = std::max(dropped_max, eig(i));
    }
  }
  const Eigen::VectorXd lambda = eig.head(k);
  const double drop_error = dropped_max > 0.0 ? dropped_sum / (2.0 * std::sqrt(lambda_max)) *
                                                    (1.0 + std::log(lambda_max / dropped_max))
                                              : 0.0;
  const int kk = static_cast<int>(k);
  auto logf = [kk](double a) { return LogMgfChi(kk, a).value; };
  const std::string rank_note =
      k < Sigma.rows() ? fmt::format(" (rank {} of {})", k, Sigma.rows()) : std::string();

  LogExpectation result;
  const bool isotropic = lambda(0) - lambda(k - 1) <= kIsotropicRelative * lambda(0);
  if (options.method == NoiseMethod::kRandomizedQmc) {
    ValidateRqmcOptions(kWhere, options);
    // u = z/|z| with z_i = Phi^{-1}(x_i) is uniform on S^{k-1}, and
    // a = |D u| = sqrt(sum lambda_i z_i^2 / |z|^2) in [sqrt(lambda_min), sqrt(lambda_max)]:
    // ln M_k(a) there from the Chebyshev interpolant (relative error <= 1e-14 at its
    // check points), not the series per point. Each point's log-integrand is then off
    // by at most 1e-14 ln M_k(sqrt(lambda_max)) = 1e-14 top, and so is ln E: added to
    // the error.
    const double top = logf(std::sqrt(lambda(0)));
    const LogMode mode = MakeLogMode(top);
    const LogMgfChiInterpolant chi(kk, std::sqrt(lambda(k - 1)), std::sqrt(lambda(0)));
    const double interpolation_error =
        chi.exact() ? 0.0 : LogMgfChiInterpolant::kRelativeTolerance * std::abs(top);
    const double* l = lambda.data();
    const MeanAndError me = Rqmc(
        kk, options,
        [&](const double* x) {
          double z2 = 0.0, q = 0.0;
          for (int i = 0; i < kk; ++i) {
            const double z = NormalQuantile(x[i]);
            z2 += z * z;
            q += l[i] * z * z;
          }
          const double a = z2 > 0.0 ? std::sqrt(q / z2) : std::sqrt(l[0]);
          return mode.Integrand(chi(a));
        },
        [&](double mean, double se) {
          LogExpectation e = mode.Finish(mean, se, std::string());
          e.error_estimate += drop_error + interpolation_error;
          return e;
        });
    result = mode.Finish(
        me.mean, me.standard_error,
        RqmcName(options, me.points,
                 fmt::format("sphere S^{} of M_{}(|D u|){}; M_{} {}", kk - 1, kk, rank_note, kk,
                             chi.exact() ? std::string("by its series")
                                         : fmt::format("by a Chebyshev interpolant, {} piece(s) "
                                                       "of degree <= {}",
                                                       chi.pieces(), chi.max_degree()))));
    result.error_estimate += drop_error + interpolation_error;
    RequireFiniteRqmc(kWhere, result, "e^(|X|)", std::sqrt(lambda(0)));
    return result;
  }
  if (options.method == NoiseMethod::kAuto && isotropic) {
    const double s2 = lambda.mean();
    result = LogMgfChi(kk, std::sqrt(s2));
    result.method = fmt::format("isotropic: ln E e^(s chi_{}), s^2 = {:.17g}{}, by {}", kk, s2,
                                rank_note, result.method);
    result.error_estimate += (lambda(0) - lambda(k - 1)) / lambda(0) * std::abs(result.value);
  } else if (GaussianNormHasQuadrature(static_cast<int>(k))) {
    result = SphereLogAverage(
        lambda, logf,
        fmt::format("sphere quadrature: adaptive Gauss-Kronrod (21-point) over the positive "
                    "orthant of S^{} of M_{}(|D u|){}",
                    k - 1, k, rank_note));
  } else if (options.method == NoiseMethod::kQuadrature) {
    ThrowInput(
        fmt::format("{}: quadrature requested, but Sigma has rank {} > 3; use RQMC "
                    "(eqn:closed-loop-system)",
                    kWhere, k));
  } else {
    NoiseMethodOptions rqmc = options;
    rqmc.method = NoiseMethod::kRandomizedQmc;
    return LogExpNormGaussian(Sigma, rqmc);
  }
  result.error_estimate += drop_error;
  CheckContract(kWhere, result);
  return result;
}

// ===========================================================================
// Uniform excitation

namespace {

// How far the shift of the RQMC log mode may sit above the largest |R s|
// before e^{|R s| - shift} underflows everywhere (e^-700 ~ 1e-304).
constexpr double kRqmcShiftSlack = 600.0;

// max |M x| over x = [x_1; ...; x_kappa] in the product of unit m-balls, from
// below: block coordinate ascent from the top right singular vector. |M x| is
// convex, so replacing every block by the unit vector along its gradient
// block M_j^T M x never decreases it (the linearisation at x is a lower
// bound); it stops when an iteration gains nothing. A local maximum, which is
// all the RQMC shift needs (it only has to be within the exponent range).
double LargestImageNormByAscent(const Eigen::MatrixXd& M, int m) {
  const Eigen::Index kappa = M.cols() / m;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinV);
  Eigen::VectorXd x = svd.matrixV().col(0);
  auto normalise_blocks = [&](Eigen::VectorXd& v) {
    for (Eigen::Index j = 0; j < kappa; ++j) {
      auto block = v.segment(j * m, m);
      const double norm = block.norm();
      if (norm > 0.0) {
        block /= norm;
      } else {
        block.setZero();
        block(0) = 1.0;
      }
    }
  };
  normalise_blocks(x);
  double best = (M * x).norm();
  for (int iteration = 0; iteration < 1000; ++iteration) {
    Eigen::VectorXd g = M.transpose() * (M * x);
    normalise_blocks(g);
    const double value = (M * g).norm();
    if (!(value > best)) break;
    best = value;
    x = g;
  }
  return best;
}

// m = 1, kappa in {2, 3}: E = 2^{-kappa} int_{[-1,1]^kappa} F(|M x|) dx with
// M = C R (n x kappa). The integrand is even, so x_0 in [0, 1] (factor 2).
// Level j integrates x_j for fixed x_0..x_{j-1}, split at the x_j-component
// of the least-squares minimiser of |M x| over x_j, ..., x_{kappa-1}: where
// |M x| is smallest, hence where the integrand has its kink (M x = 0) or
// near-kink. |M x| is evaluated from the vector M x itself (absolute error
// ~eps |M| |x|), never from the quadratic form x^T M^T M x, whose rounding
// near a zero would put sqrt(eps)-sized noise into the integrand.
class CubeIntegrator {
 public:
  CubeIntegrator(const Eigen::MatrixXd& M, const LogMode& mode) : M_(M), mode_(mode) {
    const int kappa = static_cast<int>(M.cols());
    split_rows_.resize(kappa);
    for (int j = 1; j < kappa; ++j) {
      // y* = -pinv(M_{:, j:}) M_{:, :j} x_prefix minimises |M x| over the trailing block.
      split_rows_[j] = -(PseudoInverse(M.rightCols(kappa - j)) * M.leftCols(j)).row(0).transpose();
    }
  }

  double Integrate(double* error) {
    const int kappa = static_cast<int>(M_.cols());
    std::vector<double> x(kappa, 0.0), prefix(M_.rows(), 0.0);
    const double value = Level(0, x, prefix, error);
    const double factor = 2.0 / std::ldexp(1.0, kappa);
    *error *= factor;
    return value * factor;
  }

 private:
  // prefix = sum_{i<j} M_i x_i. Adds to *error the rule's own estimate plus
  // (worst error of the inner integrals) x (length of the interval).
  double Level(int j, std::vector<double>& x, const std::vector<double>& prefix, double* error) {
    const int kappa = static_cast<int>(M_.cols());
    const Eigen::Index n = M_.rows();
    double lo = -1.0, split = 0.0;
    if (j == 0) {
      lo = 0.0;  // symmetry
    } else {
      for (int i = 0; i < j; ++i) split += split_rows_[j](i) * x[i];
    }
    if (j == kappa - 1) {
      auto f = [&](double t) {
        double norm2 = 0.0;
        for (Eigen::Index r = 0; r < n; ++r) {
          const double y = prefix[r] + M_(r, j) * t;
          norm2 += y * y;
        }
        return mode_.Integrand(std::sqrt(norm2));
      };
      return Split(f, j, lo, split, error, ReachableTol(mode_));
    }
    std::vector<double> next(n);
    InnerErrors inner_errors;
    auto f = [&](double t) {
      x[j] = t;
      for (Eigen::Index r = 0; r < n; ++r) next[r] = prefix[r] + M_(r, j) * t;
      double inner_error = 0.0;
      const double inner = Level(j + 1, x, next, &inner_error);
      inner_errors.Add(inner, inner_error);
      x[j] = 0.0;
      return inner;
    };
    const double value =
        Split(f, j, lo, split, error, ReachableTol(mode_) * std::pow(10.0, kappa - 1 - j));
    *error += inner_errors.Bound(value, 1.0 - lo);
    return value;
  }

  // The log-integrand |M x| (and, at the outer levels, the log of the inner
  // integral) is |M_j|-Lipschitz and convex in x_j, smallest near the split,
  // so it falls at most |M_j| (hi - lo) e-folds over [lo, hi] from a peak at
  // the end away from the split: the grading of Integrate.
  template <class F>
  double Split(F&& f, int j, double lo, double split, double* error, double tol) {
    const double hi = 1.0;
    const double floor = AbsoluteFloor(mode_, tol);
    const double slope = mode_.small ? 0.0 : column_norms_(j);
    if (split > lo + 1e-12 && split < hi - 1e-12) {
      return bounds::Integrate(f, lo, split, error, tol, floor, slope * (split - lo), Peak::kLow) +
             bounds::Integrate(f, split, hi, error, tol, floor, slope * (hi - split), Peak::kHigh);
    }
    // x_0 on [0, 1]: even and log-convex, so smallest at 0 and peaked at 1.
    // A split outside (lo, hi): monotone, the peak at either end.
    return bounds::Integrate(f, lo, hi, error, tol, floor, slope * (hi - lo),
                             j == 0 ? Peak::kHigh : Peak::kBoth);
  }

  Eigen::MatrixXd M_;
  LogMode mode_;
  std::vector<Eigen::VectorXd> split_rows_;
  Eigen::VectorXd column_norms_ = M_.colwise().norm().transpose();
};

}  // namespace

LogExpectation LogExpNormUniformBallImage(const Eigen::MatrixXd& R, int m, double C) {
  return LogExpNormUniformBallImage(R, m, C, NoiseMethodOptions{});
}

LogExpectation LogExpNormUniformBallImage(const Eigen::MatrixXd& R, int m, double C,
                                          const NoiseMethodOptions& options) {
  constexpr const char* kWhere = "LogExpNormUniformBallImage";
  if (m < 1)
    ThrowInput(fmt::format("{}: m is {}, but must be >= 1 (assump:exciting-noise)", kWhere, m));
  if (R.rows() == 0 || R.cols() == 0 || R.cols() % m != 0) {
    ThrowInput(
        fmt::format("{}: R is {}, but must be n x (kappa m) with m = {} and kappa >= 1 "
                    "(eqn:closed-loop-system)",
                    kWhere, Shape(R), m));
  }
  if (!(C > 0.0) || !std::isfinite(C)) {
    ThrowInput(
        fmt::format("{}: C is {}, but must be finite and > 0 (assump:exciting-noise)", kWhere, C));
  }
  RequireFinite(kWhere, "R", R, "eqn:closed-loop-system");
  const int kappa = static_cast<int>(R.cols() / m);
  const int km = kappa * m;
  if (R.cwiseAbs().maxCoeff() == 0.0) return {0.0, 0.0, "exact (R = 0)"};
  const Eigen::MatrixXd M = C * R;  // |R s| = |M x| for s = C x, x in the unit balls

  const bool deterministic_possible = UniformImageHasQuadrature(kappa, m);
  const bool use_rqmc = options.method == NoiseMethod::kRandomizedQmc ||
                        (options.method == NoiseMethod::kAuto && !deterministic_possible);
  if (!use_rqmc && !deterministic_possible) {
    ThrowInput(
        fmt::format("{}: quadrature requested, but kappa m = {} > 3 (kappa = {}, m = {}); "
                    "use RQMC (eqn:closed-loop-system)",
                    kWhere, km, kappa, m));
  }

  if (use_rqmc) {
    ValidateRqmcOptions(kWhere, options);
    // |R S| <= C sum_j ||R_j||: the shift of the log mode, unless that bound
    // is so far above the largest |R S| that e^{|R S| - shift} would underflow
    // at every point (the triangle inequality's slack grows with the scale:
    // B = 2e4 I on a 3x2 plant gave ln E = -inf). Then the shift is the
    // largest |R S| found by ascent, and a point above it by more than the
    // exponent range makes the estimate infinite, which is refused below.
    double top = 0.0;
    for (int j = 0; j < kappa; ++j) top += C * SpectralNorm(R.middleCols(j * m, m));
    if (top > kRqmcShiftSlack) {
      const double ascent = LargestImageNormByAscent(M, m);
      if (top - ascent > kRqmcShiftSlack) top = ascent;
    }
    const LogMode mode = MakeLogMode(top);
    // Coordinates per ball: m = 1: s = 2x - 1; m = 2: polar (r = sqrt(x1),
    // angle 2 pi x2); m >= 3: direction of m normals and r = x_{m+1}^{1/m}.
    // Per point no allocation: s and R s in buffers, M column by column.
    const int per_ball = m == 1 ? 1 : (m == 2 ? 2 : m + 1);
    const Eigen::Index n = M.rows();
    std::vector<double> s(km), y(n);
    const double* Md = M.data();  // column-major, n x km
    const MeanAndError me = Rqmc(
        kappa * per_ball, options,
        [&](const double* x) {
          for (int j = 0; j < kappa; ++j) {
            const double* xb = x + j * per_ball;
            if (m == 1) {
              s[j] = 2.0 * xb[0] - 1.0;
            } else if (m == 2) {
              const double r = std::sqrt(xb[0]);
              double sin_phi, cos_phi;
              SinCosTwoPiInline(xb[1], &sin_phi, &cos_phi);
              s[2 * j] = r * cos_phi;
              s[2 * j + 1] = r * sin_phi;
            } else {
              double z2 = 0.0;
              for (int i = 0; i < m; ++i) {
                const double z = NormalQuantile(xb[i]);
                s[j * m + i] = z;
                z2 += z * z;
              }
              const double r = std::pow(xb[m], 1.0 / m);
              const double scale = z2 > 0.0 ? r / std::sqrt(z2) : 0.0;
              for (int i = 0; i < m; ++i) s[j * m + i] *= scale;
            }
          }
          std::fill(y.begin(), y.end(), 0.0);
          for (int c = 0; c < km; ++c) {
            const double* col = Md + static_cast<std::size_t>(c) * n;
            const double sc = s[c];
            for (Eigen::Index r = 0; r < n; ++r) y[r] += col[r] * sc;
          }
          double norm2 = 0.0;
          for (Eigen::Index r = 0; r < n; ++r) norm2 += y[r] * y[r];
          return mode.Integrand(std::sqrt(norm2));
        },
        [&](double mean, double se) { return mode.Finish(mean, se, std::string()); });
    LogExpectation rqmc = mode.Finish(
        me.mean, me.standard_error,
        RqmcName(options, me.points, fmt::format("product of {} uniform {}-balls", kappa, m)));
    RequireFiniteRqmc(kWhere, rqmc, "e^(|R s|)", top);
    return rqmc;
  }

  LogExpectation result;
  if (kappa == 1) {
    // S uniform in the m-ball of radius C: S = C rho u, rho with density
    // m r^{m-1}, u uniform on S^{m-1}: E e^{|R S|} = E_u G_m(|sqrt(G) u|).
    // lambda = squared singular values of M (descending), padded with zeros to m.
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues();
    Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m);
    lambda.head(sv.size()) = sv.cwiseAbs2();
    auto logf = [m](double a) { return LogMgfBallRadius(m, a).value; };
    result = SphereLogAverage(
        lambda, logf,
        m == 1 ? std::string("exact radial formula ln((e^x - 1)/x), x = C|R|")
               : fmt::format("sphere quadrature: adaptive Gauss-Kronrod (21-point) over the "
                             "positive orthant of S^{} of the radial mgf G_{}(C |R u|)",
                             m - 1, m));
  } else {
    // m = 1, kappa in {2, 3}.
    double top = 0.0;  // max over the cube's vertices of |M x| (convex: attained there)
    for (int mask = 0; mask < (1 << kappa); ++mask) {
      Eigen::VectorXd v(kappa);
      for (int j = 0; j < kappa; ++j) v(j) = (mask >> j) & 1 ? 1.0 : -1.0;
      top = std::max(top, (M * v).norm());
    }
    const LogMode mode = MakeLogMode(top);
    CubeIntegrator cube(M, mode);
    double error = 0.0;
    const double average = cube.Integrate(&error);
    result =
        mode.Finish(average, error,
                    fmt::format("cube quadrature: nested adaptive Gauss-Kronrod (21-point) over "
                                "[-C, C]^{}, split where |R s| is smallest",
                                kappa));
  }
  CheckContract(kWhere, result);
  return result;
}

double TraceSigmaVUniformBall(int m, double C) {
  if (m < 1)
    ThrowInput(fmt::format(
        "TraceSigmaVUniformBall: m is {}, but must be >= 1 (assump:exciting-noise)", m));
  if (!(C >= 0.0) || !std::isfinite(C)) {
    ThrowInput(
        fmt::format("TraceSigmaVUniformBall: C is {}, but must be finite and >= 0 "
                    "(assump:exciting-noise)",
                    C));
  }
  // E|V|^2 = C^2 E rho^2 with rho density m r^{m-1}: E rho^2 = m/(m+2).
  return static_cast<double>(m) * C * C / (m + 2.0);
}

// ===========================================================================

NoiseConstants ComputeNoiseConstants(const Problem& problem, const Eigen::MatrixXd& R_star) {
  constexpr const char* kWhere = "ComputeNoiseConstants";
  const int n = problem.n(), m = problem.m();
  if (R_star.rows() != n || R_star.cols() != static_cast<Eigen::Index>(problem.kappa) * m) {
    ThrowInput(
        fmt::format("{}: R_star is {}, but must be {}x{} = n x (kappa m) "
                    "(assump:reachable)",
                    kWhere, Shape(R_star), n, problem.kappa * m));
  }
  NoiseConstants out;
  out.Sigma_Wbar = SubsampledDisturbanceCovariance(problem.A, problem.Sigma_W, problem.kappa);
  out.tr_Sigma_W = problem.Sigma_W.trace();
  // One case per law of lib/noise_law.h, no default: a new law does not compile
  // until its constants are here; a value outside the enums is refused below.
  bool w_known = false, v_known = false;
  switch (problem.w_law) {
    case DisturbanceLaw::kGaussian: {
      w_known = true;
      out.w_detail = LogExpNormGaussian(out.Sigma_Wbar);
      out.M_Wbar = out.w_detail.value;
      const double lambda_max =
          SymmetricEigenvalues(0.5 * (problem.Sigma_W + problem.Sigma_W.transpose())).maxCoeff();
      if (problem.w_subgaussian_proxy.has_value()) {
        const double given = *problem.w_subgaussian_proxy;
        if (!(given >= lambda_max * (1.0 - 1e-12))) {
          ThrowInput(
              fmt::format("{}: subgaussian_proxy is {}, but must be >= lambda_max(Sigma_W) "
                          "= {} for Gaussian W (ERRATA E4)",
                          kWhere, given, lambda_max));
        }
        out.subgaussian_proxy = given;
      } else {
        out.subgaussian_proxy = lambda_max;
      }
      break;
    }
    case DisturbanceLaw::kStudentT:
      w_known = true;
      out.M_Wbar = kInf;
      out.w_detail = {kInf, 0.0,
                      "none: Student-t W has no moment generating function, so M_Wbar = +inf "
                      "(outside assump:disturbance)"};
      out.subgaussian_proxy = std::nullopt;
      break;
  }
  switch (problem.v_law) {
    case ExcitationLaw::kUniformBall:
      v_known = true;
      out.v_detail = LogExpNormUniformBallImage(R_star, m, problem.C);
      out.M_Vbar = out.v_detail.value;
      out.tr_Sigma_V = TraceSigmaVUniformBall(m, problem.C);
      break;
  }
  if (!w_known || !v_known) {
    ThrowInput(fmt::format("{}: the {} law is '{}', which has no constants (lib/noise_law.h)",
                           kWhere, w_known ? "excitation" : "disturbance",
                           w_known ? ToString(problem.v_law) : ToString(problem.w_law)));
  }
  return out;
}

}  // namespace boundcheck::bounds
