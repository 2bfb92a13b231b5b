// Fixed-size lane kernel for n = 5, m = 2, kappa = 3 (its own translation unit: the
// larger instantiations are the slowest to compile, and a parallel build takes
// them side by side).
#include "lib/sim/kernel_fixed.h"

namespace boundcheck::sim::detail {

BC_DEFINE_FIXED_RUNNER(5, 2, 3)

}  // namespace boundcheck::sim::detail
