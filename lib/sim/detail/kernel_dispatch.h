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

// Whether this build has a second, x86-64-v4 copy of the lane kernels beside the
// build's own x86-64-v3 one (cmake/BoundcheckArch.cmake defines it for boundcheck_lib:
// the default build on an x86-64-v3 machine). Without it the one variant runs.
#ifndef BOUNDCHECK_SIM_DISPATCH
#define BOUNDCHECK_SIM_DISPATCH 0
#endif
// The name of the build's own instruction set ("x86-64-v3", "native", ...; the
// BOUNDCHECK_ARCH_USED of cmake/BoundcheckArch.cmake).
#ifndef BOUNDCHECK_SIM_BASE_ISA
#define BOUNDCHECK_SIM_BASE_ISA "compiler default"
#endif

#include <optional>
#include <string>
#include <vector>

#include "lib/sim/simulator.h"

namespace boundcheck::sim::detail {

// True when the fixed-size instantiations were compiled in (BOUNDCHECK_FIXED_KERNELS).
bool FixedKernelsBuilt();

// The lane kernels of one instruction set (lib/sim/detail/kernel_dispatch.cc).
struct LaneKernels;

// Run-time dispatch: the variant `requested` names (sim::Options::isa; kAuto: the
// environment variable BOUNDCHECK_ISA = v3 | v4 | auto when set, else the best this
// CPU runs). Throws InputError when the request is not one this build has or this CPU
// runs ("Simulate: isa is 'v4', but must be ..."). Every variant gives the same bits
// (tests/lib/sim_isa_test.cc).
const LaneKernels& ChooseLaneKernels(Isa requested);
// "x86-64-v3", "x86-64-v4", or the build's own name without dispatch.
std::string IsaName(const LaneKernels& kernels);
// The names of the variants this build has, the build's own first.
std::vector<std::string> BuiltIsaNames();

// True when this CPU runs x86-64-v4: AVX-512 F, CD, BW, DQ and VL (cpuid leaf 7),
// with the OS saving the opmask and zmm registers (XCR0 by xgetbv).
bool CpuRunsV4();
// For tests: what CpuRunsV4 answers (nullopt: cpuid's answer again).
void OverrideCpuRunsV4ForTests(std::optional<bool> runs);

}  // namespace boundcheck::sim::detail
