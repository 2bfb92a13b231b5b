#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "bounds/estim_bound_all_time.h"
#include "bounds/perturbation.h"
#include "bounds/quantities.h"
#include "bounds/stability.h"
#include "checks/check.h"
#include "checks/deterministic_checks.h"
#include "checks/registry.h"
#include "lib/linalg.h"
#include "lib/plant_file.h"
#include "lib/problem.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck::checks {
namespace deterministic_checks_test {
namespace {

// Search effort of these tests (the defaults are for size_scale 1): a tenth
// keeps each case well below a second.
constexpr double kTestSizeScale = 0.1;
// A violating point is rebuilt from its reported coordinates; the ball points
// are built with one division, so admissibility holds to this relative tolerance.
constexpr double kBallTol = 1e-12;

Problem ExamplePlant() { return testing::ExamplePlantFile(); }

// A scalar plant where every assumption holds (Assumption 4, assump:large-sat-level, with margin 0.31):
// A = 0.9, B = 1, W ~ N(0, 0.01), u_max = 1, C = 0.4, kappa = 1, BMSB given.
Problem ScalarPlant() {
  Problem p = testing::ScalarTestPlant();
  p.bmsb.k = 1;
  p.bmsb.Gamma_sb = 0.01 * Eigen::MatrixXd::Identity(2, 2);
  p.bmsb.p = 0.1;
  p.delta = 0.05;
  return p;
}

CheckContext TestContext(const Problem* problem) {
  return testing::TestContext(problem, 23, kTestSizeScale);
}

using testing::CheckFn;
using testing::LabelledCheck;

const LabelledCheck kAdversarialCases[] = {
    {kControlErrorSimplifiedLabel, CheckControlErrorSimplified},
    {kControlErrorLabel, CheckControlError},
    {kMatrixPowerLabel, CheckMatrixPowerLemma},
    {kMatrixPowerProductLabel, CheckMatrixPowerProductLemma},
};

TEST_CASE("AdversarialChecksPassOnTheExamplePlantAScalarPlantAndWithoutAPlant",
          "[checks][lemma:control-error-simplified][lemma:control-error]"
          "[lemma:perturb-bound-matrix-power][lemma:perturb-matrix-power-product]") {
  const Problem example = ExamplePlant(), scalar = ScalarPlant();
  for (const LabelledCheck& c : kAdversarialCases) {
    for (const Problem* problem : {&example, &scalar, static_cast<const Problem*>(nullptr)}) {
      INFO(c.label << " on " << (problem ? problem->name : "no plant"));
      const CheckResult r = c.run(TestContext(problem));
      testing::CheckDeterministicPass(r, c.label);
      CHECK(r.applicable);
      CHECK(r.perturb_factor == 1.0);
    }
  }
}

TEST_CASE("AdversarialChecksFailWhenTheirBoundIsScaledBelowTheWorstCase",
          "[checks][lemma:control-error-simplified][lemma:control-error]"
          "[lemma:perturb-bound-matrix-power][lemma:perturb-matrix-power-product]") {
  const Problem example = ExamplePlant();
  for (const LabelledCheck& c : kAdversarialCases) {
    INFO(c.label);
    CheckContext ctx = TestContext(&example);
    const CheckResult pass = c.run(ctx);
    REQUIRE(pass.verdict == Verdict::kPass);
    // Half of the worst LHS/RHS found: the same (seeded) search finds that point again.
    const double factor = 0.5 / pass.slack;
    ctx.perturb[c.label] = factor;
    testing::CheckDeterministicFailure(c.run(ctx), factor);
  }
}

// For a scalar plant (kappa = 1) g = A/B, and the supremum of the control
// error over x is D (1 - min(g, gbar)/max(g, gbar)) (attained where the
// larger gain just saturates), so over the eps-box it is
//   D max(1 - g/gmax, 1 - gmin/g),  gmax = (A + eps)/(B - eps), gmin = (A - eps)/(B + eps).
TEST_CASE("ControlErrorSearchFindsTheExactScalarSupremum", "[checks][lemma:control-error]") {
  const double A = 0.8, B = 1.3, D = 2.0, eps = 0.05;
  const Eigen::MatrixXd Am = Eigen::MatrixXd::Constant(1, 1, A),
                        Bm = Eigen::MatrixXd::Constant(1, 1, B);
  const double g = A / B, gmax = (A + eps) / (B - eps), gmin = (A - eps) / (B + eps);
  const double sup = D * std::max(1.0 - g / gmax, 1.0 - gmin / g);
  const bounds::PerturbationBounds pb(Am, Bm, 1);
  REQUIRE(eps < *pb.q1());
  const AdversarialInstance inst =
      ControlErrorInstance("scalar", Am, Bm, 1, D, eps, pb.Q2(eps, D), true);
  const CheckResult r = RunAdversarialCheck(TestContext(nullptr), kControlErrorLabel, "scalar",
                                            {inst}, DefaultAdversarialBudget(kTestSizeScale));
  CHECK(r.verdict == Verdict::kPass);
  constexpr double kSearchTol = 1e-6;  // Subplex converges on a 1-D kink to far better than this
  CHECK(r.observed == Approx(sup).epsilon(kSearchTol));
  CHECK(r.observed <= sup * (1.0 + 1e-12));
  CHECK(r.bound == Approx(pb.Q2(eps, D)).epsilon(1e-12));
}

TEST_CASE("ControlErrorCounterexampleIsAdmissibleAndViolatesTheScaledBound",
          "[checks][lemma:control-error-simplified]") {
  const Problem p = ExamplePlant();
  const bounds::PerturbationConstants c = bounds::ComputePerturbationConstants(p.A, p.B, p.kappa);
  REQUIRE(c.defined);
  const double eps = c.m_q, rhs = bounds::ControlErrorBoundSimplified(c, p.D(), eps);
  const AdversarialInstance inst =
      ControlErrorInstance("example", p.A, p.B, p.kappa, p.D(), eps, rhs, true);
  CheckContext ctx = TestContext(nullptr);
  constexpr double kFactor = 1e-3;  // the bound is loose by ~130 on this plant
  ctx.perturb[kControlErrorSimplifiedLabel] = kFactor;
  const CheckResult r = RunAdversarialCheck(ctx, kControlErrorSimplifiedLabel, "example", {inst},
                                            DefaultAdversarialBudget(kTestSizeScale));
  REQUIRE(r.verdict == Verdict::kFail);
  REQUIRE(r.violating_point.has_value());
  const Eigen::VectorXd& v = *r.violating_point;
  REQUIRE(v.size() == 4 + 2 + 2);
  const Eigen::MatrixXd Abar = Eigen::Map<const Eigen::MatrixXd>(v.data(), 2, 2);
  const Eigen::MatrixXd Bbar = Eigen::Map<const Eigen::MatrixXd>(v.data() + 4, 2, 1);
  const Eigen::VectorXd x = v.tail(2);
  CHECK(SpectralNorm(Abar - p.A) <= eps * (1.0 + kBallTol));
  CHECK(SpectralNorm(Bbar - p.B) <= eps * (1.0 + kBallTol));
  const double lhs = (Sat(-(DeadbeatGain(Abar, Bbar, p.kappa) * x), p.D()) -
                      Sat(-(DeadbeatGain(p.A, p.B, p.kappa) * x), p.D()))
                         .norm();
  CHECK(lhs > kFactor * rhs);
  CHECK(lhs <= rhs);  // ... and the unscaled lemma holds there
}

TEST_CASE("ControlErrorChecksAreNotApplicableForASingularA",
          "[checks][lemma:control-error][lemma:control-error-simplified]") {
  Problem p = ScalarPlant();
  p.A = Eigen::MatrixXd::Zero(1, 1);  // ERRATA F5: sigma_min(g) = 0
  for (const char* label : {kControlErrorLabel, kControlErrorSimplifiedLabel}) {
    const CheckResult r = RunCheck(TestContext(&p), label);
    CHECK(r.verdict == Verdict::kNotApplicable);
    CHECK(!r.applicable);
    CHECK(r.trials > 0);  // the plant-free instances still ran
    CHECK(r.notes.rfind("NOT-APPLICABLE: ", 0) == 0);
  }
}

TEST_CASE("ControlErrorSimplifiedIsNotApplicableWhenTheNormOfAExceedsOne",
          "[checks][lemma:control-error-simplified][lemma:control-error]") {
  Problem p = ScalarPlant();
  p.A = Eigen::MatrixXd::Constant(1, 1, 1.2);  // assump:reachable asks ||A|| <= 1
  CHECK(RunCheck(TestContext(&p), kControlErrorSimplifiedLabel).verdict == Verdict::kNotApplicable);
  // lemma:control-error does not assume it.
  CHECK(RunCheck(TestContext(&p), kControlErrorLabel).verdict == Verdict::kPass);
}

TEST_CASE("PowerLemmasAreAttainedByScalarInstances",
          "[checks][lemma:perturb-bound-matrix-power][lemma:perturb-matrix-power-product]") {
  constexpr double kTightnessTol = 1e-6;
  const CheckResult power = RunAdversarialCheck(
      TestContext(nullptr), kMatrixPowerLabel, "power",
      {MatrixPowerInstance("0.8", Eigen::MatrixXd::Constant(1, 1, 0.8), 0.3, 4)},
      DefaultAdversarialBudget(kTestSizeScale));
  // q_10 = (s + delta)^i - s^i for M1 = s.
  CHECK(power.bound == Approx(std::pow(1.1, 4) - std::pow(0.8, 4)).epsilon(1e-12));
  CHECK(power.slack == Approx(1.0).margin(kTightnessTol));
  const CheckResult product = RunAdversarialCheck(
      TestContext(nullptr), kMatrixPowerProductLabel, "product",
      {MatrixPowerProductInstance("0.8, 1.2", Eigen::MatrixXd::Constant(1, 1, 0.8),
                                  Eigen::MatrixXd::Constant(1, 1, 1.2), 0.3, 3)},
      DefaultAdversarialBudget(kTestSizeScale));
  CHECK(product.bound == Approx(std::pow(1.1, 3) * 1.5 - std::pow(0.8, 3) * 1.2).epsilon(1e-12));
  CHECK(product.slack == Approx(1.0).margin(kTightnessTol));
}

// ---------------------------------------------------------------------------
// lemma:bound-time-stable
// ---------------------------------------------------------------------------

TEST_CASE("BoundTimeStableHoldsOnTheExampleAndScalarPlants", "[checks][lemma:bound-time-stable]") {
  for (const Problem& p : {ExamplePlant(), ScalarPlant()}) {
    INFO(p.name);
    const CheckResult r = CheckBoundTimeStableLemma(TestContext(&p));
    CHECK(r.verdict == Verdict::kPass);
    CHECK(r.applicable);
    CHECK(r.violations == 0);
    // The corrected bound doubles the leading term: slack ~ 1.9 at the worst point.
    CHECK(r.slack > 1.5);
    const BoundTimeSweep sweep = DefaultBoundTimeSweep(p, kTestSizeScale);
    CHECK(r.trials == static_cast<std::int64_t>(sweep.log_inv_delta.size() * sweep.norm_x0.size()));
  }
}

TEST_CASE("BoundTimeStableFailsWhenItsBoundIsHalved", "[checks][lemma:bound-time-stable]") {
  const Problem p = ExamplePlant();
  CheckContext ctx = TestContext(&p);
  ctx.perturb[kBoundTimeStableLabel] = 0.5;
  const CheckResult r = CheckBoundTimeStableLemma(ctx);
  CHECK(r.verdict == Verdict::kFail);
  CHECK(r.violations > 0);
  CHECK(r.slack < 1.0);
  REQUIRE(r.violating_point.has_value());
  CHECK(r.violating_point->size() == 2);
}

// ERRATA E5: with the printed constants the lemma is false for tiny delta; for
// this scalar plant it fails from ln(1/delta) ~ 6e10 (log10 delta ~ -2.6e10).
TEST_CASE("PrintedBoundTimeStableFailsForTinyDeltaOnAScalarPlant",
          "[checks][lemma:bound-time-stable]") {
  const Problem p = ScalarPlant();
  const CheckResult r = CheckBoundTimeStablePrintedLemma(TestContext(&p));
  CHECK(r.claim == kBoundTimeStablePrintedLabel);
  CHECK(r.verdict == Verdict::kFail);
  CHECK(r.applicable);
  REQUIRE(r.violating_point.has_value());
  const double log_inv_delta = (*r.violating_point)(0);
  CHECK(log_inv_delta > 1e10);
  CHECK(r.notes.find("FINDING (ERRATA E5)") != std::string::npos);
  // The counterexample is real: recompute it with the bounds layer at the
  // theorem's eps of the plant (the one the check uses).
  const bounds::Quantities q = bounds::ComputeQuantities(p);
  REQUIRE(q.epsilon.has_value());
  const double eps = *q.epsilon;
  bounds::EstimationInputs est;
  est.n = 1;
  est.m = 1;
  est.k = 1;
  est.p = 0.1;
  est.Gamma_sb = *p.bmsb.Gamma_sb;
  est.sigma2 = *q.subgaussian_proxy;
  est.tr_Sigma_V = q.tr_Sigma_V;
  est.tr_Sigma_W = q.tr_Sigma_W;
  est.norm_B = 1.0;
  est.D = p.D();
  est.norm_x0 = (*r.violating_point)(1);
  const bounds::BoundTimeStableCheck c =
      bounds::CheckBoundTimeStable(eps, bounds::FailureProbability::FromLogInvDelta(log_inv_delta),
                                   1, est, bounds::ErrataForm::kPrinted);
  CHECK(c.tau0_prime.approx > c.bound);
  // ... while the corrected constants hold at the same point.
  CHECK(bounds::CheckBoundTimeStable(eps,
                                     bounds::FailureProbability::FromLogInvDelta(log_inv_delta), 1,
                                     est, bounds::ErrataForm::kCorrected)
            .holds);
}

TEST_CASE("PrintedBoundTimeStableHoldsOnTheExampleSweepButItsMarginVanishes",
          "[checks][lemma:bound-time-stable]") {
  const Problem p = ExamplePlant();
  const CheckResult r = CheckBoundTimeStablePrintedLemma(TestContext(&p));
  CHECK(r.verdict == Verdict::kPass);
  CHECK(r.slack >= 1.0);
  CHECK(r.slack < 1.0 + 1e-6);  // the printed bound is within 1e-10 of tau_0' at ln(1/delta) = 1e12
  CHECK(r.notes.find("extrapolated") != std::string::npos);
  // Negative control: a 1e-6 smaller bound fails.
  CheckContext ctx = TestContext(&p);
  ctx.perturb[kBoundTimeStablePrintedLabel] = 1.0 - 1e-6;
  CHECK(CheckBoundTimeStablePrintedLemma(ctx).verdict == Verdict::kFail);
}

TEST_CASE("BoundTimeStableIsNotApplicableWithoutAPlantOrBmsbConstants",
          "[checks][lemma:bound-time-stable]") {
  const CheckResult none = RunCheck(TestContext(nullptr), kBoundTimeStableLabel);
  CHECK(none.verdict == Verdict::kNotApplicable);
  CHECK(none.trials == 0);
  Problem p = ScalarPlant();
  p.bmsb = BmsbSpec{};
  const CheckResult no_bmsb = RunCheck(TestContext(&p), kBoundTimeStableLabel);
  CHECK(no_bmsb.verdict == Verdict::kNotApplicable);
  CHECK(no_bmsb.notes.find("assump:bmsb") != std::string::npos);
}

TEST_CASE("DeterministicChecksAreRegisteredUnderThePapersLabels", "[checks]") {
  for (const char* label :
       {kControlErrorSimplifiedLabel, kControlErrorLabel, kMatrixPowerLabel,
        kMatrixPowerProductLabel, kBoundTimeStableLabel, kBoundTimeStablePrintedLabel}) {
    INFO(label);
    const CheckSpec* spec = FindCheck(label);
    REQUIRE(spec != nullptr);
    CHECK(spec->kind == ClaimKind::kDeterministic);
  }
}

TEST_CASE("DeterministicChecksAreReproducibleFromTheSeed", "[checks][lemma:control-error]") {
  const Problem p = ExamplePlant();
  testing::CheckSameResultOnThreads(CheckControlError, TestContext(&p), 2);
}

}  // namespace
}  // namespace deterministic_checks_test
}  // namespace boundcheck::checks
