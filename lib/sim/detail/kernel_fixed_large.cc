// Fixed-size lane kernels for three and four states (its own translation unit:
// these are the slowest to compile).
// Nothing when BOUNDCHECK_FIXED_KERNELS is 0 (lib/sim/detail/kernel_dispatch.h).
#include "lib/sim/detail/kernel_dispatch.h"
#if BOUNDCHECK_FIXED_KERNELS
#include "lib/sim/detail/kernel_fixed.h"

namespace boundcheck::sim::detail {
inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h

BC_DEFINE_FIXED_RUNNER(3, 1, 3)
BC_DEFINE_FIXED_RUNNER(4, 2, 2)

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
#endif  // BOUNDCHECK_FIXED_KERNELS
