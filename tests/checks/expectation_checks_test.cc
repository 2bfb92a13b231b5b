#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "checks/check.h"
#include "checks/expectation_checks.h"
#include "checks/registry.h"
#include "lib/linalg.h"
#include "lib/plant_file.h"
#include "lib/problem.h"
#include "tests/support/example_plants.h"
#include "lib/sim/simulator.h"
#include "lib/stats.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck::checks {
namespace expectation_checks_test {
namespace {

// Monte Carlo and search effort of these tests: 5% of the defaults (5000
// one-block samples per instance, 1000 trajectories per multi-step
// instance), enough for PASS on these plants, and fast.
constexpr double kTestSizeScale = 0.05;

Problem ExamplePlant() { return testing::ExamplePlantFile(); }

// A scalar plant where every assumption holds: A = 0.9, B = 1, W ~ N(0, 0.01),
// u_max = 1, C = 0.4, kappa = 1.
Problem ScalarPlant() { return testing::ScalarTestPlant(); }

Eigen::VectorXd Vec2(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

CheckContext TestContext(const Problem* problem) {
  return testing::TestContext(problem, 29, kTestSizeScale);
}

using testing::LabelledCheck;

const LabelledCheck kCases[] = {
    {kDriftConditionsLabel, CheckDriftConditions},
    {kMultiStepDriftLabel, CheckMultiStepDriftBound},
};

TEST_CASE("FrozenDeterministicPartIsTheNoiseFreeBlockMap",
          "[checks][eqn:parameterized-closed-loop-system]") {
  const Problem p = ExamplePlant();
  const DriftModel model = BuildDriftModel(p);
  REQUIRE(model.defined);
  Eigen::MatrixXd Abar = p.A, Bbar = p.B;
  Abar(0, 1) += 1e-3;
  Bbar(1, 0) -= 2e-3;
  const sim::BlockMap map(p, Abar, Bbar, 5, /*disable_disturbance=*/true,
                          /*disable_excitation=*/true);
  const Eigen::MatrixXd gbar = DeadbeatGain(Abar, Bbar, p.kappa);
  constexpr double kRoundingTol = 1e-12;  // kappa = 2 plant steps vs one matrix product
  for (const Eigen::VectorXd& x : {Vec2(0.1, -0.2), Vec2(3.0, 1.0), Vec2(-40.0, 25.0)}) {
    CHECK((map.Next(x, 0, 0) - DeterministicPart(model, gbar, x)).norm() <=
          kRoundingTol * (1.0 + x.norm()));
  }
  // On K with the true parameter the deadbeat control cancels the state
  // (eqn:lemma-stability-deterministic-param-5).
  const Eigen::VectorXd e1 = Vec2(1.0, 0.0);
  const Eigen::VectorXd inside = 0.5 * model.D / (model.g * e1).norm() * e1;
  CHECK(DeterministicPart(model, model.g, inside).norm() <= kRoundingTol);
}

TEST_CASE("ControlErrorSupBoundDominatesTheControlError", "[checks][lemma:control-error]") {
  const Problem p = ExamplePlant();
  const DriftModel model = BuildDriftModel(p);
  REQUIRE(model.defined);
  Eigen::MatrixXd Abar = p.A, Bbar = p.B;
  Abar(1, 0) += model.drift.m_q;
  const Eigen::MatrixXd gbar = DeadbeatGain(Abar, Bbar, p.kappa);
  const double bound = ControlErrorSupBound(model, gbar);
  CHECK(bound < 2.0 * model.D);  // the non-trivial branch
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double angle = 6.283185307179586 * k / 2000.0;
    for (double r : {0.1, 0.5, 1.0, 2.0, 5.0}) {
      const Eigen::VectorXd x = r * Vec2(std::cos(angle), std::sin(angle));
      worst = std::max(worst, (Sat(-(gbar * x), model.D) - Sat(-(model.g * x), model.D)).norm());
    }
  }
  CHECK(worst > 0.0);
  CHECK(worst <= bound);
}

// The variance bounds are what lets these checks PASS, so they must really
// bound E e^{2|Z_tau|}: compare with a Monte Carlo estimate (a mean of N
// samples, which underestimates heavy tails, so this is a consistency check
// and the factor is a true margin, not sampling noise).
TEST_CASE("SecondMomentBoundsDominateMonteCarloEstimates",
          "[checks][lemma:stability-deterministic-param]") {
  const Problem p = ExamplePlant();
  const DriftModel model = BuildDriftModel(p);
  REQUIRE(model.variance_bounds);
  FrozenInstance inst;
  inst.A_bar = p.A;
  inst.A_bar(0, 0) += 0.5 * model.drift.m_q;
  inst.B_bar = p.B;
  inst.z = Vec2(2.0, -1.0);
  inst.eps = model.drift.m_q;
  constexpr int kTaus = 6;
  constexpr std::int64_t kSamples = 4000;
  const std::vector<double> norms = SampleFrozenNorms(p, inst, 11, kSamples, kTaus, 1);
  const Eigen::MatrixXd gbar = DeadbeatGain(inst.A_bar, inst.B_bar, p.kappa);
  const double shift = inst.z.norm();
  for (int tau = 1; tau <= kTaus; ++tau) {
    double sum = 0.0;
    for (std::int64_t i = 0; i < kSamples; ++i) {
      sum += std::exp(2.0 * (norms[static_cast<std::size_t>(i * kTaus + tau - 1)] - shift));
    }
    INFO("tau = " << tau);
    CHECK(std::log(sum / kSamples) < LogSecondMomentBound(model, gbar, inst.z, tau, shift));
  }
}

TEST_CASE("MultiStepBoundIsTheGeometricDriftRecursion",
          "[checks][eqn:deterministic-param-bounds]") {
  const Problem p = ExamplePlant();
  const DriftModel model = BuildDriftModel(p);
  const double eps = model.epsilons.at(0);
  const double lambda = bounds::Lambda(model.drift, eps), beta = bounds::Beta(model.drift, eps);
  const double norm_z = 1.5;
  double b = std::exp(norm_z);  // tau = 0
  for (int tau = 0; tau <= 8; ++tau) {
    INFO("tau = " << tau);
    CHECK(std::exp(LogMultiStepBound(model, eps, norm_z, tau, 0.0)) == Approx(b).epsilon(1e-12));
    // The shift only rescales.
    CHECK(LogMultiStepBound(model, eps, norm_z, tau, norm_z) ==
          Approx(LogMultiStepBound(model, eps, norm_z, tau, 0.0) - norm_z).margin(1e-12));
    b = lambda * b + beta;
  }
}

// Runs BODY(c, p) for every check c of kCases on each plant p, the example plant
// and the scalar plant, with the check's label and the plant's name in the messages.
template <class Body>
void ForEachCheckOnBothPlants(const Body& body) {
  const Problem example = ExamplePlant(), scalar = ScalarPlant();
  for (const LabelledCheck& c : kCases) {
    for (const Problem* p : {&example, &scalar}) {
      INFO(c.label << " on " << p->name);
      body(c, p);
    }
  }
}

TEST_CASE("ExpectationChecksPassOnTheExamplePlantAndAScalarPlant",
          "[checks][lemma:stability-deterministic-param][eqn:deterministic-param-bounds]") {
  ForEachCheckOnBothPlants([](const LabelledCheck& c, const Problem* p) {
    const CheckResult r = c.run(TestContext(p));
    CHECK(r.claim == c.label);
    CHECK(r.kind == ClaimKind::kExpectation);
    CHECK(r.applicable);
    CHECK(r.verdict == Verdict::kPass);
    CHECK(r.p_pass <= r.alpha);
    CHECK(r.p_fail == 1.0);  // no truncated mean is anywhere near the bound
    CHECK(r.slack > 1.0);
    CHECK(r.observed <= r.interval_hi);
    CHECK(r.interval_lo <= r.observed);
    CHECK(r.trials > 0);
  });
}

// The paper's plant 1 fails assump:large-sat-level, which these claims do not
// need: they apply, with lambda > 1.
TEST_CASE("ExpectationChecksApplyToThePapersPlantOne",
          "[checks][lemma:stability-deterministic-param][eqn:deterministic-param-bounds]") {
  const Problem p = sim::Plant1Problem();
  for (const LabelledCheck& c : kCases) {
    INFO(c.label);
    const CheckResult r = c.run(TestContext(&p));
    CHECK(r.applicable);
    CHECK(r.verdict != Verdict::kFail);
    CHECK(r.notes.find("assump:large-sat-level fails") != std::string::npos);
  }
}

TEST_CASE("ExpectationChecksFailWhenTheirBoundIsScaledBelowTheMean",
          "[checks][lemma:stability-deterministic-param][eqn:deterministic-param-bounds]") {
  ForEachCheckOnBothPlants([](const LabelledCheck& c, const Problem* p) {
    CheckContext ctx = TestContext(p);
    const CheckResult pass = c.run(ctx);
    const double factor = 0.5 / pass.slack;  // half the largest observed mean/bound
    ctx.perturb[c.label] = factor;
    const CheckResult fail = c.run(ctx);
    CHECK(fail.verdict == Verdict::kFail);
    CHECK(fail.perturb_factor == factor);
    CHECK(fail.p_fail < fail.alpha);
    CHECK(fail.interval_lo > fail.bound);
    CHECK(fail.slack == Approx(0.5).epsilon(1e-12));
  });
}

TEST_CASE("ExpectationChecksAreNotApplicableOutsideTheirAssumptions",
          "[checks][lemma:stability-deterministic-param][eqn:deterministic-param-bounds]") {
  Problem student = ScalarPlant();
  student.w_law = DisturbanceLaw::kStudentT;  // not sub-Gaussian (assump:disturbance)
  student.w_dof = 5.0;
  Problem big_A = ScalarPlant();
  big_A.A = Eigen::MatrixXd::Constant(1, 1, 1.1);  // ||A|| > 1 (assump:reachable)
  for (const LabelledCheck& c : kCases) {
    for (const Problem* p : {&student, &big_A}) {
      INFO(c.label << (p == &student ? " with Student-t W" : " with ||A|| > 1"));
      const CheckResult r = RunCheck(TestContext(p), c.label);  // the framework decides
      CHECK(r.verdict == Verdict::kNotApplicable);
      CHECK(!r.applicable);
      CHECK(r.trials > 0);  // it still ran
      CHECK(r.notes.find("NOT-APPLICABLE") != std::string::npos);
    }
  }
  Problem singular = ScalarPlant();
  singular.A = Eigen::MatrixXd::Zero(1, 1);  // ERRATA F5: m_q undefined, nothing to simulate
  const CheckResult r = RunCheck(TestContext(&singular), kDriftConditionsLabel);
  CHECK(r.verdict == Verdict::kNotApplicable);
  CHECK(r.trials == 0);
  CHECK(r.notes.rfind("NOT-APPLICABLE: ", 0) == 0);
  CHECK(RunCheck(TestContext(nullptr), kDriftConditionsLabel).verdict == Verdict::kNotApplicable);
}

TEST_CASE("ExpectationChecksAreReproducibleAndIndependentOfThreads",
          "[checks][lemma:stability-deterministic-param][eqn:deterministic-param-bounds]") {
  const Problem p = ExamplePlant();
  for (const LabelledCheck& c : kCases) {
    INFO(c.label);
    CheckContext ctx = TestContext(&p);
    const CheckResult one = testing::CheckSameResultOnThreads(c.run, ctx, 3);
    ctx.seed += 1;
    CHECK(c.run(ctx).observed != one.observed);
  }
}

TEST_CASE("ExpectationChecksAreRegisteredUnderThePapersLabels", "[checks]") {
  for (const LabelledCheck& c : kCases) {
    const CheckSpec* spec = FindCheck(c.label);
    REQUIRE(spec != nullptr);
    CHECK(spec->kind == ClaimKind::kExpectation);
  }
}

}  // namespace
}  // namespace expectation_checks_test
}  // namespace boundcheck::checks
