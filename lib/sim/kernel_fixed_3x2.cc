// Fixed-size lane kernel for n = 3, m = 2, kappa = 2 (its own translation unit: the
// larger instantiations are the slowest to compile, and a parallel build takes
// them side by side).
#include "lib/sim/kernel_fixed.h"

namespace boundcheck::sim::detail {

BC_DEFINE_FIXED_RUNNER(3, 2, 2)

}  // namespace boundcheck::sim::detail
