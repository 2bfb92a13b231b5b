// The empirical check of assump:bmsb (checks/bmsb_checks.h).
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "bounds/quantities.h"
#include "checks/bmsb_checks.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/sim/closed_loop.h"
#include "lib/sim/simulator.h"
#include "tests/test_support.h"

namespace boundcheck::checks {
namespace bmsb_checks_test {
namespace {

using testing::CommittedPlant;
// The search normalises its directions by one division: a few ulp off 1.
constexpr double kUnitNormTolerance = 1e-12;

// CI-sized options: a few histories, small samples (each test case a few seconds).
BmsbCheckOptions SmallOptions() {
  return {.histories = 6,
          .max_history_time = 200,
          .search_continuations = 300,
          .test_continuations = 1500,
          .random_directions = 100,
          .local_starts = 2,
          .local_evaluations = 100};
}

// The check of `problem` at `seed` with SmallOptions (its pairs in *detail).
CheckResult RunSmall(const Problem& problem, std::uint64_t seed, BmsbCheckDetail* detail) {
  CheckContext ctx;
  ctx.problem = &problem;
  ctx.seed = seed;
  return RunBmsbCheck(ctx, SmallOptions(), detail);
}

TEST_CASE("TheCheckContinuesTheSimulatorsHistoriesWithTheSimulatorsStepper", "[assump:bmsb]") {
  // The check takes its histories and continuations from lib/sim (sim::ClosedLoopStateAt,
  // sim::ClosedLoop): history h is trial h of the seed StreamSeed(seed, label, 0), so its
  // stage-2 continuation c replays (to rounding) the simulator's trajectory when given
  // the history's own stream. Here: the state at j of history 2 continued on trial 2's
  // stream is the simulator's X_{j+i} (Student-t W, outside assump:disturbance, too).
  for (const bool student_t : {false, true}) {
    INFO("student-t: " << student_t);
    const std::string text =
        student_t ? testing::StudentTExampleText() : testing::Slurp(CommittedPlant("example.toml"));
    const Problem problem = ParsePlantToml(text, "plant.toml");
    const std::uint64_t seed = StreamSeed(11, kBmsbLabel, 0);
    constexpr std::int64_t kHistory = 2, kJ = 9;
    constexpr int kSteps = 4;
    sim::Options o;
    o.trials = kHistory + 1;
    o.horizon = kJ + kSteps;
    o.seed = seed;
    o.estimation_error = false;
    sim::TrajectoryRecorder recorder;
    sim::ReplayTrial(problem, o, kHistory, &recorder);
    sim::ClosedLoopState state = sim::ClosedLoopStateAt(problem, seed, kHistory, kJ);
    const sim::ClosedLoop loop(problem);
    const sim::TrialStream stream(seed, kHistory);
    for (int i = 0; i < kSteps; ++i) {
      const Eigen::VectorXd z = loop.Step(state, stream);
      const sim::StepRecord& r = recorder.steps[static_cast<std::size_t>(kJ + i)];
      CHECK((z.head(2) - r.x).norm() <= testing::kClosedLoopTrajectoryTolerance);
      CHECK((z.tail(1) - r.u).norm() <= testing::kClosedLoopTrajectoryTolerance);
    }
  }
}

TEST_CASE("TheCheckIsAFunctionOfTheSeedOnly", "[assump:bmsb]") {
  // The histories run in parallel (ctx.threads): one thread, two and more threads than
  // histories give the same pairs, in history order, and the same verdict numbers.
  const Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  BmsbCheckOptions o = SmallOptions();
  o.histories = 3;
  o.test_continuations = 200;
  o.search_continuations = 50;
  CheckContext ctx;
  ctx.problem = &problem;
  ctx.seed = 4;
  ctx.threads = 1;
  BmsbCheckDetail a;
  const CheckResult ra = RunBmsbCheck(ctx, o, &a);
  for (const int threads : {1, 2, 5}) {
    INFO("threads " << threads);
    ctx.threads = threads;
    BmsbCheckDetail b;
    const CheckResult rb = RunBmsbCheck(ctx, o, &b);
    REQUIRE(a.pairs.size() == b.pairs.size());
    for (std::size_t h = 0; h < a.pairs.size(); ++h) {
      CHECK(b.pairs[h].history == static_cast<int>(h));
      CHECK(a.pairs[h].j == b.pairs[h].j);
      CHECK(a.pairs[h].hits == b.pairs[h].hits);
      CHECK(a.pairs[h].zeta == b.pairs[h].zeta);
      CHECK(a.pairs[h].search_frequency == b.pairs[h].search_frequency);
    }
    CHECK(a.worst == b.worst);
    CHECK(ra.p_pass == rb.p_pass);
    CHECK(ra.p_fail == rb.p_fail);
    CHECK(ra.observed == rb.observed);
  }
}

TEST_CASE("EmpiricalSmallBallProbabilitiesPassOnTheCertifiedExample", "[assump:bmsb]") {
  const Problem problem = LoadPlantFile(CommittedPlant("example-certified.toml"));
  BmsbCheckDetail detail;
  const CheckResult r = RunSmall(problem, 11, &detail);
  INFO(r.notes);
  CHECK(r.claim == "assump:bmsb");
  CHECK(r.kind == ClaimKind::kProbability);
  CHECK(detail.constants.source == "certified");
  CHECK(r.bound == detail.constants.p);
  CHECK(r.verdict == Verdict::kPass);
  CHECK(r.violations == 0);
  CHECK(r.p_pass < r.alpha);
  CHECK(r.interval_lo > r.bound);
  CHECK(r.slack > 1.0);
  REQUIRE(detail.pairs.size() == 6);
  CHECK(detail.pairs.front().j == 0);
  for (const BmsbPair& pair : detail.pairs) {
    CHECK(std::abs(pair.zeta.norm() - 1.0) < kUnitNormTolerance);
    CHECK(pair.trials == 1500);
    CHECK(pair.lower <= static_cast<double>(pair.hits) / pair.trials);
    CHECK(pair.upper >= static_cast<double>(pair.hits) / pair.trials);
  }
  // The search found directions much worse than a typical one: the worst stage-1
  // frequency is well below 1 (the i = 1 term can be made 0 by zeta_x orthogonal to X_j).
  CHECK(detail.pairs[detail.worst].search_frequency < 0.9);
}

TEST_CASE("InflatedPFailsTheEmpiricalCheck", "[assump:bmsb]") {
  const Problem problem = LoadPlantFile(CommittedPlant("example-certified.toml"));
  const bounds::Quantities q = bounds::ComputeQuantities(problem);
  BmsbCheckOptions options = SmallOptions();
  options.constants =
      BmsbConstants{*q.bmsb_k, *q.Gamma_sb, *q.bmsb_p, bounds::ToString(q.bmsb_source)};
  CheckContext ctx;
  ctx.problem = &problem;
  ctx.seed = 12;
  // Factor 2.5 lifts p above the true worst small-ball probability (about (k-1)/k
  // times the Gaussian tail, found by the search) while keeping it below 1.
  constexpr double kFactor = 2.5;
  REQUIRE(kFactor * *q.bmsb_p < 1.0);
  ctx.perturb[kBmsbLabel] = kFactor;
  const CheckResult r = RunBmsbCheck(ctx, options);
  INFO(r.notes);
  CHECK(r.verdict == Verdict::kFail);
  CHECK(r.bound == kFactor * *q.bmsb_p);
  CHECK(r.p_fail < ctx.alpha);
  CHECK(r.interval_hi < r.bound);
  CHECK(r.violations >= 1);
  REQUIRE(r.violating_point.has_value());
  CHECK(r.violating_point->size() == 3);
  CHECK(r.slack < 1.0);

  // p above 1 is a claim no probability satisfies.
  ctx.perturb[kBmsbLabel] = 1.5 / *q.bmsb_p;
  const CheckResult impossible = RunBmsbCheck(ctx, options);
  CHECK(impossible.verdict == Verdict::kFail);
  CHECK(impossible.p_fail == 0.0);
}

TEST_CASE("ThePropagatedCertificatePassesOnTheInformativeCornerAndInflatedPFails",
          "[assump:bmsb]") {
  // reports/plants/informative-corner.toml: sigma_W = 3e-5, certified with the propagated
  // directions (docs/bmsb-certificate.md section 13), whose p the noise alone could not give.
  const Problem problem = LoadPlantFile(CommittedPlant("informative-corner.toml"));
  BmsbCheckDetail detail;
  const CheckResult r = RunSmall(problem, 14, &detail);
  INFO(r.notes);
  CHECK(detail.constants.source == "certified, propagated directions");
  CHECK(r.notes.find("certified, propagated directions") != std::string::npos);
  CHECK(detail.constants.p > 0.2);
  CHECK(r.verdict == Verdict::kPass);
  CHECK(r.interval_lo > r.bound);
  // Negative control: the worst pair's frequency is about 2/3 (zeta = (1, 0) at a j where
  // c_j cancels X_j: the i = 1 term is 0, the later ones |V| >= gamma_x); factor 3 lifts
  // p = 0.28 to 0.85, above it.
  constexpr double kFactor = 3.0;
  REQUIRE(kFactor * detail.constants.p < 1.0);
  CheckContext ctx;
  ctx.problem = &problem;
  ctx.seed = 14;
  ctx.perturb[kBmsbLabel] = kFactor;
  const CheckResult inflated = RunBmsbCheck(ctx, SmallOptions());
  INFO(inflated.notes);
  CHECK(inflated.verdict == Verdict::kFail);
  CHECK(inflated.bound == kFactor * detail.constants.p);
  CHECK(inflated.p_fail < ctx.alpha);
  CHECK(inflated.interval_hi < inflated.bound);
}

TEST_CASE("BmsbCheckIsRegisteredAndNeedsAPlant", "[assump:bmsb]") {
  const CheckSpec* spec = FindCheck(kBmsbLabel);
  REQUIRE(spec != nullptr);
  CHECK(spec->kind == ClaimKind::kProbability);
  CheckContext ctx;  // no plant
  const RunReport run = RunChecks(ctx, {kBmsbLabel});
  REQUIRE(run.results.size() == 1);
  CHECK(run.results[0].verdict == Verdict::kNotApplicable);
  CHECK_THROWS_AS(RunBmsbCheck(ctx, SmallOptions()), InputError);
  BmsbCheckOptions bad = SmallOptions();
  bad.histories = 0;
  const Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  ctx.problem = &problem;
  CHECK_THROWS_AS(RunBmsbCheck(ctx, bad), InputError);
  CHECK_THROWS_AS(ScaledBmsbCheckOptions(0.0), InputError);
  CHECK(ScaledBmsbCheckOptions(0.01).histories == 4);
}

TEST_CASE("CertifiedAlternativeOfAHandGivenPlantIsCheckedAndItsNegativeControlFails", "[assump:bmsb]") {
  // example.toml gives (k, Gamma_sb, p) by hand; assump:bmsb/certificate tests the
  // certificate boundcheck offers beside them (bounds::Quantities::bmsb_certified).
  const Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  const bounds::Quantities q = bounds::ComputeQuantities(problem, {.certified_alternative = true});
  REQUIRE(q.bmsb_source == bounds::BmsbSource::kGiven);
  REQUIRE(q.bmsb_certified != nullptr);
  const bounds::Quantities& a = *q.bmsb_certified;
  BmsbCheckOptions options = SmallOptions();
  options.constants = BmsbConstants{*a.bmsb_k, *a.Gamma_sb, *a.bmsb_p, "certified alternative"};
  options.label = kBmsbCertificateLabel;
  CheckContext ctx;
  ctx.problem = &problem;
  ctx.seed = 13;
  const CheckResult r = RunBmsbCheck(ctx, options);
  INFO(r.notes);
  CHECK(r.claim == kBmsbCertificateLabel);
  CHECK(r.bound == *a.bmsb_p);
  CHECK(r.verdict == Verdict::kPass);
  // Negative control: --perturb assump:bmsb/certificate=2.5 (not assump:bmsb) must FAIL.
  ctx.perturb[kBmsbLabel] = 2.5;
  CHECK(RunBmsbCheck(ctx, options).verdict == Verdict::kPass);
  ctx.perturb[kBmsbCertificateLabel] = 2.5;
  REQUIRE(2.5 * *a.bmsb_p < 1.0);
  const CheckResult inflated = RunBmsbCheck(ctx, options);
  CHECK(inflated.verdict == Verdict::kFail);
  CHECK(inflated.bound == 2.5 * *a.bmsb_p);
}

TEST_CASE("CertificateCheckIsNotApplicableWhenThePlantCertifiesItself", "[assump:bmsb]") {
  const CheckSpec* spec = FindCheck(kBmsbCertificateLabel);
  REQUIRE(spec != nullptr);
  CHECK(spec->kind == ClaimKind::kProbability);
  CheckContext ctx;
  const RunReport none = RunChecks(ctx, {kBmsbCertificateLabel});
  REQUIRE(none.results.size() == 1);
  CHECK(none.results[0].verdict == Verdict::kNotApplicable);
  const Problem certified = LoadPlantFile(CommittedPlant("example-certified.toml"));
  ctx.problem = &certified;
  const RunReport self = RunChecks(ctx, {kBmsbCertificateLabel});
  REQUIRE(self.results.size() == 1);
  CHECK(self.results[0].verdict == Verdict::kNotApplicable);
  CHECK(self.results[0].notes.find("certify = true") != std::string::npos);
  Problem student = LoadPlantFile(CommittedPlant("example.toml"));
  student.w_law = DisturbanceLaw::kStudentT;
  student.w_dof = 5.0;
  ctx.problem = &student;
  const RunReport refused = RunChecks(ctx, {kBmsbCertificateLabel});
  REQUIRE(refused.results.size() == 1);
  CHECK(refused.results[0].verdict == Verdict::kNotApplicable);
  CHECK(refused.results[0].notes.find("no certified alternative") != std::string::npos);
}

}  // namespace
}  // namespace bmsb_checks_test
}  // namespace boundcheck::checks
