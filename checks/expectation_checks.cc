#include "checks/expectation_checks.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "bounds/noise_constants.h"
#include "bounds/perturbation.h"
#include "bounds/quantities.h"
#include "bounds/reachability.h"
#include "bounds/stability.h"
#include "checks/adversarial_search.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "checks/trial_split.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/memory_limit.h"
#include "lib/numerics.h"
#include "lib/parallel.h"
#include "lib/require.h"
#include "lib/sim/simulator.h"
#include "lib/stats.h"

namespace boundcheck::checks {
namespace {

// z "just outside" K: |g z| = kJustOutside D.
constexpr double kJustOutside = 1.001;
// Sample sizes at size_scale 1 (and their floors).
constexpr double kDriftSamples = 100000.0;
constexpr std::int64_t kMinDriftSamples = 1000;
constexpr double kMultiStepSamples = 20000.0;
constexpr std::int64_t kMinMultiStepSamples = 500;
// The adversarial search over (Abar, Bbar, z) at size_scale 1.
constexpr double kSearchSamples = 2000.0;
constexpr int kSearchStarts = 3;
constexpr int kSearchLocalEvaluations = 600;
// Subplex's stopping rule and first step in the box, and the value it is given for
// a non-finite objective (a poor one: the search looks for large finite values).
constexpr double kSearchStepTolerance = 1e-10;
constexpr double kSearchInitialStep = 0.1;
constexpr double kSearchHuge = 1e300;

// Maximises f over the box [-1, 1]^dim: seeded uniform samples, then Subplex
// from the best few (checks/adversarial_search.h). Deterministic for a given seed.
Eigen::VectorXd MaximiseInBox(const std::function<double(const Eigen::VectorXd&)>& f, int dim,
                              std::uint64_t seed, double size_scale) {
  PortableRng rng(seed);
  const std::int64_t samples = ScaledCount(kSearchSamples, size_scale, 100);
  const int local =
      static_cast<int>(ScaledCount(kSearchLocalEvaluations, std::min(1.0, size_scale), 100));
  std::vector<SearchPoint> best = BestUniformSamples(f, dim, rng, samples, kSearchStarts);
  // The best point seen, from the kept samples and then every local step.
  double best_value = -kInf;
  Eigen::VectorXd best_z = best.front().z;
  for (const SearchPoint& p : best) {
    if (p.value > best_value) {
      best_value = p.value;
      best_z = p.z;
    }
  }
  const SearchObjective tracked = [&](const Eigen::VectorXd& z) {
    const double v = f(z);
    if (v > best_value) {
      best_value = v;
      best_z = z;
    }
    return v;
  };
  RefineFromStarts(tracked, best,
                   {.method = LocalSearchOptions::Method::kSubplex,
                    .max_evaluations = local,
                    .xtol_rel = kSearchStepTolerance,
                    .initial_step = kSearchInitialStep,
                    .non_finite_value = -kSearchHuge});
  return best_z;
}

// ln sum_{j<count} e^{j log_x} (-inf for count <= 0).
double LogGeometricSum(double log_x, int count) {
  double s = -kInf;
  for (int j = 0; j < count; ++j) s = LogSumExp(s, j * log_x);
  return s;
}

// Runs fn(begin, end) over [0, count) in contiguous ranges of at least 256 rows
// (ParallelFor, lib/parallel.h: an exception on any thread is rethrown here, after
// every thread has joined; each row is seeded by its index).
void ParallelRanges(std::int64_t count, int threads,
                    const std::function<void(std::int64_t, std::int64_t)>& fn) {
  const int t =
      std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::int64_t>(1, count / 256))));
  ParallelFor(count, t, fn);
}

// Refuses (InputError, before anything is allocated) a Monte Carlo of `samples` x
// `columns` doubles, kept `copies` times, that would need more than half of this
// machine's memory: a large --scale (<= kMaxSizeScale) on a small machine.
void RequireSampleMemory(const char* label, std::int64_t samples, int columns, int copies,
                         double size_scale) {
  const double physical = PhysicalMemoryBytes();
  const double bytes = 8.0 * static_cast<double>(samples) * columns * copies;
  if (bytes <= MemoryLimitBytes()) return;
  RejectValue(label, "--scale", size_scale,
              fmt::format("smaller on this machine: its {} samples x {} values need {:.3g} "
                          "bytes, more than half of this machine's memory ({:.3g} bytes)",
                          samples, columns, bytes, physical));
}

// One claim "E[Y] <= bound" inside a check.
struct Piece {
  std::string name;
  double bound = 0.0;  // perturbed
  double mean = 0.0;
  double lo = 0.0;   // truncated-mean lower bound at alpha / G
  double hi = kInf;  // Cantelli upper bound at alpha (inf without a variance bound)
  double p_fail = 1.0;
  double p_pass = 1.0;
  std::int64_t n = 0;
  double log_variance_bound = kInf;
};

Piece EvaluatePiece(std::string name, const std::vector<double>& y, double bound,
                    double log_variance_bound, double alpha, int family) {
  Piece p;
  p.name = std::move(name);
  p.bound = bound;
  p.n = static_cast<std::int64_t>(y.size());
  p.log_variance_bound = log_variance_bound;
  const bool finite = std::all_of(y.begin(), y.end(), [](double v) { return std::isfinite(v); });
  p.mean = finite ? stats::SampleMeanAndVariance(y).mean : kInf;
  if (!(bound < kInf)) return p;  // an infinite bound cannot be refuted or supported
  const std::vector<double> levels = stats::TruncationLevelsForBound(bound);
  p.p_fail = stats::MeanExceedsBoundPValue(y, levels, bound);
  p.lo = stats::TruncatedMeanLowerBound(y, levels, alpha / family).value;
  if (finite && log_variance_bound < std::log(std::numeric_limits<double>::max())) {
    const double v = std::exp(log_variance_bound);
    p.p_pass = stats::MeanBelowBoundPValue(y, v, bound);
    p.hi = stats::CantelliMeanUpperBound(y, v, alpha);
  }
  return p;
}

// Fills an expectation result from its pieces (see the header).
void CombinePieces(CheckResult& r, const std::vector<Piece>& pieces, double alpha) {
  r.kind = ClaimKind::kExpectation;
  r.alpha = alpha;
  r.violations = 0;
  r.trials = 0;
  const int G = static_cast<int>(pieces.size());
  double min_p_fail = 1.0, max_p_pass = 0.0, worst_ratio = -kInf;
  const Piece* worst = nullptr;
  for (const Piece& p : pieces) {
    r.trials += p.n;
    min_p_fail = std::min(min_p_fail, p.p_fail);
    max_p_pass = std::max(max_p_pass, p.p_pass);
    const double ratio = p.mean / p.bound;
    if (worst == nullptr || ratio > worst_ratio) {
      worst_ratio = ratio;
      worst = &p;
    }
  }
  r.p_fail = G > 0 ? std::min(1.0, G * min_p_fail) : 1.0;
  r.p_pass = G > 0 ? max_p_pass : 1.0;
  if (worst != nullptr) {
    r.bound = worst->bound;
    r.observed = worst->mean;
    r.interval_lo = worst->lo;
    r.interval_hi = worst->hi;
  }
  r.slack = Slack(r.bound, r.observed);
  SetStatisticalVerdict(r, alpha);
}

std::string PieceLine(const Piece& p) {
  return fmt::format(
      "  {}: mean {:.6g}, bound {:.6g} (slack {:.4g}), [lo, hi] = [{:.6g}, {:.6g}], p_fail {:.3g}, "
      "p_pass {:.3g}, ln(variance bound) {:.4g}, N = {}",
      p.name, p.mean, p.bound, Slack(p.bound, p.mean), p.lo, p.hi, p.p_fail, p.p_pass,
      p.log_variance_bound, p.n);
}

std::string Describe(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += fmt::format("{}{:.6g}", i ? ", " : "", v(i));
  return s + "]";
}

// The start of the two drift checks: the drift model of the plant and the result
// with its claim, title and factor; false (and r the finished result, NOT-APPLICABLE for
// model.reason) where the model is undefined. Applicability otherwise is the
// framework's (the spec's assumptions, checks/registry.h).
bool BeginDriftCheck(const CheckContext& ctx, const char* label, const char* title,
                     CheckResult& r, DriftModel& model) {
  BOUNDCHECK_ASSERT(ctx.problem != nullptr, "a drift claim needs a plant (needs_plant)");
  model = BuildDriftModel(*ctx.problem, *ctx.PlantQuantities());
  if (!model.defined) {
    r = NotApplicableResult(label, title, ClaimKind::kExpectation, "nothing was simulated");
    r.not_applicable_because = {model.reason};
    return false;
  }
  r.claim = label;
  r.title = title;
  r.perturb_factor = ctx.PerturbFactor(label);
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------
// The model
// ---------------------------------------------------------------------------

DriftModel BuildDriftModel(const Problem& problem) {
  return BuildDriftModel(problem, bounds::ComputeQuantities(problem));
}

DriftModel BuildDriftModel(const Problem& problem, const bounds::Quantities& q) {
  DriftModel m;
  m.A = problem.A;
  m.B = problem.B;
  m.kappa = problem.kappa;
  m.D = problem.D();
  m.C = problem.C;
  const bounds::Reachability r = bounds::ComputeReachability(problem.A, problem.B, problem.kappa);
  m.R = r.R;
  m.g = r.g;
  m.A_kappa = r.A_kappa;
  m.sigma_min_g = r.sigma_min_g;
  const bool norm_ok = bounds::NormAtMostOne(r.norm_A);
  const bool reachable = r.reachable && problem.kappa <= problem.n();
  if (!reachable) {
    m.reason = fmt::format("(A, B) is not kappa-step reachable (rank R_* = {}, n = {}, kappa = {})",
                           r.rank, problem.n(), problem.kappa);
    return m;
  }
  const std::optional<bounds::DriftInputs> drift = bounds::DriftInputsOf(problem, q);
  if (!drift) {
    m.reason = "m_q, M_q undefined (lemma:control-error-simplified; ERRATA F5)";
    return m;
  }
  m.drift = *drift;
  const double m_q = drift->m_q;
  // The moments of the laws (lib/noise_law.h): one case per law, no default, so a
  // new law does not compile until it is handled here.
  bool v_known = false, w_known = false;
  switch (problem.v_law) {
    case ExcitationLaw::kUniformBall: {
      v_known = true;
      const bounds::LogExpectation v2 =
          bounds::LogExpNormUniformBallImage(2.0 * r.R, problem.m(), problem.C);
      m.log_E_exp_2V = v2.value + kNoiseErrorMargin * v2.error_estimate;
      break;
    }
  }
  bool w_moments = false;  // ln E e^{2|Wbar|} computed (finite)
  switch (problem.w_law) {
    case DisturbanceLaw::kGaussian: {
      w_known = w_moments = true;
      const Eigen::MatrixXd Sigma_Wbar =
          bounds::SubsampledDisturbanceCovariance(problem.A, problem.Sigma_W, problem.kappa);
      const bounds::LogExpectation w2 = bounds::LogExpNormGaussian(4.0 * Sigma_Wbar);
      m.log_E_exp_2W = w2.value + kNoiseErrorMargin * w2.error_estimate;
      break;
    }
    case DisturbanceLaw::kStudentT:  // no moment generating function
      w_known = true;
      m.log_E_exp_2W = kInf;
      break;
  }
  // Each switch above covers every law (-Werror=switch): a law without a case is a bug.
  BOUNDCHECK_ASSERT(v_known && w_known, "BuildDriftModel: a noise law without its moments");
  // eps: the theorem's eps when the plant has one, else m_q/2
  // (EpsilonRule::kTheoremElseHalfMq, checks/check.h); and m_q itself.
  const double margin = std::isfinite(m.drift.M_Wbar) ? bounds::LargeSatLevelMargin(m.drift) : -kInf;
  const ClaimEpsilon eps = *EpsilonOf(EpsilonRule::kTheoremElseHalfMq, q, problem);
  if (eps.source == ClaimEpsilon::Source::kTheorem) {
    m.epsilons.push_back(std::min(eps.value, m_q));
    m.eps_note = fmt::format("eps = {:.6g} (the plant's theorem eps) and m_q = {:.6g}",
                             m.epsilons[0], m_q);
  } else {
    m.epsilons.push_back(eps.value);
    m.eps_note = fmt::format(
        "eps = m_q/2 = {:.6g} and m_q = {:.6g} (assump:large-sat-level fails, margin {:.4g}: "
        "not needed by these claims, but lambda(eps) > 1)",
        0.5 * m_q, m_q, margin);
  }
  if (m.epsilons[0] < m_q) m.epsilons.push_back(m_q);
  m.defined = true;
  m.variance_bounds = norm_ok && w_moments;
  return m;
}

Eigen::VectorXd DeterministicPart(const DriftModel& model, const Eigen::MatrixXd& gbar,
                                  const Eigen::VectorXd& z) {
  return model.A_kappa * z + model.R * Sat(-(gbar * z), model.D);
}

double ControlErrorSupBound(const DriftModel& model, const Eigen::MatrixXd& gbar) {
  const double dg = SpectralNorm(gbar - model.g);
  const double trivial = 2.0 * model.D;
  if (!(dg < model.sigma_min_g)) return trivial;
  return std::min(trivial, 2.0 * model.D * dg / (model.sigma_min_g - dg));
}

double LogSecondMomentBound(const DriftModel& model, const Eigen::MatrixXd& gbar,
                            const Eigen::VectorXd& z, int tau, double shift) {
  BOUNDCHECK_ASSERT(tau >= 1, "LogSecondMomentBound needs tau >= 1");
  const double L = model.log_E_exp_2V + model.log_E_exp_2W;
  const double c = DeterministicPart(model, gbar, z).norm();
  const double first = 2.0 * c + L - 2.0 * shift;
  if (tau == 1) return first;
  if (!model.variance_bounds) return kInf;
  const double delta = ControlErrorSupBound(model, gbar);
  const double log_lambda2 =
      2.0 * (-model.D / model.drift.norm_R_pinv + model.drift.norm_R * delta) + L;
  const double log_beta2 = 2.0 * model.drift.norm_R * delta + L;
  return LogSumExp((tau - 1) * log_lambda2 + first,
                           log_beta2 - 2.0 * shift + LogGeometricSum(log_lambda2, tau - 1));
}

double LogMultiStepBound(const DriftModel& model, double eps, double norm_z, int tau,
                         double shift) {
  const double log_lambda = bounds::LogLambda(model.drift, eps);
  const double log_beta = bounds::LogBeta(model.drift, eps);
  return LogSumExp(tau * log_lambda + norm_z - shift,
                           log_beta - shift + LogGeometricSum(log_lambda, tau));
}

// ---------------------------------------------------------------------------
// Instances
// ---------------------------------------------------------------------------

std::vector<FrozenInstance> DriftInstances(const CheckContext& ctx, const DriftModel& model) {
  BOUNDCHECK_ASSERT(model.defined, "DriftInstances needs a defined model");
  const int n = static_cast<int>(model.A.rows()), m = static_cast<int>(model.B.cols());
  const int na = n * n, nb = n * m;
  // w = [dA; dB; direction of z; (t for K)]
  struct Decoded {
    Eigen::MatrixXd Abar, Bbar, gbar;
    Eigen::VectorXd z;
  };
  const auto decode = [&](const Eigen::VectorXd& w, double eps, bool on_K, double t_off) {
    Decoded d;
    d.Abar = PointOnSpectralSphere(model.A, eps, w.head(na));
    d.Bbar = PointOnSpectralSphere(model.B, eps, w.segment(na, nb));
    d.gbar = DeadbeatGain(d.Abar, d.Bbar, model.kappa);
    Eigen::VectorXd dir = w.segment(na + nb, n);
    if (!(dir.norm() > kMinSearchDirectionNorm)) dir = Eigen::VectorXd::Unit(n, 0);
    const Eigen::VectorXd u = dir / dir.norm();
    const double rho = model.D / (model.g * u).norm();
    const double t = on_K ? (std::clamp(w(w.size() - 1), -1.0, 1.0) + 1.0) / 2.0 : t_off;
    d.z = t * rho * u;
    return d;
  };
  std::vector<FrozenInstance> out;
  std::uint64_t stream = 0;
  const auto search = [&](double eps, bool on_K, double t_off, const std::string& what) {
    const int dim = na + nb + n + (on_K ? 1 : 0);
    const auto objective = [&](const Eigen::VectorXd& w) {
      const Decoded d = decode(w, eps, on_K, t_off);
      const double c = DeterministicPart(model, d.gbar, d.z).norm();
      return on_K ? c : c - d.z.norm();
    };
    const Eigen::VectorXd w =
        MaximiseInBox(objective, dim, StreamSeed(ctx.seed, kDriftConditionsLabel, 100 + stream++),
                      ctx.size_scale);
    const Decoded d = decode(w, eps, on_K, t_off);
    FrozenInstance inst;
    inst.name = fmt::format("{}, eps = {:.6g}", what, eps);
    inst.A_bar = d.Abar;
    inst.B_bar = d.Bbar;
    inst.z = d.z;
    inst.eps = eps;
    inst.on_K = on_K;
    out.push_back(inst);
    return inst;
  };
  for (std::size_t k = 0; k < model.epsilons.size(); ++k) {
    const double eps = model.epsilons[k];
    search(eps, false, kJustOutside,
           fmt::format("off K, z just outside (|g z| = {:g} D)", kJustOutside));
    if (k == 0) {
      search(eps, false, 10.0, "off K, far (|g z| = 10 D)");
      search(eps, false, 100.0, "off K, far (|g z| = 100 D)");
    }
    const FrozenInstance on = search(eps, true, 0.0, "on K, adversarial z");
    if (k == 0) {
      FrozenInstance zero = on;
      zero.name = fmt::format("on K, z = 0, eps = {:.6g}", eps);
      zero.z = Eigen::VectorXd::Zero(n);
      out.push_back(zero);
    }
  }
  return out;
}

namespace {

// Rows [first, last) of SampleFrozenNorms into out (row `first` at out[0]).
void FillFrozenNorms(const sim::BlockMap& map, const FrozenInstance& instance, int taus,
                     int threads, std::int64_t first, std::int64_t last, double* out) {
  ParallelRanges(last - first, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      Eigen::VectorXd x = instance.z;
      for (int tau = 0; tau < taus; ++tau) {
        x = map.Next(x, first + i, tau);
        out[static_cast<std::size_t>(i * taus + tau)] = x.norm();
      }
    }
  });
}

// SampleFrozenNorms through ctx.split (checks/trial_split.h), range key `label`.
std::vector<double> SplitFrozenNorms(const CheckContext& ctx, const char* label,
                                     const FrozenInstance& instance, std::uint64_t seed,
                                     std::int64_t count, int taus) {
  BOUNDCHECK_ASSERT(count >= 0 && taus >= 1, "SampleFrozenNorms: bad sizes");
  const sim::BlockMap map(*ctx.problem, instance.A_bar, instance.B_bar, seed);
  return SampleTrials(ctx.split, label, count, taus,
                      [&](std::int64_t first, std::int64_t last, double* out) {
                        FillFrozenNorms(map, instance, taus, ctx.threads, first, last, out);
                      });
}

}  // namespace

std::vector<double> SampleFrozenNorms(const Problem& problem, const FrozenInstance& instance,
                                      std::uint64_t seed, std::int64_t count, int taus,
                                      int threads) {
  BOUNDCHECK_ASSERT(count >= 0 && taus >= 1, "SampleFrozenNorms: bad sizes");
  const sim::BlockMap map(problem, instance.A_bar, instance.B_bar, seed);
  std::vector<double> out(static_cast<std::size_t>(count * taus));
  FillFrozenNorms(map, instance, taus, threads, 0, count, out.data());
  return out;
}

// ---------------------------------------------------------------------------
// The checks
// ---------------------------------------------------------------------------

CheckResult CheckDriftConditions(const CheckContext& ctx) {
  const char* title = "Drift conditions E[e^{|Z_1|} | z] <= lambda e^{|z|} off K, <= beta on K";
  CheckResult r;
  DriftModel model;
  if (!BeginDriftCheck(ctx, kDriftConditionsLabel, title, r, model)) return r;
  const double factor = r.perturb_factor;
  const std::vector<FrozenInstance> instances = DriftInstances(ctx, model);
  const std::int64_t N = ScaledCount(kDriftSamples, ctx.size_scale, kMinDriftSamples);
  const int G = static_cast<int>(instances.size());
  RequireSampleMemory(kDriftConditionsLabel, N, 1, 3, ctx.size_scale);  // norms, y, a copy
  std::vector<Piece> pieces;
  std::vector<std::string> lines;
  for (int k = 0; k < G; ++k) {
    const FrozenInstance& inst = instances[static_cast<std::size_t>(k)];
    const std::vector<double> norms = SplitFrozenNorms(
        ctx, kDriftConditionsLabel, inst,
        StreamSeed(ctx.seed, kDriftConditionsLabel, static_cast<std::uint64_t>(k)), N, 1);
    const double shift = inst.on_K ? 0.0 : inst.z.norm();
    std::vector<double> y(norms.size());
    for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::exp(norms[i] - shift);
    double bound = kInf;
    if (std::isfinite(model.drift.M_Wbar)) {
      bound = factor * (inst.on_K ? bounds::Beta(model.drift, inst.eps)
                                  : bounds::Lambda(model.drift, inst.eps));
    }
    const Eigen::MatrixXd gbar = DeadbeatGain(inst.A_bar, inst.B_bar, model.kappa);
    const double log_v = LogSecondMomentBound(model, gbar, inst.z, 1, shift);
    const Eigen::VectorXd c = DeterministicPart(model, gbar, inst.z);
    pieces.push_back(EvaluatePiece(inst.name, y, bound, log_v, ctx.alpha, G));
    lines.push_back(fmt::format(
        "{}\n    z = {}, |z| = {:.6g}, |g z|/D = {:.6g}, |c(z)| = {:.6g}, |c| - |z| = {:.6g} "
        "(-D/||R^+|| = {:.6g}), ||Abar - A|| = {:.3g}, ||Bbar - B|| = {:.3g}; Y = e^{{|Z_1| - {}}}",
        PieceLine(pieces.back()), Describe(inst.z), inst.z.norm(),
        (model.g * inst.z).norm() / model.D, c.norm(), c.norm() - inst.z.norm(),
        -model.D / model.drift.norm_R_pinv, SpectralNorm(inst.A_bar - model.A),
        SpectralNorm(inst.B_bar - model.B), inst.on_K ? "0" : "|z|"));
  }
  CombinePieces(r, pieces, ctx.alpha);
  const bool finite_noise = std::isfinite(model.drift.M_Wbar);
  std::string notes = fmt::format(
      "{} instances x {} one-block samples (sim::BlockMap, frozen estimate); {}; lambda(eps) = "
      "{:.6g}, beta(eps) = {:.6g} at the first eps; p_fail: Bonferroni over the {} instances, "
      "p_pass: the largest (intersection-union); off-K bounds in units of e^{{|z|}}",
      G, N, model.eps_note, finite_noise ? bounds::Lambda(model.drift, model.epsilons[0]) : kInf,
      finite_noise ? bounds::Beta(model.drift, model.epsilons[0]) : kInf, G);
  if (factor != 1.0) notes += fmt::format("; bounds multiplied by {:g} (--perturb)", factor);
  for (const std::string& line : lines) notes += "\n" + line;
  r.notes = notes;
  return r;
}

CheckResult CheckMultiStepDriftBound(const CheckContext& ctx) {
  const char* title =
      "E[e^{|Z_tau|} | z] <= lambda^tau e^{|z|} + beta sum_k lambda^{tau-1-k} (frozen estimate)";
  CheckResult r;
  DriftModel model;
  if (!BeginDriftCheck(ctx, kMultiStepDriftLabel, title, r, model)) return r;
  const double factor = r.perturb_factor;
  // Three of the drift instances at the first eps: z just outside K, far, and 0.
  // DriftInstances lists, at the first eps: just outside, t = 10, t = 100, on K, z = 0.
  const std::vector<FrozenInstance> all = DriftInstances(ctx, model);
  BOUNDCHECK_ASSERT(all.size() >= 5 && all[4].z.norm() == 0.0, "unexpected drift instance order");
  const std::vector<FrozenInstance> instances = {all[0], all[1], all[4]};
  const std::int64_t N = ScaledCount(kMultiStepSamples, ctx.size_scale, kMinMultiStepSamples);
  const int T = kMultiStepHorizon;
  const int G = static_cast<int>(instances.size()) * T;
  RequireSampleMemory(kMultiStepDriftLabel, N, T, 2, ctx.size_scale);
  std::vector<Piece> pieces;
  std::vector<std::string> lines;
  for (std::size_t k = 0; k < instances.size(); ++k) {
    const FrozenInstance& inst = instances[k];
    const std::vector<double> norms = SplitFrozenNorms(
        ctx, kMultiStepDriftLabel, inst, StreamSeed(ctx.seed, kMultiStepDriftLabel, k), N, T);
    const double shift = inst.z.norm();
    const Eigen::MatrixXd gbar = DeadbeatGain(inst.A_bar, inst.B_bar, model.kappa);
    lines.push_back(fmt::format("{}: z = {}, |z| = {:.6g}; Y = e^{{|Z_tau| - |z|}}", inst.name,
                                Describe(inst.z), shift));
    // A --shard K/N run gets its own part's rows only (checks/trial_split.h): N of
    // them in any other run. Reading N rows of a part read past its end (SIGSEGV).
    const std::int64_t rows = static_cast<std::int64_t>(norms.size()) / T;
    for (int tau = 1; tau <= T; ++tau) {
      std::vector<double> y(static_cast<std::size_t>(rows));
      for (std::int64_t i = 0; i < rows; ++i) {
        y[static_cast<std::size_t>(i)] =
            std::exp(norms[static_cast<std::size_t>(i * T + tau - 1)] - shift);
      }
      const double bound =
          std::isfinite(model.drift.M_Wbar)
              ? factor * std::exp(LogMultiStepBound(model, inst.eps, shift, tau, shift))
              : kInf;
      const double log_v = LogSecondMomentBound(model, gbar, inst.z, tau, shift);
      pieces.push_back(EvaluatePiece(fmt::format("instance {}, tau = {}", k, tau), y, bound, log_v,
                                     ctx.alpha, G));
      if (tau == 1 || tau == 2 || tau == 5 || tau == 10 || tau == T) {
        lines.push_back(PieceLine(pieces.back()));
      }
    }
  }
  CombinePieces(r, pieces, ctx.alpha);
  std::string notes = fmt::format(
      "{} instances x tau = 1..{} ({} claims), {} trajectories each (sim::BlockMap chained, frozen "
      "estimate); {}; p_fail: Bonferroni over the {} claims, p_pass: the largest "
      "(intersection-union); bounds in units of e^{{|z|}}",
      instances.size(), T, G, N, model.eps_note, G);
  if (factor != 1.0) notes += fmt::format("; bounds multiplied by {:g} (--perturb)", factor);
  if (!model.variance_bounds)
    notes +=
        "; no multi-step variance bound (||A|| > 1 or non-Gaussian W): cannot PASS beyond tau = 1";
  for (const std::string& line : lines) notes += "\n" + line;
  r.notes = notes;
  return r;
}

void RegisterExpectationChecks() {
  // Both need a plant and the assumptions the table names for their labels (W
  // sub-Gaussian, ||A|| <= 1; bounds/assumptions.h), and split their Monte Carlo
  // trials over shards and ranks (checks/trial_split.h).
  const auto add = [](const char* label, const char* title,
                      CheckResult (*run)(const CheckContext&)) {
    CheckSpec spec{label, title, ClaimKind::kExpectation, run};
    spec.splits_trials = true;
    RegisterCheck(std::move(spec));
  };
  add(kDriftConditionsLabel,
      "Drift conditions E[e^{|Z_1|} | z] <= lambda e^{|z|} off K, <= beta on K",
      CheckDriftConditions);
  add(kMultiStepDriftLabel,
      "E[e^{|Z_tau|} | z] <= lambda^tau e^{|z|} + beta sum_k lambda^{tau-1-k} (frozen estimate)",
      CheckMultiStepDriftBound);
}

}  // namespace boundcheck::checks
