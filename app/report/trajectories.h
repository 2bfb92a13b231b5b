#pragma once
// A few sample trajectories of the closed loop for the certify report's
// figure fig-trajectories (report_figures.h): X_t and U_t of the first trials,
// replayed one by one with sim::ReplayTrial (bit for bit the batch's trials),
// and whether the certainty-equivalent part of the input was saturated at each
// block (|ubar_tau| = D = u_max - C: sat_D of alg:control-algorithm cut it).

#include <cstdint>
#include <vector>

#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::report {

struct SampleTrajectory {
  std::int64_t trial = 0;
  // The times drawn: every t <= kEveryStepUpTo, then a log grid up to T (so
  // that a 10^4-step trajectory stays a few hundred points per component).
  std::vector<double> t;
  std::vector<std::vector<double>> x;  // x[i][k]: component i of X_t at t[k]
  std::vector<std::vector<double>> u;  // u[j][k]: component j of U_t at t[k] (NaN at t = T)
  // At the block starts tau (kappa tau < T) of the same grid (every tau up to
  // kEveryStepUpTo, then a log grid): the fraction of the blocks 0..tau in which
  // ubar was saturated (the running fraction of time saturated).
  std::vector<double> tau, saturated_fraction;
  std::int64_t saturated_blocks = 0, blocks = 0;
};

// The trials replayed for the report (0 .. kSampleTrajectoryCount - 1).
inline constexpr int kSampleTrajectoryCount = 3;
// Every step up to this t is drawn; a log grid of kTrajectoryPointsPerDecade after it.
inline constexpr std::int64_t kEveryStepUpTo = 100;
inline constexpr int kTrajectoryPointsPerDecade = 60;
// |ubar_tau| >= (1 - this) D counts as saturated (sat_D returns D ubar/|ubar| there,
// whose norm is D up to rounding).
inline constexpr double kSaturatedRelativeTolerance = 1e-9;

// Replays trials 0 .. count-1 (fewer when `options` has fewer trials) of the run
// `options` describes (its mode must be kAlgorithm1). Cost: count x horizon plant
// steps on one thread. Throws what sim::ReplayTrial throws.
std::vector<SampleTrajectory> ReplaySampleTrajectories(const Problem& problem,
                                                       const sim::Options& options, int count);

}  // namespace boundcheck::report
