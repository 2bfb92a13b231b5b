// Fixed-size lane kernels for three and four states (its own translation unit:
// these are the slowest to compile).
#include "lib/sim/kernel_fixed.h"

namespace boundcheck::sim::detail {

#define BC_FIXED_RUNNER(N, M, K)                                                              \
  void RunFixed##N##M##K(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks, \
                         TrajectorySink* trajectory) {                                        \
    FixedKernel<N, M, K> kernel(plan, sinks, trajectory);                                     \
    DriveRange(kernel, plan, begin, end, sinks);                                              \
  }
BC_FIXED_RUNNER(3, 1, 3)
BC_FIXED_RUNNER(4, 2, 2)
#undef BC_FIXED_RUNNER

}  // namespace boundcheck::sim::detail
