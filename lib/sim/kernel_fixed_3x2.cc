// Fixed-size lane kernel for n = 3, m = 2, kappa = 2 (its own translation unit: the
// larger instantiations are the slowest to compile, and a parallel build takes
// them side by side).
#include "lib/sim/kernel_fixed.h"

namespace boundcheck::sim::detail {

void RunFixed322(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks,
                  TrajectorySink* trajectory) {
  FixedKernel<3, 2, 2> kernel(plan, sinks, trajectory);
  DriveRange(kernel, plan, begin, end, sinks);
}

}  // namespace boundcheck::sim::detail
