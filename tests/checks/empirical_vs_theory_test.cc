// CI statistical tests of the probability claims: on plants where the
// theorem's assumptions hold, the empirical failure rate is not significantly
// above the claimed one (no check FAILs), and every check FAILs once its bound
// is scaled below what is observed (the negative controls). Also
// `boundcheck check` end to end: exit 1 with --perturb, 0 without.
//
// Sizes: small but honest (each check at its own fixed seed; the whole file
// runs in well under 2 minutes on 2 shared cores). The all-time check on
// example.toml needs a horizon of 2 T_0 = 4.3e6 steps per trial, so it runs
// with a handful of trials only; the scalar plant (T_0 = 1.8e5, certified
// BMSB constants) carries more trials.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "bounds/bmsb.h"
#include "bounds/quantities.h"
#include "checks/check.h"
#include "checks/probability_checks.h"
#include "checks/registry.h"
#include "lib/plant_file.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck::checks {
namespace empirical_vs_theory_test {
namespace {

Problem Example() { return testing::ExamplePlantFile(); }

// A scalar plant where every assumption of the theorem holds: |a| <= 1,
// Assumption 4 (assump:large-sat-level) with margin 0.46 (D |b| = 0.7 > M_Vbar + M_Wbar = 0.235), and
// BMSB constants CERTIFIED by bounds::CertifyBmsbForProblem (k = 3,
// Gamma_sb = diag(0.02^2, 0.05^2), p ~ 0.167), so T_0 ~ 1.8e5.
Problem ScalarPlant() {
  Problem p = testing::ScalarTestPlant();
  p.name = "scalar-test";
  p.C = 0.3;
  p.B0 = Eigen::MatrixXd::Constant(1, 1, 0.8);
  p.delta = 0.05;
  p.simulation.trials = 1000;
  p.simulation.horizon = 10000;
  p.simulation.seed = 1;
  const bounds::BmsbCertificate cert = bounds::CertifyBmsbForProblem(p, 3, 0.02, 0.05);
  p.bmsb.k = cert.k;
  p.bmsb.Gamma_sb = cert.GammaSb(1);
  p.bmsb.p = cert.p;
  return p;
}

struct ClaimCase {
  const char* label;
  // Scale of the trial counts in CI (example.toml, scalar plant).
  double scale_example;
  double scale_scalar;
  // A factor far below the observed slack on both plants (see docs/checker.md
  // for the slacks at the default sizes): the theorem bounds are ~1e17.
  double failing_factor;
};

const ClaimCase kCases[] = {
    {kEstimBoundLabel, 0.1, 0.25, 1e-6},
    {kEstimBoundAllTimeLabel, 0.01, 0.05, 1e-7},
    {kStabilityVaryingParamLabel, 0.2, 0.2, 1e-2},
    {kStabilityAllEpsilonLabel, 0.2, 0.2, 1e-19},
    {kSimplifiedBoundLabel, 0.2, 0.2, 1e-19},
    {kCombinedMainResultLabel, 0.2, 0.2, 1e-2},
};

CheckContext Context(const Problem& problem, double scale) {
  CheckContext ctx;
  ctx.problem = &problem;
  ctx.seed = 2024;
  ctx.threads = 2;
  ctx.size_scale = scale;
  return ctx;
}

TEST_CASE("CertifiablePlantsHaveTheTheoremsAssumptions", "[checks][empirical]") {
  for (const Problem& p : {Example(), ScalarPlant()}) {
    INFO(p.name);
    const bounds::Quantities q = bounds::ComputeQuantities(p);
    CHECK(q.TheoremApplies());
    REQUIRE(q.T0.has_value());
    CHECK(*q.T0 < 3'000'000);
  }
}

// Runs the listed claims at factor 1 (must not FAIL) and scaled down (must FAIL).
void RunOnPlant(const Problem& problem, bool example, const std::vector<std::string>& labels) {
  for (const ClaimCase& c : kCases) {
    if (std::find(labels.begin(), labels.end(), c.label) == labels.end()) continue;
    INFO(problem.name << ": " << c.label);
    const double scale = example ? c.scale_example : c.scale_scalar;
    const CheckSpec* spec = FindCheck(c.label);
    REQUIRE(spec != nullptr);
    // Factor 1: the empirical failure rate is not above the claimed one.
    const CheckResult ok = RunCheck(Context(problem, scale), c.label);
    CHECK(ok.applicable);
    CHECK(ok.verdict != Verdict::kFail);
    CHECK(ok.verdict != Verdict::kNotApplicable);
    CHECK(ok.violations == 0);
    CHECK(ok.slack > 1.0);
    CHECK(ok.trials >= kMinTrials);
    // Negative control: the bound scaled below what is observed must FAIL.
    CheckContext ctx = Context(problem, scale);
    ctx.perturb[c.label] = c.failing_factor;
    const CheckResult bad = spec->run(ctx);
    CHECK(bad.verdict == Verdict::kFail);
    CHECK(bad.perturb_factor == c.failing_factor);
    CHECK(bad.violations > 0);
    CHECK(!bad.violation_trials.empty());
    CHECK(bad.slack < 1.0);
  }
}

const std::vector<std::string> kStabilityLabels = {kStabilityVaryingParamLabel,
                                                   kStabilityAllEpsilonLabel, kSimplifiedBoundLabel,
                                                   kCombinedMainResultLabel};

TEST_CASE("EstimBoundDoesNotFailOnExampleTomlAndFailsWhenScaledDown",
          "[checks][empirical][prop:estim-bound]") {
  RunOnPlant(Example(), true, {kEstimBoundLabel});
}

TEST_CASE("EstimBoundAllTimeDoesNotFailOnExampleTomlAndFailsWhenScaledDown",
          "[checks][empirical][prop:estim-bound-all-time]") {
  RunOnPlant(Example(), true, {kEstimBoundAllTimeLabel});
}

TEST_CASE("StabilityClaimsDoNotFailOnExampleTomlAndFailWhenScaledDown",
          "[checks][empirical][prop:stability-random-varying-param]"
          "[theorem:stability-bound-all-epsilon][theorem:simplified-bound-v3]"
          "[eqn:combined-main-result-2]") {
  RunOnPlant(Example(), true, kStabilityLabels);
}

TEST_CASE("EstimationClaimsDoNotFailOnACertifiedScalarPlantAndFailWhenScaledDown",
          "[checks][empirical][prop:estim-bound][prop:estim-bound-all-time]") {
  RunOnPlant(ScalarPlant(), false, {kEstimBoundLabel, kEstimBoundAllTimeLabel});
}

TEST_CASE("StabilityClaimsDoNotFailOnACertifiedScalarPlantAndFailWhenScaledDown",
          "[checks][empirical][prop:stability-random-varying-param]"
          "[theorem:stability-bound-all-epsilon][theorem:simplified-bound-v3]"
          "[eqn:combined-main-result-2]") {
  RunOnPlant(ScalarPlant(), false, kStabilityLabels);
}

TEST_CASE("AllTimeCheckSeesEveryStepBetweenT0AndTheHorizon", "[checks][prop:estim-bound-all-time]") {
  // A factor that puts the bound below the error at T_0 only: the earliest
  // violation (every-step curve) is at T_0 exactly, never before it.
  const Problem problem = ScalarPlant();
  const bounds::Quantities q = bounds::ComputeQuantities(problem);
  CheckContext ctx = Context(problem, 0.02);
  ctx.perturb[kEstimBoundAllTimeLabel] = 1e-7;
  const CheckResult r = CheckEstimBoundAllTime(ctx);
  REQUIRE(r.verdict == Verdict::kFail);
  CHECK(r.notes.find(fmt::format("earliest violation at T = {}", *q.T0)) != std::string::npos);
}

// `boundcheck check`, run as a process.
int ExitCodeOf(const std::string& args) {
  const std::string cmd = std::string(BOUNDCHECK_BINARY) + " check " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_CASE("CheckCommandExitsOneWithAPerturbedClaimAndZeroWithout", "[checks][cli]") {
  const std::string plant = std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example.toml";
  const std::string base = plant + " --claims " + kCombinedMainResultLabel + "," +
                           kStabilityVaryingParamLabel + " --scale 0.1 --threads 2";
  CHECK(ExitCodeOf(base) == 0);
  CHECK(ExitCodeOf(base + " --perturb " + kCombinedMainResultLabel + "=0.001") == 1);
}

}  // namespace
}  // namespace empirical_vs_theory_test
}  // namespace boundcheck::checks
