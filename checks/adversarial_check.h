#pragma once
// The framework of the deterministic claims (ClaimKind::kDeterministic, checks/check.h):
// a claim "LHS(x) <= RHS(x) for every admissible x" is checked by maximising LHS/RHS
// over its admissible set, for a few instances (data the claim fixes, e.g. the plant's
// own matrices, or seeded random ones). An instance maps the search box [-1, 1]^dim
// onto the admissible set; RunAdversarialCheck searches every instance (seeded uniform
// samples, then NLopt's derivative-free Subplex from the best: checks/adversarial_search.h)
// and fills one result. Every evaluated point is one "trial". FAIL iff some point violates
// the bound scaled by ctx.PerturbFactor(label) beyond the floating-point tolerance below
// (the point is reported); slack = bound / LHS at the worst point (checks/verdict.h).
// Users: checks/matrix_lemma_checks.h (the supplement's matrix lemmas) and
// checks/deterministic_checks.h (the control-error and power lemmas).

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "checks/check.h"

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
  std::function<LemmaSides(const Eigen::VectorXd& z)> evaluate;    // LHS, unperturbed RHS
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

// M's entries in column-major order (the reported points are written so).
Eigen::VectorXd Vectorize(const Eigen::MatrixXd& M);

}  // namespace boundcheck::checks
