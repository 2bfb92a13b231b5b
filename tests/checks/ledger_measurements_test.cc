// The measured and certified substitutes of the slack ledger (checks/ledger_measurements.h;
// design ../shared/design/slack-ledger.md §4.4.3 sandwich, §4.4.4 negative controls,
// §4.4.7 determinism). Each case takes well under a few seconds (the envelope cases run
// ~200 trials of a few thousand steps; the certificate's grid is ~4e5 small evaluations).
#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "bounds/estim_bound_all_time.h"
#include "bounds/noise_constants.h"
#include "bounds/plant_inputs.h"
#include "bounds/perturbation.h"
#include "bounds/quantities.h"
#include "checks/adversarial_check.h"
#include "checks/deterministic_checks.h"
#include "checks/ledger_measurements.h"
#include "checks/random.h"
#include "lib/linalg.h"
#include "lib/plant_file.h"
#include "tests/checks/check_test_support.h"

namespace boundcheck {
namespace {

using ledger::CertifyControlError;
using ledger::ControlErrorCertificate;

Problem ExampleCertified() {
  return LoadPlantFile(std::string(BOUNDCHECK_SOURCE_DIR) +
                       "/reports/plants/example-certified.toml");
}

// The largest |sat_D(-g(Abar, Bbar) x) - sat_D(-g(A, B) x)| the adversarial driver of
// lemma:control-error-simplified finds at eps (perturbations on the sphere), with rhs as
// its bound: the search must find no violation of a valid bound.
checks::CheckResult Search(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int kappa,
                           double D, double eps, double rhs) {
  checks::CheckContext ctx;
  ctx.seed = 27;
  ctx.size_scale = 0.5;
  return checks::RunAdversarialCheck(
      ctx, "lemma:control-error-simplified", "ledger sandwich",
      {checks::ControlErrorInstance("sandwich", A, B, kappa, D, eps, rhs, true)},
      checks::DefaultAdversarialBudget(ctx.size_scale));
}

}  // namespace

TEST_CASE("DeadbeatGainJacobianMatchesCentralDifferences", "[ledger-measurements]") {
  const Problem p = ExampleCertified();
  const Eigen::MatrixXd J = ledger::DeadbeatGainJacobian(p.A, p.B, p.kappa);
  const int n = p.n(), m = p.m();
  REQUIRE(J.rows() == p.kappa * m * n);
  REQUIRE(J.cols() == n * n + n * m);
  const double h = 1e-6;
  for (int k = 0; k < J.cols(); ++k) {
    Eigen::MatrixXd Ap = p.A, Am = p.A, Bp = p.B, Bm = p.B;
    if (k < n * n) {
      Ap(k % n, k / n) += h;
      Am(k % n, k / n) -= h;
    } else {
      Bp((k - n * n) % n, (k - n * n) / n) += h;
      Bm((k - n * n) % n, (k - n * n) / n) -= h;
    }
    const Eigen::MatrixXd d = (DeadbeatGain(Ap, Bp, p.kappa) - DeadbeatGain(Am, Bm, p.kappa)) / (2 * h);
    const Eigen::VectorXd col = Eigen::Map<const Eigen::VectorXd>(d.data(), d.size());
    CHECK((col - J.col(k)).norm() <= 1e-6 * (1.0 + J.col(k).norm()));
  }
}

TEST_CASE("CertifiedControlErrorOnAScalarPlantCoversTheClosedForm", "[ledger-measurements]") {
  // docs/checker.md: for a scalar plant the supremum is D max(1 - g/g_max, 1 - g_min/g),
  // g_max = (A + eps)/(B - eps), g_min = (A - eps)/(B + eps).
  const double a = 0.8, b = 1.3, D = 2.0;
  const Eigen::MatrixXd A = Eigen::MatrixXd::Constant(1, 1, a), B = Eigen::MatrixXd::Constant(1, 1, b);
  const ControlErrorCertificate c = CertifyControlError(A, B, 1, D);
  // The dual form is exact for n = m = kappa = 1: ||J||_op = |dg/da| + |dg/db| = 1/b + a/b^2.
  CHECK(c.op_norm == Approx(1.0 / b + a / (b * b)).epsilon(1e-10));
  CHECK(c.grid_points == 1);
  const double g = a / b;
  for (double eps : {1e-4, 1e-3, 1e-2, 0.05, 0.1, 0.2}) {
    const double closed = D * std::max(1.0 - g / ((a + eps) / (b - eps)), 1.0 - ((a - eps) / (b + eps)) / g);
    INFO("eps = " << eps);
    CHECK(closed <= c.Delta(eps));
    CHECK(closed <= c.Curve(eps));
    // and not far above it at small eps (first order: the slope 2D ||J|| / g vs D ||J|| / g)
    if (eps <= 1e-3) CHECK(c.Curve(eps) <= 2.1 * closed);
  }
}

TEST_CASE("CertifiedControlErrorIsSandwichedBetweenSearchAndPaper", "[ledger-measurements]") {
  // Design §4.4.3: Delta_search(eps) <= Delta_cert(eps) <= min(q_2(eps), M_q D eps).
  const Problem p = ExampleCertified();
  const ControlErrorCertificate c = CertifyControlError(p.A, p.B, p.kappa, p.D());
  const bounds::PerturbationBounds pb(p.A, p.B, p.kappa);
  REQUIRE(pb.defined());
  const double m_q = *pb.m_q(), M_q = *pb.M_q();
  CHECK(c.op_norm_grid > 0.0);
  CHECK(c.op_norm <= c.op_norm_frobenius);
  CHECK(c.op_norm >= c.op_norm_grid);
  // the curve: nondecreasing, above Delta at and between its nodes
  for (std::size_t i = 1; i < c.eps.size(); ++i) {
    REQUIRE(c.eps[i] > c.eps[i - 1]);
    REQUIRE(c.delta[i] >= c.delta[i - 1]);
    const double mid = 0.5 * (c.eps[i] + c.eps[i - 1]);
    CHECK(c.Curve(mid) >= c.Delta(mid));
  }
  for (double f : {1.0, 0.25, 0.0625}) {
    const double eps = f * m_q;
    const double cert = c.Curve(eps);
    INFO("eps = " << eps << ", certified " << cert);
    CHECK(cert <= M_q * p.D() * eps);
    CHECK(cert <= pb.Q2(eps, p.D()));
    const checks::CheckResult r = Search(p.A, p.B, p.kappa, p.D(), eps, cert);
    CHECK(r.violations == 0);
    CHECK(r.observed <= cert);
    CHECK(r.observed > 0.2 * cert);  // the certificate is not vacuous
  }
}

TEST_CASE("ControlErrorCurveBelowAFoundPointIsRejectedWithThePoint", "[ledger-measurements]") {
  // Design §4.4.4: a CE-error curve below a point the search finds must be rejected.
  const Problem p = ExampleCertified();
  const ControlErrorCertificate c = CertifyControlError(p.A, p.B, p.kappa, p.D());
  const double eps = 1e-3;
  const checks::CheckResult r = Search(p.A, p.B, p.kappa, p.D(), eps, c.Curve(eps));
  const double found = r.observed;
  REQUIRE(found > 0.0);
  std::vector<double> low = c.delta;
  for (double& v : low) v *= 0.5 * found / c.Curve(eps);  // the curve scaled below the point
  const ledger::CurveCheck bad = ledger::CheckCurveAgainstFound(c.eps, low, {eps}, {found});
  CHECK_FALSE(bad.accepted);
  CHECK(bad.eps == eps);
  CHECK(bad.found == found);
  CHECK(bad.message.find("must be >= the found") != std::string::npos);
  const ledger::CurveCheck good = ledger::CheckCurveAgainstFound(c.eps, c.delta, {eps}, {found});
  CHECK(good.accepted);
}

TEST_CASE("JointNoiseExponentIsBelowTheSplitAndMatchesMonteCarlo", "[ledger-measurements]") {
  for (const Problem& p : {testing::ScalarTestPlant(), ExampleCertified()}) {
    INFO(p.name);
    const ledger::JointNoise j = ledger::ComputeJointNoise(p);
    const bounds::NoiseConstants nc =
        bounds::ComputeNoiseConstants(p, ReachabilityMatrix(p.A, p.B, p.kappa));
    CHECK(j.value > 0.0);
    CHECK(j.upper <= nc.M_Vbar + nc.M_Wbar);
    CHECK(j.value >= std::max(nc.M_Vbar, nc.M_Wbar));  // Jensen: E e^{|X + Y|} >= E e^{|X|}
    // Plain Monte Carlo of ln E e^{|Wbar + Vbar|}: inside 4 standard errors.
    checks::PhiloxRng rng(checks::StreamSeed(5, "ledger-test/noise", 0));
    const Eigen::MatrixXd L = Eigen::LLT<Eigen::MatrixXd>(nc.Sigma_Wbar).matrixL();
    const Eigen::MatrixXd R = ReachabilityMatrix(p.A, p.B, p.kappa);
    const int N = 200000;
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < N; ++i) {
      Eigen::VectorXd z(p.n()), v(R.cols());
      for (int k = 0; k < p.n(); ++k) z(k) = rng.Normal();
      for (int k = 0; k < v.size(); ++k) v(k) = rng.Uniform(-p.C, p.C);  // m = 1 here
      const double y = std::exp((L * z + R * v).norm());
      sum += y;
      sum2 += y * y;
    }
    const double mean = sum / N, se = std::sqrt((sum2 / N - mean * mean) / N);
    CHECK(std::abs(std::exp(j.value) - mean) <= 4.0 * se + 3.0 * std::exp(j.value) * j.error_estimate);
  }
  // The scalar closed-form path agrees with the RQMC path.
  const Problem s = testing::ScalarTestPlant();
  const Eigen::MatrixXd R = ReachabilityMatrix(s.A, s.B, s.kappa);
  bounds::NoiseMethodOptions rqmc;
  rqmc.method = bounds::NoiseMethod::kRandomizedQmc;
  const bounds::LogExpectation a =
      bounds::LogExpNormGaussianPlusUniformBallImage(s.Sigma_W, R, 1, s.C);
  const bounds::LogExpectation b =
      bounds::LogExpNormGaussianPlusUniformBallImage(s.Sigma_W, R, 1, s.C, rqmc);
  CHECK(a.method.find("closed form") != std::string::npos);
  CHECK(std::abs(a.value - b.value) <= 5.0 * b.error_estimate + 1e-8);
}

namespace {

// The paper's e(T, delta/2) of the example plant (with its given BMSB constants).
ledger::EnvelopeShape PaperShape(const Problem& p) {
  const bounds::Quantities q = bounds::ComputeQuantities(p);
  const bounds::EstimationInputs in = bounds::PlantInputsOf(p, q).estim;
  const auto half = bounds::FailureProbability::FromDelta(p.delta).Halved();
  return [in, half](double T) { return bounds::E(T, half, in); };
}

ledger::MeasurementSettings SmallSettings(int threads) {
  ledger::MeasurementSettings s;
  s.trials = 200;
  s.seed = 11;
  s.threads = threads;
  return s;
}

}  // namespace

TEST_CASE("EnvelopeCalibrationValidatesAndItsInflationFails", "[ledger-measurements]") {
  // ~0.3 s per calibration: 200 trials x 4000 steps, three runs.
  const Problem p = testing::ExamplePlantFile();
  const ledger::EnvelopeShape shape = PaperShape(p);
  const ledger::EnvelopeCalibration cal =
      ledger::CalibrateEnvelopeOnShape(p, shape, 1000, 4000, SmallSettings(1));
  CHECK(cal.s_hat > 1.0);  // the paper's envelope is loose
  CHECK(cal.ratio_ucb == Approx(1.0 / cal.s_hat));
  CHECK(cal.validation.trials == 200);
  CHECK(cal.validation.verdict == "PASS");
  // the order statistic dominates the pilot's ratios at its level
  std::int64_t above = 0;
  for (double r : cal.pilot_ratio_upper) above += r > cal.ratio_ucb ? 1 : 0;
  CHECK(above <= 200 - cal.order);
  // Design §4.4.4: S-hat inflated x10 must FAIL its fresh-trial validation.
  const ledger::EnvelopeCalibration inflated =
      ledger::CalibrateEnvelopeOnShape(p, shape, 1000, 4000, SmallSettings(1), 10.0 * cal.s_hat);
  CHECK(inflated.validation.verdict == "FAIL");
  CHECK(inflated.validation.lower > p.delta / 2.0);
  // Determinism across threads.
  const ledger::EnvelopeCalibration two =
      ledger::CalibrateEnvelopeOnShape(p, shape, 1000, 4000, SmallSettings(2));
  CHECK(two.pilot_ratio_upper == cal.pilot_ratio_upper);
  CHECK(two.s_hat == cal.s_hat);
  CHECK(two.validation.violations == cal.validation.violations);
  CHECK(two.extrapolation.window_max == cal.extrapolation.window_max);
}

TEST_CASE("AnEnvelopeDecayingFasterThanTheErrorTripsTheWindowDiagnostic",
          "[ledger-measurements]") {
  // Design §4.4.4: a shape decaying like 1/T (faster than the error's 1/sqrt(T)) makes the
  // ratio rise toward H, which the A-ext window diagnostic must report.
  const Problem p = testing::ExamplePlantFile();
  const ledger::EnvelopeShape fast = [](double T) { return 1.0 / T; };
  const ledger::EnvelopeCalibration bad =
      ledger::CalibrateEnvelopeOnShape(p, fast, 500, 8000, SmallSettings(1));
  REQUIRE(bad.extrapolation.window_max.size() >= 3);
  CHECK_FALSE(bad.extrapolation.diagnostic_passed);
  CHECK(bad.extrapolation.diagnostic.find("FAILED") != std::string::npos);
  const ledger::EnvelopeCalibration good =
      ledger::CalibrateEnvelopeOnShape(p, PaperShape(p), 500, 8000, SmallSettings(1));
  INFO(good.extrapolation.diagnostic);
  for (double w : good.extrapolation.window_max) UNSCOPED_INFO("window " << w);
  CHECK(good.extrapolation.diagnostic_passed);
  // the rule itself
  ledger::Extrapolation x;
  x.window_max = {1.0, 1.0, 1.2};  // window 0 = [H/2, H]: falling toward H passes
  ledger::DiagnoseWindows(x);
  CHECK(x.diagnostic_passed);
  x.window_max = {1.3, 1.0, 1.0};
  ledger::DiagnoseWindows(x);
  CHECK_FALSE(x.diagnostic_passed);
}

TEST_CASE("AGrowthValueBelowTheTruncatedMeanLowerBoundFails", "[ledger-measurements]") {
  // Design §4.4.4: E e^{|Xbar|} of a sample whose lower confidence bound is known.
  checks::PhiloxRng rng(checks::StreamSeed(3, "ledger-test/growth", 0));
  std::vector<double> y(4000);
  for (double& v : y) v = std::exp(std::abs(rng.Normal()));  // E = 2 e^{1/2} Phi(1) = 2.7724
  const double log_mean = std::log(2.0 * std::exp(0.5) * 0.8413447460685429);
  CHECK(ledger::CheckGrowthValue(y, log_mean, 0.025).verdict == "PASS");
  CHECK(ledger::CheckGrowthValue(y, log_mean - 0.3, 0.025).verdict == "FAIL");
  CHECK(ledger::CheckGrowthValue(y, log_mean - 0.3, 0.025).log_lower > log_mean - 0.3);
}

}  // namespace boundcheck

namespace boundcheck {

TEST_CASE("LedgerSubstitutesComposeIntoTheChainOnExampleCertified", "[ledger-measurements]") {
  // The substitutes applied through ChainOverrides (bounds/counterfactual.h) move tau_0'
  // down; the envelope at a short maximum horizon is class X with its extrapolation
  // record. ~1 s (200 trials x 4000 steps, three runs).
  const Problem p = ExampleCertified();
  const bounds::Quantities q = bounds::ComputeQuantities(p);
  const double tau = static_cast<double>(p.simulation.horizon) / p.kappa;
  const ledger::ChainState base = ledger::EvaluateChain(p, q, {}, tau);
  const ledger::Substitute ce = ledger::CertifiedControlError(p, q);
  CHECK(ce.cls == ledger::SubstituteClass::kSound);
  CHECK(ce.value < *q.M_q);
  ledger::ChainOverrides o;
  ce.apply(o);
  const ledger::ChainState with_ce = ledger::EvaluateChain(p, q, o, tau);
  CHECK(with_ce.epsilon_max > base.epsilon_max);
  CHECK(with_ce.tau0_prime_approx < base.tau0_prime_approx);
  const ledger::Substitute noise = ledger::JointNoiseExponent(p, q);
  CHECK(noise.value < q.M_Vbar + q.M_Wbar);
  noise.apply(o);
  const ledger::ChainState with_noise = ledger::EvaluateChain(p, q, o, tau);
  CHECK(with_noise.tau0_prime_approx <= with_ce.tau0_prime_approx);
  ledger::MeasurementSettings s = SmallSettings(1);
  s.calibration_start = 1000;
  s.horizon = 4000;
  s.max_horizon = 4000;
  ledger::EnvelopeCalibration details;
  const ledger::Substitute env = ledger::CalibrateEnvelope(p, q, o, s, &details);
  CHECK(env.link == ledger::LinkId::kEstimEnvelope);
  CHECK(env.cls == ledger::SubstituteClass::kExtrapolated);
  CHECK(details.extrapolation.needed);
  CHECK(details.extrapolation.factor > 1.0);
  CHECK(!details.extrapolation.assumption.empty());
  REQUIRE(env.validation.has_value());
  CHECK(env.validation->verdict == "PASS");
  env.apply(o);
  const ledger::ChainState with_env = ledger::EvaluateChain(p, q, o, tau);
  CHECK(with_env.tau0_prime_approx < with_noise.tau0_prime_approx);
  INFO("example-certified: base tau0' " << base.tau0_prime_approx << ", ce slope " << ce.value
       << " (M_q " << *q.M_q << ") tau0' " << with_ce.tau0_prime_approx << ", M_(V+W) "
       << noise.value << " (split " << q.M_Vbar + q.M_Wbar << ") tau0' "
       << with_noise.tau0_prime_approx << ", S-hat " << env.value << " tau0' "
       << with_env.tau0_prime_approx << " extrapolation " << details.extrapolation.factor);
}

}  // namespace boundcheck

namespace boundcheck {

TEST_CASE("GrowthUcbIsAnExtrapolatedSubstituteWithItsTailModel", "[ledger-measurements]") {
  // 200 trials x 100 steps; beyond max_horizon there is none.
  const Problem p = ExampleCertified();
  const bounds::Quantities q = bounds::ComputeQuantities(p);
  ledger::MeasurementSettings s = SmallSettings(1);
  const std::optional<ledger::Substitute> g = ledger::GrowthUcb(p, q, 50.0, s);
  REQUIRE(g.has_value());
  CHECK(g->cls == ledger::SubstituteClass::kExtrapolated);
  CHECK(g->link == ledger::LinkId::kGrowth);
  CHECK(g->value >= 0.0);
  CHECK(g->value < q.norm_R * p.D() + q.M_Vbar + q.M_Wbar);  // far below the paper's G
  CHECK(g->assumption.find("tail model") != std::string::npos);
  REQUIRE(g->validation.has_value());
  CHECK(g->validation->verdict == "PASS");
  ledger::ChainOverrides o;
  g->apply(o);
  CHECK(o.growth.form == ledger::GrowthForm::kValue);
  s.max_horizon = 10;
  CHECK_FALSE(ledger::GrowthUcb(p, q, 50.0, s).has_value());
}

}  // namespace boundcheck
