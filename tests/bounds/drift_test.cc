#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "bounds/drift.h"
#include "lib/errors.h"

namespace boundcheck::bounds {
namespace drift_test {
namespace {

// Closed-form expressions of a few doubles: agreement to a few ulps.
constexpr double kRoundingRelTol = 1e-14;

// ||R|| = 2, ||R^dagger|| = 4, M_q = 3, m_q = 0.1, D = 8, M_Vbar = 0.25, M_Wbar = 0.5:
// margin = 8/4 - 0.75 = 1.25, ||R|| M_q D = 48.
DriftInputs HandInputs() { return DriftInputs{2.0, 4.0, 3.0, 0.1, 8.0, 0.25, 0.5, {}}; }

TEST_CASE("LogLambdaAndLogBetaMatchHandDerivedValues", "[def:lambda][def:beta]") {
  const DriftInputs in = HandInputs();
  // 48 * 0.01 - 1.25 = -0.77 and 48 * 0.01 + 0.75 = 1.23.
  CHECK(LogLambda(in, 0.01) == Approx(-0.77).epsilon(kRoundingRelTol));
  CHECK(LogBeta(in, 0.01) == Approx(1.23).epsilon(kRoundingRelTol));
  CHECK(Lambda(in, 0.01) == Approx(std::exp(-0.77)).epsilon(kRoundingRelTol));
  CHECK(Beta(in, 0.01) == Approx(std::exp(1.23)).epsilon(kRoundingRelTol));
  // beta / lambda = exp(D / ||R^dagger||) for every eps.
  CHECK(LogBeta(in, 0.07) - LogLambda(in, 0.07) == Approx(2.0).epsilon(kRoundingRelTol));
}

TEST_CASE("EpsilonMaxIsTheSmallerOfMqAndTheUnitLambdaPoint",
          "[theorem:stability-bound-all-epsilon][assump:large-sat-level]") {
  DriftInputs in = HandInputs();
  CHECK(LargeSatLevelMargin(in) == Approx(1.25).epsilon(kRoundingRelTol));
  // 1.25 / 48 = 0.0260416... < m_q = 0.1.
  CHECK(EpsilonMax(in) == Approx(0.026041666666666667).epsilon(kRoundingRelTol));
  CHECK(std::abs(LogLambda(in, EpsilonMax(in))) < 1e-15);  // lambda(EpsilonMax) = 1
  in.m_q = 0.01;
  CHECK(EpsilonMax(in) == 0.01);
  CHECK(LogLambda(in, 0.01) < 0.0);
}

TEST_CASE("LambdaIncreasesInEpsilonAndIsBelowOneOnTheAdmissibleInterval", "[def:lambda]") {
  const DriftInputs in = HandInputs();
  const double eps_max = EpsilonMax(in);
  double previous = LogLambda(in, 0.0);
  for (int i = 1; i < 100; ++i) {
    const double eps = eps_max * i / 100.0;
    const double current = LogLambda(in, eps);
    CHECK(current > previous);
    CHECK(Lambda(in, eps) < 1.0);
    CHECK(Beta(in, eps) > 1.0);
    previous = current;
  }
}

TEST_CASE("LogN3MatchesHandDerivedValue", "[theorem:simplified-bound-v3]") {
  // 1.23 - ln(1 - e^{-0.77}) = 1.85178152054449... (50-digit decimal arithmetic).
  CHECK(LogN3(HandInputs(), 0.01) == Approx(1.8517815205444910).epsilon(kRoundingRelTol));
}

TEST_CASE("LogN3StaysAccurateWhenLambdaIsCloseToOne", "[theorem:simplified-bound-v3]") {
  const DriftInputs in = HandInputs();
  // At ln lambda = ll ~ -1e-10: 1 - lambda = |ll| (1 - |ll|/2 + O(ll^2)), so
  // ln N3 = ln beta - ln|ll| + |ll|/2 up to 1e-21. The naive log(1 - exp(ll))
  // would be off by ~1e-6 / 23 relative (exp(ll) rounds at 1e-16 of 1).
  const double eps = (1.25 - 1e-10) / 48.0;
  const double ll = LogLambda(in, eps);
  REQUIRE(ll < -5e-11);
  REQUIRE(ll > -2e-10);
  const double expected = LogBeta(in, eps) - std::log(-ll) + 0.5 * (-ll);
  CHECK(LogN3(in, eps) == Approx(expected).epsilon(kRoundingRelTol));
  // ... and when lambda is tiny, N3 -> beta.
  DriftInputs strong = in;
  strong.D = 400.0;  // margin = 99.25
  CHECK(LogN3(strong, 0.0) == Approx(LogBeta(strong, 0.0)).epsilon(kRoundingRelTol));
}

TEST_CASE("RejectsEpsilonOutsideTheLemmaRange", "[def:lambda]") {
  const DriftInputs in = HandInputs();
  try {
    LogLambda(in, 0.2);
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == "LogLambda: epsilon is 0.2, but must be in [0, 0.1] (def:lambda)");
  }
  CHECK_THROWS_AS(LogBeta(in, -1e-3), InputError);
  CHECK_THROWS_AS(LogN3(in, 0.05), InputError);  // lambda(0.05) > 1
}

TEST_CASE("ReportsAFailedAssumption4AsANonPositiveEpsilonMax", "[assump:large-sat-level]") {
  // The paper's Section 5 plants with U_max = 1 fail Assumption 4 (ERRATA, findings).
  DriftInputs in = HandInputs();
  in.D = 2.0;  // 2/4 - 0.75 = -0.25
  CHECK(LargeSatLevelMargin(in) == Approx(-0.25).epsilon(kRoundingRelTol));
  CHECK(EpsilonMax(in) < 0.0);
  CHECK(LogLambda(in, 0.0) > 0.0);
  CHECK_THROWS_AS(LogN3(in, 0.0), InputError);
}

TEST_CASE("RejectsInvalidDriftInputs", "[lemma:stability-deterministic-param]") {
  DriftInputs in = HandInputs();
  in.norm_R_pinv = 0.0;
  try {
    EpsilonMax(in);
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) ==
          "EpsilonMax: norm_R_pinv is 0, but must be finite and > 0 "
          "(lemma:stability-deterministic-param)");
  }
  in = HandInputs();
  in.M_Wbar = -0.1;
  CHECK_THROWS_AS(LargeSatLevelMargin(in), InputError);
}

}  // namespace
}  // namespace drift_test
}  // namespace boundcheck::bounds
