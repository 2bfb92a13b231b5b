#pragma once
// The fixed-size lane kernel: lib/sim/detail/lane_kernel.inc with the sizes (n, m, kappa)
// as compile-time constants and every loop unrolled, so that a group's packs stay
// in registers. Instantiated for a few sizes (lib/sim/detail/kernel_fixed_*.cc); every
// other n <= 8 runs the same source with run-time sizes (lib/sim/detail/kernel_runtime.h),
// which gives the same bits.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lib/linalg.h"
#include "lib/sim/detail/engine_internal.h"
#include "lib/sim/estimator.h"
#include "lib/sim/detail/lane_dims.h"
#include "lib/sim/detail/lanes.h"
#include "lib/sim/philox.h"
#include "lib/sim/random_stream.h"
#include "lib/sim/variates.h"
#include "lib/sim/detail/variates_lanes.h"

namespace boundcheck::sim::detail {
inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h
namespace unrolled {
#define BC_UNROLL _Pragma("GCC unroll 64")
#include "lib/sim/detail/lane_kernel.inc"
#undef BC_UNROLL
}  // namespace unrolled

template <int N, int M, int K>
using FixedKernel = unrolled::LaneKernel<FixedDims<N, M, K>>;

// Defines RunFixedNMK of lib/sim/detail/engine_internal.h for one instantiation.
#define BC_DEFINE_FIXED_RUNNER(N, M, K)                                                        \
  void RunFixed##N##M##K(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks, \
                         TrajectorySink* trajectory) {                                         \
    FixedKernel<N, M, K> kernel(plan, sinks, trajectory);                                      \
    DriveRange(kernel, plan, begin, end, sinks);                                               \
  }

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
