// Fixed-size lane kernels for the one- and two-state sizes (the paper's plants
// are (2, 1, 2)).
// Nothing when BOUNDCHECK_FIXED_KERNELS is 0 (lib/sim/detail/kernel_dispatch.h).
#include "lib/sim/detail/kernel_dispatch.h"
#if BOUNDCHECK_FIXED_KERNELS
#include "lib/sim/detail/kernel_fixed.h"

namespace boundcheck::sim::detail {
inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h

BC_DEFINE_FIXED_RUNNER(1, 1, 1)
BC_DEFINE_FIXED_RUNNER(2, 1, 2)
BC_DEFINE_FIXED_RUNNER(2, 2, 1)

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
#endif  // BOUNDCHECK_FIXED_KERNELS
