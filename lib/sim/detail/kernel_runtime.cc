// The run-time-sized lane kernel (compiled once per instruction set,
// cmake/BoundcheckArch.cmake; the eigenvalue routine it calls is
// lib/sim/detail/lane_eigenvalue.cc, compiled once).
#include "lib/sim/detail/kernel_runtime.h"

namespace boundcheck::sim::detail {
inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h

void RunRuntimeLanes(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks,
                     TrajectorySink* trajectory) {
  RuntimeKernel kernel(plan, sinks, trajectory);
  DriveRange(kernel, plan, begin, end, sinks);
}

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
