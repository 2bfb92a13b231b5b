#pragma once
// Algorithm 1 (alg:control-algorithm) continued from a given state, one step at a
// time: what a check needs to branch many futures off one history (the empirical
// BMSB check, checks/bmsb_checks.h, continues a history of sim::ReplayTrial with
// fresh streams).
//
// The state at time t is what Algorithm 1 keeps of F_t: X_t, the estimator's sums
// G_t = sum_{s=1}^t Z_s Z_s^T and S_t = sum_{s=1}^t X_s Z_s^T (lib/sim/estimator.h,
// Z_s = (X_{s-1}, U_{s-1})), and the current block's certainty-equivalent vector
// ubar_tau = sat_D(-g(thetabar_tau) X_{kappa tau}) (lib/sim/simulator.h). Step t:
//   at a block start (t = kappa tau): thetabar_tau = (A0, B0) if tau = 0, else
//     sim::EstimateTheta(G_t, S_t, t) (eqn:parameter-estimate; minimum-norm while G
//     is singular); ubar_tau = Sat(-DeadbeatGain(thetabar_tau) X_t, D)
//     (eqn:control-strategy);
//   U_t = ubar_tau[(kappa-1-k) m .. (kappa-k) m) + V_t, k = t mod kappa;
//   X_{t+1} = A X_t + B U_t + W_t (eqn:open-system);
//   G += Z Z^T, S += X_{t+1} Z^T with Z = (X_t, U_t).
// W_t and V_t are the draws of step t of the given stream, drawn as the simulator
// draws them (lib/sim/random_stream.h, sim::NoiseDrawsOf for the laws), so that on
// the stream of trial i of a run it follows that trial of sim::Simulate. The
// arithmetic is Eigen's (products and sums, the exact estimator and the SVD
// deadbeat gain), not the kernels' explicit fma order and certified block-start
// formulas: it follows the simulator to rounding (tested to 1e-9 over dozens of
// steps in tests/lib/sim_closed_loop_test.cc), not bit for bit. It is itself
// deterministic: the same state and stream give the same bits.

#include <cstdint>

#include <Eigen/Dense>

#include "lib/problem.h"
#include "lib/sim/random_stream.h"

namespace boundcheck::sim {

// What Algorithm 1 keeps of F_t (see top), for the plant's A0, B0.
struct ClosedLoopState {
  std::int64_t t = 0;     // the time
  Eigen::VectorXd x;      // X_t
  Eigen::MatrixXd G;      // sum_{s=1}^t Z_s Z_s^T, (n+m) x (n+m)
  Eigen::MatrixXd S;      // sum_{s=1}^t X_s Z_s^T, n x (n+m)
  Eigen::VectorXd u_bar;  // the current block's sat_D(-g X_{kappa tau}) (kappa m); set at block starts
};

// X_0 = x0, empty sums, t = 0 (u_bar zero: it is set at the first step).
ClosedLoopState InitialClosedLoopState(const Problem& problem);

// The state at time t >= 0 of trial `trial` of sim::Simulate (mode kAlgorithm1,
// seed `seed`), rebuilt from the trajectory sim::ReplayTrial gives: X_t and u_bar are
// the simulator's, G and S its Z summed in Eigen arithmetic. Throws InputError for
// t < 0 and whatever Simulate throws for the problem.
ClosedLoopState ClosedLoopStateAt(const Problem& problem, std::uint64_t seed, std::int64_t trial,
                                  std::int64_t t);

// The step of Algorithm 1 for one plant. Holds copies of what it needs of the
// problem (A, B, A0, B0, kappa, D, C, the lower Cholesky factor of Sigma_W, the
// laws' draws), so one ClosedLoop steps any number of states.
class ClosedLoop {
 public:
  // Throws InputError when Sigma_W is not symmetric positive definite (one rule with
  // Simulate and BlockMap: RequireSymmetricPositiveDefinite, lib/require.h) or a law is
  // not simulated (sim::NoiseDrawsOf).
  explicit ClosedLoop(const Problem& problem);

  // One step from `state` (advanced in place: t -> t + 1) with the draws of step
  // state.t of `stream`. Returns Z_{t+1} = (X_t, U_t), the regressor of def:bmsb.
  Eigen::VectorXd Step(ClosedLoopState& state, const TrialStream& stream) const;

 private:
  Eigen::MatrixXd A_, B_, A0_, B0_, L_W_;
  int kappa_ = 0;
  double D_ = 0.0, C_ = 0.0;
  NoiseDraws draws_;
  StepLayout layout_;
};

}  // namespace boundcheck::sim
