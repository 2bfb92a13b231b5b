#pragma once
// Internal to lib/sim: the sizes of a lane kernel (lib/sim/detail/lane_kernel.inc), either
// compile-time constants (FixedDims: loops unroll, packs stay in registers) or
// run-time values below fixed capacities (RuntimeDims: one instantiation for every
// n <= 8, m <= 8, kappa <= n), and the helpers both share.

#include <cstdint>

#include "lib/sim/detail/lanes.h"

namespace boundcheck::sim::detail {

// Largest certified bound ||R||_F ||R^+||_F on cond(R) for the fast gain
// (MGS loses orthogonality ~ cond eps; 1e8 keeps the gain to ~1e-8).
inline constexpr double kFastReachConditionLimit = 1e8;

// Capacities of the run-time-sized lane kernel.
inline constexpr int kLaneMaxN = 8;
inline constexpr int kLaneMaxM = 8;

template <int N, int M, int K>
struct FixedDims {
  static constexpr bool kFixed = true;
  static constexpr int n = N, m = M, kappa = K, d = N + M, P = K * M;
  // Array capacities.
  static constexpr int kN = N, kM = M, kD = N + M, kP = K * M, kNG = (N + M) * (N + M + 1) / 2;
  static constexpr int kWords = 3 * ((N + 1) / 2) + (M == 1 ? 1 : M == 2 ? 2 : 3 * ((M + 1) / 2) + 1);
  static constexpr int kBlocks = (kWords + 3) / 4;
  FixedDims() = default;
  FixedDims(int, int, int) {}
};

struct RuntimeDims {
  static constexpr bool kFixed = false;
  int n = 1, m = 1, kappa = 1, d = 2, P = 1;
  static constexpr int kN = kLaneMaxN, kM = kLaneMaxM, kD = kLaneMaxN + kLaneMaxM,
                       kP = kLaneMaxN * kLaneMaxM, kNG = kD * (kD + 1) / 2;
  static constexpr int kWords = 3 * ((kN + 1) / 2) + 3 * ((kM + 1) / 2) + 1;
  static constexpr int kBlocks = (kWords + 3) / 4;
  RuntimeDims() = default;
  RuntimeDims(int n_, int m_, int kappa_) : n(n_), m(m_), kappa(kappa_), d(n_ + m_), P(kappa_ * m_) {}
};

inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h
// a d - b c with one rounding error of the products compensated (Kahan): the
// result is within a few ulp of the exact value even under cancellation.
BC_PACK_INLINE Pd KahanDet(Pd a, Pd b, Pd c, Pd d) {
  const Pd w = b * c;
  const Pd e = Fma(-b, c, w);  // w - b c, exactly
  const Pd f = Fma(a, d, -w);
  return f + e;
}
}  // inline namespace BOUNDCHECK_SIM_ISA_NS

// sqrt(max(0, lambda_max(P))) of the symmetric n x n matrix P (row-major, n in
// 3..8) by Eigen's fixed-size symmetric eigensolver; one out-of-line routine for
// every lane kernel and every instruction set (lib/sim/detail/lane_eigenvalue.cc,
// compiled once with the build's flags: Eigen's reductions follow the vector
// width), so that all give the same bits.
double SqrtLargestEigenvalue(const double* P, int n);

}  // namespace boundcheck::sim::detail
