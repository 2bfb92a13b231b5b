#pragma once
// Monte Carlo checks of the paper's PROBABILITY claims (kind kProbability):
//
//   prop:estim-bound                     at one fixed T, as the proof of
//       prop:estim-bound-all-time applies it (eqn:prop-estim-bound-all-time-12):
//       P(||thetahat_T - theta_*|| > p(T, delta', x0)) <= 3 delta', delta' = delta/3,
//       valid when T >= (c_T k/p^2)(ln(1/delta') + 2N ln(c_p/p) + ln det(C_1(T)/delta' Gamma^{-1})).
//   prop:estim-bound-all-time            P(exists T in [T_0(delta, x0), H]:
//       ||thetahat_T - theta_*|| > e(T, delta, x0)) <= delta, every step checked
//       (bound curve); beyond the horizon H nothing is observed.
//   prop:stability-random-varying-param  with a FROZEN estimate thetabar on the
//       boundary of the h-ball around theta_* (h <= m_q constant, tau_0 = 0,
//       Xbar_0 = x0): P(|Xbar_tau| >= ln(1/gamma) + ln(e^{|x0|} lambda(h)^tau
//       + beta(h) sum_{k<tau} lambda(h)^k)) <= gamma, gamma = delta, per tau.
//   theorem:stability-bound-all-epsilon  P(|Xbar_tau| >= ln(2/delta)
//       + ln(K(eps, delta/2, x0) lambda^tau + beta/(1-lambda))) <= delta, per tau.
//   theorem:simplified-bound-v3          P(|Xbar_tau| > ln(N2 (2/delta)^N1 lambda^tau + N3)
//       + ln(2/delta)) <= delta, per tau (corrected constants, ERRATA E5, F2, F3).
//   eqn:combined-main-result-2           P(|Xbar_tau| >= ln(1/gamma) + |x0|
//       + tau (||R_*|| D + M_Vbar + M_Wbar)) <= gamma, gamma = delta/2, per tau.
// (N = n + m; C_1(T) = f2(T) of bounds/estim_bound_all_time.h; delta = [bound] delta.)
//
// Common rules (docs/checker.md, "Probability claims of the theorems"):
// * The claim's BOUND (the threshold, not the probability) is multiplied by
//   ctx.PerturbFactor(label): the negative control.
// * Applicability is decided from the plant (CheckSpec::required_assumptions), never
//   from the data; a check whose assumption fails still simulates and reports
//   (NOT-APPLICABLE), and the notes say which assumption and why.
// * Per-tau claims (the theorems hold for each fixed tau, ERRATA F14) are
//   checked on a grid of G block times tau >= 1 inside ONE result: per tau an
//   exact binomial test at level alpha/G (Bonferroni) for the FAIL direction,
//   so p_fail = min(1, G min_tau p_fail(tau)); PASS needs every tau to pass
//   (an intersection-union test, valid without correction): p_pass =
//   max_tau p_pass(tau). The result's bound/observed/trials/violations/
//   interval/slack are those of the tau with the smallest slack; the notes
//   list every tau.
// * Violating trial indices are those of the check's simulation seed
//   (StreamSeed(ctx.seed, label, 0)), given in the notes with a replay command.
// * Sizes: trial counts are multiplied by ctx.size_scale; horizons are not
//   (they are part of the claim being tested).
//
// All checks throw only InputError (bad context or plant); a plant that
// lacks what a claim needs gives NOT-APPLICABLE.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "bounds/drift.h"
#include "bounds/plant_inputs.h"
#include "bounds/estim_bound_fixed_t.h"
#include "bounds/estim_bound_all_time.h"
#include "bounds/stability.h"
#include "bounds/quantities.h"
#include "checks/check.h"
#include "checks/claim_labels.h"
#include "lib/problem.h"

namespace boundcheck::checks {

// ---------------------------------------------------------------------------
// Sizes (before ctx.size_scale; every trial count is max(kMinTrials, round(base x scale)))
// ---------------------------------------------------------------------------
inline constexpr std::int64_t kMinTrials = 5;
// prop:estim-bound: trials at the fixed T; T is the smallest T meeting the
// sample-size condition when that is at most kEstimBoundMaxT, else the plant's
// [simulation] horizon (then NOT-APPLICABLE).
inline constexpr std::int64_t kEstimBoundTrials = 200;
inline constexpr std::int64_t kEstimBoundMaxT = 20'000'000;
// prop:estim-bound-all-time: horizon H = min(2 T_0, kAllTimeMaxHorizon);
// cost H x trials plant steps: 4.3e6 x 1000 = 4.3e9 for example.toml, about a
// minute on 2 free cores (the engine does ~4e7 steps/s/core with the curve).
inline constexpr std::int64_t kAllTimeTrials = 1000;
inline constexpr std::int64_t kAllTimeMaxHorizon = 20'000'000;
inline constexpr int kAllTimeGridTimes = 64;  // extra exact evaluations in [T_0, H]
// Per-tau checks: trials and horizon from the plant's [simulation] section;
// the tau grid has this many log-spaced points per decade (tau >= 1).
inline constexpr int kTauGridPointsPerDecade = 4;
// prop:stability-random-varying-param: the frozen estimate is the most
// damaging (largest ||g(thetabar) - g(theta_*)||) of this many seeded random
// directions on the sphere of radius h.
inline constexpr int kFrozenDirections = 64;

std::int64_t ScaledTrials(std::int64_t base, double size_scale);

// ---------------------------------------------------------------------------
// The bounds (exposed for tests)
// ---------------------------------------------------------------------------

// The paper quantities these checks evaluate live in bounds/ (estim_bound_fixed_t.h:
// p(T, delta'), the sample-size condition and the required T of prop:estim-bound;
// stability.h: FrozenStabilityBound of prop:stability-random-varying-param).
using bounds::EstimBoundConditionRhs;
using bounds::EstimBoundP;
using bounds::EstimBoundRequiredT;
using bounds::FrozenStabilityBound;

// The plant's inputs of bounds/ with the reason each is missing: bounds/plant_inputs.h.
using bounds::PlantInputs;
using bounds::PlantInputsOf;
PlantInputs PlantInputsOf(const CheckContext& ctx);  // ctx.PlantQuantities()

// TauClaim and EvaluateTauFamily (the per-tau family in one result): checks/check.h.

// ---------------------------------------------------------------------------
// The checks
// ---------------------------------------------------------------------------
CheckResult CheckEstimBound(const CheckContext& ctx);
CheckResult CheckEstimBoundAllTime(const CheckContext& ctx);
CheckResult CheckStabilityVaryingParam(const CheckContext& ctx);
CheckResult CheckStabilityAllEpsilon(const CheckContext& ctx);
CheckResult CheckSimplifiedBound(const CheckContext& ctx);
CheckResult CheckCombinedMainResult(const CheckContext& ctx);

// The stopping design of the check `label` among the six above for ctx's plant (its
// claimed failure probability, trial budget and members: the taus of a per-tau family;
// checks/sequential.h), the one home of each claim's budget; nullopt for any other
// label or without a plant.
std::optional<ClaimDesign> ProbabilityClaimDesign(const CheckContext& ctx, std::string_view label);

// Registers the six checks above (called by RegisterBuiltinChecks).
void RegisterProbabilityChecks();

}  // namespace boundcheck::checks
