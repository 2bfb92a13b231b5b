#include "bounds/noise_constants.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "bounds/detail/noise_detail.h"
#include "bounds/detail/noise_rqmc.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/noise_law.h"
#include "lib/require.h"

namespace boundcheck::bounds {


// ===========================================================================
// Building blocks

LogExpectation LogMgfChi(int n, double a) {
  RequireAtLeast("LogMgfChi", "n", n, 1);
  RequireFiniteNonnegative("LogMgfChi", "a", a);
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
      if (ratio < 0.5 && t_prev + t_prev2 <= kSeriesTailRelative * sum) break;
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

// The interpolant of LogMgfChi for the RQMC of M_Wbar (bounds/detail/noise_rqmc.h). On a piece
// with x = (a - mid)/half in [-1, 1], g interpolated at the Chebyshev-Lobatto nodes
// x_j = cos(pi j/N) has the coefficients c_k = (2/N) sum''_j g(x_j) cos(pi j k/N)
// (first and last terms halved, and c_0, c_N halved), p = sum_k c_k T_k(x).
LogMgfChiInterpolant::LogMgfChiInterpolant(int n, double lo, double hi) : n_(n) {
  RequireAtLeast("LogMgfChiInterpolant", "n", n, 1);
  if (!(lo > 0.0) || !std::isfinite(lo) || !(hi >= lo) || !std::isfinite(hi)) {
    RejectArgument("LogMgfChiInterpolant", "[lo, hi]", fmt::format("[{}, {}]", lo, hi),
                   "finite with 0 < lo <= hi");
  }
  // A (nearly) single point: a width of kMinWidthRelative keeps the pieces well-posed.
  constexpr double kMinWidthRelative = 1e-8;
  const double width = std::max(hi - lo, kMinWidthRelative * hi);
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
  RequireAtLeast("LogMgfBallRadius", "m", m, 1);
  RequireFiniteNonnegative("LogMgfBallRadius", "x", x);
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
    if (ratio < 0.5 && t <= kSeriesTailRelative * sum) break;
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
  constexpr const char* kLabel = "eqn:closed-loop-system";
  RequireSquare(kWhere, "A", A, kLabel);
  RequireShape(kWhere, "Sigma_W", Sigma_W, A.rows(), A.rows(), kLabel, " like A");
  RequireAtLeast(kWhere, "kappa", kappa, 1, kLabel);
  RequireAllFinite(kWhere, "A", A, kLabel);
  RequireAllFinite(kWhere, "Sigma_W", Sigma_W, kLabel);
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
  if (n == 0) {
    RejectShape(kWhere, "R_star", R_star.rows(), R_star.cols(), "nonempty",
                "eqn:closed-loop-system");
  }
  RequireShape(kWhere, "Sigma_W", Sigma_W, n, n, "eqn:closed-loop-system");
  RequireAtLeast(kWhere, "kappa", kappa, 1, "eqn:closed-loop-system");
  RequireShape(kWhere, "R_star", R_star, n, static_cast<Eigen::Index>(kappa) * n, "ERRATA E1",
               ": the printed Wbar = R_* [W; ...; W] type-checks only when m = n");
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
  // Square, finite, symmetric and PSD by the library's one rule each (lib/require.h).
  const Eigen::VectorXd eig =
      RequireSymmetricPositiveSemidefinite(kWhere, "Sigma", Sigma, "eqn:closed-loop-system")
          .reverse();  // descending
  const double lambda_max = eig(0);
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
    RejectArgument(kWhere, "the method", "quadrature",
                   fmt::format("RQMC (or automatic) for Sigma of rank {} > 3",
                               static_cast<int>(k)),
                   "eqn:closed-loop-system");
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

NoiseConstants ComputeNoiseConstants(const Problem& problem, const Eigen::MatrixXd& R_star) {
  constexpr const char* kWhere = "ComputeNoiseConstants";
  const int n = problem.n(), m = problem.m();
  RequireShape(kWhere, "R_star", R_star, n, static_cast<Eigen::Index>(problem.kappa) * m,
               "assump:reachable", " = n x (kappa m)");
  // Sigma_W by the library's one symmetry rule (lib/require.h), as the simulator takes it;
  // S = (Sigma_W + Sigma_W^T) / 2 is Sigma_W itself when it is symmetric.
  const Eigen::MatrixXd Sigma_W =
      RequireSymmetric(kWhere, "Sigma_W", problem.Sigma_W, "assump:disturbance");
  NoiseConstants out;
  out.Sigma_Wbar = SubsampledDisturbanceCovariance(problem.A, Sigma_W, problem.kappa);
  out.tr_Sigma_W = Sigma_W.trace();
  // One case per law of lib/noise_law.h, no default: a new law does not compile
  // until its constants are here; a value outside the enums is refused below.
  bool w_known = false, v_known = false;
  switch (problem.w_law) {
    case DisturbanceLaw::kGaussian: {
      w_known = true;
      out.w_detail = LogExpNormGaussian(out.Sigma_Wbar);
      out.M_Wbar = out.w_detail.value;
      const double lambda_max = SymmetricEigenvalues(Sigma_W).maxCoeff();
      if (problem.w_subgaussian_proxy.has_value()) {
        const double given = *problem.w_subgaussian_proxy;
        // The proxy is compared with the computed lambda_max, which carries the
        // eigensolver's rounding (~n eps relative): a proxy equal to it passes.
        constexpr double kEigenvalueRelativeSlack = 1e-12;
        if (!(given >= lambda_max * (1.0 - kEigenvalueRelativeSlack))) {
          RejectValue(kWhere, "subgaussian_proxy", given,
                      fmt::format(">= lambda_max(Sigma_W) = {} for Gaussian W", lambda_max),
                      "ERRATA E4");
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
    RejectArgument(kWhere, w_known ? "the excitation law" : "the disturbance law",
                   w_known ? ToString(problem.v_law) : ToString(problem.w_law),
                   "a law of lib/noise_law.h with constants");
  }
  return out;
}

}  // namespace boundcheck::bounds
