#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "bounds/perturbation.h"
#include "bounds/reachability.h"
#include "lib/errors.h"
#include "lib/linalg.h"

namespace boundcheck::bounds {
namespace perturbation_test {
namespace {

// The q-chain is a few dozen flops on norms of order 0.1-10: library and
// hand-written evaluations agree to ~1e-15 relative; 1e-12 leaves margin.
constexpr double kChainTol = 1e-12;
// The roots q_3, q_4 are the lower ends of toms748 brackets 2^-50 wide
// (relative), compared with closed forms or a 200-step bisection.
constexpr double kRootTol = 1e-12;
// Sampled control differences come from SVD-based pseudo-inverses of perturbed
// reachability matrices (condition numbers <= ~10): relative rounding ~1e-14.
constexpr double kSampleSlackRel = 1e-9;

Eigen::MatrixXd Rotation(double angle) {
  Eigen::MatrixXd M(2, 2);
  M << std::cos(angle), std::sin(angle), -std::sin(angle), std::cos(angle);
  return M;
}
Eigen::MatrixXd Column(double a, double b) {
  Eigen::MatrixXd B(2, 1);
  B << a, b;
  return B;
}
Eigen::MatrixXd Scalar(double a) { return Eigen::MatrixXd::Constant(1, 1, a); }

struct PlantCase {
  std::string name;
  Eigen::MatrixXd A, B;
  int kappa;
};

// The paper's Section 5 plants (kappa = 2), a scalar plant and a 3-state,
// 2-input plant with kappa m = 4 > n = 3.
std::vector<PlantCase> TestPlants() {
  Eigen::MatrixXd A4(3, 3), B4(3, 2);
  A4 << 0.9, 0.2, 0.0, -0.1, 0.7, 0.3, 0.0, -0.2, 0.8;
  B4 << 1.0, 0.0, 0.0, 0.0, 0.0, 1.0;
  return {
      {"plant 1", Rotation(M_PI / 4), Column(0.0, 1.0), 2},
      {"plant 2", Rotation(-M_PI / 2), Column(0.3, -0.5), 2},
      {"plant 3", 0.8 * Rotation(M_PI / 4), Column(0.5, 0.0), 2},
      {"scalar", Scalar(0.5), Scalar(1.0), 1},
      {"3-state", A4, B4, 2},
  };
}

// ---------------------------------------------------------------------------
// Hand-derived closed forms.

TEST_CASE("ScalarPlantQChainMatchesHandDerivedFractions",
          "[def:q_6][def:q_8][def:q_7][def:q_5][def:q_2]") {
  // a = 1/2, b = 1, kappa = 1: R = 1, ||(R R^T)^{-1}|| = ||R^dagger|| = 1,
  // sigma_min(g) = 1/2, S_9 = q_9(eps, 0) = eps, q_10(eps, 1) = eps. At eps = 1/10:
  // q_6 = 0.01 + 0.2 = 21/100, q_8 = q_6/(1 - q_6) = 21/79,
  // q_7 = (eps + 1) q_8 + eps = 31/79, q_5 = (eps + a) q_7 + eps = 53/158,
  // q_2(eps, 1) = 2 q_5/(1/2 - q_5) = 53/13.
  const PerturbationBounds pb(Scalar(0.5), Scalar(1.0), 1);
  CHECK(pb.Q6(0.1) == Approx(0.21).epsilon(kChainTol));
  CHECK(pb.Q8(0.1) == Approx(21.0 / 79.0).epsilon(kChainTol));
  CHECK(pb.Q7(0.1) == Approx(31.0 / 79.0).epsilon(kChainTol));
  CHECK(pb.Q5(0.1) == Approx(53.0 / 158.0).epsilon(kChainTol));
  CHECK(pb.Q2(0.1, 1.0) == Approx(53.0 / 13.0).epsilon(kChainTol));
  CHECK(pb.Q2(0.1, 3.0) == Approx(3.0 * 53.0 / 13.0).epsilon(kChainTol));
  CHECK(pb.q3() == Approx(std::sqrt(2.0) - 1.0).epsilon(kRootTol));
}

TEST_CASE("ScalarPlantQChainMatchesClosedFormsInAAndB", "[def:q_6][def:q_8][def:q_7][def:q_5]") {
  // General scalar plant: with beta = |b|,
  //   q_6 = eps^2 + 2 beta eps, q_3 = beta (sqrt 2 - 1),
  //   q_8 = q_6 / (beta^2 (beta^2 - q_6)),
  //   q_7 = (eps + beta) q_8 + eps / beta^2,
  //   q_5 = (eps + |a|) q_7 + eps / beta.
  const double a = -0.9, b = -2.0, beta = 2.0;
  const PerturbationBounds pb(Scalar(a), Scalar(b), 1);
  CHECK(pb.q3() == Approx(beta * (std::sqrt(2.0) - 1.0)).epsilon(kRootTol));
  for (double eps : {0.0, 0.01, 0.1, 0.3, 0.8}) {
    const double q6 = eps * eps + 2.0 * beta * eps;
    const double q8 = q6 / (beta * beta * (beta * beta - q6));
    const double q7 = (eps + beta) * q8 + eps / (beta * beta);
    const double q5 = (eps + std::abs(a)) * q7 + eps / beta;
    INFO("eps " << eps);
    CHECK(pb.Q6(eps) == Approx(q6).epsilon(kChainTol).margin(0.0));
    CHECK(pb.Q8(eps) == Approx(q8).epsilon(kChainTol));
    CHECK(pb.Q7(eps) == Approx(q7).epsilon(kChainTol));
    CHECK(pb.Q5(eps) == Approx(q5).epsilon(kChainTol));
  }
}

// Root of an increasing function by plain bisection (the test's own, second
// way to get q_4), 200 halvings of [lo, hi].
template <class F>
double Bisect(F f, double lo, double hi) {
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  return lo;
}

TEST_CASE("ScalarPlantQ4AndMqMatchAnIndependentBisection",
          "[lemma:control-error][def:q_1][def:m_q][def:M_q]") {
  const double a = 0.5, b = 1.0;
  const PerturbationBounds pb(Scalar(a), Scalar(b), 1);
  REQUIRE(pb.defined());
  const auto q5 = [&](double eps) {
    const double q6 = eps * eps + 2.0 * eps;
    const double q8 = q6 / (1.0 - q6);
    const double q7 = (eps + 1.0) * q8 + eps;
    return (eps + a) * q7 + eps;
  };
  const double sigma_g = a / b;
  const double q4 = Bisect([&](double e) { return q5(e) - sigma_g; }, 0.0, std::sqrt(2.0) - 1.0);
  CHECK(*pb.q4() == Approx(q4).epsilon(kRootTol));
  CHECK(*pb.q1() == *pb.q4());
  CHECK(*pb.m_q() == Approx(q4 / 2).epsilon(kRootTol));
  const double q5_half = q5(q4 / 2);
  CHECK(*pb.M_q() == Approx(4.0 * q5_half / (q4 * (sigma_g - q5_half))).epsilon(1e-10));
}

// The q-chain for n = 2, m = 1, kappa = 2 written out by hand (a second,
// independent evaluation): q_10(eps, 1) = eps, q_10(eps, 2) = eps^2 + 2||A|| eps,
// S_9 = q_9(eps, 0) + q_9(eps, 1) = eps + (eps^2 + ||A|| eps + ||B|| eps).
struct DirectChainKappa2 {
  double nA, nA2, nB, nR, nRp, sigma_RRt, N, sigma_g;

  explicit DirectChainKappa2(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
    Eigen::MatrixXd R(2, 2);
    R << B, A * B;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(R);
    nA = SpectralNorm(A);
    nA2 = SpectralNorm(A * A);
    nB = B.norm();  // a column: spectral norm = Euclidean norm
    nR = svd.singularValues()(0);
    sigma_RRt = svd.singularValues()(1) * svd.singularValues()(1);
    N = 1.0 / sigma_RRt;
    nRp = 1.0 / svd.singularValues()(1);
    sigma_g = SigmaMin(R.inverse() * A * A);
  }
  double S9(double e) const { return e + e * e + nA * e + nB * e; }
  double Q6(double e) const { return S9(e) * S9(e) + 2.0 * nR * S9(e); }
  double Q8(double e) const { return N * N * Q6(e) / (1.0 - N * Q6(e)); }
  double Q7(double e) const { return S9(e) * Q8(e) + nR * Q8(e) + N * S9(e); }
  double Q10(double e) const { return e * e + 2.0 * nA * e; }
  double Q5(double e) const { return Q7(e) * Q10(e) + nRp * Q10(e) + nA2 * Q7(e); }
  // q_6 = sigma_min(R R^T) <=> S_9 = sqrt(||R||^2 + sigma) - ||R|| =: s, and
  // S_9 = eps^2 + c eps with c = 1 + ||A|| + ||B||: a quadratic in eps.
  double Q3() const {
    const double s = std::sqrt(nR * nR + sigma_RRt) - nR;
    const double c = 1.0 + nA + nB;
    return 2.0 * s / (c + std::sqrt(c * c + 4.0 * s));  // (-c + sqrt(c^2 + 4s))/2, stably
  }
};

TEST_CASE("PaperPlantsQChainMatchesDirectFormula",
          "[def:q_6][def:q_8][def:q_7][def:q_5][lemma:control-error][def:M_q]") {
  for (const PlantCase& p : TestPlants()) {
    if (p.A.rows() != 2 || p.kappa != 2) continue;
    INFO(p.name);
    const PerturbationBounds pb(p.A, p.B, p.kappa);
    const DirectChainKappa2 direct(p.A, p.B);
    CHECK(pb.reachability().sigma_min_g == Approx(direct.sigma_g).epsilon(1e-10));
    CHECK(pb.q3() == Approx(direct.Q3()).epsilon(kRootTol));
    for (double f : {0.0, 0.1, 0.5, 0.9, 0.999}) {
      const double eps = f * pb.q3();
      INFO("eps " << eps);
      CHECK(pb.SumQ9(eps) == Approx(direct.S9(eps)).epsilon(kChainTol));
      CHECK(pb.Q10Kappa(eps) == Approx(direct.Q10(eps)).epsilon(kChainTol));
      CHECK(pb.Q6(eps) == Approx(direct.Q6(eps)).epsilon(kChainTol));
      // Near q_3 the q_8 denominator cancels: relative accuracy ~ 1e-16 / (1 - f).
      const double tol = kChainTol / (1.0 - f);
      CHECK(pb.Q8(eps) == Approx(direct.Q8(eps)).epsilon(tol));
      CHECK(pb.Q7(eps) == Approx(direct.Q7(eps)).epsilon(tol));
      CHECK(pb.Q5(eps) == Approx(direct.Q5(eps)).epsilon(tol));
    }
    REQUIRE(pb.defined());
    const double q4 =
        Bisect([&](double e) { return direct.Q5(e) - direct.sigma_g; }, 0.0, direct.Q3());
    CHECK(*pb.q4() == Approx(q4).epsilon(1e-10));
    const double q5_half = direct.Q5(q4 / 2);
    CHECK(*pb.M_q() == Approx(4.0 * q5_half / (q4 * (direct.sigma_g - q5_half))).epsilon(1e-9));
  }
}

TEST_CASE("PaperPlantsConstantsMatchReportedValues", "[def:q_1][def:m_q][def:M_q]") {
  // Regression pins of the values reported for the Section 5 plants (u_max = 1,
  // C = 0.4, kappa = 2); independently re-derived by the direct-formula test above.
  struct Expected {
    double q3, q4, M_q;
  };
  const Expected expected[] = {{0.03546429379, 0.004916807928, 697.1180869},
                               {0.09034282245, 0.0378917833, 61.18708188},
                               {0.01975679162, 0.002603897511, 1329.0198}};
  const std::vector<PlantCase> plants = TestPlants();
  for (int i = 0; i < 3; ++i) {
    INFO(plants[i].name);
    const PerturbationConstants c =
        ComputePerturbationConstants(plants[i].A, plants[i].B, plants[i].kappa);
    REQUIRE(c.defined);
    CHECK(c.q3 == Approx(expected[i].q3).epsilon(1e-9));
    CHECK(c.q4 == Approx(expected[i].q4).epsilon(1e-9));
    CHECK(c.m_q == Approx(expected[i].q4 / 2).epsilon(1e-9));
    CHECK(c.M_q == Approx(expected[i].M_q).epsilon(1e-8));
  }
}

// ---------------------------------------------------------------------------
// Structure: monotonicity, the roots, F4, E2, F5.

TEST_CASE("Q5Q6Q7Q8IncreaseOnAGridOfZeroToQ3", "[def:q_5][def:q_6][def:q_7][def:q_8]") {
  for (const PlantCase& p : TestPlants()) {
    INFO(p.name);
    const PerturbationBounds pb(p.A, p.B, p.kappa);
    constexpr int kGrid = 400;
    double prev5 = -1.0, prev6 = -1.0, prev7 = -1.0, prev8 = -1.0;
    for (int k = 0; k < kGrid; ++k) {
      const double eps = pb.q3() * k / kGrid;
      const double q5 = pb.Q5(eps), q6 = pb.Q6(eps), q7 = pb.Q7(eps), q8 = pb.Q8(eps);
      INFO("k " << k);
      CHECK(q5 > prev5);
      CHECK(q6 > prev6);
      CHECK(q7 > prev7);
      CHECK(q8 > prev8);
      prev5 = q5, prev6 = q6, prev7 = q7, prev8 = q8;
    }
    CHECK(pb.Q5(0.0) == 0.0);
    CHECK(pb.Q6(0.0) == 0.0);
    // q_6 keeps increasing beyond q_3 (a polynomial): no domain limit there.
    CHECK(pb.Q6(2.0 * pb.q3()) > pb.Q6(pb.q3()));
  }
}

TEST_CASE("RootsSitExactlyWhereTheSupsOfLemmaControlErrorAre",
          "[lemma:control-error][def:q_1]") {
  // Tiny relative steps around a root: q_6, q_5 are smooth there, so a step of
  // 1e-9 relative moves them by far more than rounding.
  constexpr double kStep = 1e-9;
  for (const PlantCase& p : TestPlants()) {
    INFO(p.name);
    const PerturbationBounds pb(p.A, p.B, p.kappa);
    const Reachability& r = pb.reachability();
    REQUIRE(pb.defined());
    CHECK(pb.Q6(pb.q3()) <= r.sigma_min_RRt);
    CHECK(pb.Q6(pb.q3() * (1 + kStep)) > r.sigma_min_RRt);
    CHECK(pb.Q6(pb.q3()) == Approx(r.sigma_min_RRt).epsilon(kRootTol));
    const double q4 = *pb.q4();
    CHECK(q4 > 0.0);
    CHECK(q4 < pb.q3());
    CHECK(pb.Q5(q4) <= r.sigma_min_g);
    CHECK(pb.Q5(q4 * (1 + kStep)) > r.sigma_min_g);
    // ERRATA F4: q_1 = min(q_3, q_4) = q_4 always.
    CHECK(*pb.q1() == q4);
    CHECK(*pb.m_q() == q4 / 2);
    // q_5 -> inf as eps -> q_3 (the q_8 denominator vanishes).
    CHECK(pb.Q5(pb.q3() * (1 - 1e-10)) > 1e6 * r.sigma_min_g);
  }
}

TEST_CASE("ConvexQ2LiesBelowItsChordMqDEpsilon",
          "[lemma:control-error-simplified][def:q_2][def:M_q]") {
  // ERRATA F1: q_2(eps, D) <= (2 q_2(q_1/2, D)/q_1) eps = M_q D eps on [0, q_1/2],
  // with equality at eps = q_1/2.
  for (const PlantCase& p : TestPlants()) {
    INFO(p.name);
    const PerturbationBounds pb(p.A, p.B, p.kappa);
    const PerturbationConstants c = ComputePerturbationConstants(p.A, p.B, p.kappa);
    const double m_q = *pb.m_q(), M_q = *pb.M_q();
    for (double D : {1e-3, 0.6, 50.0}) {
      CHECK(pb.Q2(m_q, D) == Approx(M_q * D * m_q).epsilon(kChainTol));
      CHECK(ControlErrorBoundSimplified(c, D, m_q) == Approx(M_q * D * m_q).epsilon(kChainTol));
      double prev_slope = 0.0;
      for (int k = 1; k <= 100; ++k) {
        const double eps = m_q * k / 100;
        const double q2 = pb.Q2(eps, D);
        CHECK(q2 <= M_q * D * eps * (1 + kChainTol));
        // Convexity: the slope of the chord from 0 to eps, q_2(eps)/eps, increases.
        const double slope = q2 / eps;
        CHECK(slope >= prev_slope * (1 - kChainTol));
        prev_slope = slope;
      }
    }
  }
}

TEST_CASE("PrintedQ7FormMatchesCorrectedWhenKappaMEqualsN", "[def:q_7]") {
  for (const PlantCase& p : TestPlants()) {
    if (p.kappa * p.B.cols() != p.A.rows()) continue;
    INFO(p.name);
    const PerturbationConstants corrected =
        ComputePerturbationConstants(p.A, p.B, p.kappa, Q7Form::kCorrected);
    const PerturbationConstants printed =
        ComputePerturbationConstants(p.A, p.B, p.kappa, Q7Form::kPrinted);
    REQUIRE(printed.defined);
    CHECK(printed.q4 == corrected.q4);
    CHECK(printed.M_q == corrected.M_q);
    CHECK(printed.form == Q7Form::kPrinted);
  }
}

TEST_CASE("PrintedQ7FormIsUndefinedWhenKappaMExceedsN", "[def:q_7][lemma:control-error]") {
  // ERRATA E2: 3-state plant, kappa m = 4 > n = 3: ||(R^T R)^{-1}|| = inf.
  const PlantCase p = TestPlants()[4];
  const PerturbationBounds printed(p.A, p.B, p.kappa, Q7Form::kPrinted);
  CHECK_FALSE(printed.defined());
  CHECK(std::isinf(printed.q7_norm()));
  CHECK_THAT(printed.reason(), Catch::Contains("ERRATA E2"));
  CHECK_THAT(printed.reason(), Catch::Contains("kappa m = 4 > n = 3"));
  CHECK(printed.Q7(0.0) == 0.0);  // 0 * inf = 0 at eps = 0
  CHECK(std::isinf(printed.Q7(1e-6)));
  CHECK(std::isinf(printed.Q5(1e-6)));
  CHECK_FALSE(printed.q4().has_value());
  CHECK(std::isfinite(printed.q3()));
  const PerturbationBounds corrected(p.A, p.B, p.kappa);
  CHECK(corrected.defined());
  CHECK(corrected.reason().empty());
  CHECK(corrected.q3() == printed.q3());
}

TEST_CASE("SingularAMakesTheConstantsUndefinedWithoutCrashing",
          "[lemma:control-error-simplified][def:q_1]") {
  // ERRATA F5: A = [[0.5, 0], [0, 0]] is singular, (A, B) is 2-step reachable.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, 2);
  A(0, 0) = 0.5;
  const Eigen::MatrixXd B = Column(1.0, 1.0);
  const PerturbationBounds pb(A, B, 2);
  CHECK(pb.reachability().A_singular);
  CHECK(pb.reachability().sigma_min_g == 0.0);
  CHECK_FALSE(pb.defined());
  CHECK_THAT(pb.reason(), Catch::Contains("ERRATA F5"));
  CHECK_FALSE(pb.q4().has_value());
  CHECK_FALSE(pb.q1().has_value());
  CHECK_FALSE(pb.m_q().has_value());
  CHECK_FALSE(pb.M_q().has_value());
  CHECK(pb.q3() > 0.0);
  CHECK(std::isfinite(pb.Q5(0.5 * pb.q3())));
  CHECK_THROWS_WITH(pb.Q2(0.0, 1.0), Catch::StartsWith("Q2: epsilon is 0, but the domain [0, "
                                                       "q_1) is empty: sigma_min(g(A, B)) = 0"));
  const PerturbationConstants c = ComputePerturbationConstants(A, B, 2);
  CHECK_FALSE(c.defined);
  CHECK(std::isnan(c.q4));
  CHECK(std::isnan(c.M_q));
  CHECK(c.q3 == pb.q3());
  CHECK_THROWS_AS(ControlErrorBoundSimplified(c, 0.6, 0.0), InputError);
}

// ---------------------------------------------------------------------------
// Input errors.

TEST_CASE("RejectsPlantThatIsNotKappaStepReachable", "[assump:reachable][lemma:control-error]") {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2);
  CHECK_THROWS_WITH(PerturbationBounds(A, Column(1.0, 0.0), 2),
                    "PerturbationBounds: rank R_kappa(A, B) is 1, but must be n = 2 ((A, B) must "
                    "be kappa-step reachable, kappa = 2) (assump:reachable)");
  // Plant 3 is 2-step but not 1-step reachable.
  CHECK_THROWS_AS(ComputePerturbationConstants(0.8 * Rotation(M_PI / 4), Column(0.5, 0.0), 1),
                  InputError);
}

TEST_CASE("RejectsEpsilonOutsideEachDomain", "[def:q_6][def:q_8][def:q_5][def:q_2]") {
  const PerturbationBounds pb(Scalar(0.5), Scalar(1.0), 1);  // q_3 = sqrt 2 - 1
  CHECK_THROWS_WITH(pb.Q6(-0.1), "Q6: epsilon is -0.1, but must be in [0, inf) (def:q_6)");
  CHECK_THROWS_WITH(pb.Q8(0.5), "Q8: epsilon is 0.5, but must be in [0, 0.414214) (def:q_8)");
  CHECK_THROWS_WITH(pb.Q7(pb.q3()),
                    "Q7: epsilon is 0.414214, but must be in [0, 0.414214) (def:q_7)");
  CHECK_THROWS_WITH(pb.Q5(-1e-3), "Q5: epsilon is -0.001, but must be in [0, 0.414214) (def:q_5)");
  CHECK_THROWS_AS(pb.Q5(std::nan("")), InputError);
  CHECK_THROWS_WITH(pb.Q2(*pb.q1(), 1.0), Catch::StartsWith("Q2: epsilon is ") &&
                                               Catch::Contains(", but must be in [0, ") &&
                                               Catch::EndsWith(") (def:q_2)"));
  CHECK_THROWS_WITH(pb.Q2(0.01, 0.0), "Q2: r is 0, but must be in (0, inf) (def:q_2)");
  const PerturbationConstants c = ComputePerturbationConstants(Scalar(0.5), Scalar(1.0), 1);
  CHECK_THROWS_WITH(ControlErrorBoundSimplified(c, -1.0, 0.0),
                    "ControlErrorBoundSimplified: D is -1, but must be in (0, inf) "
                    "(lemma:control-error-simplified)");
  CHECK_THROWS_WITH(ControlErrorBoundSimplified(c, 1.0, 2.0 * c.m_q),
                    Catch::StartsWith("ControlErrorBoundSimplified: epsilon is ") &&
                        Catch::EndsWith("(lemma:control-error-simplified)"));
  CHECK(ControlErrorBoundSimplified(c, 1.0, 0.0) == 0.0);
}

// ---------------------------------------------------------------------------
// lemma:control-error and lemma:control-error-simplified on random samples.

class Sampler {
 public:
  explicit Sampler(std::uint64_t seed) : engine_(seed) {}
  Eigen::MatrixXd Gaussian(Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd M(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i)
      for (Eigen::Index j = 0; j < cols; ++j) M(i, j) = normal_(engine_);
    return M;
  }
  // Spectral norm exactly `radius` (boundary of the closed ball) or, with
  // inside = true, a uniform fraction of it.
  Eigen::MatrixXd Perturbation(Eigen::Index rows, Eigen::Index cols, double radius, bool inside) {
    const Eigen::MatrixXd E = Gaussian(rows, cols);
    const double scale = inside ? uniform_(engine_) : 1.0;
    return (radius * scale / SpectralNorm(E)) * E;
  }
  Eigen::VectorXd UnitVector(Eigen::Index d) {
    const Eigen::VectorXd v = Gaussian(d, 1);
    return v / v.norm();
  }

 private:
  std::mt19937_64 engine_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

TEST_CASE("SaturatedCertaintyEquivalentErrorStaysBelowQ2AndMqDEpsilon",
          "[lemma:control-error][lemma:control-error-simplified][def:q_2][def:M_q]") {
  Sampler s(8675309);
  constexpr int kPerturbations = 40;
  for (const PlantCase& p : TestPlants()) {
    INFO(p.name);
    const PerturbationBounds pb(p.A, p.B, p.kappa);
    REQUIRE(pb.defined());
    const Eigen::MatrixXd& g1 = pb.reachability().g;
    const double sigma_g = pb.reachability().sigma_min_g;
    const double m_q = *pb.m_q(), M_q = *pb.M_q(), q1 = *pb.q1();
    // The right singular vector of g for sigma_min(g): x along it is the last
    // to saturate.
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(g1, Eigen::ComputeFullV);
    const Eigen::VectorXd weakest = svd.matrixV().col(svd.matrixV().cols() - 1);
    const Eigen::Index n = p.A.rows(), m = p.B.cols();
    for (double eps : {0.0, 0.25 * m_q, 0.5 * m_q, m_q, 0.9 * q1}) {
      for (double D : {1e-3, 0.6, 50.0}) {
        const double q2 = pb.Q2(eps, D);
        const bool simplified_applies = eps <= m_q;
        const double simplified = M_q * D * eps;
        // Radius of the set S in the proof of lemma:control-error.
        const double r_S = D / (sigma_g - pb.Q5(eps));
        double worst_q2_ratio = 0.0, worst_simplified_ratio = 0.0, largest_diff = 0.0;
        for (int k = 0; k < kPerturbations; ++k) {
          const bool inside = (k % 2 == 1);
          const Eigen::MatrixXd A2 = p.A + s.Perturbation(n, n, eps, inside);
          const Eigen::MatrixXd B2 = p.B + s.Perturbation(n, m, eps, inside);
          const Eigen::MatrixXd g2 = DeadbeatGain(A2, B2, p.kappa);
          for (const Eigen::VectorXd& u : {s.UnitVector(n), weakest}) {
            const double r_sat1 = D / (g1 * u).norm(), r_sat2 = D / (g2 * u).norm();
            for (double radius : {1e-6 * r_sat1, 0.5 * r_sat1, r_sat1 * (1 - 1e-9),
                                  r_sat1 * (1 + 1e-9), r_sat2, r_S, 10 * r_S, 1e6 * r_S, 1e12}) {
              const Eigen::VectorXd x = radius * u;
              const double diff = (Sat(-g2 * x, D) - Sat(-g1 * x, D)).norm();
              largest_diff = std::max(largest_diff, diff);
              const double slack = kSampleSlackRel * D;
              worst_q2_ratio = std::max(worst_q2_ratio, diff / (q2 + slack));
              if (simplified_applies) {
                worst_simplified_ratio =
                    std::max(worst_simplified_ratio, diff / (simplified + slack));
              }
            }
          }
        }
        INFO("eps " << eps << " D " << D << " q2 " << q2 << " largest diff " << largest_diff);
        CHECK(worst_q2_ratio <= 1.0 + kSampleSlackRel);
        CHECK(worst_simplified_ratio <= 1.0 + kSampleSlackRel);
        // The samples do move the control (the check is not comparing zeros).
        if (eps > 0.0) CHECK(largest_diff > 0.0);
        if (eps == 0.0) CHECK(largest_diff == 0.0);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Extreme scales of B (issue 10). For small B every q scales like B: the
// q-functions are polynomials in eps whose coefficients carry ||B||, and
// N = 1/sigma_min(R R^T) ~ 1/B^2, whose square once overflowed in q_8 (so that
// q_5 was +inf for every eps and q_4 had no bracket). For large B, q_3 tends
// to a constant, but the bracket [0, sigma_n(R)] is then ~B wide: the root is
// found by first shrinking it decades at a time.
PerturbationBounds PlantThreeWithB(double b) {
  return PerturbationBounds(0.8 * Rotation(M_PI / 4), Column(b, 0.0), 2);
}

TEST_CASE("QFunctionsAtExtremeScalesOfB", "[lemma:control-error][def:q_8][issue-10]") {
  const PerturbationBounds unit = PlantThreeWithB(1e-10);
  REQUIRE(unit.defined());
  for (double b : {1e-61, 1e-80, 1e-99, 1e-100}) {
    INFO("b = " << b);
    const PerturbationBounds pb = PlantThreeWithB(b);
    REQUIRE(pb.defined());
    CHECK(pb.q3() / b == Approx(unit.q3() / 1e-10).epsilon(1e-9));
    CHECK(*pb.q4() / b == Approx(*unit.q4() / 1e-10).epsilon(1e-9));
    CHECK(*pb.M_q() * b == Approx(*unit.M_q() * 1e-10).epsilon(1e-9));
  }
  const PerturbationBounds large = PlantThreeWithB(1e13);
  for (double b : {1e30, 1e50, 1e80, 1e100}) {
    INFO("b = " << b);
    const PerturbationBounds pb = PlantThreeWithB(b);
    REQUIRE(pb.defined());
    CHECK(pb.q3() == Approx(large.q3()).epsilon(1e-9));
    CHECK(*pb.q4() == Approx(*large.q4()).epsilon(1e-9));
  }
}

}  // namespace
}  // namespace perturbation_test
}  // namespace boundcheck::bounds
