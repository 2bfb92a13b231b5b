#include "bounds/bmsb.h"
#include "bounds/detail/bmsb_fast.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <memory>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <type_traits>
#include <unordered_map>
#include <utility>

#include <boost/math/special_functions/beta.hpp>
#include <boost/math/special_functions/erf.hpp>
#include <fmt/format.h>
#include <nlopt.hpp>

#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

// Floating-point margins. They are conservative statements, not interval
// arithmetic: Boost's erfc/ibeta and std::exp are accurate to a few ulp, and every
// formula below is a handful of operations on numbers of size at most `scale`;
// 64 eps * scale + an absolute floor covers that with a wide safety factor.
constexpr double kFpAbsolute = 1e-13;
double FpMargin(double scale) { return kFpAbsolute + 64.0 * kEps * std::abs(scale); }

// Below this ratio beta/alpha (m = 1) the two-sided tail is 2 Phic(r/alpha) up to the
// midpoint-rule remainder 0.0202 (2 beta/alpha)^2 (see UniformTail).
constexpr double kMidpointRatio = 1e-5;
// Below this ratio beta/alpha (m >= 2) the tail is enclosed by the bounded-perturbation
// bracket [2 Phic(r/alpha), 2 Phic((r-beta)/alpha)].
constexpr double kSmallBetaRatio = 1e-6;
// Below this ratio alpha/beta the Gaussian part is treated as a bounded perturbation.
constexpr double kSmallAlphaRatio = 1e-12;
// |Z| <= kGaussCut except on an event of probability 2 Phic(kGaussCut) ~ 1.5e-23.
constexpr double kGaussCut = 10.0;
// m >= 2 quadrature: at most this many intervals (then the enclosure is just wider).
constexpr int kMaxQuadIntervals = 4000;
// Smallest cell of theta that is still bisected.
constexpr double kMinCellWidth = 1e-13;

// erfc(z) for z >= kErfcZero is below half the smallest subnormal (erfc(27.3) < 4e-326),
// so Boost's value (long double, rounded to double) is exactly 0; for z <= -kErfcTwo it
// is 2 - erfc(6) rounded, exactly 2. Both are pinned by bmsb_fast_test.cc.
constexpr double kErfcZero = 27.3;
constexpr double kErfcTwo = 6.0;
double Phic(double x) {
  const double z = x / std::sqrt(2.0);
  if (z >= kErfcZero) return 0.0;  // what boost::math::erfc returns there, without its cost
  return 0.5 * boost::math::erfc(z);
}
double NormalPdf(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2.0 * kPi); }

// ---- The fast search (issue 29, item 3): enclosures of the exact arithmetic.
// An Encl [lo, hi] holds the double that the exact evaluation (the code above and below,
// Boost's long-double erfc) computes, not a real number: the fast evaluation repeats the
// same operations on both ends, with std::erfc (14 ns against Boost's 190 ns) enclosed by
// a bound on its distance to Boost's value. IEEE rounding is monotone, so an operation
// on the ends encloses the exact run's result; a product that the compiler may fuse into
// a following addition (FMA contraction) is rounded outward, so that both the fused and
// the unfused exact result are inside. Every comparison of the exact run is repeated on
// the enclosures; one that they cannot decide throws Undecided, and the caller falls
// back to the exact evaluation (bounds/detail/bmsb_fast.h; OptimiseBmsb in bounds/bmsb.h).
struct Undecided {};
struct Encl {
  double lo, hi;
};
Encl Point(double v) { return {v, v}; }
// The neighbours of a finite v (v +- its ulp); +-inf stay.
[[gnu::always_inline]] inline double Down(double v) {
  if (!(std::abs(v) < kInf)) return v;
  if (v == 0.0) return -std::numeric_limits<double>::denorm_min();
  auto bits = std::bit_cast<std::uint64_t>(v);
  bits = v > 0.0 ? bits - 1 : bits + 1;
  return std::bit_cast<double>(bits);
}
[[gnu::always_inline]] inline double Up(double v) { return -Down(-v); }
Encl operator+(Encl a, Encl b) { return {a.lo + b.lo, a.hi + b.hi}; }
Encl operator-(Encl a, Encl b) { return {a.lo - b.hi, a.hi - b.lo}; }
Encl operator+(Encl a, double b) { return {a.lo + b, a.hi + b}; }
Encl operator-(Encl a, double b) { return {a.lo - b, a.hi - b}; }
// c * a, rounded outward where it is inexact (the exact run may fuse it into an
// addition; an exact product is the same fused or not).
[[gnu::always_inline]] inline double TimesDown(double c, double v) {
  const double x = c * v;
  return std::fma(c, v, -x) < 0.0 ? Down(x) : x;
}
[[gnu::always_inline]] inline double TimesUp(double c, double v) {
  const double x = c * v;
  return std::fma(c, v, -x) > 0.0 ? Up(x) : x;
}
[[gnu::always_inline]] inline Encl Times(double c, Encl a) {
  if (c >= 0.0) return {TimesDown(c, a.lo), TimesUp(c, a.hi)};
  return {TimesDown(c, a.hi), TimesUp(c, a.lo)};
}
// a / d for d > 0 (a quotient is never fused).
Encl DividedBy(Encl a, double d) { return {a.lo / d, a.hi / d}; }
Encl Max(Encl a, Encl b) { return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)}; }
Encl Min(Encl a, Encl b) { return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)}; }
Encl Max(double a, Encl b) { return Max(Point(a), b); }
Encl Clamp(Encl a, double lo, double hi) { return {std::clamp(a.lo, lo, hi), std::clamp(a.hi, lo, hi)}; }
// a < b of the exact run, decided on the enclosures.
bool Less(Encl a, Encl b) {
  if (a.hi < b.lo) return true;
  if (a.lo >= b.hi) return false;
  throw Undecided{};
}
bool Less(double a, double b) { return a < b; }
Encl operator*(double c, Encl a) { return Times(c, a); }
Encl operator*(int c, Encl a) { return Times(static_cast<double>(c), a); }
double Max(double a, double b) { return std::max(a, b); }
double Min(double a, double b) { return std::min(a, b); }
double Clamp01(double v) { return std::clamp(v, 0.0, 1.0); }
Encl Clamp01(Encl v) { return Clamp(v, 0.0, 1.0); }

// Distance of std::erfc from Boost's erfc (long double, rounded to double): at most
// kErfcUlps ulp of the value, plus a few subnormals. glibc documents <= 5 ulp for erfc
// and Boost's value is within 0.5 ulp + 2^-63 of the truth; bmsb_fast_test.cc measures
// the largest distance on a dense grid (4 ulp) and checks it is below kErfcUlps / 4.
constexpr double kErfcUlps = 32.0;
// BallProjectionTail (Boost's ibeta) against the closed form, m >= 2 (see Formula::PsiV).
constexpr double kBallTailAbsolute = 8.0;
constexpr double kBallTailUlps = 8.0;
// erfc(z) >= 1e-307 (a normal double) for z below this.
constexpr double kErfcNormal = 26.5;
Encl PhicEncl(double x) {
  const double z = x / std::sqrt(2.0);
  if (z >= kErfcZero) return {0.0, 0.0};
  if (z <= -kErfcTwo) return {1.0, 1.0};
  if (z >= kErfcNormal) return Point(Phic(x));  // subnormal results: Boost's own value
  const double v = std::erfc(z);
  const double e = kErfcUlps * kEps * v;
  return {0.5 * std::max(0.0, v - e), 0.5 * std::min(2.0, v + e)};
}
// Normal loss function L(x) = E[(Z - x)^+] = phi(x) - x Phic(x) = int_x^inf Phic, x >= 0.
double NormalLoss(double x) { return std::max(0.0, NormalPdf(x) - x * Phic(x)); }

ProbabilityEnclosure Enclose(double value, double margin) {
  return {std::clamp(value - margin, 0.0, 1.0), std::clamp(value + margin, 0.0, 1.0)};
}

// Law of Y (density f = c_m (1-y^2)^{(m-1)/2} on [-1,1]). With y = -cos(theta):
//   F(y)  = P(Y <= y)            = c_m I_m(theta),
//   M(y)  = int_{-1}^y t f(t) dt = -c_m (1-y^2)^{(m+1)/2} / (m+1),
//   S2(y) = int_{-1}^y t^2 f(t) dt = c_m (I_m(theta) - I_{m+2}(theta))   (t^2 = 1 - (1-t^2)),
// I_n(theta) = int_0^theta sin^n by the recurrence I_n = -sin^{n-1} cos / n + (n-1)/n I_{n-2},
// I_0 = theta, I_1 = 1 - cos (absolute error a few m eps; much cheaper than the
// incomplete beta function, which the tests use to check it).
struct BallProjectionLaw {
  explicit BallProjectionLaw(int m_in) : m(m_in) {
    double unused = 0.0;
    c = 1.0 / SineIntegrals(m_in, kPi, &unused);
  }
  // I_n(theta); *next = I_{n+2}(theta).
  static double SineIntegrals(int n, double theta, double* next) {
    const double sn = std::sin(theta), cs = std::cos(theta);
    const bool even = n % 2 == 0;
    double value = even ? theta : 1.0 - cs;  // I_0 or I_1
    double sin_power = even ? sn : sn * sn;  // sin^{i-1} for the first i below
    int i = even ? 2 : 3;
    for (; i <= n; i += 2) {
      value = -sin_power * cs / i + (i - 1.0) / i * value;
      sin_power *= sn * sn;
    }
    *next = -sin_power * cs / i + (i - 1.0) / i * value;
    return value;
  }
  struct Moments {
    double F, M, S2;
  };
  Moments At(double y) const {
    if (y <= -1.0) return {0.0, 0.0, 0.0};
    if (y >= 1.0) return {1.0, 0.0, c * (SineIntegral(m) - SineIntegral(m + 2))};
    double i_next = 0.0;
    const double i_m = SineIntegrals(m, std::acos(-y), &i_next);
    const double one_minus_y2 = (1.0 - y) * (1.0 + y);
    return {std::clamp(c * i_m, 0.0, 1.0), -c * std::pow(one_minus_y2, 0.5 * (m + 1)) / (m + 1),
            c * (i_m - i_next)};
  }
  static double SineIntegral(int n) {
    double unused = 0.0;
    return SineIntegrals(n, kPi, &unused);
  }
  int m;
  double c = 1.0;
};

// m = 1, alpha > 0, beta > 0, r >= 0. With Y ~ Uniform(-1,1),
//   P(alpha Z + beta Y >= r) = (1/2) int_{-1}^{1} Phic((r - beta y)/alpha) dy
//                            = (alpha/(2 beta)) int_{(r-beta)/alpha}^{(r+beta)/alpha} Phic(u) du
//                            = (alpha/(2 beta)) [L((r-beta)/alpha) - L((r+beta)/alpha)],
// with the loss function L' = -Phic. L(-x) = L(x) + x splits off the alpha = 0 value
// max(beta - r, 0)/(2 beta) exactly, which keeps the formula stable as alpha -> 0.
// Two-sided: twice that.
ProbabilityEnclosure UniformTail(double alpha, double beta, double r) {
  const double w = 2.0 * beta / alpha;  // width of the u-interval
  if (beta < kMidpointRatio * alpha) {
    // Midpoint rule on the u-interval: remainder <= w^3/24 max|Phic''| = w^3/24 phi(1),
    // i.e. <= 0.0101 w^2 on the one-sided probability.
    const double value = 2.0 * Phic(r / alpha);
    return Enclose(value, 2.0 * 0.0101 * w * w + FpMargin(value));
  }
  const double u_lo = std::abs(r - beta) / alpha;
  const double u_hi = (r + beta) / alpha;
  const double l_lo = NormalLoss(u_lo), l_hi = NormalLoss(u_hi);
  const double t0 = std::max(beta - r, 0.0) / beta;
  const double t1 = (alpha / beta) * (l_lo - l_hi);
  const double value = t0 + t1;
  return Enclose(value, FpMargin(t0 + (alpha / beta) * (l_lo + l_hi)));
}

// m >= 2, alpha > 0, beta > 0, r >= 0. One-sided P(alpha Z + beta Y >= r) = E h(Y),
// h(y) = Phic(u(y)), u(y) = (r - beta y)/alpha: h is increasing, convex for y <= y* = r/beta
// (u >= 0) and concave for y >= y*, and h''(y) = (beta/alpha)^2 g(u), g(u) = u phi(u),
// which is monotone between the breakpoints u = -1, 0, 1. On an interval I that lies
// between breakpoints, with mass pi_I, conditional mean ybar and variance v (closed forms):
//   Jensen/chord:  convex: h(ybar) <= E[h | I] <= chord(ybar); concave: the reverse;
//   Taylor:        h(ybar) + v/2 min_I h'' <= E[h | I] <= h(ybar) + v/2 max_I h''
// (h(y) = h(ybar) + h'(ybar)(y - ybar) + h''(xi)(y - ybar)^2/2 and E[y - ybar | I] = 0).
// Both are bounds; the enclosure is the tighter end of each. The interval with the
// widest enclosure is bisected until the total width is at most quad_tol.
// The parts of the quadrature that do not depend on erfc, computed once by the same
// (not inlined) code for the exact and the fast evaluation, so that both see the same
// doubles.
struct ChordNode {
  double y, F, M, S2, u, g;
};
[[gnu::noinline]] BallProjectionLaw::Moments MomentsAt(const BallProjectionLaw& law, double y) {
  return law.At(y);
}
[[gnu::noinline]] ChordNode MakeChordNodeFrom(const BallProjectionLaw::Moments& mo, double y,
                                              double r, double beta, double alpha) {
  const double u = (r - beta * y) / alpha;
  // exp(x) is +0 for x < -745.2 (below half the smallest subnormal): g = u * 0, as
  // u * NormalPdf(u) gives there, without exp's slow underflow path.
  if (-0.5 * u * u < -745.2) return ChordNode{y, mo.F, mo.M, mo.S2, u, u * 0.0};
  return ChordNode{y, mo.F, mo.M, mo.S2, u, u * NormalPdf(u)};
}
// The base nodes of the quadrature do not depend on (alpha, beta, r): their moments are
// computed once per m and thread (by MomentsAt, so they are the same doubles).
constexpr int kBaseIntervals = 16;  // uniform in the angle: dense near the ends y = -1, 1
struct BaseNodes {
  explicit BaseNodes(int m) : law(m) {
    for (int i = 0; i <= kBaseIntervals; ++i) {
      y[i] = -std::cos(kPi * i / kBaseIntervals);
      moments[i] = MomentsAt(law, y[i]);
    }
  }
  BallProjectionLaw law;
  double y[kBaseIntervals + 1];
  BallProjectionLaw::Moments moments[kBaseIntervals + 1];
};
const BaseNodes& BaseNodesFor(int m) {
  thread_local std::vector<std::unique_ptr<BaseNodes>> tables;
  const auto index = static_cast<std::size_t>(m);
  if (index >= tables.size()) tables.resize(index + 1);
  if (!tables[index]) tables[index] = std::make_unique<BaseNodes>(m);
  return *tables[index];
}
struct ChordPiece {
  bool empty;
  double mass, dya, dy, u_mean, t_lo, t_hi;
  bool convex;
};
[[gnu::noinline]] ChordPiece MakeChordPiece(const ChordNode& a, const ChordNode& b, double r,
                                            double beta, double alpha, double y_star,
                                            double curvature) {
  ChordPiece c{};
  const double mass = b.F - a.F;
  c.empty = !(mass > 0.0) || !(b.y > a.y);
  if (c.empty) return c;
  const double ybar = std::clamp((b.M - a.M) / mass, a.y, b.y);
  const double half_width = 0.5 * (b.y - a.y);
  // Variance of Y on I, from the raw moments; the rounding of the difference is
  // covered by widening it by 64 eps times the size of the terms.
  const double second = (b.S2 - a.S2) / mass;
  const double var_rounding = 64.0 * kEps * (std::abs(second) + ybar * ybar) +
                              64.0 * kEps * (std::abs(b.S2) + std::abs(a.S2)) / mass;
  const double var = std::clamp(second - ybar * ybar, 0.0, half_width * half_width);
  const double var_lo = std::max(0.0, var - var_rounding);
  const double var_hi = std::min(half_width * half_width, var + var_rounding);
  const double g_min = std::min(a.g, b.g), g_max = std::max(a.g, b.g);
  const double h2_min = curvature * g_min, h2_max = curvature * g_max;
  c.mass = mass;
  c.dya = ybar - a.y;
  c.dy = b.y - a.y;
  c.u_mean = (r - beta * ybar) / alpha;
  c.t_lo = 0.5 * (h2_min >= 0.0 ? h2_min * var_lo : h2_min * var_hi);
  c.t_hi = 0.5 * (h2_max >= 0.0 ? h2_max * var_hi : h2_max * var_lo);
  c.convex = b.y <= y_star;
  return c;
}

// P(|Y| >= rho), 0 < rho < 1, m >= 2, as 2 c_m I_m(acos rho) (BallProjectionLaw): an
// enclosure of BallProjectionTail (Boost's ibeta, long double), whose distance to it is
// at most ~3.3 eps for m <= 8 (bmsb_fast_test.cc); the bound is ~10 times that.
Encl BallTailEncl(double rho, int m) {
  const BallProjectionLaw& law = BaseNodesFor(m).law;
  double unused = 0.0;
  const double v = 2.0 * law.c * BallProjectionLaw::SineIntegrals(m, std::acos(rho), &unused);
  const double err = kBallTailAbsolute * (m + 2) * kEps + kBallTailUlps * kEps * std::abs(v);
  return {v - err, v + err};
}

// The erfc-dependent arithmetic, for V = double (the exact evaluation) and V = Encl.
double PhicOf(double x, double) { return Phic(x); }
Encl PhicOf(double x, Encl) { return PhicEncl(x); }
template <class V>
struct ChordBounds {
  V lower, upper;
};
ChordBounds<double> PieceBounds(const ChordPiece& c, double ha, double hb) {
  const double at_mean = Phic(c.u_mean);
  const double chord = ha + (hb - ha) * c.dya / c.dy;
  const double taylor_lo = at_mean + c.t_lo;
  const double taylor_hi = at_mean + c.t_hi;
  double lo = std::max(c.convex ? at_mean : chord, taylor_lo);
  double hi = std::min(c.convex ? chord : at_mean, taylor_hi);
  if (lo > hi) std::swap(lo, hi);  // rounding only
  return {c.mass * lo, c.mass * hi};
}
ChordBounds<Encl> PieceBounds(const ChordPiece& c, Encl ha, Encl hb) {
  const Encl at_mean = PhicEncl(c.u_mean);
  // (hb - ha) * dya / dy: dya >= 0, dy > 0; the product feeds a quotient (never fused).
  const Encl diff = hb - ha;
  const Encl chord = ha + DividedBy(Encl{diff.lo * c.dya, diff.hi * c.dya}, c.dy);
  const Encl taylor_lo = at_mean + c.t_lo;  // t = 0.5 h2 var: exact, fused or not
  const Encl taylor_hi = at_mean + c.t_hi;
  const Encl lo0 = Max(c.convex ? at_mean : chord, taylor_lo);
  const Encl hi0 = Min(c.convex ? chord : at_mean, taylor_hi);
  // if (lo > hi) swap: the pair (min, max).
  const Encl lo = Min(lo0, hi0), hi = Max(lo0, hi0);
  return {Times(c.mass, lo), Times(c.mass, hi)};
}
// The width of the term CellLower uses: q's when q.lower > psi.lower, else psi's. For
// enclosures that cannot tell, both (the width is a diagnostic; p does not depend on it).
double ChosenWidth(const ChordBounds<double>& psi, const ChordBounds<double>& q) {
  const bool use_q = q.lower > psi.lower;
  return use_q ? q.upper - q.lower : psi.upper - psi.lower;
}
Encl ChosenWidth(const ChordBounds<Encl>& psi, const ChordBounds<Encl>& q) {
  const Encl wq = q.upper - q.lower, wpsi = psi.upper - psi.lower;
  if (psi.lower.hi < q.lower.lo) return wq;
  if (psi.lower.lo >= q.lower.hi) return wpsi;
  return {std::min(wq.lo, wpsi.lo), std::max(wq.hi, wpsi.hi)};
}

// The same with the propagated term qp (CellLowerT): qp's width when qp.lower is above
// max(psi.lower, q.lower), else ChosenWidth(psi, q); the hull when the enclosures cannot tell.
double ChosenWidth(const ChordBounds<double>& psi, const ChordBounds<double>& q,
                   const ChordBounds<double>& qp) {
  if (qp.lower > std::max(psi.lower, q.lower)) return qp.upper - qp.lower;
  return ChosenWidth(psi, q);
}
Encl ChosenWidth(const ChordBounds<Encl>& psi, const ChordBounds<Encl>& q,
                 const ChordBounds<Encl>& qp) {
  const Encl best = Max(psi.lower, q.lower);
  const Encl wqp = qp.upper - qp.lower, w = ChosenWidth(psi, q);
  if (qp.lower.lo > best.hi) return wqp;
  if (qp.lower.hi <= best.lo) return w;
  return {std::min(wqp.lo, w.lo), std::max(wqp.hi, w.hi)};
}

template <class V>
ChordBounds<V> JensenChordTailT(double alpha, double beta, double r, int m, double quad_tol) {
  const BaseNodes& base = BaseNodesFor(m);
  const BallProjectionLaw& law = base.law;
  const double y_star = r / beta;
  const double scale = alpha / beta;  // width in y over which h changes
  const double curvature = (beta / alpha) * (beta / alpha);

  struct Node {
    ChordNode d;
    V h;
  };
  auto node_from = [&](const BallProjectionLaw::Moments& mo, double y) {
    const ChordNode d = MakeChordNodeFrom(mo, y, r, beta, alpha);
    return Node{d, PhicOf(d.u, V{})};
  };
  auto make_node = [&](double y) { return node_from(MomentsAt(law, y), y); };
  int next_base = 0;  // the ys are sorted: walk the base nodes beside them
  auto make_sorted_node = [&](double y) {
    while (next_base <= kBaseIntervals && base.y[next_base] < y) ++next_base;
    if (next_base <= kBaseIntervals && base.y[next_base] == y) {
      return node_from(base.moments[next_base], y);
    }
    return make_node(y);
  };
  struct Interval {
    Node a, b;
    V lower, upper;
  };
  auto make_interval = [&](const Node& a, const Node& b) {
    const ChordPiece c = MakeChordPiece(a.d, b.d, r, beta, alpha, y_star, curvature);
    if (c.empty) return Interval{a, b, V{}, V{}};
    const ChordBounds<V> bounds = PieceBounds(c, a.h, b.h);
    return Interval{a, b, bounds.lower, bounds.upper};
  };

  std::vector<double> ys;
  ys.reserve(kBaseIntervals + 10);
  for (int i = 0; i <= kBaseIntervals; ++i) ys.push_back(base.y[i]);
  // u = 0 (the inflection y*) and u = -1, 1 (the extrema of g) must be breakpoints; the
  // others place nodes where h changes.
  for (double offset : {0.0, -8.0, -4.0, -2.0, -1.0, 1.0, 2.0, 4.0, 8.0}) {
    const double y = y_star + offset * scale;
    if (y > -1.0 && y < 1.0) ys.push_back(y);
  }
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  ys.front() = -1.0;
  ys.back() = 1.0;

  auto narrower = [](const Interval& x, const Interval& y) {
    return Less(x.upper - x.lower, y.upper - y.lower);
  };
  std::vector<Interval> heap;
  heap.reserve(ys.size() + 8);
  Node prev = make_sorted_node(ys[0]);
  for (std::size_t i = 1; i < ys.size(); ++i) {
    const Node next = make_sorted_node(ys[i]);
    heap.push_back(make_interval(prev, next));
    prev = next;
  }
  std::make_heap(heap.begin(), heap.end(), narrower);
  auto total_width = [&]() {
    V total{};
    for (const Interval& iv : heap) total = total + (iv.upper - iv.lower);
    return total;
  };
  V width = total_width();
  const double one_sided_tol = 0.5 * quad_tol;
  while (Less(V{} + one_sided_tol, width) && static_cast<int>(heap.size()) < kMaxQuadIntervals) {
    std::pop_heap(heap.begin(), heap.end(), narrower);
    const Interval iv = heap.back();
    heap.pop_back();
    const double mid_y = 0.5 * (iv.a.d.y + iv.b.d.y);
    if (!(mid_y > iv.a.d.y && mid_y < iv.b.d.y)) {  // cannot split further
      heap.push_back(iv);
      std::push_heap(heap.begin(), heap.end(), narrower);
      break;
    }
    const Node mid = make_node(mid_y);
    const Interval left = make_interval(iv.a, mid), right = make_interval(mid, iv.b);
    width = width + ((left.upper - left.lower) + (right.upper - right.lower) - (iv.upper - iv.lower));
    heap.push_back(left);
    std::push_heap(heap.begin(), heap.end(), narrower);
    heap.push_back(right);
    std::push_heap(heap.begin(), heap.end(), narrower);
    if (heap.size() % 256 == 0) width = total_width();  // no drift from the running sum
  }
  V lower{}, upper{};
  for (const Interval& iv : heap) {
    lower = lower + iv.lower;
    upper = upper + iv.upper;
  }
  const double margin = FpMargin(1.0) * static_cast<double>(heap.size());
  // 2 x is exact, so 2 x - margin is the same fused or not.
  return {Clamp01(2.0 * lower - margin), Clamp01(2.0 * upper + margin)};
}

ProbabilityEnclosure JensenChordTail(double alpha, double beta, double r, int m,
                                     double quad_tol) {
  const ChordBounds<double> b = JensenChordTailT<double>(alpha, beta, r, m, quad_tol);
  return {b.lower, b.upper};
}

void ValidatePlantNumbers(const char* who, double lambda_min_Sigma_W, int m, double C, double D,
                          int kappa) {
  RequireFinitePositive(who, "lambda_min(Sigma_W)", lambda_min_Sigma_W, "assump:disturbance");
  RequireAtLeast(who, "m", m, 1, "eqn:open-system");
  RequireFinitePositive(who, "C", C, "assump:exciting-noise");
  RequireFiniteNonnegative(who, "D", D, "alg:control-algorithm");
  RequireAtLeast(who, "kappa", kappa, 1, "assump:reachable");
}

// The formula of the header, evaluated on cells of theta = asin(b).
// The fast evaluation's quadratures of one OptimiseBmsb, by their arguments.
struct TailKey {
  double alpha, beta, r, quad_tol;
  int m;
  bool operator==(const TailKey&) const = default;
};
struct TailKeyHash {
  std::size_t operator()(const TailKey& key) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ULL ^ static_cast<std::uint64_t>(key.m);
    for (double v : {key.alpha, key.beta, key.r, key.quad_tol}) {
      h ^= std::bit_cast<std::uint64_t>(v) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    }
    return static_cast<std::size_t>(h);
  }
};
std::unordered_map<TailKey, ChordBounds<Encl>, TailKeyHash>& TailCache() {
  thread_local std::unordered_map<TailKey, ChordBounds<Encl>, TailKeyHash> cache;
  return cache;
}

class Formula {
 public:
  // prop = sigma_B C: the scale per unit |zeta_x| of the propagated excitation term
  // zeta_x^T B V_{t-2} (0: the noise directions, no such term).
  Formula(int k, double gamma_x, double gamma_u, double sigma, int m, double C, double D,
          int n_b, double f, double quad_tol, double prop)
      : k_(k), gamma_x_(gamma_x), gamma_u_(gamma_u), sigma_(sigma), m_(m), C_(C), D_(D),
        n_b_(n_b), f_(f), quad_tol_(quad_tol), prop_(prop) {}

  struct Bound {
    double value;  // the bound (lower for a cell, upper for a point)
    double width;  // enclosure widths it gave away
  };

  // s(b) with a = cos(theta), b = sin(theta).
  double Threshold(double a, double b) const {
    return std::sqrt(gamma_x_ * gamma_x_ * a * a + gamma_u_ * gamma_u_ * b * b);
  }

  // psi(b) = P(|b C Y| >= s(b)) = P(|Y| >= s(b)/(b C)): PsiV below.

  ProbabilityEnclosure Tail(double alpha, double beta, double r) const {
    return GaussianPlusBallTail(alpha, beta, r, m_, quad_tol_);
  }
  // The same for V = double or Encl (the fast evaluation: only the quadrature of m >= 2
  // is enclosed; the other branches of GaussianPlusBallTail are exact and cheap).
  ChordBounds<double> TailV(double alpha, double beta, double r, double) const {
    const ProbabilityEnclosure e = Tail(alpha, beta, r);
    return {e.lower, e.upper};
  }
  ChordBounds<Encl> TailV(double alpha, double beta, double r, Encl) const {
    const bool quadrature = m_ >= 2 && std::isfinite(alpha) && alpha > 0.0 &&
                            std::isfinite(beta) && beta > 0.0 && r > 0.0 && std::isfinite(r) &&
                            !(alpha <= kSmallAlphaRatio * beta) &&
                            !(beta < kSmallBetaRatio * alpha) && quad_tol_ > 0.0;
    if (quadrature) {
      // A search meets the same (alpha, beta, r) again (the same gammas for another k,
      // NLopt's repeated points): the enclosure is a function of them, kept per thread
      // for one OptimiseBmsb.
      auto& cache = TailCache();
      if (cache.bucket_count() < 4096) cache.reserve(1 << 16);
      if (cache.size() > 400000) cache.clear();
      const TailKey key{alpha, beta, r, quad_tol_, m_};
      if (const auto it = cache.find(key); it != cache.end()) return it->second;
      ChordBounds<Encl> value;
      try {
        value = JensenChordTailT<Encl>(alpha, beta, r, m_, quad_tol_);
      } catch (const Undecided&) {
        // A comparison inside this quadrature is too close to call: this one exactly.
        const ProbabilityEnclosure e = Tail(alpha, beta, r);
        value = {Point(e.lower), Point(e.upper)};
      }
      cache.emplace(key, value);
      return value;
    }
    const ProbabilityEnclosure e = Tail(alpha, beta, r);
    return {Point(e.lower), Point(e.upper)};
  }

  // The arguments of the terms on a cell / at a point (no erfc in them), computed by
  // one piece of code for both evaluations. psi = 0 when b <= 0, else P(|Y| >= rho).
  // beta_prop: the scale of the propagated term (a_min sigma_B C on a cell).
  struct Args {
    bool psi_zero;
    double rho, alpha, beta, r_block, r_plain, beta_prop;
  };
  [[gnu::noinline]] Args CellArgs(double theta0, double theta1) const {
    const double b_lo = std::sin(theta0), b_hi = std::sin(theta1);
    const double a_at_lo = std::cos(theta0), a_min = std::cos(theta1);
    const double s_max = std::max(Threshold(a_at_lo, b_lo), Threshold(a_min, b_hi));
    return {b_lo <= 0.0, PsiRho(a_at_lo, b_lo), a_min * sigma_, b_lo * C_,
            s_max + b_hi * D_, s_max, a_min * prop_};
  }
  [[gnu::noinline]] Args PointArgs(double theta) const {
    const double b = std::sin(theta), a = std::cos(theta);
    const double s = Threshold(a, b);
    return {b <= 0.0, PsiRho(a, b), a * sigma_, b * C_, s + b * D_, s, a * prop_};
  }
  double PsiRho(double a, double b) const {
    return b <= 0.0 ? 0.0 : Threshold(a, b) / (b * C_);
  }
  // Psi as the exact evaluation computes it, and its enclosure: for m >= 2 the closed
  // form 2 c_m I_m(acos rho) of BallProjectionLaw instead of Boost's long-double ibeta,
  // within kBallTailAbsolute (m + 2) eps + kBallTailUlps eps of it (bmsb_fast_test.cc).
  ChordBounds<double> PsiV(const Args& c, double) const {
    if (c.psi_zero) return {0.0, 0.0};  // P(0 >= s) with s > 0
    const double value = BallProjectionTail(c.rho, m_);
    if (value == 0.0) return {0.0, 0.0};  // rho >= 1: exactly 0
    const ProbabilityEnclosure e = Enclose(value, FpMargin(1.0));
    return {e.lower, e.upper};
  }
  ChordBounds<Encl> PsiV(const Args& c, Encl) const {
    if (c.psi_zero || m_ == 1 || !(c.rho > 0.0 && c.rho < 1.0)) {
      const ChordBounds<double> e = PsiV(c, 0.0);
      return {Point(e.lower), Point(e.upper)};
    }
    const Encl tail = BallTailEncl(c.rho, m_);
    const double lo = std::min(1.0, tail.lo), hi = std::min(1.0, tail.hi);
    if (!(lo > 0.0)) {  // the exact value may be 0 (a different branch): compute it
      const ChordBounds<double> e = PsiV(c, 0.0);
      return {Point(e.lower), Point(e.upper)};
    }
    // Enclose(value, margin) = [clamp(value - margin), clamp(value + margin)], on both ends.
    const double margin = FpMargin(1.0);
    return {Encl{std::clamp(lo - margin, 0.0, 1.0), std::clamp(hi - margin, 0.0, 1.0)},
            Encl{std::clamp(lo + margin, 0.0, 1.0), std::clamp(hi + margin, 0.0, 1.0)}};
  }

  // A lower bound of CellLower(theta0, theta1).value: each of its k terms is >= psi.lower,
  // so it is >= f psi.lower (up to the rounding of the sum, which the caller's slack covers).
  double CellLowerFloor(double theta0, double theta1) const {
    return f_ * PsiV(CellArgs(theta0, theta1), Encl{}).lower.lo;
  }

  // Lower bound on the cell [theta0, theta1]: each occurrence at its worst case.
  //  - psi is non-decreasing in b (s(b)/b = sqrt(gamma_x^2 (1/b^2 - 1) + gamma_u^2)
  //    decreases): psi(b_lo).
  //  - P(|a sigma Z + b C Y| >= r) is non-decreasing in a and in b and non-increasing in
  //    r: a_min = cos(theta1), b_lo = sin(theta0), r = max(s(b_lo), s(b_hi)) [+ b_hi D]
  //    (s^2 = gamma_x^2 + (gamma_u^2 - gamma_x^2) b^2 is monotone in b).
  //  - propagated directions: also P(|a sigma Z + a sigma_B C Y'| >= r), non-decreasing
  //    in a: a_min in both scales.
  template <class V>
  ChordBounds<V> CellLowerT(double theta0, double theta1) const {  // {value, width}
    const Args c = CellArgs(theta0, theta1);
    const ChordBounds<V> psi = PsiV(c, V{});
    V sum = psi.lower, width = psi.upper - psi.lower;
    // One i >= 2 term at threshold r: max(psi, q[, qp]) and the width it gives away.
    auto add_term = [&](int count, double r) {
      const ChordBounds<V> q = TailV(c.alpha, c.beta, r, V{});
      // (use_q ? q.lower : psi.lower) is max(psi.lower, q.lower), also when undecided.
      if (prop_ > 0.0) {
        const ChordBounds<V> qp = TailV(c.alpha, c.beta_prop, r, V{});
        sum = sum + count * Max(Max(psi.lower, q.lower), qp.lower);
        width = width + count * ChosenWidth(psi, q, qp);
      } else {
        sum = sum + count * Max(psi.lower, q.lower);
        width = width + count * ChosenWidth(psi, q);
      }
    };
    if (n_b_ > 0) add_term(n_b_, c.r_block);
    if (k_ - 1 - n_b_ > 0) add_term(k_ - 1 - n_b_, c.r_plain);
    return {Max(0.0, f_ / k_ * sum), f_ / k_ * width};
  }
  Bound CellLower(double theta0, double theta1) const {
    const ChordBounds<double> b = CellLowerT<double>(theta0, theta1);
    return {b.lower, b.upper};
  }

  // Upper bound of the formula at one theta: an upper bound of the infimum.
  template <class V>
  V PointUpperT(double theta) const {
    const Args c = PointArgs(theta);
    const V psi = PsiV(c, V{}).upper;
    V sum = psi;
    auto term = [&](double r) {
      const V q = Max(psi, TailV(c.alpha, c.beta, r, V{}).upper);
      return prop_ > 0.0 ? Max(q, TailV(c.alpha, c.beta_prop, r, V{}).upper) : q;
    };
    if (n_b_ > 0) sum = sum + n_b_ * term(c.r_block);
    if (k_ - 1 - n_b_ > 0) sum = sum + (k_ - 1 - n_b_) * term(c.r_plain);
    return f_ / k_ * sum;
  }
  double PointUpper(double theta) const { return PointUpperT<double>(theta); }

 private:
  int k_;
  double gamma_x_, gamma_u_, sigma_;
  int m_;
  double C_, D_;
  int n_b_;
  double f_, quad_tol_, prop_;
};

// The branch and bound over cells of theta, for V = double (CertifyBmsb) and V = Encl
// (the fast evaluation).
template <class V>
struct CellSearch {
  V p{}, p_upper{}, error_accounted{}, max_error_accounted{};
  double theta0 = 0.0, theta1 = 0.0, min_cell_width = 0.0;
  int cells = 0;
  bool converged = false;
};
// p_upper_so_far: the running p_upper (an upper bound of the p the search ends with,
// read by the caller when an Encl comparison throws).
template <class V>
CellSearch<V> SearchCells(const Formula& formula, const BmsbCertifyOptions& options,
                          V* p_upper_so_far = nullptr) {
  constexpr bool kFast = std::is_same_v<V, Encl>;
  struct Cell {
    double theta0, theta1;
    V lower, width;
    bool far = false;  // fast evaluation: a cell that cannot be the minimum (see is_far)
  };
  auto higher = [](const Cell& x, const Cell& y) {  // min-heap
    if constexpr (kFast) {
      // A far cell is above every other: the heap's front is the same cell as in the
      // exact search (its layout below the front may differ; p is the front's bound).
      if (x.far || y.far) return x.far && !y.far;
    }
    return Less(y.lower, x.lower);
  };
  std::vector<Cell> heap;
  heap.reserve(static_cast<std::size_t>(options.initial_cells) * 4);
  const double half_pi = 0.5 * kPi;
  V p_upper = Min(formula.PointUpperT<V>(0.0), formula.PointUpperT<V>(half_pi));
  if (p_upper_so_far != nullptr) *p_upper_so_far = p_upper;
  // The fast evaluation skips the point bound of a cell whose lower bound is above
  // p_upper already: the point bound is >= the cell's lower bound (both bracket the
  // formula on the cell), so it cannot be the minimum, and p_upper is the same double.
  // The relative slack covers a differently rounded last operation of the two.
  auto update_p_upper = [&](double theta_mid, const V& cell_lower) {
    if constexpr (kFast) {
      if (cell_lower.lo > p_upper.hi * (1.0 + 1e-12) + 1e-300) return;
    }
    p_upper = Min(p_upper, formula.PointUpperT<V>(theta_mid));
    if (p_upper_so_far != nullptr) *p_upper_so_far = p_upper;
  };
  // Fast evaluation: a cell whose lower bound is certainly above p_upper is never the
  // minimum (the search ends with p <= p* <= p_upper, and p_upper only decreases), so
  // neither its bound nor its point bound matter to p: CellLowerFloor (f psi, no
  // quadrature) tells such cells.
  auto is_far = [&](double theta0, double theta1) {
    if constexpr (kFast) {
      return formula.CellLowerFloor(theta0, theta1) * (1.0 - 1e-12) >
             p_upper.hi * (1.0 + 1e-12) + 1e-300;
    }
    return false;
  };
  auto add_cell = [&](double theta0, double theta1) {
    if (is_far(theta0, theta1)) {
      heap.push_back({theta0, theta1, V{}, V{}, true});
      std::push_heap(heap.begin(), heap.end(), higher);
      return;
    }
    const ChordBounds<V> bound = formula.CellLowerT<V>(theta0, theta1);
    heap.push_back({theta0, theta1, bound.lower, bound.upper});
    std::push_heap(heap.begin(), heap.end(), higher);
    update_p_upper(0.5 * (theta0 + theta1), bound.lower);
  };
  std::vector<std::pair<double, double>> initial;
  for (int i = 0; i < options.initial_cells; ++i) {
    const double theta0 = half_pi * i / options.initial_cells;
    const double theta1 = i + 1 == options.initial_cells ? half_pi
                                                          : half_pi * (i + 1) / options.initial_cells;
    initial.emplace_back(theta0, theta1);
  }
  if constexpr (kFast) {
    // p_upper is a minimum, the same in any order, and the heap's front does not depend
    // on the order of the pushes: the cells with the lowest floors first, so that
    // p_upper is small early and most other cells are far.
    std::vector<std::pair<double, std::size_t>> order;
    order.reserve(initial.size());
    for (std::size_t i = 0; i < initial.size(); ++i) {
      order.emplace_back(formula.CellLowerFloor(initial[i].first, initial[i].second), i);
    }
    std::sort(order.begin(), order.end());
    std::vector<std::pair<double, double>> sorted;
    sorted.reserve(initial.size());
    for (const auto& [floor, i] : order) sorted.push_back(initial[i]);
    initial = std::move(sorted);
  }
  for (const auto& [theta0, theta1] : initial) add_cell(theta0, theta1);
  CellSearch<V> out;
  // Branch and bound: bisect the cell with the smallest lower bound until it is within
  // rel_tol of the best certified upper bound.
  for (;;) {
    const Cell& top = heap.front();
    if (!Less(top.lower, (1.0 - options.rel_tol) * p_upper - options.abs_tol)) {
      out.converged = true;
      break;
    }
    if (static_cast<int>(heap.size()) >= options.max_cells) break;
    const double mid = 0.5 * (top.theta0 + top.theta1);
    if (!(top.theta1 - top.theta0 > kMinCellWidth) || !(mid > top.theta0 && mid < top.theta1)) break;
    std::pop_heap(heap.begin(), heap.end(), higher);
    const Cell cell = heap.back();
    heap.pop_back();
    add_cell(cell.theta0, mid);
    add_cell(mid, cell.theta1);
  }

  const Cell& worst = heap.front();
  out.p = worst.lower;
  out.p_upper = p_upper;
  out.theta0 = worst.theta0;
  out.theta1 = worst.theta1;
  out.cells = static_cast<int>(heap.size());
  out.error_accounted = worst.width;
  out.min_cell_width = half_pi;
  for (const Cell& cell : heap) {
    out.min_cell_width = std::min(out.min_cell_width, cell.theta1 - cell.theta0);
    out.max_error_accounted = Max(out.max_error_accounted, cell.width);
  }
  return out;
}

}  // namespace

double BallProjectionTail(double rho, int m) {
  RequireAtLeast("BallProjectionTail", "m", m, 1);
  RequireNumber("BallProjectionTail", "rho", rho);
  if (rho <= 0.0) return 1.0;
  if (rho >= 1.0) return 0.0;
  if (m == 1) return 1.0 - rho;
  const double q = 0.5 * (m + 1);
  // P(|Y| >= rho) = 2 P(Y >= rho) = 2 P(B <= (1 - rho)/2), B ~ Beta(q, q).
  return std::min(1.0, 2.0 * boost::math::ibeta(q, q, 0.5 * (1.0 - rho)));
}

ProbabilityEnclosure GaussianPlusBallTail(double alpha, double beta, double r, int m,
                                          double quad_tol) {
  constexpr const char* kWho = "GaussianPlusBallTail";
  RequireFiniteNonnegative(kWho, "alpha", alpha);
  RequireFiniteNonnegative(kWho, "beta", beta);
  RequireGreaterOrEqual(kWho, "r", r, 0.0);
  RequireAtLeast(kWho, "m", m, 1);
  RequireGreater(kWho, "quad_tol", quad_tol, 0.0);
  if (r == 0.0) return {1.0, 1.0};
  if (std::isinf(r)) return {0.0, 0.0};
  if (alpha == 0.0 && beta == 0.0) return {0.0, 0.0};
  if (beta == 0.0) {
    const double value = 2.0 * Phic(r / alpha);
    return Enclose(value, FpMargin(value));
  }
  if (alpha <= kSmallAlphaRatio * beta) {
    // Non-decreasing in alpha: the alpha = 0 value is a lower bound. Upper: |alpha Z| <=
    // kGaussCut alpha except with probability 2 Phic(kGaussCut).
    const double lower = BallProjectionTail(r / beta, m);
    const double upper = BallProjectionTail((r - kGaussCut * alpha) / beta, m) + 2.0 * Phic(kGaussCut);
    return {std::clamp(lower - FpMargin(1.0), 0.0, 1.0), std::clamp(upper + FpMargin(1.0), 0.0, 1.0)};
  }
  if (m == 1) return UniformTail(alpha, beta, r);
  if (beta < kSmallBetaRatio * alpha) {
    // Non-decreasing in beta: beta = 0 is a lower bound; |beta Y| <= beta gives the upper.
    const double lower = 2.0 * Phic(r / alpha);
    const double upper = 2.0 * Phic((r - beta) / alpha);
    return {std::clamp(lower - FpMargin(1.0), 0.0, 1.0), std::clamp(upper + FpMargin(1.0), 0.0, 1.0)};
  }
  return JensenChordTail(alpha, beta, r, m, quad_tol);
}

Eigen::MatrixXd BmsbCertificate::GammaSb(int n) const {
  Eigen::VectorXd diagonal(n + m);
  diagonal.head(n).setConstant(gamma_x * gamma_x);
  diagonal.tail(m).setConstant(gamma_u * gamma_u);
  return diagonal.asDiagonal();
}

namespace {

// The inputs CertifyBmsb checks, and the certificate's inputs filled in.
BmsbCertificate CertificateInputs(int k, double gamma_x, double gamma_u,
                                  double lambda_min_Sigma_W, int m, double C, double D,
                                  int kappa, const BmsbCertifyOptions& options,
                                  double sigma_B = 0.0) {
  constexpr const char* kWho = "CertifyBmsb";
  RequireFiniteNonnegative(kWho, "sigma_B", sigma_B, "eqn:open-system");
  RequireAtLeast(kWho, "k", k, 1, "def:bmsb");
  RequireFinitePositive(kWho, "gamma_x", gamma_x, "def:bmsb");
  RequireFinitePositive(kWho, "gamma_u", gamma_u, "def:bmsb");
  ValidatePlantNumbers(kWho, lambda_min_Sigma_W, m, C, D, kappa);
  RequireInInterval(kWho, "rel_tol", options.rel_tol, {0.0, 1.0, true, true});
  RequireAtLeast(kWho, "initial_cells", options.initial_cells, 1);
  RequireAtLeast(kWho, "max_cells", options.max_cells, options.initial_cells);
  RequireGreaterOrEqual(kWho, "abs_tol", options.abs_tol, 0.0);
  RequireGreater(kWho, "quad_tol", options.quad_tol, 0.0);
  return BmsbCertificate{
      .k = k,
      .gamma_x = gamma_x,
      .gamma_u = gamma_u,
      .lambda_min_Sigma_W = lambda_min_Sigma_W,
      .m = m,
      .C = C,
      .D = D,
      .kappa = kappa,
      .directions = sigma_B > 0.0 ? BmsbDirections::kPropagated : BmsbDirections::kNoise,
      .sigma_B = sigma_B,
      .options = options,
      // Number of the times t-1 = j+1..j+k-1 that can be block starts (multiples of kappa).
      .block_starts = options.count_block_starts ? (k - 1 + kappa - 1) / kappa : k - 1,
      .shift_factor = options.unimodal_shift ? 1.0 : 0.5,
  };
}

Formula FormulaOf(const BmsbCertificate& cert) {
  return Formula(cert.k, cert.gamma_x, cert.gamma_u, std::sqrt(cert.lambda_min_Sigma_W), cert.m,
                 cert.C, cert.D, cert.block_starts, cert.shift_factor, cert.options.quad_tol,
                 cert.sigma_B * cert.C);
}

}  // namespace

namespace detail {

PEnclosure CertifiedPEnclosure(int k, double gamma_x, double gamma_u,
                                              double lambda_min_Sigma_W, int m, double C,
                                              double D, int kappa,
                                              const BmsbCertifyOptions& options) {
  return CertifiedPEnclosure(k, gamma_x, gamma_u,
                             BmsbPlant{lambda_min_Sigma_W, m, C, D, kappa, 0.0}, options);
}

PEnclosure CertifiedPEnclosure(int k, double gamma_x, double gamma_u, const BmsbPlant& plant,
                               const BmsbCertifyOptions& options) {
  const BmsbCertificate cert =
      CertificateInputs(k, gamma_x, gamma_u, plant.lambda_min_Sigma_W, plant.m, plant.C,
                        plant.D, plant.kappa, options, plant.sigma_B);
  const Formula formula = FormulaOf(cert);
  Encl p_upper{1.0, 1.0};  // p <= f <= 1
  try {
    const CellSearch<Encl> search = SearchCells<Encl>(formula, options, &p_upper);
    return PEnclosure{search.p.lo, search.p.hi, true};
  } catch (const Undecided&) {
    // The search cannot be followed; still 0 <= p <= p_upper (the certificate's own
    // bracket p <= p* <= p_upper, and p_upper only decreases): enough when the target
    // is the same at both ends (e.g. +inf when p_upper is tiny).
    return PEnclosure{0.0, std::min(1.0, p_upper.hi), false};
  }
}

PhicBounds BallTailForTest(double rho, int m) {
  if (!(rho > 0.0 && rho < 1.0) || m < 2) {
    const double v = BallProjectionTail(rho, m);
    return {v, v, v};
  }
  const Encl tail = BallTailEncl(rho, m);
  return {BallProjectionTail(rho, m), tail.lo, tail.hi};
}

PhicBounds PhicForTest(double x) {
  const Encl e = PhicEncl(x);
  return {Phic(x), e.lo, e.hi};
}

}  // namespace detail

BmsbCertificate CertifyBmsb(int k, double gamma_x, double gamma_u, double lambda_min_Sigma_W,
                            int m, double C, double D, int kappa,
                            const BmsbCertifyOptions& options) {
  return CertifyBmsb(k, gamma_x, gamma_u, BmsbPlant{lambda_min_Sigma_W, m, C, D, kappa, 0.0},
                     options);
}

BmsbCertificate CertifyBmsb(int k, double gamma_x, double gamma_u, const BmsbPlant& plant,
                            const BmsbCertifyOptions& options) {
  BmsbCertificate cert =
      CertificateInputs(k, gamma_x, gamma_u, plant.lambda_min_Sigma_W, plant.m, plant.C,
                        plant.D, plant.kappa, options, plant.sigma_B);
  const Formula formula = FormulaOf(cert);

  const CellSearch<double> search = SearchCells<double>(formula, options);
  cert.converged = search.converged;
  cert.p = search.p;
  cert.p_upper = search.p_upper;
  cert.b_lo = std::sin(search.theta0);
  cert.b_hi = std::sin(search.theta1);
  cert.cells = search.cells;
  cert.error_accounted = search.error_accounted;
  cert.min_cell_width = search.min_cell_width;
  cert.max_error_accounted = search.max_error_accounted;
  if (cert.p <= 0.0) {
    if (k == 1) {
      cert.note = "k = 1: the state part of Z_{j+1} is F_j-measurable, psi(0) = 0, so p = 0";
    } else if (gamma_u >= plant.C) {
      cert.note = fmt::format("gamma_u = {} >= C = {}: psi(1) = P(|C Y| >= gamma_u) = 0, so p = 0",
                              gamma_u, plant.C);
    } else {
      cert.note = "the certified lower bound is 0";
    }
  }
  return cert;
}

double SigmaNLowerBound(const Eigen::MatrixXd& B) {
  const Eigen::Index n = B.rows();
  if (n == 0 || B.cols() < n) return 0.0;
  RequireAllFinite("SigmaNLowerBound", "B", B);
  const Eigen::MatrixXd BBt = B * B.transpose();
  const double lambda = SymmetricEigenvalues(BBt)(0);
  const double norm = SpectralNorm(B);
  // Forming B B^T (m products per entry) and the symmetric eigensolver (backward stable)
  // are each within a few (n + m) eps ||B||^2 in the spectral norm; 64 n (n + m) covers
  // both with a wide factor (a stated margin, as FpMargin, not interval arithmetic).
  const double margin =
      64.0 * static_cast<double>(n) * static_cast<double>(n + B.cols()) * kEps * norm * norm;
  const double lower = lambda - margin;
  return lower > 0.0 ? std::sqrt(lower) : 0.0;
}

BmsbPlant BmsbPlantOf(const Problem& problem) {
  // The laws the certificate handles: DisturbanceLawInfo / ExcitationLawInfo
  // ::bmsb_certificate (lib/noise_law.h).
  constexpr const char* kWho = "CertifyBmsb";
  if (!Describe(problem.w_law).bmsb_certificate) {
    RejectArgument(kWho, "the disturbance law", ToString(problem.w_law),
                   fmt::format("{} (the certificate uses W symmetric and unimodal along every "
                               "direction, assump:bmsb); give k, Gamma_sb and p by hand in [bmsb] "
                               "instead",
                               BmsbCertificateDisturbanceLaws()));
  }
  if (!Describe(problem.v_law).bmsb_certificate) {
    RejectArgument(kWho, "the excitation law", ToString(problem.v_law),
                   fmt::format("{} (the certificate uses V symmetric, unimodal and uniform on a "
                               "ball, assump:bmsb); give k, Gamma_sb and p by hand in [bmsb] "
                               "instead",
                               BmsbCertificateExcitationLaws()));
  }
  BmsbPlant plant;
  // The library's one symmetry rule (lib/require.h), as the simulator applies it: the
  // eigenvalues are those of the symmetrised matrix (Sigma_W itself when symmetric).
  plant.lambda_min_Sigma_W = SymmetricEigenvalues(
      RequireSymmetric(kWho, "Sigma_W", problem.Sigma_W, "assump:disturbance"))(0);
  plant.m = problem.m();
  plant.C = problem.C;
  plant.D = problem.D();
  plant.kappa = problem.kappa;
  ValidatePlantNumbers(kWho, plant.lambda_min_Sigma_W, plant.m, plant.C, plant.D,
                       plant.kappa);
  if (problem.bmsb.directions == BmsbDirections::kPropagated) {
    plant.sigma_B = SigmaNLowerBound(problem.B);
    if (!(plant.sigma_B > 0.0)) {
      RejectArgument(kWho, "bmsb.directions", "\"propagated\"",
                     fmt::format("\"noise\" when B (n = {}, m = {}) is not of rank n: the "
                                 "propagated directions need sigma_n(B) > 0, and the kappa-step "
                                 "form for n > m is not proved (docs/bmsb-certificate.md, "
                                 "section 13; docs/paper-findings.md)",
                                 problem.n(), problem.m()),
                     "assump:bmsb");
    }
  }
  return plant;
}

BmsbCertificate CertifyBmsbForProblem(const Problem& problem, int k, double gamma_x,
                                      double gamma_u, const BmsbCertifyOptions& options) {
  return CertifyBmsb(k, gamma_x, gamma_u, BmsbPlantOf(problem), options);
}

BmsbOptimum OptimiseBmsb(const std::function<double(const BmsbCertificate&)>& target,
                         const BmsbPlant& plant, int k_min, int k_max,
                         const BmsbOptimiseOptions& options) {
  constexpr const char* kWho = "OptimiseBmsb";
  ValidatePlantNumbers(kWho, plant.lambda_min_Sigma_W, plant.m, plant.C, plant.D, plant.kappa);
  RequireFiniteNonnegative(kWho, "sigma_B", plant.sigma_B, "eqn:open-system");
  RequireAtLeast(kWho, "k_min", k_min, 1, "def:bmsb");
  RequireAtLeast(kWho, "k_max", k_max, k_min, "def:bmsb");
  BOUNDCHECK_ASSERT(target, "OptimiseBmsb needs a callable target");
  // The search box and the evaluation budget are nonempty.
  RequireGreater(kWho, "gamma_x_min_over_sigma", options.gamma_x_min_over_sigma, 0.0);
  RequireGreater(kWho, "gamma_x_max_over_sigma", options.gamma_x_max_over_sigma,
                 options.gamma_x_min_over_sigma);
  RequireGreater(kWho, "logit_max", options.logit_max, options.logit_min);
  RequireAtLeast(kWho, "max_evaluations_per_k", options.max_evaluations_per_k, 3);
  nlopt::algorithm algorithm = nlopt::LN_NELDERMEAD;
  if (options.algorithm == 1) {
    algorithm = nlopt::LN_BOBYQA;
  } else if (options.algorithm == 2) {
    algorithm = nlopt::LN_SBPLX;
  } else if (options.algorithm != 0) {
    RejectValue(kWho, "algorithm", options.algorithm, "0, 1 or 2");
  }

  // The scale of gamma_x: the noise's sigma, or with the propagated directions the larger
  // of sigma and the propagated excitation sigma_B C (whose term then sets where p is).
  const double sigma = plant.sigma_B > 0.0
                           ? std::max(std::sqrt(plant.lambda_min_Sigma_W), plant.sigma_B * plant.C)
                           : std::sqrt(plant.lambda_min_Sigma_W);
  const std::vector<double> lower = {std::log(options.gamma_x_min_over_sigma * sigma),
                                     options.logit_min};
  const std::vector<double> upper = {std::log(options.gamma_x_max_over_sigma * sigma),
                                     options.logit_max};
  auto to_gammas = [&](const std::vector<double>& x) {
    return std::pair<double, double>{std::exp(x[0]), plant.C / (1.0 + std::exp(-x[1]))};
  };
  auto logit = [](double fraction) { return std::log(fraction / (1.0 - fraction)); };

  BmsbOptimum result;
  result.target = kInf;
  TailCache().clear();  // the fast evaluation's cache serves one search
  std::exception_ptr failure;
  std::vector<double> previous_best_x;

  for (int k = k_min; k <= k_max; ++k) {
    BmsbCertificate best_k;
    double best_k_target = kInf;
    std::vector<double> best_k_x;
    bool best_k_pending = false;
    auto objective = [&](const std::vector<double>& x) -> double {
      try {
        const auto [gamma_x, gamma_u] = to_gammas(x);
        auto value_of = [&](const BmsbCertificate& c) {
          const double v = target(c);
          return std::isnan(v) ? kInf : v;
        };
        if (options.target_monotone_in_p) {
          // The fast evaluation: p of the exact certificate lies in [lo, hi]; a target that
          // is non-increasing in p and equal at both ends has that value at p as well.
          {
            const detail::PEnclosure enclosure =
                detail::CertifiedPEnclosure(k, gamma_x, gamma_u, plant, options.certify);
            const detail::PEnclosure* p = &enclosure;
            BmsbCertificate probe = CertificateInputs(k, gamma_x, gamma_u,
                                                      plant.lambda_min_Sigma_W, plant.m, plant.C,
                                                      plant.D, plant.kappa, options.certify,
                                                      plant.sigma_B);
            probe.p = p->hi;
            const double at_hi = value_of(probe);
            probe.p = p->lo;
            const double at_lo = value_of(probe);
            if (at_lo == at_hi) {
              ++result.fast_evaluations;
              result.log.push_back({k, gamma_x, gamma_u, p->lo, at_lo});
              if (at_lo < best_k_target) {
                best_k_target = at_lo;
                best_k_x = x;
                best_k_pending = true;  // its certificate is computed once, at the end of k
              }
              return std::isfinite(at_lo) ? at_lo : std::numeric_limits<double>::max();
            }
          }
        }
        ++result.exact_evaluations;
        BmsbCertificate cert = CertifyBmsb(k, gamma_x, gamma_u, plant, options.certify);
        const double value = value_of(cert);
        result.log.push_back({k, gamma_x, gamma_u, cert.p, value});
        if (value < best_k_target) {
          best_k_target = value;
          best_k = std::move(cert);
          best_k_x = x;
          best_k_pending = false;
        }
        // A comparison-based method needs only an order; keep it finite for NLopt.
        return std::isfinite(value) ? value : std::numeric_limits<double>::max();
      } catch (...) {
        failure = std::current_exception();
        throw nlopt::forced_stop();
      }
    };
    std::vector<std::vector<double>> starts = {
        {std::log(0.3 * sigma), logit(0.3)},
        {std::log(0.05 * sigma), logit(0.1)},
        {std::log(1.0 * sigma), logit(0.6)},
    };
    if (!previous_best_x.empty()) starts.front() = previous_best_x;
    const int per_start = std::max(3, options.max_evaluations_per_k / static_cast<int>(starts.size()));
    for (std::vector<double> x : starts) {
      for (int i = 0; i < 2; ++i) x[i] = std::clamp(x[i], lower[i], upper[i]);
      nlopt::opt opt(algorithm, 2);
      opt.set_lower_bounds(lower);
      opt.set_upper_bounds(upper);
      opt.set_xtol_rel(options.xtol_rel);
      opt.set_ftol_rel(options.ftol_rel);
      opt.set_maxeval(per_start);
      opt.set_initial_step(std::vector<double>{0.7, 1.0});
      using Objective = decltype(objective);
      opt.set_min_objective(
          [](const std::vector<double>& xv, std::vector<double>& /*grad*/, void* data) {
            return (*static_cast<Objective*>(data))(xv);
          },
          &objective);
      double value = 0.0;
      try {
        opt.optimize(x, value);
      } catch (const nlopt::forced_stop&) {
        if (failure) std::rethrow_exception(failure);
        throw;
      } catch (const std::runtime_error&) {
        // NLopt gave up (roundoff, failure): the evaluations so far are kept.
        if (failure) std::rethrow_exception(failure);
      }
    }
    if (best_k_pending) {
      // The best of this k came from the fast evaluation: its exact certificate, whose
      // target is the one the search saw (the enclosure held it).
      const auto [gamma_x, gamma_u] = to_gammas(best_k_x);
      ++result.exact_evaluations;
      best_k = CertifyBmsb(k, gamma_x, gamma_u, plant, options.certify);
      double value = target(best_k);
      if (std::isnan(value)) value = kInf;
      BOUNDCHECK_ASSERT(value == best_k_target,
                        "OptimiseBmsb: the fast evaluation's target differs from the exact one");
    }
    if (!best_k_x.empty()) previous_best_x = best_k_x;
    result.best_per_k.push_back(best_k);
    result.target_per_k.push_back(best_k_target);
    if (best_k_target < result.target) {
      result.target = best_k_target;
      result.best = best_k;
    }
  }
  if (!std::isfinite(result.target)) {
    throw NumericalError(
        fmt::format("OptimiseBmsb: no (k, gamma_x, gamma_u) with k in [{}, {}] gave a finite "
                    "target (def:bmsb)",
                    k_min, k_max),
        result.target);
  }
  return result;
}

}  // namespace boundcheck::bounds
