#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "checks/check.h"
#include "checks/matrix_lemma_checks.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/problem.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck::checks {
namespace matrix_lemma_checks_test {
namespace {

// Search effort of these tests: half the default, to keep each case fast.
constexpr double kTestSizeScale = 0.5;
// The inverse and sat bounds are attained; a search that gets within 1e-3 of
// the supremum has found it (the local search converges much closer).
constexpr double kTightnessTol = 1e-3;
// Slack of lemma:unit-ball-error: the exact supremum of LHS/RHS is
// sin(asin(s)/2) (1 - s)/s < 1/2 with s = delta/sigma_min, so slack > 2.
constexpr double kUnitBallMinSlack = 2.0;

// The plant of the linalg tests: n = 2, m = 1, kappa = 2, D = 0.6.
Problem TestPlant() {
  Problem p;
  p.name = "test";
  p.A.resize(2, 2);
  p.A << 0.5657, 0.5657, -0.5657, 0.5657;
  p.B.resize(2, 1);
  p.B << 0.5, 0.0;
  p.x0 = Eigen::VectorXd::Zero(2);
  p.Sigma_W = Eigen::Matrix2d::Identity();
  p.u_max = 1.0;
  p.C = 0.4;
  p.kappa = 2;
  p.A0 = p.A;
  p.B0 = p.B;
  return p;
}

CheckContext TestContext(const Problem* problem) {
  return testing::TestContext(problem, 17, kTestSizeScale);
}

struct LemmaCase {
  const char* label;
  testing::CheckFn run;
  double failing_factor;  // a factor below the lemma's worst LHS/RHS
};

// lemma:unit-ball-error has slack > 2 everywhere, so its negative control
// needs a factor below 1/2 (its worst ratio ~0.47 at delta = 0.05 sigma_min).
const LemmaCase kCases[] = {
    {kMatrixProductLabel, CheckMatrixProductLemma, 0.5},
    {kMatrixInverseLabel, CheckMatrixInverseLemma, 0.5},
    {kSatFuncLabel, CheckSatFuncLemma, 0.5},
    {kUnitBallLabel, CheckUnitBallLemma, 0.4},
};

TEST_CASE("MatrixLemmaChecksPassWithThePapersBounds",
          "[checks][lemma:perturb-bound-matrix-product][lemma:perturb-bound-matrix-inverse]"
          "[lemma:sat-func-bound][lemma:unit-ball-error]") {
  const Problem plant = TestPlant();
  for (const LemmaCase& c : kCases) {
    for (const Problem* problem : {static_cast<const Problem*>(nullptr), &plant}) {
      INFO(c.label << (problem ? " with the plant" : " without a plant"));
      testing::CheckDeterministicPass(c.run(TestContext(problem)), c.label);
    }
  }
}

TEST_CASE("MatrixLemmaChecksFailWhenTheirBoundIsScaledDown",
          "[checks][lemma:perturb-bound-matrix-product][lemma:perturb-bound-matrix-inverse]"
          "[lemma:sat-func-bound][lemma:unit-ball-error]") {
  for (const LemmaCase& c : kCases) {
    INFO(c.label);
    CheckContext ctx = TestContext(nullptr);
    ctx.perturb[c.label] = c.failing_factor;
    testing::CheckDeterministicFailure(c.run(ctx), c.failing_factor);
  }
}

TEST_CASE("InverseLemmaIsTightAndItsCounterexampleIsAdmissible",
          "[checks][lemma:perturb-bound-matrix-inverse]") {
  Eigen::MatrixXd M1(2, 2);
  M1 << 2.0, 0.3, -0.4, 1.0;
  const double delta = 0.6 * SigmaMin(M1);
  const AdversarialInstance inst = MatrixInverseInstance("fixed 2x2", M1, delta);
  CheckContext ctx = TestContext(nullptr);
  const CheckResult pass = RunAdversarialCheck(ctx, kMatrixInverseLabel, "inverse", {inst},
                                               DefaultAdversarialBudget(kTestSizeScale));
  CHECK(pass.verdict == Verdict::kPass);
  // The bound is attained by M2 = M1 - delta u_min v_min^T.
  CHECK(pass.slack == Approx(1.0).margin(kTightnessTol));

  ctx.perturb[kMatrixInverseLabel] = 0.5;
  const CheckResult fail = RunAdversarialCheck(ctx, kMatrixInverseLabel, "inverse", {inst},
                                               DefaultAdversarialBudget(kTestSizeScale));
  REQUIRE(fail.verdict == Verdict::kFail);
  REQUIRE(fail.violating_point.has_value());
  const Eigen::MatrixXd M2 = Eigen::Map<const Eigen::MatrixXd>(fail.violating_point->data(), 2, 2);
  // The reported point is admissible and really violates the halved bound.
  constexpr double kBallTol = 1e-12;  // the ball point is built with one division
  CHECK(SpectralNorm(M2 - M1) <= delta * (1.0 + kBallTol));
  const double ninv = SpectralNorm(M1.inverse());
  const double rhs = ninv * ninv * delta / (1.0 - ninv * delta);
  CHECK(SpectralNorm(M2.inverse() - M1.inverse()) > 0.5 * rhs);
}

TEST_CASE("SatFuncBoundIsAttained", "[checks][lemma:sat-func-bound]") {
  const CheckResult r = RunAdversarialCheck(TestContext(nullptr), kSatFuncLabel, "sat",
                                            {SatFuncInstance("r = 1, d = 2", 1.0, 2, 3.0)},
                                            DefaultAdversarialBudget(kTestSizeScale));
  CHECK(r.verdict == Verdict::kPass);
  CHECK(r.slack == Approx(1.0).margin(kTightnessTol));
}

TEST_CASE("UnitBallErrorBoundIsLooseByMoreThanTwo", "[checks][lemma:unit-ball-error]") {
  const CheckResult r = CheckUnitBallLemma(TestContext(nullptr));
  CHECK(r.verdict == Verdict::kPass);
  CHECK(r.slack > kUnitBallMinSlack);
  // ... and the search gets close to the supremum 1/2 at delta = 0.05 sigma_min:
  // sin(asin(0.05)/2) * 0.95 / 0.05 = 0.4751.
  constexpr double kSupremumAtFivePercent = 0.4751;
  constexpr double kSearchTol = 0.01;
  CHECK(1.0 / r.slack > kSupremumAtFivePercent - kSearchTol);
}

TEST_CASE("UnitBallLemmaFailsForAFatMatrixOutsideThePapersUse", "[checks][lemma:unit-ball-error]") {
  // M1 = [1, 0] (1 x 2): sigma_{min(1,2)} = 1 > 0 as the lemma asks, but x near
  // (0, 1) is almost in its null space, and M2 = [1, delta] flips the sign of
  // M2 x: LHS = 2 > 2 delta/(1 - delta) = 0.5 for delta = 0.2.
  Eigen::MatrixXd M1(1, 2);
  M1 << 1.0, 0.0;
  const CheckResult r = RunAdversarialCheck(TestContext(nullptr), kUnitBallLabel, "fat",
                                            {UnitBallInstance("fat 1x2", M1, 0.2)},
                                            DefaultAdversarialBudget(kTestSizeScale));
  CHECK(r.verdict == Verdict::kFail);
  CHECK(r.observed == Approx(2.0).epsilon(1e-12));
}

TEST_CASE("InstanceBuildersRejectDataOutsideTheLemmas", "[checks]") {
  const Eigen::MatrixXd I2 = Eigen::MatrixXd::Identity(2, 2);
  CHECK_THROWS_WITH(MatrixInverseInstance("x", I2, 1.0),
                    "MatrixInverseInstance: delta is 1, but must be in [0, sigma_min(M1)) = [0, 1) "
                    "(lemma:perturb-bound-matrix-inverse)");
  CHECK_THROWS_AS(MatrixInverseInstance("x", Eigen::MatrixXd::Ones(2, 3), 0.1), InputError);
  CHECK_THROWS_AS(MatrixProductInstance("x", I2, Eigen::MatrixXd::Ones(3, 1), 1.0, 1.0), InputError);
  CHECK_THROWS_AS(UnitBallInstance("x", Eigen::MatrixXd::Zero(2, 2), 0.0), InputError);
  CHECK_THROWS_WITH(SatFuncInstance("x", 0.0, 2, 1.0),
                    "SatFuncInstance: r is 0, but must be finite and > 0");
}

TEST_CASE("PointInSpectralBallStaysInTheBall", "[checks]") {
  Eigen::MatrixXd C(2, 3);
  C << 1, 2, 3, 4, 5, 6;
  Eigen::VectorXd z(7);
  z << 0.3, -0.2, 0.9, 0.1, -0.7, 0.4, 1.0;  // s = 1: on the boundary
  const Eigen::MatrixXd P = PointInSpectralBall(C, 0.25, z);
  CHECK(SpectralNorm(P - C) == Approx(0.25).epsilon(1e-12));
  z(6) = -1.0;  // s = -1: the centre
  CHECK((PointInSpectralBall(C, 0.25, z) - C).norm() == 0.0);
}

TEST_CASE("MatrixLemmaChecksAreReproducibleFromTheSeed", "[checks][lemma:perturb-bound-matrix-inverse]") {
  const CheckResult a = CheckMatrixInverseLemma(TestContext(nullptr));
  const CheckResult b = CheckMatrixInverseLemma(TestContext(nullptr));
  CHECK(ToJson(a) == ToJson(b));
  CHECK(StreamSeed(1, kSatFuncLabel, 0) != StreamSeed(2, kSatFuncLabel, 0));
  CHECK(StreamSeed(1, kSatFuncLabel, 0) != StreamSeed(1, kUnitBallLabel, 0));
}

TEST_CASE("MatrixLemmaChecksRunThroughTheRegistry", "[checks][registry]") {
  const Problem plant = TestPlant();
  CheckContext ctx = TestContext(&plant);
  ctx.perturb[kSatFuncLabel] = 0.5;
  const RunReport run = RunChecks(ctx, {kSatFuncLabel, kMatrixProductLabel});
  REQUIRE(run.results.size() == 2);
  // Registry order, not request order.
  CHECK(run.results[0].claim == kMatrixProductLabel);
  CHECK(run.results[0].verdict == Verdict::kPass);
  CHECK(run.results[1].claim == kSatFuncLabel);
  CHECK(run.results[1].verdict == Verdict::kFail);
  CHECK(run.familywise.family_size == 0);  // deterministic checks are outside Holm
  CHECK(run.results[0].notes.find("(plant)") != std::string::npos);
}

}  // namespace
}  // namespace matrix_lemma_checks_test
}  // namespace boundcheck::checks
