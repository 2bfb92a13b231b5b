// Seeded randomised property tests of the supplement's matrix lemmas, which
// the q-chain of lemma:control-error is assembled from. Perturbations are
// sampled ON the boundary of the closed spectral-norm ball (a random direction
// scaled to spectral norm exactly delta) and inside it; where a bound is
// attained (scaled identities, the smallest singular direction), equality is
// checked too, so that a wrong constant in a bound would make a test fail.

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "bounds/perturbation.h"
#include "lib/errors.h"
#include "lib/linalg.h"

namespace boundcheck::bounds {
namespace matrix_lemmas_test {
namespace {

// Both sides of each inequality are a few products / SVDs of matrices of size
// <= 5 with norms of order 1-10: their rounding error is ~1e-15 relative.
// 1e-12 leaves room for that, and is far below any slack a wrong bound leaves.
constexpr double kRoundingRel = 1e-12;
// ||M_2^{-1} - M_1^{-1}|| is computed from inverses of matrices with
// condition number up to ~1e3 (delta up to 0.99 sigma_min(M_1), cond(M_1)
// up to ~10); inversion loses up to cond * 1e-16 relative, i.e. ~1e-13.
constexpr double kInverseRel = 1e-10;

bool WithinBound(double lhs, double rhs, double rel = kRoundingRel) {
  return lhs <= rhs * (1.0 + rel) + rel;
}

class Sampler {
 public:
  explicit Sampler(std::uint64_t seed) : engine_(seed) {}

  Eigen::MatrixXd Gaussian(int rows, int cols) {
    Eigen::MatrixXd M(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) M(i, j) = normal_(engine_);
    return M;
  }
  // A random direction scaled to spectral norm exactly `radius` (the boundary
  // of the closed ball), or, with inside = true, to a uniform fraction of it.
  Eigen::MatrixXd Perturbation(int rows, int cols, double radius, bool inside) {
    Eigen::MatrixXd E = Gaussian(rows, cols);
    const double scale = inside ? Uniform() : 1.0;
    return (radius * scale / SpectralNorm(E)) * E;
  }
  Eigen::VectorXd UnitVector(int d) {
    Eigen::VectorXd v = Gaussian(d, 1);
    return v / v.norm();
  }
  double Uniform() { return uniform_(engine_); }
  int Dimension(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(engine_); }

 private:
  std::mt19937_64 engine_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

// The product lemma's right-hand side.
double ProductBound(const Eigen::MatrixXd& M1, const Eigen::MatrixXd& M2,
                    const Eigen::MatrixXd& N1, const Eigen::MatrixXd& N2) {
  const double dM = SpectralNorm(M2 - M1), dN = SpectralNorm(N2 - N1);
  return dM * dN + SpectralNorm(M1) * dN + SpectralNorm(N1) * dM;
}

TEST_CASE("ProductBoundHoldsOnAndInsideTheBall", "[lemma:perturb-bound-matrix-product]") {
  Sampler s(20240101);
  for (int sample = 0; sample < 400; ++sample) {
    const int d1 = s.Dimension(1, 4), d2 = s.Dimension(1, 4), d3 = s.Dimension(1, 4);
    const Eigen::MatrixXd M1 = s.Gaussian(d1, d2), N1 = s.Gaussian(d2, d3);
    const double delta_M = 2.0 * s.Uniform(), delta_N = 2.0 * s.Uniform();
    const bool inside = (sample % 2 == 1);
    const Eigen::MatrixXd M2 = M1 + s.Perturbation(d1, d2, delta_M, inside);
    const Eigen::MatrixXd N2 = N1 + s.Perturbation(d2, d3, delta_N, inside);
    const double lhs = SpectralNorm(M2 * N2 - M1 * N1);
    INFO("sample " << sample);
    CHECK(WithinBound(lhs, ProductBound(M1, M2, N1, N2)));
  }
}

TEST_CASE("ProductBoundIsAttainedByScaledIdentities", "[lemma:perturb-bound-matrix-product]") {
  // M_i = a_i I, N_i = b_i I with a_2 = a_1 + dM, b_2 = b_1 + dN, all >= 0:
  // a_2 b_2 - a_1 b_1 = dM dN + a_1 dN + b_1 dM, the bound exactly.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(3, 3);
  const double a1 = 0.7, b1 = 1.9, dM = 0.3, dN = 0.05;
  const Eigen::MatrixXd M1 = a1 * I, M2 = (a1 + dM) * I, N1 = b1 * I, N2 = (b1 + dN) * I;
  CHECK(SpectralNorm(M2 * N2 - M1 * N1) ==
        Approx(ProductBound(M1, M2, N1, N2)).epsilon(kRoundingRel));
}

TEST_CASE("InverseBoundHoldsForPerturbationsBelowSigmaMin",
          "[lemma:perturb-bound-matrix-inverse]") {
  Sampler s(777);
  const double fractions[] = {0.0, 0.1, 0.5, 0.9, 0.99};
  for (int sample = 0; sample < 300; ++sample) {
    const int d = s.Dimension(1, 4);
    // Keep M_1 reasonably conditioned: Gaussian plus a multiple of I.
    const Eigen::MatrixXd M1 = s.Gaussian(d, d) + 2.0 * Eigen::MatrixXd::Identity(d, d);
    const double sigma = SigmaMin(M1);
    if (sigma < 0.1) continue;
    const double delta = fractions[sample % 5] * sigma;
    const Eigen::MatrixXd M2 = M1 + s.Perturbation(d, d, delta, sample % 2 == 1);
    const double norm_inv = SpectralNorm(M1.inverse());
    const double rhs = norm_inv * norm_inv * delta / (1.0 - norm_inv * delta);
    const double lhs = SpectralNorm(M2.inverse() - M1.inverse());
    INFO("sample " << sample << " d " << d << " delta/sigma " << fractions[sample % 5]);
    CHECK(WithinBound(lhs, rhs, kInverseRel));
  }
}

TEST_CASE("InverseBoundIsAttainedAlongTheSmallestSingularDirection",
          "[lemma:perturb-bound-matrix-inverse]") {
  // M_1 = diag(3, 0.5), M_2 = M_1 - delta e_2 e_2^T: ||M_2^{-1} - M_1^{-1}|| =
  // 1/(0.5 - delta) - 1/0.5 = ||M_1^{-1}||^2 delta / (1 - ||M_1^{-1}|| delta).
  Eigen::MatrixXd M1 = Eigen::MatrixXd::Zero(2, 2);
  M1(0, 0) = 3.0;
  M1(1, 1) = 0.5;
  const double delta = 0.3;
  Eigen::MatrixXd M2 = M1;
  M2(1, 1) -= delta;
  const double lhs = SpectralNorm(M2.inverse() - M1.inverse());
  CHECK(lhs == Approx(4.0 * delta / (1.0 - 2.0 * delta)).epsilon(kRoundingRel));
  CHECK(lhs == Approx(1.0 / (0.5 - delta) - 2.0).epsilon(kRoundingRel));
}

TEST_CASE("PowerBoundQ10HoldsOnAndInsideTheBall", "[lemma:perturb-bound-matrix-power][def:q_10]") {
  Sampler s(31337);
  const double deltas[] = {1e-3, 0.1, 0.5, 1.0};
  const double scales[] = {0.5, 1.0, 1.5};
  for (int sample = 0; sample < 240; ++sample) {
    const int d = s.Dimension(1, 4);
    Eigen::MatrixXd M1 = s.Gaussian(d, d);
    M1 *= scales[sample % 3] / SpectralNorm(M1);
    const double delta = deltas[(sample / 3) % 4];
    const Eigen::MatrixXd M2 = M1 + s.Perturbation(d, d, delta, sample % 2 == 1);
    for (int i = 1; i <= 6; ++i) {
      const double lhs = SpectralNorm(MatrixPower(M2, i) - MatrixPower(M1, i));
      INFO("sample " << sample << " i " << i << " delta " << delta);
      CHECK(WithinBound(lhs, Q10(delta, i, M1)));
    }
  }
}

TEST_CASE("Q10EqualsTheBinomialDifferenceForAScaledIdentity",
          "[lemma:perturb-bound-matrix-power][def:q_10]") {
  // M_1 = s I, M_2 = (s + delta) I attains the bound: q_10 = (s + delta)^i - s^i.
  const double sc = 0.8, delta = 0.15;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(2, 2);
  for (int i = 1; i <= 8; ++i) {
    const double expected = std::pow(sc + delta, i) - std::pow(sc, i);
    CHECK(Q10(delta, i, sc * I) == Approx(expected).epsilon(kRoundingRel));
    CHECK(SpectralNorm(MatrixPower((sc + delta) * I, i) - MatrixPower(sc * I, i)) ==
          Approx(expected).epsilon(kRoundingRel));
  }
}

TEST_CASE("Q10UsesTheNormOfThePreviousPower", "[def:q_10]") {
  // Nilpotent M = [[0, 1], [0, 0]]: ||M|| = 1, ||M^2|| = 0. By def:q_10,
  // q_10(d, 2) = d*d + ||M^1|| d + ||M|| d = d^2 + 2d (using ||M^2|| instead of
  // ||M^{i-1}|| would give d^2 + d), and q_10(d, 3) = q_10(d, 2)(d + 1) + ||M^2|| d.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2, 2);
  M(0, 1) = 1.0;
  const double d = 0.25;
  CHECK(Q10(d, 1, M) == d);
  CHECK(Q10(d, 2, M) == Approx(d * d + 2.0 * d).epsilon(kRoundingRel));
  CHECK(Q10(d, 3, M) == Approx((d * d + 2.0 * d) * (d + 1.0)).epsilon(kRoundingRel));
  CHECK(Q10(0.0, 4, M) == 0.0);
}

TEST_CASE("PowerProductBoundQ9HoldsOnAndInsideTheBall",
          "[lemma:perturb-matrix-power-product][def:q_9]") {
  Sampler s(4242);
  const double deltas[] = {1e-3, 0.05, 0.3, 1.0};
  for (int sample = 0; sample < 240; ++sample) {
    const int d1 = s.Dimension(1, 4), d2 = s.Dimension(1, 3);
    Eigen::MatrixXd M1 = s.Gaussian(d1, d1);
    M1 *= (0.5 + s.Uniform()) / SpectralNorm(M1);
    const Eigen::MatrixXd N1 = s.Gaussian(d1, d2);
    const double delta = deltas[sample % 4];
    const bool inside = (sample / 4) % 2 == 1;
    const Eigen::MatrixXd M2 = M1 + s.Perturbation(d1, d1, delta, inside);
    const Eigen::MatrixXd N2 = N1 + s.Perturbation(d1, d2, delta, inside);
    for (int i = 0; i <= 5; ++i) {
      const double lhs = SpectralNorm(MatrixPower(M2, i) * N2 - MatrixPower(M1, i) * N1);
      INFO("sample " << sample << " i " << i << " delta " << delta);
      CHECK(WithinBound(lhs, Q9(delta, i, M1, N1)));
    }
  }
}

TEST_CASE("Q9IsAttainedByScaledIdentities", "[lemma:perturb-matrix-power-product][def:q_9]") {
  // M_1 = s I, N_1 = t I, M_2 = (s + d) I, N_2 = (t + d) I:
  // (s + d)^i (t + d) - s^i t = q_9(d, i) exactly.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(2, 2);
  const double sc = 0.9, t = 1.3, d = 0.2;
  for (int i = 0; i <= 6; ++i) {
    const double expected = std::pow(sc + d, i) * (t + d) - std::pow(sc, i) * t;
    CHECK(Q9(d, i, sc * I, t * I) == Approx(expected).epsilon(kRoundingRel));
  }
}

TEST_CASE("Q9AndQ10RejectOutOfDomainArguments", "[def:q_9][def:q_10]") {
  const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(2, 2);
  CHECK_THROWS_WITH(Q10(-0.5, 1, M), "Q10: delta is -0.5, but must be in [0, inf) (def:q_10)");
  CHECK_THROWS_WITH(Q10(0.1, 0, M), "Q10: i is 0, but must be >= 1 (def:q_10)");
  CHECK_THROWS_WITH(Q10(0.1, 2, Eigen::MatrixXd::Ones(2, 3)),
                    "Q10: M1 is 2x3, but must be square and nonempty (def:q_10)");
  CHECK_THROWS_WITH(Q9(0.1, -1, M, M), "Q9: i is -1, but must be >= 0 (def:q_9)");
  CHECK_THROWS_WITH(Q9(0.1, 1, M, Eigen::MatrixXd::Ones(3, 1)),
                    "Q9: N1 is 3x1, but must have 2 rows like M1 (def:q_9)");
  CHECK_THROWS_AS(Q9(std::nan(""), 1, M, M), InputError);
}

TEST_CASE("SatIsNonexpansiveAndExactOutsideTheBall", "[lemma:sat-func-bound]") {
  // ERRATA F15: x_2 lives in R^d (here d = 3), not R^2.
  Sampler s(99);
  const double radii[] = {1e-3, 0.6, 5.0};
  int both_outside = 0;
  for (int sample = 0; sample < 600; ++sample) {
    const double r = radii[sample % 3];
    // Norms spread over [0, 3r] so that both cases of the lemma occur often.
    const Eigen::VectorXd x1 = 3.0 * r * s.Uniform() * s.UnitVector(3);
    const Eigen::VectorXd x2 = 3.0 * r * s.Uniform() * s.UnitVector(3);
    const double lhs = (Sat(x2, r) - Sat(x1, r)).norm();
    INFO("sample " << sample);
    CHECK(WithinBound(lhs, (x2 - x1).norm()));
    if (x1.norm() > r && x2.norm() > r) {
      ++both_outside;
      const double rhs = r * (x2 / x2.norm() - x1 / x1.norm()).norm();
      CHECK(lhs == Approx(rhs).epsilon(kRoundingRel).margin(kRoundingRel * r));
    }
  }
  CHECK(both_outside > 100);
  // Both inside: the nonexpansive bound holds with equality.
  Eigen::VectorXd a(3), b(3);
  a << 0.1, 0.2, -0.1;
  b << -0.2, 0.1, 0.3;
  CHECK((Sat(a, 1.0) - Sat(b, 1.0)).norm() == Approx((a - b).norm()).epsilon(1e-12));
}

TEST_CASE("NormalisedImagesMoveLessThanTwoDeltaOverSigmaMinMinusDelta",
          "[lemma:unit-ball-error]") {
  Sampler s(2718);
  const double fractions[] = {0.0, 0.05, 0.3, 0.7, 0.99};
  const double x_scales[] = {1e-8, 1.0, 1e8};
  double worst_ratio = 0.0;
  for (int sample = 0; sample < 300; ++sample) {
    // Tall or square M_1 (d1 >= d2), so sigma_min(M_1) = min |M_1 x|/|x| > 0.
    const int d2 = s.Dimension(1, 3), d1 = d2 + s.Dimension(0, 2);
    const Eigen::MatrixXd M1 = s.Gaussian(d1, d2) + Eigen::MatrixXd::Identity(d1, d2);
    const double sigma = SigmaMin(M1);
    if (sigma < 0.05) continue;
    const double delta = fractions[sample % 5] * sigma;
    const Eigen::MatrixXd M2 = M1 + s.Perturbation(d1, d2, delta, (sample / 5) % 2 == 1);
    const Eigen::VectorXd x = x_scales[sample % 3] * s.UnitVector(d2);
    const Eigen::VectorXd y1 = M1 * x, y2 = M2 * x;
    const double lhs = (y2 / y2.norm() - y1 / y1.norm()).norm();
    const double rhs = 2.0 * delta / (sigma - delta);
    INFO("sample " << sample << " delta/sigma " << fractions[sample % 5]);
    CHECK(WithinBound(lhs, rhs));
    if (rhs > 0.0) worst_ratio = std::max(worst_ratio, lhs / rhs);
  }
  // The sampled left side is not identically zero: the check has teeth.
  CHECK(worst_ratio > 0.01);
}

}  // namespace
}  // namespace matrix_lemmas_test
}  // namespace boundcheck::bounds
