// Which lane kernel runs a problem: a fixed-size instantiation when one exists
// for (n, m, kappa) (lib/sim/detail/kernel_fixed_*.cc), otherwise the run-time-sized one
// (lib/sim/detail/kernel_runtime.cc) for n <= 8, m <= 8. Both run the same source
// (lib/sim/detail/lane_kernel.inc) and give the same bits; the fixed-size ones are faster.
// A build with BOUNDCHECK_FIXED_KERNELS=0 (lib/sim/detail/kernel_dispatch.h) has no
// fixed-size instantiations: HasFixedKernel is false for every size.
#include "lib/sim/detail/kernel_dispatch.h"

#include <string>

#include "lib/sim/detail/engine_internal.h"
#include "lib/sim/detail/lane_dims.h"

namespace boundcheck::sim::detail {

namespace {

#if BOUNDCHECK_FIXED_KERNELS
struct FixedEntry {
  int n, m, kappa;
  LaneRunner run;
};

// The instantiations (lib/sim/detail/kernel_fixed_small.cc, _large.cc, _3x2.cc, _5x2.cc:
// several translation units, so that a parallel build compiles them side by side):
// the paper's plants (2, 1, 2), the smallest sizes, and a few multi-input ones.
const FixedEntry kFixed[] = {
    {1, 1, 1, &RunFixed111}, {2, 1, 2, &RunFixed212}, {2, 2, 1, &RunFixed221},
    {3, 1, 3, &RunFixed313}, {4, 2, 2, &RunFixed422}, {3, 2, 2, &RunFixed322},
    {5, 2, 3, &RunFixed523},
};

LaneRunner FindFixed(int n, int m, int kappa) {
  for (const FixedEntry& e : kFixed) {
    if (e.n == n && e.m == m && e.kappa == kappa) return e.run;
  }
  return nullptr;
}
#else
LaneRunner FindFixed(int, int, int) { return nullptr; }
#endif

}  // namespace

bool FixedKernelsBuilt() { return BOUNDCHECK_FIXED_KERNELS != 0; }

bool HasFixedKernel(int n, int m, int kappa) { return FindFixed(n, m, kappa) != nullptr; }

bool HasRuntimeKernel(int n, int m) {
  return n >= 1 && n <= kLaneMaxN && m >= 1 && m <= kLaneMaxM;
}

std::string LaneKernelName(int n, int m, int kappa, bool fixed) {
  return std::string(fixed ? "fixed<" : "lanes<") + std::to_string(n) + "," + std::to_string(m) +
         "," + std::to_string(kappa) + ">x" + std::to_string(kFixedLanes);
}

void RunLanes(const Plan& plan, bool fixed, std::int64_t begin, std::int64_t end, Sinks& sinks,
              TrajectorySink* trajectory) {
  const LaneRunner run = fixed ? FindFixed(plan.n, plan.m, plan.kappa) : &RunRuntimeLanes;
  BOUNDCHECK_ASSERT(run != nullptr, "RunLanes: no fixed-size kernel for this size");
  run(plan, begin, end, sinks, trajectory);
}

}  // namespace boundcheck::sim::detail
