#include "checks/ledger_measurements.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "bounds/noise_constants.h"
#include "bounds/reachability.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"
#include "lib/sim/simulator.h"
#include "lib/stats.h"

namespace boundcheck::ledger {

// ===========================================================================
// L6-L8: the certified control error
// ===========================================================================

namespace {

// A Taylor model of a matrix quantity X(theta + d) on the eps-balls: its centre's norm,
// a bound on the norm of its first-order term and one on its remainder.
struct Taylor {
  double n0 = 0.0, b1 = 0.0, br = 0.0;
};

// Z = X Y with ||Z_0|| = z0: first order X_0 Y_1 + X_1 Y_0, the rest in the remainder.
Taylor Mul(const Taylor& x, const Taylor& y, double z0) {
  Taylor z;
  z.n0 = z0;
  z.b1 = x.n0 * y.b1 + x.b1 * y.n0;
  z.br = x.n0 * y.br + x.br * y.n0 + x.b1 * y.b1 + x.b1 * y.br + x.br * y.b1 + x.br * y.br;
  return z;
}

// Z = X^dagger for X of full row rank with a = ||X_0^dagger||, E = X_1 + X_r, e = b1 + br,
// a e < 1 (else +inf). Wedin's identity for full row rank (P_X = X^dagger X, the projector
// on the row space):  X^dagger - X_0^dagger = -X^dagger E X_0^dagger + (I - P_X) E^T
// X_0^dagger^T X_0^dagger. Its first order dX^dagger[X_1] = -X_0^dagger X_1 X_0^dagger + (I -
// P_0) X_1^T X_0^dagger^T X_0^dagger has norm <= 2 a^2 b1; the rest is dX^dagger[X_r] (<= 2 a^2
// br) plus -(X^dagger - X_0^dagger) E X_0^dagger + (P_X - P_0) E^T X_0^dagger^T X_0^dagger,
// with ||X^dagger - X_0^dagger|| <= e a (a + b), ||P_X - P_0|| = ||(I - P_0) P_X|| <= e b and
// b = ||X^dagger|| <= a / (1 - a e):  <= e^2 a^2 (a + 2 b).
Taylor TaylorPseudoInverse(const Taylor& x, double a) {
  Taylor z;
  z.n0 = a;
  z.b1 = 2.0 * a * a * x.b1;
  const double e = x.b1 + x.br;
  if (!(a * e < 1.0)) {
    z.br = kInf;
    return z;
  }
  const double b = a / (1.0 - a * e);
  z.br = 2.0 * a * a * x.br + e * e * a * a * (a + 2.0 * b);
  return z;
}

// Nuclear norm (sum of singular values).
double NuclearNorm(const Eigen::MatrixXd& M) {
  if (M.rows() == 1 || M.cols() == 1) return M.norm();
  if (M.rows() == 2 && M.cols() == 2) {
    const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
    return std::sqrt(M.squaredNorm() + 2.0 * std::abs(det));
  }
  return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues().sum();
}

// The points of the cube-surface grid of S^{d-1} on the faces u_k = +1 (h is even in each
// argument, so one of +-u suffices), normalised; K + 1 nodes per free coordinate.
std::vector<Eigen::VectorXd> SphereGrid(int d, int K) {
  std::vector<Eigen::VectorXd> out;
  if (d == 1) {
    out.push_back(Eigen::VectorXd::Ones(1));
    return out;
  }
  std::vector<int> idx(static_cast<std::size_t>(d - 1), 0);
  for (int face = 0; face < d; ++face) {
    std::fill(idx.begin(), idx.end(), 0);
    for (;;) {
      Eigen::VectorXd u(d);
      int c = 0;
      for (int k = 0; k < d; ++k) {
        u(k) = k == face ? 1.0 : -1.0 + 2.0 * idx[static_cast<std::size_t>(c++)] / K;
      }
      out.push_back(u / u.norm());
      int pos = 0;
      while (pos < d - 1 && ++idx[static_cast<std::size_t>(pos)] > K) {
        idx[static_cast<std::size_t>(pos)] = 0;
        ++pos;
      }
      if (pos == d - 1) break;
    }
  }
  return out;
}

double GridCount(int d, int K) {
  return d == 1 ? 1.0 : d * std::pow(K + 1.0, d - 1);
}

// Covering radius of SphereGrid(d, K) (Euclidean): sqrt(d - 1) / K.
double GridRadius(int d, int K) { return d == 1 ? 0.0 : std::sqrt(d - 1.0) / K; }

}  // namespace

Eigen::MatrixXd DeadbeatGainJacobian(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                     int kappa) {
  const Eigen::Index n = A.rows(), m = B.cols();
  std::vector<Eigen::MatrixXd> P(static_cast<std::size_t>(kappa) + 1);
  P[0] = Eigen::MatrixXd::Identity(n, n);
  for (int j = 1; j <= kappa; ++j) P[static_cast<std::size_t>(j)] = P[j - 1] * A;
  const Eigen::MatrixXd R = ReachabilityMatrix(A, B, kappa);
  const Eigen::MatrixXd Minv = (R * R.transpose()).inverse();
  const Eigen::MatrixXd Rdag = R.transpose() * Minv;
  const Eigen::Index params = n * n + n * m;
  Eigen::MatrixXd J(kappa * m * n, params);
  for (Eigen::Index k = 0; k < params; ++k) {
    Eigen::MatrixXd dA = Eigen::MatrixXd::Zero(n, n), dB = Eigen::MatrixXd::Zero(n, m);
    if (k < n * n) {
      dA(k % n, k / n) = 1.0;
    } else {
      dB((k - n * n) % n, (k - n * n) / n) = 1.0;
    }
    // d(A^j) = d(A^{j-1}) A + A^{j-1} dA; dR_j = d(A^j) B + A^j dB.
    Eigen::MatrixXd dP = Eigen::MatrixXd::Zero(n, n), dR(n, kappa * m);
    for (int j = 0; j < kappa; ++j) {
      if (j > 0) dP = dP * A + P[static_cast<std::size_t>(j) - 1] * dA;
      dR.middleCols(j * m, m) = dP * B + P[static_cast<std::size_t>(j)] * dB;
    }
    dP = dP * A + P[static_cast<std::size_t>(kappa) - 1] * dA;  // d(A^kappa)
    const Eigen::MatrixXd dM = dR * R.transpose() + R * dR.transpose();
    const Eigen::MatrixXd dRdag = dR.transpose() * Minv - Rdag * dM * Minv;
    const Eigen::MatrixXd dg = dRdag * P[static_cast<std::size_t>(kappa)] + Rdag * dP;
    J.col(k) = Eigen::Map<const Eigen::VectorXd>(dg.data(), dg.size());
  }
  return J;
}

double ControlErrorCertificate::GainError(double eps) const {
  const Taylor a{norm_A_pow[1], eps, 0.0}, b{norm_A_pow_B[0], eps, 0.0};
  Taylor power{1.0, 0.0, 0.0};  // A^0
  double b1_sq = 0.0, br_sq = 0.0;
  for (int j = 0; j < kappa; ++j) {
    if (j > 0) power = Mul(power, a, norm_A_pow[static_cast<std::size_t>(j)]);
    const Taylor block = Mul(power, b, norm_A_pow_B[static_cast<std::size_t>(j)]);
    b1_sq += block.b1 * block.b1;
    br_sq += block.br * block.br;
  }
  power = Mul(power, a, norm_A_pow[static_cast<std::size_t>(kappa)]);
  // ||[E_0, ..., E_{kappa-1}]|| <= sqrt(sum ||E_j||^2).
  const Taylor r{norm_R, std::sqrt(b1_sq), std::sqrt(br_sq)};
  const Taylor rdag = TaylorPseudoInverse(r, norm_Rdag);
  const Taylor g = Mul(rdag, power, norm_g);
  return eps * op_norm + g.br;
}

double ControlErrorCertificate::Delta(double eps) const {
  const double G = GainError(eps);
  if (!(G < sigma_min_g)) return 2.0 * D;
  return std::min(2.0 * D, 2.0 * D * G / (sigma_min_g - G));
}

double ControlErrorCertificate::Curve(double e) const {
  if (eps.empty() || e >= eps.back()) return delta.empty() ? 2.0 * D : delta.back();
  const auto it = std::upper_bound(eps.begin(), eps.end(), e);
  const std::size_t i = static_cast<std::size_t>(it - eps.begin());  // eps[i-1] <= e < eps[i]
  const double t = (e - eps[i - 1]) / (eps[i] - eps[i - 1]);
  return delta[i - 1] + t * (delta[i] - delta[i - 1]);
}

ControlErrorCertificate CertifyControlError(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                            int kappa, double D) {
  constexpr const char* kWhere = "CertifyControlError";
  RequireFinitePositive(kWhere, "D", D, "lemma:control-error");
  const bounds::Reachability reach = bounds::ComputeReachability(A, B, kappa);
  if (!reach.reachable) {
    RejectArguments(kWhere, "(A, B) is not kappa-step reachable, but must be",
                    "assump:reachable");
  }
  ControlErrorCertificate c;
  c.n = static_cast<int>(A.rows());
  c.m = static_cast<int>(B.cols());
  c.kappa = kappa;
  c.D = D;
  const Eigen::MatrixXd g = DeadbeatGain(A, B, kappa);
  c.sigma_min_g = SigmaMin(g);
  if (!(g.rows() >= g.cols() && NumericalRank(g) == c.n && c.sigma_min_g > 0.0)) {
    RejectArguments(kWhere, "g(A, B) does not have full column rank, but must",
                    "sigma_min(g) > 0, ERRATA F5");
  }
  const int n = c.n, m = c.m;
  // Norms of the centre.
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n);
  for (int j = 0; j <= kappa; ++j) {
    c.norm_A_pow.push_back(SpectralNorm(P));
    c.norm_A_pow_B.push_back(SpectralNorm(P * B));
    P = P * A;
  }
  const Eigen::MatrixXd R = ReachabilityMatrix(A, B, kappa);
  const Eigen::MatrixXd RRt = R * R.transpose();
  c.norm_R = SpectralNorm(R);
  c.norm_RRt = SpectralNorm(RRt);
  c.mu = 1.0 / SigmaMin(RRt);
  c.norm_Rdag = SpectralNorm(PseudoInverse(R));
  c.norm_g = SpectralNorm(g);

  // The operator norm of J.
  c.jacobian = DeadbeatGainJacobian(A, B, kappa);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(c.jacobian);
  c.op_norm_frobenius = svd.singularValues()(0) * std::sqrt(n + std::min(n, m));
  c.op_norm = c.op_norm_frobenius;
  c.op_norm_method = fmt::format(
      "sigma_max(J) sqrt(n + min(n, m)) = {:.6g} (||J[dA, dB]||_F over the spectral unit balls)",
      c.op_norm_frobenius);
  const int dw = kappa * m, dv = n;
  int K = 1;
  while (GridCount(dw, K + 1) * GridCount(dv, K + 1) <= static_cast<double>(kMaxGridPoints) &&
         K < 100000) {
    ++K;
  }
  const double radius = GridRadius(dw, K) + GridRadius(dv, K);
  if (radius <= 0.05) {
    const std::vector<Eigen::VectorXd> W = SphereGrid(dw, K), V = SphereGrid(dv, K);
    double best = 0.0;
    Eigen::VectorXd y;
    for (const Eigen::VectorXd& v : V) {
      // (v (x) w)^T J = w^T (sum_j v_j J_j), J_j the rows of column j of dg.
      Eigen::MatrixXd Jv = Eigen::MatrixXd::Zero(dw, c.jacobian.cols());
      for (int j = 0; j < dv; ++j) Jv += v(j) * c.jacobian.middleRows(j * dw, dw);
      for (const Eigen::VectorXd& w : W) {
        y = Jv.transpose() * w;
        const double h = NuclearNorm(Eigen::Map<const Eigen::MatrixXd>(y.data(), n, n)) +
                         NuclearNorm(Eigen::Map<const Eigen::MatrixXd>(y.data() + n * n, n, m));
        best = std::max(best, h);
      }
    }
    c.grid_points = static_cast<std::int64_t>(W.size() * V.size());
    c.op_norm_grid = best;
    // Rounding of h (a few ulp of sums of ~10 terms) is covered by the 1e-12.
    const double certified = best / (1.0 - radius) * (1.0 + 1e-12);
    if (certified < c.op_norm) {
      c.op_norm = certified;
      c.op_norm_method = fmt::format(
          "grid + Lipschitz: the dual form sup_{{|w| = |v| = 1}} ||P(w, v)||_* + ||Q(w, v)||_* "
          "on a cube-surface grid of {} points (covering radius {:.3g} + {:.3g}), max {:.6g}, "
          "certified {:.6g} = max / (1 - {:.3g}); the Frobenius bound gives {:.6g}",
          c.grid_points, GridRadius(dw, K), GridRadius(dv, K), best, certified, radius,
          c.op_norm_frobenius);
    }
  }
  c.slope = 2.0 * D * c.op_norm / c.sigma_min_g;

  // The curve: bracket eps_cap, the largest eps with G(eps) < sigma_min(g) / 2.
  const double half = 0.5 * c.sigma_min_g;
  double lo = 0.0, hi = 0.25 * c.sigma_min_g / c.op_norm;
  while (c.GainError(hi) < half) {
    lo = hi;
    hi *= 2.0;
  }
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (c.GainError(mid) < half ? lo : hi) = mid;
  }
  if (!(lo > 0.0)) lo = hi * 0x1p-60;  // G < sigma/2 holds below hi for tiny eps
  constexpr int kPerOctave = 8, kOctaves = 40;
  constexpr double kPad = 1.0 + 1e-12;  // rounding of Delta at the nodes
  c.eps.push_back(0.0);
  c.delta.push_back(0.0);
  for (int k = kPerOctave * kOctaves; k >= 1; --k) {
    const double e = lo * std::exp2(-static_cast<double>(k) / kPerOctave);
    c.eps.push_back(e);
    c.delta.push_back(std::min(2.0 * D, c.Delta(e) * kPad));
  }
  c.eps.push_back(lo);
  c.delta.push_back(2.0 * D);
  return c;
}

CurveCheck CheckCurveAgainstFound(const std::vector<double>& curve_eps,
                                  const std::vector<double>& curve_delta,
                                  const std::vector<double>& found_eps,
                                  const std::vector<double>& found_value) {
  RequireInRange("CheckCurveAgainstFound", "found_value.size()",
                 static_cast<std::int64_t>(found_value.size()),
                 static_cast<std::int64_t>(found_eps.size()),
                 static_cast<std::int64_t>(found_eps.size()));
  ControlErrorCertificate curve;
  curve.eps = curve_eps;
  curve.delta = curve_delta;
  CurveCheck out;
  double worst = 0.0;
  for (std::size_t i = 0; i < found_eps.size(); ++i) {
    const double c = curve.Curve(found_eps[i]);
    const double excess = found_value[i] - c * (1.0 + 1e-9);
    if (excess > 0.0 && excess > worst) {
      worst = excess;
      out.accepted = false;
      out.eps = found_eps[i];
      out.found = found_value[i];
      out.curve = c;
    }
  }
  if (!out.accepted) {
    out.message = fmt::format(
        "ce-error curve: the value at eps = {:.17g} is {:.17g}, but must be >= the found "
        "|sat_D(-g(Abar, Bbar) x) - sat_D(-g(A, B) x)| = {:.17g} there",
        out.eps, out.curve, out.found);
  }
  return out;
}

// ===========================================================================
// L9: the joint noise exponent
// ===========================================================================

JointNoise ComputeJointNoise(const Problem& problem) {
  JointNoise out;
  if (problem.w_law != DisturbanceLaw::kGaussian) {
    out.value = out.upper = kInf;
    out.method = "none: W has no exponential moment (Student-t)";
    return out;
  }
  const Eigen::MatrixXd R = ReachabilityMatrix(problem.A, problem.B, problem.kappa);
  const Eigen::MatrixXd Sigma_W = RequireSymmetric("ComputeJointNoise", "Sigma_W",
                                                   problem.Sigma_W, "assump:disturbance");
  const Eigen::MatrixXd Sigma_Wbar =
      bounds::SubsampledDisturbanceCovariance(problem.A, Sigma_W, problem.kappa);
  const bounds::LogExpectation e =
      bounds::LogExpNormGaussianPlusUniformBallImage(Sigma_Wbar, R, problem.m(), problem.C);
  out.value = e.value;
  out.error_estimate = e.error_estimate;
  out.upper = e.value + 3.0 * e.error_estimate;
  out.method = e.method;
  return out;
}

Substitute JointNoiseExponent(const Problem& problem, const bounds::Quantities& q) {
  const JointNoise j = ComputeJointNoise(problem);
  Substitute s;
  s.link = LinkId::kNoiseJoint;
  s.cls = SubstituteClass::kSound;
  s.value = j.upper;
  s.method = fmt::format(
      "M_(V+W) = ln E e^(|Vbar + Wbar|) = {:.10g} (error estimate {:.3g}; used: + 3 x that = "
      "{:.10g}) by {}; paper M_Vbar + M_Wbar = {:.10g}",
      j.value, j.error_estimate, j.upper, j.method, q.M_Vbar + q.M_Wbar);
  s.valid_on = "every eps (a constant of the noise laws)";
  s.assumption =
      "proved: |c + Vbar + Wbar| <= |c| + |Vbar + Wbar| in "
      "eqn:lemma-stability-deterministic-param-1, so E e^(|c + Vbar + Wbar|) <= e^|c| "
      "e^(M_(V+W)) without splitting the noise; numerical integration with its error "
      "estimate";
  const double value = j.upper;
  s.apply = [value](ChainOverrides& o) { o.noise_exponent = value; };
  return s;
}

Substitute CertifiedControlError(const Problem& problem, const bounds::Quantities& q) {
  const ControlErrorCertificate c =
      CertifyControlError(problem.A, problem.B, problem.kappa, problem.D());
  Substitute s;
  s.link = LinkId::kCeError;
  s.cls = SubstituteClass::kSound;
  s.value = c.slope / c.D;  // in units of M_q: Delta'(0) = value D
  s.method = fmt::format(
      "certified Delta(eps) >= sup |sat_D(-g(Abar, Bbar) x) - sat_D(-g(A, B) x)|: Taylor model "
      "of g with its exact Jacobian, ||J||_op <= {:.6g} ({}), second-order remainder, "
      "Delta = min(2D, 2D G/(sigma_min(g) - G)) with sigma_min(g) = {:.6g}; a monotone "
      "piecewise-linear curve of {} nodes on [0, {:.6g}]; Delta'(0) = {:.6g} D (paper M_q = "
      "{:.6g})",
      c.op_norm, c.op_norm_method, c.sigma_min_g, c.eps.size(), c.eps.back(), s.value,
      q.M_q.value_or(kNaN));
  s.valid_on = fmt::format("eps in [0, {:.6g}] (G(eps) < sigma_min(g)/2; 2D beyond)",
                           c.eps.back());
  s.assumption =
      "proved: lemma:sat-func-bound and lemma:unit-ball-error as in "
      "eqn:lemma-control-error-11 ... -15, with a certified bound on ||g(Abar, Bbar) - g(A, "
      "B)|| in place of q_5 (first order: the dual-norm grid with a Lipschitz bound, or the "
      "Frobenius bound; second order: the product and Neumann remainders)";
  bounds::ControlErrorCurve curve;
  curve.eps_grid = c.eps;
  curve.delta = c.delta;
  s.apply = [curve](ChainOverrides& o) { o.ce_error = curve; };
  return s;
}

// ===========================================================================
// L1-L5: the calibrated envelope
// ===========================================================================

namespace {

// A lower approximation of a non-increasing e_cf on [T_a, H] from its values at integer
// nodes T_0 = T_a < T_1 < ... < T_last = H (ratio 1 + 2^-12, every integer below 4096):
// e_lo(t) = e_cf(T_j) with T_j the first node >= t, which is <= e_cf(t). Used in the
// simulation so that e_cf is evaluated ~4e4 times, not at every step of every trial;
// every ratio it gives is >= the exact one and every violation a superset: conservative.
struct ShapeTable {
  std::vector<std::int64_t> T;
  std::vector<double> e;

  ShapeTable(const EnvelopeShape& shape, std::int64_t lo, std::int64_t hi) {
    for (std::int64_t t = lo;;) {
      T.push_back(t);
      const double v = shape(static_cast<double>(t));
      if (!(v > 0.0) || !std::isfinite(v) || (!e.empty() && v > e.back())) {
        RejectValue("CalibrateEnvelope", fmt::format("e_cf({})", t), v,
                    "positive, finite and non-increasing on [T_a, H]");
      }
      e.push_back(v);
      if (t == hi) break;
      t = std::min(hi, std::max(t + 1, static_cast<std::int64_t>(t * (1.0 + 0x1p-12))));
    }
  }
  double At(std::int64_t t) const {
    if (t < T.front()) return kInf;
    const auto it = std::lower_bound(T.begin(), T.end(), t);
    return it == T.end() ? e.back() : e[static_cast<std::size_t>(it - T.begin())];
  }
  void Fill(std::int64_t first, std::int64_t count, double scale, double* out) const {
    std::size_t j = static_cast<std::size_t>(
        std::lower_bound(T.begin(), T.end(), first) - T.begin());
    for (std::int64_t k = 0; k < count; ++k) {
      const std::int64_t t = first + k;
      if (t < T.front()) {
        out[k] = kInf;
        continue;
      }
      while (j + 1 < T.size() && T[j] < t) ++j;
      out[k] = scale * e[std::min(j, e.size() - 1)];
    }
  }
};

sim::BoundCurve ScaledCurve(std::shared_ptr<const ShapeTable> table, double scale,
                            std::int64_t start) {
  sim::BoundCurve c;
  c.name = fmt::format("{:.17g} e_cf(T, delta/2)", scale);
  c.quantity = sim::BoundQuantity::kEstimationError;
  c.start = start;
  c.evaluate = [table, scale](std::int64_t first, std::int64_t count, double* out) {
    table->Fill(first, count, scale, out);
  };
  return c;
}

sim::Options EnvelopeOptions(const MeasurementSettings& settings, std::uint64_t seed,
                             std::int64_t trials, std::int64_t horizon,
                             const std::vector<std::int64_t>& times) {
  sim::Options o;
  o.trials = trials;
  o.horizon = horizon;
  o.seed = seed;
  o.threads = settings.threads;
  o.grid_points_per_decade = 20;
  o.times = times;
  o.subsampled_norm = false;
  o.progress = settings.progress;
  return o;
}

// Per trial, the grid maximum of err/e_lo over grid times in [lo, hi] (a lower value of R
// there); +inf for NaN.
std::vector<double> GridRatioMax(const sim::Result& r, const ShapeTable& table, std::int64_t lo,
                                 std::int64_t hi) {
  std::vector<double> out(static_cast<std::size_t>(r.count()), 0.0);
  for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
    const std::int64_t t = r.t_grid[g];
    if (t < lo || t > hi) continue;
    const double e = table.At(t);
    const auto err = r.EstimationErrorAt(g);
    for (std::size_t i = 0; i < out.size(); ++i) {
      const double v = err[i] / e;
      out[i] = std::isnan(v) ? kInf : std::max(out[i], v);
    }
  }
  return out;
}

constexpr double kScaleRatio = 1.03;
constexpr int kScalesBelow = 12, kScalesAbove = 40;

}  // namespace

void DiagnoseWindows(Extrapolation& x) {
  x.diagnostic_passed = true;
  std::string where;
  for (std::size_t j = 0; j + 1 < x.window_max.size(); ++j) {
    if (x.window_max[j] > 1.05 * x.window_max[j + 1]) {
      x.diagnostic_passed = false;
      where = fmt::format("window {} (from T = {}) has {:.4g} > 1.05 x {:.4g} of the window before",
                          j, x.window_lo.empty() ? 0 : x.window_lo[j], x.window_max[j],
                          x.window_max[j + 1]);
      break;
    }
  }
  x.diagnostic = x.window_max.size() < 2
                     ? std::string("A-ext diagnostic: fewer than two windows in [T_a, H]")
                     : x.diagnostic_passed
                           ? fmt::format("A-ext diagnostic passed: the median of "
                                         "the ratio's window maxima on [H/2^(j+1), H/2^j] does "
                                         "not rise toward H ({} windows, within 5 %)",
                                         x.window_max.size())
                           : fmt::format("A-ext diagnostic FAILED: the ratio rises toward H ({}); "
                                         "the envelope shape decays faster than the error",
                                         where);
}

EnvelopeCalibration CalibrateEnvelopeOnShape(const Problem& problem, const EnvelopeShape& e_cf,
                                             std::int64_t calibration_start,
                                             std::int64_t horizon,
                                             const MeasurementSettings& settings,
                                             double scale_override) {
  constexpr const char* kWhere = "CalibrateEnvelope";
  RequireAtLeast(kWhere, "calibration_start", calibration_start, 1, "def:tau_0'");
  RequireAtLeast(kWhere, "horizon", horizon, calibration_start + 1, "T_a < H");
  RequireAtLeast(kWhere, "trials", settings.trials, 2);
  const double q = 1.0 - problem.delta / 2.0;
  const double alpha = settings.alpha_envelope;
  const auto table = std::make_shared<const ShapeTable>(e_cf, calibration_start, horizon);
  EnvelopeCalibration out;
  out.calibration_start = calibration_start;
  out.horizon = horizon;
  out.pilot_trials = settings.trials;
  const std::uint64_t pilot_seed = checks::StreamSeed(settings.seed, "ledger/pilot", 0);
  const std::uint64_t validate_seed = checks::StreamSeed(settings.seed, "ledger/validate", 0);
  // Grid times: the windows' edges [H/2^{j+1}, H/2^j] inside [T_a, H].
  std::vector<std::int64_t> times{calibration_start, horizon};
  for (std::int64_t lo = horizon / 2; lo >= calibration_start; lo /= 2) times.push_back(lo);

  // Rough centre of the scale grid from a subset of the pilot trials (grid values only).
  // Progress over the three runs (rough, pilot, validation) in proportion to their trials.
  const double rough_trials = static_cast<double>(std::min<std::int64_t>(settings.trials, 256));
  const double total = rough_trials + 2.0 * static_cast<double>(settings.trials);
  const auto phase = [&settings, total](double done, double size) -> std::function<void(double)> {
    if (!settings.progress) return nullptr;
    return [&settings, total, done, size](double f) { settings.progress((done + f * size) / total); };
  };
  sim::Options rough =
      EnvelopeOptions(settings, pilot_seed, std::min<std::int64_t>(settings.trials, 256),
                      horizon, times);
  rough.progress = phase(0.0, rough_trials);
  const sim::Result rr = sim::Simulate(problem, rough);
  double centre =
      stats::EmpiricalQuantileLower(GridRatioMax(rr, *table, calibration_start, horizon), q);
  if (!(centre > 0.0) || !std::isfinite(centre)) centre = 1.0;

  // The pilot: scale curves s_j = centre 1.03^j checked at every step; R_i <= the smallest
  // scale trial i does not violate.
  std::optional<sim::Result> pilot;
  stats::QuantileBound ucb;
  for (int round = 0; round < 4; ++round) {
    sim::Options o = EnvelopeOptions(settings, pilot_seed, settings.trials, horizon, times);
    o.progress = phase(rough_trials, static_cast<double>(settings.trials));
    std::vector<double> scales;
    for (int j = -kScalesBelow; j <= kScalesAbove; ++j) {
      scales.push_back(centre * std::pow(kScaleRatio, j));
      o.bounds.push_back(ScaledCurve(table, scales.back(), calibration_start));
    }
    pilot = sim::Simulate(problem, o);
    out.pilot_ratio_upper.assign(static_cast<std::size_t>(settings.trials), kInf);
    for (std::size_t c = scales.size(); c-- > 0;) {
      const auto& fv = pilot->violations[c].first_violation;
      for (std::size_t i = 0; i < fv.size(); ++i) {
        if (fv[i] < 0) out.pilot_ratio_upper[i] = scales[c];
      }
    }
    ucb = stats::QuantileUpperConfidenceBound(out.pilot_ratio_upper, q, alpha);
    if (ucb.order > settings.trials) {
      RejectValue(kWhere, "trials", settings.trials,
                  fmt::format("large enough for an upper confidence bound of the "
                              "{:.6g}-quantile at level {:.6g} (at least ln(alpha)/ln(q) = {:.0f})",
                              q, alpha, std::ceil(std::log(alpha) / std::log(q))));
    }
    if (std::isinf(ucb.value)) {
      centre *= std::pow(kScaleRatio, kScalesAbove);  // above the grid: move it up
    } else if (ucb.value <= scales.front() && round == 0) {
      centre /= std::pow(kScaleRatio, kScalesAbove);  // at its floor: once down
    } else {
      break;
    }
  }
  if (std::isinf(ucb.value)) {
    throw NumericalError(
        fmt::format("{}: the ratio's upper quantile is beyond every scale tried (last {:.6g})",
                    kWhere, centre),
        ucb.value);
  }
  out.ratio_ucb = ucb.value;
  out.order = ucb.order;
  out.s_hat = (scale_override > 0.0 ? scale_override : 1.0 / ucb.value) * settings.envelope_perturb;

  // The A-ext windows from the pilot's grid values.
  for (std::int64_t hi = horizon; hi / 2 >= calibration_start; hi /= 2) {
    out.extrapolation.window_lo.push_back(hi / 2);
    out.extrapolation.window_max.push_back(
        stats::EmpiricalQuantileLower(GridRatioMax(*pilot, *table, hi / 2, hi), 0.5));
  }
  DiagnoseWindows(out.extrapolation);

  // Validation on fresh trials: violations of e_lo / S-hat from T_a.
  sim::Options v = EnvelopeOptions(settings, validate_seed, settings.trials, horizon, {});
  v.estimation_error = false;
  v.grid_points_per_decade = 1;
  v.progress = phase(rough_trials + static_cast<double>(settings.trials),
                     static_cast<double>(settings.trials));
  v.bounds.push_back(ScaledCurve(table, 1.0 / out.s_hat, calibration_start));
  const sim::Result vr = sim::Simulate(problem, v);
  Validation& val = out.validation;
  val.trials = settings.trials;
  val.violations = static_cast<std::int64_t>(vr.violations.at(0).violating_trials.size());
  val.lower = stats::ClopperPearsonLower(val.trials, val.violations, alpha);
  val.upper = stats::ClopperPearsonUpper(val.trials, val.violations, alpha);
  val.verdict = val.lower > problem.delta / 2.0 ? "FAIL" : "PASS";
  return out;
}

Substitute CalibrateEnvelope(const Problem& problem, const bounds::Quantities& q,
                             const ChainOverrides& upstream, const MeasurementSettings& settings,
                             EnvelopeCalibration* details) {
  const int N = problem.n() + problem.m();
  const std::int64_t Ta = settings.calibration_start > 0
                              ? settings.calibration_start
                              : std::max<std::int64_t>(1000, 100 * N);
  ChainOverrides shape_overrides = upstream;
  shape_overrides.envelope_scale = 1.0;
  shape_overrides.burn_in.reset();
  bounds::EstimationInputs in = ChainEstimationInputs(problem, q, shape_overrides);
  in.hooks.envelope_scale = 1.0;
  in.hooks.burn_in.reset();
  const bounds::FailureProbability half = bounds::FailureProbability::FromDelta(problem.delta).Halved();
  const EnvelopeShape shape = [in, half](double T) { return bounds::E(T, half, in); };
  std::int64_t H = settings.horizon > 0
                       ? settings.horizon
                       : std::max<std::int64_t>(4 * Ta, problem.simulation.horizon);
  const std::int64_t h_cap = std::max<std::int64_t>(
      Ta + 1, std::min<std::int64_t>(settings.max_horizon,
                                     settings.step_budget / std::max<std::int64_t>(1, settings.trials)));
  H = std::min(H, h_cap);
  const double tau_star = static_cast<double>(problem.simulation.horizon) / problem.kappa;
  EnvelopeCalibration cal;
  double kappa_tau = 0.0;
  for (int round = 0; round < 3; ++round) {
    cal = CalibrateEnvelopeOnShape(problem, shape, Ta, H, settings);
    // checks/registry.h: the numerical-failure path of `ledger`, after its input checks and
    // a first measurement.
    if (checks::TestHookFails("ledger")) {
      throw NumericalError("test hook BOUNDCHECK_TEST_NUMERICAL_FAILURE (ledger)",
                           std::numeric_limits<double>::quiet_NaN());
    }
    ChainOverrides with = upstream;
    with.envelope_scale = cal.s_hat;
    with.burn_in = static_cast<std::uint64_t>(Ta);
    kappa_tau = problem.kappa * EvaluateChain(problem, q, with, tau_star).tau0_prime_approx;
    const double wanted = std::min(std::ceil(1.5 * kappa_tau), static_cast<double>(h_cap));
    if (!(wanted > static_cast<double>(H)) || H >= h_cap) break;
    // design §4.5: H = min(1.5 kappa tau_0'_cf, HMAX), and within the step budget
    H = static_cast<std::int64_t>(wanted);
  }
  Extrapolation& x = cal.extrapolation;
  x.needed = kappa_tau > static_cast<double>(H);
  x.factor = x.needed ? kappa_tau / static_cast<double>(H) : 1.0;
  if (x.needed) {
    x.assumption =
        "A-ext: beyond H the ratio ||thetahat_T - theta_*|| / e_cf(T, delta/2) does not exceed "
        "its maximum on [H/2, H] (conservative for the paper's shape sqrt(L(T)/T), which decays "
        "slower than the law-of-the-iterated-logarithm rate)";
  }
  Substitute s;
  s.link = LinkId::kEstimEnvelope;
  s.cls = x.needed ? SubstituteClass::kExtrapolated : SubstituteClass::kCalibrated;
  s.value = cal.s_hat;
  s.method = fmt::format(
      "S-hat = 1 / UCB_(1 - {:.4g}) of the (1 - delta/2)-quantile of R = max_(T in [{}, {}]) "
      "||thetahat_T - theta_*|| / e_cf(T, delta/2): order statistic {} of {} pilot trials, "
      "R checked at every step against {} scale curves (ratio {:.2f}); validated on {} fresh "
      "trials (stream ledger/validate): {} violations, Clopper-Pearson [{:.4g}, {:.4g}] against "
      "delta/2 = {:.4g}: {}",
      settings.alpha_envelope, Ta, H, cal.order, settings.trials,
      kScalesBelow + kScalesAbove + 1, kScaleRatio, cal.validation.trials,
      cal.validation.violations, cal.validation.lower, cal.validation.upper,
      problem.delta / 2.0, cal.validation.verdict);
  s.level = settings.alpha_envelope;
  s.valid_on = fmt::format("T in [{}, {}]", Ta, H);
  s.assumption =
      x.needed ? fmt::format("calibrated at level {:.4g} on [T_a, H]; beyond H {} ({}; "
                             "extrapolation factor kappa tau_0' / H = {:.4g})",
                             settings.alpha_envelope, x.assumption, x.diagnostic, x.factor)
               : fmt::format("calibrated at level {:.4g}: P(exists T in [T_a, H]: "
                             "||thetahat_T - theta_*|| > e_cf(T)/S-hat) <= delta/2 with "
                             "confidence 1 - alpha_E; kappa tau_0'_cf = {:.6g} <= H",
                             settings.alpha_envelope, kappa_tau);
  s.validated = cal.validation.verdict == "PASS";  // a FAIL is refused by the composition
  s.validation = cal.validation;
  const double scale = cal.s_hat;
  const auto burn_in = static_cast<std::uint64_t>(Ta);
  s.apply = [scale, burn_in](ChainOverrides& o) {
    o.envelope_scale = scale;
    o.burn_in = burn_in;
  };
  if (details != nullptr) *details = cal;
  return s;
}

// ===========================================================================
// L15: the growth UCB
// ===========================================================================

GrowthCheck CheckGrowthValue(const std::vector<double>& exp_norms, double log_value,
                             double alpha) {
  const double bound = std::exp(log_value);
  const std::vector<double> levels = stats::TruncationLevelsForBound(bound);
  const stats::MeanLowerBound lb = stats::TruncatedMeanLowerBound(exp_norms, levels, alpha);
  GrowthCheck out;
  out.log_lower = lb.value > 0.0 ? std::log(lb.value) : -kInf;
  out.verdict = lb.value > bound ? "FAIL" : "PASS";
  return out;
}

std::optional<Substitute> GrowthUcb(const Problem& problem, const bounds::Quantities& q,
                                    double tau_blocks, const MeasurementSettings& settings) {
  const double steps = std::ceil(tau_blocks) * problem.kappa;
  if (!(tau_blocks >= 1.0) || steps > static_cast<double>(settings.max_horizon) ||
      steps * static_cast<double>(settings.trials) > static_cast<double>(settings.step_budget)) {
    return std::nullopt;
  }
  const auto tau = static_cast<std::int64_t>(std::ceil(tau_blocks));
  sim::Options o = EnvelopeOptions(settings, checks::StreamSeed(settings.seed, "ledger/growth", 0),
                                   settings.trials, tau * problem.kappa, {});
  o.estimation_error = false;
  o.subsampled_norm = true;
  o.grid_points_per_decade = 1;
  o.block_times = {tau};
  const sim::Result r = sim::Simulate(problem, o);
  const auto it = std::lower_bound(r.tau_grid.begin(), r.tau_grid.end(), tau);
  const auto norms = r.SubsampledNormAt(static_cast<std::size_t>(it - r.tau_grid.begin()));
  std::vector<double> y(norms.size());
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::exp(norms[i]);
  const stats::MeanAndVariance mv = stats::SampleMeanAndVariance(y);
  const double variance_model = 4.0 * mv.variance;
  const double ucb = stats::CantelliMeanUpperBound(y, variance_model, settings.alpha_growth);
  const double x0 = problem.x0.norm();
  Substitute s;
  s.link = LinkId::kGrowth;
  s.cls = SubstituteClass::kExtrapolated;
  const double G = std::max(0.0, (std::log(ucb) - x0) / static_cast<double>(tau));
  s.value = G;
  s.method = fmt::format(
      "ln of a Cantelli UCB (level {:.4g}) of E e^(|Xbar_tau|) at tau = {}: {:.6g} from {} "
      "trials (stream ledger/growth; sample mean {:.6g}); G' = (ln UCB - |x0|)/tau = {:.6g} "
      "(paper G = {:.6g})",
      settings.alpha_growth, tau, std::log(ucb), y.size(), mv.mean, G,
      q.norm_R * problem.D() + q.M_Vbar + q.M_Wbar);
  s.level = settings.alpha_growth;
  s.valid_on = fmt::format("tau = {} blocks (used for ln K at tau_0')", tau);
  s.assumption =
      "tail model: Var e^(|Xbar_tau|) <= 4 x its sample variance (an upper confidence bound "
      "of a mean needs a variance bound; docs/checker.md, Expectation claims)";
  const GrowthCheck check = CheckGrowthValue(y, std::log(ucb), settings.alpha_growth);
  s.validated = check.verdict == "PASS";
  s.validation = Validation{static_cast<std::int64_t>(y.size()), 0, std::exp(check.log_lower),
                            ucb, check.verdict};
  s.apply = [G](ChainOverrides& overrides) {
    overrides.growth.form = GrowthForm::kValue;
    overrides.growth.value = G;
  };
  return s;
}

}  // namespace boundcheck::ledger
