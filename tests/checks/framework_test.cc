#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <new>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "checks/check.h"
#include "checks/matrix_lemma_checks.h"
#include "checks/registry.h"
#include "checks/bmsb_checks.h"
#include "checks/probability_checks.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/parallel.h"
#include "lib/require.h"
#include "lib/sim/closed_loop.h"
#include "lib/sim/simulator.h"
#include "tests/checks/check_test_support.h"
#include "tests/support/example_plants.h"

namespace boundcheck::checks {
namespace framework_test {
namespace {

using testing::StatisticalResult;

TEST_CASE("JsonOfACheckHasThePinnedKeys", "[checks][json]") {
  CheckResult r;
  r.claim = "lemma:sat-func-bound";
  r.title = "sat";
  r.verdict = Verdict::kNotApplicable;
  r.bound = 2.0;
  r.observed = 0.5;
  r.trials = 10;
  r.violations = 1;
  r.interval_lo = 0.1;
  r.interval_hi = INFINITY;
  r.slack = 4.0;
  r.violation_trials = {3};
  r.violating_point = Eigen::VectorXd::LinSpaced(2, 1.0, -2.0);
  const nlohmann::json j = ToJson(r);
  const std::set<std::string> required = {"claim",      "verdict",  "bound", "observed",
                                          "trials",     "violations", "interval", "slack",
                                          "violation_trials"};
  const std::set<std::string> extras = {
      "title",       "kind",        "applicable",         "notes",      "perturb_factor",
      "alpha",       "delta",       "p_fail",             "p_pass",     "p_fail_holm",
      "p_pass_holm", "verdict_unadjusted", "familywise",  "violating_point",
      "violating_point_note", "non_finite", "finding"};
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  for (const std::string& k : required) CHECK(keys.count(k) == 1);
  std::set<std::string> all = required;
  all.insert(extras.begin(), extras.end());
  CHECK(keys == all);
  CHECK(j["verdict"] == "NOT-APPLICABLE");
  CHECK(j["interval"].is_array());
  CHECK(j["interval"].size() == 2);
  CHECK(j["interval"][0] == 0.1);
  CHECK(j["interval"][1].is_null());  // JSON has no infinity: null, named in non_finite
  CHECK(j["non_finite"]["interval[1]"] == "+inf");
  CHECK(j["alpha"].is_null());
  CHECK(j["non_finite"]["alpha"] == "nan");
  CHECK(!j["non_finite"].contains("bound"));
  CHECK(j["violation_trials"] == nlohmann::json::array({3}));
  CHECK(j["violating_point"] == nlohmann::json::array({1.0, -2.0}));
  CHECK(j["verdict_unadjusted"].is_null());
}

TEST_CASE("VerdictStringsAreThePinnedOnes", "[checks][json]") {
  CHECK(std::string(ToString(Verdict::kPass)) == "PASS");
  CHECK(std::string(ToString(Verdict::kFail)) == "FAIL");
  CHECK(std::string(ToString(Verdict::kInconclusive)) == "INCONCLUSIVE");
  CHECK(std::string(ToString(Verdict::kNotApplicable)) == "NOT-APPLICABLE");
  CHECK(VerdictFromString("FAIL") == Verdict::kFail);
  CHECK_THROWS_WITH(VerdictFromString("ok"),
                    "VerdictFromString: verdict is 'ok', but must be PASS, FAIL, INCONCLUSIVE or "
                    "NOT-APPLICABLE");
}

TEST_CASE("CheckResultSurvivesAJsonRoundTrip", "[checks][json]") {
  CheckResult r = StatisticalResult("prop:estim-bound", Verdict::kInconclusive, 0.2, 0.3);
  r.title = "estimation";
  r.bound = 1.5;
  r.observed = 0.75;
  r.trials = 100;
  r.violations = 7;
  r.interval_lo = 0.03;
  r.interval_hi = 0.12;
  r.slack = 2.0;
  r.violation_trials = {1, 5, 9};
  r.applicable = false;
  r.notes = "line one\nline two";
  r.perturb_factor = 0.5;
  r.alpha = 0.05;
  r.delta = 0.1;
  r.verdict_unadjusted = Verdict::kFail;
  r.familywise = "downgraded";
  r.violating_point = Eigen::VectorXd::Constant(3, 1.0);
  (*r.violating_point)(1) = -INFINITY;
  r.violating_point_note = "a point";
  const CheckResult back = CheckResultFromJson(nlohmann::json::parse(ToJson(r).dump()));
  CHECK(ToJson(back) == ToJson(r));
  CHECK(back.verdict_unadjusted == Verdict::kFail);
  CHECK(std::isinf((*back.violating_point)(1)));
  CHECK((*back.violating_point)(1) < 0);
  // The strings of earlier versions still read.
  nlohmann::json old = ToJson(r);
  old.erase("non_finite");
  old["violating_point"][1] = "-inf";
  CHECK(std::isinf((*CheckResultFromJson(old).violating_point)(1)));
  CHECK_THROWS_AS(CheckResultFromJson(nlohmann::json::object()), InputError);
}

TEST_CASE("ProbabilityClaimHelperCountsViolationsAndComputesQuantileSlack", "[checks]") {
  // Statistic 0, 1, ..., 999; bound 990 with rule ">=": trials 990..999 violate.
  std::vector<double> s(1000);
  for (int i = 0; i < 1000; ++i) s[static_cast<std::size_t>(i)] = i;
  CheckResult r;
  r.claim = "test:claim";
  EvaluateProbabilityClaim(r, s, 990.0, 0.05, 0.05);
  CHECK(r.kind == ClaimKind::kProbability);
  CHECK(r.violations == 10);
  CHECK(r.violation_trials.front() == 990);
  CHECK(r.verdict == Verdict::kPass);  // 1% observed vs delta = 5%
  CHECK(r.observed == 949.0);          // x_(ceil(0.95 * 1000)) = x_(950) = 949
  CHECK(r.slack == Approx(990.0 / 949.0).epsilon(1e-12));
  CHECK(r.interval_lo < 0.01);
  CHECK(r.interval_hi > 0.01);
  CHECK(r.interval_hi < 0.05);
  // The strict rule: exactly 990 no longer counts.
  EvaluateProbabilityClaim(r, s, 990.0, 0.05, 0.05, ViolationRule::kAbove);
  CHECK(r.violations == 9);
  // A bound far inside the distribution fails; the recorded indices are capped.
  EvaluateProbabilityClaim(r, s, 100.0, 0.05, 0.05);
  CHECK(r.verdict == Verdict::kFail);
  CHECK(r.violations == 900);
  CHECK(r.violation_trials.size() == kMaxRecordedViolations);
  // Outside the theorem: reported, but NOT-APPLICABLE.
  r.applicable = false;
  EvaluateProbabilityClaim(r, s, 100.0, 0.05, 0.05);
  CHECK(r.verdict == Verdict::kNotApplicable);
  CHECK(r.violations == 900);
}

TEST_CASE("ExpectationClaimHelperNeedsAVarianceBoundToPass", "[checks]") {
  // y = 1, 2, 3, 4 repeated: mean 2.5, variance 1.25.
  std::vector<double> y;
  for (int i = 0; i < 2000; ++i) y.push_back(1.0 + i % 4);
  ExpectationOptions with_variance;
  with_variance.variance_bound = 1.3;
  CheckResult r;
  EvaluateExpectationClaim(r, y, 3.0, 0.05, with_variance);
  CHECK(r.verdict == Verdict::kPass);
  CHECK(r.observed == Approx(2.5).epsilon(1e-12));
  CHECK(r.slack == Approx(3.0 / 2.5).epsilon(1e-12));
  CHECK(r.interval_hi < 3.0);
  CHECK(r.interval_lo < 2.5);
  EvaluateExpectationClaim(r, y, 3.0, 0.05);  // no tail assumption: cannot pass
  CHECK(r.verdict == Verdict::kInconclusive);
  CHECK(std::isinf(r.interval_hi));
  EvaluateExpectationClaim(r, y, 1.5, 0.05);  // truncated mean 2.5 >> 1.5: refuted
  CHECK(r.verdict == Verdict::kFail);
  CHECK(r.p_fail < 1e-6);
  CHECK_THROWS_AS(EvaluateExpectationClaim(r, y, 0.0, 0.05), InputError);
}

TEST_CASE("FamilywiseControlDowngradesVerdictsHolmDoesNotConfirm", "[checks][familywise]") {
  std::vector<CheckResult> results;
  results.push_back(StatisticalResult("a", Verdict::kFail, 0.04, 0.99));    // FAIL alone
  results.push_back(StatisticalResult("b", Verdict::kFail, 0.001, 0.999));  // strong FAIL
  results.push_back(StatisticalResult("c", Verdict::kPass, 0.98, 0.02));    // PASS alone
  CheckResult det;
  det.claim = "d";
  det.kind = ClaimKind::kDeterministic;
  det.verdict = Verdict::kFail;
  results.push_back(det);
  CheckResult na = StatisticalResult("e", Verdict::kNotApplicable, 0.0, 1.0);
  na.applicable = false;
  results.push_back(na);

  const FamilywiseSummary s = ApplyFamilywiseControl(results, 0.05);
  CHECK(s.family_size == 3);
  // FAIL family {0.04, 0.001, 0.98}: adjusted {0.08, 0.003, 0.98}.
  CHECK(results[0].p_fail_holm == Approx(0.08).epsilon(1e-12));
  CHECK(results[0].verdict == Verdict::kInconclusive);
  CHECK(results[0].verdict_unadjusted == Verdict::kFail);
  CHECK(results[0].familywise.find("not after Holm over 3") != std::string::npos);
  CHECK(results[1].verdict == Verdict::kFail);
  CHECK(!results[1].verdict_unadjusted.has_value());
  // PASS family {0.99, 0.999, 0.02}: 3 x 0.02 = 0.06 > 0.05.
  CHECK(results[2].p_pass_holm == Approx(0.06).epsilon(1e-12));
  CHECK(results[2].verdict == Verdict::kInconclusive);
  CHECK(results[2].verdict_unadjusted == Verdict::kPass);
  CHECK(s.downgraded_fail == 1);
  CHECK(s.downgraded_pass == 1);
  // Deterministic and not-applicable results are outside the family.
  CHECK(results[3].verdict == Verdict::kFail);
  CHECK(std::isnan(results[3].p_fail_holm));
  CHECK(results[4].verdict == Verdict::kNotApplicable);
  CHECK(results[4].familywise.empty());

  // Re-applying changes nothing (the per-check verdicts are remembered).
  const std::vector<CheckResult> once = results;
  ApplyFamilywiseControl(results, 0.05);
  for (std::size_t i = 0; i < results.size(); ++i) CHECK(ToJson(results[i]) == ToJson(once[i]));
  // On a smaller family the downgraded PASS is restored: 2 x 0.02 <= 0.05.
  std::vector<CheckResult> two = {results[1], results[2]};
  ApplyFamilywiseControl(two, 0.05);
  CHECK(two[1].verdict == Verdict::kPass);
  CHECK(!two[1].verdict_unadjusted.has_value());

  const nlohmann::json report = ReportToJson(results, s);
  CHECK(report["checks"].size() == results.size());
  CHECK(report["familywise"]["method"] == "holm");
  CHECK(report["familywise"]["family_size"] == 3);
}

TEST_CASE("FamilywiseControlKeepsASingleCheckUnchanged", "[checks][familywise]") {
  // m = 1: Holm is the per-check test, so no verdict can change.
  std::vector<CheckResult> results = {StatisticalResult("a", Verdict::kFail, 0.049, 1.0)};
  ApplyFamilywiseControl(results, 0.05);
  CHECK(results[0].verdict == Verdict::kFail);
  // A missing p-value counts as 1, so an unsupported FAIL is not kept.
  std::vector<CheckResult> missing = {
      StatisticalResult("a", Verdict::kFail, std::nan(""), std::nan(""))};
  ApplyFamilywiseControl(missing, 0.05);
  CHECK(missing[0].verdict == Verdict::kInconclusive);
}

TEST_CASE("PerturbationArgumentsAreParsedAndValidated", "[checks]") {
  const auto [label, factor] = ParsePerturbation("lemma:sat-func-bound=0.5");
  CHECK(label == "lemma:sat-func-bound");
  CHECK(factor == 0.5);
  CHECK_THROWS_WITH(ParsePerturbation("lemma:x=abc"),
                    "--perturb: 'lemma:x=abc' must be LABEL=FACTOR with FACTOR a number > 0");
  CHECK_THROWS_AS(ParsePerturbation("lemma:x=-1"), InputError);
  CHECK_THROWS_AS(ParsePerturbation("=2"), InputError);
  CHECK_THROWS_AS(ParsePerturbation("lemma:x"), InputError);
  CheckContext ctx;
  ctx.perturb["x"] = 2.0;
  CHECK(ctx.PerturbFactor("x") == 2.0);
  CHECK(ctx.PerturbFactor("y") == 1.0);
  ctx.alpha = 0.5;
  CHECK_THROWS_WITH(ValidateContext(ctx), "CheckContext: alpha is 0.5, but must be in (0, 0.5)");
}

// A test-only probability check: 1000 trials of a statistic i/1000, bound 0.99
// (times the perturbation factor), delta = 0.05.
CheckResult RunToyProbabilityCheck(const CheckContext& ctx) {
  std::vector<double> s(1000);
  for (int i = 0; i < 1000; ++i) s[static_cast<std::size_t>(i)] = i / 1000.0;
  CheckResult r;
  EvaluateProbabilityClaim(r, s, 0.99 * ctx.PerturbFactor("test:toy-probability"), 0.05, ctx.alpha);
  return r;
}

TEST_CASE("RegistryRunsChecksByLabelAndHonoursPerturbations", "[checks][registry]") {
  if (FindCheck("test:toy-probability") == nullptr) {
    RegisterCheck({.label = "test:toy-probability",
                   .title = "toy",
                   .kind = ClaimKind::kProbability,
                   .run = RunToyProbabilityCheck,
                   .needs_plant = false});
    RegisterCheck({.label = "test:toy-numerical",
                   .title = "numerical failure",
                   .kind = ClaimKind::kProbability,
                   .run = [](const CheckContext&) -> CheckResult {
                     throw NumericalError("toy root finder did not converge", 0.25);
                   },
                   .needs_plant = false});
  }
  // The built-in checks are there without any explicit call.
  REQUIRE(FindCheck(kMatrixProductLabel) != nullptr);
  REQUIRE(FindCheck(kUnitBallLabel) != nullptr);

  CheckContext ctx;
  RunReport run = RunChecks(ctx, {"test:toy-probability"});
  REQUIRE(run.results.size() == 1);
  CHECK(run.results[0].claim == "test:toy-probability");
  CHECK(run.results[0].title == "toy");
  CHECK(run.results[0].verdict == Verdict::kPass);
  CHECK(run.familywise.family_size == 1);

  ctx.perturb["test:toy-probability"] = 0.5;  // bound 0.495: half the trials violate
  run = RunChecks(ctx, {"test:toy-probability", "test:toy-numerical"});
  REQUIRE(run.results.size() == 2);
  CHECK(run.results[0].verdict == Verdict::kFail);
  CHECK(run.results[0].perturb_factor == 0.5);
  CHECK(run.results[1].verdict == Verdict::kInconclusive);
  CHECK(run.results[1].notes ==
        "numerical failure: toy root finder did not converge (best value 0.25)");
  CHECK(run.results[1].numerical_failure);
  CHECK_FALSE(run.results[0].numerical_failure);
  // A FAIL outranks the numerical failure; without the FAIL the run exits 3.
  CHECK(ExitCodeOf(run.results) == kExitCheckFailed);
  CHECK(ExitCodeOf(std::span<const CheckResult>(&run.results[1], 1)) == kExitNumerical);
  CHECK(NumericalFailures(run.results) == std::vector<std::string>{"test:toy-numerical"});

  CHECK_THROWS_WITH(RunChecks(ctx, {"lemma:nope"}),
                    Catch::StartsWith("RunChecks: claim 'lemma:nope' is not a registered check "
                                      "(registered: lemma:perturb-bound-matrix-product, "));
  ctx.perturb["lemma:nope"] = 0.5;
  CHECK_THROWS_WITH(RunChecks(ctx, {"test:toy-probability"}),
                    Catch::StartsWith("--perturb: claim 'lemma:nope' is not a registered check "
                                      "(registered: "));
}

TEST_CASE("TheFrameworkWritesTheNoPlantAndNotApplicableResults", "[checks][registry]") {
  static int runs = 0;
  if (FindCheck("test:toy-needs-plant") == nullptr) {
    RegisterCheck({"test:toy-needs-plant", "needs a plant", ClaimKind::kProbability,
                   [](const CheckContext&) -> CheckResult {
                     ++runs;
                     return CheckResult{};
                   }});
    RegisterCheck({"test:toy-reason", "a claim-specific reason", ClaimKind::kDeterministic,
                   [](const CheckContext&) {
                     CheckResult r;
                     r.verdict = Verdict::kPass;
                     r.trials = 3;
                     r.notes = "what the search saw";
                     r.not_applicable_because = {"first reason", "second reason"};
                     return r;
                   },
                   /*needs_plant=*/false});
  }
  const CheckContext ctx;  // no plant
  const CheckResult none = RunCheck(ctx, "test:toy-needs-plant");
  CHECK(runs == 0);  // not called without a plant
  CHECK(none.verdict == Verdict::kNotApplicable);
  CHECK_FALSE(none.applicable);
  CHECK(none.notes == kNoPlantNote);
  CHECK(none.claim == "test:toy-needs-plant");
  CHECK(none.title == "needs a plant");
  CHECK(none.kind == ClaimKind::kProbability);
  // The check's own reasons: one note line, first, whatever the check concluded.
  const CheckResult r = RunCheck(ctx, "test:toy-reason");
  CHECK(r.verdict == Verdict::kNotApplicable);
  CHECK_FALSE(r.applicable);
  CHECK(r.trials == 3);  // what it evaluated is kept
  CHECK(r.notes == "NOT-APPLICABLE: first reason; second reason\nwhat the search saw");
  // Outside the family-wise control.
  const RunReport run = RunChecks(ctx, {"test:toy-needs-plant", "test:toy-reason"});
  CHECK(run.familywise.family_size == 0);
}

TEST_CASE("ScaledCountIsTheOneBudgetRule", "[checks][budget]") {
  // max(floor, round(base x factor)).
  CHECK(ScaledCount(4000.0, 1.0, 50) == 4000);
  CHECK(ScaledCount(4000.0, 0.001, 50) == 50);
  CHECK(ScaledCount(4000.0, 0.25, 50) == 1000);
  CHECK(ScaledCount(2.5, 1.0, 0) == 3);  // rounds half away from zero
  CHECK(ScaledTrials(200, 0.05) == 10);
  CHECK(ScaledTrials(200, 0.001) == kMinTrials);
  const AdversarialBudget b = DefaultAdversarialBudget(10.0);
  CHECK(b.random_samples == 40000);
  CHECK(b.starts == 8);  // min(1, scale): the starts do not grow
  CHECK(b.local_evaluations == 20000);
  CHECK(ScaledBmsbCheckOptions(0.01).histories == 4);
  CHECK(ScaledBmsbCheckOptions(4.0).histories == 32);  // 16 sqrt(4)
}

TEST_CASE("ExitCodeOfIsOneRuleForEveryCommand", "[checks][exit-code]") {
  CheckResult pass;
  pass.claim = "lemma:sat-func-bound";
  pass.verdict = Verdict::kPass;
  CheckResult fail = pass;
  fail.verdict = Verdict::kFail;
  CheckResult numerical = pass;
  numerical.verdict = Verdict::kInconclusive;
  numerical.numerical_failure = true;
  CheckResult finding_fail = fail;
  finding_fail.claim = "lemma:bound-time-stable/printed";  // a paper finding
  using V = std::vector<CheckResult>;
  CHECK(ExitCodeOf(V{pass}) == kExitOk);
  CHECK(ExitCodeOf(V{pass}, /*theorem_applies=*/false) == kExitNotApplicable);
  CHECK(ExitCodeOf(V{pass, finding_fail}) == kExitOk);  // a finding never decides it
  CHECK(ExitCodeOf(V{numerical}) == kExitNumerical);
  CHECK(ExitCodeOf(V{numerical}, false) == kExitNumerical);  // incomplete outranks 4
  CHECK(ExitCodeOf(V{numerical, fail}) == kExitCheckFailed);
  CHECK(ExitCodeOf(V{fail}, false) == kExitCheckFailed);
  // The flag survives JSON (shard files, merge); absent it is false.
  CHECK(CheckResultFromJson(ToJson(numerical)).numerical_failure);
  CHECK_FALSE(ToJson(pass).contains("numerical_failure"));
  CHECK_FALSE(CheckResultFromJson(ToJson(pass)).numerical_failure);
}

TEST_CASE("ValidateContextRefusesThreadsAndScalesBeyondTheLimits", "[checks][limits]") {
  CheckContext ctx;
  ctx.threads = MaxThreads();
  CHECK_NOTHROW(ValidateContext(ctx));
  for (int threads : {0, -1, MaxThreads() + 1, 100000}) {
    ctx.threads = threads;
    CHECK_THROWS_AS(ValidateContext(ctx), InputError);
  }
  ctx.threads = 1;
  ctx.size_scale = kMaxSizeScale;
  CHECK_NOTHROW(ValidateContext(ctx));
  for (double scale : {1e20, 1e300, kMaxSizeScale * 1.0001, kInf, kNaN, 0.0, -1.0}) {
    ctx.size_scale = scale;
    CHECK_THROWS_AS(ValidateContext(ctx), InputError);
  }
}

TEST_CASE("ParallelForCarriesAWorkersExceptionAfterJoiningEveryRange", "[checks][parallel]") {
  constexpr std::int64_t kCount = 1000;
  for (int threads : {1, 2, 4, 7}) {
    std::vector<std::atomic<int>> seen(kCount);
    const auto body = [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        if (i == 700) throw NumericalError("worker failed", 7.0);
        seen[static_cast<std::size_t>(i)] = 1;
      }
    };
    try {
      ParallelFor(kCount, threads, body);
      FAIL("ParallelFor must rethrow the worker's exception");
    } catch (const NumericalError& e) {
      CHECK(e.best_value() == 7.0);
    }
    // Every range other than the failing one ran to its end before the rethrow.
    const std::int64_t t = threads;
    const std::int64_t k_fail = [&] {
      for (std::int64_t k = 0; k < t; ++k)
        if (kCount * k / t <= 700 && 700 < kCount * (k + 1) / t) return k;
      return t;
    }();
    for (std::int64_t k = 0; k < t; ++k) {
      const std::int64_t begin = kCount * k / t, end = kCount * (k + 1) / t;
      for (std::int64_t i = begin; i < end; ++i) {
        const int expected = k != k_fail || i < 700 ? 1 : 0;
        if (seen[static_cast<std::size_t>(i)] != expected) {
          FAIL_CHECK("index " << i << " of range " << k << " with " << threads << " threads");
          break;
        }
      }
    }
  }
  // Ranges are contiguous and depend on (count, threads) only.
  std::vector<std::pair<std::int64_t, std::int64_t>> ranges(3);
  ParallelFor(10, 3, [&](std::int64_t b, std::int64_t e) {
    ranges[static_cast<std::size_t>(b == 0 ? 0 : b == 3 ? 1 : 2)] = {b, e};
  });
  CHECK(ranges == std::vector<std::pair<std::int64_t, std::int64_t>>{{0, 3}, {3, 6}, {6, 10}});
  // Any exception type, also one that is not a boundcheck error.
  CHECK_THROWS_AS(ParallelFor(100, 4, [](std::int64_t b, std::int64_t) {
                    if (b > 0) throw std::bad_alloc();
                  }),
                  std::bad_alloc);
}

TEST_CASE("BlockMapAndClosedLoopRefuseANonSymmetricSigmaWAsSimulateDoes", "[checks][sim]") {
  Problem p = sim::Plant1Problem();
  CHECK_NOTHROW(sim::ClosedLoop(p));
  p.Sigma_W(0, 1) += 0.5 * p.Sigma_W(0, 0);  // the upper triangle only: LLT reads the lower
  CHECK_THROWS_AS(sim::ClosedLoop(p), InputError);
  CHECK_THROWS_AS(sim::BlockMap(p, p.A0, p.B0, 1), InputError);
  sim::Options o;
  o.trials = 4;
  o.horizon = 10;
  CHECK_THROWS_AS(sim::Simulate(p, o), InputError);
  CHECK_THROWS_AS(RequireSymmetricPositiveDefinite("test", "M", p.Sigma_W), InputError);
  const Eigen::MatrixXd sigma = sim::Plant1Problem().Sigma_W;
  const Eigen::MatrixXd L = RequireSymmetricPositiveDefinite("test", "M", sigma);
  CHECK((L * L.transpose()).isApprox(sigma));
}

TEST_CASE("SimulateRefusesStatisticsBeyondTheMemoryLimitBeforeAllocating",
          "[checks][sim][limits]") {
  const Problem p = sim::Plant1Problem();
  sim::Options o;
  o.trials = std::int64_t{1} << 50;  // petabytes of statistics
  o.horizon = 10;
  CHECK_THROWS_AS(sim::Simulate(p, o), InputError);
  o.trials = 4;
  o.threads = MaxThreads() + 1;
  CHECK_THROWS_AS(sim::Simulate(p, o), InputError);
}

}  // namespace
}  // namespace framework_test
}  // namespace boundcheck::checks
