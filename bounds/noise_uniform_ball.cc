// The uniform-ball excitation's constant M_Vbar of bounds/noise_constants.h
// (LogExpNormUniformBallImage, eqn:closed-loop-system with assump:exciting-noise) and
// E|V|^2; the other half of the noise constants is bounds/noise_constants.cc, and the machinery
// both use is bounds/detail/noise_detail.h.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "bounds/noise_constants.h"
#include "bounds/detail/noise_detail.h"
#include "bounds/detail/noise_rqmc.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::bounds {

// ===========================================================================
// Uniform excitation

namespace {

// A split point this close to an end of [lo, 1] is no split: one panel is used.
constexpr double kSplitMargin = 1e-12;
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
    if (split > lo + kSplitMargin && split < hi - kSplitMargin) {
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

// The arguments of the uniform excitation's image R S (m >= 1, R n x (kappa m) finite,
// C > 0): the checks both constants of this file start with.
void ValidateUniformImage(const char* where, const Eigen::MatrixXd& R, int m, double C) {
  RequireAtLeast(where, "m", m, 1, "assump:exciting-noise");
  if (R.rows() == 0 || R.cols() == 0 || R.cols() % m != 0) {
    RejectShape(where, "R", R.rows(), R.cols(),
                fmt::format("n x (kappa m) with m = {} and kappa >= 1", m),
                "eqn:closed-loop-system");
  }
  RequireFinitePositive(where, "C", C, "assump:exciting-noise");
  RequireAllFinite(where, "R", R, "eqn:closed-loop-system");
}

}  // namespace

LogExpectation LogExpNormUniformBallImage(const Eigen::MatrixXd& R, int m, double C) {
  return LogExpNormUniformBallImage(R, m, C, NoiseMethodOptions{});
}

LogExpectation LogExpNormUniformBallImage(const Eigen::MatrixXd& R, int m, double C,
                                          const NoiseMethodOptions& options) {
  constexpr const char* kWhere = "LogExpNormUniformBallImage";
  ValidateUniformImage(kWhere, R, m, C);
  const int kappa = static_cast<int>(R.cols() / m);
  const int km = kappa * m;
  if (R.cwiseAbs().maxCoeff() == 0.0) return {0.0, 0.0, "exact (R = 0)"};
  const Eigen::MatrixXd M = C * R;  // |R s| = |M x| for s = C x, x in the unit balls

  const bool deterministic_possible = UniformImageHasQuadrature(kappa, m);
  const bool use_rqmc = options.method == NoiseMethod::kRandomizedQmc ||
                        (options.method == NoiseMethod::kAuto && !deterministic_possible);
  if (!use_rqmc && !deterministic_possible) {
    RejectArgument(kWhere, "the method", "quadrature",
                   fmt::format("RQMC (or automatic) for kappa m = {} > 3 (kappa = {}, m = {})",
                               km, kappa, m),
                   "eqn:closed-loop-system");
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
  RequireAtLeast("TraceSigmaVUniformBall", "m", m, 1, "assump:exciting-noise");
  RequireFiniteNonnegative("TraceSigmaVUniformBall", "C", C, "assump:exciting-noise");
  // E|V|^2 = C^2 E rho^2 with rho density m r^{m-1}: E rho^2 = m/(m+2).
  return static_cast<double>(m) * C * C / (m + 2.0);
}

// ===========================================================================
// The joint constant M_{Vbar+Wbar} = ln E e^{|Wbar + Vbar|} (slack ledger, link L9)

namespace {

// ln E e^{|c + X|} for X ~ N(0, s2) (s2 > 0), c >= 0, in closed form:
//   E e^{|c+X|} = e^{s2/2} (e^{c} Phi((c + s2)/s) + e^{-c} Phi((s2 - c)/s)).
double LogExpAbsShiftedNormal(double c, double s2) {
  const double s = std::sqrt(s2);
  const auto log_phi = [](double x) { return std::log(0.5 * std::erfc(-x / std::numbers::sqrt2)); };
  const double first = c + log_phi((c + s2) / s);   // Phi >= 1/2 here: finite
  const double second = -c + log_phi((s2 - c) / s);  // may be -inf (erfc underflow): no term
  return 0.5 * s2 + first + std::log1p(std::exp(second - first));
}

}  // namespace

LogExpectation LogExpNormGaussianPlusUniformBallImage(const Eigen::MatrixXd& Sigma,
                                                      const Eigen::MatrixXd& R, int m, double C,
                                                      const NoiseMethodOptions& options) {
  constexpr const char* kWhere = "LogExpNormGaussianPlusUniformBallImage";
  ValidateUniformImage(kWhere, R, m, C);
  RequireShape(kWhere, "Sigma", Sigma, R.rows(), R.rows(), "eqn:closed-loop-system", " = n x n");
  const Eigen::MatrixXd S = RequireSymmetric(kWhere, "Sigma", Sigma, "eqn:closed-loop-system");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S);
  const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);
  if (!(lambda.maxCoeff() > 0.0)) {
    RejectArgument(kWhere, "Sigma", "zero", "positive semidefinite and nonzero",
                   "eqn:closed-loop-system");
  }
  const int n = static_cast<int>(R.rows());
  const int kappa = static_cast<int>(R.cols() / m);
  double image_top = 0.0;  // |R s| <= C sum_j ||R_j|| on the product of balls
  for (int j = 0; j < kappa; ++j) image_top += C * SpectralNorm(R.middleCols(j * m, m));

  if (n == 1 && kappa == 1 && options.method != NoiseMethod::kRandomizedQmc) {
    // Wbar + Vbar = X + a t with a = C |R|, t the first coordinate of a uniform point of
    // the unit m-ball (density w(t) = c_m (1 - t^2)^{(m-1)/2} on [-1, 1]); by symmetry
    // E e^{|X + a t|} = 2 int_0^1 w(t) Psi(a t) dt with Psi the closed form above.
    const double s2 = lambda(0), a = C * R.norm();
    const double log_cm = std::lgamma(0.5 * m + 1.0) - std::lgamma(0.5 * m + 0.5) -
                          0.5 * std::log(kPi);
    const LogMode mode = MakeLogMode(0.5 * s2 + a + std::log(2.0));
    const double tol = ReachableTol(mode);
    double error = 0.0;
    const double average =
        2.0 * Integrate(
                  [&](double t) {
                    const double log_w = log_cm + 0.5 * (m - 1) * std::log1p(-t * t);
                    const double log_psi = LogExpAbsShiftedNormal(a * t, s2);
                    // mode.Integrand(log_psi) weighted by w: expm1 form keeps sum(w) = 1
                    return mode.small ? std::exp(log_w) * std::expm1(log_psi)
                                      : std::exp(log_w + log_psi - mode.top);
                  },
                  0.0, 1.0, &error, tol, AbsoluteFloor(mode, tol), a, Peak::kHigh);
    LogExpectation result = mode.Finish(
        average, 2.0 * error,
        fmt::format("closed form in Wbar (Gaussian, variance {:.17g}) and adaptive "
                    "Gauss-Kronrod (21-point) over the excitation's coordinate (|R| C = {:.17g}, "
                    "m = {})",
                    s2, a, m));
    CheckContract(kWhere, result);
    return result;
  }

  ValidateRqmcOptions(kWhere, options);
  const Eigen::MatrixXd root = eig.eigenvectors() * lambda.cwiseSqrt().asDiagonal();
  const LogExpectation gaussian = LogExpNormGaussian(S);
  const LogMode mode = MakeLogMode(gaussian.value + image_top);
  const int per_ball = m == 1 ? 1 : m + 1;  // m = 1: s = 2x - 1; else direction and radius
  const int dim = n + kappa * per_ball;
  const MeanAndError me = Rqmc(
      dim, options,
      [&](const double* x) {
        Eigen::VectorXd z(n), v(R.cols());
        for (int i = 0; i < n; ++i) z(i) = NormalQuantile(x[i]);
        for (int j = 0; j < kappa; ++j) {
          const double* b = x + n + j * per_ball;
          if (m == 1) {
            v(j) = C * (2.0 * b[0] - 1.0);
            continue;
          }
          Eigen::VectorXd d(m);
          for (int i = 0; i < m; ++i) d(i) = NormalQuantile(b[i]);
          const double dn = d.norm();
          v.segment(j * m, m) = (dn > 0.0 ? C * std::pow(b[m], 1.0 / m) / dn : 0.0) * d;
        }
        return mode.Integrand((root * z + R * v).norm());
      },
      [&](double mean, double se) { return mode.Finish(mean, se, std::string()); });
  LogExpectation result = mode.Finish(
      me.mean, me.standard_error,
      RqmcName(options, me.points,
               fmt::format("Gaussian Wbar (n = {}) plus {} uniform {}-ball(s) through R", n,
                           kappa, m)));
  RequireFiniteRqmc(kWhere, result, "e^(|x + R s|)", mode.top);
  return result;
}

}  // namespace boundcheck::bounds
