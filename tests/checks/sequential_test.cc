// The anytime design of the probability claims (checks/sequential.h, issue 28): where a
// claim stops and why, its record, what does not depend on threads or the batch
// boundaries' placement, and that --stopping fixed is the one-look design.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "checks/check.h"
#include "checks/claim_labels.h"
#include "checks/probability_checks.h"
#include "checks/registry.h"
#include "checks/random.h"
#include "checks/sequential.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck::checks {
namespace sequential_test {
namespace {

// The example plant at a short horizon: the design, not the plant, is under test (and the
// sanitizer build runs these tests on the general kernel, scripts/fuzz.sh).
Problem SmallExample() {
  Problem p = testing::ExamplePlantFile();
  p.simulation.horizon = 400;
  return p;
}

CheckContext ContextFor(const Problem* problem, Stopping stopping) {
  CheckContext ctx;
  ctx.problem = problem;
  ctx.seed = 11;
  ctx.threads = 2;
  ctx.size_scale = 0.2;
  ctx.stopping = stopping;
  ctx.family_size = 3;
  return ctx;
}

std::int64_t Sum(const nlohmann::json& counts) {
  std::int64_t s = 0;
  for (const auto& v : counts) s += v.get<std::int64_t>();
  return s;
}

TEST_CASE("AClaimThatHoldsStopsAtTheFirstDecisiveBatchWithItsRecord", "[sequential]") {
  const Problem problem = SmallExample();
  CheckContext ctx = ContextFor(&problem, Stopping::kAnytime);
  ctx.size_scale = 0.5;  // a budget of 500: room to stop before it
  const ClaimDesign d = *ProbabilityClaimDesign(ctx, kCombinedMainResultLabel);
  CHECK(d.delta == problem.delta / 2.0);
  CHECK(d.alpha_stop == ctx.alpha / 3);
  CHECK(d.members > 1);  // a per-tau family
  const CheckResult r = RunCheck(ctx, kCombinedMainResultLabel);
  REQUIRE(r.sequential.is_object());
  const nlohmann::json& s = r.sequential;
  CHECK(r.verdict == Verdict::kPass);
  CHECK(s.at("reason") == "pass");
  CHECK(s.at("method") == "e-process-mixture-v1");
  CHECK(s.at("budget") == d.budget);
  CHECK(s.at("members") == d.members);
  CHECK(s.at("members_tau").size() == static_cast<std::size_t>(d.members));
  // The trials used are the batches run, all of them full here, and fewer than the budget.
  const std::int64_t used = s.at("trials_used");
  CHECK(used < d.budget);
  CHECK(used == Sum(s.at("trials_per_batch")));
  CHECK(used == r.trials);
  CHECK(s.at("batches") == static_cast<std::int64_t>(s.at("trials_per_batch").size()));
  // It stopped at the first batch where p_pass <= alpha / m, not later: one batch less
  // would not have decided it.
  CHECK(s.at("p_pass").get<double>() <= d.alpha_stop);
  CHECK(r.p_pass == s.at("p_pass").get<double>());
  stats::AnytimeClaim replay(d.delta, d.members, d.alpha_stop);
  const std::size_t batches = s.at("trials_per_batch").size();
  for (std::size_t b = 0; b + 1 < batches; ++b) {
    std::vector<std::int64_t> v;
    for (const auto& member : s.at("violations_per_batch")) v.push_back(member.at(b));
    replay.AddBatch(s.at("trials_per_batch").at(b), v);
    CHECK(replay.Decision() == stats::StopReason::kNone);
  }
}

TEST_CASE("TheRecordKeepsTheLogOfAnEThatOverflowsADouble", "[sequential]") {
  ClaimDesign d;
  d.claim = "test";
  d.delta = 1e-7;
  d.budget = 50;
  d.batch_size = 50;
  d.alpha_stop = 0.005;
  d.family_size = 10;
  SequentialRun run;
  run.anytime.emplace(d.delta, 1, d.alpha_stop);
  const std::vector<std::int64_t> all = {50};
  run.anytime->AddBatch(50, all);  // E_fail ~ 1e350: past the double range
  run.trials_used = 50;
  run.reason = run.anytime->Decision();
  CHECK(run.reason == stats::StopReason::kFail);
  const nlohmann::json j = SequentialJson(d, run, {});
  CHECK(j.at("e_fail").is_null());
  REQUIRE(j.at("log10_e_fail").is_number());
  const double log10_fail = j.at("log10_e_fail").get<double>();
  CHECK(log10_fail > 308.0);
  CHECK(log10_fail == Approx(run.anytime->LogOfEFail() / std::log(10.0)).epsilon(1e-15));
  // E_pass is tiny but a double; its log agrees with it.
  REQUIRE(j.at("e_pass").is_number());
  CHECK(std::pow(10.0, j.at("log10_e_pass").get<double>()) ==
        Approx(j.at("e_pass").get<double>()).epsilon(1e-12));
  const std::string note = SequentialNote(d, run);
  CHECK(note.find(fmt::format("(e = 10^{:.1f})", log10_fail)) != std::string::npos);
  CHECK(note.find("e = inf") == std::string::npos);
}

TEST_CASE("ANegativeControlFailsEarlyUnderTheAnytimeDesign", "[sequential]") {
  const Problem problem = SmallExample();
  CheckContext ctx = ContextFor(&problem, Stopping::kAnytime);
  ctx.perturb[std::string(kStabilityVaryingParamLabel)] = 1e-6;  // far below what happens
  const CheckResult r = RunCheck(ctx, kStabilityVaryingParamLabel);
  CHECK(r.verdict == Verdict::kFail);
  REQUIRE(r.sequential.is_object());
  CHECK(r.sequential.at("reason") == "fail");
  CHECK(r.sequential.at("batches") == 1);
  CHECK(r.violations == r.trials);  // of the reported (smallest-slack) tau
  for (const auto& member : r.sequential.at("violations_per_batch")) CHECK(Sum(member) == r.trials);
}

TEST_CASE("TheFixedDesignIsOneLookAtTheBudgetWithoutARecord", "[sequential]") {
  const Problem problem = SmallExample();
  const CheckContext ctx = ContextFor(&problem, Stopping::kFixed);
  const ClaimDesign d = *ProbabilityClaimDesign(ctx, kStabilityVaryingParamLabel);
  const CheckResult r = RunCheck(ctx, kStabilityVaryingParamLabel);
  CHECK(r.sequential.is_null());
  CHECK(r.trials == d.budget);
  CHECK_FALSE(ToJson(r).contains("sequential"));
  // The anytime run of the same claim uses the first trials of the same streams: with
  // one batch of the whole budget it is the fixed run's data, with the anytime p-values.
  CheckContext one_batch = ContextFor(&problem, Stopping::kAnytime);
  one_batch.batch_size = d.budget;
  const CheckResult a = RunCheck(one_batch, kStabilityVaryingParamLabel);
  CHECK(a.trials == r.trials);
  CHECK(a.violations == r.violations);
  CHECK(a.observed == r.observed);
  CHECK(a.interval_lo == r.interval_lo);
  CHECK(a.sequential.at("batches") == 1);
}

TEST_CASE("WhereAnAnytimeClaimStopsDoesNotDependOnThreads", "[sequential]") {
  const Problem problem = SmallExample();
  CheckContext one = ContextFor(&problem, Stopping::kAnytime);
  one.threads = 1;
  one.batch_size = 7;  // uneven: the budget is no multiple of it
  CheckContext two = one;
  two.threads = 2;
  const nlohmann::json a = ToJson(RunCheck(one, kStabilityVaryingParamLabel));
  const nlohmann::json b = ToJson(RunCheck(two, kStabilityVaryingParamLabel));
  CHECK(a == b);
  REQUIRE(a.contains("sequential"));
  const std::int64_t budget = a["sequential"]["budget"];
  for (const auto& t : a["sequential"]["trials_per_batch"]) CHECK(t.get<std::int64_t>() <= 7);
  CHECK(a["sequential"]["trials_used"].get<std::int64_t>() <= budget);
  // With more threads than a batch keeps busy the next batches are simulated ahead
  // (BatchesAhead: 5 and 16 at a time here); those past the stop are dropped.
  const std::int64_t batches = a["sequential"]["batches"];
  for (int threads : {5, 16}) {
    CheckContext many = one;
    many.threads = threads;
    const ClaimDesign d = *ProbabilityClaimDesign(many, kStabilityVaryingParamLabel);
    CHECK(BatchesAhead(d, threads, false, 16) == std::min<std::int64_t>(threads, BatchesOf(d)));
    INFO(threads << " threads, the stop after batch " << batches << " of " << BatchesOf(d));
    CHECK(batches % threads != 0);  // the last round ran batches past the stop
    CHECK(ToJson(RunCheck(many, kStabilityVaryingParamLabel)) == a);
  }
  // A claim that FAILs at its first batch, with 15 more batches simulated meanwhile.
  CheckContext control = two;
  control.perturb[std::string(kStabilityVaryingParamLabel)] = 1e-6;
  CheckContext control_many = control;
  control_many.threads = 16;
  const nlohmann::json f = ToJson(RunCheck(control, kStabilityVaryingParamLabel));
  CHECK(f.at("verdict") == "FAIL");
  CHECK(f.at("sequential").at("batches") == 1);
  CHECK(ToJson(RunCheck(control_many, kStabilityVaryingParamLabel)) == f);
}

TEST_CASE("ProgressRunsOnTheCallingThreadWhileBatchesAreSimulatedAhead", "[sequential]") {
  const Problem problem = SmallExample();
  CheckContext ctx = ContextFor(&problem, Stopping::kAnytime);
  ctx.threads = 16;
  ctx.batch_size = 7;
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<double> seen;
  bool elsewhere = false;
  ctx.progress = [&](double f) {
    elsewhere |= std::this_thread::get_id() != caller;
    seen.push_back(f);
  };
  const CheckResult r = RunCheck(ctx, kStabilityVaryingParamLabel);
  CHECK_FALSE(elsewhere);
  REQUIRE_FALSE(seen.empty());
  CHECK(std::is_sorted(seen.begin(), seen.end()));
  CHECK(seen.back() <= 1.0);
  // An exception from the callback (the Python module's Ctrl-C) ends the run and is raised.
  struct Stop {};
  ctx.progress = [](double) { throw Stop{}; };
  CHECK_THROWS_AS(RunCheck(ctx, kStabilityVaryingParamLabel), Stop);
  (void)r;
}

TEST_CASE("BatchesAreSimulatedAheadOnlyWhereOneBatchLeavesThreadsIdle", "[sequential]") {
  ClaimDesign d;
  d.budget = 1000;
  d.batch_size = 32;  // 2 groups of a lane kernel's 16 trials, 32 of the general kernel's 1
  CHECK(BatchesAhead(d, 1, false, 16) == 1);
  CHECK(BatchesAhead(d, 2, false, 16) == 1);
  CHECK(BatchesAhead(d, 3, false, 16) == 1);
  CHECK(BatchesAhead(d, 8, false, 16) == 4);
  CHECK(BatchesAhead(d, 64, false, 16) == 32);
  CHECK(BatchesAhead(d, 1024, false, 16) == 32);  // never more than the design's batches
  CHECK(BatchesAhead(d, 8, false, 1) == 1);       // the general kernel: one batch fills 8 threads
  CHECK(BatchesAhead(d, 64, false, 1) == 2);
  CHECK(BatchesAhead(d, 8, true, 16) == 1);  // a shard or MPI run: one batch at a time
  d.may_stop = false;
  CHECK(BatchesAhead(d, 8, false, 16) == 1);
  d.may_stop = true;
  d.stopping = Stopping::kFixed;
  CHECK(BatchesAhead(d, 8, false, 16) == 1);
}

TEST_CASE("TheFamilySizeIsTheRunsStatisticalClaims", "[sequential]") {
  const int all = StatisticalFamilySize({});
  CHECK(all >= 6);
  CHECK(StatisticalFamilySize({std::string(kEstimBoundLabel)}) == 1);
  CHECK(StatisticalFamilySize({"lemma:sat-func-bound"}) == 1);  // none: at least 1
  CHECK(StatisticalFamilySize({std::string(kEstimBoundLabel), std::string(kEstimBoundAllTimeLabel),
                               "lemma:sat-func-bound"}) == 2);
  // RunChecks sets it for the claims it runs; the designs follow.
  const Problem problem = SmallExample();
  CheckContext ctx = ContextFor(&problem, Stopping::kAnytime);
  ctx.family_size = 0;
  const auto designs = ProbabilityDesigns(ctx, {});
  REQUIRE(designs.size() == 6);
  for (const ClaimDesign& d : designs) {
    CHECK(d.family_size == all);
    CHECK(d.alpha_stop == ctx.alpha / all);
  }
}

// The negative control of the planner: a planted violation rate of 2 delta, fed batch by
// batch through RunInBatches (the runner every probability claim uses), FAILs as often and
// as early as stats::PlanAt promises for the design (the default one at m = 10).
TEST_CASE("APlantedRateOfTwiceDeltaFailsWithinThePlannedTrials", "[sequential]") {
  const ClaimDesign d{.claim = "planted", .delta = 0.05, .budget = 1000, .batch_size = 50,
                      .alpha = 0.05, .family_size = 10, .alpha_stop = 0.005, .note = ""};
  const stats::OperatingPoint plan =
      stats::PlanAt({d.delta, d.alpha_stop, d.batch_size, d.budget}, 2 * d.delta);
  REQUIRE(plan.p_fail > 0.95);
  constexpr int kRuns = 400;
  PhiloxRng rng(StreamSeed(5, "planted-rate", 0));
  int fails = 0, within_q90 = 0;
  double trials = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    const SequentialRun r = RunInBatches(d, [&](std::int64_t from, std::int64_t to,
                                                std::vector<std::int64_t>& v) {
      for (std::int64_t i = from; i < to; ++i) v[0] += rng.Uniform01() < 2 * d.delta ? 1 : 0;
      return true;
    });
    fails += r.reason == stats::StopReason::kFail ? 1 : 0;
    within_q90 += r.trials_used <= plan.trials_q90 ? 1 : 0;
    trials += static_cast<double>(r.trials_used);
  }
  // Within 4 binomial standard errors of the plan (a planted rate that FAILs less often
  // than promised is the defect this test catches).
  const double se = std::sqrt(plan.p_fail * (1 - plan.p_fail) / kRuns);
  CHECK(static_cast<double>(fails) / kRuns >= plan.p_fail - 4 * se);
  CHECK(static_cast<double>(within_q90) / kRuns >= 0.9 - 4 * std::sqrt(0.09 / kRuns));
  CHECK(trials / kRuns == Approx(plan.expected_trials).epsilon(0.1));
}

TEST_CASE("StoppingNamesAreAnytimeAndFixed", "[sequential]") {
  CHECK(StoppingFromString("anytime") == Stopping::kAnytime);
  CHECK(StoppingFromString("fixed") == Stopping::kFixed);
  CHECK_THROWS_AS(StoppingFromString("Fixed"), InputError);
  CHECK_THROWS_AS(StoppingFromString(""), InputError);
  CHECK(std::string(ToString(Stopping::kFixed)) == "fixed");
}

}  // namespace
}  // namespace sequential_test
}  // namespace boundcheck::checks
