#include "bounds/noise_constants.h"

#include <boost/math/quadrature/tanh_sinh.hpp>
#include <boost/math/special_functions/binomial.hpp>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "bounds/bmsb.h"
#include "bounds/detail/noise_rqmc.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/problem.h"

namespace boundcheck::bounds {
namespace noise_test {
namespace {

// --- Tolerances -------------------------------------------------------------
// Closed forms vs the series / log-space quadrature of LogMgfChi and
// LogMgfBallRadius: both sides are accurate to ~1e-15 relative; 1e-12 leaves
// room for the rounding of the closed forms themselves (exp, erf, cancellation
// in the m = 3 radial formula).
constexpr double kClosedFormRel = 1e-12;
// The accuracy contract of ln E e^{|N(0, s^2 I)|} (isotropic Gaussian).
constexpr double kIsotropicContractRel = 1e-10;
// The accuracy contract of the general deterministic paths (n <= 3, kappa m <= 3).
constexpr double kGeneralContractRel = 1e-8;
// Two deterministic quadratures of the same smooth integral (sphere path vs an
// independent 1-D / closed-form reduction); both reach ~1e-13.
constexpr double kQuadratureAgreementRel = 1e-10;
// Monte Carlo cross-checks: agreement within this many standard errors. At 5
// sigma a correct implementation fails with probability < 1e-6 (and the seeds
// are fixed, so a run is reproducible).
constexpr double kMonteCarloSigmas = 5.0;
// Reference values computed independently with mpmath 1.3 (25 digits,
// tanh-sinh), by nested integration in Cartesian coordinates (see below);
// they agree with ours to ~1e-16, the contract is 1e-8.
constexpr double kReferenceRel = 1e-12;

constexpr double kPi = std::numbers::pi;

double Phi(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

double RelativeError(double value, double reference) {
  return std::abs(value - reference) / std::abs(reference);
}

// --- Hand-derived closed forms of ln E e^{a chi_n} ----------------------------
// chi_1: E e^{a|Z|} = 2 e^{a^2/2} Phi(a)    => ln = a^2/2 + log1p(erf(a/sqrt 2)).
double LogMgfChi1(double a) { return 0.5 * a * a + std::log1p(std::erf(a / std::numbers::sqrt2)); }

// chi_2: 1 + a sqrt(2 pi) e^{a^2/2} Phi(a). With L = ln(a sqrt(2 pi) Phi(a)) + a^2/2:
// ln = L + log1p(e^{-L}) (L > 0) or log1p(e^L).
double LogMgfChi2(double a) {
  const double L = 0.5 * a * a + std::log(a * std::sqrt(2.0 * kPi) * Phi(a));
  return L > 0.0 ? L + std::log1p(std::exp(-L)) : std::log1p(std::exp(L));
}

// chi_3 (density sqrt(2/pi) r^2 e^{-r^2/2}): with t = r - a,
//   int_0^inf r^2 e^{-r^2/2 + a r} dr = e^{a^2/2} int_{-a}^inf (t + a)^2 e^{-t^2/2} dt
//   = e^{a^2/2} [(1 + a^2) sqrt(2 pi) Phi(a) + a e^{-a^2/2}],
// so E e^{a chi_3} = 2 (1 + a^2) e^{a^2/2} Phi(a) + a sqrt(2/pi).
// Small a: M - 1 = expm1(a^2/2 + log1p(a^2)) + (1+a^2) e^{a^2/2} erf(a/sqrt2) + a sqrt(2/pi),
// all terms positive; large a: ln M = a^2/2 + ln(2(1+a^2)Phi(a) + a sqrt(2/pi) e^{-a^2/2}).
double LogMgfChi3(double a) {
  const double c = std::sqrt(2.0 / kPi);
  if (a < 5.0) {
    const double e = std::exp(0.5 * a * a);
    return std::log1p(std::expm1(0.5 * a * a + std::log1p(a * a)) +
                      (1.0 + a * a) * e * std::erf(a / std::numbers::sqrt2) + a * c);
  }
  return 0.5 * a * a + std::log(2.0 * (1.0 + a * a) * Phi(a) + a * c * std::exp(-0.5 * a * a));
}

// Any n, by the moments J_j(a) = int_{-a}^inf t^j e^{-t^2/2} dt (J_0 = sqrt(2pi) Phi(a),
// J_1 = e^{-a^2/2}, J_j = (j-1) J_{j-2} + (-a)^{j-1} e^{-a^2/2}) and the binomial expansion
// of (t + a)^{n-1}: E e^{a chi_n} = e^{a^2/2} sum_j C(n-1, j) a^{n-1-j} J_j / (2^{n/2-1}
// Gamma(n/2)).
double LogMgfChiByMoments(int n, double a) {
  std::vector<double> J(n, 0.0);
  const double g = std::exp(-0.5 * a * a);
  J[0] = std::sqrt(2.0 * kPi) * Phi(a);
  if (n > 1) J[1] = g;
  for (int j = 2; j < n; ++j) J[j] = (j - 1) * J[j - 2] + std::pow(-a, j - 1) * g;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    sum += boost::math::binomial_coefficient<double>(n - 1, j) * std::pow(a, n - 1 - j) * J[j];
  }
  return 0.5 * a * a + std::log(sum) - (n / 2.0 - 1.0) * std::numbers::ln2 - std::lgamma(n / 2.0);
}

// Tail of the exponential series, sum_{k >= j} y^k / k! (no cancellation for |y| < 1).
double ExpTail(double y, int j) {
  double term = 1.0;
  for (int k = 1; k <= j; ++k) term *= y / k;
  double sum = 0.0;
  for (int k = j; std::abs(term) > 1e-20 * std::abs(sum) || k < j + 2; ++k) {
    sum += term;
    term *= y / (k + 1);
  }
  return sum;
}

// Hand-derived radial moment generating functions G_m(x) = E e^{x rho}, rho the radius
// of a uniform point of the unit m-ball (density m r^{m-1}):
//   G_1 = (e^x - 1)/x,  G_2 = 2(e^x (x - 1) + 1)/x^2,  G_3 = 3(e^x (x^2 - 2x + 2) - 2)/x^3.
// Written as e^x times e^{-x}-remainders, which are exponential-series tails: e.g.
// x - 1 + e^{-x} = ExpTail(-x, 2), x^2 - 2x + 2 - 2e^{-x} = -2 ExpTail(-x, 3).
double LogG1(double x) { return x + std::log(-std::expm1(-x) / x); }
double LogG2(double x) {
  const double r = x < 1.0 ? ExpTail(-x, 2) : (x - 1.0) + std::exp(-x);
  return x + std::log(2.0 * r / (x * x));
}
double LogG3(double x) {
  const double r = x < 1.0 ? -2.0 * ExpTail(-x, 3) : (x * x - 2.0 * x + 2.0) - 2.0 * std::exp(-x);
  return x + std::log(3.0 * r / (x * x * x));
}

Eigen::MatrixXd Rotation3(double alpha, double beta, double gamma) {
  Eigen::Matrix3d Rz1, Ry, Rz2;
  Rz1 << std::cos(alpha), -std::sin(alpha), 0, std::sin(alpha), std::cos(alpha), 0, 0, 0, 1;
  Ry << std::cos(beta), 0, std::sin(beta), 0, 1, 0, -std::sin(beta), 0, std::cos(beta);
  Rz2 << std::cos(gamma), -std::sin(gamma), 0, std::sin(gamma), std::cos(gamma), 0, 0, 0, 1;
  return Rz1 * Ry * Rz2;
}

Eigen::MatrixXd Rotation2(double phi) {
  Eigen::MatrixXd Q(2, 2);
  Q << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  return Q;
}

NoiseMethodOptions Forced(NoiseMethod method) {
  NoiseMethodOptions options;
  options.method = method;
  return options;
}

// Plain Monte Carlo of ln E e^{N} over SAMPLES draws N = draw() (each draw a fresh
// norm): (log of mean, standard error of the log).
template <class Draw>
std::pair<double, double> MonteCarloLogMeanExp(int samples, Draw draw) {
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < samples; ++i) {
    const double v = std::exp(draw());
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / samples;
  const double var = (sum2 / samples - mean * mean) * samples / (samples - 1.0);
  return {std::log(mean), std::sqrt(var / samples) / mean};
}

// Plain Monte Carlo of ln E e^{|L Z|}, Z ~ N(0, I): (log of mean, standard error of the log).
std::pair<double, double> MonteCarloGaussian(const Eigen::MatrixXd& L, int samples,
                                             std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::VectorXd z(L.cols());
  return MonteCarloLogMeanExp(samples, [&] {
    for (Eigen::Index j = 0; j < z.size(); ++j) z(j) = normal(rng);
    return (L * z).norm();
  });
}

// Plain Monte Carlo of ln E e^{|R S|}, S stacked of kappa uniform m-balls of radius C
// (by rejection from the cube).
std::pair<double, double> MonteCarloBall(const Eigen::MatrixXd& R, int m, double C, int samples,
                                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const int kappa = static_cast<int>(R.cols()) / m;
  Eigen::VectorXd s(R.cols());
  return MonteCarloLogMeanExp(samples, [&] {
    for (int j = 0; j < kappa; ++j) {
      Eigen::VectorXd b(m);
      do {
        for (int l = 0; l < m; ++l) b(l) = uniform(rng);
      } while (b.squaredNorm() > 1.0);
      s.segment(j * m, m) = C * b;
    }
    return (R * s).norm();
  });
}

// The paper's Section 5 plants (kappa = 2, W ~ N(0, I), C = 0.4, U_max = 1).
struct PaperPlant {
  Eigen::MatrixXd A, B;
};

PaperPlant Plant(int which) {
  const double c = std::cos(kPi / 4);
  Eigen::MatrixXd A1(2, 2), A2(2, 2);
  A1 << c, c, -c, c;
  A2 << 0, -1, 1, 0;
  PaperPlant p;
  p.B.resize(2, 1);
  if (which == 1) {
    p.A = A1;
    p.B << 0, 1;
  } else if (which == 2) {
    p.A = A2;
    p.B << 0.3, -0.5;
  } else {
    p.A = 0.8 * A1;
    p.B << 0.5, 0;
  }
  return p;
}

Problem PaperProblem(int which) {
  const PaperPlant p = Plant(which);
  Problem problem;
  problem.name = "plant " + std::to_string(which);
  problem.A = p.A;
  problem.B = p.B;
  problem.x0 = Eigen::VectorXd::Zero(2);
  problem.Sigma_W = Eigen::MatrixXd::Identity(2, 2);
  problem.u_max = 1.0;
  problem.C = 0.4;
  problem.kappa = 2;
  return problem;
}

// ============================================================================
// Building blocks

TEST_CASE("LogMgfChiMatchesClosedFormsForOneTwoAndThreeDegreesOfFreedom",
          "[noise][eqn:closed-loop-system]") {
  for (double a : {1e-9, 1e-4, 0.1, 0.5, 1.0, 2.0, 3.7, 7.999, 8.001, 12.0, 30.0, 100.0, 1e3}) {
    INFO("a = " << a);
    CHECK(RelativeError(LogMgfChi(1, a).value, LogMgfChi1(a)) < kClosedFormRel);
    CHECK(RelativeError(LogMgfChi(2, a).value, LogMgfChi2(a)) < kClosedFormRel);
    CHECK(RelativeError(LogMgfChi(3, a).value, LogMgfChi3(a)) < kClosedFormRel);
  }
  CHECK(LogMgfChi(2, 0.0).value == 0.0);
}

TEST_CASE("LogMgfChiMatchesTheMomentRecurrenceInHigherDimensions", "[noise]") {
  for (int n : {4, 5, 7, 10}) {
    for (double a : {0.3, 1.0, 2.5, 5.0, 9.0, 15.0}) {
      INFO("n = " << n << ", a = " << a);
      CHECK(RelativeError(LogMgfChi(n, a).value, LogMgfChiByMoments(n, a)) < kClosedFormRel);
    }
  }
}

TEST_CASE("LogMgfChiHasTheMeanOfChiAsSlopeAtZero", "[noise]") {
  // ln E e^{a chi} = a E chi + O(a^2): E chi_2 = sqrt(pi/2).
  const double a = 1e-12;
  CHECK(RelativeError(LogMgfChi(2, a).value / a, std::sqrt(kPi / 2)) < 1e-11);
}

TEST_CASE("LogMgfChiInterpolantMatchesTheSeriesAcrossItsInterval",
          "[noise][eqn:closed-loop-system]") {
  // The interpolant that the RQMC of M_Wbar uses instead of the per-point series:
  // against LogMgfChi at both ends, 400 uniform and 400 log-uniform points of the
  // interval, and just outside its ends (the rounding of a = |D u|), for small and
  // large degrees of freedom and intervals from a near-point to a in [1e-3, 1e3]
  // (across the series / quadrature switch at a = 8).
  constexpr double kRel = LogMgfChiInterpolant::kRelativeTolerance;
  struct Interval {
    double lo, hi;
  };
  const Interval intervals[] = {{0.1, 0.17},  {1.0, 1.0},    {0.3, 0.3 + 1e-12}, {1e-7, 1.0},
                                {0.05, 8.0},  {7.9, 8.1},    {0.3, 30.0},        {2.0, 3.0},
                                {40.0, 45.0}, {1e-3, 1e3}};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int n : {1, 2, 4, 5, 7, 10, 50}) {
    for (const Interval& iv : intervals) {
      INFO("n = " << n << ", [" << iv.lo << ", " << iv.hi << "]");
      const LogMgfChiInterpolant chi(n, iv.lo, iv.hi);
      REQUIRE_FALSE(chi.exact());
      CHECK(chi.checked_relative_error() <= kRel);
      std::vector<double> points = {iv.lo, iv.hi, iv.lo * (1.0 - 4e-16), iv.hi * (1.0 + 4e-16)};
      for (int i = 0; i < 400; ++i) {
        points.push_back(iv.lo + (iv.hi - iv.lo) * unit(rng));
        points.push_back(iv.lo * std::pow(iv.hi / iv.lo, unit(rng)));
      }
      double worst = 0.0;
      for (double a : points) {
        worst = std::max(worst, RelativeError(chi(a), LogMgfChi(n, a).value));
      }
      INFO("pieces " << chi.pieces() << ", degree <= " << chi.max_degree() << ", worst "
                     << worst);
      CHECK(worst <= kRel);
    }
  }
  // A near-point interval is one low-degree piece; a in [1e-3, 1e3] needs several.
  CHECK(LogMgfChiInterpolant(5, 0.1, 0.17).pieces() == 1);
  CHECK(LogMgfChiInterpolant(5, 1e-3, 1e3).pieces() > 1);
  CHECK_THROWS_WITH(LogMgfChiInterpolant(0, 1.0, 2.0),
                    "LogMgfChiInterpolant: n is 0, but must be >= 1");
  CHECK_THROWS_WITH(LogMgfChiInterpolant(3, 0.0, 2.0),
                    "LogMgfChiInterpolant: [lo, hi] is [0, 2], but must be finite with 0 < lo "
                    "<= hi");
  CHECK_THROWS_AS(LogMgfChiInterpolant(3, 2.0, 1.0), InputError);
}

TEST_CASE("SinCosTwoPiMatchesTheLibraryToAFewUlp", "[noise][assump:exciting-noise]") {
  // The angle of the RQMC of M_Vbar over 2-balls: against sin, cos of 2 pi x in long
  // double, at the ends, at and just below every table angle j/256, and at 20000
  // uniform points. The absolute error is what moves the point s = r (cos, sin).
  constexpr double kAbs = 4.0 * std::numeric_limits<double>::epsilon();
  std::vector<double> xs = {0.0, 0x1p-53, 0.25, 0.5, 0.75, 1.0 - 0x1p-53};
  for (int j = 0; j <= 256; ++j) {
    if (j < 256) xs.push_back(j / 256.0);
    if (j > 0) xs.push_back(std::nextafter(j / 256.0, 0.0));
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 20000; ++i) xs.push_back(unit(rng));
  double worst = 0.0;
  for (double x : xs) {
    double s = 0.0, c = 0.0;
    SinCosTwoPi(x, &s, &c);
    const long double t = 2.0L * std::numbers::pi_v<long double> * x;
    worst = std::max({worst, static_cast<double>(std::abs(s - std::sin(t))),
                      static_cast<double>(std::abs(c - std::cos(t)))});
  }
  INFO("worst absolute error " << worst);
  CHECK(worst <= kAbs);
}

TEST_CASE("LogMgfBallRadiusMatchesClosedForms", "[noise][assump:exciting-noise]") {
  for (double x : {0.1, 0.5, 2.0, 10.0, 39.0, 41.0, 60.0, 300.0}) {
    INFO("x = " << x);
    const double g1 = LogG1(x), g2 = LogG2(x), g3 = LogG3(x);
    CHECK(RelativeError(LogMgfBallRadius(1, x).value, g1) < kClosedFormRel);
    CHECK(RelativeError(LogMgfBallRadius(2, x).value, g2) < kClosedFormRel);
    CHECK(RelativeError(LogMgfBallRadius(3, x).value, g3) < kClosedFormRel);
  }
  // Small x: ln G_m(x) = x E rho + O(x^2), E rho = m/(m+1).
  CHECK(RelativeError(LogMgfBallRadius(3, 1e-12).value / 1e-12, 0.75) < 1e-11);
}

TEST_CASE("BuildingBlocksRejectBadArguments", "[noise]") {
  CHECK_THROWS_WITH(LogMgfChi(0, 1.0), "LogMgfChi: n is 0, but must be >= 1");
  CHECK_THROWS_AS(LogMgfChi(2, -1.0), InputError);
  CHECK_THROWS_WITH(LogMgfBallRadius(0, 1.0), "LogMgfBallRadius: m is 0, but must be >= 1");
  CHECK_THROWS_AS(LogMgfBallRadius(1, std::numeric_limits<double>::infinity()), InputError);
}

// ============================================================================
// Sigma_Wbar (ERRATA E1)

TEST_CASE("SubsampledDisturbanceCovarianceSumsThePropagatedCovariances",
          "[noise][eqn:closed-loop-system]") {
  Eigen::MatrixXd A(2, 2), S(2, 2);
  A << 0.5, 1.0, -0.2, 0.3;
  S << 2.0, 0.3, 0.3, 1.0;
  CHECK(SubsampledDisturbanceCovariance(A, S, 1).isApprox(S));
  const Eigen::MatrixXd expected = S + A * S * A.transpose() + A * A * S * (A * A).transpose();
  CHECK((SubsampledDisturbanceCovariance(A, S, 3) - expected).norm() < 1e-14);
  // Paper plants: A orthogonal (plants 1, 2) gives 2 I; plant 3 (0.8 x rotation) 1.64 I.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(2, 2);
  CHECK((SubsampledDisturbanceCovariance(Plant(1).A, I, 2) - 2.0 * I).norm() < 1e-14);
  CHECK((SubsampledDisturbanceCovariance(Plant(2).A, I, 2) - 2.0 * I).norm() < 1e-14);
  CHECK((SubsampledDisturbanceCovariance(Plant(3).A, I, 2) - 1.64 * I).norm() < 1e-14);
}

TEST_CASE("SubsampledDisturbanceCovarianceRejectsBadShapes", "[noise][eqn:closed-loop-system]") {
  const Eigen::MatrixXd I2 = Eigen::MatrixXd::Identity(2, 2), I3 = Eigen::MatrixXd::Identity(3, 3);
  CHECK_THROWS_WITH(SubsampledDisturbanceCovariance(I2, I2, 0),
                    "SubsampledDisturbanceCovariance: kappa is 0, but must be >= 1 "
                    "(eqn:closed-loop-system)");
  CHECK_THROWS_WITH(SubsampledDisturbanceCovariance(I2, I3, 1),
                    "SubsampledDisturbanceCovariance: Sigma_W is 3x3, but must be 2x2 like A "
                    "(eqn:closed-loop-system)");
}

TEST_CASE("PrintedFormOfWbarIsComputableOnlyWhenMEqualsN", "[noise][eqn:closed-loop-system]") {
  // m = n = 1: R_* = [b, a b]; printed covariance b^2 (1 + a^2) s2 equals the
  // corrected one only when b^2 = 1: with b = 2 the printed form is 4x too large.
  Eigen::MatrixXd A(1, 1), B(1, 1), S(1, 1);
  A << 0.5;
  B << 2.0;
  S << 1.5;
  const Eigen::MatrixXd R = ReachabilityMatrix(A, B, 2);
  CHECK(PrintedSubsampledDisturbanceCovariance(R, S, 2)(0, 0) == Approx(4.0 * 1.25 * 1.5).epsilon(1e-12));
  CHECK(SubsampledDisturbanceCovariance(A, S, 2)(0, 0) == Approx(1.25 * 1.5).epsilon(1e-12));
  CHECK_THROWS_WITH(
      PrintedSubsampledDisturbanceCovariance(ReachabilityMatrix(Plant(1).A, Plant(1).B, 2),
                                             Eigen::MatrixXd::Identity(2, 2), 2),
      "PrintedSubsampledDisturbanceCovariance: R_star is 2x2, but must be 2x4: the printed "
      "Wbar = R_* [W; ...; W] type-checks only when m = n (ERRATA E1)");
}

// ============================================================================
// M_Wbar: ln E e^{|N(0, Sigma)|}

TEST_CASE("IsotropicGaussianMatchesClosedForms", "[noise][eqn:closed-loop-system]") {
  for (double s : {1e-6, 0.3, 1.0, std::sqrt(2.0), 5.0, 20.0, 100.0}) {
    INFO("s = " << s);
    for (int n = 1; n <= 3; ++n) {
      const LogExpectation r = LogExpNormGaussian(s * s * Eigen::MatrixXd::Identity(n, n));
      const double reference = n == 1 ? LogMgfChi1(s) : (n == 2 ? LogMgfChi2(s) : LogMgfChi3(s));
      CHECK(RelativeError(r.value, reference) < kIsotropicContractRel);
      CHECK(r.error_estimate <= kIsotropicContractRel * r.value);
    }
  }
  // n = 1, any variance: E e^{sigma |Z|} = 2 e^{sigma^2/2} Phi(sigma).
  CHECK(RelativeError(LogExpNormGaussian(Eigen::MatrixXd::Constant(1, 1, 0.7)).value,
                      LogMgfChi1(std::sqrt(0.7))) < kIsotropicContractRel);
}

TEST_CASE("GeneralGaussianPathAgreesWithIsotropicPathOnRotatedIsotropicCovariance",
          "[noise][eqn:closed-loop-system]") {
  const NoiseMethodOptions quadrature = Forced(NoiseMethod::kQuadrature);
  for (double s : {1e-6, 0.5, 1.4, 4.0}) {
    INFO("s = " << s);
    const Eigen::MatrixXd Q2 = Rotation2(0.7), Q3 = Rotation3(0.3, 1.1, -0.4);
    const Eigen::MatrixXd S2 = Q2 * (s * s * Eigen::MatrixXd::Identity(2, 2)) * Q2.transpose();
    const Eigen::MatrixXd S3 = Q3 * (s * s * Eigen::MatrixXd::Identity(3, 3)) * Q3.transpose();
    const LogExpectation g2 = LogExpNormGaussian(S2, quadrature);
    const LogExpectation g3 = LogExpNormGaussian(S3, quadrature);
    CHECK_THAT(g2.method, Catch::Contains("sphere quadrature"));
    CHECK_THAT(g3.method, Catch::Contains("sphere quadrature"));
    CHECK(RelativeError(g2.value, LogMgfChi2(s)) < kIsotropicContractRel);
    CHECK(RelativeError(g3.value, LogMgfChi3(s)) < kIsotropicContractRel);
  }
}

TEST_CASE("AnisotropicGaussianMatchesIndependentCartesianReference",
          "[noise][eqn:closed-loop-system]") {
  // mpmath: ln(4 int_0^inf int_0^inf phi(z1) phi(z2) e^{sqrt(2 z1^2 + z2^2/2)} dz2 dz1).
  const double reference = 1.7790863154832163;
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(2, 2);
  S.diagonal() << 2.0, 0.5;
  CHECK(RelativeError(LogExpNormGaussian(S).value, reference) < kReferenceRel);
  const Eigen::MatrixXd Q = Rotation2(-1.2);
  CHECK(RelativeError(LogExpNormGaussian(Q * S * Q.transpose()).value, reference) < kReferenceRel);
}

TEST_CASE("ThreeDimensionalGaussianMatchesArchimedesReduction", "[noise][eqn:closed-loop-system]") {
  // Sigma = diag(l, l, mu): on the sphere u_3 = t is uniform on [-1, 1] (Archimedes),
  // |D u|^2 = l (1 - t^2) + mu t^2, so E e^{|X|} = int_0^1 M_3(sqrt(l(1-t^2) + mu t^2)) dt,
  // a 1-D integral of the closed-form M_3: independent of the 2-D orthant quadrature.
  for (const auto& l_mu : {std::pair{2.0, 0.3}, std::pair{0.2, 3.0}, std::pair{1.0, 1e-9}}) {
    // Named copies, not a structured binding: the lambda below captures them, which
    // clang 14 (the sanitized build's compiler) refuses for bindings.
    const double l = l_mu.first, mu = l_mu.second;
    INFO("l = " << l << ", mu = " << mu);
    auto f = [&](double t) {
      return std::exp(LogMgfChi3(std::sqrt(l * (1 - t * t) + mu * t * t)));
    };
    const double reference =
        std::log(boost::math::quadrature::tanh_sinh<double>().integrate(f, 0.0, 1.0));
    const Eigen::MatrixXd Q = Rotation3(0.9, -0.5, 2.0);
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(3, 3);
    D.diagonal() << l, l, mu;
    const LogExpectation r =
        LogExpNormGaussian(Q * D * Q.transpose(), Forced(NoiseMethod::kQuadrature));
    CHECK(RelativeError(r.value, reference) < kQuadratureAgreementRel);
  }
}

TEST_CASE("RankDeficientCovarianceReducesToItsRange", "[noise][eqn:closed-loop-system]") {
  // Sigma = v v^T in R^3: |X| = |v| |Z|, the n = 1 closed form.
  Eigen::VectorXd v(3);
  v << 0.6, -1.2, 0.4;
  const LogExpectation r1 = LogExpNormGaussian(v * v.transpose());
  CHECK(RelativeError(r1.value, LogMgfChi1(v.norm())) < kIsotropicContractRel);
  CHECK_THAT(r1.method, Catch::Contains("rank 1 of 3"));
  // Rank 2 in R^3 equals the 2-D problem with the same nonzero eigenvalues.
  Eigen::MatrixXd D3 = Eigen::MatrixXd::Zero(3, 3), D2 = Eigen::MatrixXd::Zero(2, 2);
  D3.diagonal() << 3.0, 0.4, 0.0;
  D2.diagonal() << 3.0, 0.4;
  const Eigen::MatrixXd Q = Rotation3(0.2, 0.7, 1.3);
  CHECK(RelativeError(LogExpNormGaussian(Q * D3 * Q.transpose()).value,
                      LogExpNormGaussian(D2).value) < kQuadratureAgreementRel);
  // Nearly singular (eigenvalue 1e-13 of the largest, kept): continuous in Sigma, the
  // change is ~ delta/(2 sqrt(lambda_max)) ln(lambda_max/delta) ~ 1e-12.
  D3(2, 2) = 3e-13;
  const LogExpectation near =
      LogExpNormGaussian(Q * D3 * Q.transpose(), Forced(NoiseMethod::kQuadrature));
  CHECK_THAT(near.method, Catch::Contains("S^2"));
  CHECK(RelativeError(near.value, LogExpNormGaussian(D2).value) < kQuadratureAgreementRel);
  // Sigma = 0.
  CHECK(LogExpNormGaussian(Eigen::MatrixXd::Zero(2, 2)).value == 0.0);
}

TEST_CASE("GaussianLiesBetweenTheBoundsFromItsExtremeEigenvalues",
          "[noise][eqn:closed-loop-system]") {
  // sqrt(l_min) chi_n <= |X| <= sqrt(l_max) chi_n and |X| >= sqrt(l_max) |Z_1|.
  Eigen::MatrixXd S(3, 3);
  S << 2.0, 0.4, -0.3, 0.4, 1.0, 0.2, -0.3, 0.2, 0.5;
  for (double scale : {1e-4, 1.0, 50.0, 1e4}) {
    const Eigen::MatrixXd Ss = scale * S;
    const Eigen::VectorXd eig = SymmetricEigenvalues(Ss);
    const double value = LogExpNormGaussian(Ss).value;
    CHECK(value > LogMgfChi(3, std::sqrt(eig(0))).value);
    CHECK(value < LogMgfChi(3, std::sqrt(eig(2))).value);
    CHECK(value > LogMgfChi(1, std::sqrt(eig(2))).value);
  }
}

TEST_CASE("GaussianIncreasesWithTheScaleOfTheCovariance", "[noise][eqn:closed-loop-system]") {
  Eigen::MatrixXd S(3, 3);
  S << 1.0, 0.3, 0.0, 0.3, 0.6, 0.1, 0.0, 0.1, 0.2;
  double previous = 0.0;
  for (double t : {1e-3, 0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 20.0}) {
    const double value = LogExpNormGaussian(t * S).value;
    CHECK(value > previous);
    previous = value;
  }
}

TEST_CASE("GaussianAgreesWithSeededMonteCarlo", "[noise][eqn:closed-loop-system]") {
  Eigen::MatrixXd L(3, 3);
  L << 1.0, 0.0, 0.0, 0.5, 0.8, 0.0, -0.3, 0.2, 0.4;
  const Eigen::MatrixXd S = L * L.transpose();
  const LogExpectation quad = LogExpNormGaussian(S);
  CHECK(quad.error_estimate < kGeneralContractRel * quad.value);
  const auto [mc, se] = MonteCarloGaussian(L, 200000, 20240611);
  CHECK(std::abs(quad.value - mc) < kMonteCarloSigmas * se);
  // The RQMC path against the quadrature, within its own reported standard error
  // (plus the quadrature's error estimate).
  const LogExpectation rqmc = LogExpNormGaussian(S, Forced(NoiseMethod::kRandomizedQmc));
  CHECK_THAT(rqmc.method, Catch::Contains("standard error"));
  CHECK(std::abs(rqmc.value - quad.value) <
        kMonteCarloSigmas * rqmc.error_estimate + quad.error_estimate);
}

TEST_CASE("HighRankGaussianUsesSeededRqmcWithAStandardError", "[noise][eqn:closed-loop-system]") {
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(5, 5);
  L.diagonal() << 1.0, 0.8, 0.6, 0.4, 0.3;
  L(1, 0) = 0.3;
  L(4, 2) = -0.2;
  const Eigen::MatrixXd S = L * L.transpose();
  const LogExpectation r = LogExpNormGaussian(S);
  CHECK_THAT(r.method, Catch::Contains("randomized QMC"));
  CHECK(r.error_estimate > 0.0);
  CHECK(r.error_estimate < 1e-4 * r.value);
  const auto [mc, se] = MonteCarloGaussian(L, 200000, 7);
  CHECK(std::abs(r.value - mc) < kMonteCarloSigmas * std::hypot(se, r.error_estimate));
  // Reproducible: same seed, same bits; another seed, another (close) value.
  CHECK(LogExpNormGaussian(S).value == r.value);
  NoiseMethodOptions other;
  other.seed = 99;
  const LogExpectation r2 = LogExpNormGaussian(S, other);
  CHECK(r2.value != r.value);
  CHECK(std::abs(r2.value - r.value) <
        kMonteCarloSigmas * std::hypot(r.error_estimate, r2.error_estimate));
  // Rank 3 in R^5 stays deterministic.
  Eigen::MatrixXd V = Eigen::MatrixXd::Zero(5, 3);
  V.topRows(3) = Eigen::MatrixXd::Identity(3, 3);
  V(3, 0) = 0.5;
  V(4, 1) = -0.7;
  CHECK_THAT(LogExpNormGaussian(V * V.transpose()).method, Catch::Contains("sphere quadrature"));
  CHECK_THROWS_AS(LogExpNormGaussian(S, Forced(NoiseMethod::kQuadrature)), InputError);
}

TEST_CASE("GaussianRejectsInvalidCovariances", "[noise][eqn:closed-loop-system]") {
  CHECK_THROWS_WITH(LogExpNormGaussian(Eigen::MatrixXd::Identity(2, 3)),
                    "LogExpNormGaussian: Sigma is 2x3, but must be square and nonempty "
                    "(eqn:closed-loop-system)");
  Eigen::MatrixXd asym(2, 2);
  asym << 1.0, 0.5, 0.0, 1.0;
  CHECK_THROWS_WITH(LogExpNormGaussian(asym),
                    "LogExpNormGaussian: Sigma has asymmetry 0.5, but must be symmetric "
                    "(eqn:closed-loop-system)");
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1.0, 0.0, 0.0, -0.25;
  CHECK_THROWS_WITH(LogExpNormGaussian(indefinite),
                    "LogExpNormGaussian: Sigma has eigenvalue -0.25, but must be positive "
                    "semidefinite (eqn:closed-loop-system)");
}

// ============================================================================
// M_Vbar: ln E e^{|R S|}, S uniform on a product of balls

TEST_CASE("UniformIntervalImageMatchesClosedForm", "[noise][assump:exciting-noise]") {
  // m = kappa = n = 1: E e^{|b V|}, V ~ U(-C, C), is (e^{|b|C} - 1)/(|b| C).
  for (double b : {1e-8, 0.3, -2.0, 50.0, -500.0}) {
    for (double C : {0.4, 1.0}) {
      INFO("b = " << b << ", C = " << C);
      const double x = std::abs(b) * C;
      // (e^x - 1)/x - 1 = ExpTail(x, 2)/x for small x.
      const double reference = x < 1.0 ? std::log1p(ExpTail(x, 2) / x) : LogG1(x);
      CHECK(
          RelativeError(LogExpNormUniformBallImage(Eigen::MatrixXd::Constant(1, 1, b), 1, C).value,
                        reference) < kClosedFormRel);
    }
  }
  // A column in R^3 acts through its norm.
  Eigen::MatrixXd r(3, 1);
  r << 1.0, -2.0, 2.0;
  CHECK(RelativeError(
            LogExpNormUniformBallImage(r, 1, 0.5).value,
            LogExpNormUniformBallImage(Eigen::MatrixXd::Constant(1, 1, 3.0), 1, 0.5).value) <
        kClosedFormRel);
}

TEST_CASE("SumOfTwoUniformsMatchesTrapezoidalClosedForm", "[noise][assump:exciting-noise]") {
  // n = 1, kappa = 2: Z = r1 V1 + r2 V2 has the trapezoidal density of
  // U(-a, a) + U(-b, b), a = |r1| C >= b = |r2| C; integrating e^{|z|} against it,
  //   E e^{|Z|} = (e^{a-b} - 1)/a + e^{a-b} (e^{2b} - 1 - 2b)/(2ab).
  for (auto [r1, r2] :
       {std::pair{1.0, 0.5}, std::pair{0.3, -0.3}, std::pair{-3.0, 0.01}, std::pair{0.2, 4.0}}) {
    for (double C : {0.4, 2.0}) {
      INFO("r = (" << r1 << ", " << r2 << "), C = " << C);
      const double a = std::max(std::abs(r1), std::abs(r2)) * C,
                   b = std::min(std::abs(r1), std::abs(r2)) * C;
      const double E =
          std::expm1(a - b) / a + std::exp(a - b) * (std::expm1(2 * b) - 2 * b) / (2 * a * b);
      Eigen::MatrixXd R(1, 2);
      R << r1, r2;
      const LogExpectation r = LogExpNormUniformBallImage(R, 1, C);
      CHECK_THAT(r.method, Catch::Contains("cube quadrature"));
      CHECK(RelativeError(r.value, std::log(E)) < kQuadratureAgreementRel);
      // A zero third column (kappa = 3) changes nothing.
      Eigen::MatrixXd R3(1, 3);
      R3 << r1, 0.0, r2;
      CHECK(RelativeError(LogExpNormUniformBallImage(R3, 1, C).value, std::log(E)) <
            kQuadratureAgreementRel);
    }
  }
}

TEST_CASE("UniformDiscAndBallImagesMatchRadialClosedForms", "[noise][assump:exciting-noise]") {
  // R with orthonormal columns times rho: |R S| = rho |S|, |S| = C * (radius of a uniform
  // unit-ball point): G_2(x) = 2(e^x (x-1) + 1)/x^2, G_3(x) = 3(e^x (x^2 - 2x + 2) - 2)/x^3.
  const Eigen::MatrixXd Q3 = Rotation3(0.4, 0.9, -1.0);
  for (double x : {0.5, 2.0, 10.0, 60.0}) {
    INFO("x = " << x);
    const double g2 = LogG2(x), g3 = LogG3(x);
    const double C = 0.4, rho = x / C;
    CHECK(RelativeError(LogExpNormUniformBallImage(rho * Q3.leftCols(2), 2, C).value, g2) <
          kQuadratureAgreementRel);
    CHECK(RelativeError(LogExpNormUniformBallImage(rho * Q3, 3, C).value, g3) <
          kQuadratureAgreementRel);
  }
}

TEST_CASE("RankDeficientBallImageMatchesOneDimensionalMarginal", "[noise][assump:exciting-noise]") {
  // n = 1: r^T S = |r| C Y with Y the first coordinate of a uniform unit-ball point.
  // m = 2: Y has density (2/pi) sqrt(1 - y^2); m = 3: density (3/4)(1 - y^2), so
  //   E e^{b|Y|} = (3/2)[(e^b - 1)/b - I_2(b)],  I_2(b) = e^b (1/b - 2/b^2 + 2/b^3) - 2/b^3.
  for (double b : {0.3, 1.5, 6.0}) {
    INFO("b = " << b);
    auto f2 = [&](double y) { return (4.0 / kPi) * std::sqrt(1.0 - y * y) * std::exp(b * y); };
    const double E2 = boost::math::quadrature::tanh_sinh<double>().integrate(f2, 0.0, 1.0);
    const double I2 =
        std::exp(b) * (1.0 / b - 2.0 / (b * b) + 2.0 / (b * b * b)) - 2.0 / (b * b * b);
    const double E3 = 1.5 * (std::expm1(b) / b - I2);
    Eigen::MatrixXd r2(1, 2), r3(1, 3);
    r2 << 0.6, 0.8;  // unit norm
    r3 << 2.0 / 3, -1.0 / 3, 2.0 / 3;
    CHECK(RelativeError(LogExpNormUniformBallImage(b * r2, 2, 1.0).value, std::log(E2)) <
          kQuadratureAgreementRel);
    CHECK(RelativeError(LogExpNormUniformBallImage(b * r3, 3, 1.0).value, std::log(E3)) <
          kQuadratureAgreementRel);
  }
}

TEST_CASE("PaperPlantsExcitationMatchesIndependentReference",
          "[noise][assump:exciting-noise][assump:large-sat-level]") {
  // mpmath: ln((1/2) int_0^1 int_{-1}^1 e^{|R_* 0.4 x|} dx2 dx1), inner split at the
  // minimiser, 25 digits.
  const double reference[3] = {0.30336408289840573, 0.18066433768711608, 0.13452405148941494};
  for (int p = 1; p <= 3; ++p) {
    INFO("plant " << p);
    const Eigen::MatrixXd R = ReachabilityMatrix(Plant(p).A, Plant(p).B, 2);
    const LogExpectation v = LogExpNormUniformBallImage(R, 1, 0.4);
    CHECK(RelativeError(v.value, reference[p - 1]) < kReferenceRel);
    CHECK(v.error_estimate < kGeneralContractRel * v.value);
  }
}

TEST_CASE("BallImageAgreesWithSeededMonteCarloAndRqmc", "[noise][assump:exciting-noise]") {
  Eigen::MatrixXd R3(3, 3);
  R3 << 1.0, 0.5, -0.2, 0.0, 0.7, 0.3, 0.1, 0.0, 0.9;
  Eigen::MatrixXd R2(2, 2);
  R2 << 1.5, 0.2, -0.4, 0.3;
  const Eigen::MatrixXd Rp = ReachabilityMatrix(Plant(1).A, Plant(1).B, 2);
  struct Case {
    Eigen::MatrixXd R;
    int m;
    double C;
  };
  for (const Case& c : {Case{R3, 1, 1.0}, Case{R2, 2, 0.8}, Case{Rp, 1, 0.4}}) {
    INFO("R =\n" << c.R << "\nm = " << c.m);
    const LogExpectation quad = LogExpNormUniformBallImage(c.R, c.m, c.C);
    const auto [mc, se] = MonteCarloBall(c.R, c.m, c.C, 200000, 31337);
    CHECK(std::abs(quad.value - mc) < kMonteCarloSigmas * se);
    const LogExpectation rqmc =
        LogExpNormUniformBallImage(c.R, c.m, c.C, Forced(NoiseMethod::kRandomizedQmc));
    CHECK(std::abs(rqmc.value - quad.value) <
          kMonteCarloSigmas * rqmc.error_estimate + quad.error_estimate);
  }
}

TEST_CASE("LargeBallImagesUseRqmcAndAgreeWithMonteCarlo", "[noise][assump:exciting-noise]") {
  Eigen::MatrixXd R(2, 4);
  R << 1.0, 0.2, 0.5, -0.3, 0.0, 0.8, 0.4, 0.6;
  for (int m : {1, 2, 4}) {
    INFO("m = " << m);
    const LogExpectation r = LogExpNormUniformBallImage(R, m, 0.5);
    CHECK_THAT(r.method, Catch::Contains("randomized QMC"));
    const auto [mc, se] = MonteCarloBall(R, m, 0.5, 100000, 5);
    CHECK(std::abs(r.value - mc) < kMonteCarloSigmas * std::hypot(se, r.error_estimate));
  }
  CHECK_THROWS_WITH(
      LogExpNormUniformBallImage(R, 2, 0.5, Forced(NoiseMethod::kQuadrature)),
      "LogExpNormUniformBallImage: the method is quadrature, but must be RQMC (or automatic) "
      "for kappa m = 4 > 3 (kappa = 2, m = 2) (eqn:closed-loop-system)");
}

TEST_CASE("BallImageIncreasesWithTheExcitationBound", "[noise][assump:exciting-noise]") {
  const Eigen::MatrixXd R = ReachabilityMatrix(Plant(2).A, Plant(2).B, 2);
  double previous = 0.0;
  for (double C : {1e-3, 0.1, 0.4, 1.0, 3.0, 30.0}) {
    const double value = LogExpNormUniformBallImage(R, 1, C).value;
    CHECK(value > previous);
    previous = value;
  }
}

TEST_CASE("BallImageRejectsBadArguments", "[noise][assump:exciting-noise]") {
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(2, 3);
  CHECK_THROWS_WITH(
      LogExpNormUniformBallImage(R, 2, 0.4),
      "LogExpNormUniformBallImage: R is 2x3, but must be n x (kappa m) with m = 2 and "
      "kappa >= 1 (eqn:closed-loop-system)");
  CHECK_THROWS_WITH(LogExpNormUniformBallImage(R, 1, 0.0),
                    "LogExpNormUniformBallImage: C is 0, but must be finite and > 0 "
                    "(assump:exciting-noise)");
  CHECK_THROWS_WITH(LogExpNormUniformBallImage(R, 0, 0.4),
                    "LogExpNormUniformBallImage: m is 0, but must be >= 1 (assump:exciting-noise)");
}

TEST_CASE("TraceSigmaVOfUniformBallIsMCSquaredOverMPlusTwo", "[noise][assump:exciting-noise]") {
  CHECK(TraceSigmaVUniformBall(1, 0.4) == Approx(0.16 / 3.0).epsilon(1e-15));
  CHECK(TraceSigmaVUniformBall(2, 0.4) == Approx(0.08).epsilon(1e-15));
  CHECK(TraceSigmaVUniformBall(3, 2.0) == Approx(2.4).epsilon(1e-15));
  // Seeded Monte Carlo of E|V|^2 for the 3-ball (rejection sampling).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double sum = 0.0, sum2 = 0.0;
  const int samples = 100000;
  for (int i = 0; i < samples; ++i) {
    double x, y, z, r2;
    do {
      x = u(rng);
      y = u(rng);
      z = u(rng);
      r2 = x * x + y * y + z * z;
    } while (r2 > 1.0);
    sum += r2;
    sum2 += r2 * r2;
  }
  const double mean = sum / samples, se = std::sqrt((sum2 / samples - mean * mean) / samples);
  CHECK(std::abs(TraceSigmaVUniformBall(3, 1.0) - mean) < kMonteCarloSigmas * se);
  CHECK_THROWS_WITH(TraceSigmaVUniformBall(0, 1.0),
                    "TraceSigmaVUniformBall: m is 0, but must be >= 1 (assump:exciting-noise)");
}

// ============================================================================
// ComputeNoiseConstants

TEST_CASE("PaperPlantsViolateAssumptionLargeSatLevel", "[noise][assump:large-sat-level]") {
  // Section 5: U_max = 1, C = 0.4 (D = 0.6), W ~ N(0, I), kappa = 2. ERRATA
  // (findings): margins D/||R_*^+|| - M_Vbar - M_Wbar about -2.27, -2.12, -2.01.
  const double expected_margin[3] = {-2.27, -2.12, -2.01};
  constexpr double kMarginRounding = 0.005;  // the errata quote two decimals
  // M_Wbar: Sigma_Wbar = 2 I (plants 1, 2) and 1.64 I (plant 3), chi_2 closed form.
  const double expected_w[3] = {LogMgfChi2(std::sqrt(2.0)), LogMgfChi2(std::sqrt(2.0)),
                                LogMgfChi2(std::sqrt(1.64))};
  for (int p = 1; p <= 3; ++p) {
    INFO("plant " << p);
    const Problem problem = PaperProblem(p);
    const Eigen::MatrixXd R = ReachabilityMatrix(problem.A, problem.B, problem.kappa);
    const NoiseConstants nc = ComputeNoiseConstants(problem, R);
    CHECK(RelativeError(nc.M_Wbar, expected_w[p - 1]) < kIsotropicContractRel);
    CHECK(nc.tr_Sigma_W == Approx(2.0).epsilon(1e-12));
    CHECK(nc.tr_Sigma_V == Approx(0.16 / 3.0).epsilon(1e-12));
    REQUIRE(nc.subgaussian_proxy.has_value());
    CHECK(*nc.subgaussian_proxy == Approx(1.0).epsilon(1e-12));
    const double margin = problem.D() / SpectralNorm(PseudoInverse(R)) - nc.M_Vbar - nc.M_Wbar;
    CHECK(std::abs(margin - expected_margin[p - 1]) < kMarginRounding);
    CHECK(margin < 0.0);
  }
}

TEST_CASE("StudentTDisturbanceHasInfiniteMWbarAndNoProxy", "[noise][assump:disturbance]") {
  Problem problem = PaperProblem(1);
  problem.w_law = DisturbanceLaw::kStudentT;
  problem.w_dof = 5.0;
  const NoiseConstants nc =
      ComputeNoiseConstants(problem, ReachabilityMatrix(problem.A, problem.B, 2));
  CHECK(std::isinf(nc.M_Wbar));
  CHECK(nc.M_Wbar > 0.0);
  CHECK_FALSE(nc.subgaussian_proxy.has_value());
  CHECK_THAT(nc.w_detail.method, Catch::Contains("outside assump:disturbance"));
  CHECK(std::isfinite(nc.M_Vbar));
  CHECK(nc.Sigma_Wbar.isApprox(2.0 * Eigen::MatrixXd::Identity(2, 2)));
}

TEST_CASE("GivenSubGaussianProxyIsUsedAndChecked", "[noise][assump:disturbance]") {
  Problem problem = PaperProblem(2);
  problem.Sigma_W << 2.0, 0.0, 0.0, 0.5;
  const Eigen::MatrixXd R = ReachabilityMatrix(problem.A, problem.B, 2);
  CHECK(*ComputeNoiseConstants(problem, R).subgaussian_proxy == Approx(2.0).epsilon(1e-12));
  problem.w_subgaussian_proxy = 3.0;
  CHECK(*ComputeNoiseConstants(problem, R).subgaussian_proxy == 3.0);
  problem.w_subgaussian_proxy = 1.0;
  CHECK_THROWS_WITH(ComputeNoiseConstants(problem, R),
                    "ComputeNoiseConstants: subgaussian_proxy is 1, but must be >= "
                    "lambda_max(Sigma_W) = 2 for Gaussian W (ERRATA E4)");
}

// The bounds take Sigma_W by the simulator's one symmetry rule (lib/require.h): they once
// symmetrised a Sigma_W that Simulate refuses.
TEST_CASE("ComputeNoiseConstantsRefusesANonSymmetricSigmaW", "[noise][assump:disturbance]") {
  Problem problem = PaperProblem(2);
  problem.Sigma_W << 1.0, 0.5, 0.0, 1.0;
  const Eigen::MatrixXd R = ReachabilityMatrix(problem.A, problem.B, 2);
  CHECK_THROWS_WITH(ComputeNoiseConstants(problem, R),
                    "ComputeNoiseConstants: Sigma_W has asymmetry 0.5, but must be symmetric "
                    "(assump:disturbance)");
  CHECK_THROWS_WITH(BmsbPlantOf(problem),
                    "CertifyBmsb: Sigma_W has asymmetry 0.5, but must be symmetric "
                    "(assump:disturbance)");
}

TEST_CASE("ComputeNoiseConstantsRejectsWrongReachabilityShape", "[noise][assump:reachable]") {
  const Problem problem = PaperProblem(1);
  CHECK_THROWS_WITH(ComputeNoiseConstants(problem, Eigen::MatrixXd::Identity(2, 3)),
                    "ComputeNoiseConstants: R_star is 2x3, but must be 2x2 = n x (kappa m) "
                    "(assump:reachable)");
}

// ---------------------------------------------------------------------------
// Sharp peaks (issue 10). For R = b R_0 with b large, e^{|R s|} over the cube
// is one peak of width ~1/b at the vertex v maximising |R_0 v|, and Laplace's
// method gives ln E e^{|R S|} = b |R_0 v| - kappa ln b + c + O(1/b) for m = 1:
// so value - b top_0 + kappa ln b must settle to a constant. Before the
// quadrature graded its panels towards the peak (and scaled Boost's error
// estimate by the panel's half-width), b = 1e4 missed its contract and
// b = 1e6 returned -inf.
TEST_CASE("UniformImageSharpPeakFollowsLaplaceAsymptotics", "[eqn:closed-loop-system][issue-10]") {
  const double C = 0.4;
  Eigen::MatrixXd A(2, 2);
  A << 0.5657, 0.5657, -0.5657, 0.5657;
  const Eigen::Vector2d B0(1.0, 0.0);
  Eigen::MatrixXd R0(2, 2);
  R0.col(0) = A * B0;
  R0.col(1) = B0;
  double top0 = 0.0;
  for (double s0 : {-1.0, 1.0}) {
    for (double s1 : {-1.0, 1.0}) top0 = std::max(top0, C * (R0 * Eigen::Vector2d(s0, s1)).norm());
  }
  std::vector<double> remainders;
  for (double b : {1e4, 1e6, 1e8, 1e12}) {
    INFO("b = " << b);
    const LogExpectation e = LogExpNormUniformBallImage(b * R0, 1, C);
    REQUIRE(std::isfinite(e.value));
    CHECK(e.error_estimate <= 1e-8 * e.value);
    remainders.push_back(e.value - b * top0 + 2.0 * std::log(b));
  }
  // The O(1/b) term is below 1e-3 from b = 1e4 on; what is left is rounding
  // of b top0 (~eps b top0: 1e-4 at b = 1e12).
  for (double r : remainders) CHECK(r == Approx(remainders[1]).margin(2e-3));
}

// The RQMC paths refuse a peak their points cannot resolve (every point
// underflowing), instead of returning ln E = -inf.
TEST_CASE("RqmcRefusesAnUnresolvablePeak", "[eqn:closed-loop-system][issue-10]") {
  Eigen::MatrixXd R(2, 4);
  R << 0.8, 0.0, 1.0, 0.0,  //
      0.0, 0.3, 0.0, 1.0;
  CHECK(std::isfinite(LogExpNormUniformBallImage(R, 2, 0.4).value));
  CHECK_THROWS_AS(LogExpNormUniformBallImage(1e7 * R, 2, 0.4), NumericalError);
  Eigen::MatrixXd Sigma = Eigen::MatrixXd::Identity(4, 4) * 0.01;
  Sigma(0, 0) = 1e10;
  CHECK_THROWS_WITH(LogExpNormGaussian(Sigma), Catch::Contains("too sharply peaked"));
  Sigma(0, 0) = 1.0;
  CHECK(std::isfinite(LogExpNormGaussian(Sigma).value));
}

}  // namespace
}  // namespace noise_test
}  // namespace boundcheck::bounds
