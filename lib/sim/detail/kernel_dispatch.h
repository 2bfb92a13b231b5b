#pragma once
// Whether this build has the fixed-size lane kernels (lib/sim/detail/kernel_fixed_*.cc).
//
// BOUNDCHECK_FIXED_KERNELS (CMake option of the same name, default ON) decides it at
// compile time. With it OFF the fixed-size instantiations are left out of the build
// and out of the dispatch (lib/sim/detail/kernel_dispatch.cc): every size n, m <= 8 runs the
// run-time-sized lane kernel, the others the general one. Both run the same source as
// the fixed sizes (lib/sim/detail/lane_kernel.inc) and give the same bits
// (tests/lib/sim_kernels_test.cc, in the build that has both), so only
// Result::kernel's name changes ("lanes<2,1,2>x16" for "fixed<2,1,2>x16"). The clang
// ASan+UBSan build (fuzz/CMakeLists.txt) turns it off: the instrumented fixed sizes
// cost about 250 CPU-s each to compile (docs/build-notes.md, "Sanitizers").
#ifndef BOUNDCHECK_FIXED_KERNELS
#define BOUNDCHECK_FIXED_KERNELS 1
#endif

namespace boundcheck::sim::detail {

// True when the fixed-size instantiations were compiled in (BOUNDCHECK_FIXED_KERNELS).
bool FixedKernelsBuilt();

}  // namespace boundcheck::sim::detail
