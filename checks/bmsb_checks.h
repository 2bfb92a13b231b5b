#pragma once
// Empirical check of assump:bmsb (def:bmsb) for the closed loop of Algorithm 1
// (alg:control-algorithm): the constants (k, Gamma_sb, p) the product uses for a
// plant (bounds::ComputeQuantities: certified with [bmsb] certify = true, or given
// by hand) are set against Monte Carlo estimates of
//   P_j(zeta) = (1/k) sum_{i=1..k} P(|zeta^T Z_{j+i}| >= sqrt(zeta^T Gamma_sb zeta) | F_j),
// Z_t = (X_{t-1}, U_{t-1}), at the worst (j, zeta) a search finds. The claim is
// P_j(zeta) >= p for every unit zeta, every j and (almost) every history.
//
// Method (docs/bmsb-certificate.md, "The empirical check"):
//  1. Histories. H histories, history h a closed-loop run of the product's simulator
//     (trial h, mode kAlgorithm1, the plant's controller) up to a time j_h: j_0 = 0,
//     the others log-uniform on [1, max_history_time]. The state at j is rebuilt from
//     the replayed trajectory (sim::ClosedLoopStateAt, lib/sim/closed_loop.h): X_j, the
//     sums G_j = sum Z Z^T and S_j = sum X Z^T of the estimator, and the current
//     block's certainty-equivalent vector sat_D(-g(thetabar_tau) X_{kappa tau}).
//  2. Continuations. From that state, Algorithm 1 is continued for k steps with fresh
//     W, V (a separate random stream; the simulator's draws and laws):
//     sim::ClosedLoop::Step, tested to reproduce the simulator's trajectory from the
//     same draws (tests/lib/sim_closed_loop_test.cc).
//     Continuations from one history are i.i.d. given F_j, so their frequencies
//     estimate the conditional probabilities.
//  3. Search (stage 1, M1 continuations per history, data used only to choose zeta):
//     the empirical frequency of P_j(zeta) is minimised over the unit sphere of
//     R^{n+m}: random directions, the coordinate axes, the generalised eigenvectors of
//     (E[Z_{j+i} Z_{j+i}^T], Gamma_sb) for each i (directions where Z is small
//     relative to the threshold), then NLopt Nelder-Mead from the best three on a
//     smoothed frequency (logistic in (|zeta^T Z| - s)/(0.2 s)); the smallest exact
//     frequency seen gives zeta_h.
//  4. Test (stage 2, fresh continuations, M2 per pair): for each of the H pairs
//     (j_h, zeta_h) chosen in stage 1, M2 new continuations, each with an index I
//     uniform on {1..k} drawn independently, and the indicator of
//     |zeta_h^T Z_{j+I}| >= s. Its mean is exactly P_{j_h}(zeta_h), so the count is
//     Binomial(M2, P_{j_h}(zeta_h)) and Clopper-Pearson is exact. The minimum over
//     stage 1 is biased low; stage 2 does not reuse those samples, so there is no
//     selection bias, only the multiplicity of the H pairs:
//       FAIL iff for some pair the Clopper-Pearson UPPER bound at level alpha / H
//            (Bonferroni over the H pairs) is < p;  p_fail = min(1, H min_h P(Bin(M2, p) <= x_h));
//       PASS iff for every pair the LOWER bound at level alpha is > p (an
//            intersection-union test: no multiplicity correction is needed);
//            p_pass = max_h P(Bin(M2, p) >= x_h); both by the one rule of
//            checks/verdict.h (PASS iff p_pass <= alpha: at a tie the lower bound is p);
//       INCONCLUSIVE otherwise.
//     PASS is evidence about the searched pairs only: the claim is over all j, zeta and
//     histories, which no finite search covers.
// Result: kind kProbability (in the family-wise control through p_fail, p_pass);
// bound = p x perturb factor; observed = the smallest stage-2 frequency;
// interval = [lower (alpha), upper (alpha / H)] at that pair; slack = observed / bound
// (>= 1: the lower bound p held where observed; the claim is a LOWER bound, so this is
// the reciprocal of check.h's Slack); trials = H M2; violations = pairs whose upper bound
// is below p (violation_trials: their history indices); violating_point (on FAIL) =
// zeta of the worst pair, its j in violating_point_note.
// Negative control: --perturb assump:bmsb=FACTOR multiplies p; a FACTOR that lifts p
// above the true worst small-ball probability must FAIL. p x FACTOR > 1 is a claim
// no probability satisfies: FAIL with p_fail = 0.
// Not applicable (NOT-APPLICABLE) when the product has no BMSB constants for the plant
// (bmsb_source "absent") or the plant is not kappa-step reachable.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "checks/check.h"
#include "checks/claim_labels.h"
#include "lib/problem.h"

namespace boundcheck::checks {

// The constants under test.
struct BmsbConstants {
  int k = 0;
  Eigen::MatrixXd Gamma_sb;  // (n+m) x (n+m), symmetric positive definite
  double p = 0.0;
  std::string source;        // "certified" | "given" (bounds::Quantities::bmsb_source)
};

struct BmsbCheckOptions {
  int histories = 16;                    // H (>= 1); j_0 = 0
  std::int64_t max_history_time = 500;   // j_h <= this (>= 1)
  int search_continuations = 1000;       // M1 per history (>= 1)
  int test_continuations = 10000;        // M2 per pair (>= 1)
  int random_directions = 400;           // stage-1 random unit directions per history
  int local_starts = 3;                  // Nelder-Mead starts per history
  int local_evaluations = 200;           // evaluations per start
  std::optional<BmsbConstants> constants = {};  // default: bounds::ComputeQuantities(problem)
  std::string label = kBmsbLabel;          // the claim reported (and perturbed by --perturb)
};

// The defaults with the sample sizes and budgets multiplied by size_scale (> 0; H by
// sqrt(size_scale), at least 4), as CheckContext::size_scale asks.
BmsbCheckOptions ScaledBmsbCheckOptions(double size_scale);

// Per searched / tested pair.
struct BmsbPair {
  int history = 0;            // index h (= the simulator's trial index of the history)
  std::int64_t j = 0;
  Eigen::VectorXd zeta;       // unit vector
  double search_frequency = 0.0;  // stage-1 frequency at zeta (biased low)
  std::int64_t hits = 0;      // stage 2
  std::int64_t trials = 0;
  double lower = 0.0;         // Clopper-Pearson lower, level alpha
  double upper = 1.0;         // Clopper-Pearson upper, level alpha / H
};

struct BmsbCheckDetail {
  BmsbConstants constants;
  double p_claim = 0.0;       // p x perturb factor
  std::vector<BmsbPair> pairs;
  int worst = -1;             // index into pairs of the smallest stage-2 frequency
};

// The check (see top). ctx.problem must be set (InputError otherwise).
CheckResult RunBmsbCheck(const CheckContext& ctx, const BmsbCheckOptions& options,
                         BmsbCheckDetail* detail = nullptr);

// Registers assump:bmsb (RunBmsbCheck with ScaledBmsbCheckOptions(ctx.size_scale)).
void RegisterBmsbChecks();

}  // namespace boundcheck::checks
