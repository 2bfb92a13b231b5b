#pragma once
// Internal to bounds/noise_constants.cc and bounds/noise_uniform_ball.cc, the two halves of the noise
// constants (bounds/noise_constants.h); no other file includes it. The numerical machinery both
// halves use: the adaptive Gauss-Kronrod rule with its graded first panels, the log
// mode that keeps e^{|X|} in range, the sphere average, the randomised QMC driver and
// the contracts every result is held to.
//
// It is an unnamed namespace on purpose: each half gets these with internal linkage,
// as when the halves were one file, so the compiler inlines them (and contracts their
// products into FMAs) exactly as it did then, and the constants keep their bits.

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
#include <string>
#include <vector>

#include "bounds/noise_constants.h"
#include "bounds/detail/noise_rqmc.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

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
// A power series is summed until its remaining tail, bounded by the last terms,
// is below this fraction of the sum (under half an ulp: the sum no longer moves).
constexpr double kSeriesTailRelative = 1e-18;
// Pieces of a shifted-mode integral below this fraction of its tolerance need
// no relative accuracy of their own (AbsoluteFloor).
constexpr double kNegligibleRelative = 1e-100;
// The chi power series is used up to this argument (terms peak at k ~ a^2).
constexpr double kChiSeriesMaxA = 8.0;
// Window half-width (in units of the <= 1 curvature width) of the log-space
// chi quadrature: the log-integrand is 1-strongly concave, so the mass
// outside is below e^{-128} of the total.
constexpr double kChiWindow = 16.0;

using GK = boost::math::quadrature::gauss_kronrod<double, 21>;
using GK31 = boost::math::quadrature::gauss_kronrod<double, 31>;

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

[[maybe_unused]] LogMode MakeLogMode(double top) { return LogMode{top, top <= 1.0}; }

// The relative tolerance an integral of mode.Integrand can reach: the
// log-integrand is known to ~eps |top| absolute, hence the integrand to that
// relative accuracy; asking for less would only make the rule bisect noise.
[[maybe_unused]] double ReachableTol(const LogMode& mode) {
  return std::max(kQuadratureTol, 64.0 * kEps * std::abs(mode.top));
}

// Absolute error floor of the integrals of mode.Integrand: in the shifted
// mode the integrand is <= 1 and its integral is not astronomically small, so
// pieces below 1e-100 (e.g. e^{-400} corners of a strongly peaked integrand)
// need no relative accuracy of their own.
[[maybe_unused]] double AbsoluteFloor(const LogMode& mode, double tol) {
  return mode.small ? 0.0 : kNegligibleRelative * tol;
}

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
  // An inner value counts as resolved to a relative accuracy when its error is
  // at most this fraction of it.
  static constexpr double kResolvedRelative = 1e-3;

  void Add(double value, double error) {
    worst_ = std::max(worst_, error);
    if (value > 0.0 && error <= kResolvedRelative * value) {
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
      const double inner = Integrate(g, 0.0, kPi / 2, &inner_error, tol, AbsoluteFloor(mode, tol),
                                     efolds, Peak::kLow);
      inner_errors.Add(inner, inner_error);
      return st * inner;
    };
    average = (2.0 / kPi) * Integrate(outer, 0.0, kPi / 2, &error, 10.0 * tol,
                                      AbsoluteFloor(mode, tol), efolds, Peak::kHigh);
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

[[maybe_unused]] std::uint64_t PhiloxBits(std::uint64_t seed, std::uint32_t shift,
                                          std::uint32_t coordinate) {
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

[[maybe_unused]] void ValidateRqmcOptions(const char* where, const NoiseMethodOptions& options) {
  RequireAtLeast(where, "rqmc_points", options.rqmc_points, 16);
  RequireAtLeast(where, "rqmc_shifts", options.rqmc_shifts, 2);
}

[[maybe_unused]] std::string RqmcName(const NoiseMethodOptions& options, int points,
                                      const std::string& what) {
  return fmt::format(
      "randomized QMC ({}): Sobol, {} random digital shifts x {} points, seed {}; error = 1 "
      "standard error",
      what, options.rqmc_shifts, points, options.seed);
}

// Standard normal quantile, used to map Sobol coordinates to Gaussians. In double
// (Boost's default promotes to long double: ~60% of `bounds` at n = 50,
// docs/bounds-cost.md); its error is a few ulp of each coordinate, far below the
// RQMC standard error the estimates carry (~1e-5 relative).
[[maybe_unused]] double NormalQuantile(double p) {
  using DoublePolicy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;
  return -std::numbers::sqrt2 * boost::math::erfc_inv(2.0 * p, DoublePolicy());
}

// The table of SinCosTwoPi (bounds/detail/noise_rqmc.h): sin and cos of 2 pi j/256, computed in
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

[[maybe_unused]] void CheckContract(const char* where, const LogExpectation& result) {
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
[[maybe_unused]] void RequireFiniteRqmc(const char* where, const LogExpectation& result,
                                        const char* integrand, double scale) {
  if (std::isfinite(result.value) && std::isfinite(result.error_estimate)) return;
  throw NumericalError(
      fmt::format("{}: {} gave {:.17g} (error estimate {:.3g}): the integrand {} is too sharply "
                  "peaked at this scale ({:.6g}) for the points to resolve",
                  where, result.method, result.value, result.error_estimate, integrand, scale),
      result.value);
}

}  // namespace
}  // namespace boundcheck::bounds
