// Instantiations of the fixed-size kernel and the dispatch by (n, m, kappa).
// Each instantiation costs compile time; the list covers the paper's plants
// (n = 2, m = 1, kappa = 2) and a few small multi-input cases.
#include "lib/sim/kernel_fixed.h"

#include <string>

namespace boundcheck::sim::detail {

namespace {
template <int N, int M, int K>
void RunOne(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks,
            TrajectorySink* trajectory) {
  FixedKernel<N, M, K> kernel(plan, sinks, trajectory);
  DriveRange(kernel, plan, begin, end, sinks);
}

using Runner = void (*)(const Plan&, std::int64_t, std::int64_t, Sinks&, TrajectorySink*);

Runner Find(int n, int m, int kappa) {
#define BC_FIXED(N, M, K) \
  if (n == N && m == M && kappa == K) return &RunOne<N, M, K>;
  BC_FIXED(1, 1, 1)
  BC_FIXED(2, 1, 2)
  BC_FIXED(2, 2, 1)
  BC_FIXED(3, 1, 3)
  BC_FIXED(4, 2, 2)
#undef BC_FIXED
  return nullptr;
}
}  // namespace

bool HasFixedKernel(int n, int m, int kappa) { return Find(n, m, kappa) != nullptr; }

std::string FixedKernelName(int n, int m, int kappa) {
  return "fixed<" + std::to_string(n) + "," + std::to_string(m) + "," + std::to_string(kappa) +
         ">x" + std::to_string(FixedKernel<1, 1, 1>::kLanes);
}

bool RunFixed(const Plan& plan, std::int64_t begin, std::int64_t end, Sinks& sinks,
              TrajectorySink* trajectory) {
  const Runner run = Find(plan.n, plan.m, plan.kappa);
  if (run == nullptr) return false;
  run(plan, begin, end, sinks, trajectory);
  return true;
}

}  // namespace boundcheck::sim::detail
