// Tests of the BMSB certificate (bounds/bmsb.h, assump:bmsb, def:bmsb).
//
// The reference values here are computed independently of bounds/bmsb.cc: tail
// probabilities by adaptive Gauss-Kronrod quadrature in the angle (std::erfc, Boost's
// beta function for the normalisation) or by Monte Carlo at fixed seeds, and the
// infimum over b by a brute-force grid refined around its minimum.

#include "bounds/bmsb.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <boost/math/distributions/beta.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/special_functions/beta.hpp>
#include <catch2/catch.hpp>

#include "bounds/detail/bmsb_fast.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/problem.h"

namespace boundcheck::bounds {
namespace bmsb_test {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------- references

double RefPhic(double x) { return 0.5 * std::erfc(x / std::sqrt(2.0)); }

// P(|Y| >= rho), Y = first coordinate of the uniform law on the unit ball of R^m.
double RefBallTail(double rho, int m) {
  if (rho <= 0.0) return 1.0;
  if (rho >= 1.0) return 0.0;
  const double q = 0.5 * (m + 1);
  boost::math::beta_distribution<double> law(q, q);  // (1 + Y)/2
  return 2.0 * boost::math::cdf(boost::math::complement(law, 0.5 * (1.0 + rho)));
}

// P(alpha Z + beta Y >= t) for any real t: with Y = -cos(theta), the density of theta on
// [0, pi] is sin^m(theta) / B(1/2, (m+1)/2). Split where the integrand is steepest.
double RefUpperTail(double alpha, double beta, double t, int m) {
  if (beta == 0.0) return alpha == 0.0 ? (t <= 0.0 ? 1.0 : 0.0) : RefPhic(t / alpha);
  if (alpha == 0.0) {
    const double y = t / beta;  // P(Y >= y)
    if (y <= -1.0) return 1.0;
    if (y >= 1.0) return 0.0;
    return y >= 0.0 ? 0.5 * RefBallTail(y, m) : 1.0 - 0.5 * RefBallTail(-y, m);
  }
  auto f = [&](double th) {
    return std::pow(std::sin(th), m) * RefPhic((t + beta * std::cos(th)) / alpha);
  };
  std::vector<double> cuts = {0.0, kPi};
  if (std::abs(t / beta) < 1.0) cuts.insert(cuts.begin() + 1, std::acos(-t / beta));
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    total += boost::math::quadrature::gauss_kronrod<double, 61>::integrate(f, cuts[i], cuts[i + 1],
                                                                           15, 1e-12);
  }
  return total / boost::math::beta(0.5, 0.5 * (m + 1));
}

// P(|alpha Z + beta Y| >= r), r >= 0.
double RefTail(double alpha, double beta, double r, int m) {
  return 2.0 * RefUpperTail(alpha, beta, r, m);
}

// P(|c + alpha Z + beta Y| >= s) = P(N >= s - c) + P(N >= s + c) (N symmetric).
double RefShiftedTail(double c, double alpha, double beta, double s, int m) {
  return RefUpperTail(alpha, beta, s - c, m) + RefUpperTail(alpha, beta, s + c, m);
}

struct Plant {
  double lambda_min;
  int m;
  double C, D;
  int kappa;
  double sigma_B = 0.0;  // > 0: the propagated directions (a lower bound of sigma_n(B))
};

struct FormulaForm {
  int k;
  double gamma_x, gamma_u;
  int block_starts;  // n_b
  double factor;     // 1/2, or 1 with the unimodal shift
};

// The formula of bmsb.h at one b, from the reference probabilities.
double RefFormulaAt(double theta, const FormulaForm& form, const Plant& plant) {
  const double b = std::sin(theta), a = std::cos(theta);
  const double sigma = std::sqrt(plant.lambda_min);
  const double s = std::sqrt(form.gamma_x * form.gamma_x * a * a + form.gamma_u * form.gamma_u * b * b);
  const double psi = b == 0.0 ? 0.0 : RefBallTail(s / (b * plant.C), plant.m);
  // One term i >= 2 at threshold r; with the propagated directions the noise also holds
  // a sigma_B C Y' (docs/bmsb-certificate.md section 13), of which the formula keeps
  // the larger of the two one-excitation tails.
  auto term = [&](double r) {
    double q = std::max(psi, RefTail(a * sigma, b * plant.C, r, plant.m));
    if (plant.sigma_B > 0.0) q = std::max(q, RefTail(a * sigma, a * plant.sigma_B * plant.C, r, plant.m));
    return q;
  };
  double sum = psi;
  if (form.block_starts > 0) sum += form.block_starts * term(s + b * plant.D);
  if (form.k - 1 - form.block_starts > 0) sum += (form.k - 1 - form.block_starts) * term(s);
  return form.factor / form.k * sum;
}

// Brute force: a uniform grid in theta = asin(b), then two finer grids around the
// smallest value. Returns the smallest value seen (>= the exact infimum, and equal
// to it up to the final grid spacing times the slope).
double RefInfimum(const FormulaForm& form, const Plant& plant, int points = 1500) {
  double lo = 0.0, hi = 0.5 * kPi;
  double best = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 3; ++pass) {
    const int n = pass == 0 ? points : 200;
    double best_theta = lo;
    for (int i = 0; i <= n; ++i) {
      const double theta = lo + (hi - lo) * i / n;
      const double value = RefFormulaAt(theta, form, plant);
      if (value < best) {
        best = value;
        best_theta = theta;
      }
    }
    const double step = (hi - lo) / n;
    lo = std::max(0.0, best_theta - step);
    hi = std::min(0.5 * kPi, best_theta + step);
  }
  return best;
}

FormulaForm DefaultForm(int k, double gamma_x, double gamma_u) { return {k, gamma_x, gamma_u, k - 1, 0.5}; }

BmsbCertificate Certify(const FormulaForm& form, const Plant& plant, BmsbCertifyOptions options = {}) {
  if (plant.sigma_B > 0.0) {
    return CertifyBmsb(form.k, form.gamma_x, form.gamma_u,
                       BmsbPlant{plant.lambda_min, plant.m, plant.C, plant.D, plant.kappa,
                                 plant.sigma_B},
                       options);
  }
  return CertifyBmsb(form.k, form.gamma_x, form.gamma_u, plant.lambda_min, plant.m, plant.C,
                     plant.D, plant.kappa, options);
}

// ---------------------------------------------------------------- tolerances

// The reference quadrature is accurate to ~1e-12 relative (GK, tolerance 1e-12).
constexpr double kReferenceRelTol = 1e-9;
constexpr double kReferenceAbsTol = 1e-13;
// The refined grid leaves the reference infimum above the exact one by at most
// ~slope * (pi/2)/1500 * (2/200)^2 ~ 1e-7 * slope: relative 1e-5 is generous.
constexpr double kGridRelTol = 1e-5;
// Acceptance criterion of the certificate: not more than 10 % below the exact infimum.
constexpr double kAcceptanceRatio = 0.9;
// Seeded property tests compare reference quadratures that agree to ~1e-12.
constexpr double kPropertyTol = 1e-10;

const Plant kScalarPlant{0.5, 1, 0.3, 0.7, 1};     // n = 1, Sigma_W = 0.5, u_max = 1, kappa = 1
const Plant kTwoStatePlant{1.0, 1, 0.4, 0.6, 2};   // n = 2, Sigma_W = I, u_max = 1, kappa = 2
const Plant kSmallNoisePlant{0.01, 1, 0.4, 2.08, 2};  // Sigma_W = 0.01 I, u_max = 2.48

void CheckAgainstReference(const FormulaForm& form, const Plant& plant,
                           const BmsbCertifyOptions& options = {}) {
  const BmsbCertificate cert = Certify(form, plant, options);
  const double exact = RefInfimum(form, plant);
  INFO("k = " << form.k << ", gamma = (" << form.gamma_x << ", " << form.gamma_u << "), m = "
              << plant.m << ", certified p = " << cert.p << ", p_upper = " << cert.p_upper
              << ", reference infimum = " << exact);
  CHECK(cert.converged);
  CHECK(cert.p <= exact * (1.0 + kReferenceRelTol) + kReferenceAbsTol);
  CHECK(cert.p >= kAcceptanceRatio * exact);
  // The certificate's own statement: p <= inf <= p_upper and p >= (1 - rel_tol) p_upper.
  CHECK(cert.p_upper >= exact * (1.0 - kGridRelTol));
  CHECK(cert.p >= (1.0 - options.rel_tol) * cert.p_upper - options.abs_tol);
}

// ---------------------------------------------------------------- probabilities

TEST_CASE("BallProjectionTailMatchesTheBetaLaw", "[def:bmsb]") {
  for (int m : {1, 2, 3, 4, 7}) {
    for (double rho : {0.0, 0.05, 0.3, 0.5, 0.77, 0.99, 1.0, 1.5}) {
      INFO("m = " << m << ", rho = " << rho);
      CHECK(BallProjectionTail(rho, m) == Approx(RefBallTail(rho, m)).margin(1e-14));
    }
  }
  CHECK(BallProjectionTail(0.25, 1) == 0.75);  // Uniform(-1, 1): P(|Y| >= 1/4) = 3/4
  CHECK(BallProjectionTail(-1.0, 3) == 1.0);
}

TEST_CASE("GaussianPlusUniformTailHasTheClosedFormValue", "[def:bmsb]") {
  // Hand value: alpha = 1, beta = 1, r = 1: (alpha/beta)[L(0) - L(2)] with
  // L(0) = phi(0) = 0.3989422804014327, L(2) = phi(2) - 2 Phic(2) = 0.0084908184...
  const double expected = 0.3989422804014327 - (0.05399096651318806 - 2.0 * 0.02275013194817921);
  const ProbabilityEnclosure e = GaussianPlusBallTail(1.0, 1.0, 1.0, 1);
  CHECK(e.lower <= expected);
  CHECK(e.upper >= expected);
  CHECK(e.width() < 1e-12);
  CHECK(e.lower == Approx(RefTail(1.0, 1.0, 1.0, 1)).margin(1e-12));
}

TEST_CASE("TailEnclosuresContainTheReferenceValue", "[def:bmsb]") {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> log_scale(-4.0, 1.5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int m : {1, 2, 3, 5}) {
    for (int trial = 0; trial < 60; ++trial) {
      const double alpha = std::pow(10.0, log_scale(rng));
      const double beta = std::pow(10.0, log_scale(rng));
      const double r = (alpha + beta) * 3.0 * unit(rng);
      const ProbabilityEnclosure e = GaussianPlusBallTail(alpha, beta, r, m, 1e-7);
      const double ref = RefTail(alpha, beta, r, m);
      INFO("m = " << m << ", alpha = " << alpha << ", beta = " << beta << ", r = " << r);
      CHECK(e.lower <= ref + kPropertyTol);
      CHECK(e.upper >= ref - kPropertyTol);
      CHECK(e.width() <= 1e-7 + 1e-12);
    }
  }
  // Corners: alpha = 0, beta = 0, r = 0, tiny ratios.
  CHECK(GaussianPlusBallTail(0.0, 0.4, 0.1, 1).lower == Approx(0.75).margin(1e-12));
  CHECK(GaussianPlusBallTail(0.5, 0.0, 0.5, 2).lower == Approx(2.0 * RefPhic(1.0)).margin(1e-12));
  CHECK(GaussianPlusBallTail(0.5, 0.3, 0.0, 3).lower == 1.0);
  for (int m : {1, 3}) {
    const ProbabilityEnclosure tiny_beta = GaussianPlusBallTail(1.0, 1e-9, 0.7, m);
    CHECK(tiny_beta.lower <= RefTail(1.0, 1e-9, 0.7, m) + kPropertyTol);
    const ProbabilityEnclosure tiny_alpha = GaussianPlusBallTail(1e-14, 1.0, 0.7, m);
    CHECK(tiny_alpha.lower <= RefBallTail(0.7, m) + kPropertyTol);
    CHECK(tiny_alpha.upper >= RefBallTail(0.7, m) - kPropertyTol);
  }
}

TEST_CASE("TailAgreesWithMonteCarloAtAFixedSeed", "[def:bmsb]") {
  // 400000 samples: the standard error of a probability is <= 8e-4; allow 5 of them.
  constexpr int kSamples = 400000;
  constexpr double kMonteCarloTol = 5.0 * 0.5 / 632.0;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  struct Case {
    double alpha, beta, r;
    int m;
  };
  for (const Case& c : {Case{0.97, 0.1, 0.25, 1}, Case{0.5, 0.4, 0.6, 2}, Case{0.3, 1.0, 0.5, 3}}) {
    int hits = 0;
    for (int i = 0; i < kSamples; ++i) {
      // First coordinate of a uniform point of the unit ball of R^m.
      double norm2 = 0.0, first = 0.0;
      for (int d = 0; d < c.m; ++d) {
        const double g = normal(rng);
        if (d == 0) first = g;
        norm2 += g * g;
      }
      const double y = first / std::sqrt(norm2) * std::pow(unit(rng), 1.0 / c.m);
      if (std::abs(c.alpha * normal(rng) + c.beta * y) >= c.r) ++hits;
    }
    const double estimate = static_cast<double>(hits) / kSamples;
    const ProbabilityEnclosure e = GaussianPlusBallTail(c.alpha, c.beta, c.r, c.m);
    INFO("m = " << c.m << ", estimate " << estimate << ", enclosure [" << e.lower << ", " << e.upper << "]");
    CHECK(std::abs(e.lower - estimate) < kMonteCarloTol);
  }
}

// ---------------------------------------------------------------- the facts the proof uses

TEST_CASE("SymmetricShiftKeepsHalfTheTailProbability", "[def:bmsb]") {
  // Fact 1: P(|c + N| >= s) >= P(|N| >= s)/2 for symmetric N; for symmetric unimodal N
  // (Gaussian plus ball projection) even P(|c + N| >= s) >= P(|N| >= s) (Anderson).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 1 + trial % 4;
    const double alpha = 2.0 * unit(rng), beta = 2.0 * unit(rng);
    const double s = 3.0 * unit(rng), c = 4.0 * (unit(rng) - 0.5);
    const double shifted = RefShiftedTail(c, alpha, beta, s, m);
    const double centred = RefTail(alpha, beta, s, m);
    INFO("m = " << m << ", alpha = " << alpha << ", beta = " << beta << ", s = " << s << ", c = " << c);
    CHECK(shifted >= 0.5 * centred - kPropertyTol);
    CHECK(shifted >= centred - kPropertyTol);
  }
}

TEST_CASE("WithoutUnimodalityOnlyTheHalfSurvivesAShift", "[def:bmsb]") {
  // N = eps + 0.05 Z with a fair sign eps = +-1 is symmetric but bimodal. With s = 0.9,
  // P(|N| >= s) ~ 0.98, but after the shift c = 1 the mode at 0 is inside (-s, s):
  // P(|1 + N| >= s) ~ 1/2. Anderson's form fails; the symmetric-shift fact holds.
  const double sd = 0.05, s = 0.9, c = 1.0;
  auto two_sided = [&](double shift) {  // P(|shift + N| >= s)
    double total = 0.0;
    for (double eps : {-1.0, 1.0}) {
      const double centre = shift + eps;
      total += 0.5 * (RefPhic((s - centre) / sd) + RefPhic((s + centre) / sd));
    }
    return total;
  };
  const double centred = two_sided(0.0), shifted = two_sided(c);
  CHECK(centred > 0.95);
  CHECK(shifted < centred);         // "P(|c + N| >= s) >= P(|N| >= s)" is false here ...
  CHECK(shifted >= 0.5 * centred);  // ... and the factor 1/2 is what symmetry alone gives
}

TEST_CASE("TailIsMonotoneInTheNoiseScalesAndTheThreshold", "[def:bmsb]") {
  // P(|alpha Z + beta Y| >= r): non-decreasing in alpha and in beta, non-increasing in r.
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 150; ++trial) {
    const int m = 1 + trial % 3;
    const double alpha = 1.5 * unit(rng) + 1e-3, beta = 1.5 * unit(rng) + 1e-3;
    const double r = 2.0 * unit(rng) + 1e-3;
    const double grow = 1.0 + unit(rng);
    const double base = RefTail(alpha, beta, r, m);
    INFO("m = " << m << ", alpha = " << alpha << ", beta = " << beta << ", r = " << r << ", x" << grow);
    CHECK(RefTail(alpha * grow, beta, r, m) >= base - kPropertyTol);
    CHECK(RefTail(alpha, beta * grow, r, m) >= base - kPropertyTol);
    CHECK(RefTail(alpha, beta, r * grow, m) <= base + kPropertyTol);
    // The library's enclosures obey the same order (up to their widths).
    const ProbabilityEnclosure lib = GaussianPlusBallTail(alpha, beta, r, m);
    CHECK(GaussianPlusBallTail(alpha * grow, beta, r, m).upper >= lib.lower);
    CHECK(GaussianPlusBallTail(alpha, beta, r * grow, m).lower <= lib.upper);
  }
}

TEST_CASE("AFixedShiftMakesTheTailDecreaseInTheNoiseScale", "[def:bmsb]") {
  // Why monotonicity needs the symmetric unimodal averaging and is not pointwise:
  // P(|c + alpha Z| >= r) with c > r falls as alpha grows from 0.
  const double c = 2.0, r = 1.0;
  auto shifted = [&](double alpha) { return RefPhic((r - c) / alpha) + RefPhic((r + c) / alpha); };
  CHECK(shifted(0.5) > shifted(1.0));
}

TEST_CASE("PsiIsNonDecreasingInB", "[def:bmsb]") {
  // psi(b) = P(|b C Y| >= s(b)) with s(b)/b = sqrt(gamma_x^2 (1/b^2 - 1) + gamma_u^2)
  // decreasing in b, whichever of gamma_x, gamma_u is larger.
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 1 + trial % 4;
    const double C = 0.1 + unit(rng), gx = 2.0 * unit(rng) + 1e-3, gu = C * unit(rng);
    const double b1 = unit(rng), b2 = b1 + (1.0 - b1) * unit(rng);
    auto psi = [&](double b) {
      const double s = std::sqrt(gx * gx * (1.0 - b * b) + gu * gu * b * b);
      return b == 0.0 ? 0.0 : RefBallTail(s / (b * C), m);
    };
    INFO("m = " << m << ", gamma = (" << gx << ", " << gu << "), C = " << C << ", b = " << b1 << " <= " << b2);
    CHECK(psi(b1) <= psi(b2) + kPropertyTol);
  }
}

// ---------------------------------------------------------------- the certificate

TEST_CASE("CertificateIsBelowAndCloseToTheExactInfimumForAScalarPlant", "[assump:bmsb]") {
  for (int k : {2, 3, 5}) CheckAgainstReference(DefaultForm(k, 0.2, 0.1), kScalarPlant);
  CheckAgainstReference(DefaultForm(2, 0.5, 0.2), kScalarPlant);
  CheckAgainstReference(DefaultForm(4, 0.05, 0.25), kScalarPlant);
}

TEST_CASE("CertificateIsBelowAndCloseToTheExactInfimumForATwoStatePlant", "[assump:bmsb]") {
  CheckAgainstReference(DefaultForm(2, 0.1, 0.1), kTwoStatePlant);
  CheckAgainstReference(DefaultForm(3, 0.3, 0.05), kTwoStatePlant);
  CheckAgainstReference(DefaultForm(2, 0.1, 0.1), kSmallNoisePlant);
  CheckAgainstReference(DefaultForm(4, 0.01, 0.01), kSmallNoisePlant);
  // Two inputs (uniform on a disc) and three inputs.
  CheckAgainstReference(DefaultForm(3, 0.2, 0.1), Plant{1.0, 2, 0.4, 0.6, 1});
  CheckAgainstReference(DefaultForm(2, 0.1, 0.2), Plant{0.5, 3, 0.5, 1.0, 2});
}

TEST_CASE("ReportsTheRequestedPlantNumbers", "[assump:bmsb]") {
  // n = 2, m = 1, Sigma_W = I, C = 0.4, D = 0.6, kappa = 2, k = 2, gamma_x = gamma_u = 0.1.
  const BmsbCertificate a = Certify(DefaultForm(2, 0.1, 0.1), kTwoStatePlant);
  // Sigma_W = 0.01 I, C = 0.4, D = 2.08.
  const BmsbCertificate b = Certify(DefaultForm(2, 0.1, 0.1), kSmallNoisePlant);
  WARN("p(n=2, Sigma_W=I, D=0.6) = " << a.p << " (p_upper " << a.p_upper << ", cell b in [" << a.b_lo
                                     << ", " << a.b_hi << "], " << a.cells << " cells)");
  WARN("p(n=2, Sigma_W=0.01 I, D=2.08) = " << b.p << " (p_upper " << b.p_upper << ")");
  // Pinned to 3 digits (the grid may move the last ones; the reference test above
  // checks them against the independent evaluation).
  CHECK(a.p == Approx(0.1985).margin(1e-3));
  CHECK(b.p == Approx(1.66e-9).epsilon(0.01));
}

TEST_CASE("CoarseGridsStillGiveALowerBound", "[assump:bmsb]") {
  // Rigour does not depend on convergence: whatever the grid, p <= the infimum.
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  BmsbCertifyOptions coarse;
  coarse.initial_cells = 3;
  coarse.max_cells = 5;
  for (int trial = 0; trial < 12; ++trial) {
    const Plant plant{0.05 + 2.0 * unit(rng), 1 + trial % 2, 0.1 + unit(rng), 2.0 * unit(rng),
                      1 + trial % 3};
    const FormulaForm form = DefaultForm(2 + trial % 4, 0.02 + unit(rng), plant.C * unit(rng));
    const double exact = RefInfimum(form, plant, 400);
    const BmsbCertificate cert = Certify(form, plant, coarse);
    INFO("trial " << trial << ": certified " << cert.p << ", reference " << exact);
    CHECK(cert.p <= exact * (1.0 + kReferenceRelTol) + kReferenceAbsTol);
    CHECK(cert.p <= cert.p_upper);
    if (cert.converged) CHECK(cert.p >= (1.0 - coarse.rel_tol) * cert.p_upper - coarse.abs_tol);
  }
}

TEST_CASE("SharperFormsAreOptInAndValid", "[assump:bmsb]") {
  const FormulaForm form = DefaultForm(3, 0.1, 0.1);
  const BmsbCertificate plain = Certify(form, kTwoStatePlant);
  BmsbCertifyOptions counted;
  counted.count_block_starts = true;
  const BmsbCertificate with_count = Certify(form, kTwoStatePlant, counted);
  CHECK(with_count.block_starts == 1);  // ceil((3-1)/2): j+1, j+2 contain one multiple of 2
  CHECK(plain.block_starts == 2);
  CHECK(with_count.p >= plain.p);
  CheckAgainstReference(FormulaForm{3, 0.1, 0.1, 1, 0.5}, kTwoStatePlant, counted);

  BmsbCertifyOptions unimodal;
  unimodal.unimodal_shift = true;
  const BmsbCertificate doubled = Certify(form, kTwoStatePlant, unimodal);
  CHECK(doubled.shift_factor == 1.0);
  // Both are within rel_tol of their infima, and the infima differ by exactly 2.
  CHECK(doubled.p >= 2.0 * plain.p * (1.0 - unimodal.rel_tol));
  CHECK(doubled.p <= 2.0 * plain.p / (1.0 - plain.options.rel_tol));
  CheckAgainstReference(FormulaForm{3, 0.1, 0.1, 2, 1.0}, kTwoStatePlant, unimodal);

  // k = 2: at most one block start whatever kappa, so counting changes nothing.
  CHECK(Certify(DefaultForm(2, 0.1, 0.1), kTwoStatePlant, counted).p ==
        Certify(DefaultForm(2, 0.1, 0.1), kTwoStatePlant).p);
}

TEST_CASE("KEqualToOneNeverWorks", "[assump:bmsb]") {
  // Given F_j the state part of Z_{j+1} is known: psi(0) = 0.
  const BmsbCertificate cert = Certify(DefaultForm(1, 0.1, 0.1), kTwoStatePlant);
  CHECK(cert.p == 0.0);
  CHECK(cert.note == "k = 1: the state part of Z_{j+1} is F_j-measurable, psi(0) = 0, so p = 0");
  CHECK(Certify(DefaultForm(2, 0.1, 0.1), kTwoStatePlant).p > 0.0);
}

TEST_CASE("GammaUAtLeastCGivesPZero", "[assump:bmsb]") {
  // Not refused: the formula's value is 0 (psi(1) = P(|C Y| >= gamma_u) = 0).
  for (double gamma_u : {0.4, 0.5}) {
    const BmsbCertificate cert = Certify(DefaultForm(3, 0.1, gamma_u), kTwoStatePlant);
    CHECK(cert.p == 0.0);
    CHECK(cert.converged);
    CHECK(cert.p_upper <= cert.options.abs_tol);
    CHECK(cert.note.rfind("gamma_u = ", 0) == 0);
  }
  CHECK(Certify(DefaultForm(3, 0.1, 0.4), kTwoStatePlant).note ==
        "gamma_u = 0.4 >= C = 0.4: psi(1) = P(|C Y| >= gamma_u) = 0, so p = 0");
  CHECK(Certify(DefaultForm(3, 0.1, 0.39), kTwoStatePlant).p > 0.0);
}

TEST_CASE("CertificateCarriesItsInputsAndGammaSb", "[assump:bmsb]") {
  const BmsbCertificate cert = Certify(DefaultForm(2, 0.1, 0.2), kTwoStatePlant);
  CHECK(cert.k == 2);
  CHECK(cert.gamma_x == 0.1);
  CHECK(cert.gamma_u == 0.2);
  CHECK(cert.lambda_min_Sigma_W == 1.0);
  CHECK(cert.m == 1);
  CHECK(cert.C == 0.4);
  CHECK(cert.D == 0.6);
  CHECK(cert.kappa == 2);
  CHECK(cert.cells >= cert.options.initial_cells);
  CHECK(cert.b_lo <= cert.b_hi);
  CHECK(cert.error_accounted >= 0.0);
  CHECK(cert.error_accounted < 1e-9);  // m = 1: closed forms, floating-point margins only
  CHECK(cert.max_error_accounted >= cert.error_accounted);
  const Eigen::MatrixXd gamma = cert.GammaSb(2);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(3, 3);
  expected.diagonal() << 0.01, 0.01, 0.04;
  CHECK(gamma.isApprox(expected));
}

// ---------------------------------------------------------------- problems and refusals

Problem TwoStateProblem() {
  Problem problem;
  problem.name = "two-state";
  problem.A = (Eigen::MatrixXd(2, 2) << 0.9, 0.2, 0.0, 0.8).finished();
  problem.B = (Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished();
  problem.x0 = Eigen::VectorXd::Zero(2);
  problem.Sigma_W = (Eigen::MatrixXd(2, 2) << 2.0, 0.5, 0.5, 1.5).finished();
  problem.u_max = 1.0;
  problem.C = 0.4;
  problem.kappa = 2;
  problem.A0 = Eigen::MatrixXd::Identity(2, 2);
  problem.B0 = problem.B;
  return problem;
}

TEST_CASE("ProblemCertificateUsesTheSmallestEigenvalueOfSigmaW", "[assump:bmsb]") {
  const Problem problem = TwoStateProblem();
  const double lambda_min = 1.75 - std::sqrt(0.0625 + 0.25);  // eigenvalues of [[2,.5],[.5,1.5]]
  const BmsbCertificate from_problem = CertifyBmsbForProblem(problem, 3, 0.2, 0.1);
  const BmsbCertificate direct = CertifyBmsb(3, 0.2, 0.1, lambda_min, 1, 0.4, 0.6, 2);
  CHECK(from_problem.lambda_min_Sigma_W == Approx(lambda_min).epsilon(1e-12));
  CHECK(from_problem.p == Approx(direct.p).epsilon(1e-9));
  CHECK(from_problem.D == Approx(0.6).epsilon(1e-15));
}

TEST_CASE("RefusesANonGaussianDisturbance", "[assump:bmsb]") {
  Problem problem = TwoStateProblem();
  problem.w_law = DisturbanceLaw::kStudentT;
  problem.w_dof = 5.0;
  CHECK_THROWS_MATCHES(
      CertifyBmsbForProblem(problem, 2, 0.1, 0.1), InputError,
      Catch::Message("CertifyBmsb: the disturbance law is student-t, but must be gaussian (the "
                     "certificate uses W symmetric and unimodal along every direction, "
                     "assump:bmsb); give k, Gamma_sb and p by hand in [bmsb] instead"));
}

TEST_CASE("RefusesAnExcitationThatIsNotUniformOnABall", "[assump:bmsb]") {
  Problem problem = TwoStateProblem();
  problem.v_law = static_cast<ExcitationLaw>(7);  // a law this build does not know
  CHECK_THROWS_MATCHES(
      BmsbPlantOf(problem), InputError,
      Catch::Message("CertifyBmsb: the excitation law is ?, but must be uniform-ball (the "
                     "certificate uses V symmetric, unimodal and uniform on a ball, assump:bmsb); "
                     "give k, Gamma_sb and p by hand in [bmsb] instead"));
}

TEST_CASE("RejectsBadCertificateInputs", "[assump:bmsb]") {
  CHECK_THROWS_MATCHES(CertifyBmsb(0, 0.1, 0.1, 1.0, 1, 0.4, 0.6, 2), InputError,
                       Catch::Message("CertifyBmsb: k is 0, but must be >= 1 (def:bmsb)"));
  CHECK_THROWS_MATCHES(
      CertifyBmsb(2, -0.1, 0.1, 1.0, 1, 0.4, 0.6, 2), InputError,
      Catch::Message("CertifyBmsb: gamma_x is -0.1, but must be finite and > 0 (def:bmsb)"));
  CHECK_THROWS_MATCHES(
      CertifyBmsb(2, 0.1, 0.0, 1.0, 1, 0.4, 0.6, 2), InputError,
      Catch::Message("CertifyBmsb: gamma_u is 0, but must be finite and > 0 (def:bmsb)"));
  CHECK_THROWS_MATCHES(CertifyBmsb(2, 0.1, 0.1, 0.0, 1, 0.4, 0.6, 2), InputError,
                       Catch::Message("CertifyBmsb: lambda_min(Sigma_W) is 0, but must be finite "
                                      "and > 0 (assump:disturbance)"));
  CHECK_THROWS_MATCHES(
      CertifyBmsb(2, 0.1, 0.1, 1.0, 1, 0.4, -0.6, 2), InputError,
      Catch::Message(
          "CertifyBmsb: D is -0.6, but must be finite and >= 0 (alg:control-algorithm)"));
  CHECK_THROWS_MATCHES(CertifyBmsb(2, 0.1, 0.1, 1.0, 1, 0.4, 0.6, 0), InputError,
                       Catch::Message("CertifyBmsb: kappa is 0, but must be >= 1 (assump:reachable)"));
  CHECK_THROWS_AS(CertifyBmsb(2, 0.1, 0.1, 1.0, 0, 0.4, 0.6, 2), InputError);
  CHECK_THROWS_AS(GaussianPlusBallTail(-1.0, 0.1, 0.1, 1), InputError);
}

// ---------------------------------------------------------------- optimiser

const BmsbPlant kOptPlant{1.0, 1, 0.4, 0.6, 2};

// A T_0-shaped target: 10 k / p^2 (ln(1/delta) + 2(n+m) ln(10/p) + ln det Gamma_sb^{-1} + c).
double T0Shaped(const BmsbCertificate& c) {
  if (!(c.p > 0.0)) return std::numeric_limits<double>::infinity();
  const int n = 2, m = 1;
  const double log_det_inv = -2.0 * n * std::log(c.gamma_x) - 2.0 * m * std::log(c.gamma_u);
  return 10.0 * c.k / (c.p * c.p) * (std::log(20.0) + 2.0 * (n + m) * std::log(10.0 / c.p) +
                                      log_det_inv + 10.0);
}

TEST_CASE("OptimiserBeatsAGridSearchOnAT0ShapedTarget", "[assump:bmsb]") {
  BmsbOptimiseOptions options;
  options.certify.rel_tol = 0.002;
  options.max_evaluations_per_k = 150;
  const BmsbOptimum best = OptimiseBmsb(T0Shaped, kOptPlant, 2, 4, options);
  REQUIRE(best.best_per_k.size() == 3);
  CHECK(best.target == Approx(T0Shaped(best.best)).epsilon(1e-12));
  CHECK_FALSE(best.log.empty());
  for (double t : best.target_per_k) CHECK(best.target <= t);
  // A coarse grid in (gamma_x, gamma_u / C) for each k: the optimum must not be worse
  // than its best point by more than the search's noise (the certified p moves by up to
  // rel_tol between neighbouring gammas: target ~ 1/p^2, so ~ 2 rel_tol).
  constexpr double kSearchSlack = 1.01;
  double grid_best = std::numeric_limits<double>::infinity();
  for (int k = 2; k <= 4; ++k) {
    for (int i = 0; i < 10; ++i) {
      for (int j = 0; j < 10; ++j) {
        const double gamma_x = std::exp(std::log(0.01) + (std::log(2.0) - std::log(0.01)) * i / 9.0);
        const double gamma_u = 0.4 * (0.02 + 0.9 * j / 9.0);
        grid_best = std::min(grid_best, T0Shaped(CertifyBmsb(k, gamma_x, gamma_u, 1.0, 1, 0.4, 0.6, 2,
                                                             options.certify)));
      }
    }
  }
  INFO("optimum " << best.target << " at k = " << best.best.k << ", gamma = (" << best.best.gamma_x
                  << ", " << best.best.gamma_u << "), p = " << best.best.p << "; grid " << grid_best);
  CHECK(best.target <= grid_best * kSearchSlack);
}

TEST_CASE("OptimiserMaximisesPWhenAskedTo", "[assump:bmsb]") {
  BmsbOptimiseOptions options;
  options.max_evaluations_per_k = 90;
  const BmsbOptimum best =
      OptimiseBmsb([](const BmsbCertificate& c) { return -c.p; }, kOptPlant, 2, 3, options);
  const double reference = CertifyBmsb(2, 0.1, 0.1, 1.0, 1, 0.4, 0.6, 2).p;
  CHECK(best.best.p >= reference);
  CHECK(-best.target == best.best.p);
  // Every logged evaluation is a certificate of the formula at its point.
  const BmsbSearchStep& step = best.log.at(best.log.size() / 2);
  CHECK(CertifyBmsb(step.k, step.gamma_x, step.gamma_u, 1.0, 1, 0.4, 0.6, 2).p == step.p);
}

TEST_CASE("OptimiserPropagatesTargetErrorsAndReportsHopelessSearches", "[assump:bmsb]") {
  BmsbOptimiseOptions options;
  options.max_evaluations_per_k = 9;
  CHECK_THROWS_WITH(OptimiseBmsb([](const BmsbCertificate&) -> double { throw std::runtime_error("boom"); },
                                 kOptPlant, 2, 2, options),
                    "boom");
  CHECK_THROWS_AS(OptimiseBmsb([](const BmsbCertificate&) { return std::numeric_limits<double>::infinity(); },
                               kOptPlant, 2, 2, options),
                  NumericalError);
  CHECK_THROWS_MATCHES(
      OptimiseBmsb([](const BmsbCertificate& c) { return -c.p; }, kOptPlant, 3, 2, options), InputError,
      Catch::Message("OptimiseBmsb: k_max is 2, but must be >= 3 (def:bmsb)"));
}

// ---------------------------------------------------------------- closed loop

// Algorithm 1 (alg:control-algorithm) with OLS (eqn:parameter-estimate), written here
// from the paper so that the certificate meets the process it is about.
struct ClosedLoop {
  Eigen::MatrixXd A, B, L_W;  // L_W L_W^T = Sigma_W
  double C = 0.0, D = 0.0;
  int kappa = 1;
  Eigen::MatrixXd A_bar, B_bar;  // current block's estimate
  Eigen::VectorXd x;
  Eigen::MatrixXd ZZ, XZ;
  Eigen::VectorXd ce_block;  // sat_D(-g X_{kappa tau}), stacked [U_{k(t+1)-1}; ...; U_{kt}]
  long t = 0;

  Eigen::VectorXd Step(std::mt19937_64& rng) {  // returns Z_{t+1} = (X_t, U_t)
    const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
    std::normal_distribution<double> normal(0.0, 1.0);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (t % kappa == 0) {
      if (t > 0) {
        const Eigen::MatrixXd theta = XZ * PseudoInverse(ZZ);
        A_bar = theta.leftCols(n);
        B_bar = theta.rightCols(m);
      }
      ce_block = Sat(-DeadbeatGain(A_bar, B_bar, kappa) * x, D);
    }
    const int offset = static_cast<int>(t % kappa);
    Eigen::VectorXd v(m);
    for (;;) {  // uniform on the ball of radius C by rejection
      for (int i = 0; i < m; ++i) v(i) = C * (2.0 * unit(rng) - 1.0);
      if (v.norm() <= C) break;
    }
    const Eigen::VectorXd u = ce_block.segment((kappa - 1 - offset) * m, m) + v;
    Eigen::VectorXd z(n + m);
    z << x, u;
    Eigen::VectorXd w(n);
    for (int i = 0; i < n; ++i) w(i) = normal(rng);
    x = A * x + B * u + L_W * w;
    ZZ += z * z.transpose();
    XZ += x * z.transpose();
    ++t;
    return z;
  }
};

// A scalar closed loop with kappa = 1 and (Abar_0, Bbar_0) = (0.5, 2).
ClosedLoop ScalarLoop(double a, double b, double sigma_W, double C, double D, double x0) {
  ClosedLoop loop;
  loop.A = Eigen::MatrixXd::Constant(1, 1, a);
  loop.B = Eigen::MatrixXd::Constant(1, 1, b);
  loop.L_W = Eigen::MatrixXd::Constant(1, 1, sigma_W);
  loop.C = C;
  loop.D = D;
  loop.kappa = 1;
  loop.A_bar = Eigen::MatrixXd::Constant(1, 1, 0.5);
  loop.B_bar = Eigen::MatrixXd::Constant(1, 1, 2.0);
  loop.x = Eigen::VectorXd::Constant(1, x0);
  loop.ZZ = Eigen::MatrixXd::Zero(2, 2);
  loop.XZ = Eigen::MatrixXd::Zero(1, 2);
  return loop;
}

void CheckClosedLoopFrequencies(ClosedLoop loop, const BmsbCertificate& cert, std::uint64_t seed) {
  const int n = static_cast<int>(loop.A.rows()), m = static_cast<int>(loop.B.cols());
  constexpr int kContinuations = 4000;
  std::mt19937_64 history_rng(seed);
  std::vector<std::vector<Eigen::VectorXd>> blocks(kContinuations);
  for (int history : {0, 3, 40}) {
    ClosedLoop start = loop;
    for (int i = 0; i < history; ++i) start.Step(history_rng);
    for (int c = 0; c < kContinuations; ++c) {
      ClosedLoop run = start;
      std::mt19937_64 rng(seed * 1000003u + static_cast<std::uint64_t>(c));
      blocks[c].clear();
      for (int i = 0; i < cert.k; ++i) blocks[c].push_back(run.Step(rng));
    }
    // Directions: pure state, pure input, and mixtures through the minimising b.
    std::vector<double> bs = {0.0, 0.1, cert.b_lo, 0.5 * (cert.b_lo + cert.b_hi), 0.5, 0.8, 1.0};
    for (double b : bs) {
      for (int rot = 0; rot < 4; ++rot) {
        Eigen::VectorXd zeta(n + m);
        const double angle = kPi * rot / 4.0;
        Eigen::VectorXd zx = Eigen::VectorXd::Zero(n), zu = Eigen::VectorXd::Zero(m);
        zx(0) = std::cos(angle);
        if (n > 1) zx(1) = std::sin(angle);
        zu(0) = 1.0;
        zeta << std::sqrt(1.0 - b * b) * zx.normalized(), b * zu;
        const double s = std::sqrt(cert.gamma_x * cert.gamma_x * (1.0 - b * b) +
                                   cert.gamma_u * cert.gamma_u * b * b);
        int hits = 0;
        for (const auto& block : blocks) {
          for (const Eigen::VectorXd& z : block) hits += std::abs(zeta.dot(z)) >= s ? 1 : 0;
        }
        const double frequency = static_cast<double>(hits) / (kContinuations * cert.k);
        // 4 standard errors of a binomial frequency of kContinuations * k trials.
        const double slack = 4.0 * 0.5 / std::sqrt(static_cast<double>(kContinuations * cert.k));
        INFO("history " << history << ", b = " << b << ", rotation " << rot << ": frequency "
                        << frequency << ", certified p " << cert.p);
        CHECK(frequency >= cert.p - slack);
      }
    }
  }
}

TEST_CASE("ClosedLoopSmallBallFrequenciesAreAboveTheCertificate", "[assump:bmsb]") {
  {  // scalar plant, kappa = 1
    const ClosedLoop loop = ScalarLoop(0.95, 1.0, std::sqrt(0.5), 0.3, 0.7, 3.0);
    CheckClosedLoopFrequencies(loop, Certify(DefaultForm(2, 0.2, 0.1), kScalarPlant), 21);
  }
  {  // two states, kappa = 2
    ClosedLoop loop;
    loop.A = (Eigen::MatrixXd(2, 2) << 0.9, 0.2, 0.0, 0.8).finished();
    loop.B = (Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished();
    loop.L_W = Eigen::MatrixXd::Identity(2, 2);
    loop.C = 0.4;
    loop.D = 0.6;
    loop.kappa = 2;
    loop.A_bar = Eigen::MatrixXd::Identity(2, 2);
    loop.B_bar = loop.B;
    loop.x = Eigen::VectorXd::Constant(2, 1.0);
    loop.ZZ = Eigen::MatrixXd::Zero(3, 3);
    loop.XZ = Eigen::MatrixXd::Zero(2, 3);
    CheckClosedLoopFrequencies(loop, Certify(DefaultForm(2, 0.1, 0.1), kTwoStatePlant), 22);
    CheckClosedLoopFrequencies(loop, Certify(DefaultForm(3, 0.3, 0.05), kTwoStatePlant), 23);
  }
}


// ---------------------------------------------------------------- propagated directions

// The informative corner of docs/bmsb-certificate.md section 13: a = b = 1, C = 0.5,
// u_max = 2, kappa = 1, sigma_W = 1e-5, sigma_n(B) = 1.
const Plant kCornerPlant{1e-10, 1, 0.5, 1.5, 1, 1.0};

TEST_CASE("PropagatedDirectionsAreBelowAndCloseToTheirExactInfimum", "[assump:bmsb]") {
  CheckAgainstReference(DefaultForm(3, 0.05, 0.05), kCornerPlant);
  CheckAgainstReference(DefaultForm(2, 0.02, 0.1), kCornerPlant);
  BmsbCertifyOptions unimodal;
  unimodal.unimodal_shift = true;
  CheckAgainstReference(FormulaForm{3, 0.05, 0.05, 2, 1.0}, kCornerPlant, unimodal);
  // Noise comparable to the excitation, two inputs (B of rank n = 1 or 2), kappa = 2.
  CheckAgainstReference(DefaultForm(3, 0.1, 0.1), Plant{0.01, 1, 0.4, 2.08, 2, 0.5});
  CheckAgainstReference(DefaultForm(3, 0.05, 0.1), Plant{1e-4, 2, 0.4, 1.0, 1, 0.7});
}

TEST_CASE("PropagatedDirectionsWithoutAGainAreTheNoiseFormBitForBit", "[assump:bmsb]") {
  for (const Plant& plant : {kScalarPlant, kTwoStatePlant, kSmallNoisePlant}) {
    for (int k : {1, 2, 3}) {
      const BmsbCertificate noise = Certify(DefaultForm(k, 0.1, 0.05), plant);
      const BmsbCertificate zero = CertifyBmsb(
          k, 0.1, 0.05, BmsbPlant{plant.lambda_min, plant.m, plant.C, plant.D, plant.kappa, 0.0});
      CHECK(zero.directions == BmsbDirections::kNoise);
      CHECK(zero.sigma_B == 0.0);
      CHECK(zero.p == noise.p);
      CHECK(zero.p_upper == noise.p_upper);
      CHECK(zero.cells == noise.cells);
      CHECK(zero.b_lo == noise.b_lo);
      CHECK(zero.error_accounted == noise.error_accounted);
    }
  }
  // k = 1 never works, propagated or not: the i = 1 term has nothing to propagate.
  const BmsbCertificate one = Certify(DefaultForm(1, 0.05, 0.05), kCornerPlant);
  CHECK(one.p == 0.0);
  CHECK(one.directions == BmsbDirections::kPropagated);
}

TEST_CASE("PropagatedDirectionsNeverLoseAndDoNotVanishWithTheNoise", "[assump:bmsb]") {
  const FormulaForm form = DefaultForm(3, 0.05, 0.05);
  const double rel_tol = BmsbCertifyOptions{}.rel_tol;
  double previous = 0.0;
  for (double lambda_min : {1e-14, 1e-10, 1e-6, 1e-4, 1e-2, 1.0}) {
    Plant noise_plant = kCornerPlant;
    noise_plant.lambda_min = lambda_min;
    noise_plant.sigma_B = 0.0;
    Plant propagated = noise_plant;
    propagated.sigma_B = 1.0;
    const BmsbCertificate noise = Certify(form, noise_plant);
    const BmsbCertificate prop = Certify(form, propagated);
    INFO("lambda_min(Sigma_W) = " << lambda_min << ": noise p = " << noise.p
                                  << ", propagated p = " << prop.p);
    // Its infimum is >= the noise form's (one more term in each max); both within rel_tol.
    CHECK(prop.p >= (1.0 - rel_tol) * noise.p);
    // Non-decreasing in sigma_W (M1), up to the certificates' rel_tol.
    CHECK(prop.p >= (1.0 - rel_tol) * previous);
    previous = prop.p;
    // The excitation through B keeps p away from 0 however small the noise.
    CHECK(prop.p > 0.19);
    if (lambda_min <= 1e-6) CHECK(noise.p < 1e-9);
  }
}

TEST_CASE("PropagatedFastEnclosureHoldsTheExactP", "[assump:bmsb]") {
  for (const Plant& plant : {kCornerPlant, Plant{1e-4, 2, 0.4, 1.0, 1, 0.7}}) {
    for (int k : {2, 3, 5}) {
      const BmsbPlant bp{plant.lambda_min, plant.m, plant.C, plant.D, plant.kappa, plant.sigma_B};
      const BmsbCertificate exact = CertifyBmsb(k, 0.05, 0.1, bp);
      const detail::PEnclosure fast = detail::CertifiedPEnclosure(k, 0.05, 0.1, bp);
      INFO("m = " << plant.m << ", k = " << k << ": p = " << exact.p << " in [" << fast.lo << ", "
                  << fast.hi << "]");
      CHECK(fast.lo <= exact.p);
      CHECK(exact.p <= fast.hi);
    }
  }
}

TEST_CASE("SigmaNLowerBoundIsBelowTheSmallestSingularValueOfAWideB", "[assump:bmsb]") {
  CHECK(SigmaNLowerBound(Eigen::MatrixXd::Constant(1, 1, 1.0)) == Approx(1.0).epsilon(1e-13));
  CHECK(SigmaNLowerBound(Eigen::MatrixXd::Constant(1, 1, 1.0)) <= 1.0);
  CHECK(SigmaNLowerBound((Eigen::MatrixXd(1, 2) << 3.0, 4.0).finished()) ==
        Approx(5.0).epsilon(1e-13));
  const Eigen::MatrixXd wide = (Eigen::MatrixXd(2, 3) << 1.0, 0.0, 0.0, 0.0, 0.5, 0.0).finished();
  CHECK(SigmaNLowerBound(wide) == Approx(0.5).epsilon(1e-12));
  CHECK(SigmaNLowerBound(wide) <= 0.5);
  // n > m, and a square B of rank 1: no lower bound above 0.
  CHECK(SigmaNLowerBound((Eigen::MatrixXd(2, 1) << 0.5, 0.0).finished()) == 0.0);
  CHECK(SigmaNLowerBound((Eigen::MatrixXd(2, 2) << 1.0, 2.0, 2.0, 4.0).finished()) == 0.0);
}

TEST_CASE("PropagatedDirectionsAreRefusedOutsideTheirProvedCase", "[assump:bmsb]") {
  Problem problem = TwoStateProblem();  // n = 2, m = 1
  problem.bmsb.directions = BmsbDirections::kPropagated;
  CHECK_THROWS_MATCHES(
      BmsbPlantOf(problem), InputError,
      Catch::Message("CertifyBmsb: bmsb.directions is \"propagated\", but must be \"noise\" when B "
                     "(n = 2, m = 1) is not of rank n: the propagated directions need sigma_n(B) "
                     "> 0, and the kappa-step form for n > m is not proved "
                     "(docs/bmsb-certificate.md, section 13; docs/paper-findings.md) "
                     "(assump:bmsb)"));
  problem.B = (Eigen::MatrixXd(2, 2) << 1.0, 2.0, 2.0, 4.0).finished();  // rank 1
  problem.B0 = problem.B;
  CHECK_THROWS_AS(BmsbPlantOf(problem), InputError);
  problem.B = (Eigen::MatrixXd(2, 2) << 0.0, 1.0, 1.0, 0.0).finished();  // rank 2
  const BmsbPlant plant = BmsbPlantOf(problem);
  CHECK(plant.sigma_B == Approx(1.0).epsilon(1e-13));
  CHECK(CertifyBmsbForProblem(problem, 3, 0.05, 0.05).directions == BmsbDirections::kPropagated);
  problem.bmsb.directions = BmsbDirections::kNoise;
  CHECK(BmsbPlantOf(problem).sigma_B == 0.0);
  CHECK_THROWS_MATCHES(
      CertifyBmsb(2, 0.1, 0.1, BmsbPlant{1.0, 1, 0.4, 0.6, 2, -1.0}), InputError,
      Catch::Message("CertifyBmsb: sigma_B is -1, but must be finite and >= 0 (eqn:open-system)"));
}

TEST_CASE("ClosedLoopSmallBallFrequenciesAreAboveThePropagatedCertificate", "[assump:bmsb]") {
  // The informative corner: the noise alone certifies nothing (p ~ 0), the excitation
  // propagated through B does.
  const ClosedLoop loop = ScalarLoop(1.0, 1.0, 1e-5, 0.5, 1.5, 1.0);
  const BmsbCertificate half = Certify(DefaultForm(3, 0.05, 0.05), kCornerPlant);
  CHECK(half.p > 0.19);
  CheckClosedLoopFrequencies(loop, half, 24);
  BmsbCertifyOptions unimodal;
  unimodal.unimodal_shift = true;
  CheckClosedLoopFrequencies(loop, Certify(DefaultForm(3, 0.05, 0.05), kCornerPlant, unimodal), 25);
}

}  // namespace
}  // namespace bmsb_test
}  // namespace boundcheck::bounds
