#pragma once
// Deterministic adversarial checks of the supplement's matrix lemmas:
//   lemma:perturb-bound-matrix-product   ||M2 N2 - M1 N1|| <= ||dM|| ||dN|| + ||M1|| ||dN|| + ||N1|| ||dM||
//   lemma:perturb-bound-matrix-inverse   ||M2^{-1} - M1^{-1}|| <= ||M1^{-1}||^2 delta / (1 - ||M1^{-1}|| delta)
//                                        for ||M2 - M1|| <= delta < sigma_min(M1)
//   lemma:sat-func-bound                 |sat_r(x2) - sat_r(x1)| <= |x2 - x1|, and
//                                        <= r |x2/|x2| - x1/|x1|| when |x1|, |x2| > r
//                                        (ERRATA F15: x2 in R^d, not R^2)
//   lemma:unit-ball-error                |M2 x/|M2 x| - M1 x/|M1 x|| <= 2 delta / (sigma_min(M1) - delta)
//                                        for ||M2 - M1|| <= delta < sigma_min(M1), x != 0
// (||.|| the spectral norm, |.| the Euclidean norm.)
//
// Each check maximises LHS/RHS over the admissible set, for a few instances
// (the plant's own matrices when ctx.problem is set, plus seeded random
// ones): seeded uniform sampling of a box parametrisation, then NLopt's
// derivative-free Subplex (LN_SBPLX) from the best samples. Every evaluated
// point is one "trial". FAIL iff some point violates the bound scaled by
// ctx.PerturbFactor(label) beyond the floating-point tolerance below (the
// point is reported); slack = bound / LHS at the worst point.
//
// The framework (AdversarialInstance, RunAdversarialCheck, PointInSpectralBall, the
// tolerances): checks/adversarial_check.h. The power lemmas
// (lemma:perturb-bound-matrix-power, -power-product) need q_10 / q_9 (bounds/) and
// live in checks/deterministic_checks.h.

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "checks/adversarial_check.h"
#include "checks/check.h"
#include "checks/claim_labels.h"

namespace boundcheck::checks {

// StreamSeed (the seed of one random stream of one check): checks/random.h.

// Instance builders (throw InputError when the lemma's hypotheses on the
// fixed data fail, e.g. delta >= sigma_min(M1)).
//   M2 in the ball of radius_m around M1, N2 in that of radius_n around N1.
AdversarialInstance MatrixProductInstance(std::string name, const Eigen::MatrixXd& M1,
                                          const Eigen::MatrixXd& N1, double radius_m,
                                          double radius_n);
//   M1 square with sigma_min(M1) > 0, delta in [0, sigma_min(M1)); M2 in the delta-ball.
AdversarialInstance MatrixInverseInstance(std::string name, const Eigen::MatrixXd& M1,
                                          double delta);
//   r > 0, x1, x2 in [-box, box]^d (box > 0); RHS = the smaller of the
//   lemma's applicable bounds.
AdversarialInstance SatFuncInstance(std::string name, double r, int d, double box);
//   sigma_min(M1) > 0 (sigma_{min(d1, d2)}, as lemma:unit-ball-error states
//   it), delta in [0, sigma_min(M1)); M2 in the delta-ball, x in [-1, 1]^d2
//   with |x| >= 1e-6. The registered check uses tall or square M1 only (the
//   paper applies the lemma to g(A, B), kappa m x n with kappa m >= n); for a
//   fat M1 the lemma is false (x near the null space of M1), see
//   docs/checker.md.
AdversarialInstance UnitBallInstance(std::string name, const Eigen::MatrixXd& M1, double delta);

// The instances each registered check uses: from ctx.problem (A, B, kappa,
// D = u_max - C) when it is set, plus seeded random ones.
std::vector<AdversarialInstance> MatrixProductInstances(const CheckContext& ctx);
std::vector<AdversarialInstance> MatrixInverseInstances(const CheckContext& ctx);
std::vector<AdversarialInstance> SatFuncInstances(const CheckContext& ctx);
std::vector<AdversarialInstance> UnitBallInstances(const CheckContext& ctx);

CheckResult CheckMatrixProductLemma(const CheckContext& ctx);
CheckResult CheckMatrixInverseLemma(const CheckContext& ctx);
CheckResult CheckSatFuncLemma(const CheckContext& ctx);
CheckResult CheckUnitBallLemma(const CheckContext& ctx);

// Registers the four checks above (called by RegisterBuiltinChecks).
void RegisterMatrixLemmaChecks();

}  // namespace boundcheck::checks
