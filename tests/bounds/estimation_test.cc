#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "bounds/estim_bound_all_time.h"
#include "tests/bounds/estimation_fixtures.h"
#include "lib/errors.h"

namespace boundcheck::bounds {
namespace estimation_test {
namespace {

using fixtures::RealisticPlant;
using fixtures::ScalarPlant;

// A quad result rounded to double, against 50-digit decimal arithmetic.
constexpr double kQuadToDoubleRelTol = 1e-15;
// Independent long-double evaluation vs the library's quad one.
constexpr double kLongDoubleRelTol = 1e-13;

// ---- An independent implementation, written from def:e and def:T_0 directly,
// for a 2x2 Gamma_sb, in long double: det(alpha Gamma^{-1}) = alpha^2 / det Gamma.
struct Independent {
  long double n, N, k, p, sigma2, trV, trW, B, D, x0, det, lmin, lmax;
  long double c = 3.0L * (3.14159265358979323846264338327950288L *
                              3.14159265358979323846264338327950288L / 6.0L -
                          1.0L);
  explicit Independent(const EstimationInputs& in)
      : n(in.n), N(in.n + in.m), k(in.k), p(in.p), sigma2(in.sigma2), trV(in.tr_Sigma_V),
        trW(in.tr_Sigma_W), B(in.norm_B), D(in.D), x0(in.norm_x0) {
    const long double g11 = in.Gamma_sb(0, 0), g12 = in.Gamma_sb(0, 1), g22 = in.Gamma_sb(1, 1);
    det = g11 * g22 - g12 * g12;
    const long double disc = std::sqrt((g11 - g22) * (g11 - g22) + 4 * g12 * g12);
    lmin = (g11 + g22 - disc) / 2;
    lmax = (g11 + g22 + disc) / 2;
  }
  long double F2(long double T) const {
    return 4 * x0 * x0 + 2 * (D * D + trV) + 4 * (B * B * (D * D + trV) + trW) * T * T + lmax;
  }
  long double LogDetPlusLogS(long double T, long double delta) const {
    const long double s = c * (T + 1) * (T + 1) / delta;
    const long double alpha = s * F2(T);
    return std::log(alpha * alpha / det) + std::log(s);
  }
  long double E(long double T, long double delta) const {
    const long double radicand =
        (n + N * std::log(10 / p) + LogDetPlusLogS(T, delta)) / (T * lmin);
    return 90 * std::sqrt(sigma2) / p * std::sqrt(radicand);
  }
  bool T0Holds(long double T, long double delta) const {
    return T >= 10 * k / (p * p) * (2 * N * std::log(10 / p) + LogDetPlusLogS(T, delta));
  }
};

// The last integer in [1, t_max] at which `holds` fails (0 if none).
template <typename Holds>
std::uint64_t LastFailure(std::uint64_t t_max, Holds holds) {
  std::uint64_t last = 0;
  for (std::uint64_t t = 1; t <= t_max; ++t) {
    if (!holds(t)) last = t;
  }
  return last;
}

TEST_CASE("EMatchesHandDerivedValuesForAScalarPlant", "[def:e]") {
  const EstimationInputs in = ScalarPlant();
  // 50-digit decimal evaluation of def:e from the exact binary inputs.
  CHECK(E(100.0, 0.05, in) == Approx(53.337042328649974).epsilon(kQuadToDoubleRelTol));
  CHECK(E(1.0, 0.05, in) == Approx(351.06454460679277).epsilon(kQuadToDoubleRelTol));
  CHECK(T0ConditionRhs(100.0, FailureProbability::FromDelta(0.05), in) ==
        Approx(2984.4171146055973).epsilon(kQuadToDoubleRelTol));
  const Independent ind(in);
  for (double T : {1.0, 7.0, 1e3, 1e6, 1e12}) {
    CHECK(E(T, 0.05, in) == Approx(static_cast<double>(ind.E(T, 0.05L))).epsilon(kLongDoubleRelTol));
  }
}

TEST_CASE("EDecreasesInTimeAndIncreasesAsDeltaShrinks", "[def:e]") {
  const EstimationInputs in = ScalarPlant();
  double previous = E(5.0, 0.05, in);
  for (double T = 6.0; T < 1e15; T *= 1.7) {
    const double current = E(T, 0.05, in);
    CHECK(current < previous);
    previous = current;
  }
  CHECK(E(1e4, 0.01, in) > E(1e4, 0.05, in));
  CHECK(E(1e4, FailureProbability::FromDelta(0.05).Halved(), in) == Approx(E(1e4, 0.025, in)).epsilon(1e-12));
}

TEST_CASE("T0IsTheLastCrossingByBruteForceOnAScalarPlant", "[def:T_0]") {
  const EstimationInputs in = ScalarPlant();
  const Independent ind(in);
  for (double delta : {0.5, 0.05, 1e-6}) {
    const std::uint64_t t0 = T0(delta, in);
    // Scan every integer of [1, 100 T_0] with the independent long-double form.
    const std::uint64_t last =
        LastFailure(100 * t0, [&](std::uint64_t T) { return ind.T0Holds(T, delta); });
    CHECK(last + 1 == t0);
    CHECK_FALSE(ind.T0Holds(t0 - 1, delta));
    CHECK(ind.T0Holds(t0, delta));
  }
  CHECK(T0(0.05, in) == 4506);
}

TEST_CASE("AccuracyBlocksAreTheLastCrossingByBruteForceWithAStride", "[def:tau_0'][def:e]") {
  EstimationInputs in = ScalarPlant();
  in.sigma2 = 1e-4;  // e smaller: the crossing at eps = 0.4 is near T = 2e4
  const Independent ind(in);
  constexpr int kStride = 3;
  const double eps = 0.4;
  const ExactCount blocks = AccuracyBlocksCount(eps, FailureProbability::FromDelta(0.05), kStride, in);
  REQUIRE(blocks.fits_uint64);
  const std::uint64_t last = LastFailure(
      100 * blocks.value, [&](std::uint64_t i) { return ind.E(kStride * i, 0.05L) <= eps; });
  CHECK(last + 1 == blocks.value);
  CHECK(E(kStride * (blocks.value - 1.0), 0.05, in) > eps);
  CHECK(E(kStride * blocks.value * 1.0, 0.05, in) <= eps);
  CHECK(blocks.approx == static_cast<double>(blocks.value));
}

TEST_CASE("CrossingsAmongTheFirstFewTimesAreFoundByDirectChecks", "[def:tau_0'][def:e]") {
  // The branch of the last-crossing search for answers below T_1 <= 5.
  const EstimationInputs in = ScalarPlant();
  const FailureProbability delta = FailureProbability::FromDelta(0.05);
  CHECK(AccuracyBlocksCount(1e4, delta, 1, in).value == 1);  // e(1) = 351 < 1e4
  for (int target = 2; target <= 6; ++target) {
    // Just above e(target): the first time with e <= eps is `target`.
    const double eps = E(target, delta, in) * (1.0 + 1e-12);
    const std::uint64_t answer = AccuracyBlocksCount(eps, delta, 1, in).value;
    CHECK(answer == static_cast<std::uint64_t>(target));
    bool holds_after = true;
    for (int T = target; T < 2000; ++T) holds_after = holds_after && E(T, delta, in) <= eps;
    CHECK(holds_after);
    CHECK(E(target - 1, delta, in) > eps);
  }
}

TEST_CASE("T0OfTheRealisticCaseIsAboutTwoMillionSteps", "[def:T_0]") {
  const EstimationInputs in = RealisticPlant();
  const FailureProbability delta = FailureProbability::FromDelta(0.05);
  // Cross-checked offline by 60-digit decimal arithmetic on the exact binary inputs
  // (condition false at T_0 - 1, true at T_0 and T_0 + 1).
  CHECK(T0(delta, in) == 2150822);
  CHECK(T0(delta.Halved(), in) == 2174214);
  // At T ~ 2e6 long double decides the condition safely (error ~1e-12, margin steps ~1).
  auto holds = [&](double T, const FailureProbability& d) {
    return T >= T0ConditionRhs(T, d, in);
  };
  CHECK_FALSE(holds(2150821.0, delta));
  CHECK(holds(2150822.0, delta));
}

TEST_CASE("AccuracyTimesBeyondTwoToThe53AreExact", "[def:tau_0'][def:e]") {
  const EstimationInputs in = RealisticPlant();
  const FailureProbability delta = FailureProbability::FromDelta(0.05);
  // eps = 6e-5: crossings near 5.6e17 > 2^53. Cross-checked offline by 60-digit
  // decimal arithmetic: the condition e <= eps fails at the value - 1 and holds at it.
  CHECK(AccuracyTime(6e-5, 0.05, in) == 560672519830947651ULL);
  const ExactCount blocks = AccuracyBlocksCount(6e-5, delta.Halved(), 2, in);
  REQUIRE(blocks.fits_uint64);
  CHECK(blocks.value == 281612541642157876ULL);
}

TEST_CASE("T0GrowsAsDeltaShrinksAndWithTheBlockLengthAndShrinksWithP", "[def:T_0]") {
  const EstimationInputs in = ScalarPlant();
  std::uint64_t previous = T0(0.9, in);
  for (double log_inv_delta = 1.0; log_inv_delta < 1e9; log_inv_delta *= 4.0) {
    const std::uint64_t current = T0(FailureProbability::FromLogInvDelta(log_inv_delta), in);
    CHECK(current >= previous);
    previous = current;
  }
  EstimationInputs longer = in;
  longer.k = 3;
  CHECK(T0(0.05, longer) > T0(0.05, in));
  EstimationInputs likelier = in;
  likelier.p = 0.9;
  CHECK(T0(0.05, likelier) < T0(0.05, in));
  EstimationInputs cheaper = in;
  cheaper.constants.c_T = 1.0;  // a milder constant profile
  CHECK(T0(0.05, cheaper) < T0(0.05, in) / 5);
}

TEST_CASE("FailureProbabilityHalvesExactlyAndRepresentsTinyDeltas",
          "[prop:estim-bound-all-time]") {
  const FailureProbability d = FailureProbability::FromDelta(0.05);
  CHECK(d.Halved().Delta() == 0.025);
  CHECK(d.Halved().LogInvDelta() == Approx(std::log(40.0)).epsilon(1e-15));
  const FailureProbability tiny = FailureProbability::FromLogInvDelta(1e11);  // log10 delta ~ -4e10
  CHECK(tiny.Delta() == 0.0);
  CHECK(tiny.LogInvDelta() == 1e11);
  CHECK(tiny.Halved().LogInvDelta() == Approx(1e11 + std::log(2.0)).epsilon(1e-15));
  // The same delta given either way yields the same integer.
  const EstimationInputs in = ScalarPlant();
  CHECK(T0(FailureProbability::FromLogInvDelta(-std::log(0.25)), in) == T0(0.25, in));
}

TEST_CASE("RejectsInvalidEstimationInputsWithMessagesQuotingTheValue", "[def:T_0][def:e]") {
  EstimationInputs in = ScalarPlant();
  in.p = 1.5;
  try {
    T0(0.05, in);
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == "T0: p is 1.5, but must be in (0, 1] (def:T_0)");
  }
  try {
    FailureProbability::FromDelta(1.0);
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) ==
          "FailureProbability: delta is 1, but must be in (0, 1) (prop:estim-bound-all-time)");
  }
  in = ScalarPlant();
  in.Gamma_sb(0, 1) = 0.3;  // not symmetric
  CHECK_THROWS_AS(E(10.0, 0.05, in), InputError);
  in = ScalarPlant();
  in.Gamma_sb << 0.1, 0.2, 0.2, 0.1;  // indefinite
  CHECK_THROWS_AS(E(10.0, 0.05, in), InputError);
  in = ScalarPlant();
  in.Gamma_sb = Eigen::MatrixXd::Identity(3, 3);  // wrong size
  CHECK_THROWS_AS(T0(0.05, in), InputError);
  in = ScalarPlant();
  in.constants.c_p = 0.1;  // c_p < p would make ln(c_p/p) < 0
  CHECK_THROWS_AS(T0(0.05, in), InputError);
  CHECK_THROWS_AS(E(0.5, 0.05, ScalarPlant()), InputError);
  CHECK_THROWS_AS(AccuracyBlocksCount(0.0, FailureProbability::FromDelta(0.05), 1, ScalarPlant()),
                  InputError);
}

TEST_CASE("VeryLongAccuracyTimesAreReportedApproximatelyNotWrapped", "[def:tau_0']") {
  const EstimationInputs in = RealisticPlant();
  // eps = 1e-8: the crossing is ~2e25 > 2^64.
  const ExactCount blocks = AccuracyBlocksCount(1e-8, FailureProbability::FromDelta(0.05), 1, in);
  CHECK_FALSE(blocks.fits_uint64);
  CHECK(blocks.approx > 1e25);
  CHECK_THROWS_AS(AccuracyTime(1e-8, 0.05, in), NumericalError);
  // The approximation is the real crossing: e is <= eps just above it and > eps just below.
  CHECK(E(blocks.approx * (1 + 1e-12), 0.05, in) <= 1e-8);
  CHECK(E(blocks.approx * (1 - 1e-12), 0.05, in) > 1e-8);
}

// ---- The double fast path of T0Count / AccuracyBlocksCount against the quad path.

// splitmix64: a fixed stream of test inputs (no std distributions).
struct TestStream {
  std::uint64_t state;
  double Uniform() {  // in [0, 1)
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1p-53;
  }
  double LogUniform(double lo, double hi) {
    return std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * Uniform());
  }
};

// Both paths give the same count, or both throw NumericalError.
template <typename Fast, typename Quad>
void CheckSameCount(const Fast& fast, const Quad& quad) {
  bool fast_threw = false, quad_threw = false;
  ExactCount f, q;
  try {
    f = fast();
  } catch (const NumericalError&) {
    fast_threw = true;
  }
  try {
    q = quad();
  } catch (const NumericalError&) {
    quad_threw = true;
  }
  REQUIRE(fast_threw == quad_threw);
  if (fast_threw) return;
  CHECK(f.fits_uint64 == q.fits_uint64);
  CHECK(f.value == q.value);
  // Bit for bit, also the approximation (the same double or both NaN-free equal).
  CHECK(std::memcmp(&f.approx, &q.approx, sizeof(double)) == 0);
}

TEST_CASE("TheDoubleFastPathGivesTheQuadCountsBitForBit", "[def:T_0][def:tau_0']") {
  TestStream rng{12345};
  // Crossings from T ~ 1 to beyond 2^80: the fast path, its quad fallback near the
  // answer (T ~ 1e13..4e15, where the double tolerance exceeds the margin steps), and
  // the quad path from the start (beyond 2^52).
  for (int trial = 0; trial < 400; ++trial) {
    EstimationInputs in;
    in.n = 1 + static_cast<int>(rng.Uniform() * 6);
    in.m = 1 + static_cast<int>(rng.Uniform() * 3);
    if (trial % 10 == 0) in.n = 40 + static_cast<int>(rng.Uniform() * 20);
    const int N = in.n + in.m;
    in.k = 1 + static_cast<int>(rng.Uniform() * 8);
    in.p = rng.LogUniform(1e-4, 1.0);
    const double gx = rng.LogUniform(1e-4, 10.0), gu = rng.LogUniform(1e-4, 10.0);
    in.Gamma_sb = Eigen::MatrixXd::Zero(N, N);
    in.Gamma_sb.diagonal().head(in.n).setConstant(gx * gx);
    in.Gamma_sb.diagonal().tail(in.m).setConstant(gu * gu);
    if (trial % 7 == 0) {  // a full symmetric positive definite matrix
      Eigen::MatrixXd L = Eigen::MatrixXd::Zero(N, N);
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j <= i; ++j) L(i, j) = rng.Uniform() - 0.5;
        L(i, i) += 1.0;
      }
      in.Gamma_sb = L * L.transpose();
    }
    in.sigma2 = rng.LogUniform(1e-4, 10.0);
    in.tr_Sigma_V = rng.LogUniform(1e-4, 1.0);
    in.tr_Sigma_W = trial % 5 == 0 ? 0.0 : rng.LogUniform(1e-4, 100.0);
    in.norm_B = trial % 11 == 0 ? 0.0 : rng.LogUniform(1e-3, 10.0);
    in.D = rng.LogUniform(1e-2, 10.0);
    in.norm_x0 = trial % 3 == 0 ? 0.0 : rng.LogUniform(1e-3, 100.0);
    const FailureProbability delta =
        trial % 13 == 0 ? FailureProbability::FromLogInvDelta(rng.LogUniform(1.0, 1e6))
                        : FailureProbability::FromDelta(rng.LogUniform(1e-12, 0.5));
    const FailureProbability d = trial % 2 == 0 ? delta : delta.Halved();
    CheckSameCount([&] { return T0Count(d, in); }, [&] { return detail::T0CountQuad(d, in); });
    const double eps = rng.LogUniform(1e-12, 10.0);
    const int stride = 1 + static_cast<int>(rng.Uniform() * 4);
    CheckSameCount([&] { return AccuracyBlocksCount(eps, d, stride, in); },
                   [&] { return detail::AccuracyBlocksCountQuad(eps, d, stride, in); });
  }
}

TEST_CASE("TheFastPathGivesTheCrossCheckedCountsOfTheRealisticCase", "[def:T_0][def:tau_0']") {
  const EstimationInputs in = RealisticPlant();
  const FailureProbability delta = FailureProbability::FromDelta(0.05);
  // The values cross-checked by 60-digit decimal arithmetic above, on both paths.
  CHECK(detail::T0CountQuad(delta, in).value == 2150822);
  CHECK(T0Count(delta, in).value == 2150822);
  CHECK(detail::AccuracyBlocksCountQuad(6e-5, delta.Halved(), 2, in).value ==
        281612541642157876ULL);
  // A crossing near 1.4e17, inside the fast range, where the long double tolerance (~1)
  // exceeds the margin steps near the answer: those decisions fall back to quad.
  const std::uint64_t before = detail::QuadFallbackDecisions();
  CheckSameCount([&] { return AccuracyBlocksCount(1.2e-4, delta, 1, in); },
                 [&] { return detail::AccuracyBlocksCountQuad(1.2e-4, delta, 1, in); });
  CHECK(AccuracyBlocksCount(1.2e-4, delta, 1, in).approx > 1e17);
  CHECK(detail::QuadFallbackDecisions() > before);
  // Beyond 2^64 (to 2^78 the fast path bisects with 128-bit integers in long double).
  CheckSameCount([&] { return AccuracyBlocksCount(1.5e-6, delta, 1, in); },
                 [&] { return detail::AccuracyBlocksCountQuad(1.5e-6, delta, 1, in); });
  CHECK(AccuracyBlocksCount(1.5e-6, delta, 1, in).approx > 1e20);
}

}  // namespace
}  // namespace estimation_test
}  // namespace boundcheck::bounds
