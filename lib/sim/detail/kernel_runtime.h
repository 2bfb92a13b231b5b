#pragma once
// The run-time-sized lane kernel: lib/sim/detail/lane_kernel.inc with n, m, kappa read
// at run time (n <= kLaneMaxN, m <= kLaneMaxM) and plain loops. One
// instantiation (lib/sim/detail/kernel_runtime.cc) serves every size without a
// fixed-size one; its arithmetic is that of the fixed-size kernel operation for
// operation, and the general kernel evaluates its block-start formulas, so all
// three give the same bits.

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
namespace looped {
#define BC_UNROLL
#include "lib/sim/detail/lane_kernel.inc"
#undef BC_UNROLL
}  // namespace looped

using RuntimeKernel = looped::LaneKernel<RuntimeDims>;

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
