#include "checks/bmsb_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "bounds/quantities.h"
#include "checks/adversarial_search.h"
#include "checks/random.h"
#include "checks/registry.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/parallel.h"
#include "lib/require.h"
#include "lib/sim/closed_loop.h"
#include "lib/stats.h"

namespace boundcheck::checks {
namespace {

// Which certificate the certified constants come from ([bmsb] directions): "" for the
// noise directions (the default), else ", propagated directions" (docs/bmsb-certificate.md
// section 13).
std::string DirectionsNote(const Problem& problem) {
  return problem.bmsb.directions == BmsbDirections::kNoise
             ? std::string()
             : fmt::format(", {} directions", ToString(problem.bmsb.directions));
}

constexpr const char* kCertificateTitle =
    "BMSB of Z_t for the closed loop of Algorithm 1 (certified alternative)";
// Bandwidth of the smoothed frequency the local search follows, relative to the
// threshold s: wide enough to give Nelder-Mead a slope over a few samples, narrow
// enough that its minimiser is near the exact one (the exact frequency is what is kept).
constexpr double kSmoothingBandwidth = 0.2;
// Directions y with |y| below this are not normalised (Nelder-Mead strayed to 0).
constexpr double kTinyDirection = 1e-12;
// Nelder-Mead's stopping rule and first step on the directions, and the value it
// is given where the smoothed frequency is not finite (worse than any frequency).
constexpr double kDirectionStepTolerance = 1e-6;
constexpr double kDirectionInitialStep = 0.15;
constexpr double kWorstSmoothFrequency = 2.0;
// The random streams of the check, StreamSeed(ctx.seed, label, index) (docs/checker.md):
// index 0 seeds the simulated histories (trial h is history h), 1 the history times,
// and history h uses 2 + 4h (stage-1 continuations), 3 + 4h (search directions),
// 4 + 4h (stage-2 continuations) and 5 + 4h (their indices I).
constexpr std::uint64_t kHistoryStream = 0;
constexpr std::uint64_t kHistoryTimeStream = 1;
constexpr std::uint64_t kPerHistoryStreams = 4;
std::uint64_t HistoryStream(int h, std::uint64_t part) {
  return 2 + kPerHistoryStreams * static_cast<std::uint64_t>(h) + part;
}

// Empirical small-ball frequency of the columns of Zs and its smoothed version.
struct Frequencies {
  double exact = 0.0;
  double smooth = 0.0;
};
Frequencies FrequencyAt(const Eigen::MatrixXd& Zs, const Eigen::VectorXd& zeta,
                        const Eigen::MatrixXd& Gamma) {
  const double s = std::sqrt(std::max(0.0, zeta.dot(Gamma * zeta)));
  const Eigen::ArrayXd proj = (zeta.transpose() * Zs).transpose().array().abs();
  Frequencies f;
  f.exact = (proj >= s).cast<double>().mean();
  const double h = kSmoothingBandwidth * s;
  f.smooth = (1.0 / (1.0 + (-(proj - s) / h).exp())).mean();
  return f;
}

// Stage 1: the zeta with the smallest exact frequency found for one history.
std::pair<Eigen::VectorXd, double> SearchWorstDirection(const Eigen::MatrixXd& Zs, int k,
                                                        const Eigen::MatrixXd& Gamma,
                                                        const BmsbCheckOptions& options,
                                                        std::uint64_t seed) {
  const Eigen::Index d = Zs.rows();
  struct Candidate {
    Eigen::VectorXd zeta;
    double exact;
  };
  std::vector<Candidate> candidates;
  Eigen::VectorXd best;
  double best_exact = kInf;
  auto consider = [&](Eigen::VectorXd zeta) {
    const double norm = zeta.norm();
    if (!(norm > kTinyDirection) || !std::isfinite(norm)) return Frequencies{kInf, kInf};
    zeta /= norm;
    const Frequencies f = FrequencyAt(Zs, zeta, Gamma);
    if (f.exact < best_exact) {
      best_exact = f.exact;
      best = zeta;
    }
    return f;
  };
  auto add = [&](const Eigen::VectorXd& zeta) {
    const Frequencies f = consider(zeta);
    if (std::isfinite(f.exact)) candidates.push_back({zeta.normalized(), f.exact});
  };
  for (Eigen::Index i = 0; i < d; ++i) add(Eigen::VectorXd::Unit(d, i));
  // Generalised eigenvectors of (E[Z_{j+i} Z_{j+i}^T], Gamma) for each i and for all i.
  const Eigen::Index M = Zs.cols() / k;
  for (int i = 0; i <= k; ++i) {
    Eigen::MatrixXd second = Eigen::MatrixXd::Zero(d, d);
    for (Eigen::Index c = 0; c < M; ++c) {
      for (int ii = 0; ii < k; ++ii) {
        if (i < k && ii != i) continue;
        const auto z = Zs.col(c * k + ii);
        second.noalias() += z * z.transpose();
      }
    }
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> ges(second, Gamma);
    if (ges.info() != Eigen::Success) continue;
    for (Eigen::Index e = 0; e < d; ++e) add(ges.eigenvectors().col(e));
  }
  PhiloxRng rng(seed);
  for (int r = 0; r < options.random_directions; ++r) {
    Eigen::VectorXd y(d);
    for (Eigen::Index i = 0; i < d; ++i) y(i) = rng.Normal();
    add(y);
  }
  // Local search from the best starts.
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.exact < b.exact; });
  const int starts = std::min<int>(options.local_starts, static_cast<int>(candidates.size()));
  std::vector<Eigen::VectorXd> from;
  if (options.local_evaluations >= 2) {
    for (int st = 0; st < starts; ++st) from.push_back(candidates[st].zeta);
  }
  // Nelder-Mead on the smoothed frequency (unbounded: only the direction counts).
  RefineFromStarts([&](const Eigen::VectorXd& zeta) { return consider(zeta).smooth; }, from,
                   {.method = LocalSearchOptions::Method::kNelderMead,
                    .max_evaluations = options.local_evaluations,
                    .xtol_rel = kDirectionStepTolerance,
                    .initial_step = kDirectionInitialStep,
                    .unit_box = false,
                    .maximise = false,
                    .non_finite_value = kWorstSmoothFrequency});
  return {best, best_exact};
}

void Validate(const BmsbCheckOptions& o) {
  constexpr const char* kWho = "RunBmsbCheck";
  RequireAtLeast(kWho, "histories", o.histories, 1);
  RequireAtLeast(kWho, "max_history_time", o.max_history_time, 1);
  RequireAtLeast(kWho, "search_continuations", o.search_continuations, 1);
  RequireAtLeast(kWho, "test_continuations", o.test_continuations, 1);
  RequireAtLeast(kWho, "random_directions", o.random_directions, 0);
  RequireAtLeast(kWho, "local_starts", o.local_starts, 0);
  RequireAtLeast(kWho, "local_evaluations", o.local_evaluations, 0);
}

std::string FormatVector(const Eigen::VectorXd& v) {
  std::string s = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += fmt::format("{}{:.4g}", i ? ", " : "", v(i));
  return s + ")";
}

}  // namespace

BmsbCheckOptions ScaledBmsbCheckOptions(double size_scale) {
  RequireFinitePositive("ScaledBmsbCheckOptions", "size_scale", size_scale);
  BmsbCheckOptions o;
  auto scale = [&](int v) { return static_cast<int>(ScaledCount(v, size_scale, 1)); };
  o.histories = static_cast<int>(ScaledCount(o.histories, std::sqrt(size_scale), 4));
  o.search_continuations = scale(o.search_continuations);
  o.test_continuations = scale(o.test_continuations);
  o.random_directions = scale(o.random_directions);
  o.local_evaluations = scale(o.local_evaluations);
  return o;
}

CheckResult RunBmsbCheck(const CheckContext& ctx, const BmsbCheckOptions& options,
                         BmsbCheckDetail* detail) {
  if (ctx.problem == nullptr) {
    RejectArguments("RunBmsbCheck", "no plant", "assump:bmsb is about a plant's closed loop");
  }
  Validate(options);
  const Problem& problem = *ctx.problem;
  CheckResult result;
  result.claim = options.label;
  result.title = options.label == kBmsbLabel
                     ? "BMSB of Z_t for the closed loop of Algorithm 1"
                     : kCertificateTitle;
  result.kind = ClaimKind::kProbability;
  result.alpha = ctx.alpha;
  const double factor = ctx.PerturbFactor(options.label);
  result.perturb_factor = factor;

  BmsbConstants constants;
  if (options.constants) {
    constants = *options.constants;
  } else {
    const std::shared_ptr<const bounds::Quantities> quantities = ctx.PlantQuantities();
    const bounds::Quantities& q = *quantities;
    if (!q.bmsb_k || !q.Gamma_sb || !q.bmsb_p) {
      result.applicable = false;
      result.verdict = Verdict::kNotApplicable;
      result.notes =
          q.bmsb_source == bounds::BmsbSource::kAbsent
              ? "no BMSB constants for this plant (give them in [bmsb] or set certify = true)"
              : "the plant is not kappa-step reachable: no BMSB constants computed";
      return result;
    }
    constants = {*q.bmsb_k, *q.Gamma_sb, *q.bmsb_p, bounds::ToString(q.bmsb_source)};
    if (q.bmsb_source == bounds::BmsbSource::kCertified) constants.source += DirectionsNote(problem);
  }
  const int n = problem.n(), m = problem.m(), d = n + m, k = constants.k;
  RequireAtLeast("RunBmsbCheck", "k", k, 1, "def:bmsb");
  RequireShape("RunBmsbCheck", "Gamma_sb", constants.Gamma_sb, d, d, "def:bmsb",
               " = (n+m) x (n+m)");
  RequireGreater("RunBmsbCheck", "p", constants.p, 0.0, "def:bmsb");
  const double p_claim = constants.p * factor;
  result.bound = p_claim;
  // Algorithm 1 continued from each history's state (lib/sim/closed_loop.h).
  const sim::ClosedLoop loop(problem);
  const int H = options.histories;
  const double alpha_fail = ctx.alpha / H;

  // Histories: j_0 = 0, the others log-uniform on [1, max_history_time].
  const std::uint64_t history_seed = StreamSeed(ctx.seed, options.label, kHistoryStream);
  PhiloxRng time_rng(StreamSeed(ctx.seed, options.label, kHistoryTimeStream));
  const double log_max = std::log(static_cast<double>(options.max_history_time) + 1.0);

  BmsbCheckDetail det;
  det.constants = constants;
  det.p_claim = p_claim;
  // The history times first, in order (one stream), then the histories in parallel: each
  // is a function of its own seeds, and its pair goes to its own slot, so the result does
  // not depend on the thread count.
  std::vector<std::int64_t> history_time(static_cast<std::size_t>(H), 0);
  for (int h = 1; h < H; ++h) {
    const auto j = static_cast<std::int64_t>(std::floor(std::exp(time_rng.Uniform01() * log_max)));
    history_time[static_cast<std::size_t>(h)] = std::clamp<std::int64_t>(j, 1, options.max_history_time);
  }
  det.pairs.resize(static_cast<std::size_t>(H));
  ParallelForEach(H, ctx.threads, [&](std::int64_t hh) {
    const int h = static_cast<int>(hh);
    const std::int64_t j = history_time[static_cast<std::size_t>(h)];
    const sim::ClosedLoopState start = sim::ClosedLoopStateAt(problem, history_seed, h, j);

    // Stage 1: continuations for the search.
    const std::uint64_t search_seed = StreamSeed(ctx.seed, options.label, HistoryStream(h, 0));
    const int M1 = options.search_continuations;
    Eigen::MatrixXd Zs(d, static_cast<Eigen::Index>(M1) * k);
    for (int c = 0; c < M1; ++c) {
      sim::ClosedLoopState s = start;
      const sim::TrialStream stream(search_seed, c);
      for (int i = 0; i < k; ++i) Zs.col(static_cast<Eigen::Index>(c) * k + i) = loop.Step(s, stream);
    }
    auto [zeta, search_frequency] = SearchWorstDirection(
        Zs, k, constants.Gamma_sb, options, StreamSeed(ctx.seed, options.label, HistoryStream(h, 1)));

    // Stage 2: fresh continuations at (j, zeta), one random index I per continuation.
    const std::uint64_t test_seed = StreamSeed(ctx.seed, options.label, HistoryStream(h, 2));
    PhiloxRng index_rng(StreamSeed(ctx.seed, options.label, HistoryStream(h, 3)));
    const double s_threshold = std::sqrt(std::max(0.0, zeta.dot(constants.Gamma_sb * zeta)));
    const int M2 = options.test_continuations;
    std::int64_t hits = 0;
    for (int c = 0; c < M2; ++c) {
      const int I = static_cast<int>(index_rng.UniformInt(1, k));
      sim::ClosedLoopState s = start;
      const sim::TrialStream stream(test_seed, c);
      Eigen::VectorXd z;
      for (int i = 0; i < I; ++i) z = loop.Step(s, stream);
      if (std::abs(zeta.dot(z)) >= s_threshold) ++hits;
    }
    det.pairs[static_cast<std::size_t>(h)] = {
        .history = h, .j = j, .zeta = zeta, .search_frequency = search_frequency,
        .hits = hits, .trials = M2,
        .lower = stats::ClopperPearsonLower(M2, hits, ctx.alpha),
        .upper = stats::ClopperPearsonUpper(M2, hits, alpha_fail)};
  });

  // Verdict.
  int worst = 0;
  for (int h = 1; h < H; ++h) {
    if (det.pairs[h].hits < det.pairs[worst].hits) worst = h;
  }
  det.worst = worst;
  const BmsbPair& w = det.pairs[worst];
  const std::int64_t M2 = options.test_continuations;
  double min_cdf = 1.0, max_survival = 0.0;
  if (p_claim <= 1.0) {
    for (const BmsbPair& pr : det.pairs) {
      min_cdf = std::min(min_cdf, stats::BinomialCdf(M2, pr.hits, p_claim));
      max_survival = std::max(max_survival, stats::BinomialSurvivalAtLeast(M2, pr.hits, p_claim));
    }
    result.p_fail = std::min(1.0, H * min_cdf);
    result.p_pass = max_survival;
  } else {
    result.p_fail = 0.0;  // no probability is >= p > 1
    result.p_pass = 1.0;
  }
  result.trials = static_cast<std::int64_t>(H) * M2;
  for (const BmsbPair& pr : det.pairs) {
    if (pr.upper < p_claim) {
      ++result.violations;
      if (result.violation_trials.size() < kMaxRecordedViolations) {
        result.violation_trials.push_back(pr.history);
      }
    }
  }
  result.observed = static_cast<double>(w.hits) / static_cast<double>(M2);
  result.interval_lo = w.lower;
  result.interval_hi = w.upper;
  result.slack = p_claim > 0.0 ? result.observed / p_claim : kInf;
  SetStatisticalVerdict(result, ctx.alpha);  // checks/verdict.h
  if (result.verdict == Verdict::kFail) {
    result.violating_point = w.zeta;
    result.violating_point_note = fmt::format(
        "zeta (unit, in R^(n+m)) of the worst pair: history trial {} of seed {} at j = {}",
        w.history, history_seed, w.j);
  }
  result.notes = fmt::format(
      "(k = {}, p = {:.6g} {}{}); {} histories j in [0, {}], {} search continuations each "
      "(stage 1, search), {} fresh continuations per selected (j, zeta) (stage 2, test, one "
      "uniform index i per continuation: exact binomial); FAIL: Clopper-Pearson upper at "
      "alpha/{} (Bonferroni over the pairs) < p; PASS: every lower at alpha > p "
      "(intersection-union). Worst pair: j = {}, zeta = {}, stage-1 frequency {:.4g}, stage-2 "
      "{} / {} = {:.4g} in [{:.4g}, {:.4g}]",
      k, p_claim, constants.source, factor != 1.0 ? fmt::format(", x {} perturbed", factor) : "",
      H, options.max_history_time, options.search_continuations, M2, H, w.j,
      FormatVector(w.zeta), w.search_frequency, w.hits, M2, result.observed, w.lower, w.upper);
  if (detail != nullptr) *detail = std::move(det);
  return result;
}

void RegisterBmsbChecks() {
  // Both need a plant (RunCheck writes the result without one).
  RegisterCheck({kBmsbLabel, "BMSB of Z_t for the closed loop of Algorithm 1 (def:bmsb)",
                 ClaimKind::kProbability, [](const CheckContext& ctx) {
                   return RunBmsbCheck(ctx, ScaledBmsbCheckOptions(ctx.size_scale));
                 }});
  RegisterCheck({kBmsbCertificateLabel,
                 "BMSB of Z_t with the certified constants, for a plant whose constants are "
                 "given by hand (docs/bmsb-certificate.md)",
                 ClaimKind::kProbability, [](const CheckContext& ctx) {
                   const auto not_applicable = [](std::string why) {
                     return NotApplicableResult(kBmsbCertificateLabel, kCertificateTitle,
                                                ClaimKind::kProbability, std::move(why));
                   };
                   const std::shared_ptr<const bounds::Quantities> quantities =
                       ctx.PlantQuantities();
                   const bounds::Quantities& q = *quantities;
                   if (q.bmsb_source == bounds::BmsbSource::kCertified) {
                     return not_applicable(
                         "the plant uses the certificate itself ([bmsb] certify = true): "
                         "assump:bmsb tests it");
                   }
                   if (!q.bmsb_certified || !q.bmsb_certified->bmsb_selection) {
                     return not_applicable(q.bmsb_certificate_refused.empty()
                                               ? "no certified alternative for this plant"
                                               : "no certified alternative: " +
                                                     q.bmsb_certificate_refused);
                   }
                   const bounds::Quantities& a = *q.bmsb_certified;
                   BmsbCheckOptions options = ScaledBmsbCheckOptions(ctx.size_scale);
                   options.constants =
                       BmsbConstants{*a.bmsb_k, *a.Gamma_sb, *a.bmsb_p,
                                     "certified alternative" + DirectionsNote(*ctx.problem)};
                   options.label = kBmsbCertificateLabel;
                   return RunBmsbCheck(ctx, options);
                 }});
}

}  // namespace boundcheck::checks
