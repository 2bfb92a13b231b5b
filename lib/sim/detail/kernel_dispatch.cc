// Which lane kernel runs a problem: a fixed-size instantiation when one exists
// for (n, m, kappa) (lib/sim/detail/kernel_fixed_*.cc), otherwise the run-time-sized one
// (lib/sim/detail/kernel_runtime.cc) for n <= 8, m <= 8. Both run the same source
// (lib/sim/detail/lane_kernel.inc) and give the same bits; the fixed-size ones are faster.
// A build with BOUNDCHECK_FIXED_KERNELS=0 (lib/sim/detail/kernel_dispatch.h) has no
// fixed-size instantiations: HasFixedKernel is false for every size.
//
// And which instruction set runs them: the default build compiles those files twice,
// with its own flags (x86-64-v3, namespace isa_base) and for x86-64-v4 (namespace
// isa_v4, cmake/BoundcheckArch.cmake); ChooseLaneKernels picks one per run.
#include "lib/sim/detail/kernel_dispatch.h"

#include <atomic>
#include <cstdlib>
#include <string>
#include <string_view>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

#include "lib/require.h"
#include "lib/sim/detail/engine_internal.h"
#include "lib/sim/detail/lane_dims.h"

namespace boundcheck::sim::detail {

#if BOUNDCHECK_SIM_DISPATCH
namespace isa_v4 {  // the x86-64-v4 objects (BOUNDCHECK_SIM_ISA_NS=isa_v4)
BC_LANE_RUNNERS(BC_DECLARE_LANE_RUNNER)
}  // namespace isa_v4
#endif

struct FixedEntry {
  int n, m, kappa;
  LaneRunner run;
};

// The instantiations (lib/sim/detail/kernel_fixed_small.cc, _large.cc, _3x2.cc, _5x2.cc:
// several translation units, so that a parallel build compiles them side by side):
// the paper's plants (2, 1, 2), the smallest sizes, and a few multi-input ones.
#if BOUNDCHECK_FIXED_KERNELS
#define BC_FIXED_ENTRIES(ns)                                                             \
  {{1, 1, 1, &ns::RunFixed111}, {2, 1, 2, &ns::RunFixed212}, {2, 2, 1, &ns::RunFixed221}, \
   {3, 1, 3, &ns::RunFixed313}, {4, 2, 2, &ns::RunFixed422}, {3, 2, 2, &ns::RunFixed322}, \
   {5, 2, 3, &ns::RunFixed523}}
inline constexpr int kFixedCount = 7;
#else
#define BC_FIXED_ENTRIES(ns) {}
inline constexpr int kFixedCount = 0;
#endif

struct LaneKernels {
  const char* isa;  // "x86-64-v3", ... (IsaName)
  LaneRunner runtime;
  FixedEntry fixed[kFixedCount > 0 ? kFixedCount : 1];
};

namespace {

#if BOUNDCHECK_SIM_DISPATCH
const LaneKernels kBase = {"x86-64-v3", &isa_base::RunRuntimeLanes, BC_FIXED_ENTRIES(isa_base)};
const LaneKernels kV4 = {"x86-64-v4", &isa_v4::RunRuntimeLanes, BC_FIXED_ENTRIES(isa_v4)};
#else
const LaneKernels kBase = {BOUNDCHECK_SIM_BASE_ISA, &isa_base::RunRuntimeLanes,
                           BC_FIXED_ENTRIES(isa_base)};
#endif

LaneRunner FindFixed(const LaneKernels& k, int n, int m, int kappa) {
  for (int i = 0; i < kFixedCount; ++i) {
    const FixedEntry& e = k.fixed[i];
    if (e.n == n && e.m == m && e.kappa == kappa) return e.run;
  }
  return nullptr;
}

bool CpuidRunsV4() {
#if defined(__x86_64__) || defined(__i386__)
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & (1u << 27))) return false;  // OSXSAVE
  unsigned xcr0_lo = 0, xcr0_hi = 0;
  __asm__ volatile("xgetbv" : "=a"(xcr0_lo), "=d"(xcr0_hi) : "c"(0u));
  // XCR0: SSE (bit 1), AVX (2), opmask (5), ZMM_Hi256 (6), Hi16_ZMM (7) saved by the OS.
  if ((xcr0_lo & 0xE6u) != 0xE6u) return false;
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return false;
  // EBX: AVX512F (16), AVX512DQ (17), AVX512CD (28), AVX512BW (30), AVX512VL (31).
  constexpr unsigned kV4Bits = (1u << 16) | (1u << 17) | (1u << 28) | (1u << 30) | (1u << 31);
  return (b & kV4Bits) == kV4Bits;
#else
  return false;
#endif
}

// -1: ask cpuid; 0, 1: the tests' answer.
std::atomic<int> g_cpu_v4_override{-1};

// "v3, v4 or auto" for this build and CPU.
std::string Choices() {
  std::string out;
#if BOUNDCHECK_SIM_DISPATCH
  out = CpuRunsV4() ? "v3, v4 or auto" : "v3 or auto on this CPU, which does not run x86-64-v4";
#else
  out = std::string("auto in this build, which has one instruction set (") + BOUNDCHECK_SIM_BASE_ISA + ")";
#endif
  return out;
}

}  // namespace

bool FixedKernelsBuilt() { return BOUNDCHECK_FIXED_KERNELS != 0; }

bool HasFixedKernel(int n, int m, int kappa) { return FindFixed(kBase, n, m, kappa) != nullptr; }

bool HasRuntimeKernel(int n, int m) {
  return n >= 1 && n <= kLaneMaxN && m >= 1 && m <= kLaneMaxM;
}

std::string LaneKernelName(int n, int m, int kappa, bool fixed) {
  return std::string(fixed ? "fixed<" : "lanes<") + std::to_string(n) + "," + std::to_string(m) +
         "," + std::to_string(kappa) + ">x" + std::to_string(kFixedLanes);
}

void RunLanes(const Plan& plan, const LaneKernels& kernels, bool fixed, std::int64_t begin,
              std::int64_t end, Sinks& sinks, TrajectorySink* trajectory) {
  const LaneRunner run = fixed ? FindFixed(kernels, plan.n, plan.m, plan.kappa) : kernels.runtime;
  BOUNDCHECK_ASSERT(run != nullptr, "RunLanes: no fixed-size kernel for this size");
  run(plan, begin, end, sinks, trajectory);
}

bool CpuRunsV4() {
  const int o = g_cpu_v4_override.load(std::memory_order_relaxed);
  if (o >= 0) return o == 1;
  static const bool runs = CpuidRunsV4();
  return runs;
}

void OverrideCpuRunsV4ForTests(std::optional<bool> runs) {
  g_cpu_v4_override.store(runs ? (*runs ? 1 : 0) : -1, std::memory_order_relaxed);
}

std::string IsaName(const LaneKernels& kernels) { return kernels.isa; }

std::vector<std::string> BuiltIsaNames() {
#if BOUNDCHECK_SIM_DISPATCH
  return {kBase.isa, kV4.isa};
#else
  return {kBase.isa};
#endif
}

const LaneKernels& ChooseLaneKernels(Isa requested) {
  constexpr std::string_view kWho = "Simulate";
  std::string what = "isa";
  if (requested == Isa::kAuto) {
    // Set and empty counts as unset (a shell's BOUNDCHECK_ISA= prefix).
    if (const char* env = std::getenv("BOUNDCHECK_ISA"); env != nullptr && *env != '\0') {
      const std::optional<Isa> parsed = IsaFromString(env);
      if (!parsed) {
        RejectArgument(kWho, "the environment variable BOUNDCHECK_ISA",
                       "'" + std::string(env) + "'", "v3, v4 or auto");
      }
      requested = *parsed;
      what = "the environment variable BOUNDCHECK_ISA";
    }
  }
#if BOUNDCHECK_SIM_DISPATCH
  switch (requested) {
    case Isa::kAuto: return CpuRunsV4() ? kV4 : kBase;
    case Isa::kV3: return kBase;
    case Isa::kV4:
      if (CpuRunsV4()) return kV4;
      break;
  }
#else
  if (requested == Isa::kAuto) return kBase;
#endif
  RejectArgument(kWho, what, std::string("'") + ToString(requested) + "'", Choices());
}

}  // namespace boundcheck::sim::detail
