// Algorithm 1 continued from a given state (lib/sim/closed_loop.h) against the
// simulator's own trajectory on the same stream.
#include <cstring>
#include <string>

#include <catch2/catch.hpp>

#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/require.h"
#include "lib/sim/closed_loop.h"
#include "lib/sim/simulator.h"
#include "tests/test_support.h"

namespace boundcheck::sim {
namespace sim_closed_loop_test {
namespace {

using testing::CommittedPlant;
// ClosedLoop against the simulator (tests/test_support.h).
constexpr double kTrajectoryTolerance = testing::kClosedLoopTrajectoryTolerance;
// G and S are sums of t terms of size |Z|^2: compared relative to their norm.
constexpr double kSumRelTolerance = 1e-9;

Problem StudentTExample() {
  return ParsePlantToml(testing::StudentTExampleText(), "student-t.toml");
}

// The simulator's trajectory of `trial` up to `horizon`.
TrajectoryRecorder Replay(const Problem& problem, std::uint64_t seed, std::int64_t trial,
                          std::int64_t horizon) {
  Options o;
  o.trials = trial + 1;
  o.horizon = horizon;
  o.seed = seed;
  o.estimation_error = false;
  TrajectoryRecorder recorder;
  ReplayTrial(problem, o, trial, &recorder);
  REQUIRE(recorder.steps.size() == static_cast<std::size_t>(horizon));
  return recorder;
}

bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

TEST_CASE("ContinuedFromAReplayedStateItFollowsTheSimulatorsTrajectory",
          "[alg:control-algorithm][eqn:parameter-estimate]") {
  const Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  constexpr std::uint64_t kSeed = 7;
  constexpr std::int64_t kTrial = 3;
  constexpr int kSteps = 5;
  const ClosedLoop loop(problem);
  const int n = problem.n(), m = problem.m();
  for (std::int64_t j : {0, 1, 5, 6, 40}) {
    INFO("j = " << j);
    const TrajectoryRecorder recorder = Replay(problem, kSeed, kTrial, j + kSteps);
    ClosedLoopState state = ClosedLoopStateAt(problem, kSeed, kTrial, j);
    CHECK(state.t == j);
    if (j > 0) CHECK((state.x - recorder.steps[j - 1].x_next).norm() <= kTrajectoryTolerance);
    // Continued with the same draws, Algorithm 1 follows the simulator.
    const TrialStream stream(kSeed, kTrial);
    for (int i = 0; i < kSteps; ++i) {
      const Eigen::VectorXd z = loop.Step(state, stream);
      const StepRecord& r = recorder.steps[static_cast<std::size_t>(j + i)];
      REQUIRE(z.size() == n + m);
      CHECK((z.head(n) - r.x).norm() <= kTrajectoryTolerance);
      CHECK((z.tail(m) - r.u).norm() <= kTrajectoryTolerance);
    }
    CHECK(state.t == j + kSteps);
    CHECK((state.x - recorder.steps.back().x_next).norm() <= kTrajectoryTolerance);
  }
}

TEST_CASE("SteppedFromTheStartItRebuildsTheReplayedState", "[alg:control-algorithm]") {
  // From X_0 on trial 2's own stream, 40 steps give (to rounding) the state
  // ClosedLoopStateAt rebuilds from the simulator's trajectory: X, the sums G and S
  // and the current block's u-bar.
  const Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  constexpr std::uint64_t kSeed = 5;
  constexpr std::int64_t kTrial = 2;
  constexpr std::int64_t kT = 40;
  const ClosedLoop loop(problem);
  ClosedLoopState state = InitialClosedLoopState(problem);
  const TrialStream stream(kSeed, kTrial);
  for (std::int64_t t = 0; t < kT; ++t) loop.Step(state, stream);
  const ClosedLoopState replayed = ClosedLoopStateAt(problem, kSeed, kTrial, kT);
  CHECK(state.t == replayed.t);
  CHECK((state.x - replayed.x).norm() <= kTrajectoryTolerance);
  CHECK((state.u_bar - replayed.u_bar).norm() <= kTrajectoryTolerance);
  CHECK((state.G - replayed.G).norm() <= kSumRelTolerance * replayed.G.norm());
  CHECK((state.S - replayed.S).norm() <= kSumRelTolerance * replayed.S.norm());
}

TEST_CASE("StudentTDisturbancesAreDrawnAsTheSimulatorDrawsThem", "[assump:disturbance]") {
  const Problem problem = StudentTExample();
  constexpr std::uint64_t kSeed = 9;
  constexpr std::int64_t kTrial = 1;
  constexpr std::int64_t kJ = 9;
  const TrajectoryRecorder recorder = Replay(problem, kSeed, kTrial, kJ + 4);
  ClosedLoopState state = ClosedLoopStateAt(problem, kSeed, kTrial, kJ);
  const ClosedLoop loop(problem);
  const TrialStream stream(kSeed, kTrial);
  for (int i = 0; i < 4; ++i) {
    loop.Step(state, stream);
    CHECK((state.x - recorder.steps[static_cast<std::size_t>(kJ + i)].x_next).norm() <=
          kTrajectoryTolerance);
  }
}

TEST_CASE("TheSameStateAndStreamGiveTheSameBits", "[alg:control-algorithm]") {
  const Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  const ClosedLoopState start = ClosedLoopStateAt(problem, 3, 0, 17);
  const ClosedLoop a(problem), b(problem);
  ClosedLoopState sa = start, sb = start;
  const TrialStream stream(11, 4);
  for (int i = 0; i < 6; ++i) CHECK(SameBits(a.Step(sa, stream), b.Step(sb, stream)));
  CHECK(SameBits(sa.G, sb.G));
  CHECK(SameBits(sa.S, sb.S));
  CHECK(SameBits(sa.x, sb.x));
}

TEST_CASE("RefusesALawItDoesNotDrawInsteadOfDrawingAnother", "[assump:exciting-noise]") {
  // Only a cast makes a value outside the enums (lib/noise_law.h); the simulator's
  // draws (sim::NoiseDrawsOf) refuse it in every entry point.
  Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  problem.v_law = static_cast<ExcitationLaw>(7);
  CHECK_THROWS_MATCHES(ClosedLoop(problem), InputError,
                       Catch::Message("ClosedLoop: the excitation law is ?, but must be one the "
                                      "simulator draws (uniform-ball)"));
  Options o;
  o.trials = 1;
  o.horizon = 3;
  CHECK_THROWS_MATCHES(Simulate(problem, o), InputError,
                       Catch::Message("Simulate: the excitation law is ?, but must be one the "
                                      "simulator draws (uniform-ball)"));
  problem = LoadPlantFile(CommittedPlant("example.toml"));
  problem.w_law = static_cast<DisturbanceLaw>(7);
  CHECK_THROWS_MATCHES(Simulate(problem, o), InputError,
                       Catch::Message("Simulate: the disturbance law is ?, but must be one the "
                                      "simulator draws (gaussian, student-t)"));
  CHECK_THROWS_MATCHES(BlockMap(problem, problem.A0, problem.B0, 1), InputError,
                       Catch::Message("BlockMap: the disturbance law is ?, but must be one the "
                                      "simulator draws (gaussian, student-t)"));
  CHECK_THROWS_AS(ClosedLoopStateAt(problem, 1, 0, -1), InputError);
}

// One rule for Sigma_W in every entry point of the simulator (lib/require.h): BlockMap and
// ClosedLoop once factored the lower triangle and accepted a Sigma_W that Simulate refused.
TEST_CASE("EveryEntryPointDecidesTheSymmetryOfSigmaWTheSameWay", "[sim][assump:disturbance]") {
  Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  const Eigen::MatrixXd symmetric = problem.Sigma_W;
  REQUIRE(symmetric.rows() >= 2);
  Options o;
  o.trials = 1;
  o.horizon = 3;
  // Off by far more than kSymmetryRelTol: refused by all three, in the same words.
  problem.Sigma_W(0, 1) += 0.25 * symmetric.cwiseAbs().maxCoeff();
  const auto message = [](auto&& run) {
    try {
      run();
    } catch (const InputError& e) {
      const std::string what = e.what();
      return what.substr(0, what.find(" has asymmetry ")) + " / " +
             what.substr(what.rfind(", but must be"));
    }
    return std::string("accepted");
  };
  CHECK(message([&] { Simulate(problem, o); }) == "Simulate: Sigma_W / , but must be symmetric");
  CHECK(message([&] { ClosedLoop{problem}; }) == "ClosedLoop: Sigma_W / , but must be symmetric");
  CHECK(message([&] { BlockMap(problem, problem.A0, problem.B0, 1); }) ==
        "BlockMap: Sigma_W / , but must be symmetric");
  // Within the tolerance (rounding of whoever wrote it): accepted by all three.
  problem.Sigma_W = symmetric;
  problem.Sigma_W(0, 1) += 0.1 * kSymmetryRelTol * symmetric.cwiseAbs().maxCoeff();
  CHECK_NOTHROW(Simulate(problem, o));
  CHECK_NOTHROW(ClosedLoop(problem));
  CHECK_NOTHROW(BlockMap(problem, problem.A0, problem.B0, 1));
}

}  // namespace
}  // namespace sim_closed_loop_test
}  // namespace boundcheck::sim
