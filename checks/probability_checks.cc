#include "checks/probability_checks.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "bounds/estim_bound_fixed_t.h"
#include "bounds/quantities.h"
#include "bounds/stability.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "checks/sequential.h"
#include "checks/trial_split.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/shell_word.h"
#include "lib/linalg.h"
#include "lib/parallel.h"
#include "lib/sim/simulator.h"
#include "lib/stats.h"
#include "lib/strings.h"

namespace boundcheck::checks {
namespace {

struct Common {
  CheckResult result;
  const Problem* problem = nullptr;
  double factor = 1.0;
  std::uint64_t seed = 0;
  std::vector<std::string> notes;
  // The plant's quantities (computed once per run, ctx.PlantQuantities), the
  // inputs of the bounds built from them, and the claim's own reasons not to apply
  // (CheckResult::not_applicable_because; RunCheck adds the failing required assumptions).
  std::shared_ptr<const bounds::Quantities> quantities;
  PlantInputs in;
  std::vector<std::string> failing;
  // The stopping design the claim ran under and where it stopped (checks/sequential.h).
  ClaimDesign design;
  SequentialRun run;
};

// The start of every check: claim, title, kind, factor, seed, the plant's quantities.
void Begin(const CheckContext& ctx, const char* label, const char* title, Common& c) {
  c.result.claim = label;
  c.result.title = title;
  c.result.kind = ClaimKind::kProbability;
  c.result.alpha = ctx.alpha;
  c.factor = ctx.PerturbFactor(label);
  c.result.perturb_factor = c.factor;
  c.seed = StreamSeed(ctx.seed, label, 0);
  c.problem = ctx.problem;
  BOUNDCHECK_ASSERT(c.problem != nullptr, "a probability claim needs a plant (needs_plant)");
  c.quantities = ctx.PlantQuantities();
  c.in = PlantInputsOf(*c.problem, *c.quantities);
}

// No wall time in the notes: a check's result is a function of its inputs only
// (reports made with --deterministic must not change between runs).
void Finish(Common& c) {
  c.result.notes = Join(c.notes, "\n");
  c.result.not_applicable_because = c.failing;
}

// The frame of every check of this file: Begin, then body(c, plant, its
// quantities, its inputs) when there is a plant, then Finish. The body fills
// c.result and c.notes; it may return early.
template <typename Body>
CheckResult RunProbabilityClaim(const CheckContext& ctx, const char* label, const char* title,
                                Body body) {
  Common c;
  Begin(ctx, label, title, c);
  body(c, *c.problem, *c.quantities, c.in);
  Finish(c);
  return c.result;
}

// The command that replays a violating trial of this plant as it ran: the plant
// file and its --set overrides, every word shell-quoted (lib/shell_word.h), so the
// pasted line runs nothing but boundcheck and replays the same plant.
std::string ReplayCommand(const Problem& problem, std::uint64_t seed, std::int64_t horizon,
                          std::int64_t trials, const char* extra = "") {
  std::string overrides;
  for (const std::string& o : problem.overrides) overrides += " --set " + ShellWord(o);
  return fmt::format(
      "replay a violating trial I: boundcheck simulate {}{} --seed {} --horizon {} "
      "--trials {}{} --replay I --trajectory FILE.csv",
      problem.source_path.empty() ? "PLANT.toml" : ShellWord(problem.source_path), overrides,
      seed, horizon, trials, extra);
}

sim::Options BaseOptions(const CheckContext& ctx, std::uint64_t seed, std::int64_t trials,
                         std::int64_t horizon) {
  sim::Options o;
  o.trials = trials;
  o.horizon = horizon;
  o.seed = seed;
  o.threads = ctx.threads;
  o.progress = ctx.progress;
  return o;
}

std::size_t GridIndex(const std::vector<std::int64_t>& grid, std::int64_t value) {
  const auto it = std::lower_bound(grid.begin(), grid.end(), value);
  BOUNDCHECK_ASSERT(it != grid.end() && *it == value, "grid time missing from the simulation");
  return static_cast<std::size_t>(it - grid.begin());
}

// The per-tau family from a simulation's tau grid (tau >= 1).
template <typename BoundFn>
std::vector<TauClaim> TauFamily(const sim::Result& r, BoundFn bound_at) {
  std::vector<TauClaim> family;
  for (std::size_t g = 0; g < r.tau_grid.size(); ++g) {
    if (r.tau_grid[g] < 1) continue;
    TauClaim c;
    c.tau = r.tau_grid[g];
    const auto s = r.SubsampledNormAt(g);
    c.statistic.assign(s.begin(), s.end());
    c.bound = bound_at(static_cast<double>(c.tau));
    family.push_back(std::move(c));
  }
  return family;
}

std::string FamilyNote(std::size_t G) {
  return fmt::format(
      "per-tau claim (each fixed tau, ERRATA F14) on a grid of G = {} block times tau >= 1 "
      "(tau = 0 is trivial): FAIL via Bonferroni, p_fail = min(1, G min_tau p_fail(tau)); PASS "
      "only if every tau passes (intersection-union), p_pass = max_tau p_pass(tau); the "
      "reported row is the tau with the smallest slack, its interval one-sided at alpha/G",
      G);
}

// Evaluates the per-tau family into c.result; the notes gathered so far come
// first in the result's notes, then EvaluateTauFamily's own.
void EvaluateFamily(const CheckContext& ctx, Common& c, const std::vector<TauClaim>& family,
                    double claimed_delta, ViolationRule rule) {
  c.result.notes = Join(c.notes, "\n");
  c.notes.clear();
  EvaluateTauFamily(c.result, family, claimed_delta, ctx.alpha, rule);
  c.notes.push_back(c.result.notes);
}


// ---------------------------------------------------------------------------
// The stopping design (checks/sequential.h): batches, the e-processes, the record
// ---------------------------------------------------------------------------

// The taus >= 1 of the tau grid of a simulation to horizon H (the members of a per-tau
// family), as sim::Simulate builds it (lib/sim/simulator.h, Options::block_times).
std::vector<std::int64_t> FamilyTaus(std::int64_t horizon, int kappa) {
  std::vector<std::int64_t> taus;
  for (std::int64_t tau : sim::MakeGrid(horizon / kappa, kTauGridPointsPerDecade, {}, "block_times")) {
    if (tau >= 1) taus.push_back(tau);
  }
  return taus;
}

ClaimDesign DesignOf(const CheckContext& ctx, const char* label, double delta, std::int64_t budget,
                     int members) {
  ClaimDesign d;
  d.claim = label;
  d.delta = delta;
  d.budget = budget;
  d.batch_size = ctx.batch_size;
  d.members = std::max(1, members);
  d.alpha = ctx.alpha;
  d.family_size = std::max(1, ctx.family_size);
  d.alpha_stop = ctx.alpha / d.family_size;
  d.stopping = ctx.stopping;
  d.may_stop = ctx.split == nullptr || ctx.split->Decides();
  if (members > 1) {
    d.note = fmt::format(
        "a family of G = {} taus: PASS needs every tau (max of the anytime p_pass), FAIL "
        "one (Bonferroni, G x the smallest anytime p_fail); planned as its deciding tau with "
        "every other tau at rate 0",
        members);
  }
  return d;
}

// Counts one batch's violations of each member: false when a bound is undefined (NaN).
using BatchCounter = std::function<bool(const sim::Result& batch, std::vector<std::int64_t>&)>;

// Runs the claim's Monte Carlo `o` (o.trials = the budget) under design d through
// ctx.split: batch by batch in index order until the verdict is decided (anytime), or
// once over the budget (fixed). Returns the trials used, [0, n), as one result;
// c.run and c.result.sequential hold the design's record. The progress callback sees
// the fraction of the budget done.
sim::Result SimulateUnderDesign(const CheckContext& ctx, Common& c, const ClaimDesign& d,
                                const Problem& problem, const sim::Options& o,
                                const BatchCounter& count,
                                const std::vector<std::int64_t>& members_tau = {}) {
  std::vector<sim::Result> batches;
  c.design = d;
  const int ahead = BatchesAhead(d, ctx.threads, ctx.split != nullptr, sim::TrialsPerGroup(problem, o));
  // The options of trials [from, to), whose progress maps onto the budget's [from, to).
  const auto batch_options = [&](std::int64_t from, std::int64_t to) {
    sim::Options b = o;
    b.trials = d.budget;
    if (d.stopping == Stopping::kAnytime) {
      b.trials_from = from;
      b.trials_to = to;
      b.progress = nullptr;
      if (ctx.progress) {
        const double done = static_cast<double>(from), size = static_cast<double>(to - from),
                     total = static_cast<double>(d.budget);
        b.progress = [&ctx, done, size, total](double f) { ctx.progress((done + f * size) / total); };
      }
    }
    return b;
  };
  // With ahead > 1, the current round of batches (RunInBatches asks for them in order):
  // each a result or the error it raised, the next one to hand out at round[next].
  struct Ahead {
    std::optional<sim::Result> result;
    std::exception_ptr error;
  };
  std::vector<Ahead> round;
  std::size_t next = 0;
  c.run = RunInBatches(d, [&](std::int64_t from, std::int64_t to, std::vector<std::int64_t>& v) {
    if (ahead == 1) {
      batches.push_back(SimulateTrials(ctx.split, c.result.claim, problem, batch_options(from, to)));
      return count(batches.back(), v);
    }
    if (next == round.size()) {
      const std::int64_t size = std::min<std::int64_t>(ahead, (d.budget - from + d.batch_size - 1) / d.batch_size);
      const std::int64_t round_to = std::min(d.budget, from + size * d.batch_size);
      round.assign(static_cast<std::size_t>(size), Ahead{});
      next = 0;
      const int each = std::max(1, ctx.threads / static_cast<int>(size));
      ParallelForEach(size, static_cast<int>(size), [&](std::int64_t k) {
        const std::int64_t first = from + k * d.batch_size;
        sim::Options b = batch_options(first, std::min(d.budget, first + d.batch_size));
        b.threads = each;
        // The round's progress is its first batch's, over the whole round: ParallelForEach
        // runs index 0 on this thread, where the callback must run (the Python module
        // takes the GIL and sees Ctrl-C there; an exception from it ends that batch and is
        // raised when the run reaches it).
        b.progress = k == 0 ? batch_options(from, round_to).progress : nullptr;
        try {
          round[static_cast<std::size_t>(k)].result = sim::Simulate(problem, b);
        } catch (...) {
          round[static_cast<std::size_t>(k)].error = std::current_exception();
        }
      });
    }
    Ahead& a = round[next++];
    if (a.error) std::rethrow_exception(a.error);
    batches.push_back(std::move(*a.result));
    return count(batches.back(), v);
  });
  if (ctx.split != nullptr && d.stopping == Stopping::kAnytime) {
    ctx.split->Skip(c.result.claim, BatchesOf(d) - static_cast<std::int64_t>(batches.size()));
  }
  c.result.sequential = SequentialJson(d, c.run, members_tau);
  // A shard run holds its part of each batch only, which do not tile a range: what it
  // evaluates is never reported (merge evaluates the whole), so its first part serves.
  if (batches.size() == 1 || !d.may_stop) return std::move(batches.front());
  return sim::MergeShards(batches);
}

// After the claim's evaluation over the trials used: under the anytime design its
// p-values are the anytime ones at the stop (checks/sequential.h), and the verdict
// follows from them (checks/verdict.h); the notes say where and why it stopped.
void ApplyDesign(const CheckContext& ctx, Common& c) {
  if (!c.run.anytime) return;  // the fixed design: the one-look result, as before
  c.result.p_pass = c.run.anytime->PPass();
  c.result.p_fail = c.run.anytime->PFail();
  SetStatisticalVerdict(c.result, ctx.alpha);
  c.notes.push_back(SequentialNote(c.design, c.run));
}

// A batch counter for a single claim whose statistic of trial i of the batch is
// statistic_of(batch)[i].
template <typename StatisticFn>
BatchCounter SingleCounter(double bound, ViolationRule rule, StatisticFn statistic_of) {
  return [bound, rule, statistic_of](const sim::Result& batch, std::vector<std::int64_t>& v) {
    const std::vector<double> s = statistic_of(batch);
    v.at(0) = std::count_if(s.begin(), s.end(), [&](double x) { return Violates(x, bound, rule); });
    return !std::isnan(bound);
  };
}

// A batch counter for a per-tau family (TauFamily of the batch).
template <typename BoundFn>
BatchCounter FamilyCounter(ViolationRule rule, BoundFn bound_at) {
  return [rule, bound_at](const sim::Result& batch, std::vector<std::int64_t>& v) {
    const std::vector<TauClaim> family = TauFamily(batch, bound_at);
    bool defined = !family.empty();
    for (std::size_t g = 0; g < family.size() && g < v.size(); ++g) {
      const TauClaim& t = family[g];
      v[g] = std::count_if(t.statistic.begin(), t.statistic.end(),
                           [&](double x) { return Violates(x, t.bound, rule); });
      defined = defined && !std::isnan(t.bound);
    }
    return defined;
  };
}

}  // namespace

std::int64_t ScaledTrials(std::int64_t base, double size_scale) {
  return ScaledCount(static_cast<double>(base), size_scale, kMinTrials);
}

PlantInputs PlantInputsOf(const CheckContext& ctx) {
  return PlantInputsOf(*ctx.problem, *ctx.PlantQuantities());
}

// ---------------------------------------------------------------------------
// prop:estim-bound at one fixed T
// ---------------------------------------------------------------------------
CheckResult CheckEstimBound(const CheckContext& ctx) {
  return RunProbabilityClaim(
      ctx, kEstimBoundLabel,
      "P(||thetahat_T - theta_*|| > p(T, delta', x0)) <= 3 delta' at one T (delta' = delta/3)",
      [&](Common& c, const Problem& problem, const bounds::Quantities&, const PlantInputs& in) {
        const double delta = problem.delta;
        const double delta_prime = delta / 3.0;
        const double L = std::log(1.0 / delta_prime);
        std::int64_t T = problem.simulation.horizon;
        double bound = kNaN;
        if (in.estimation_ok) {
          const std::int64_t required = bounds::EstimBoundRequiredT(L, in.estim);
          c.notes.push_back(fmt::format(
              "sample-size condition of prop:estim-bound at delta' = {:.6g}: T >= {} (the "
              "smallest T with T >= (c_T k/p^2)(ln(1/delta') + 2N ln(c_p/p) + ln "
              "det(C_1(T)/delta' Gamma^-1)))",
              delta_prime, required));
          if (required <= kEstimBoundMaxT) {
            T = std::max<std::int64_t>(T, required);
          } else {
            c.failing.push_back(fmt::format(
                "sample-size condition: needs T >= {}, above the simulable cap {}; checked at the "
                "plant's horizon T = {} instead",
                required, kEstimBoundMaxT, T));
          }
          bound = c.factor * bounds::EstimBoundP(static_cast<double>(T), L, in.estim);
        } else {
          c.failing.push_back(in.estimation_reason);
        }
        const ClaimDesign d = *ProbabilityClaimDesign(ctx, kEstimBoundLabel);
        const std::int64_t trials = d.budget;
        sim::Options o = BaseOptions(ctx, c.seed, trials, T);
        o.times = {T};
        o.grid_points_per_decade = 1;
        const auto error_at_T = [T](const sim::Result& r) {
          const auto e = r.EstimationErrorAt(GridIndex(r.t_grid, T));
          return std::vector<double>(e.begin(), e.end());
        };
        const sim::Result r = SimulateUnderDesign(
            ctx, c, d, problem, o, SingleCounter(bound, ViolationRule::kAbove, error_at_T));
        EvaluateProbabilityClaim(c.result, error_at_T(r), bound, d.delta, ctx.alpha,
                                 ViolationRule::kAbove);
        ApplyDesign(ctx, c);
        c.notes.insert(
            c.notes.begin(),
            fmt::format("statistic ||thetahat_T - theta_*|| (spectral norm) at T = {}, "
                        "Algorithm 1 from x0; bound p(T, delta', x0) = {:.6g} x factor {} "
                        "(eqn:prop-estim-bound-all-time-12; ERRATA E4: sigma^2 = the "
                        "sub-Gaussian proxy, where the proof writes lambda_min(Sigma_W)); "
                        "claimed failure probability 3 delta' = {:.6g}",
                        T, c.factor > 0 ? bound / c.factor : kNaN, c.factor, 3.0 * delta_prime));
        c.notes.push_back(ReplayCommand(problem, c.seed, T, trials));
      });
}

// ---------------------------------------------------------------------------
// prop:estim-bound-all-time
// ---------------------------------------------------------------------------
CheckResult CheckEstimBoundAllTime(const CheckContext& ctx) {
  return RunProbabilityClaim(
      ctx, kEstimBoundAllTimeLabel,
      "P(||thetahat_T - theta_*|| <= e(T, delta, x0) for all T >= T_0(delta, x0)) >= 1 - delta",
      [&](Common& c, const Problem& problem, const bounds::Quantities&, const PlantInputs& in) {
        const double delta = problem.delta;
        c.result.delta = delta;
        c.result.bound = c.factor;
        if (!in.estimation_ok) {
          c.failing.push_back(in.estimation_reason);
          c.notes.push_back("nothing simulated");
          return;
        }
        const bounds::ExactCount t0c =
            bounds::T0Count(bounds::FailureProbability::FromDelta(delta), in.estim);
        const double T0d = t0c.approx;
        c.notes.push_back(fmt::format(
            "statistic S = max over T in [T_0, H] of ||thetahat_T - theta_*|| / e(T, delta, x0), "
            "bound = factor {} (the claim: S <= 1); T_0(delta = {}, x0) = {:.0f}, e(T_0) = {:.6g}",
            c.factor, delta, T0d,
            t0c.fits_uint64 && T0d < 9e15 ? bounds::E(T0d, delta, in.estim) : kNaN));
        if (!t0c.fits_uint64 || T0d > static_cast<double>(kAllTimeMaxHorizon)) {
          c.result.verdict = Verdict::kInconclusive;
          c.notes.push_back(fmt::format(
              "T_0 = {:.6g} exceeds the simulable horizon cap {}: no T >= T_0 can be observed; "
              "nothing checked (INCONCLUSIVE)",
              T0d, kAllTimeMaxHorizon));
          return;
        }
        const std::int64_t T0 = static_cast<std::int64_t>(t0c.value);
        const std::int64_t H = std::min<std::int64_t>(2 * T0, kAllTimeMaxHorizon);
        const ClaimDesign d = *ProbabilityClaimDesign(ctx, kEstimBoundAllTimeLabel);
        const std::int64_t trials = d.budget;
        const bounds::EstimBoundTerms terms(in.estim);
        const double log_inv_delta = std::log(1.0 / delta);
        const auto e_of = [terms, log_inv_delta](double T) {
          return terms.AllTimeE(T, log_inv_delta);
        };
        const double factor = c.factor;
        sim::Options o = BaseOptions(ctx, c.seed, trials, H);
        o.bounds.push_back(sim::BoundCurve::FromFunction(
            "e(T, delta, x0)", sim::BoundQuantity::kEstimationError, T0,
            [e_of, factor](std::int64_t t) { return factor * e_of(static_cast<double>(t)); }));
        for (int k = 0; k < kAllTimeGridTimes; ++k) {
          o.times.push_back(T0 + (H - T0) * k / (kAllTimeGridTimes - 1));
        }
        o.grid_points_per_decade = 1;
        // Grid lower bound on S (exact solves at the grid times), made exact with
        // respect to the threshold by the every-step curve.
        const auto statistic_of = [T0, e_of, factor](const sim::Result& r) {
          const std::int64_t N = r.count();
          std::vector<double> S(static_cast<std::size_t>(N), 0.0);
          for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
            if (r.t_grid[g] < T0) continue;
            const double e = e_of(static_cast<double>(r.t_grid[g]));
            const auto err = r.EstimationErrorAt(g);
            for (std::int64_t i = 0; i < N; ++i) {
              const double v = err[static_cast<std::size_t>(i)] / e;
              S[static_cast<std::size_t>(i)] =
                  std::isnan(v) ? kInf : std::max(S[static_cast<std::size_t>(i)], v);
            }
          }
          const sim::ViolationRecord& vr = r.violations.at(0);
          for (std::int64_t i = 0; i < N; ++i) {
            double& s = S[static_cast<std::size_t>(i)];
            if (vr.first_violation[static_cast<std::size_t>(i)] >= 0) {
              s = std::max(s, std::nextafter(factor, kInf));
            } else {
              s = std::min(s, factor);
            }
          }
          return S;
        };
        const sim::Result r = SimulateUnderDesign(
            ctx, c, d, problem, o, SingleCounter(factor, ViolationRule::kAbove, statistic_of));
        const sim::ViolationRecord& vr = r.violations.at(0);
        EvaluateProbabilityClaim(c.result, statistic_of(r), factor, delta, ctx.alpha,
                                 ViolationRule::kAbove);
        ApplyDesign(ctx, c);
        std::int64_t first = -1;
        for (std::int64_t t : vr.first_violation) {
          if (t >= 0 && (first < 0 || t < first)) first = t;
        }
        c.notes.push_back(fmt::format(
            "Algorithm 1 from x0, horizon H = {} = min(2 T_0, {}): the bound curve factor x e(T) "
            "is "
            "checked at EVERY step T in [T_0, H] (exact 'for all T >= T_0' within the horizon; "
            "beyond "
            "H nothing is observed); S itself is evaluated exactly at {} grid times in [T_0, H] (a "
            "lower bound on the every-step maximum, raised just above the bound in trials whose "
            "every-step check failed), so observed and slack are grid values{}",
            H, kAllTimeMaxHorizon, kAllTimeGridTimes,
            first >= 0 ? fmt::format("; earliest violation at T = {}", first) : std::string()));
        c.notes.push_back(ReplayCommand(problem, c.seed, H, trials));
      });
}

// ---------------------------------------------------------------------------
// prop:stability-random-varying-param with a frozen estimate
// ---------------------------------------------------------------------------
CheckResult CheckStabilityVaryingParam(const CheckContext& ctx) {
  return RunProbabilityClaim(
      ctx, kStabilityVaryingParamLabel,
      "frozen thetabar on the h-ball boundary: P(|Xbar_tau| >= ln(1/gamma) + ln(e^|x0| "
      "lambda(h)^tau + beta(h) sum lambda(h)^k)) <= gamma",
      [&](Common& c, const Problem& problem, const bounds::Quantities& q, const PlantInputs& in) {
        const double gamma = problem.delta;
        const int n = problem.n(), m = problem.m();
        Eigen::MatrixXd A_bar = problem.A0, B_bar = problem.B0;
        double h = kNaN, log_lambda = kNaN, log_beta = kNaN;
        if (in.drift_ok) {
          h = EpsilonOf(EpsilonRule::kTheoremElseHalfMq, q, problem)->value;
          log_lambda = bounds::LogLambda(in.drift, h);
          log_beta = bounds::LogBeta(in.drift, h);
          // The most damaging of kFrozenDirections seeded directions on the sphere of
          // radius h around theta_* = [A, B] (spectral norm of the n x (n+m) matrix).
          PhiloxRng rng(StreamSeed(ctx.seed, kStabilityVaryingParamLabel, 1));
          const Eigen::MatrixXd g_star = DeadbeatGain(problem.A, problem.B, problem.kappa);
          double worst = -1.0;
          for (int d = 0; d < kFrozenDirections; ++d) {
            Eigen::MatrixXd delta_theta(n, n + m);
            for (Eigen::Index k = 0; k < delta_theta.size(); ++k) delta_theta(k) = rng.Normal();
            delta_theta *= h / SpectralNorm(delta_theta);
            const Eigen::MatrixXd Ab = problem.A + delta_theta.leftCols(n);
            const Eigen::MatrixXd Bb = problem.B + delta_theta.rightCols(m);
            const double dg = SpectralNorm(DeadbeatGain(Ab, Bb, problem.kappa) - g_star);
            if (dg > worst) {
              worst = dg;
              A_bar = Ab;
              B_bar = Bb;
            }
          }
          c.notes.push_back(fmt::format(
              "frozen thetabar = theta_* + Delta, ||Delta|| = h = {:.6g} ({}; m_q = {:.6g}), the "
              "most "
              "damaging of {} seeded directions (||g(thetabar) - g(theta_*)|| = {:.4g}); tau_0 = "
              "0, "
              "Xbar_0 = x0, so E e^|Xbar_0| = e^|x0| and P(thetabar leaves the ball) = 0; "
              "lambda(h) = {:.6g}{}, beta(h) = {:.6g}; gamma = delta = {}",
              h,
              q.epsilon ? "the plant's epsilon"
                        : "m_q/2 (no epsilon: assump:large-sat-level fails)",
              in.drift.m_q, kFrozenDirections, worst, std::exp(log_lambda),
              log_lambda < 0 ? " < 1" : " >= 1 (the bound grows with tau; still a valid claim)",
              std::exp(log_beta), gamma));
          c.notes.push_back(fmt::format(
              "Abar = {}, Bbar = {} (row-major)",
              fmt::join(
                  std::vector<double>(A_bar.transpose().data(), A_bar.transpose().data() + n * n),
                  ", "),
              fmt::join(
                  std::vector<double>(B_bar.transpose().data(), B_bar.transpose().data() + n * m),
                  ", ")));
        } else {
          c.failing.push_back(in.drift_reason);
        }
        const ClaimDesign d = *ProbabilityClaimDesign(ctx, kStabilityVaryingParamLabel);
        const std::int64_t trials = d.budget;
        const std::int64_t H = problem.simulation.horizon;
        sim::Options o = BaseOptions(ctx, c.seed, trials, H);
        o.mode = sim::Mode::kFrozenEstimate;
        o.frozen_A = A_bar;
        o.frozen_B = B_bar;
        o.estimation_error = false;
        o.grid_points_per_decade = kTauGridPointsPerDecade;
        const double factor = c.factor;
        const double log_inv_gamma = std::log(1.0 / gamma);
        const double norm_x0 = problem.x0.norm();
        const bool drift_ok = in.drift_ok;
        const auto bound_at = [=](double tau) {
          return drift_ok ? factor * bounds::FrozenStabilityBound(tau, log_inv_gamma, norm_x0,
                                                                  log_lambda, log_beta)
                          : kNaN;
        };
        const sim::Result r =
            SimulateUnderDesign(ctx, c, d, problem, o, FamilyCounter(ViolationRule::kAtOrAbove, bound_at),
                                FamilyTaus(H, problem.kappa));
        const auto family = TauFamily(r, bound_at);
        c.notes.push_back(FamilyNote(family.size()));
        c.notes.push_back(
            "replay: sim::ReplayTrial with mode kFrozenEstimate, frozen_A/B = Abar/Bbar above, "
            "seed " +
            std::to_string(c.seed) + ", horizon " + std::to_string(H) +
            " (`simulate --frozen` freezes (A0, B0) instead)");
        EvaluateFamily(ctx, c, family, gamma, ViolationRule::kAtOrAbove);
        ApplyDesign(ctx, c);
      });
}

// ---------------------------------------------------------------------------
// The three per-tau claims on Algorithm 1 with learning
// ---------------------------------------------------------------------------
namespace {

// Simulates Algorithm 1 from x0 on the plant's [simulation] sizes and evaluates
// the per-tau family with bound_at (already perturbed; NaN when undefined). The
// claim does not apply where the bound is not `defined`.
// `after` (when set) sees the evaluated family and may add notes.
template <typename BoundFn>
void RunAlgorithm1Family(
    const CheckContext& ctx, Common& c, bool defined, double claimed_delta, ViolationRule rule,
    BoundFn bound_at,
    const std::function<void(Common&, const std::vector<TauClaim>&)>& after = {}) {
  if (!defined) c.result.applicable = false;
  const Problem& problem = *c.problem;
  const ClaimDesign d = *ProbabilityClaimDesign(ctx, c.result.claim);
  BOUNDCHECK_ASSERT(d.delta == claimed_delta, "the design's delta is the claim's");
  const std::int64_t trials = d.budget;
  const std::int64_t H = problem.simulation.horizon;
  sim::Options o = BaseOptions(ctx, c.seed, trials, H);
  o.estimation_error = false;
  o.grid_points_per_decade = kTauGridPointsPerDecade;
  const sim::Result r = SimulateUnderDesign(ctx, c, d, problem, o, FamilyCounter(rule, bound_at),
                                            FamilyTaus(H, problem.kappa));
  const auto family = TauFamily(r, bound_at);
  c.notes.push_back(FamilyNote(family.size()));
  c.notes.push_back(ReplayCommand(problem, c.seed, H, trials));
  EvaluateFamily(ctx, c, family, claimed_delta, rule);
  if (after) after(c, family);
  ApplyDesign(ctx, c);
}

// Where theorem:stability-bound-all-epsilon says something: the family's block times at
// or past the first informative one (StabilityBoundParts::InformativeTime, the bound
// within 1 of its limit), with the ratio of the bound to the simulated (1 - delta)-quantile
// at each (the slack of check.h), or why there are none within the horizon.
std::string InformativeRegimeNote(const bounds::StabilityBoundParts& parts,
                                  const std::vector<TauClaim>& family, double delta,
                                  std::int64_t horizon, int kappa) {
  const double tau_inf = parts.InformativeTime();
  std::vector<std::string> rows;
  double worst = kInf;
  for (const TauClaim& t : family) {
    if (static_cast<double>(t.tau) < tau_inf) continue;
    const double quantile = stats::EmpiricalQuantileLower(t.statistic, 1.0 - delta);
    const double ratio = Slack(t.bound, quantile);
    worst = std::min(worst, ratio);
    rows.push_back(fmt::format("tau = {}: bound {:.6g}, (1-delta)-quantile {:.6g}, ratio {:.4g}",
                               t.tau, t.bound, quantile, ratio));
  }
  const std::string head = fmt::format(
      "informative regime: the bound is within 1 of its limit {:.6g} from tau_inf = {:.6g} "
      "(StabilityBoundParts::InformativeTime)",
      parts.Limit(), tau_inf);
  if (rows.empty()) {
    return fmt::format(
        "{}; none of the {} block times is past it (the last is {}): the theorem is checked "
        "only where its bound is vacuous (a horizon of >= {:.6g} steps reaches it)",
        head, family.size(), horizon / kappa, std::ceil(tau_inf) * kappa);
  }
  return fmt::format("{}; {} block times past it, bound / (1-delta)-quantile >= {:.4g}: {}", head,
                     rows.size(), worst, Join(rows, "; "));
}

// The plant's epsilon, with "no admissible epsilon" among the failing
// assumptions when it has none; nullopt also when the drift or estimation
// inputs are undefined (the theorems' bounds need all three).
std::optional<double> TheoremEpsilon(Common& c) {
  const std::optional<ClaimEpsilon> eps =
      EpsilonOf(EpsilonRule::kTheorem, *c.quantities, *c.problem);
  if (!eps) c.failing.push_back("no admissible epsilon");
  if (!eps || !c.in.drift_ok || !c.in.estimation_ok) return std::nullopt;
  return eps->value;
}

}  // namespace

CheckResult CheckStabilityAllEpsilon(const CheckContext& ctx) {
  return RunProbabilityClaim(
      ctx, kStabilityAllEpsilonLabel,
      "P(|Xbar_tau| >= ln(2/delta) + ln(K(eps, delta/2, x0) lambda^tau + beta/(1-lambda))) "
      "<= delta, per tau",
      [&](Common& c, const Problem& problem, const bounds::Quantities&, const PlantInputs& in) {
        const double delta = problem.delta;
        std::optional<bounds::StabilityBoundParts> parts;
        if (const auto eps = TheoremEpsilon(c)) {
          parts = bounds::TheoremBoundParts(*eps, bounds::FailureProbability::FromDelta(delta),
                                            problem.kappa, in.drift, in.estim);
          c.notes.push_back(fmt::format(
              "bound eqn:cor-stability-bound-all-epsilon-main-bound at eps = {:.6g}: tau_0'(eps, "
              "delta/2, x0) = {:.6g}, ln K = {:.6g}, lambda = {:.6g}, limit ln(2/delta) + ln N3 = "
              "{:.6g} (ERRATA E6); x factor {}",
              *eps, parts->tau0_prime.approx, parts->log_K, std::exp(parts->log_lambda),
              parts->Limit(), c.factor));
        }
        const double factor = c.factor;
        RunAlgorithm1Family(
            ctx, c, parts.has_value(), delta, ViolationRule::kAtOrAbove,
            [&](double tau) { return parts ? factor * parts->At(tau) : kNaN; },
            [&](Common& cc, const std::vector<TauClaim>& family) {
              if (parts) {
                cc.notes.push_back(InformativeRegimeNote(*parts, family, delta,
                                                         problem.simulation.horizon,
                                                         problem.kappa));
              }
            });
      });
}

CheckResult CheckSimplifiedBound(const CheckContext& ctx) {
  return RunProbabilityClaim(
      ctx, kSimplifiedBoundLabel,
      "P(|Xbar_tau| > ln(N2 (2/delta)^N1 lambda^tau + N3) + ln(2/delta)) <= delta, per tau",
      [&](Common& c, const Problem& problem, const bounds::Quantities&, const PlantInputs& in) {
        std::optional<bounds::SimplifiedBoundConstants> sb;
        if (const auto eps = TheoremEpsilon(c)) {
          sb = bounds::SimplifiedBound(*eps, problem.kappa, in.drift, in.estim,
                                       bounds::ErrataForm::kCorrected);
          c.notes.push_back(fmt::format(
              "bound eqn:theorem-simplified-bound with corrected constants (ERRATA E5, F2, F3) at "
              "eps = {:.6g}: N1 = {:.6g}, ln N2 = {:.6g}, lambda = {:.6g}, ln N3 = {:.6g}; x "
              "factor {}",
              *eps, sb->N1, sb->log_N2, std::exp(sb->log_lambda), sb->log_N3, c.factor));
        }
        const double factor = c.factor;
        const auto fp = bounds::FailureProbability::FromDelta(problem.delta);
        RunAlgorithm1Family(ctx, c, sb.has_value(), problem.delta, ViolationRule::kAbove,
                            [&](double tau) { return sb ? factor * sb->LogBound(tau, fp) : kNaN; });
      });
}

CheckResult CheckCombinedMainResult(const CheckContext& ctx) {
  return RunProbabilityClaim(
      ctx, kCombinedMainResultLabel,
      "P(|Xbar_tau| >= ln(1/gamma) + |x0| + tau (||R_*|| D + M_Vbar + M_Wbar)) <= gamma, "
      "gamma = delta/2, per tau",
      [&](Common& c, const Problem& problem, const bounds::Quantities& q, const PlantInputs& in) {
        const double gamma = problem.delta / 2.0;
        const double growth = q.norm_R * problem.D() + q.M_Vbar + q.M_Wbar;
        const bool defined = std::isfinite(growth) && q.norm_R > 0.0;
        if (!defined) {
          c.failing.push_back(
              fmt::format("||R_*|| D + M_Vbar + M_Wbar = {} is not finite", growth));
        }
        c.notes.push_back(fmt::format(
            "the Markov step the theorems share (from eqn:theorem-stability-final-5): needs ||A|| "
            "<= 1, bounded controls and finite M_Vbar, M_Wbar only (not assump:large-sat-level or "
            "assump:bmsb); growth ||R_*|| D + M_Vbar + M_Wbar = {:.6g} per block; gamma = delta/2 "
            "= {}; x factor {}",
            growth, gamma, c.factor));
        const double factor = c.factor;
        const double base = std::log(1.0 / gamma) + problem.x0.norm();
        RunAlgorithm1Family(ctx, c, true, gamma, ViolationRule::kAtOrAbove, [&](double tau) {
          return defined ? factor * (base + tau * growth) : kNaN;
        });
      });
}

std::optional<ClaimDesign> ProbabilityClaimDesign(const CheckContext& ctx, std::string_view label) {
  if (ctx.problem == nullptr) return std::nullopt;
  const Problem& p = *ctx.problem;
  const double delta = p.delta;
  const std::int64_t plant_trials = ScaledTrials(p.simulation.trials, ctx.size_scale);
  const int taus = static_cast<int>(FamilyTaus(p.simulation.horizon, p.kappa).size());
  // The claimed failure probability, the budget and the members of each claim.
  if (label == kEstimBoundLabel) {  // 3 delta' = delta
    return DesignOf(ctx, kEstimBoundLabel, 3.0 * (delta / 3.0),
                    ScaledTrials(kEstimBoundTrials, ctx.size_scale), 1);
  }
  if (label == kEstimBoundAllTimeLabel) {
    return DesignOf(ctx, kEstimBoundAllTimeLabel, delta,
                    ScaledTrials(kAllTimeTrials, ctx.size_scale), 1);
  }
  if (label == kStabilityVaryingParamLabel) {  // gamma = delta
    return DesignOf(ctx, kStabilityVaryingParamLabel, delta, plant_trials, taus);
  }
  if (label == kStabilityAllEpsilonLabel) {
    return DesignOf(ctx, kStabilityAllEpsilonLabel, delta, plant_trials, taus);
  }
  if (label == kSimplifiedBoundLabel) {
    return DesignOf(ctx, kSimplifiedBoundLabel, delta, plant_trials, taus);
  }
  if (label == kCombinedMainResultLabel) {  // gamma = delta / 2
    return DesignOf(ctx, kCombinedMainResultLabel, delta / 2.0, plant_trials, taus);
  }
  return std::nullopt;
}

void RegisterProbabilityChecks() {
  // Each needs a plant and the assumptions the table names for its label
  // (bounds/assumptions.h); every range goes through checks/trial_split.h.
  const auto add = [](const char* label, const char* title,
                      CheckResult (*fn)(const CheckContext&)) {
    CheckSpec spec{label, title, ClaimKind::kProbability, fn};
    spec.splits_trials = true;
    RegisterCheck(std::move(spec));
  };
  add(kEstimBoundLabel, "estimation error at one fixed T (prop:estim-bound as applied)",
      CheckEstimBound);
  add(kEstimBoundAllTimeLabel, "estimation error for all T >= T_0 (every step)",
      CheckEstimBoundAllTime);
  add(kStabilityVaryingParamLabel, "stability bound with a frozen estimate on the h-ball boundary",
      CheckStabilityVaryingParam);
  add(kStabilityAllEpsilonLabel, "Theorem 2 stability bound, per tau", CheckStabilityAllEpsilon);
  add(kSimplifiedBoundLabel, "Theorem 1 (simplified) stability bound, per tau",
      CheckSimplifiedBound);
  add(kCombinedMainResultLabel, "worst-case Markov bound shared by the theorems, per tau",
      CheckCombinedMainResult);
}

}  // namespace boundcheck::checks
