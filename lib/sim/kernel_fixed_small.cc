// Fixed-size lane kernels for the one- and two-state sizes (the paper's plants
// are (2, 1, 2)).
#include "lib/sim/kernel_fixed.h"

namespace boundcheck::sim::detail {

BC_DEFINE_FIXED_RUNNER(1, 1, 1)
BC_DEFINE_FIXED_RUNNER(2, 1, 2)
BC_DEFINE_FIXED_RUNNER(2, 2, 1)

}  // namespace boundcheck::sim::detail
