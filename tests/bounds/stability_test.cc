#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "bounds/stability.h"
#include "lib/errors.h"
#include "lib/numerics.h"
#include "tests/bounds/estimation_fixtures.h"

namespace boundcheck::bounds {
namespace stability_test {
namespace {

using fixtures::RealisticPlant;
using fixtures::ScalarPlant;

// Sums and products of a few doubles: agreement to a few ulps.
constexpr double kRoundingRelTol = 1e-14;

// The drift numbers of RealisticPlant (tests/bounds/estimation_fixtures.h):
// ||R_*||, ||R_*^dagger|| from the singular values of
// R_2(A, B) = [0.5 0.2828; 0 -0.2828]; M_Vbar by a 2000^2 midpoint rule over
// Uniform([-0.4, 0.4]^2); M_Wbar = ln of the Rayleigh MGF at 1 for
// Wbar ~ N(0, 0.0164 I) (ERRATA E1). M_q = 1000 and m_q = 0.01 are
// placeholders (lemma:control-error-simplified is computed elsewhere).
// Assumption 4 (assump:large-sat-level) margin 0.196, EpsilonMax = 1.587e-4.
DriftInputs RealisticDrift() {
  return DriftInputs{0.5944814722062903, 4.2036188028682995, 1000.0, 0.01, 2.08,
                     0.13452403721319361, 0.16408460509302608, {}};
}

constexpr double kRealisticEps = 6e-5;
constexpr int kRealisticKappa = 2;

// A small n = 2, m = 1 plant with a diagonal Gamma_sb, for brute force with kappa = 2.
EstimationInputs SmallPlant() {
  return {.n = 2,
          .m = 1,
          .k = 1,
          .p = 0.5,
          .Gamma_sb = Eigen::MatrixXd(Eigen::Vector3d(0.2, 0.1, 0.15).asDiagonal()),
          .sigma2 = 1e-4,
          .tr_Sigma_V = 0.03,
          .tr_Sigma_W = 0.02,
          .norm_B = 0.5,
          .D = 1.0,
          .norm_x0 = 1.0,
          .constants = {},
          .hooks = {}};
}

// def:e and def:T_0 written out independently in long double for a diagonal Gamma_sb.
struct Independent {
  explicit Independent(const EstimationInputs& in) : in_(in) {
    const int N = in.n + in.m;
    lmin_ = lmax_ = in.Gamma_sb(0, 0);
    for (int i = 0; i < N; ++i) {
      const long double g = in.Gamma_sb(i, i);
      log_det_ += std::log(g);
      lmin_ = std::min(lmin_, g);
      lmax_ = std::max(lmax_, g);
    }
  }
  long double Bracket(long double T, long double delta) const {
    const long double N = in_.n + in_.m, D2 = (long double)in_.D * in_.D;
    const long double pi = 3.14159265358979323846264338327950288L;
    const long double s = 3 * (pi * pi / 6 - 1) * (T + 1) * (T + 1) / delta;
    const long double f2 = 4.0L * in_.norm_x0 * in_.norm_x0 + 2 * (D2 + in_.tr_Sigma_V) +
                           4 * ((long double)in_.norm_B * in_.norm_B * (D2 + in_.tr_Sigma_V) +
                                in_.tr_Sigma_W) * T * T + lmax_;
    return N * std::log(s * f2) - log_det_ + std::log(s);  // ln det(s f2 Gamma^-1) + ln s
  }
  bool T0Holds(long double T, long double delta) const {
    const long double N = in_.n + in_.m, p = in_.p;
    return T >= 10 * in_.k / (p * p) * (2 * N * std::log(10 / p) + Bracket(T, delta));
  }
  bool Accurate(long double T, long double delta, long double eps) const {
    const long double N = in_.n + in_.m, p = in_.p;
    const long double e2 = 8100 * (long double)in_.sigma2 / (p * p) *
                           (in_.n + N * std::log(10 / p) + Bracket(T, delta)) / (T * lmin_);
    return e2 <= eps * eps;
  }
  EstimationInputs in_;
  long double log_det_ = 0, lmin_ = 0, lmax_ = 0;
};

TEST_CASE("Tau0PrimeMatchesABruteForceScanOfItsDefinition", "[def:tau_0']") {
  const EstimationInputs in = SmallPlant();
  const Independent ind(in);
  const long double delta = 0.05L;
  // Brute-force T_0: the last failure of the def:T_0 condition, scanning far past it.
  const std::uint64_t t0 = T0(0.05, in);
  constexpr std::uint64_t kScanFactor = 100;
  std::uint64_t last_fail = 0;
  for (std::uint64_t T = 1; T <= kScanFactor * t0; ++T) {
    if (!ind.T0Holds(T, delta)) last_fail = T;
  }
  REQUIRE(last_fail + 1 == t0);
  for (double eps : {0.3, 1.0}) {  // accuracy binds at 0.3, the burn-in at 1.0
    const std::uint64_t tau0 = Tau0Prime(eps, 0.05, 2, in);
    // def:tau_0' literally: the least tau >= 1 with 2 tau >= T_0 and e(2i) <= eps
    // for all i >= tau (all i up to 100 tau_0' scanned; nothing crosses later).
    const std::uint64_t i_max = kScanFactor * tau0;
    std::vector<bool> good_from(i_max + 2, true);  // good_from[i]: e(2j) <= eps for j in [i, i_max]
    for (std::uint64_t i = i_max; i >= 1; --i) {
      good_from[i] = good_from[i + 1] && ind.Accurate(2.0L * i, delta, eps);
    }
    std::uint64_t brute = 0;
    for (std::uint64_t tau = 1; tau <= i_max; ++tau) {
      if (2 * tau >= last_fail + 1 && good_from[tau]) {
        brute = tau;
        break;
      }
    }
    CHECK(tau0 == brute);
  }
  CHECK(Tau0Prime(1.0, 0.05, 2, in) == (t0 + 1) / 2);  // the burn-in binds
  CHECK(Tau0Prime(0.3, 0.05, 2, in) > (t0 + 1) / 2);   // the accuracy binds
}

TEST_CASE("Tau0PrimeIsAtLeastTheBurnInInBlocks", "[def:tau_0']") {
  const EstimationInputs in = RealisticPlant();
  for (double delta : {0.5, 0.05, 1e-4}) {
    const std::uint64_t t0 = T0(delta, in);
    for (double eps : {1e-1, 1e-2, 1e-3, 1e-4}) {
      const std::uint64_t tau0 = Tau0Prime(eps, delta, kRealisticKappa, in);
      CHECK(tau0 >= (t0 + kRealisticKappa - 1) / kRealisticKappa);
      CHECK(tau0 >= 1);
    }
  }
  // Larger eps is reached earlier.
  CHECK(Tau0Prime(1e-4, 0.05, 2, in) < Tau0Prime(5e-5, 0.05, 2, in));
}

TEST_CASE("Tau0PrimeAndLogKOfTheRealisticCase", "[def:tau_0'][theorem:stability-bound-all-epsilon]") {
  const EstimationInputs in = RealisticPlant();
  const DriftInputs drift = RealisticDrift();
  // The accuracy condition binds: T_0(delta/2) = 2174214 steps, but the
  // accuracy blocks (exact, estimation_test.cc) are 2.8e17.
  const std::uint64_t tau0 = Tau0PrimeAtHalfDelta(kRealisticEps, 0.05, kRealisticKappa, in);
  CHECK(tau0 == 281612541642157876ULL);
  CHECK(Tau0Prime(kRealisticEps, FailureProbability::FromDelta(0.025), kRealisticKappa, in) ==
        tau0);
  // ln K = |x0| + tau_0' (||R|| D + M_Vbar + M_Wbar - ln lambda(eps)) (E6).
  const double per_block = WorstCaseGrowthExponent(drift) - LogLambda(drift, kRealisticEps);
  const double log_K = LogKAtHalfDelta(kRealisticEps, 0.05, kRealisticKappa, std::sqrt(2.0),
                                       drift, in);
  CHECK(log_K == Approx(std::sqrt(2.0) + static_cast<double>(tau0) * per_block)
                     .epsilon(kRoundingRelTol));
  CHECK(log_K == Approx(4.6667195080407981e17).epsilon(kRoundingRelTol));
  CHECK(LogK(kRealisticEps, 0.05, kRealisticKappa, std::sqrt(2.0), drift, in) < log_K);
}

TEST_CASE("Tau0PrimeBeyondTwoToThe64IsReportedNotWrapped", "[def:tau_0']") {
  const EstimationInputs in = RealisticPlant();
  const ExactCount count =
      Tau0PrimeCount(1e-8, FailureProbability::FromDelta(0.05), kRealisticKappa, in);
  CHECK_FALSE(count.fits_uint64);
  CHECK(count.approx > 1e24);
  CHECK_THROWS_AS(Tau0Prime(1e-8, 0.05, kRealisticKappa, in), NumericalError);
  // ln K still computes (ERRATA, findings: ln K of the order of tau_0').
  const DriftInputs drift = RealisticDrift();
  const double log_K =
      LogK(1e-8, 0.05, kRealisticKappa, std::sqrt(2.0), drift, in);
  CHECK(std::isfinite(log_K));
  CHECK(log_K > count.approx);
}

TEST_CASE("TheoremBoundFromPartsMatchesHandValues",
          "[eqn:cor-stability-bound-all-epsilon-main-bound]") {
  // ln 40 + ln(e^{5 - 0.5 * 10} + e^1) = ln 40 + ln(1 + e).
  CHECK(LogTheoremBoundFromParts(10.0, std::log(40.0), 5.0, -0.5, 1.0) ==
        Approx(std::log(40.0) + std::log(1.0 + std::exp(1.0))).epsilon(kRoundingRelTol));
  CHECK(LogSumExp(1000.0, 1000.0) == Approx(1000.0 + std::log(2.0)).epsilon(kRoundingRelTol));
  CHECK(LogSumExp(-std::numeric_limits<double>::infinity(), 3.0) == 3.0);
}

TEST_CASE("TheoremBoundDoesNotOverflowAtHugeTauAndHugeLogK",
          "[eqn:cor-stability-bound-all-epsilon-main-bound]") {
  const double log_2_over_delta = std::log(40.0);
  // ln K = 1e300 at tau = 1e30: K lambda^tau = e^{1e300 - 5e29} still dominates.
  const double huge = LogTheoremBoundFromParts(1e30, log_2_over_delta, 1e300, -0.5, 2.0);
  CHECK(std::isfinite(huge));
  CHECK(huge == Approx(1e300).epsilon(kRoundingRelTol));
  // ln K = 1e17 at tau = 1e30: K lambda^tau underflows; the bound is its limit.
  CHECK(LogTheoremBoundFromParts(1e30, log_2_over_delta, 1e17, -0.5, 2.0) ==
        log_2_over_delta + 2.0);
  // The realistic case at tau = 1e30 and 0.
  const StabilityBoundParts parts =
      TheoremBoundParts(kRealisticEps, FailureProbability::FromDelta(0.05), kRealisticKappa,
                        RealisticDrift(), RealisticPlant());
  CHECK(parts.At(1e30) == Approx(parts.Limit()).epsilon(kRoundingRelTol));
  CHECK(std::isfinite(parts.Sup()));
}

TEST_CASE("TheoremBoundDecreasesInTauFromItsSupremumToItsLimit",
          "[theorem:stability-bound-all-epsilon]") {
  const DriftInputs drift = RealisticDrift();
  const StabilityBoundParts parts = TheoremBoundParts(
      kRealisticEps, FailureProbability::FromDelta(0.05), kRealisticKappa, drift, RealisticPlant());
  CHECK(parts.Sup() == parts.At(0.0));
  CHECK(parts.Sup() == Approx(parts.log_2_over_delta + parts.log_K).epsilon(kRoundingRelTol));
  double previous = parts.Sup();
  for (double tau = 1.0; tau < 1e25; tau *= 3.0) {
    const double current = parts.At(tau);
    CHECK(current <= previous);
    CHECK(current >= parts.Limit());
    previous = current;
  }
  CHECK(parts.Limit() == Approx(BoundLimit(kRealisticEps, 0.05, drift)).epsilon(kRoundingRelTol));
  // The limit is modest (ERRATA, findings: ~5-7) although the bound is vacuous for tau < 1e17.
  CHECK(parts.Limit() > 5.0);
  CHECK(parts.Limit() < 7.0);
  CHECK(LogTheoremBound(1e6, kRealisticEps, 0.05, kRealisticKappa, drift, RealisticPlant()) > 1e17);
}

TEST_CASE("PrintedLemmaBoundFailsForTinyDeltaButTheCorrectedOneHolds",
          "[lemma:bound-time-stable]") {
  // ERRATA E5 negative control: with f_4, f_5 instead of 2 f_4, 2 f_5 the
  // conclusion tau_0' <= L2 + L1 ln(1/delta) fails once ln(1/delta) is large.
  const EstimationInputs in = ScalarPlant();
  const double eps = 0.5;
  const FailureProbability practical = FailureProbability::FromDelta(0.05);
  CHECK(CheckBoundTimeStable(eps, practical, 1, in, ErrataForm::kPrinted).holds);
  CHECK(CheckBoundTimeStable(eps, practical, 1, in, ErrataForm::kCorrected).holds);
  // ln(1/delta) = 2^20 (log10 delta ~ -4.6e5) for this plant.
  const FailureProbability tiny = FailureProbability::FromLogInvDelta(1048576.0);
  const BoundTimeStableCheck printed = CheckBoundTimeStable(eps, tiny, 1, in, ErrataForm::kPrinted);
  const BoundTimeStableCheck corrected =
      CheckBoundTimeStable(eps, tiny, 1, in, ErrataForm::kCorrected);
  CHECK_FALSE(printed.holds);
  CHECK(printed.tau0_prime.approx > printed.bound);
  CHECK(corrected.holds);
  // The printed T_0 step (eqn:lemma-bound-time-stable-16) fails much earlier.
  const double L = 1024.0;
  const std::uint64_t t0 = T0(FailureProbability::FromLogInvDelta(L), in);
  CHECK(static_cast<double>(t0) >
        BoundTimeStableConstants(eps, 1, in, ErrataForm::kPrinted).T0Bound(L));
  CHECK(static_cast<double>(t0) <=
        BoundTimeStableConstants(eps, 1, in, ErrataForm::kCorrected).T0Bound(L));
}

TEST_CASE("CorrectedLemmaBoundHoldsOverASweepOfDelta", "[lemma:bound-time-stable]") {
  for (const EstimationInputs& in : {ScalarPlant(), SmallPlant()}) {
    for (double eps : {0.05, 0.5, 5.0}) {
      const int kappa = in.n;
      const BoundTimeConstants c = BoundTimeStableConstants(eps, kappa, in);
      for (double L = 1.0 / 16.0; L < 1e13; L *= 8.0) {
        const FailureProbability delta = FailureProbability::FromLogInvDelta(L);
        const BoundTimeStableCheck check = CheckBoundTimeStable(eps, delta, kappa, in);
        CHECK(check.holds);
        // The F3 ceiling chain is tighter and still an upper bound.
        const ExactCount tau0 = check.tau0_prime;
        CHECK(tau0.approx <= c.Tau0PrimeChainBound(L));
        CHECK(c.Tau0PrimeChainBound(L) <= c.Tau0PrimeBound(L));
        CHECK(static_cast<double>(T0Count(delta, in).approx) <= c.T0Bound(L));
        CHECK(AccuracyBlocksCount(eps, delta, 1, in).approx <= c.AccuracyTimeBound(L));
      }
    }
  }
  // The realistic case, at its eps.
  const EstimationInputs in = RealisticPlant();
  for (double delta : {0.5, 0.05, 1e-6, 1e-30}) {
    CHECK(CheckBoundTimeStable(kRealisticEps, FailureProbability::FromDelta(delta),
                               kRealisticKappa, in)
              .holds);
  }
}

TEST_CASE("CorrectedL4AddsTheLogDetOfGammaInverse", "[lemma:bound-time-stable]") {
  // ERRATA F2: with det Gamma_sb < 1 the printed L4 is too small by max(K1, Ke) ln det Gamma^{-1}.
  const EstimationInputs in = ScalarPlant();
  const BoundTimeConstants printed = BoundTimeStableConstants(0.5, 1, in, ErrataForm::kPrinted);
  const BoundTimeConstants corrected = BoundTimeStableConstants(0.5, 1, in, ErrataForm::kCorrected);
  CHECK(corrected.log_det_Gamma_inv == Approx(-std::log(0.0175)).epsilon(kRoundingRelTol));
  CHECK(corrected.L4 - printed.L4 ==
        Approx(std::max(corrected.K1, corrected.Ke) * corrected.log_det_Gamma_inv)
            .epsilon(kRoundingRelTol));
  // E5: the corrected L1 is twice the printed one; K's agree.
  CHECK(corrected.L1 == Approx(2.0 * printed.L1).epsilon(kRoundingRelTol));
  CHECK(corrected.K6 == printed.K6);
  // Hand values: K1 = 10/0.25 = 40, K3 = 40 * 10, K2 = 4 ln 20, K5 = 1 + 2 ln 20.
  CHECK(corrected.K1 == Approx(40.0).epsilon(kRoundingRelTol));
  CHECK(corrected.K3 == Approx(400.0).epsilon(kRoundingRelTol));
  CHECK(corrected.K2 == Approx(4.0 * std::log(20.0)).epsilon(kRoundingRelTol));
  CHECK(corrected.K5 == Approx(1.0 + 2.0 * std::log(20.0)).epsilon(kRoundingRelTol));
}

TEST_CASE("SimplifiedBoundDominatesLogKAtHalfDelta", "[theorem:simplified-bound-v3]") {
  const EstimationInputs in = RealisticPlant();
  const DriftInputs drift = RealisticDrift();
  const SimplifiedBoundConstants s = SimplifiedBound(kRealisticEps, kRealisticKappa, drift, in);
  CHECK(s.N1 > 0.0);
  CHECK(s.log_N3 == Approx(LogN3(drift, kRealisticEps)).epsilon(kRoundingRelTol));
  for (double delta : {0.5, 0.05, 1e-3, 1e-9}) {
    const FailureProbability d = FailureProbability::FromDelta(delta);
    const double log_K =
        LogK(kRealisticEps, d.Halved(), kRealisticKappa, in.norm_x0, drift, in);
    CHECK(log_K <= s.log_N2 + s.N1 * d.Halved().LogInvDelta());
    const StabilityBoundParts parts = TheoremBoundParts(kRealisticEps, d, kRealisticKappa, drift, in);
    for (double tau : {0.0, 1e17, 1e19}) CHECK(parts.At(tau) <= s.LogBound(tau, d));
  }
}

TEST_CASE("EpsilonMinimisingBoundAtBeatsEverySampledEpsilon", "[theorem:stability-bound-all-epsilon]") {
  const EstimationInputs in = RealisticPlant();
  const DriftInputs drift = RealisticDrift();
  const double eps_max = EpsilonMax(drift);
  const double tau = 1e20;  // late enough that the limit term competes
  const double best = EpsilonMinimisingBoundAt(tau, 0.05, kRealisticKappa, drift, in);
  REQUIRE(best > 0.0);
  REQUIRE(best < eps_max);
  const double f_best = LogTheoremBound(tau, best, 0.05, kRealisticKappa, drift, in);
  // Brent's tolerance (~1e-9 in logit eps) on a smooth-looking objective.
  constexpr double kMinimiserSlack = 1e-9;
  for (int i = 1; i < 30; ++i) {
    const double eps = eps_max * std::pow(10.0, -6.0 * i / 30.0);
    CHECK(f_best <= LogTheoremBound(tau, eps, 0.05, kRealisticKappa, drift, in) + kMinimiserSlack);
  }
  // At tau = 0 (the supremum) ln K decreases in eps: the minimiser is at EpsilonMax.
  const double sup_best = EpsilonMinimisingSupBound(0.05, kRealisticKappa, drift, in);
  CHECK(sup_best == Approx(eps_max).epsilon(1e-9));
  CHECK(LogTheoremBound(0.0, sup_best, 0.05, kRealisticKappa, drift, in) <
        LogTheoremBound(0.0, 0.5 * eps_max, 0.05, kRealisticKappa, drift, in));
}

TEST_CASE("RejectsInconsistentOrInadmissibleStabilityInputs",
          "[theorem:stability-bound-all-epsilon]") {
  const EstimationInputs in = RealisticPlant();
  DriftInputs drift = RealisticDrift();
  try {
    Tau0Prime(1e-3, 0.05, 3, in);
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == "Tau0Prime: kappa is 3, but must be in [1, n] = [1, 2] (def:tau_0')");
  }
  CHECK_THROWS_AS(LogK(1e-3, 0.05, 2, 1.0, drift, in), InputError);  // norm_x0 mismatch
  DriftInputs other_D = drift;
  other_D.D = 2.0;
  CHECK_THROWS_AS(LogK(1e-3, 0.05, 2, in.norm_x0, other_D, in), InputError);
  CHECK_THROWS_AS(LogTheoremBound(0.0, 2e-4, 0.05, 2, drift, in), InputError);  // eps > EpsilonMax
  CHECK_THROWS_AS(LogTheoremBound(-1.0, 1e-4, 0.05, 2, drift, in), InputError);
  drift.D = 1.0;  // Assumption 4 fails: 1/4.2 - 0.30 < 0
  EstimationInputs weak = in;
  weak.D = 1.0;
  CHECK(EpsilonMax(drift) < 0.0);
  CHECK_THROWS_AS(EpsilonMinimisingSupBound(0.05, 2, drift, weak), InputError);
}

}  // namespace
}  // namespace stability_test
}  // namespace boundcheck::bounds
