#include "checks/adversarial_check.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "checks/adversarial_search.h"
#include "checks/random.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/parallel.h"

namespace boundcheck::checks {
namespace {

// Objective value standing in for +inf (NLopt wants finite values).
constexpr double kHugeRatio = 1e300;

// Evaluation bookkeeping of one instance, shared by its random phase and its local
// searches. Indices and violations are the instance's own (from 0): RunAdversarialCheck
// runs the instances on threads and joins their outcomes in instance order, so the
// result does not depend on the thread count.
class Evaluator {
 public:
  Evaluator(const AdversarialInstance& instance, double factor)
      : instance_(instance), factor_(factor) {}

  // Returns LHS/RHS (the unperturbed ratio), recording the evaluation.
  double operator()(const Eigen::VectorXd& z) {
    const std::int64_t index = evaluations_++;
    const LemmaSides s = instance_.evaluate(z);
    if (!std::isfinite(s.lhs) || !std::isfinite(s.rhs) || std::isnan(s.lhs)) {
      ++non_finite_;
      return 0.0;
    }
    const double bound = factor_ * s.rhs;
    const double abs_tol = kDeterministicAbsoluteTolerance * instance_.scale;
    // The ratio the search maximises, with the absolute tolerance in the
    // denominator: rounding noise where both sides vanish (x1 ~ x2, M2 ~ M1)
    // must not look like an infinite ratio.
    const double denominator = std::max(0.0, s.rhs) + abs_tol;
    const double ratio = denominator > 0.0 ? s.lhs / denominator : (s.lhs > 0.0 ? kInf : 0.0);
    const bool violated = s.lhs > bound * (1.0 + kDeterministicRelativeTolerance) + abs_tol;
    if (violated) {
      ++violations_;
      if (violation_indices_.size() < kMaxRecordedViolations) violation_indices_.push_back(index);
      if (ratio > worst_violating_ratio_) {
        worst_violating_ratio_ = ratio;
        worst_violating_z_ = z;
      }
    }
    if (ratio > best_ratio_ || best_z_.size() == 0) {
      best_ratio_ = ratio;
      best_z_ = z;
      best_sides_ = s;
    }
    return ratio;
  }

  std::int64_t evaluations() const { return evaluations_; }
  std::int64_t violations() const { return violations_; }
  const std::vector<std::int64_t>& violation_indices() const { return violation_indices_; }
  double best_ratio() const { return best_ratio_; }
  const Eigen::VectorXd& best_z() const { return best_z_; }
  const LemmaSides& best_sides() const { return best_sides_; }
  bool has_violation() const { return worst_violating_z_.size() > 0; }
  double worst_violating_ratio() const { return worst_violating_ratio_; }
  const Eigen::VectorXd& worst_violating_z() const { return worst_violating_z_; }
  std::int64_t non_finite() const { return non_finite_; }

 private:
  const AdversarialInstance& instance_;
  double factor_;
  std::int64_t evaluations_ = 0;
  std::int64_t violations_ = 0;
  std::vector<std::int64_t> violation_indices_;  // the first kMaxRecordedViolations
  double best_ratio_ = -1.0;
  Eigen::VectorXd best_z_;
  LemmaSides best_sides_;
  double worst_violating_ratio_ = -1.0;
  Eigen::VectorXd worst_violating_z_;
  std::int64_t non_finite_ = 0;
};

// The local phase of RunAdversarialCheck: Subplex in the box, stopped at the
// budget's evaluations or where steps and values no longer change relatively.
constexpr double kLocalStepTolerance = 1e-12;
constexpr double kLocalValueTolerance = 1e-15;
constexpr double kLocalInitialStep = 0.1;

LocalSearchOptions LocalSearch(const AdversarialBudget& budget) {
  return {.method = LocalSearchOptions::Method::kSubplex,
          .max_evaluations = budget.local_evaluations,
          .xtol_rel = kLocalStepTolerance,
          .ftol_rel = kLocalValueTolerance,
          .initial_step = kLocalInitialStep,
          .non_finite_value = kHugeRatio};
}

}  // namespace

Eigen::VectorXd Vectorize(const Eigen::MatrixXd& M) {
  return Eigen::Map<const Eigen::VectorXd>(M.data(), M.size());
}

AdversarialBudget DefaultAdversarialBudget(double size_scale) {
  AdversarialBudget b;
  b.random_samples = ScaledCount(4000.0, size_scale, 50);
  b.starts = static_cast<int>(ScaledCount(8.0, std::min(1.0, size_scale), 2));
  b.local_evaluations = static_cast<int>(ScaledCount(2000.0, size_scale, 100));
  return b;
}

Eigen::MatrixXd PointInSpectralBall(const Eigen::Ref<const Eigen::MatrixXd>& center, double radius,
                                    const Eigen::Ref<const Eigen::VectorXd>& z) {
  BOUNDCHECK_ASSERT(z.size() == center.size() + 1, "PointInSpectralBall: z has the wrong size");
  const Eigen::MatrixXd D =
      Eigen::Map<const Eigen::MatrixXd>(z.data(), center.rows(), center.cols());
  const double norm = SpectralNorm(D);
  if (!(norm > 0.0)) return center;
  const double s = std::clamp(z(z.size() - 1), -1.0, 1.0);
  return center + (radius * (s + 1.0) / 2.0 / norm) * D;
}

std::pair<Eigen::MatrixXd, Eigen::MatrixXd> SpectralBallPair::Decode(
    const Eigen::VectorXd& z) const {
  const Eigen::Index pm = M1.size() + 1, pn = N1.size() + 1;
  return {PointInSpectralBall(M1, radius_m, z.head(pm)),
          PointInSpectralBall(N1, radius_n, z.tail(pn))};
}

Eigen::VectorXd SpectralBallPair::Point(const Eigen::VectorXd& z) const {
  const auto [M2, N2] = Decode(z);
  Eigen::VectorXd p(M2.size() + N2.size());
  p << Vectorize(M2), Vectorize(N2);
  return p;
}

std::string SpectralBallPair::PointNote() const {
  return fmt::format("[vec(M2); vec(N2)], column-major, M2 {}x{}, N2 {}x{}", M1.rows(), M1.cols(),
                     N1.rows(), N1.cols());
}

CheckResult RunAdversarialCheck(const CheckContext& ctx, const std::string& label,
                                const std::string& title,
                                const std::vector<AdversarialInstance>& instances,
                                const AdversarialBudget& budget) {
  CheckResult result = ResultFor(ctx, label, title, ClaimKind::kDeterministic);
  const double factor = result.perturb_factor;
  for (const AdversarialInstance& inst : instances) {
    BOUNDCHECK_ASSERT(inst.dimension > 0, "an adversarial instance needs search variables");
  }
  // The instances are independent searches (each its own stream): they run on the
  // context's threads, one instance per task, and are joined below in instance order.
  std::vector<std::optional<Evaluator>> evals(instances.size());
  ParallelForEach(static_cast<std::int64_t>(instances.size()), ctx.threads, [&](std::int64_t k) {
    const AdversarialInstance& inst = instances[static_cast<std::size_t>(k)];
    Evaluator& eval = evals[static_cast<std::size_t>(k)].emplace(inst, factor);
    PortableRng rng(StreamSeed(ctx.seed, label, static_cast<std::uint64_t>(k)));
    // Random phase: uniform in the box, the best `starts` points kept; then the
    // local phase: Subplex from each, maximising LHS/RHS in the box.
    const SearchObjective ratio = [&eval](const Eigen::VectorXd& z) { return eval(z); };
    RefineFromStarts(
        ratio, BestUniformSamples(ratio, inst.dimension, rng, budget.random_samples, budget.starts),
        LocalSearch(budget));
  });

  std::int64_t trials = 0;  // evaluations so far: instance k's indices start there
  double worst_ratio = -1.0;
  LemmaSides worst_sides;
  double worst_violating_ratio = -1.0;
  std::vector<std::string> lines;
  for (std::size_t k = 0; k < instances.size(); ++k) {
    const AdversarialInstance& inst = instances[k];
    const Evaluator& eval = *evals[k];
    result.violations += eval.violations();
    for (std::int64_t i : eval.violation_indices()) {
      if (result.violation_trials.size() >= kMaxRecordedViolations) break;
      result.violation_trials.push_back(trials + i);
    }
    trials += eval.evaluations();
    lines.push_back(fmt::format("{}: worst LHS/RHS = {:.9g} (LHS {:.6g}, RHS {:.6g})", inst.name,
                                eval.best_ratio(), eval.best_sides().lhs, eval.best_sides().rhs));
    if (eval.non_finite() > 0) {
      lines.push_back(
          fmt::format("  {} points with non-finite sides were skipped", eval.non_finite()));
    }
    if (eval.best_ratio() > worst_ratio) {
      worst_ratio = eval.best_ratio();
      worst_sides = eval.best_sides();
    }
    if (eval.has_violation() && eval.worst_violating_ratio() > worst_violating_ratio) {
      worst_violating_ratio = eval.worst_violating_ratio();
      result.violating_point = inst.point(eval.worst_violating_z());
      result.violating_point_note = fmt::format("{}; instance: {}", inst.point_note, inst.name);
    }
  }

  result.trials = trials;
  result.observed = worst_sides.lhs;
  result.bound = factor * worst_sides.rhs;
  result.slack = Slack(result.bound, result.observed);
  result.interval_lo = result.interval_hi = result.observed;
  result.verdict = DeterministicVerdictOf(result.violations);
  std::string notes = fmt::format(
      "adversarial search: {} instances, {} random samples + {} Subplex starts x {} evaluations "
      "each; violation iff LHS > bound (1 + {:g}) + {:g} scale",
      instances.size(), budget.random_samples, budget.starts, budget.local_evaluations,
      kDeterministicRelativeTolerance, kDeterministicAbsoluteTolerance);
  if (factor != 1.0) notes += fmt::format("; bound multiplied by {:g} (--perturb)", factor);
  for (const std::string& line : lines) notes += "\n" + line;
  result.notes = notes;
  return result;
}

}  // namespace boundcheck::checks
