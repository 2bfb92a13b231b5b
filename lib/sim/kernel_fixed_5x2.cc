// Fixed-size lane kernel for n = 5, m = 2, kappa = 3 (its own translation unit: the
// larger instantiations are the slowest to compile, and a parallel build takes
// them side by side).
#include "lib/sim/kernel_fixed.h"

namespace boundcheck::sim::detail {

void RunFixed523(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks,
                  TrajectorySink* trajectory) {
  FixedKernel<5, 2, 3> kernel(plan, sinks, trajectory);
  DriveRange(kernel, plan, begin, end, sinks);
}

}  // namespace boundcheck::sim::detail
