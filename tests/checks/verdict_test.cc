// The one verdict rule (checks/verdict.h), and that every claim kind and Holm use it:
// a tie (p exactly alpha) PASSes and does not FAIL, per check and after Holm.
#include "checks/verdict.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "checks/check.h"
#include "lib/stats.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck::checks {
namespace verdict_test {
namespace {

constexpr double kAlpha = 0.05;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

CheckResult Statistical(Verdict verdict, double p_fail, double p_pass) {
  return testing::StatisticalResult("test:tie", verdict, p_fail, p_pass);
}

TEST_CASE("VerdictOfIsOneRuleWithTiesGoingToTheClaim", "[checks][verdict]") {
  CHECK(VerdictOf(true, 1.0, kAlpha, kAlpha) == Verdict::kPass);          // p_pass == alpha
  CHECK(VerdictOf(true, kAlpha, 1.0, kAlpha) == Verdict::kInconclusive);  // p_fail == alpha
  CHECK(VerdictOf(true, std::nextafter(kAlpha, 0.0), 1.0, kAlpha) == Verdict::kFail);
  CHECK(VerdictOf(true, 1.0, std::nextafter(kAlpha, 1.0), kAlpha) == Verdict::kInconclusive);
  CHECK(VerdictOf(false, 0.0, 1.0, kAlpha) == Verdict::kNotApplicable);
  CHECK(VerdictOf(true, kNaN, kNaN, kAlpha) == Verdict::kInconclusive);
  // PASS is decided before FAIL (only reachable when both p-values are small).
  CHECK(VerdictOf(true, 0.01, 0.01, kAlpha) == Verdict::kPass);
  CHECK(PassDecided(kAlpha, kAlpha));
  CHECK_FALSE(FailDecided(kAlpha, kAlpha));
  // Deterministic claims: FAIL iff a violation, INCONCLUSIVE iff undecided points.
  CHECK(DeterministicVerdictOf(1) == Verdict::kFail);
  CHECK(DeterministicVerdictOf(0) == Verdict::kPass);
  CHECK(DeterministicVerdictOf(0, 3) == Verdict::kInconclusive);
  CHECK(DeterministicVerdictOf(1, 3) == Verdict::kFail);
  CHECK(DeterministicVerdictOf(1, 0, false) == Verdict::kNotApplicable);
}

TEST_CASE("TheProbabilityHelperAgreesWithTheBinomialTestAndTheRule", "[checks][verdict]") {
  // EvaluateProbabilityClaim decides by VerdictOf; lib/stats' own outcome is the same rule.
  std::vector<double> s(200);
  for (int violations = 0; violations <= 30; ++violations) {
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = static_cast<int>(i) < violations ? 2.0 : 0.0;
    CheckResult r;
    EvaluateProbabilityClaim(r, s, 1.0, 0.05, kAlpha);
    const stats::ProbabilityTest t = stats::TestProbabilityClaim(200, violations, 0.05, kAlpha);
    INFO(violations);
    CHECK(r.verdict == VerdictOf(true, t.p_fail, t.p_pass, kAlpha));
    CHECK(ToString(r.verdict) == std::string(stats::ToString(t.outcome)));
  }
}

TEST_CASE("HolmJudgesATieAsASingleCheckDoes", "[checks][verdict][familywise]") {
  // Two members with raw p = alpha/2: Holm's adjusted p-values are exactly alpha
  // (2 x alpha/2 and max(alpha, 1 x alpha/2)).
  std::vector<CheckResult> fails = {Statistical(Verdict::kFail, kAlpha / 2, 1.0),
                                    Statistical(Verdict::kFail, kAlpha / 2, 1.0)};
  const FamilywiseSummary f = ApplyFamilywiseControl(fails, kAlpha);
  for (const CheckResult& r : fails) {
    REQUIRE(r.p_fail_holm == kAlpha);
    // A single check with p_fail == alpha is not FAILed, so Holm does not keep the FAIL.
    CHECK(r.verdict == Verdict::kInconclusive);
    CHECK(r.verdict_unadjusted == Verdict::kFail);
    CHECK(r.familywise.find(">= 0.05") != std::string::npos);
  }
  CHECK(f.downgraded_fail == 2);

  std::vector<CheckResult> passes = {Statistical(Verdict::kPass, 1.0, kAlpha / 2),
                                     Statistical(Verdict::kPass, 1.0, kAlpha / 2)};
  const FamilywiseSummary p = ApplyFamilywiseControl(passes, kAlpha);
  for (const CheckResult& r : passes) {
    REQUIRE(r.p_pass_holm == kAlpha);
    // A single check with p_pass == alpha PASSes, so Holm keeps the PASS.
    CHECK(r.verdict == Verdict::kPass);
    CHECK_FALSE(r.verdict_unadjusted.has_value());
  }
  CHECK(p.downgraded_pass == 0);
}

TEST_CASE("EveryStatisticalKindUsesTheRule", "[checks][verdict]") {
  // The expectation and per-tau helpers set their verdict from their p-values by the rule.
  std::vector<double> y;
  for (int i = 0; i < 2000; ++i) y.push_back(1.0 + i % 4);
  CheckResult e;
  EvaluateExpectationClaim(e, y, 3.0, kAlpha, {.truncation_levels = {}, .variance_bound = 1.3});
  CHECK(e.verdict == VerdictOf(true, e.p_fail, e.p_pass, kAlpha));
  CheckResult t;
  t.claim = "test:tau";
  std::vector<double> low(500, 0.0);
  EvaluateTauFamily(t, {TauClaim{1, low, 1.0}, TauClaim{2, low, 1.0}}, 0.05, kAlpha,
                    ViolationRule::kAtOrAbove);
  CHECK(t.verdict == VerdictOf(true, t.p_fail, t.p_pass, kAlpha));
  CHECK(t.verdict == Verdict::kPass);
  // SetStatisticalVerdict at an exact tie.
  CheckResult tie = Statistical(Verdict::kInconclusive, kAlpha, kAlpha);
  SetStatisticalVerdict(tie, kAlpha);
  CHECK(tie.verdict == Verdict::kPass);
  tie.p_pass = 1.0;
  SetStatisticalVerdict(tie, kAlpha);
  CHECK(tie.verdict == Verdict::kInconclusive);
}

}  // namespace
}  // namespace verdict_test
}  // namespace boundcheck::checks
