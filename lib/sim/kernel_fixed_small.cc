// Fixed-size lane kernels for the one- and two-state sizes (the paper's plants
// are (2, 1, 2)).
#include "lib/sim/kernel_fixed.h"

namespace boundcheck::sim::detail {

#define BC_FIXED_RUNNER(N, M, K)                                                              \
  void RunFixed##N##M##K(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks, \
                         TrajectorySink* trajectory) {                                        \
    FixedKernel<N, M, K> kernel(plan, sinks, trajectory);                                     \
    DriveRange(kernel, plan, begin, end, sinks);                                              \
  }
BC_FIXED_RUNNER(1, 1, 1)
BC_FIXED_RUNNER(2, 1, 2)
BC_FIXED_RUNNER(2, 2, 1)
#undef BC_FIXED_RUNNER

}  // namespace boundcheck::sim::detail
