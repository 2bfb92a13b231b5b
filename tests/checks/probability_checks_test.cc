// Unit tests of checks/probability_checks.h: the bound formulas behind the
// probability checks, the per-tau family rule, applicability, replay of
// violating trials. The statistical end-to-end tests (no FAIL on certifiable
// plants, negative controls) are in empirical_vs_theory_test.cc.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "bounds/estim_bound_all_time.h"
#include "bounds/quantities.h"
#include "bounds/stability.h"
#include "checks/check.h"
#include "checks/matrix_lemma_checks.h"
#include "checks/probability_checks.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/sim/simulator.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck::checks {
namespace probability_checks_test {
namespace {

// Double-precision evaluation of p against the quad-precision bounds::E: the
// two agree to a few ulp of the terms (~1e-15 relative); 1e-12 leaves room.
constexpr double kFormulaRelTol = 1e-12;

Problem Example() { return testing::ExamplePlantFile(); }
Problem PaperPlant1() {
  return LoadPlantFile(std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/paper-plant-1.toml");
}

CheckContext SmallContext(const Problem* problem, double scale) {
  CheckContext ctx;
  ctx.problem = problem;
  ctx.seed = 11;
  ctx.threads = 2;
  ctx.size_scale = scale;
  return ctx;
}

std::int64_t ReportedTau(const CheckResult& r) {
  const std::string key = "reported tau = ";
  const auto pos = r.notes.find(key);
  REQUIRE(pos != std::string::npos);
  return std::stoll(r.notes.substr(pos + key.size()));
}

TEST_CASE("EstimBoundPAtTheUnionBoundDeltaIsE", "[checks][prop:estim-bound][prop:estim-bound-all-time]") {
  // The proof of prop:estim-bound-all-time: e(T, delta) = p(T, delta / (c (T+1)^2)).
  const Problem problem = Example();
  const PlantInputs in = PlantInputsOf(problem);
  REQUIRE(in.estimation_ok);
  const double delta = problem.delta;
  const double c = 3.0 * (M_PI * M_PI / 6.0 - 1.0);
  for (double T : {1.0, 10.0, 1e3, 2150822.0, 1e9}) {
    INFO("T = " << T);
    const double L = std::log(1.0 / delta) + std::log(c) + 2.0 * std::log1p(T);
    CHECK(EstimBoundP(T, L, in.estim) ==
          Approx(bounds::E(T, delta, in.estim)).epsilon(kFormulaRelTol));
    CHECK(EstimBoundConditionRhs(T, L, in.estim) ==
          Approx(bounds::T0ConditionRhs(T, bounds::FailureProbability::FromDelta(delta), in.estim))
              .epsilon(kFormulaRelTol));
  }
  // p decreases in T and increases as delta' shrinks.
  const double L = std::log(3.0 / delta);
  CHECK(EstimBoundP(1e6, L, in.estim) < EstimBoundP(1e5, L, in.estim));
  CHECK(EstimBoundP(1e6, L + 1.0, in.estim) > EstimBoundP(1e6, L, in.estim));
  CHECK_THROWS_AS(EstimBoundP(0.5, L, in.estim), InputError);
  CHECK_THROWS_AS(EstimBoundP(10.0, 0.0, in.estim), InputError);
}

TEST_CASE("RequiredTIsTheSmallestTMeetingTheSampleSizeCondition", "[checks][prop:estim-bound]") {
  const Problem problem = Example();
  const PlantInputs in = PlantInputsOf(problem);
  const double L = std::log(3.0 / problem.delta);
  const std::int64_t T = EstimBoundRequiredT(L, in.estim);
  const auto rhs = [&](double t) { return EstimBoundConditionRhs(t, L, in.estim); };
  CHECK(static_cast<double>(T) >= rhs(static_cast<double>(T)));
  CHECK(static_cast<double>(T - 1) < rhs(static_cast<double>(T - 1)));
  for (double f : {1.5, 2.0, 10.0, 1e3, 1e6}) CHECK(f * T >= rhs(f * T));
  // Order of magnitude by hand: c_T k/p^2 = 8000 times ~150 (mostly N ln C_1 ~ 3 x 33).
  CHECK(T > 500'000);
  CHECK(T < 3'000'000);
  // The fixed-T condition at delta' = delta/3 is weaker than T_0's (whose
  // delta' = delta/(c (T+1)^2) < delta/3 for every T >= 1).
  CHECK(static_cast<std::uint64_t>(T) <= bounds::T0(problem.delta, in.estim));
}

TEST_CASE("FrozenStabilityBoundMatchesTheDirectSum", "[checks][prop:stability-random-varying-param]") {
  const double L = std::log(20.0), x0 = 1.3, log_beta = 0.4;
  // tau = 0: ln(1/gamma) + |x0|.
  CHECK(FrozenStabilityBound(0, L, x0, -0.1, log_beta) == Approx(L + x0).epsilon(1e-12));
  for (double log_lambda : {-0.7, -1e-9, 0.0, 1e-9, 0.3}) {
    for (int tau : {1, 2, 5, 40}) {
      INFO("ln lambda = " << log_lambda << ", tau = " << tau);
      const double lambda = std::exp(log_lambda), beta = std::exp(log_beta);
      double sum = 0.0;
      for (int k = 0; k < tau; ++k) sum += std::pow(lambda, k);
      const double direct = L + std::log(std::exp(x0) * std::pow(lambda, tau) + beta * sum);
      CHECK(FrozenStabilityBound(tau, L, x0, log_lambda, log_beta) ==
            Approx(direct).epsilon(1e-12));
    }
  }
  // lambda < 1: the limit ln(1/gamma) + ln(beta/(1 - lambda)) (ln N3).
  CHECK(FrozenStabilityBound(1e6, L, x0, -0.1, log_beta) ==
        Approx(L + log_beta - std::log(-std::expm1(-0.1))).epsilon(1e-12));
  CHECK_THROWS_AS(FrozenStabilityBound(-1, L, x0, -0.1, log_beta), InputError);
}

TauClaim Claim(std::int64_t tau, std::vector<double> s, double bound) {
  TauClaim c;
  c.tau = tau;
  c.statistic = std::move(s);
  c.bound = bound;
  return c;
}

TEST_CASE("TauFamilyCombinesByBonferroniAndIntersectionUnion", "[checks][familywise]") {
  const double delta = 0.05, alpha = 0.05;
  const std::vector<double> low(200, 1.0);
  SECTION("every tau below its bound: PASS, p_pass the largest per-tau p_pass") {
    CheckResult r;
    r.claim = "test";
    EvaluateTauFamily(r, {Claim(1, low, 2.0), Claim(2, low, 4.0), Claim(3, low, 8.0)}, delta,
                      alpha, ViolationRule::kAtOrAbove);
    CHECK(r.verdict == Verdict::kPass);
    CHECK(r.p_pass == Approx(std::pow(0.95, 200)).epsilon(1e-12));
    CHECK(r.p_fail == 1.0);
    CHECK(r.slack == Approx(2.0).epsilon(1e-12));  // the tau with the smallest slack
    CHECK(r.bound == 2.0);
    CHECK(ReportedTau(r) == 1);
  }
  SECTION("one tau clearly violated: FAIL, reported at that tau with its trials") {
    std::vector<double> bad = low;
    for (int i = 0; i < 60; ++i) bad[static_cast<std::size_t>(3 * i)] = 5.0;
    CheckResult r;
    r.claim = "test";
    EvaluateTauFamily(r, {Claim(1, low, 2.0), Claim(7, bad, 3.0)}, delta, alpha,
                      ViolationRule::kAtOrAbove);
    CHECK(r.verdict == Verdict::kFail);
    CHECK(ReportedTau(r) == 7);
    CHECK(r.violations == 60);
    CHECK(r.violation_trials.front() == 0);
    CHECK(r.violation_trials[1] == 3);
    CHECK(r.slack < 1.0);
  }
  SECTION("a violation rate that FAILs alone but not after Bonferroni is INCONCLUSIVE") {
    // 20/200 = 0.1: p_fail = P(Bin(200, 0.05) >= 20) ~ 1.6e-3 < alpha, but
    // 40 x that > alpha.
    std::vector<double> some = low;
    for (int i = 0; i < 20; ++i) some[static_cast<std::size_t>(i)] = 5.0;
    CheckResult single;
    single.claim = "test";
    EvaluateProbabilityClaim(single, some, 3.0, delta, alpha);
    REQUIRE(single.verdict == Verdict::kFail);
    std::vector<TauClaim> family{Claim(1, some, 3.0)};
    for (int g = 2; g <= 40; ++g) family.push_back(Claim(g, low, 3.0));
    CheckResult r;
    r.claim = "test";
    EvaluateTauFamily(r, family, delta, alpha, ViolationRule::kAtOrAbove);
    CHECK(r.p_fail == Approx(std::min(1.0, 40.0 * single.p_fail)).epsilon(1e-12));
    CHECK(r.verdict == Verdict::kInconclusive);
  }
  SECTION("not applicable stays NOT-APPLICABLE whatever was seen") {
    CheckResult r;
    r.claim = "test";
    r.applicable = false;
    EvaluateTauFamily(r, {Claim(1, low, 0.5)}, delta, alpha, ViolationRule::kAtOrAbove);
    CHECK(r.verdict == Verdict::kNotApplicable);
    CHECK(r.violations == 200);
  }
  SECTION("an empty family is refused") {
    CheckResult r;
    CHECK_THROWS_AS(EvaluateTauFamily(r, {}, delta, alpha, ViolationRule::kAtOrAbove), InputError);
  }
}

TEST_CASE("ProbabilityChecksAreRegisteredUnderThePapersLabels", "[checks][registry]") {
  for (const char* label : {kEstimBoundLabel, kEstimBoundAllTimeLabel, kStabilityVaryingParamLabel,
                            kStabilityAllEpsilonLabel, kSimplifiedBoundLabel,
                            kCombinedMainResultLabel}) {
    INFO(label);
    const CheckSpec* spec = FindCheck(label);
    REQUIRE(spec != nullptr);
    CHECK(spec->kind == ClaimKind::kProbability);
  }
}

TEST_CASE("WithoutAPlantTheProbabilityChecksAreNotApplicable", "[checks]") {
  const CheckContext ctx = SmallContext(nullptr, 0.05);
  for (const char* label :
       {kEstimBoundLabel, kEstimBoundAllTimeLabel, kStabilityVaryingParamLabel,
        kStabilityAllEpsilonLabel, kSimplifiedBoundLabel, kCombinedMainResultLabel}) {
    const CheckResult r = RunCheck(ctx, label);  // the framework's "no plant" result
    CHECK(r.verdict == Verdict::kNotApplicable);
    CHECK(!r.applicable);
    CHECK(r.notes == kNoPlantNote);
    CHECK(r.claim == label);
  }
}

TEST_CASE("TheoremChecksAreNotApplicableOnThePapersPlantButStillReport",
          "[checks][theorem:stability-bound-all-epsilon][theorem:simplified-bound-v3]") {
  // Paper plant 1 fails assump:large-sat-level (margin -2.27, ERRATA): no eps.
  const Problem problem = PaperPlant1();
  const CheckContext ctx = SmallContext(&problem, 0.05);
  for (const char* label : {kStabilityAllEpsilonLabel, kSimplifiedBoundLabel}) {
    const CheckResult r = RunCheck(ctx, label);
    CHECK(r.verdict == Verdict::kNotApplicable);
    // The framework's one note line, first: the failing required assumption, then the
    // claim's own reason.
    CHECK(r.notes.rfind("NOT-APPLICABLE: assump:large-sat-level (", 0) == 0);
    CHECK(r.notes.find("; no admissible epsilon\n") != std::string::npos);
    CHECK(r.trials == ScaledTrials(problem.simulation.trials, 0.05));  // simulated anyway
    CHECK(std::isnan(r.bound));
    CHECK(std::isfinite(r.observed));
  }
  // The Markov step needs neither Assumption 4 (assump:large-sat-level) nor 5: it applies (||A|| = 1).
  const CheckResult m = RunCheck(ctx, kCombinedMainResultLabel);
  CHECK(m.applicable);
  CHECK(m.verdict != Verdict::kFail);
  CHECK(m.verdict != Verdict::kNotApplicable);
}

TEST_CASE("FrozenCheckOnThePapersPlantUsesHalfMqAndAGrowingBound",
          "[checks][prop:stability-random-varying-param]") {
  const Problem problem = PaperPlant1();
  const CheckResult r = CheckStabilityVaryingParam(SmallContext(&problem, 0.05));
  CHECK(r.applicable);  // the proposition needs no Assumption 4 (assump:large-sat-level)
  CHECK(r.verdict != Verdict::kFail);
  CHECK(r.notes.find("m_q/2") != std::string::npos);
}

TEST_CASE("ViolatingTrialsOfAPerturbedCheckReplayToViolations",
          "[checks][eqn:combined-main-result-2]") {
  const Problem problem = Example();
  CheckContext ctx = SmallContext(&problem, 0.03);
  const double factor = 0.05;
  ctx.perturb[kCombinedMainResultLabel] = factor;
  const CheckResult r = CheckCombinedMainResult(ctx);
  REQUIRE(r.verdict == Verdict::kFail);
  REQUIRE(!r.violation_trials.empty());
  const std::int64_t tau = ReportedTau(r);
  sim::Options o;
  o.trials = r.trials;
  o.horizon = problem.simulation.horizon;
  o.seed = StreamSeed(ctx.seed, kCombinedMainResultLabel, 0);
  o.estimation_error = false;
  o.grid_points_per_decade = kTauGridPointsPerDecade;
  for (std::int64_t trial : {r.violation_trials.front(), r.violation_trials.back()}) {
    const sim::Result one = sim::ReplayTrial(problem, o, trial, nullptr);
    std::size_t g = 0;
    while (one.tau_grid[g] != tau) ++g;
    CHECK(one.SubsampledNormAt(g)[0] >= r.bound);
  }
}

TEST_CASE("ProbabilityCheckResultsDependOnlyOnTheSeed", "[checks][eqn:combined-main-result-2]") {
  const Problem problem = Example();
  CheckContext one = SmallContext(&problem, 0.03), two = one;
  one.threads = 1;
  const CheckResult a = CheckCombinedMainResult(one), b = CheckCombinedMainResult(two);
  CHECK(a.observed == b.observed);
  CHECK(a.violations == b.violations);
  CHECK(a.p_pass == b.p_pass);
  two.seed = 12;
  CHECK(CheckCombinedMainResult(two).observed != a.observed);
}

}  // namespace
}  // namespace probability_checks_test
}  // namespace boundcheck::checks

namespace boundcheck::checks {
namespace probability_checks_test {
namespace {

TEST_CASE("EstimationChecksReportHonestlyWhenTheRequiredTIsNotSimulable",
          "[checks][prop:estim-bound][prop:estim-bound-all-time]") {
  // p = 0.002: c_T k/p^2 = 5e6, so the sample-size condition and T_0 need
  // T ~ 1e9 steps, far above the caps.
  Problem problem = Example();
  problem.bmsb.p = 0.002;
  const CheckContext ctx = SmallContext(&problem, 0.05);
  const CheckResult fixed = RunCheck(ctx, kEstimBoundLabel);  // the framework decides
  CHECK(fixed.verdict == Verdict::kNotApplicable);
  CHECK(fixed.notes.find("sample-size condition: needs T >=") != std::string::npos);
  CHECK(fixed.notes.find(fmt::format("at T = {},", problem.simulation.horizon)) != std::string::npos);
  CHECK(fixed.trials == ScaledTrials(kEstimBoundTrials, 0.05));  // simulated at the horizon
  CHECK(std::isfinite(fixed.observed));
  CHECK(fixed.slack > 0.0);
  const CheckResult all = RunCheck(ctx, kEstimBoundAllTimeLabel);
  CHECK(all.verdict == Verdict::kInconclusive);
  CHECK(all.applicable);
  CHECK(all.trials == 0);
  CHECK(all.notes.find("exceeds the simulable horizon cap") != std::string::npos);
}

}  // namespace
}  // namespace probability_checks_test
}  // namespace boundcheck::checks
