// Run-time dispatch of the lane kernels (lib/sim/detail/kernel_dispatch.h): the
// x86-64-v3 and x86-64-v4 variants give the same bits on the same streams (plants with
// fixed-size kernels, the run-time-sized kernel, the general kernel, every mode,
// Student-t W, trajectories), the choice follows sim::Options::isa and BOUNDCHECK_ISA,
// and a request this build or CPU cannot honour is an InputError (simulate: exit 2).
// The comparison needs a CPU that runs x86-64-v4; elsewhere it says it was skipped
// (ctest "lib: the v3 and v4 lane kernels give the same bits", tests/CMakeLists.txt).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "lib/errors.h"
#include "lib/sim/detail/kernel_dispatch.h"
#include "lib/sim/simulator.h"
#include "tests/lib/sim_test_support.h"
#include "tests/support/example_plants.h"

namespace boundcheck::sim {
namespace sim_isa_test {
namespace {
using testing::RequireIdentical;
using testing::SameBits;
using testing::SomeBounds;


// Sets (or, with nullopt, unsets) BOUNDCHECK_ISA and the CPU answer for one scope.
class IsaEnvironment {
 public:
  IsaEnvironment(std::optional<std::string> env, std::optional<bool> cpu_v4 = std::nullopt) {
    if (const char* old = std::getenv("BOUNDCHECK_ISA")) old_ = old;
    if (env) {
      setenv("BOUNDCHECK_ISA", env->c_str(), 1);
    } else {
      unsetenv("BOUNDCHECK_ISA");
    }
    detail::OverrideCpuRunsV4ForTests(cpu_v4);
  }
  ~IsaEnvironment() {
    if (old_) {
      setenv("BOUNDCHECK_ISA", old_->c_str(), 1);
    } else {
      unsetenv("BOUNDCHECK_ISA");
    }
    detail::OverrideCpuRunsV4ForTests(std::nullopt);
  }
  IsaEnvironment(const IsaEnvironment&) = delete;
  IsaEnvironment& operator=(const IsaEnvironment&) = delete;

 private:
  std::optional<std::string> old_;
};

bool Dispatches() { return detail::BuiltIsaNames().size() == 2; }

Options SomeOptions(Mode mode) {
  Options o;
  o.mode = mode;
  o.trials = 37;  // two full groups of 16 lanes and a partial one
  o.horizon = 120;
  o.bounds = SomeBounds();
  o.times = {7, 33};
  return o;
}

// The message of the InputError that Simulate(p, o) throws ("" when it does not throw).
std::string SimulateError(const Problem& p, const Options& o) {
  try {
    Simulate(p, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

struct Run {
  int status = -1;
  std::string output;  // stdout and stderr
};
Run RunCommand(const std::string& command) {
  Run r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe) != nullptr) r.output += buf.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}
const std::string kSimulate =
    std::string(BOUNDCHECK_BINARY) + " simulate --example plant1 --trials 40 --horizon 60 --threads 1";

}  // namespace

// Hidden ([.]): ctest runs it by its tag, and reports a machine without x86-64-v4 as
// skipped (SKIP_REGULAR_EXPRESSION on the line below) rather than as a pass.
TEST_CASE("TheV3AndV4LaneKernelsGiveTheSameBits", "[.][isa][sim]") {
  const IsaEnvironment env(std::nullopt);
  if (!Dispatches() || !detail::CpuRunsV4()) {
    const std::string why = !Dispatches()
                                ? "this build has one instruction set (" + detail::BuiltIsaNames()[0] + ")"
                                : std::string("this CPU does not run x86-64-v4");
    WARN("SKIPPED: the v3 / v4 comparison did not run: " << why);
    std::printf("SKIPPED: the v3 / v4 comparison did not run: %s\n", why.c_str());
    return;
  }
  std::vector<Problem> sizes = {Plant1Problem(),       LargerProblem(),       SizedProblem(1, 1, 1),
                                SizedProblem(2, 2, 1), SizedProblem(3, 1, 3), SizedProblem(3, 2, 2),
                                SizedProblem(5, 2, 3), SizedProblem(3, 3, 1), SizedProblem(4, 3, 2),
                                SizedProblem(8, 2, 4), SizedProblem(9, 1, 3)};
  Problem student = SizedProblem(3, 2, 2);
  student.w_law = DisturbanceLaw::kStudentT;
  student.w_dof = 5.0;
  sizes.push_back(student);
  int compared = 0;
  for (const Problem& p : sizes) {
    for (int variant = 0; variant < 4; ++variant) {
      const Mode mode = variant == 1 ? Mode::kFrozenEstimate
                        : variant == 2 ? Mode::kUncontrolled
                                       : Mode::kAlgorithm1;
      for (Kernel kernel : {Kernel::kAuto, Kernel::kRuntimeLanes, Kernel::kGeneral}) {
        if (kernel == Kernel::kRuntimeLanes && (p.n() > 8 || p.m() > 8)) continue;
        CAPTURE(p.name, p.n(), p.m(), p.kappa, ToString(mode), variant, ToString(kernel));
        Options o = SomeOptions(mode);
        o.disable_excitation = variant == 3;  // the exact routines in every lane
        o.kernel = kernel;
        o.threads = 2;
        o.isa = Isa::kV3;
        const Result v3 = Simulate(p, o);
        o.isa = Isa::kV4;
        const Result v4 = Simulate(p, o);
        CHECK(v3.kernel == v4.kernel);
        if (v3.kernel == "general") {
          CHECK(v3.isa == "x86-64-v3");
          CHECK(v4.isa == "x86-64-v3");  // the general kernel is the build's own code
        } else {
          CHECK(v3.isa == "x86-64-v3");
          CHECK(v4.isa == "x86-64-v4");
        }
        RequireIdentical(v3, v4);
        CHECK(v3.fallback_solves == v4.fallback_solves);
        ++compared;
      }
    }
    // One replayed trajectory per size, step by step.
    Options o = SomeOptions(Mode::kAlgorithm1);
    TrajectoryRecorder r3, r4;
    o.isa = Isa::kV3;
    ReplayTrial(p, o, 21, &r3);
    o.isa = Isa::kV4;
    ReplayTrial(p, o, 21, &r4);
    REQUIRE(r3.steps.size() == r4.steps.size());
    REQUIRE(r3.blocks.size() == r4.blocks.size());
    for (std::size_t k = 0; k < r3.steps.size(); ++k) {
      CHECK(SameBits(r3.steps[k].x_next, r4.steps[k].x_next));
      CHECK(SameBits(r3.steps[k].u, r4.steps[k].u));
    }
    for (std::size_t k = 0; k < r3.blocks.size(); ++k) {
      CHECK(SameBits(r3.blocks[k].A_bar, r4.blocks[k].A_bar));
      CHECK(SameBits(r3.blocks[k].u_bar, r4.blocks[k].u_bar));
    }
  }
  CHECK(compared >= 100);
  // The negative control: the comparison sees a one-ulp change in one value.
  Options o = SomeOptions(Mode::kAlgorithm1);
  o.isa = Isa::kV4;
  Result a = Simulate(Plant1Problem(), o), b = a;
  b.state_norm[5] = std::nextafter(b.state_norm[5], 1e300);
  CHECK_FALSE(testing::SameBits(a.state_norm, b.state_norm));
}

TEST_CASE("TheIsaFollowsTheRequestAndTheEnvironment", "[isa][sim]") {
  const Problem p = Plant1Problem();
  Options o = SomeOptions(Mode::kAlgorithm1);
  o.trials = 16;
  o.horizon = 40;
  CHECK(ToString(Isa::kAuto) == std::string("auto"));
  for (std::string_view name : IsaNames()) CHECK(ToString(*IsaFromString(name)) == name);
  for (const char* bad : {"", "V4", " v4", "v4 ", "x86-64-v4", "avx512", "v5"}) {
    CAPTURE(bad);
    CHECK_FALSE(IsaFromString(bad).has_value());
  }
  const std::string base = detail::BuiltIsaNames()[0];
  if (!Dispatches()) {
    const IsaEnvironment env(std::nullopt);
    CHECK(Simulate(p, o).isa == base);
    o.isa = Isa::kV4;
    CHECK(SimulateError(p, o) == "Simulate: isa is 'v4', but must be auto in this build, which has one "
                                 "instruction set (" + base + ")");
    return;
  }
  CHECK(base == "x86-64-v3");
  {
    const IsaEnvironment env(std::nullopt, true);
    CHECK(Simulate(p, o).isa == "x86-64-v4");  // auto: the best the CPU runs
    o.isa = Isa::kV3;
    CHECK(Simulate(p, o).isa == "x86-64-v3");
    o.isa = Isa::kAuto;
  }
  {
    const IsaEnvironment env(std::nullopt, false);  // a CPU without AVX-512
    CHECK(Simulate(p, o).isa == "x86-64-v3");
    o.isa = Isa::kV4;
    CHECK(SimulateError(p, o) ==
          "Simulate: isa is 'v4', but must be v3 or auto on this CPU, which does not run x86-64-v4");
    o.isa = Isa::kAuto;
  }
  {
    const IsaEnvironment env("v3", true);
    CHECK(Simulate(p, o).isa == "x86-64-v3");
    o.isa = Isa::kV4;  // an explicit request wins over the environment
    CHECK(Simulate(p, o).isa == "x86-64-v4");
    o.isa = Isa::kAuto;
  }
  {
    const IsaEnvironment env("v4", false);
    CHECK(SimulateError(p, o) == "Simulate: the environment variable BOUNDCHECK_ISA is 'v4', but must "
                                 "be v3 or auto on this CPU, which does not run x86-64-v4");
  }
  {
    const IsaEnvironment env("auto", true);
    CHECK(Simulate(p, o).isa == "x86-64-v4");
  }
  {
    const IsaEnvironment env("", true);  // set but empty: as if unset
    CHECK(Simulate(p, o).isa == "x86-64-v4");
  }
  for (const char* bad : {"V4", " v4", "v4,v3", "x86-64-v4", "native", "0"}) {
    CAPTURE(bad);
    const IsaEnvironment env(std::string(bad), true);
    CHECK(SimulateError(p, o) == "Simulate: the environment variable BOUNDCHECK_ISA is '" +
                                     std::string(bad) + "', but must be v3, v4 or auto");
  }
}

TEST_CASE("SimulateIsaOptionSaysWhichRanAndRefusesWhatItCannotRun", "[isa][sim][cli]") {
  if (std::string(BOUNDCHECK_BINARY) == "false") {  // fuzz/CMakeLists.txt: no command for this layer
    WARN("the clang sanitizer build runs no command from tests/lib: simulate --isa is tested in the release build");
    return;
  }
  const IsaEnvironment env(std::nullopt);
  const Run v3 = RunCommand(kSimulate + " --json --isa v3");
  REQUIRE(v3.status == 0);
  const std::string base = detail::BuiltIsaNames()[0];
  if (Dispatches()) {
    CHECK(v3.output.find("\"isa\": \"x86-64-v3\"") != std::string::npos);
    const Run auto_run = RunCommand(kSimulate + " --json");
    REQUIRE(auto_run.status == 0);
    const std::string best = detail::CpuRunsV4() ? "x86-64-v4" : "x86-64-v3";
    CHECK(auto_run.output.find("\"isa\": \"" + best + "\"") != std::string::npos);
    const Run text = RunCommand("BOUNDCHECK_ISA=v3 " + kSimulate);
    REQUIRE(text.status == 0);
    CHECK(text.output.find("kernel fixed<2,1,2>x16, x86-64-v3)") != std::string::npos);
    const Run v4 = RunCommand(kSimulate + " --json --isa v4");
    if (detail::CpuRunsV4()) {
      REQUIRE(v4.status == 0);
      CHECK(v4.output.find("\"isa\": \"x86-64-v4\"") != std::string::npos);
    } else {
      CHECK(v4.status == 2);
      CHECK(v4.output.find("Simulate: isa is 'v4', but must be v3 or auto on this CPU") != std::string::npos);
    }
  }
  for (const char* bad : {"V4", "avx512", "''", "v4,v3"}) {
    CAPTURE(bad);
    const Run r = RunCommand(kSimulate + " --isa " + bad);
    CHECK(r.status == 2);
    CHECK(r.output.find("simulate: --isa is '") != std::string::npos);
    CHECK(r.output.find("', but must be auto, v3 or v4") != std::string::npos);
  }
  const Run env_bad = RunCommand("BOUNDCHECK_ISA=avx512 " + kSimulate);
  CHECK(env_bad.status == 2);
  CHECK(env_bad.output.find("the environment variable BOUNDCHECK_ISA is 'avx512', but must be v3, v4 or auto") !=
        std::string::npos);
}

}  // namespace sim_isa_test
}  // namespace boundcheck::sim
