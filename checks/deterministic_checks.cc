#include "checks/deterministic_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "bounds/estim_bound_all_time.h"
#include "bounds/perturbation.h"
#include "bounds/quantities.h"
#include "bounds/stability.h"
#include "checks/adversarial_search.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::checks {
namespace {

// 2^64 as a double: tau_0' values at or beyond it only exist as approximations.
constexpr double kTwoTo64 = 18446744073709551616.0;
// A relative margin (bound - tau_0')/tau_0' above this is resolved by the
// double evaluation with room to spare (10 times the tolerance).
constexpr double kResolvableMargin = 10.0 * kBoundTimeRelativeTolerance;
// The first crossing of the bound in ln(1/delta) is located by bisection (in ln ln)
// to this relative width, in at most this many halvings.
constexpr int kCrossingBisections = 40;
constexpr double kCrossingRelativeWidth = 1e-6;

// A random plant with ||A|| = norm_A (generic, hence reachable in kappa = ceil(n/m)
// steps and nonsingular with probability one; resampled until both hold).
struct RandomPlant {
  Eigen::MatrixXd A, B;
  int kappa = 1;
  double D = 1.0;
};
RandomPlant MakeRandomPlant(PortableRng& rng, int n, int m, int kappa, double norm_A, double D) {
  for (;;) {
    RandomPlant p;
    p.A = rng.Gaussian(n, n);
    p.A *= norm_A / SpectralNorm(p.A);
    p.B = rng.Gaussian(n, m);
    p.kappa = kappa;
    p.D = D;
    const Eigen::MatrixXd R = ReachabilityMatrix(p.A, p.B, kappa);
    if (SigmaMin(p.A) > 0.05 && NumericalRank(R) == n && SigmaMin(R) > 0.05) return p;
  }
}

// The seeded random plants of the control-error checks (fixed per label).
std::vector<RandomPlant> ControlErrorRandomPlants(const CheckContext& ctx, const char* label) {
  PortableRng rng(StreamSeed(ctx.seed, label, 1000));
  std::vector<RandomPlant> out;
  out.push_back(MakeRandomPlant(rng, 2, 1, 2, 0.9, 1.0));
  out.push_back(MakeRandomPlant(rng, 3, 2, 2, 0.9, 0.5));
  RandomPlant scalar;
  scalar.A = Eigen::MatrixXd::Constant(1, 1, 0.8);
  scalar.B = Eigen::MatrixXd::Constant(1, 1, 1.3);
  scalar.kappa = 1;
  scalar.D = 2.0;
  out.push_back(scalar);
  return out;
}

// The perturbation bounds of the plant's control-error instances: defined only for a
// kappa-step reachable plant (kappa <= n) with q_1, m_q, M_q defined. Which plants the
// lemmas apply to is the framework's (the assumption table: assump:reachable/rank,
// F5:nonsingular-A, and assump:reachable/norm for lemma:control-error-simplified).
std::optional<bounds::PerturbationBounds> PlantPerturbationBounds(const Problem& p) {
  const bounds::Reachability r = bounds::ComputeReachability(p.A, p.B, p.kappa);
  if (!(r.reachable && p.kappa >= 1 && p.kappa <= p.n())) return std::nullopt;
  bounds::PerturbationBounds pb(p.A, p.B, p.kappa);
  if (!pb.defined()) return std::nullopt;
  return pb;
}

}  // namespace

// ---------------------------------------------------------------------------
// Instances
// ---------------------------------------------------------------------------

AdversarialInstance ControlErrorInstance(std::string name, const Eigen::MatrixXd& A,
                                         const Eigen::MatrixXd& B, int kappa, double D, double eps,
                                         double rhs, bool on_sphere) {
  RequireFiniteNonnegative("ControlErrorInstance", "eps", eps);
  RequireFinitePositive("ControlErrorInstance", "D", D, "lemma:control-error");
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  const Eigen::MatrixXd g = DeadbeatGain(A, B, kappa);
  if (!(g.rows() >= g.cols() && NumericalRank(g) == n)) {
    RejectArguments("ControlErrorInstance",
                    fmt::format("g(A, B) ({}) does not have full column rank, but must",
                                ShapeText(g.rows(), g.cols())),
                    "sigma_min(g) > 0, ERRATA F5");
  }
  const int na = n * n + (on_sphere ? 0 : 1), nb = n * m + (on_sphere ? 0 : 1);
  const double log_range = std::log(kSaturationRadiusRange);
  AdversarialInstance inst;
  inst.name = std::move(name);
  inst.dimension = na + nb + n + 1;
  inst.scale = D;
  const auto decode = [=](const Eigen::VectorXd& z) {
    Eigen::MatrixXd Abar, Bbar;
    if (on_sphere) {
      Abar = PointOnSpectralSphere(A, eps, z.head(na));
      Bbar = PointOnSpectralSphere(B, eps, z.segment(na, nb));
    } else {
      Abar = PointInSpectralBall(A, eps, z.head(na));
      Bbar = PointInSpectralBall(B, eps, z.segment(na, nb));
    }
    const Eigen::VectorXd dir = z.segment(na + nb, n);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    const double dn = dir.norm();
    if (dn > kMinSearchDirectionNorm) {
      const Eigen::VectorXd u = dir / dn;
      const double rho = D / (g * u).norm();  // > 0: g has full column rank
      x = rho * std::exp(std::clamp(z(z.size() - 1), -1.0, 1.0) * log_range) * u;
    }
    return std::tuple<Eigen::MatrixXd, Eigen::MatrixXd, Eigen::VectorXd>(Abar, Bbar, x);
  };
  inst.evaluate = [=](const Eigen::VectorXd& z) {
    const auto [Abar, Bbar, x] = decode(z);
    if (x.norm() == 0.0) return LemmaSides{0.0, rhs};
    const Eigen::MatrixXd gbar = DeadbeatGain(Abar, Bbar, kappa);
    const Eigen::VectorXd ubar = -(gbar * x), u = -(g * x);
    return LemmaSides{(Sat(ubar, D) - Sat(u, D)).norm(), rhs};
  };
  inst.point = [=](const Eigen::VectorXd& z) {
    const auto [Abar, Bbar, x] = decode(z);
    Eigen::VectorXd p(Abar.size() + Bbar.size() + x.size());
    p << Vectorize(Abar), Vectorize(Bbar), x;
    return p;
  };
  inst.point_note =
      fmt::format("[vec(Abar) ({}x{}); vec(Bbar) ({}x{}); x], column-major", n, n, n, m);
  return inst;
}

AdversarialInstance MatrixPowerInstance(std::string name, const Eigen::MatrixXd& M1, double delta,
                                        int i) {
  // bounds::Q10 validates M1, delta and i (InputError citing def:q_10).
  const double rhs = bounds::Q10(delta, i, M1);
  const Eigen::MatrixXd P1 = MatrixPower(M1, i);
  AdversarialInstance inst;
  inst.name = std::move(name);
  inst.dimension = static_cast<int>(M1.size() + 1);
  inst.scale = std::pow(SpectralNorm(M1) + delta, i);
  inst.evaluate = [=](const Eigen::VectorXd& z) {
    const Eigen::MatrixXd M2 = PointInSpectralBall(M1, delta, z);
    return LemmaSides{SpectralNorm(MatrixPower(M2, i) - P1), rhs};
  };
  inst.point = [=](const Eigen::VectorXd& z) {
    return Vectorize(PointInSpectralBall(M1, delta, z));
  };
  inst.point_note = fmt::format("vec(M2), column-major, {}x{}", M1.rows(), M1.cols());
  return inst;
}

AdversarialInstance MatrixPowerProductInstance(std::string name, const Eigen::MatrixXd& M1,
                                               const Eigen::MatrixXd& N1, double delta, int i) {
  const double rhs = bounds::Q9(delta, i, M1, N1);  // validates (def:q_9)
  const Eigen::MatrixXd P1 = MatrixPower(M1, i) * N1;
  const SpectralBallPair ball{M1, N1, delta, delta};
  AdversarialInstance inst;
  inst.name = std::move(name);
  inst.dimension = ball.dimension();
  inst.scale = std::pow(SpectralNorm(M1) + delta, i) * (SpectralNorm(N1) + delta);
  inst.evaluate = [=](const Eigen::VectorXd& z) {
    const auto [M2, N2] = ball.Decode(z);
    return LemmaSides{SpectralNorm(MatrixPower(M2, i) * N2 - P1), rhs};
  };
  inst.point = [=](const Eigen::VectorXd& z) { return ball.Point(z); };
  inst.point_note = ball.PointNote();
  return inst;
}

// Calls add(A, B, kappa, D, pb, index) for each plant a control-error claim is
// checked on: the problem's plant (index -1; not for kReference; when its
// perturbation bounds are defined and D > 0), then (not for kPlant) each of the
// claim's seeded random plants whose bounds are defined (index 0, 1, ...).
template <typename Add>
void ForEachControlErrorPlant(const CheckContext& ctx, InstanceSet set, const char* label,
                              Add add) {
  if (ctx.problem != nullptr && set != InstanceSet::kReference) {
    const Problem& p = *ctx.problem;
    const std::optional<bounds::PerturbationBounds> pb = PlantPerturbationBounds(p);
    if (pb && p.D() > 0.0) add(p.A, p.B, p.kappa, p.D(), *pb, -1);
  }
  if (set == InstanceSet::kPlant) return;
  int k = 0;
  for (const RandomPlant& rp : ControlErrorRandomPlants(ctx, label)) {
    const bounds::PerturbationBounds pb(rp.A, rp.B, rp.kappa);
    if (!pb.defined()) continue;
    add(rp.A, rp.B, rp.kappa, rp.D, pb, k++);
  }
}

std::vector<AdversarialInstance> ControlErrorSimplifiedInstances(const CheckContext& ctx,
                                                                 InstanceSet set) {
  std::vector<AdversarialInstance> out;
  ForEachControlErrorPlant(
      ctx, set, kControlErrorSimplifiedLabel,
      [&out](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int kappa, double D,
             const bounds::PerturbationBounds& pb, int index) {
        const std::string who =
            index < 0
                ? fmt::format("plant (D = {:g})", D)
                : fmt::format(
                      "random plant {} (n = {}, m = {}, kappa = {}, ||A|| = {:.3g}, D = {:g})",
                      index, A.rows(), B.cols(), kappa, SpectralNorm(A), D);
        const bounds::PerturbationConstants c =
            bounds::ComputePerturbationConstants(A, B, kappa, pb.form());
        const double m_q = c.m_q;
        for (double f : {1.0, 0.25, 0.0625}) {
          const double eps = f * m_q;
          out.push_back(ControlErrorInstance(
              fmt::format("{}: eps = {:g} m_q = {:.6g}, perturbations on the sphere", who, f, eps),
              A, B, kappa, D, eps, bounds::ControlErrorBoundSimplified(c, D, eps), true));
        }
        out.push_back(ControlErrorInstance(
            fmt::format("{}: eps = m_q = {:.6g}, perturbations in the ball", who, m_q), A, B,
            kappa, D, m_q, bounds::ControlErrorBoundSimplified(c, D, m_q), false));
      });
  return out;
}

std::vector<AdversarialInstance> ControlErrorInstances(const CheckContext& ctx, InstanceSet set) {
  std::vector<AdversarialInstance> out;
  ForEachControlErrorPlant(
      ctx, set, kControlErrorLabel,
      [&out](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int kappa, double D,
             const bounds::PerturbationBounds& pb, int index) {
        const std::string who =
            index < 0 ? fmt::format("plant (r = D = {:g})", D)
                      : fmt::format("random plant {} (n = {}, m = {}, kappa = {}, r = {:g})", index,
                                    A.rows(), B.cols(), kappa, D);
        const double q1 = *pb.q1();
        for (double f : {0.0625, 0.25, 0.5, 0.9}) {
          const double eps = f * q1;
          out.push_back(ControlErrorInstance(
              fmt::format("{}: eps = {:g} q_1 = {:.6g}, perturbations on the sphere", who, f, eps),
              A, B, kappa, D, eps, pb.Q2(eps, D), true));
        }
      });
  return out;
}

std::vector<AdversarialInstance> MatrixPowerInstances(const CheckContext& ctx, InstanceSet set) {
  std::vector<AdversarialInstance> out;
  if (ctx.problem != nullptr && set != InstanceSet::kReference) {
    const Problem& p = *ctx.problem;
    out.push_back(
        MatrixPowerInstance(fmt::format("M1 = A (plant), delta = 0.01, i = kappa = {}", p.kappa),
                            p.A, 0.01, std::max(1, p.kappa)));
    out.push_back(MatrixPowerInstance("M1 = A (plant), delta = 0.3, i = 3", p.A, 0.3, 3));
  }
  if (set == InstanceSet::kPlant) return out;
  PortableRng rng(StreamSeed(ctx.seed, kMatrixPowerLabel, 1000));
  out.push_back(
      MatrixPowerInstance("M1 = 0.8 (1x1), delta = 0.3, i = 4 (attained by M2 = M1 + delta)",
                          Eigen::MatrixXd::Constant(1, 1, 0.8), 0.3, 4));
  Eigen::MatrixXd diag = Eigen::MatrixXd::Zero(2, 2);
  diag.diagonal() << 1.0, 0.5;
  out.push_back(MatrixPowerInstance("M1 = diag(1, 0.5), delta = 0.25, i = 2", diag, 0.25, 2));
  out.push_back(MatrixPowerInstance("random 2x2, delta = 0.2, i = 3", rng.Gaussian(2, 2), 0.2, 3));
  Eigen::MatrixXd M3 = rng.Gaussian(3, 3);
  M3 /= SpectralNorm(M3);
  out.push_back(MatrixPowerInstance("random 3x3 with ||M1|| = 1, delta = 0.1, i = 5", M3, 0.1, 5));
  return out;
}

std::vector<AdversarialInstance> MatrixPowerProductInstances(const CheckContext& ctx,
                                                             InstanceSet set) {
  std::vector<AdversarialInstance> out;
  if (ctx.problem != nullptr && set != InstanceSet::kReference) {
    const Problem& p = *ctx.problem;
    // The uses in eqn:lemma-control-error-2: M1 = A, N1 = B, i = 0..kappa-1.
    out.push_back(
        MatrixPowerProductInstance("M1 = A, N1 = B (plant), delta = 0.1, i = 0", p.A, p.B, 0.1, 0));
    out.push_back(MatrixPowerProductInstance("M1 = A, N1 = B (plant), delta = 0.01, i = 1", p.A,
                                             p.B, 0.01, 1));
    out.push_back(MatrixPowerProductInstance(
        fmt::format("M1 = A, N1 = B (plant), delta = 0.3, i = {}", std::max(2, p.kappa - 1)), p.A,
        p.B, 0.3, std::max(2, p.kappa - 1)));
  }
  if (set == InstanceSet::kPlant) return out;
  PortableRng rng(StreamSeed(ctx.seed, kMatrixPowerProductLabel, 1000));
  out.push_back(MatrixPowerProductInstance(
      "M1 = 0.8, N1 = 1.2 (1x1), delta = 0.3, i = 3 (attained by M2 = M1 + delta, N2 = N1 + delta)",
      Eigen::MatrixXd::Constant(1, 1, 0.8), Eigen::MatrixXd::Constant(1, 1, 1.2), 0.3, 3));
  out.push_back(MatrixPowerProductInstance("random 2x2 and 2x1, delta = 0.2, i = 2",
                                           rng.Gaussian(2, 2), rng.Gaussian(2, 1), 0.2, 2));
  Eigen::MatrixXd M3 = rng.Gaussian(3, 3);
  M3 /= SpectralNorm(M3);
  out.push_back(MatrixPowerProductInstance("random 3x3 (||M1|| = 1) and 3x2, delta = 0.1, i = 4",
                                           M3, rng.Gaussian(3, 2), 0.1, 4));
  return out;
}

// ---------------------------------------------------------------------------
// The adversarial checks
// ---------------------------------------------------------------------------

namespace {

// Runs the plant's instances and the reference (plant-free) instances as two
// searches and merges them: counts and verdict from both; the headline
// (observed, bound, slack) is the plant's, unless only the reference
// instances violate (then theirs, with their violating point).
CheckResult RunPlantAndReference(const CheckContext& ctx, const char* label, const char* title,
                                 const std::vector<AdversarialInstance>& plant,
                                 const std::vector<AdversarialInstance>& reference) {
  const AdversarialBudget budget = DefaultAdversarialBudget(ctx.size_scale);
  if (plant.empty() || reference.empty()) {
    return RunAdversarialCheck(ctx, label, title, plant.empty() ? reference : plant, budget);
  }
  CheckResult out = RunAdversarialCheck(ctx, label, title, plant, budget);
  const CheckResult ref = RunAdversarialCheck(ctx, label, title, reference, budget);
  for (std::int64_t index : ref.violation_trials) {
    if (out.violation_trials.size() >= kMaxRecordedViolations) break;
    out.violation_trials.push_back(out.trials + index);
  }
  if (out.violations == 0 && ref.violations > 0) {
    out.observed = ref.observed;
    out.bound = ref.bound;
    out.slack = ref.slack;
    out.interval_lo = ref.interval_lo;
    out.interval_hi = ref.interval_hi;
    out.violating_point = ref.violating_point;
    out.violating_point_note = ref.violating_point_note;
  }
  out.trials += ref.trials;
  out.violations += ref.violations;
  out.verdict = DeterministicVerdictOf(out.violations);
  out.notes += fmt::format(
      "\nreference instances (plant-free; evidence about the lemma itself; the headline above is "
      "the plant's unless only these violate): worst LHS/RHS {:.6g} (slack {:.6g}), {} points, {} "
      "violations\n{}",
      ref.observed / ref.bound, ref.slack, ref.trials, ref.violations, ref.notes);
  return out;
}

}  // namespace

CheckResult CheckControlErrorSimplified(const CheckContext& ctx) {
  const char* title = "Uniform bound M_q D eps on the certainty-equivalent control error";
  CheckResult r =
      RunPlantAndReference(ctx, kControlErrorSimplifiedLabel, title,
                           ControlErrorSimplifiedInstances(ctx, InstanceSet::kPlant),
                           ControlErrorSimplifiedInstances(ctx, InstanceSet::kReference));
  r.notes += "\nERRATA F1 applied (the chain |sat - sat| <= q_2(eps) <= M_q D eps)";
  return r;
}

CheckResult CheckControlError(const CheckContext& ctx) {
  const char* title = "Bound q_2(eps, r) on the certainty-equivalent control error";
  CheckResult r = RunPlantAndReference(ctx, kControlErrorLabel, title,
                                       ControlErrorInstances(ctx, InstanceSet::kPlant),
                                       ControlErrorInstances(ctx, InstanceSet::kReference));
  r.notes += "\nERRATA E2 (q_7 with ||(R R^T)^{-1}||), E3, F4 applied";
  return r;
}

CheckResult CheckMatrixPowerLemma(const CheckContext& ctx) {
  return RunPlantAndReference(ctx, kMatrixPowerLabel, "Perturbation bound q_10 for a matrix power",
                              MatrixPowerInstances(ctx, InstanceSet::kPlant),
                              MatrixPowerInstances(ctx, InstanceSet::kReference));
}

CheckResult CheckMatrixPowerProductLemma(const CheckContext& ctx) {
  return RunPlantAndReference(ctx, kMatrixPowerProductLabel, "Perturbation bound q_9 for M^i N",
                              MatrixPowerProductInstances(ctx, InstanceSet::kPlant),
                              MatrixPowerProductInstances(ctx, InstanceSet::kReference));
}

// ---------------------------------------------------------------------------
// lemma:bound-time-stable
// ---------------------------------------------------------------------------

BoundTimeSweep DefaultBoundTimeSweep(const Problem& problem, double size_scale) {
  BoundTimeSweep s;
  const int ppd = static_cast<int>(ScaledCount(4.0, size_scale, 2));
  for (int k = -2 * ppd; k <= 12 * ppd; ++k) {
    s.log_inv_delta.push_back(std::pow(10.0, static_cast<double>(k) / ppd));
  }
  s.log_inv_delta.push_back(-std::log(problem.delta));
  s.log_inv_delta.push_back(-std::log(problem.delta / 2.0));
  std::sort(s.log_inv_delta.begin(), s.log_inv_delta.end());
  const double x0 = problem.x0.norm();
  s.norm_x0 = {x0, 0.0, 10.0 * (1.0 + x0)};
  return s;
}

namespace {

struct TimePoint {
  double log_inv_delta = 0.0;
  double norm_x0 = 0.0;
  bounds::ExactCount tau;
  double rhs = 0.0;  // unperturbed L_2 + L_1 ln(1/delta)
};

enum class PointStatus { kHolds, kUndecided, kViolates };

// tau_0' against factor * rhs with the tolerance of kBoundTimeRelativeTolerance.
PointStatus Judge(const TimePoint& p, double factor) {
  const double bound = factor * p.rhs;
  bool above;  // tau_0' > bound, decided exactly where possible
  if (p.tau.fits_uint64 && bound < kTwoTo64) {
    above = bound < 0.0 || p.tau.value > static_cast<std::uint64_t>(std::floor(bound));
  } else {
    above = p.tau.approx > bound;
  }
  if (!above) return PointStatus::kHolds;
  return p.tau.approx > bound * (1.0 + kBoundTimeRelativeTolerance) ? PointStatus::kViolates
                                                                    : PointStatus::kUndecided;
}

std::string FormatCount(const bounds::ExactCount& c) {
  return c.fits_uint64 ? fmt::format("{}", c.value) : fmt::format("~{:.17g}", c.approx);
}

CheckResult RunBoundTimeStable(const CheckContext& ctx, const char* label, const char* title,
                               bounds::ErrataForm form) {
  BOUNDCHECK_ASSERT(ctx.problem != nullptr, "lemma:bound-time-stable needs a plant (needs_plant)");
  const Problem& problem = *ctx.problem;
  const std::shared_ptr<const bounds::Quantities> quantities = ctx.PlantQuantities();
  const bounds::Quantities& q = *quantities;
  // The assumptions of the lemma (disturbance, reachable, exciting-noise, bmsb) are its
  // spec's (RunCheck); without a sub-Gaussian proxy or BMSB constants nothing is defined.
  if (!q.subgaussian_proxy || !q.bmsb_p || !q.Gamma_sb || !q.bmsb_k) {
    CheckResult none =
        NotApplicableResult(label, title, ClaimKind::kDeterministic, "nothing was evaluated");
    none.not_applicable_because = {!q.subgaussian_proxy
                                       ? "W has no sub-Gaussian proxy (assump:disturbance)"
                                       : "no BMSB constants (assump:bmsb)"};
    return none;
  }
  // eps: the lemma holds for every eps > 0 (EpsilonRule::kAnyPositive, checks/check.h).
  const ClaimEpsilon claim_eps = *EpsilonOf(EpsilonRule::kAnyPositive, q, problem);
  const double eps = claim_eps.value;
  std::string eps_note;
  switch (claim_eps.source) {
    case ClaimEpsilon::Source::kTheorem:
      eps_note =
          fmt::format("eps = {:.6g} (the plant's, theorem:stability-bound-all-epsilon)", eps);
      break;
    case ClaimEpsilon::Source::kPlantFile:
      eps_note = fmt::format("eps = {:.6g} (bound.epsilon of the plant file)", eps);
      break;
    case ClaimEpsilon::Source::kHalfMq:
      eps_note = fmt::format(
          "eps = m_q/2 = {:.6g} (the plant has no theorem eps: assump:large-sat-level fails; the "
          "lemma holds for every eps > 0)",
          eps);
      break;
    case ClaimEpsilon::Source::kDefault:
      eps_note =
          "eps = 1e-3 (m_q undefined; the lemma holds for every eps > 0)";  // kDefaultClaimEpsilon
      break;
  }

  // norm_x0 is swept below.
  bounds::EstimationInputs est = *bounds::EstimationInputsOf(problem, q);

  CheckResult r = ResultFor(ctx, label, title, ClaimKind::kDeterministic);
  const double factor = r.perturb_factor;

  const BoundTimeSweep sweep = DefaultBoundTimeSweep(problem, ctx.size_scale);
  std::vector<TimePoint> points;
  std::int64_t numerical_failures = 0, undecided = 0;
  std::optional<TimePoint> worst, worst_violating;
  double worst_ratio = -1.0, worst_violating_ratio = -1.0;
  // Per |x0|: the smallest ln(1/delta) that violates, and the largest below it that holds.
  std::vector<std::string> finding_lines;
  for (double x0 : sweep.norm_x0) {
    est.norm_x0 = x0;
    std::optional<double> last_hold, first_violation;
    double min_margin = std::numeric_limits<double>::infinity();
    double min_margin_at = 0.0;
    // The last two points whose margin bound - tau_0' is resolvable (relative
    // margin above kResolvableMargin), for extrapolating where it vanishes.
    std::vector<std::pair<double, double>> resolvable;  // (ln(1/delta), absolute margin)
    double last_tau = 0.0;                              // tau_0' at the last resolvable point
    for (double l : sweep.log_inv_delta) {
      TimePoint pt;
      pt.log_inv_delta = l;
      pt.norm_x0 = x0;
      try {
        const bounds::BoundTimeStableCheck c = bounds::CheckBoundTimeStable(
            eps, bounds::FailureProbability::FromLogInvDelta(l), problem.kappa, est, form);
        pt.tau = c.tau0_prime;
        pt.rhs = c.bound;
      } catch (const NumericalError&) {
        ++numerical_failures;
        continue;
      }
      const std::int64_t index = r.trials++;
      const PointStatus status = Judge(pt, factor);
      const double ratio = pt.tau.approx / (factor * pt.rhs);
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        worst = pt;
      }
      const double margin = (factor * pt.rhs - pt.tau.approx) / pt.tau.approx;
      if (margin < min_margin) {
        min_margin = margin;
        min_margin_at = l;
      }
      if (margin > kResolvableMargin) {
        resolvable.emplace_back(l, margin * pt.tau.approx);
        last_tau = pt.tau.approx;
      }
      if (status == PointStatus::kViolates) {
        ++r.violations;
        if (r.violation_trials.size() < kMaxRecordedViolations) r.violation_trials.push_back(index);
        if (!first_violation) first_violation = l;
        if (ratio > worst_violating_ratio) {
          worst_violating_ratio = ratio;
          worst_violating = pt;
        }
      } else if (status == PointStatus::kUndecided) {
        ++undecided;
      } else if (!first_violation) {
        last_hold = l;
      }
    }
    std::string line = fmt::format(
        "|x0| = {:.6g}: smallest relative margin (bound - tau_0')/tau_0' "
        "= {:.3e} at ln(1/delta) = {:.4g}",
        x0, min_margin, min_margin_at);
    if (first_violation) {
      // Locate the first crossing between the last holding and the first
      // violating grid point by bisection in ln ln(1/delta).
      double lo = last_hold.value_or(*first_violation), hi = *first_violation;
      if (last_hold) {
        for (int it = 0; it < kCrossingBisections && hi / lo > 1.0 + kCrossingRelativeWidth; ++it) {
          const double mid = std::sqrt(lo * hi);
          TimePoint pt;
          try {
            const bounds::BoundTimeStableCheck c = bounds::CheckBoundTimeStable(
                eps, bounds::FailureProbability::FromLogInvDelta(mid), problem.kappa, est, form);
            pt.tau = c.tau0_prime;
            pt.rhs = c.bound;
          } catch (const NumericalError&) {
            break;
          }
          (Judge(pt, factor) == PointStatus::kViolates ? hi : lo) = mid;
        }
      }
      line += fmt::format(
          "; VIOLATED from ln(1/delta) = {:.6g} on the grid (log10 delta = {:.6g}); first "
          "crossing in [{:.6g}, {:.6g}]",
          *first_violation, -*first_violation / std::log(10.0), lo, hi);
    }
    if (!first_violation && resolvable.size() >= 2) {
      // Once L_1 ln(1/delta) matches the leading growth of tau_0', the margin
      // bound - tau_0' = L_2 - (tau_0' - L_1 ln(1/delta)) decreases like
      // a - b ln(ln(1/delta)) (the ln T terms of def:T_0 and def:e): extrapolate
      // it linearly in ln(ln(1/delta)) from the last two resolvable points.
      const auto [l1, m1] = resolvable[resolvable.size() - 2];
      const auto [l2, m2] = resolvable.back();
      const double b = (m1 - m2) / std::log(l2 / l1);
      if (b > 0.0) {
        const double crossing = l2 * std::exp(m2 / b);
        // tau_0' grows ~ linearly in ln(1/delta) there; the deficit one decade
        // beyond the crossing, relative to tau_0':
        const double tau_at_crossing = last_tau * crossing / l2;
        line += fmt::format(
            "; the margin shrinks as delta -> 0: extrapolated (linear in ln ln(1/delta)) to vanish "
            "near ln(1/delta) ~ {:.3g} (log10 delta ~ {:.3g}); a decade beyond, the deficit would "
            "be "
            "~{:.1e} of tau_0', below what this check resolves ({:g})",
            crossing, -crossing / std::log(10.0), b * std::log(10.0) / tau_at_crossing,
            kBoundTimeRelativeTolerance);
      }
    }
    finding_lines.push_back(line);
  }

  if (worst) {
    r.observed = worst->tau.approx;
    r.bound = factor * worst->rhs;
  }
  r.slack = Slack(r.bound, r.observed);
  r.interval_lo = r.interval_hi = r.observed;
  if (worst_violating) {
    Eigen::VectorXd point(2);
    point << worst_violating->log_inv_delta, worst_violating->norm_x0;
    r.violating_point = point;
    r.violating_point_note =
        fmt::format("[ln(1/delta); |x0|] with eps = {:.17g}: tau_0' = {} > bound {:.17g}", eps,
                    FormatCount(worst_violating->tau), factor * worst_violating->rhs);
  }
  r.verdict = DeterministicVerdictOf(r.violations, undecided);
  std::string notes = fmt::format(
      "sweep: {} values of ln(1/delta) in [{:.3g}, {:.3g}] x {} values of |x0|; {}; form: {}; "
      "violation iff tau_0' > bound (1 + {:g}); tau_0' exact below 2^64, a double above",
      sweep.log_inv_delta.size(), sweep.log_inv_delta.front(), sweep.log_inv_delta.back(),
      sweep.norm_x0.size(), eps_note,
      form == bounds::ErrataForm::kPrinted ? "as printed (no E5/F2/F3)" : "corrected (E5, F2, F3)",
      kBoundTimeRelativeTolerance);
  if (factor != 1.0) notes += fmt::format("; bound multiplied by {:g} (--perturb)", factor);
  if (worst) {
    notes += fmt::format(
        "\nworst point: ln(1/delta) = {:.6g}, |x0| = {:.6g}: tau_0' = {}, bound {:.6g}",
        worst->log_inv_delta, worst->norm_x0, FormatCount(worst->tau), factor * worst->rhs);
  }
  if (undecided > 0) {
    notes += fmt::format(
        "\n{} points undecided (tau_0' above the bound by less than the tolerance)", undecided);
  }
  if (numerical_failures > 0) {
    notes += fmt::format("\n{} points skipped: tau_0' not decidable in quad precision",
                         numerical_failures);
  }
  for (const std::string& line : finding_lines) notes += "\n" + line;
  if (form == bounds::ErrataForm::kPrinted && r.violations > 0 && factor == 1.0) {
    notes +=
        "\nFINDING (ERRATA E5): the lemma with its printed constants is false for these "
        "delta; the corrected constants (lemma:bound-time-stable) hold";
  }
  r.notes = notes;
  return r;
}

}  // namespace

CheckResult CheckBoundTimeStableLemma(const CheckContext& ctx) {
  return RunBoundTimeStable(ctx, kBoundTimeStableLabel,
                            "tau_0'(eps, delta) <= L_2 + L_1 ln(1/delta) (corrected constants)",
                            bounds::ErrataForm::kCorrected);
}

CheckResult CheckBoundTimeStablePrintedLemma(const CheckContext& ctx) {
  return RunBoundTimeStable(ctx, kBoundTimeStablePrintedLabel,
                            "tau_0'(eps, delta) <= L_2 + L_1 ln(1/delta) (constants as printed)",
                            bounds::ErrataForm::kPrinted);
}

void RegisterDeterministicChecks() {
  // Checked without a plant too (seeded random plants and matrices).
  RegisterCheck({kControlErrorSimplifiedLabel,
                 "Uniform bound M_q D eps on the certainty-equivalent control error",
                 ClaimKind::kDeterministic, CheckControlErrorSimplified, /*needs_plant=*/false});
  RegisterCheck({kControlErrorLabel, "Bound q_2(eps, r) on the certainty-equivalent control error",
                 ClaimKind::kDeterministic, CheckControlError, /*needs_plant=*/false});
  RegisterCheck({kMatrixPowerLabel, "Perturbation bound q_10 for a matrix power",
                 ClaimKind::kDeterministic, CheckMatrixPowerLemma, /*needs_plant=*/false});
  RegisterCheck({kMatrixPowerProductLabel, "Perturbation bound q_9 for M^i N",
                 ClaimKind::kDeterministic, CheckMatrixPowerProductLemma, /*needs_plant=*/false});
  // The time bound needs a plant and the assumptions of lemma:bound-time-stable.
  RegisterCheck({kBoundTimeStableLabel,
                 "tau_0'(eps, delta) <= L_2 + L_1 ln(1/delta) (corrected constants)",
                 ClaimKind::kDeterministic, CheckBoundTimeStableLemma});
  CheckSpec printed{kBoundTimeStablePrintedLabel,
                    "tau_0'(eps, delta) <= L_2 + L_1 ln(1/delta) (constants as printed)",
                    ClaimKind::kDeterministic, CheckBoundTimeStablePrintedLemma};
  printed.assumptions_of = kBoundTimeStableLabel;
  printed.printed_form = true;  // a FAIL is ERRATA E5 confirmed, a finding about the paper
  RegisterCheck(std::move(printed));
}

}  // namespace boundcheck::checks
