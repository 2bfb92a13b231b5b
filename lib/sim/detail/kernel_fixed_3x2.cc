// Fixed-size lane kernel for n = 3, m = 2, kappa = 2 (its own translation unit: the
// larger instantiations are the slowest to compile, and a parallel build takes
// them side by side).
// Nothing when BOUNDCHECK_FIXED_KERNELS is 0 (lib/sim/detail/kernel_dispatch.h).
#include "lib/sim/detail/kernel_dispatch.h"
#if BOUNDCHECK_FIXED_KERNELS
#include "lib/sim/detail/kernel_fixed.h"

namespace boundcheck::sim::detail {
inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h

BC_DEFINE_FIXED_RUNNER(3, 2, 2)

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
#endif  // BOUNDCHECK_FIXED_KERNELS
