#pragma once
// An independent, hand-written 8-lane kernel of the closed loop of Algorithm 1 for the
// paper's plant 1 (n = 2, m = 1, kappa = 2), the yardstick of bench_sim's "native
// speed" target (issue 29, item 1): written here from the paper's equations, sharing no
// code with lib/sim (its own Philox4x32-10, Box-Muller, estimate and gain), eight trials
// per 512-bit vector, compiled -march=native (bench/CMakeLists.txt). It draws the same
// kind of random numbers per step (one Philox block: a Box-Muller pair for W, one word
// for V), so it does the work the engine does; its numbers are not the engine's bits
// (bench_sim compares their medians only, as a sanity check).
#include <cstdint>

namespace bench_independent {

struct Plant1 {
  double A[2][2], B[2];    // the true plant
  double A0[2][2], B0[2];  // thetabar_0
  double L[2][2];          // Sigma_W = L L^T, lower triangular
  double x0[2];
  double C = 0.0, D = 0.0;  // excitation bound, saturation level u_max - C
  std::uint64_t seed = 0;
};

// Trials [0, trials) of `horizon` steps on one thread; norms[g * trials + i] = |X_t| of
// trial i at t = grid[g] (grid ascending, in [0, horizon]); max_control[i] = max_t |U_t|
// (what `simulate` computes: the grid norms and the largest control).
void RunPlant1Lanes8(const Plant1& p, std::int64_t trials, std::int64_t horizon, const std::int64_t* grid,
                     int grid_points, double* norms, double* max_control);

// The vector width this file was compiled for ("AVX-512", "AVX2", ...).
const char* Plant1Lanes8Target();

}  // namespace bench_independent
