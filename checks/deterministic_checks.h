#pragma once
// Deterministic checks of the perturbation and time bounds of the paper:
//
//   lemma:control-error-simplified   |sat_D(-g(Abar,Bbar) x) - sat_D(-g(A,B) x)| <= M_q D eps
//                                    for eps in [0, m_q], Abar, Bbar in the closed eps-balls
//                                    (spectral norm) around A, B, and every x (ERRATA F1)
//   lemma:control-error              the same LHS <= q_2(eps, D) for eps in [0, q_1)
//   lemma:perturb-bound-matrix-power ||M2^i - M1^i|| <= q_10(delta, i, M1), ||M2 - M1|| <= delta
//   lemma:perturb-matrix-power-product
//                                    ||M2^i N2 - M1^i N1|| <= q_9(delta, i, M1, N1)
//   lemma:bound-time-stable          tau_0'(eps, delta, x0) <= L_2(x0) + L_1 ln(1/delta), with
//                                    the corrected constants (ERRATA E5, F2, F3: must hold)
//   lemma:bound-time-stable/printed  the same with the constants as printed (E5: false for
//                                    small enough delta; a FAIL here is a finding about the
//                                    paper, not a bug of boundcheck)
//
// The first four are adversarial searches (checks/adversarial_check.h:
// seeded uniform sampling of a box parametrisation, then NLopt Subplex from
// the best samples; RunAdversarialCheck). The time bound has a single
// free variable per x0, delta, so it is a sweep over a fixed grid of
// ln(1/delta) (log-spaced) and a few |x0|, with the exact integer tau_0'
// (bounds/stability.h); FAIL iff tau_0' exceeds the (perturbed) bound by more
// than kBoundTimeRelativeTolerance.
//
// Each check: label = the paper's label; the claim's bound is multiplied by
// ctx.PerturbFactor(label); NOT-APPLICABLE when an assumption of the claim
// fails for ctx.problem (the check still runs and its notes say what it
// found). Without a plant only the plant-free instances run (the two power
// lemmas and the control-error lemmas on seeded random plants; the time
// bound needs a plant and is then NOT-APPLICABLE with no trials).

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "checks/check.h"
#include "checks/claim_labels.h"
#include "checks/adversarial_check.h"

namespace boundcheck::checks {

// The magnitude of x in the control-error searches: |x| = rho(x^) t with
// rho(x^) = D / |g(A,B) x^| the radius at which the true control saturates in
// direction x^, and t in [1/kSaturationRadiusRange, kSaturationRadiusRange]
// (log-uniform). The error is linear in |x| below saturation and bounded
// beyond it, so it peaks within a small factor of rho.
inline constexpr double kSaturationRadiusRange = 16.0;

// One instance of the control-error lemmas: the plant (A, B, kappa), the
// saturation level D > 0 and eps, with the bound `rhs` (M_q D eps or
// q_2(eps, D), computed by the caller). Search variables: directions of
// Abar - A and Bbar - B (on the sphere of radius eps when on_sphere, else in
// the closed ball via PointInSpectralBall), the direction of x and its
// magnitude as above. The point reported is [vec(Abar); vec(Bbar); x]
// (column-major). Throws InputError when eps < 0, D <= 0, or g(A, B) does not
// have full column rank (sigma_min(g) = 0, ERRATA F5).
AdversarialInstance ControlErrorInstance(std::string name, const Eigen::MatrixXd& A,
                                         const Eigen::MatrixXd& B, int kappa, double D, double eps,
                                         double rhs, bool on_sphere);

// lemma:perturb-bound-matrix-power: M1 square, delta >= 0, i >= 1; M2 in the
// closed delta-ball around M1. Point: vec(M2).
AdversarialInstance MatrixPowerInstance(std::string name, const Eigen::MatrixXd& M1, double delta,
                                        int i);
// lemma:perturb-matrix-power-product: M1 square, N1 with as many rows,
// delta >= 0, i >= 0; M2, N2 in the closed delta-balls. Point: [vec(M2); vec(N2)].
AdversarialInstance MatrixPowerProductInstance(std::string name, const Eigen::MatrixXd& M1,
                                               const Eigen::MatrixXd& N1, double delta, int i);

// Which instances an instance-list function returns: the plant's (empty
// without a plant), the plant-free reference ones, or both.
enum class InstanceSet { kAll, kPlant, kReference };

// The instances of the registered checks. With a plant whose constants are
// defined: eps in {m_q, m_q/4, m_q/16} on the sphere plus eps = m_q in the
// ball (simplified); eps in {q_1/16, q_1/4, q_1/2, 0.9 q_1} on the sphere
// (lemma:control-error); plus, always, two seeded random plants (n = 2, m = 1,
// kappa = 2 and n = 3, m = 2, kappa = 2, with ||A|| = 0.9) and a scalar one.
std::vector<AdversarialInstance> ControlErrorSimplifiedInstances(
    const CheckContext& ctx, InstanceSet set = InstanceSet::kAll);
std::vector<AdversarialInstance> ControlErrorInstances(const CheckContext& ctx,
                                                       InstanceSet set = InstanceSet::kAll);
// The plant's A (and B) at a few delta and powers, plus seeded random and
// scalar instances (the scalar ones attain the bound: M2 = M1 + delta).
std::vector<AdversarialInstance> MatrixPowerInstances(const CheckContext& ctx,
                                                      InstanceSet set = InstanceSet::kAll);
std::vector<AdversarialInstance> MatrixPowerProductInstances(const CheckContext& ctx,
                                                             InstanceSet set = InstanceSet::kAll);

// The checks run the plant's and the reference instances as two searches:
// verdict and counts from both; observed, bound and slack are the plant's
// worst instance (the claim about this plant), unless only a reference
// instance violates. Without a plant: the reference instances alone.
CheckResult CheckControlErrorSimplified(const CheckContext& ctx);
CheckResult CheckControlError(const CheckContext& ctx);
CheckResult CheckMatrixPowerLemma(const CheckContext& ctx);
CheckResult CheckMatrixPowerProductLemma(const CheckContext& ctx);

// ---------------------------------------------------------------------------
// lemma:bound-time-stable
// ---------------------------------------------------------------------------

// tau_0' is exact (an integer, bounds/estim_bound_all_time.h), but the bound
// L_2 + L_1 ln(1/delta) is a double sum of products of doubles, and beyond
// 2^64 only a double approximation of tau_0' exists. Evaluating both at
// ln(1/delta) ~ 1e16..1e40 for example.toml gives spurious relative
// differences up to 2e-14; 1e-12 is 50 times that. A point violates iff
// tau_0' > bound (1 + tol); with tau_0' in (bound, bound (1 + tol)] it is
// undecided (reported; the verdict is then INCONCLUSIVE unless some other
// point violates).
inline constexpr double kBoundTimeRelativeTolerance = 1e-12;

// The sweep: ln(1/delta) = 10^(k / points_per_decade) for k from -2 ppd to
// 12 ppd, plus ln(1/delta) and ln(2/delta) of the plant's delta; |x0| in
// {|x0| of the plant, 0, 10 (1 + |x0|)}. points_per_decade =
// max(2, round(4 size_scale)).
struct BoundTimeSweep {
  std::vector<double> log_inv_delta;
  std::vector<double> norm_x0;
};
BoundTimeSweep DefaultBoundTimeSweep(const Problem& problem, double size_scale);

// eps: the plant's theorem eps (bounds::ComputeQuantities); without one (the
// paper's plants fail assump:large-sat-level, which this lemma does not need;
// it holds for every eps > 0) bound.epsilon of the file, else m_q/2, else
// 1e-3, as the notes say. NOT-APPLICABLE when assump:disturbance,
// assump:reachable, assump:exciting-noise or assump:bmsb fails (given BMSB
// constants count as holding); with no trials when W has no sub-Gaussian
// proxy or no BMSB constants are given. The estimation constants are the
// plant's [bound.constants] profile.
CheckResult CheckBoundTimeStableLemma(const CheckContext& ctx);
CheckResult CheckBoundTimeStablePrintedLemma(const CheckContext& ctx);

// Registers the six checks above (called by RegisterBuiltinChecks).
void RegisterDeterministicChecks();

}  // namespace boundcheck::checks
