// Every lane kernel (the fixed-size instantiations and the run-time-sized one)
// reproduces the general kernel bit for bit: statistics, first violations and
// replayed trajectories, for sizes with and without a fixed-size instantiation,
// every mode, Gaussian and Student-t W, any thread count and shard split.
#include <catch2/catch.hpp>

#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include "tests/support/example_plants.h"
#include "lib/sim/detail/kernel_dispatch.h"
#include "lib/sim/simulator.h"
#include "tests/lib/sim_test_support.h"

namespace boundcheck::sim {
namespace sim_kernels_test {
namespace {
using testing::RequireIdentical;
using testing::SameBits;
using testing::SomeBounds;


std::vector<Problem> Sizes() {
  return {Plant1Problem(),       LargerProblem(),       SizedProblem(1, 1, 1), SizedProblem(2, 1, 1),
          SizedProblem(2, 2, 1), SizedProblem(3, 1, 3), SizedProblem(3, 2, 2), SizedProblem(5, 2, 3),
          SizedProblem(4, 3, 2), SizedProblem(2, 4, 1), SizedProblem(8, 1, 8), SizedProblem(8, 8, 1)};
}

Options SomeOptions(Mode mode) {
  Options o;
  o.mode = mode;
  o.trials = 21;  // a partial group of 16 lanes
  o.horizon = 90;
  o.bounds = SomeBounds();
  o.times = {7, 33};
  return o;
}

TEST_CASE("EveryLaneKernelReproducesTheGeneralKernelBitForBit", "[sim][kernels]") {
  for (const Problem& p : Sizes()) {
    // The last variant: Algorithm 1 without excitation (x0 = 0, so Z_1 = 0 and the
    // first learning block takes the exact routine in every lane).
    for (int variant = 0; variant < 4; ++variant) {
      const Mode mode = variant == 1 ? Mode::kFrozenEstimate
                        : variant == 2 ? Mode::kUncontrolled
                                       : Mode::kAlgorithm1;
      const bool no_v = variant == 3;
      CAPTURE(p.name, ToString(mode), no_v);
      Options o = SomeOptions(mode);
      o.disable_excitation = no_v;
      o.kernel = Kernel::kGeneral;
      const Result general = Simulate(p, o);
      CHECK(general.kernel == "general");
      for (Kernel kernel : {Kernel::kAuto, Kernel::kRuntimeLanes}) {
        // Without the fixed-size kernels (BOUNDCHECK_FIXED_KERNELS=OFF) kAuto runs the
        // run-time-sized one, which the next pass checks: once is enough there.
        if (kernel == Kernel::kAuto && !detail::FixedKernelsBuilt()) continue;
        o.kernel = kernel;
        o.threads = 2;
        const Result lanes = Simulate(p, o);
        CAPTURE(lanes.kernel);
        CHECK(lanes.kernel.rfind(kernel == Kernel::kRuntimeLanes ? "lanes<" : "", 0) == 0);
        CHECK(lanes.kernel != "general");
        RequireIdentical(general, lanes);
        CHECK(lanes.fallback_solves == general.fallback_solves);
        o.threads = 1;
        o.trials_from = 5;
        o.trials_to = 19;
        const Result shard = Simulate(p, o);
        o.kernel = Kernel::kGeneral;
        RequireIdentical(Simulate(p, o), shard);
        o.trials_from = 0;
        o.trials_to = -1;
      }
      if (mode == Mode::kAlgorithm1) {
        // Both certificate outcomes occur: the exact routine when the first samples are
        // dependent (no excitation), the certified formulas otherwise.
        if (no_v) {
          CHECK(general.fallback_solves >= general.trials);
        } else {
          CHECK(general.fallback_solves < general.trials * (general.horizon / general.kappa));
        }
      }
    }
  }
}

TEST_CASE("LaneKernelTrajectoriesEqualTheGeneralKernelsToTheBit", "[sim][kernels]") {
  for (const Problem& p : Sizes()) {
    CAPTURE(p.name);
    Options o = SomeOptions(Mode::kAlgorithm1);
    TrajectoryRecorder general, runtime, fixed;
    o.kernel = Kernel::kGeneral;
    ReplayTrial(p, o, 9, &general);
    o.kernel = Kernel::kRuntimeLanes;
    ReplayTrial(p, o, 9, &runtime);
    o.kernel = Kernel::kAuto;
    ReplayTrial(p, o, 9, &fixed);
    for (const TrajectoryRecorder* r : {&runtime, &fixed}) {
      REQUIRE(r->steps.size() == general.steps.size());
      REQUIRE(r->blocks.size() == general.blocks.size());
      for (std::size_t k = 0; k < general.steps.size(); ++k) {
        CHECK(SameBits(r->steps[k].x_next, general.steps[k].x_next));
        CHECK(SameBits(r->steps[k].u, general.steps[k].u));
      }
      for (std::size_t k = 0; k < general.blocks.size(); ++k) {
        CHECK(SameBits(r->blocks[k].A_bar, general.blocks[k].A_bar));
        CHECK(SameBits(r->blocks[k].B_bar, general.blocks[k].B_bar));
        CHECK(SameBits(r->blocks[k].u_bar, general.blocks[k].u_bar));
      }
    }
  }
}

TEST_CASE("TheControlRecordHasTheBitsOfTheReplayedTrajectory", "[sim][kernels]") {
  // Options::control_times: U_t of every trial at the asked times, from every kernel,
  // any thread count or shard, equal to the u of ReplayTrial's StepRecord (what certify's
  // |U_t| summary replayed every trial for before).
  for (const Problem& p : {Plant1Problem(), SizedProblem(3, 2, 2), SizedProblem(5, 4, 2),
                           SizedProblem(9, 1, 9)}) {
    for (const Mode mode : {Mode::kAlgorithm1, Mode::kUncontrolled}) {
      CAPTURE(p.name, ToString(mode));
      Options o = SomeOptions(mode);
      o.control_times = {0, 1, 2, 31, 88, 89};
      const std::size_t G = o.control_times.size(), m = static_cast<std::size_t>(p.m());
      std::vector<Result> runs;
      for (Kernel kernel : {Kernel::kGeneral, Kernel::kAuto, Kernel::kRuntimeLanes}) {
        if (kernel != Kernel::kGeneral && p.n() > 8) continue;
        o.kernel = kernel;
        o.threads = kernel == Kernel::kAuto ? 2 : 1;
        runs.push_back(Simulate(p, o));
      }
      const Result& first = runs.front();
      REQUIRE(first.control.size() == G * m * static_cast<std::size_t>(first.count()));
      for (const Result& r : runs) CHECK(SameBits(r.control, first.control));
      o.kernel = Kernel::kAuto;
      o.trials_from = 5;
      o.trials_to = 19;
      const Result shard = Simulate(p, o);
      for (const std::int64_t trial : {std::int64_t{5}, std::int64_t{9}, std::int64_t{18}}) {
        TrajectoryRecorder rec;
        ReplayTrial(p, o, trial, &rec);
        for (std::size_t g = 0; g < G; ++g) {
          const StepRecord& step = rec.steps[static_cast<std::size_t>(o.control_times[g])];
          REQUIRE(step.t == o.control_times[g]);
          for (std::size_t j = 0; j < m; ++j) {
            const double whole = first.control[(g * m + j) * static_cast<std::size_t>(first.count()) +
                                               static_cast<std::size_t>(trial)];
            const double part = shard.control[(g * m + j) * static_cast<std::size_t>(shard.count()) +
                                              static_cast<std::size_t>(trial - 5)];
            CHECK(std::bit_cast<std::uint64_t>(whole) == std::bit_cast<std::uint64_t>(step.u(j)));
            CHECK(std::bit_cast<std::uint64_t>(part) == std::bit_cast<std::uint64_t>(step.u(j)));
          }
        }
      }
    }
  }
  // Unsorted, repeated or outside [0, T): refused with the time named.
  Options bad = SomeOptions(Mode::kAlgorithm1);
  for (const std::vector<std::int64_t>& times :
       {std::vector<std::int64_t>{3, 2}, {4, 4}, {-1}, {90}}) {
    bad.control_times = times;
    CHECK_THROWS_WITH(Simulate(Plant1Problem(), bad),
                      Catch::Contains("Simulate: control_times[") && Catch::Contains("in [0, T) = [0, 90)"));
  }
  bad.control_times.clear();
  CHECK(Simulate(Plant1Problem(), bad).control.empty());
}

TEST_CASE("StudentTLanesReproduceTheGeneralKernel", "[sim][kernels][assump:disturbance]") {
  for (Problem p : {SizedProblem(3, 2, 2), SizedProblem(5, 3, 2)}) {
    p.w_law = DisturbanceLaw::kStudentT;
    p.w_dof = 5.0;
    Options o = SomeOptions(Mode::kAlgorithm1);
    o.kernel = Kernel::kGeneral;
    const Result general = Simulate(p, o);
    o.kernel = Kernel::kRuntimeLanes;
    RequireIdentical(general, Simulate(p, o));
  }
}

TEST_CASE("LaneKernelsCoverEverySizeUpToEightStates", "[sim][kernels]") {
  CHECK(Simulate(SizedProblem(3, 3, 1), SomeOptions(Mode::kAlgorithm1)).kernel == "lanes<3,3,1>x16");
  CHECK(Simulate(SizedProblem(9, 1, 9), SomeOptions(Mode::kAlgorithm1)).kernel == "general");
  if (detail::FixedKernelsBuilt()) {
    CHECK(Simulate(SizedProblem(3, 2, 2), SomeOptions(Mode::kAlgorithm1)).kernel == "fixed<3,2,2>x16");
    CHECK(Simulate(Plant1Problem(), SomeOptions(Mode::kAlgorithm1)).kernel == "fixed<2,1,2>x16");
  } else {
    // BOUNDCHECK_FIXED_KERNELS=OFF (the clang ASan+UBSan build): the sizes that have a
    // fixed-size instantiation elsewhere run the run-time-sized kernel here.
    WARN("fixed-size kernels not built (BOUNDCHECK_FIXED_KERNELS=OFF): their names are not checked");
    CHECK(Simulate(SizedProblem(3, 2, 2), SomeOptions(Mode::kAlgorithm1)).kernel == "lanes<3,2,2>x16");
    CHECK(Simulate(Plant1Problem(), SomeOptions(Mode::kAlgorithm1)).kernel == "lanes<2,1,2>x16");
  }
}

TEST_CASE("TrialsPerGroupIsTheLockstepWidthOfTheKernelSimulatePicks", "[sim][kernels]") {
  Options o = SomeOptions(Mode::kAlgorithm1);
  for (const Problem& p : {Plant1Problem(), SizedProblem(3, 3, 1), SizedProblem(8, 8, 1)}) {
    const Result r = Simulate(p, o);
    CHECK(r.kernel.ends_with("x16"));
    CHECK(TrialsPerGroup(p, o) == 16);
  }
  CHECK(Simulate(SizedProblem(9, 1, 9), o).kernel == "general");
  CHECK(TrialsPerGroup(SizedProblem(9, 1, 9), o) == 1);
  o.kernel = Kernel::kGeneral;
  CHECK(TrialsPerGroup(Plant1Problem(), o) == 1);
  o.kernel = Kernel::kRuntimeLanes;
  CHECK(TrialsPerGroup(Plant1Problem(), o) == 16);
  CHECK_THROWS_AS(TrialsPerGroup(SizedProblem(9, 1, 9), o), InputError);
  CHECK_THROWS_AS(Simulate(SizedProblem(9, 1, 9), o), InputError);
}

}  // namespace
}  // namespace sim_kernels_test
}  // namespace boundcheck::sim
