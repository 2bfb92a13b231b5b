// The closed loop of Algorithm 1 (alg:control-algorithm) as simulated by
// lib/sim: order of the stacked controls, the estimate, the input constraint,
// reproducibility, replay, the law of a known case, and fast == general.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/math/distributions/normal.hpp>

#include "lib/linalg.h"
#include "lib/sim/estimator.h"
#include "tests/support/example_plants.h"
#include "lib/sim/simulator.h"
#include "tests/lib/sim_test_support.h"

namespace boundcheck::sim {
namespace sim_engine_test {
namespace {
using testing::RequireIdentical;
using testing::SomeBounds;

// Deadbeat: X_{kappa(tau+1)} = 0 up to rounding of R R^+ = I for |x0| ~ 1.
constexpr double kDeadbeatTol = 1e-12;
// |U_t| <= u_max: |sat_D| = D to a few ulp, |V| < C exactly.
constexpr double kConstraintRelTol = 1e-14;
// KS critical value coefficient at alpha = 1e-3 (asymptotic).
constexpr double kKsCoefficientAlpha1e3 = 1.9495;


TEST_CASE("DeadbeatWithTrueParametersReachesZeroAfterOneBlock",
          "[sim][eqn:control-strategy][alg:control-algorithm]") {
  for (Problem p : {Plant1Problem(), LargerProblem()}) {
    p.u_max = 1e6;  // no saturation
    p.C = 0.5;
    p.x0 = Eigen::VectorXd::LinSpaced(p.n(), 1.0, -0.5);
    for (Kernel kernel : {Kernel::kFixedSize, Kernel::kGeneral}) {
      Options o;
      o.mode = Mode::kFrozenEstimate;
      o.frozen_A = p.A;
      o.frozen_B = p.B;
      o.disable_disturbance = true;
      o.disable_excitation = true;
      o.trials = 1;
      o.horizon = 6 * p.kappa;
      o.kernel = kernel;
      TrajectoryRecorder rec;
      ReplayTrial(p, o, 0, &rec);
      REQUIRE(rec.blocks.size() == 6);
      for (std::size_t tau = 1; tau < rec.blocks.size(); ++tau) {
        CHECK(rec.blocks[tau].x.norm() < kDeadbeatTol);
      }
      // Order: the LAST m entries of ubar drive U_{kappa tau}.
      const int m = p.m(), kappa = p.kappa;
      const Eigen::VectorXd& ubar = rec.blocks[0].u_bar;
      CHECK((ubar + DeadbeatGain(p.A, p.B, kappa) * p.x0).norm() < kDeadbeatTol);
      for (int k = 0; k < kappa; ++k) {
        CHECK((rec.steps[k].u - ubar.segment((kappa - 1 - k) * m, m)).norm() == 0.0);
      }
      // Negative control: the reversed order does not reach 0.
      Eigen::VectorXd x = p.x0;
      for (int k = 0; k < kappa; ++k) x = p.A * x + p.B * ubar.segment(k * m, m);
      CHECK(x.norm() > 0.1);
    }
  }
}

TEST_CASE("FirstBlockOfAlgorithm1WithTrueInitialEstimateIsDeadbeat", "[sim][alg:control-algorithm]") {
  Problem p = Plant1Problem();
  p.u_max = 1e6;
  p.C = 0.5;
  p.x0 << 0.7, -1.3;
  p.A0 = p.A;
  p.B0 = p.B;
  Options o;
  o.disable_disturbance = true;
  o.disable_excitation = true;
  o.trials = 1;
  o.horizon = 2;
  TrajectoryRecorder rec;
  ReplayTrial(p, o, 0, &rec);
  CHECK(rec.steps.back().x_next.norm() < kDeadbeatTol);
}

TEST_CASE("BlockEstimateSatisfiesNormalEquationsAndIsMinNormAtTimeTwo",
          "[sim][eqn:parameter-estimate]") {
  const Problem p = Plant1Problem();
  for (Kernel kernel : {Kernel::kFixedSize, Kernel::kGeneral}) {
    Options o;
    o.trials = 10;
    o.horizon = 60;
    o.kernel = kernel;
    TrajectoryRecorder rec;
    ReplayTrial(p, o, 7, &rec);
    const int n = 2, d = 3;
    for (const BlockRecord& b : rec.blocks) {
      if (b.tau == 0) continue;
      const std::int64_t t = 2 * b.tau;
      Eigen::MatrixXd Zm(d, t), Xm(n, t);
      for (std::int64_t s = 0; s < t; ++s) {
        Zm.col(s) << rec.steps[s].x, rec.steps[s].u;
        Xm.col(s) = rec.steps[s].x_next;
      }
      Eigen::MatrixXd theta(n, d);
      theta << b.A_bar, b.B_bar;
      const Eigen::MatrixXd G = Zm * Zm.transpose(), S = Xm * Zm.transpose();
      CHECK((theta * G - S).norm() <= 1e-10 * (theta.norm() * G.norm() + S.norm()));
      if (t == 2) {
        const Eigen::MatrixXd min_norm = Xm * PseudoInverse(Zm);
        CHECK((theta - min_norm).norm() <= 1e-10 * min_norm.norm());
      }
    }
  }
}

TEST_CASE("ControlsNeverExceedUmax", "[sim][alg:control-algorithm]") {
  for (Problem p : {Plant1Problem(), LargerProblem()}) {
    p.u_max = 0.5;  // saturates often
    p.C = 0.2;
    Options o;
    o.trials = 64;
    o.horizon = 2000;
    o.estimation_error = false;
    const Result r = Simulate(p, o);
    const double worst = *std::max_element(r.max_control_norm.begin(), r.max_control_norm.end());
    CHECK(worst <= p.u_max * (1.0 + kConstraintRelTol));
    CHECK(worst > p.D());  // the saturated part is active
  }
}

TEST_CASE("ResultsAreBitIdenticalAcrossThreadsAndShards", "[sim][reproducibility]") {
  for (Kernel kernel : {Kernel::kFixedSize, Kernel::kGeneral}) {
    const Problem p = Plant1Problem();
    Options o;
    o.trials = 37;
    o.horizon = kernel == Kernel::kGeneral ? 150 : 400;
    o.kernel = kernel;
    o.bounds = SomeBounds();
    o.times = {7, 33};
    o.threads = 1;
    const Result one = Simulate(p, o);
    o.threads = 2;
    RequireIdentical(one, Simulate(p, o));
    o.threads = 3;
    RequireIdentical(one, Simulate(p, o));
    std::vector<Result> shards;
    o.threads = 2;
    for (auto [a, b] : {std::pair{0, 13}, std::pair{13, 14}, std::pair{14, 37}}) {
      o.trials_from = a;
      o.trials_to = b;
      shards.push_back(Simulate(p, o));
    }
    RequireIdentical(one, MergeShards(shards));
    // Something happened: some trials violate the tight curves.
    CHECK(!one.violations[0].violating_trials.empty());
    CHECK(!one.violations[2].violating_trials.empty());
  }
}

TEST_CASE("ReplayedTrialEqualsItsRunInsideTheBatch", "[sim][reproducibility]") {
  for (Kernel kernel : {Kernel::kFixedSize, Kernel::kGeneral}) {
    const Problem p = Plant1Problem();
    Options o;
    o.trials = 20;
    o.horizon = 300;
    o.kernel = kernel;
    o.bounds = SomeBounds();
    const Result batch = Simulate(p, o);
    const std::int64_t trial = 13;
    TrajectoryRecorder rec;
    const Result one = ReplayTrial(p, o, trial, &rec);
    const std::size_t cnt = static_cast<std::size_t>(batch.count());
    for (std::size_t g = 0; g < batch.t_grid.size(); ++g) {
      CHECK(std::bit_cast<std::uint64_t>(one.state_norm[g]) ==
            std::bit_cast<std::uint64_t>(batch.state_norm[g * cnt + trial]));
      if (g > 0) CHECK(one.estimation_error[g] == batch.estimation_error[g * cnt + trial]);
    }
    CHECK(one.max_control_norm[0] == batch.max_control_norm[trial]);
    for (std::size_t c = 0; c < batch.violations.size(); ++c) {
      CHECK(one.violations[c].first_violation[0] == batch.violations[c].first_violation[trial]);
    }
    // The trajectory agrees with the statistics, and each bound's first
    // violation is the first step (not grid point) where it is exceeded.
    REQUIRE(rec.steps.size() == 300);
    CHECK(rec.steps.back().x_next.norm() == Approx(one.state_norm.back()).epsilon(1e-14));
    std::int64_t first_x = -1, first_xbar = -1, first_theta = -1;
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3, 3), S = Eigen::MatrixXd::Zero(2, 3);
    Eigen::MatrixXd theta_star(2, 3);
    theta_star << p.A, p.B;
    for (const StepRecord& s : rec.steps) {
      const std::int64_t t = s.t + 1;
      Eigen::VectorXd z(3);
      z << s.x, s.u;
      G += z * z.transpose();
      S += s.x_next * z.transpose();
      if (first_x < 0 && t >= 5 && s.x_next.norm() > 3.5) first_x = t;
      if (first_xbar < 0 && t % 2 == 0 && t / 2 >= 2 && s.x_next.norm() > 2.0 + std::log(1.0 + t / 2)) first_xbar = t / 2;
      if (first_theta < 0 && t >= 3 && EstimationError(G, S, t, theta_star) > 2.0 / std::sqrt(double(t))) first_theta = t;
    }
    CHECK(one.violations[0].first_violation[0] == first_x);
    CHECK(one.violations[1].first_violation[0] == first_xbar);
    CHECK(one.violations[2].first_violation[0] == first_theta);
  }
}

TEST_CASE("UncontrolledScalarRandomWalkHasTheNormalLaw", "[sim][eqn:open-system]") {
  // X_T = x0 + sum_{t<T} W_t ~ N(x0, T sigma^2) when U = 0 and A = 1; |X_T| has
  // the folded normal law. KS at alpha = 1e-3, fixed seed.
  Problem p;
  p.name = "walk";
  p.A = Eigen::MatrixXd::Identity(1, 1);
  p.B = Eigen::MatrixXd::Identity(1, 1);
  p.x0 = Eigen::VectorXd::Constant(1, 0.5);
  const double sigma = 0.7;
  p.Sigma_W = Eigen::MatrixXd::Constant(1, 1, sigma * sigma);
  p.u_max = 1.0;
  p.C = 0.4;
  p.kappa = 1;
  p.A0 = Eigen::MatrixXd::Identity(1, 1);
  p.B0 = Eigen::MatrixXd::Identity(1, 1);
  const std::int64_t T = 25;
  for (Kernel kernel : {Kernel::kFixedSize, Kernel::kGeneral}) {
    Options o;
    o.mode = Mode::kUncontrolled;
    o.trials = 4000;
    o.horizon = T;
    o.seed = 12345;
    o.kernel = kernel;
    const Result r = Simulate(p, o);
    std::vector<double> x(r.StateNormAt(r.t_grid.size() - 1).begin(), r.StateNormAt(r.t_grid.size() - 1).end());
    std::sort(x.begin(), x.end());
    const boost::math::normal_distribution<> law(0.5, sigma * std::sqrt(double(T)));
    double ks = 0.0;
    const double N = static_cast<double>(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double f = boost::math::cdf(law, x[i]) - boost::math::cdf(law, -x[i]);
      ks = std::max({ks, (i + 1.0) / N - f, f - i / N});
    }
    CHECK(ks < kKsCoefficientAlpha1e3 / std::sqrt(N));
    // Negative control: the same test rejects a law with a 10% larger sigma.
    const boost::math::normal_distribution<> wrong(0.5, 1.1 * sigma * std::sqrt(double(T)));
    double ks_wrong = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double f = boost::math::cdf(wrong, x[i]) - boost::math::cdf(wrong, -x[i]);
      ks_wrong = std::max({ks_wrong, (i + 1.0) / N - f, f - i / N});
    }
    CHECK(ks_wrong > kKsCoefficientAlpha1e3 / std::sqrt(N));
    CHECK(*std::max_element(r.max_control_norm.begin(), r.max_control_norm.end()) == 0.0);
  }
}

TEST_CASE("FrozenModeIsTheChainOfBlockMaps", "[sim][lemma:stability-deterministic-param]") {
  const Problem p = Plant1Problem();
  Eigen::MatrixXd Ab(2, 2), Bb(2, 1);
  Ab << 0.6, 0.8, -0.7, 0.6;
  Bb << 0.1, 0.9;
  Options o;
  o.mode = Mode::kFrozenEstimate;
  o.frozen_A = Ab;
  o.frozen_B = Bb;
  o.trials = 5;
  o.horizon = 100;
  o.kernel = Kernel::kGeneral;
  TrajectoryRecorder rec;
  ReplayTrial(p, o, 3, &rec);
  const BlockMap map(p, Ab, Bb, p.simulation.seed);
  Eigen::VectorXd x = p.x0;
  for (const BlockRecord& b : rec.blocks) {
    CHECK((b.x - x).norm() == 0.0);
    x = map.Next(x, 3, b.tau);
  }
  CHECK((x - rec.steps.back().x_next).norm() == 0.0);
  CHECK((SimulateBlock(p, p.x0, Ab, Bb, p.simulation.seed, 3, 0) - rec.blocks[1].x).norm() == 0.0);
}

TEST_CASE("StudentTDisturbanceIsFlaggedOutsideAssumption1", "[sim][assump:disturbance]") {
  Problem p = Plant1Problem();
  p.w_law = DisturbanceLaw::kStudentT;
  p.w_dof = 4.0;
  Options o;
  o.trials = 16;
  o.horizon = 200;
  const Result fast = Simulate(p, o);
  CHECK(fast.outside_assumption_1);
  o.kernel = Kernel::kGeneral;
  const Result general = Simulate(p, o);
  CHECK(general.outside_assumption_1);
  RequireIdentical(fast, general);
}

// The progress mode runs the same ranges (ParallelForWithPoll, lib/parallel.h) with the
// calling thread reporting: the same bits as without a callback, fractions that only grow
// and end at most 1, and a callback's exception stops the run and reaches the caller.
TEST_CASE("ProgressModeGivesTheSameBitsAndCarriesTheCallbacksException", "[sim]") {
  Options o;
  o.bounds = SomeBounds();
  o.trials = 40;
  o.horizon = 300;
  o.threads = 3;
  const Problem p = Plant1Problem();
  const Result plain = Simulate(p, o);
  std::vector<double> fractions;
  o.progress = [&fractions](double f) { fractions.push_back(f); };  // on the calling thread
  const Result watched = Simulate(p, o);
  RequireIdentical(plain, watched);
  REQUIRE_FALSE(fractions.empty());
  CHECK(std::is_sorted(fractions.begin(), fractions.end()));
  CHECK(fractions.back() <= 1.0);
  o.progress = [](double) { throw std::runtime_error("stopped by the callback"); };
  CHECK_THROWS_WITH(Simulate(p, o), "stopped by the callback");
}

TEST_CASE("RejectsBadOptionsWithMessages", "[sim]") {
  const Problem p = Plant1Problem();
  Options o;
  o.trials = 10;
  o.trials_from = 5;
  o.trials_to = 3;
  CHECK_THROWS_WITH(Simulate(p, o), "Simulate: [trials_from, trials_to) is [5, 3), but must be a nonempty range inside "
                    "[0, trials) = [0, 10)");
  o = Options();
  o.horizon = 10;
  o.times = {11};
  CHECK_THROWS_WITH(Simulate(p, o), "Simulate: times[0] is 11, but must be in [0, 10]");
  o = Options();
  o.kernel = Kernel::kFixedSize;
  CHECK_THROWS_WITH(Simulate(SizedProblem(9, 2, 5), o),
                    "Simulate: kernel is fixed-size, but must be general or auto for n = 9, m = 2 (the "
                    "lane kernels need n and m <= 8)");
  o = Options();
  o.horizon = 10;
  o.bounds = {BoundCurve::Constant("nan", BoundQuantity::kStateNorm, 0, NAN)};
  CHECK_THROWS_WITH(Simulate(p, o), "Simulate: bound curve 'nan' at t = 0 is nan, but must be a number");
  Problem wide = Plant1Problem();
  wide.kappa = wide.n() + 1;
  const std::string n = std::to_string(wide.n());
  CHECK_THROWS_WITH(Simulate(wide, Options()), "Simulate: kappa is " + std::to_string(wide.kappa) +
                                                   ", but must be in [1, n] = [1, " + n + "]");
  CHECK_THROWS_WITH(BlockMap(wide, wide.A0, wide.B0, 1),
                    "BlockMap: kappa is " + std::to_string(wide.kappa) +
                        ", but must be in [1, n] = [1, " + n + "]");
}

TEST_CASE("GridIsLogSpacedWithUserTimes", "[sim]") {
  const std::vector<std::int64_t> g = MakeGrid(100, 2, {7, 50}, "times");
  CHECK(g == std::vector<std::int64_t>{0, 1, 3, 7, 10, 32, 50, 100});
}

}  // namespace
}  // namespace sim_engine_test
}  // namespace boundcheck::sim

TEST_CASE("WithoutTheSubsampledNormTheOtherRecordsAreUnchanged", "[sim][reproducibility]") {
  for (boundcheck::sim::Kernel kernel :
       {boundcheck::sim::Kernel::kFixedSize, boundcheck::sim::Kernel::kGeneral}) {
    const boundcheck::Problem p = boundcheck::sim::Plant1Problem();
    boundcheck::sim::Options o;
    o.trials = 21;
    o.horizon = 300;
    o.kernel = kernel;
    const boundcheck::sim::Result with = boundcheck::sim::Simulate(p, o);
    o.subsampled_norm = false;
    const boundcheck::sim::Result without = boundcheck::sim::Simulate(p, o);
    REQUIRE(!with.tau_grid.empty());
    CHECK(without.tau_grid.empty());
    CHECK(without.subsampled_norm.empty());
    CHECK(without.t_grid == with.t_grid);
    // Bit for bit (NaN marks an undefined estimate, e.g. before the first learning block).
    const auto same = [](const std::vector<double>& x, const std::vector<double>& y) {
      return x.size() == y.size() &&
             std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
    };
    CHECK(same(without.state_norm, with.state_norm));
    CHECK(same(without.estimation_error, with.estimation_error));
    CHECK(same(without.max_control_norm, with.max_control_norm));
  }
}
