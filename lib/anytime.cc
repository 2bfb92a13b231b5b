#include "lib/anytime.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <boost/math/distributions/binomial.hpp>
#include <fmt/format.h>

#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/numerics.h"
#include "lib/require.h"

namespace boundcheck::stats {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

// The PASS grid: J = 10 points, q_0 = 0 with weight 1/2, q_j = delta j / J with weight
// 1 / (2 (J - 1)) each (docs/checker.md, "Anytime-valid probability checks").
constexpr int kPassGrid = 10;

// The verdict rule of checks/verdict.h (PassDecided / FailDecided), written here once
// more because lib/ is below checks/: PASS iff p_pass <= alpha, FAIL iff p_fail < alpha
// (a tie goes to the claim). tests/lib/anytime_test.cc checks the two agree.
bool PassRule(double p_pass, double alpha) { return p_pass <= alpha; }
bool FailRule(double p_fail, double alpha) { return p_fail < alpha; }

// The anytime p-value min(1, 1 / E) of a running maximum log E (-inf before any batch).
double PValueOfLogE(double log_e) { return std::min(1.0, std::exp(-log_e)); }

void RequireDelta(const char* function, double delta) {
  RequireInInterval(function, "delta", delta, {0.0, 1.0, true, true});
}

void RequireAlphaStop(const char* function, double alpha_stop) {
  RequireInInterval(function, "alpha_stop", alpha_stop, {0.0, 0.5, true, true});
}

void RequireCounts(const char* function, std::int64_t n, std::int64_t k) {
  RequireAtLeast(function, "n", n, 0);
  RequireInRange(function, "k", k, 0, n);
}

// The FAIL grid's multipliers c = 3/2, 2, 3, 4, 6, 8, 12, 16, ... (c_{2i} = 3 2^(i-1),
// c_{2i+1} = 2^(i+1)) kept while c delta < 1. The comparison is exact: fma(c, delta, -1)
// is c delta - 1 rounded once, so its sign is the sign of the exact product minus 1 (a
// rounded product c delta could round up to 1 when the exact one is below it). Empty
// when delta >= 2/3.
std::vector<double> FailMultipliers(double delta) {
  std::vector<double> c;
  double even = 1.5, odd = 2.0;  // c_{2i}, c_{2i+1}: both double each step (exact)
  while (true) {
    if (!(std::fma(even, delta, -1.0) < 0.0)) break;
    c.push_back(even);
    if (!(std::fma(odd, delta, -1.0) < 0.0)) break;
    c.push_back(odd);
    even *= 2.0;
    odd *= 2.0;
  }
  return c;
}

// One term of a mixture: log w + k log(x / delta) + (n - k) log((1 - x) / (1 - delta)),
// from log(x / delta) and log((1 - x) / (1 - delta)) computed without cancellation.
double LogTerm(double log_weight, double log_ratio_hit, double log_ratio_miss, std::int64_t n,
               std::int64_t k) {
  double value = log_weight;
  if (k > 0) value += static_cast<double>(k) * log_ratio_hit;
  if (n > k) value += static_cast<double>(n - k) * log_ratio_miss;
  return value;
}

constexpr auto kStopReasonNames =
    MakeEnumNames<StopReason>({{StopReason::kNone, "none"},
                               {StopReason::kPass, "pass"},
                               {StopReason::kFail, "fail"},
                               {StopReason::kBudget, "budget"},
                               {StopReason::kNotApplicable, "not-applicable"}});

// The decision of section 3 from one member's running maxima of log E (G members in
// the claim: the FAIL p-value is Bonferroni'd, the PASS one is this member's).
StopReason DecisionOf(double p_pass, double p_fail, double alpha_stop) {
  if (PassRule(p_pass, alpha_stop)) return StopReason::kPass;
  if (FailRule(p_fail, alpha_stop)) return StopReason::kFail;
  return StopReason::kNone;
}

double BonferroniPFail(int members, double p_fail_min) {
  return std::min(1.0, static_cast<double>(members) * p_fail_min);
}

// The stopping regions at a batch boundary with n trials so far: PASS iff
// k <= pass_max, else FAIL iff k >= fail_min (section 3's decision from one member's
// E at (n, k), PASS first). E_pass falls and E_fail rises with k (each term's
// log ratio changes by |log(x / delta) - log((1 - x) / (1 - delta))| >= log(10/9) per
// violation, far above rounding), so each region is an interval found by bisection.
struct Regions {
  std::int64_t pass_max = -1;  // -1: no k passes
  std::int64_t fail_min = 0;   // n + 1: no k fails
};
Regions RegionsAt(const AnytimeDesign& design, std::int64_t n) {
  auto passes = [&](std::int64_t k) {
    return PassRule(PValueOfLogE(LogEPass(design.delta, n, k)), design.alpha_stop);
  };
  auto fails = [&](std::int64_t k) {
    return FailRule(BonferroniPFail(design.members, PValueOfLogE(LogEFail(design.delta, n, k))),
                    design.alpha_stop);
  };
  Regions r;
  // pass_max: the last k in [-1, n] that passes (passes(-1) taken true).
  std::int64_t yes = -1, no = n + 1;
  while (no - yes > 1) {
    const std::int64_t mid = yes + (no - yes) / 2;
    (passes(mid) ? yes : no) = mid;
  }
  r.pass_max = yes;
  // fail_min: the first k in [pass_max + 1, n + 1] that fails (fails(n + 1) taken true).
  std::int64_t before = r.pass_max, first = n + 1;
  while (first - before > 1) {
    const std::int64_t mid = before + (first - before) / 2;
    (fails(mid) ? first : before) = mid;
  }
  r.fail_min = first;
  return r;
}

}  // namespace

// E_pass(n, k) = sum_j w_j (q_j/delta)^k ((1 - q_j)/(1 - delta))^(n - k). With
// q_j = delta j / J: log(q_j / delta) = log(j / J), and
// (1 - q_j)/(1 - delta) = 1 + delta (J - j) / (J (1 - delta)), a log1p without the
// cancellation of log1p(-q_j) - log1p(-delta). The q_0 = 0 term is (1 - delta)^-n at
// k = 0 (0^0 = 1) and 0 otherwise.
double LogEPass(double delta, std::int64_t n, std::int64_t k) {
  RequireDelta("LogEPass", delta);
  RequireCounts("LogEPass", n, k);
  double log_e = kNegInf;
  if (k == 0) log_e = LogTerm(std::log(0.5), 0.0, -std::log1p(-delta), n, 0);
  const double log_w = -std::log(2.0 * (kPassGrid - 1));
  for (int j = 1; j < kPassGrid; ++j) {
    const double log_hit = std::log(static_cast<double>(j) / kPassGrid);
    const double log_miss =
        std::log1p(delta * static_cast<double>(kPassGrid - j) / (kPassGrid * (1.0 - delta)));
    log_e = LogSumExp(log_e, LogTerm(log_w, log_hit, log_miss, n, k));
  }
  return log_e;
}

// E_fail(n, k) = (1/L) sum_j (r_j/delta)^k ((1 - r_j)/(1 - delta))^(n - k), r_j = c_j delta:
// log(r_j / delta) = log c_j exactly, (1 - r_j)/(1 - delta) = 1 - (c_j - 1) delta / (1 - delta).
// The single r = (1 + delta)/2 (delta >= 2/3): r / delta = (1 + delta) / (2 delta) and
// (1 - r)/(1 - delta) = 1/2.
double LogEFail(double delta, std::int64_t n, std::int64_t k) {
  RequireDelta("LogEFail", delta);
  RequireCounts("LogEFail", n, k);
  const std::vector<double> c = FailMultipliers(delta);
  if (c.empty()) {
    return LogTerm(0.0, std::log((1.0 + delta) / (2.0 * delta)), std::log(0.5), n, k);
  }
  const double log_w = -std::log(static_cast<double>(c.size()));
  double log_e = kNegInf;
  for (const double cj : c) {
    const double log_miss = std::log1p(-(cj - 1.0) * delta / (1.0 - delta));
    log_e = LogSumExp(log_e, LogTerm(log_w, std::log(cj), log_miss, n, k));
  }
  return log_e;
}

std::vector<double> FailAlternatives(double delta) {
  RequireDelta("FailAlternatives", delta);
  std::vector<double> r = FailMultipliers(delta);
  if (r.empty()) return {(1.0 + delta) / 2.0};
  for (double& x : r) x *= delta;
  return r;
}

std::vector<double> PassAlternatives(double delta) {
  RequireDelta("PassAlternatives", delta);
  std::vector<double> q(kPassGrid);
  for (int j = 0; j < kPassGrid; ++j) q[j] = delta * j / kPassGrid;
  return q;
}

const char* ToString(StopReason reason) { return kStopReasonNames.Name(reason); }

AnytimeClaim::AnytimeClaim(double delta, int members, double alpha_stop)
    : delta_(delta), members_(members), alpha_stop_(alpha_stop) {
  RequireDelta("AnytimeClaim", delta);
  RequireAtLeast("AnytimeClaim", "members", members, 1);
  RequireAlphaStop("AnytimeClaim", alpha_stop);
  k_.assign(members, 0);
  max_log_e_pass_.assign(members, kNegInf);
  max_log_e_fail_.assign(members, kNegInf);
  violations_per_batch_.resize(members);
}

void AnytimeClaim::AddBatch(std::int64_t trials, std::span<const std::int64_t> violations) {
  constexpr const char* kWhere = "AnytimeClaim::AddBatch";
  RequireAtLeast(kWhere, "trials", trials, 1);
  if (violations.size() != static_cast<std::size_t>(members_)) {
    RejectArguments(kWhere, fmt::format("violations has {} entries, but must have {} (one per "
                                        "member)",
                                        violations.size(), members_));
  }
  for (int g = 0; g < members_; ++g) {
    RequireInRange(kWhere, fmt::format("violations[{}]", g), violations[g], 0, trials);
  }
  n_ += trials;
  trials_per_batch_.push_back(trials);
  for (int g = 0; g < members_; ++g) {
    k_[g] += violations[g];
    violations_per_batch_[g].push_back(violations[g]);
    max_log_e_pass_[g] = std::max(max_log_e_pass_[g], LogEPass(delta_, n_, k_[g]));
    max_log_e_fail_[g] = std::max(max_log_e_fail_[g], LogEFail(delta_, n_, k_[g]));
  }
}

// The member deciding p_pass has the smallest running max of E_pass (the largest p),
// the one deciding p_fail the largest running max of E_fail; ties: the first.
double AnytimeClaim::LogOfEPass() const {
  if (batches() == 0) return 0.0;
  return *std::min_element(max_log_e_pass_.begin(), max_log_e_pass_.end());
}

double AnytimeClaim::LogOfEFail() const {
  if (batches() == 0) return 0.0;
  return *std::max_element(max_log_e_fail_.begin(), max_log_e_fail_.end());
}

double AnytimeClaim::PPass() const { return PValueOfLogE(LogOfEPass()); }

double AnytimeClaim::PFail() const { return BonferroniPFail(members_, PValueOfLogE(LogOfEFail())); }

double AnytimeClaim::EPass() const { return std::exp(LogOfEPass()); }

double AnytimeClaim::EFail() const { return std::exp(LogOfEFail()); }

StopReason AnytimeClaim::Decision() const { return DecisionOf(PPass(), PFail(), alpha_stop_); }

// The planner. Among the paths that have not stopped before batch b, every earlier
// p-value was above alpha_stop, so the running maximum of E decides at b exactly when
// E at b itself does (p = min(1, 1/E) is monotone, also in rounding): the decision at
// a batch boundary is a function of (n_b, k) alone, the same function AnytimeClaim
// applies (tests/lib/anytime_test.cc enumerates every path of small designs against
// it, and checks the regions are intervals). The alive paths' law of k is carried on a
// window [lo, lo + size), convolved with the batch's binomial increments, and cut by
// the PASS set {k <= pass_max(n)} below and the FAIL set {k >= fail_min(n)} above.
//
// A family of G members is planned as its deciding member with every other member at
// rate 0 (k = 0 throughout): their PASS p-values are the smallest possible (E_pass is
// decreasing in k) and their FAIL p-values 1 (E_fail(n, 0) < 1), so the claim passes
// iff the deciding member does and fails iff G p_fail < alpha_stop.
OperatingPoint PlanAt(const AnytimeDesign& design, double rate) {
  constexpr const char* kWhere = "PlanAt";
  RequireDelta(kWhere, design.delta);
  RequireAlphaStop(kWhere, design.alpha_stop);
  RequireAtLeast(kWhere, "batch_size", design.batch_size, 1);
  RequireAtLeast(kWhere, "budget", design.budget, 1);
  RequireAtLeast(kWhere, "members", design.members, 1);
  RequireInInterval(kWhere, "rate", rate, {0.0, 1.0});

  // Binomial(m, rate) probabilities of 0..m, normalised to sum 1 so that the three
  // probabilities of the operating point sum to 1 up to the rounding of the sums.
  auto pmf_of = [rate](std::int64_t m) {
    std::vector<double> pmf(m + 1, 0.0);
    if (rate == 0.0) {
      pmf[0] = 1.0;
    } else if (rate == 1.0) {
      pmf[m] = 1.0;
    } else {
      const boost::math::binomial_distribution<double> bin(static_cast<double>(m), rate);
      double sum = 0.0;
      for (std::int64_t j = 0; j <= m; ++j)
        sum += pmf[j] = boost::math::pdf(bin, static_cast<double>(j));
      for (double& x : pmf) x /= sum;
    }
    return pmf;
  };
  const std::vector<double> pmf_full = pmf_of(std::min(design.batch_size, design.budget));
  std::vector<double> pmf_last;

  OperatingPoint out;
  out.rate = rate;
  out.trials_q90 = -1;
  // The 90th percentile: the smallest n_b with P(trials used <= n_b) >= 0.9, with a
  // relative slack of 1e-12 for the rounding of the accumulated probabilities.
  constexpr double kQuantile = 0.9, kQuantileSlack = 1e-12;
  double stopped = 0.0;

  std::int64_t lo = 0;             // the window's first k
  std::vector<double> alive{1.0};  // P(alive, k = lo + i)
  std::vector<double> next;
  std::int64_t n = 0;
  while (n < design.budget) {
    const std::int64_t m = std::min(design.batch_size, design.budget - n);
    const std::vector<double>* pmf = &pmf_full;
    if (m + 1 != static_cast<std::int64_t>(pmf_full.size())) {
      if (pmf_last.empty()) pmf_last = pmf_of(m);
      pmf = &pmf_last;
    }
    n += m;
    next.assign(alive.size() + m, 0.0);
    for (std::size_t i = 0; i < alive.size(); ++i) {
      const double a = alive[i];
      if (a == 0.0) continue;
      for (std::int64_t j = 0; j <= m; ++j) next[i + j] += a * (*pmf)[j];
    }
    const Regions regions = RegionsAt(design, n);
    double stopped_here = 0.0;
    for (std::size_t i = 0; i < next.size(); ++i) {
      if (next[i] == 0.0) continue;
      const std::int64_t k = lo + static_cast<std::int64_t>(i);
      if (k <= regions.pass_max) {
        out.p_pass += next[i];
      } else if (k >= regions.fail_min) {
        out.p_fail += next[i];
      } else {
        continue;
      }
      stopped_here += next[i];
      next[i] = 0.0;
    }
    out.expected_trials += stopped_here * static_cast<double>(n);
    stopped += stopped_here;
    if (out.trials_q90 < 0 && stopped >= kQuantile * (1.0 - kQuantileSlack)) out.trials_q90 = n;
    // Trim the window to its nonzero part.
    std::size_t first = 0, last = next.size();
    while (first < last && next[first] == 0.0) ++first;
    while (last > first && next[last - 1] == 0.0) --last;
    lo += static_cast<std::int64_t>(first);
    alive.assign(next.begin() + static_cast<std::ptrdiff_t>(first),
                 next.begin() + static_cast<std::ptrdiff_t>(last));
    if (alive.empty()) break;
  }
  for (const double a : alive) out.p_inconclusive += a;
  out.expected_trials += out.p_inconclusive * static_cast<double>(design.budget);
  if (out.trials_q90 < 0) out.trials_q90 = design.budget;
  return out;
}

}  // namespace boundcheck::stats
