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
// The power lemmas (lemma:perturb-bound-matrix-power, -power-product) need
// q_10 / q_9 (bounds/); their checks are AdversarialInstance lists for
// RunAdversarialCheck with PointInSpectralBall, like the ones here.

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "checks/check.h"
#include "checks/claim_labels.h"
#include "checks/random.h"

namespace boundcheck::checks {

// A point violates the bound iff
//   lhs > bound (1 + kDeterministicRelativeTolerance) + kDeterministicAbsoluteTolerance * scale.
// Several of these bounds are attained with equality (the inverse, sat and
// product lemmas), so rounding alone would otherwise "violate" them; the
// SVD-based spectral norms of the small matrices used here are accurate to
// ~1e-15 relative, far inside 1e-9.
inline constexpr double kDeterministicRelativeTolerance = 1e-9;
inline constexpr double kDeterministicAbsoluteTolerance = 1e-12;

struct LemmaSides {
  double lhs = 0.0;
  double rhs = 0.0;
};

// One instance of a deterministic claim: a map from the search box
// [-1, 1]^dimension onto the claim's admissible set.
struct AdversarialInstance {
  std::string name;  // what was fixed, e.g. "M1 = R R^T (plant), delta = 0.5 sigma_min(M1)"
  int dimension = 0;
  std::function<LemmaSides(const Eigen::VectorXd& z)> evaluate;  // LHS, unperturbed RHS
  std::function<Eigen::VectorXd(const Eigen::VectorXd& z)> point;  // the admissible point z encodes
  std::string point_note;  // how to read point(z), e.g. "vec(M2) (column-major)"
  double scale = 1.0;      // typical size of LHS and RHS, for the absolute tolerance
};

// Search effort per instance. DefaultAdversarialBudget(s): 4000 s samples,
// 8 min(1, s) starts, 2000 s evaluations per start (at least 50, 2, 100);
// at s = 1 the four checks here take ~0.5 s together.
struct AdversarialBudget {
  std::int64_t random_samples = 4000;
  int starts = 8;                // local searches, from the best random samples
  int local_evaluations = 2000;  // per local search
};
AdversarialBudget DefaultAdversarialBudget(double size_scale);

// Runs the search over every instance and fills a kDeterministic result:
// claim/title/perturb_factor, trials (evaluated points), violations and
// violation_trials (global evaluation indices), bound (factor x RHS) and
// observed (LHS) at the worst point (largest LHS/RHS over all instances),
// slack, interval [observed, observed], violating_point (point(z) of the
// worst violating evaluation) with its note, a notes line per instance, and
// the verdict (FAIL iff violations > 0). Random streams derive from
// (ctx.seed, label, instance index) only.
CheckResult RunAdversarialCheck(const CheckContext& ctx, const std::string& label,
                                const std::string& title,
                                const std::vector<AdversarialInstance>& instances,
                                const AdversarialBudget& budget);

// The point of the closed spectral-norm ball of `radius` around `center` that
// z encodes: z has center.size() + 1 entries; the first are a direction D
// (column-major), the last s in [-1, 1]; the point is
//   center + radius ((s + 1)/2) D / ||D||   (center itself when D = 0).
Eigen::MatrixXd PointInSpectralBall(const Eigen::Ref<const Eigen::MatrixXd>& center, double radius,
                                    const Eigen::Ref<const Eigen::VectorXd>& z);

// A pair (M2, N2) in the product of the spectral balls of radius_m around M1 and
// radius_n around N1, encoded by a z of M1.size() + 1 + N1.size() + 1 entries
// (PointInSpectralBall on the head and on the tail): the search space of the
// product lemmas (lemma:perturb-bound-matrix-product, -power-product).
struct SpectralBallPair {
  Eigen::MatrixXd M1, N1;
  double radius_m = 0.0, radius_n = 0.0;

  int dimension() const { return static_cast<int>(M1.size() + 1 + N1.size() + 1); }
  std::pair<Eigen::MatrixXd, Eigen::MatrixXd> Decode(const Eigen::VectorXd& z) const;
  // The reported point [vec(M2); vec(N2)] (column-major) and what it is.
  Eigen::VectorXd Point(const Eigen::VectorXd& z) const;
  std::string PointNote() const;
};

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
