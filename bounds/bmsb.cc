#include "bounds/bmsb.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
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

double Phic(double x) { return 0.5 * boost::math::erfc(x / std::sqrt(2.0)); }
double NormalPdf(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2.0 * kPi); }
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
ProbabilityEnclosure JensenChordTail(double alpha, double beta, double r, int m,
                                     double quad_tol) {
  const BallProjectionLaw law(m);
  const double y_star = r / beta;
  const double scale = alpha / beta;  // width in y over which h changes
  const double curvature = (beta / alpha) * (beta / alpha);
  auto u_of = [&](double y) { return (r - beta * y) / alpha; };

  struct Node {
    double y, F, M, S2, h, g;
  };
  auto make_node = [&](double y) {
    const BallProjectionLaw::Moments mo = law.At(y);
    const double u = u_of(y);
    return Node{y, mo.F, mo.M, mo.S2, Phic(u), u * NormalPdf(u)};
  };
  struct Interval {
    Node a, b;
    double lower, upper;
  };
  auto make_interval = [&](const Node& a, const Node& b) {
    Interval iv{a, b, 0.0, 0.0};
    const double mass = b.F - a.F;
    if (!(mass > 0.0) || !(b.y > a.y)) return iv;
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
    const double at_mean = Phic(u_of(ybar));
    const double chord = a.h + (b.h - a.h) * (ybar - a.y) / (b.y - a.y);
    const bool convex = b.y <= y_star;
    const double g_min = std::min(a.g, b.g), g_max = std::max(a.g, b.g);
    const double h2_min = curvature * g_min, h2_max = curvature * g_max;
    const double taylor_lo = at_mean + 0.5 * (h2_min >= 0.0 ? h2_min * var_lo : h2_min * var_hi);
    const double taylor_hi = at_mean + 0.5 * (h2_max >= 0.0 ? h2_max * var_hi : h2_max * var_lo);
    double lo = std::max(convex ? at_mean : chord, taylor_lo);
    double hi = std::min(convex ? chord : at_mean, taylor_hi);
    if (lo > hi) std::swap(lo, hi);  // rounding only
    iv.lower = mass * lo;
    iv.upper = mass * hi;
    return iv;
  };

  std::vector<double> ys;
  constexpr int kBaseIntervals = 16;  // uniform in the angle: dense near the ends y = -1, 1
  for (int i = 0; i <= kBaseIntervals; ++i) ys.push_back(-std::cos(kPi * i / kBaseIntervals));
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
    return x.upper - x.lower < y.upper - y.lower;
  };
  std::vector<Interval> heap;
  Node prev = make_node(ys[0]);
  for (std::size_t i = 1; i < ys.size(); ++i) {
    const Node next = make_node(ys[i]);
    heap.push_back(make_interval(prev, next));
    prev = next;
  }
  std::make_heap(heap.begin(), heap.end(), narrower);
  auto total_width = [&]() {
    double total = 0.0;
    for (const Interval& iv : heap) total += iv.upper - iv.lower;
    return total;
  };
  double width = total_width();
  const double one_sided_tol = 0.5 * quad_tol;
  while (width > one_sided_tol && static_cast<int>(heap.size()) < kMaxQuadIntervals) {
    std::pop_heap(heap.begin(), heap.end(), narrower);
    const Interval iv = heap.back();
    heap.pop_back();
    const double mid_y = 0.5 * (iv.a.y + iv.b.y);
    if (!(mid_y > iv.a.y && mid_y < iv.b.y)) {  // cannot split further
      heap.push_back(iv);
      std::push_heap(heap.begin(), heap.end(), narrower);
      break;
    }
    const Node mid = make_node(mid_y);
    const Interval left = make_interval(iv.a, mid), right = make_interval(mid, iv.b);
    width += (left.upper - left.lower) + (right.upper - right.lower) - (iv.upper - iv.lower);
    heap.push_back(left);
    std::push_heap(heap.begin(), heap.end(), narrower);
    heap.push_back(right);
    std::push_heap(heap.begin(), heap.end(), narrower);
    if (heap.size() % 256 == 0) width = total_width();  // no drift from the running sum
  }
  double lower = 0.0, upper = 0.0;
  for (const Interval& iv : heap) {
    lower += iv.lower;
    upper += iv.upper;
  }
  const double margin = FpMargin(1.0) * static_cast<double>(heap.size());
  return {std::clamp(2.0 * lower - margin, 0.0, 1.0), std::clamp(2.0 * upper + margin, 0.0, 1.0)};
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
class Formula {
 public:
  Formula(int k, double gamma_x, double gamma_u, double sigma, int m, double C, double D,
          int n_b, double f, double quad_tol)
      : k_(k), gamma_x_(gamma_x), gamma_u_(gamma_u), sigma_(sigma), m_(m), C_(C), D_(D),
        n_b_(n_b), f_(f), quad_tol_(quad_tol) {}

  struct Bound {
    double value;  // the bound (lower for a cell, upper for a point)
    double width;  // enclosure widths it gave away
  };

  // s(b) with a = cos(theta), b = sin(theta).
  double Threshold(double a, double b) const {
    return std::sqrt(gamma_x_ * gamma_x_ * a * a + gamma_u_ * gamma_u_ * b * b);
  }

  // psi(b) = P(|b C Y| >= s(b)) = P(|Y| >= s(b)/(b C)).
  ProbabilityEnclosure Psi(double a, double b) const {
    if (b <= 0.0) return {0.0, 0.0};  // P(0 >= s) with s > 0
    const double value = BallProjectionTail(Threshold(a, b) / (b * C_), m_);
    if (value == 0.0) return {0.0, 0.0};  // rho >= 1: exactly 0
    return Enclose(value, FpMargin(1.0));
  }

  ProbabilityEnclosure Tail(double alpha, double beta, double r) const {
    return GaussianPlusBallTail(alpha, beta, r, m_, quad_tol_);
  }

  // Lower bound on the cell [theta0, theta1]: each occurrence at its worst case.
  //  - psi is non-decreasing in b (s(b)/b = sqrt(gamma_x^2 (1/b^2 - 1) + gamma_u^2)
  //    decreases): psi(b_lo).
  //  - P(|a sigma Z + b C Y| >= r) is non-decreasing in a and in b and non-increasing in
  //    r: a_min = cos(theta1), b_lo = sin(theta0), r = max(s(b_lo), s(b_hi)) [+ b_hi D]
  //    (s^2 = gamma_x^2 + (gamma_u^2 - gamma_x^2) b^2 is monotone in b).
  Bound CellLower(double theta0, double theta1) const {
    const double b_lo = std::sin(theta0), b_hi = std::sin(theta1);
    const double a_at_lo = std::cos(theta0), a_min = std::cos(theta1);
    const double s_max = std::max(Threshold(a_at_lo, b_lo), Threshold(a_min, b_hi));
    const ProbabilityEnclosure psi = Psi(a_at_lo, b_lo);
    double sum = psi.lower, width = psi.width();
    if (n_b_ > 0) {
      const ProbabilityEnclosure q = Tail(a_min * sigma_, b_lo * C_, s_max + b_hi * D_);
      const bool use_q = q.lower > psi.lower;
      sum += n_b_ * (use_q ? q.lower : psi.lower);
      width += n_b_ * (use_q ? q.width() : psi.width());
    }
    if (k_ - 1 - n_b_ > 0) {
      const ProbabilityEnclosure q = Tail(a_min * sigma_, b_lo * C_, s_max);
      const bool use_q = q.lower > psi.lower;
      sum += (k_ - 1 - n_b_) * (use_q ? q.lower : psi.lower);
      width += (k_ - 1 - n_b_) * (use_q ? q.width() : psi.width());
    }
    return {std::max(0.0, f_ / k_ * sum), f_ / k_ * width};
  }

  // Upper bound of the formula at one theta: an upper bound of the infimum.
  double PointUpper(double theta) const {
    const double b = std::sin(theta), a = std::cos(theta);
    const double s = Threshold(a, b);
    const double psi = Psi(a, b).upper;
    double sum = psi;
    if (n_b_ > 0) sum += n_b_ * std::max(psi, Tail(a * sigma_, b * C_, s + b * D_).upper);
    if (k_ - 1 - n_b_ > 0) sum += (k_ - 1 - n_b_) * std::max(psi, Tail(a * sigma_, b * C_, s).upper);
    return f_ / k_ * sum;
  }

 private:
  int k_;
  double gamma_x_, gamma_u_, sigma_;
  int m_;
  double C_, D_;
  int n_b_;
  double f_, quad_tol_;
};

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

BmsbCertificate CertifyBmsb(int k, double gamma_x, double gamma_u, double lambda_min_Sigma_W,
                            int m, double C, double D, int kappa,
                            const BmsbCertifyOptions& options) {
  constexpr const char* kWho = "CertifyBmsb";
  RequireAtLeast(kWho, "k", k, 1, "def:bmsb");
  RequireFinitePositive(kWho, "gamma_x", gamma_x, "def:bmsb");
  RequireFinitePositive(kWho, "gamma_u", gamma_u, "def:bmsb");
  ValidatePlantNumbers(kWho, lambda_min_Sigma_W, m, C, D, kappa);
  RequireInInterval(kWho, "rel_tol", options.rel_tol, {0.0, 1.0, true, true});
  RequireAtLeast(kWho, "initial_cells", options.initial_cells, 1);
  RequireAtLeast(kWho, "max_cells", options.max_cells, options.initial_cells);
  RequireGreaterOrEqual(kWho, "abs_tol", options.abs_tol, 0.0);
  RequireGreater(kWho, "quad_tol", options.quad_tol, 0.0);

  BmsbCertificate cert{
      .k = k,
      .gamma_x = gamma_x,
      .gamma_u = gamma_u,
      .lambda_min_Sigma_W = lambda_min_Sigma_W,
      .m = m,
      .C = C,
      .D = D,
      .kappa = kappa,
      .options = options,
      // Number of the times t-1 = j+1..j+k-1 that can be block starts (multiples of kappa).
      .block_starts = options.count_block_starts ? (k - 1 + kappa - 1) / kappa : k - 1,
      .shift_factor = options.unimodal_shift ? 1.0 : 0.5,
  };

  const Formula formula(k, gamma_x, gamma_u, std::sqrt(lambda_min_Sigma_W), m, C, D,
                        cert.block_starts, cert.shift_factor, options.quad_tol);

  struct Cell {
    double theta0, theta1, lower, width;
  };
  auto higher = [](const Cell& x, const Cell& y) { return x.lower > y.lower; };  // min-heap
  std::vector<Cell> heap;
  heap.reserve(static_cast<std::size_t>(options.initial_cells) * 4);
  const double half_pi = 0.5 * kPi;
  double p_upper = std::min(formula.PointUpper(0.0), formula.PointUpper(half_pi));
  auto add_cell = [&](double theta0, double theta1) {
    const Formula::Bound bound = formula.CellLower(theta0, theta1);
    heap.push_back({theta0, theta1, bound.value, bound.width});
    std::push_heap(heap.begin(), heap.end(), higher);
    p_upper = std::min(p_upper, formula.PointUpper(0.5 * (theta0 + theta1)));
  };
  for (int i = 0; i < options.initial_cells; ++i) {
    const double theta0 = half_pi * i / options.initial_cells;
    const double theta1 = i + 1 == options.initial_cells ? half_pi
                                                          : half_pi * (i + 1) / options.initial_cells;
    add_cell(theta0, theta1);
  }
  // Branch and bound: bisect the cell with the smallest lower bound until it is within
  // rel_tol of the best certified upper bound.
  for (;;) {
    const Cell& top = heap.front();
    if (top.lower >= (1.0 - options.rel_tol) * p_upper - options.abs_tol) {
      cert.converged = true;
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
  cert.p = worst.lower;
  cert.p_upper = p_upper;
  cert.b_lo = std::sin(worst.theta0);
  cert.b_hi = std::sin(worst.theta1);
  cert.cells = static_cast<int>(heap.size());
  cert.error_accounted = worst.width;
  cert.min_cell_width = half_pi;
  for (const Cell& cell : heap) {
    cert.min_cell_width = std::min(cert.min_cell_width, cell.theta1 - cell.theta0);
    cert.max_error_accounted = std::max(cert.max_error_accounted, cell.width);
  }
  if (cert.p <= 0.0) {
    if (k == 1) {
      cert.note = "k = 1: the state part of Z_{j+1} is F_j-measurable, psi(0) = 0, so p = 0";
    } else if (gamma_u >= C) {
      cert.note = fmt::format("gamma_u = {} >= C = {}: psi(1) = P(|C Y| >= gamma_u) = 0, so p = 0",
                              gamma_u, C);
    } else {
      cert.note = "the certified lower bound is 0";
    }
  }
  return cert;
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
  return plant;
}

BmsbCertificate CertifyBmsbForProblem(const Problem& problem, int k, double gamma_x,
                                      double gamma_u, const BmsbCertifyOptions& options) {
  const BmsbPlant plant = BmsbPlantOf(problem);
  return CertifyBmsb(k, gamma_x, gamma_u, plant.lambda_min_Sigma_W, plant.m, plant.C, plant.D,
                     plant.kappa, options);
}

BmsbOptimum OptimiseBmsb(const std::function<double(const BmsbCertificate&)>& target,
                         const BmsbPlant& plant, int k_min, int k_max,
                         const BmsbOptimiseOptions& options) {
  constexpr const char* kWho = "OptimiseBmsb";
  ValidatePlantNumbers(kWho, plant.lambda_min_Sigma_W, plant.m, plant.C, plant.D, plant.kappa);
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

  const double sigma = std::sqrt(plant.lambda_min_Sigma_W);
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
  std::exception_ptr failure;
  std::vector<double> previous_best_x;

  for (int k = k_min; k <= k_max; ++k) {
    BmsbCertificate best_k;
    double best_k_target = kInf;
    std::vector<double> best_k_x;
    auto objective = [&](const std::vector<double>& x) -> double {
      try {
        const auto [gamma_x, gamma_u] = to_gammas(x);
        BmsbCertificate cert = CertifyBmsb(k, gamma_x, gamma_u, plant.lambda_min_Sigma_W, plant.m,
                                           plant.C, plant.D, plant.kappa, options.certify);
        double value = target(cert);
        if (std::isnan(value)) value = kInf;
        result.log.push_back({k, gamma_x, gamma_u, cert.p, value});
        if (value < best_k_target) {
          best_k_target = value;
          best_k = std::move(cert);
          best_k_x = x;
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
