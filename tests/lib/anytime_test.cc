#include "lib/anytime.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include <boost/math/distributions/binomial.hpp>

#include "lib/errors.h"
#include "lib/stats.h"

namespace boundcheck::stats {
namespace anytime_test {
namespace {

// log-sum-exp against a direct sum of ~10 terms in double: a few ulps of the largest,
// relative; near log E = 0, where a relative tolerance means nothing, 1e-11 absolute.
constexpr double kSumTol = 1e-13;
constexpr double kLogMargin = 1e-11;
// The planner's three probabilities sum to 1 up to the rounding of its sums
// (docs/checker.md, "Anytime-valid probability checks").
constexpr double kMassTol = 1e-12;
// The planner against the enumeration of every path (the same decisions, sums in
// another order).
constexpr double kEnumerationTol = 1e-13;

// E_pass and E_fail summed directly (pow, no logs), from the grids as docs/checker.md
// writes them.
double DirectEPass(double delta, std::int64_t n, std::int64_t k) {
  double e = k == 0 ? 0.5 * std::pow(1.0 - delta, -static_cast<double>(n)) : 0.0;
  for (int j = 1; j <= 9; ++j) {
    const double q = delta * j / 10.0;
    e += (1.0 / 18.0) * std::pow(q / delta, static_cast<double>(k)) *
         std::pow((1.0 - q) / (1.0 - delta), static_cast<double>(n - k));
  }
  return e;
}

double DirectEFail(double delta, std::int64_t n, std::int64_t k) {
  std::vector<double> r;
  for (int i = 0;; ++i) {
    const double even = 3.0 * std::pow(2.0, i - 1), odd = std::pow(2.0, i + 1);
    if (even * delta >= 1.0) break;
    r.push_back(even * delta);
    if (odd * delta >= 1.0) break;
    r.push_back(odd * delta);
  }
  if (r.empty()) r.push_back((1.0 + delta) / 2.0);
  double e = 0.0;
  for (const double x : r) {
    e += std::pow(x / delta, static_cast<double>(k)) *
         std::pow((1.0 - x) / (1.0 - delta), static_cast<double>(n - k)) / r.size();
  }
  return e;
}

double Pmf(std::int64_t m, std::int64_t j, double p) {
  if (p == 0.0) return j == 0 ? 1.0 : 0.0;
  if (p == 1.0) return j == m ? 1.0 : 0.0;
  return boost::math::pdf(boost::math::binomial_distribution<double>(static_cast<double>(m), p),
                          static_cast<double>(j));
}

// A stopping rule that decides from the cumulative counts (n, k) at a batch boundary
// (both rules below do: the anytime one because the running maximum decides when the
// current E does, the Clopper-Pearson peeking rule by definition).
using Rule = std::function<StopReason(std::int64_t n, std::int64_t k)>;

// The operating characteristic of a rule by a plain DP over all k in [0, n] (no window),
// written independently of PlanAt.
struct Characteristic {
  double pass = 0.0, fail = 0.0, inconclusive = 0.0, expected_trials = 0.0;
};
Characteristic CharacteristicOf(const Rule& rule, std::int64_t batch, std::int64_t budget,
                                double p) {
  Characteristic out;
  std::vector<double> alive{1.0};
  std::int64_t n = 0;
  while (n < budget) {
    const std::int64_t m = std::min(batch, budget - n);
    std::vector<double> pmf(m + 1);
    for (std::int64_t j = 0; j <= m; ++j) pmf[j] = Pmf(m, j, p);
    std::vector<double> next(alive.size() + m, 0.0);
    for (std::size_t i = 0; i < alive.size(); ++i) {
      for (std::int64_t j = 0; j <= m; ++j) next[i + j] += alive[i] * pmf[j];
    }
    n += m;
    for (std::size_t k = 0; k < next.size(); ++k) {
      const StopReason r = rule(n, static_cast<std::int64_t>(k));
      if (r == StopReason::kNone) continue;
      (r == StopReason::kPass ? out.pass : out.fail) += next[k];
      out.expected_trials += next[k] * static_cast<double>(n);
      next[k] = 0.0;
    }
    alive = std::move(next);
  }
  for (const double a : alive) out.inconclusive += a;
  out.expected_trials += out.inconclusive * static_cast<double>(budget);
  return out;
}

// The anytime rule of one member, through AnytimeClaim (one batch of n trials with k
// violations has the same E at n as any path reaching (n, k)).
Rule AnytimeRule(double delta, double alpha_stop) {
  return [=](std::int64_t n, std::int64_t k) {
    AnytimeClaim claim(delta, 1, alpha_stop);
    const std::int64_t v[] = {k};
    claim.AddBatch(n, v);
    return claim.Decision();
  };
}

// Clopper-Pearson peeking: at every batch the fixed-n test of lib/stats.h at alpha, as
// if the batch were the planned end (invalid under data-dependent stopping). The
// decisions are remembered per (n, k): the simulation below asks for them often.
Rule PeekingRule(double delta, double alpha) {
  auto memo = std::make_shared<std::map<std::pair<std::int64_t, std::int64_t>, StopReason>>();
  return [=](std::int64_t n, std::int64_t k) {
    const auto [it, fresh] = memo->try_emplace({n, k}, StopReason::kNone);
    if (fresh) {
      switch (TestProbabilityClaim(n, k, delta, alpha).outcome) {
        case TestOutcome::kPass:
          it->second = StopReason::kPass;
          break;
        case TestOutcome::kFail:
          it->second = StopReason::kFail;
          break;
        default:
          break;
      }
    }
    return it->second;
  };
}

TEST_CASE("TheGridsAreTheContractsGrids", "[anytime]") {
  const std::vector<double> q = PassAlternatives(0.05);
  REQUIRE(q.size() == 10);
  CHECK(q[0] == 0.0);
  for (int j = 1; j < 10; ++j) CHECK(q[j] == Approx(0.005 * j).epsilon(1e-15));
  // delta = 0.05: c = 1.5, 2, 3, 4, 6, 8, 12, 16 (r = 0.8 < 1); 24 * 0.05 >= 1.
  const std::vector<double> r = FailAlternatives(0.05);
  const std::vector<double> c = {1.5, 2, 3, 4, 6, 8, 12, 16};
  REQUIRE(r.size() == c.size());
  for (std::size_t j = 0; j < c.size(); ++j) CHECK(r[j] == Approx(c[j] * 0.05).epsilon(1e-15));
  // delta = 0.25: 1.5, 2, 3 (0.75); 4 * 0.25 = 1 is not < 1.
  CHECK(FailAlternatives(0.25).size() == 3);
  // delta = 0.5: 1.5 only; delta >= 2/3: the single r = (1 + delta) / 2.
  CHECK(FailAlternatives(0.5) == std::vector<double>{0.75});
  CHECK(FailAlternatives(0.7) == std::vector<double>{0.85});
  // The double nearest 2/3 is below 2/3: 1.5 delta < 1 exactly (the product rounds to 1),
  // so it keeps 3/2, as exact arithmetic on the same double does (scripts/recheck.py);
  // the next double up does not.
  const double two_thirds = 2.0 / 3.0, above = std::nextafter(two_thirds, 1.0);
  CHECK(FailAlternatives(two_thirds).size() == 1);
  CHECK(FailAlternatives(two_thirds)[0] == Approx(1.0));
  CHECK(std::isfinite(LogEFail(two_thirds, 5, 1)));
  CHECK(FailAlternatives(above) == std::vector<double>{(1.0 + above) / 2.0});
  // Tiny delta: about 2 log2(1 / delta) multipliers, all below 1.
  const std::vector<double> tiny = FailAlternatives(1e-9);
  CHECK(tiny.size() == 59);
  CHECK(tiny.back() < 1.0);
  CHECK(std::is_sorted(tiny.begin(), tiny.end()));
}

TEST_CASE("LogEValuesAgreeWithTheDirectSumsOfTheContract", "[anytime]") {
  for (const double delta : {0.001, 0.05, 0.1, 0.3, 0.5, 0.7, 0.95}) {
    for (const std::int64_t n : {0, 1, 2, 10, 50, 200}) {
      for (std::int64_t k = 0; k <= n; k += std::max<std::int64_t>(1, n / 7)) {
        const double direct_pass = DirectEPass(delta, n, k), direct_fail = DirectEFail(delta, n, k);
        if (direct_pass > 0 && std::isfinite(direct_pass)) {
          CHECK(LogEPass(delta, n, k) ==
                Approx(std::log(direct_pass)).margin(kLogMargin).epsilon(kSumTol));
        }
        if (direct_fail > 0 && std::isfinite(direct_fail)) {
          CHECK(LogEFail(delta, n, k) ==
                Approx(std::log(direct_fail)).margin(kLogMargin).epsilon(kSumTol));
        }
      }
    }
  }
  // Hand values. n = 0: E = 1 (the weights sum to 1).
  CHECK(LogEPass(0.05, 0, 0) == Approx(0.0).margin(1e-15));
  CHECK(LogEFail(0.05, 0, 0) == Approx(0.0).margin(1e-15));
  // k = 0, n = 1, delta = 0.1: 1/2 / 0.9 + (1/18) sum_j (1 - 0.01 j) / 0.9
  //   = 0.5/0.9 + (9 - 0.45) / (18 * 0.9) = 0.555... + 0.52777... = 1.08333...
  CHECK(std::exp(LogEPass(0.1, 1, 0)) == Approx(0.5 / 0.9 + 8.55 / 16.2).epsilon(1e-14));
  // k = n = 1, delta = 0.1: (1/18) sum_j j / 10 = 45 / 180 = 1/4.
  CHECK(std::exp(LogEPass(0.1, 1, 1)) == Approx(0.25).epsilon(1e-14));
  // delta = 0.5, a single r = 0.75: E_fail(n, k) = 1.5^k 0.5^(n - k).
  CHECK(std::exp(LogEFail(0.5, 3, 2)) == Approx(1.5 * 1.5 * 0.5).epsilon(1e-14));
  // delta = 0.8 (r = 0.9): (9/8)^k (1/2)^(n - k).
  CHECK(std::exp(LogEFail(0.8, 2, 1)) == Approx(1.125 * 0.5).epsilon(1e-14));
  // Huge n stays finite in logs: E_pass(10^7, 0) = about (1/2) (1 - delta)^-n.
  CHECK(LogEPass(0.05, 10000000, 0) ==
        Approx(std::log(0.5) - 1e7 * std::log1p(-0.05)).epsilon(1e-12));
}

TEST_CASE("EPassFallsAndEFailRisesWithTheViolations", "[anytime]") {
  for (const double delta : {0.01, 0.1, 0.5, 0.8}) {
    for (const std::int64_t n : {1, 5, 40, 300}) {
      for (std::int64_t k = 0; k < n; ++k) {
        CHECK(LogEPass(delta, n, k + 1) < LogEPass(delta, n, k));
        CHECK(LogEFail(delta, n, k + 1) > LogEFail(delta, n, k));
      }
    }
  }
}

// E[E(n + m, k + X) | n, k] with X ~ Bin(m, p), exactly (a finite sum): <= E(n, k) under
// every p of the null (p >= delta for PASS, p <= delta for FAIL), = at p = delta (each
// term is a likelihood ratio against delta: a martingale there).
TEST_CASE("TheEValuesAreSupermartingalesUnderTheirNulls", "[anytime]") {
  auto next_mean = [](auto log_e, double delta, std::int64_t n, std::int64_t k, std::int64_t m,
                      double p) {
    double mean = 0.0;
    for (std::int64_t j = 0; j <= m; ++j)
      mean += Pmf(m, j, p) * std::exp(log_e(delta, n + m, k + j));
    return mean;
  };
  for (const double delta : {0.05, 0.1, 0.4, 0.75}) {
    for (const std::int64_t n : {0, 3, 20, 100}) {
      for (const std::int64_t k : {std::int64_t{0}, n / 10, n / 3, n}) {
        for (const std::int64_t m : {1, 7, 50}) {
          const double e_pass = std::exp(LogEPass(delta, n, k));
          const double e_fail = std::exp(LogEFail(delta, n, k));
          CHECK(next_mean(LogEPass, delta, n, k, m, delta) == Approx(e_pass).epsilon(1e-12));
          CHECK(next_mean(LogEFail, delta, n, k, m, delta) == Approx(e_fail).epsilon(1e-12));
          for (const double f : {1.2, 2.0}) {
            const double p = std::min(1.0, f * delta);
            CHECK(next_mean(LogEPass, delta, n, k, m, p) <= e_pass * (1 + 1e-12));
          }
          for (const double f : {0.0, 0.5, 0.9}) {
            CHECK(next_mean(LogEFail, delta, n, k, m, f * delta) <= e_fail * (1 + 1e-12));
          }
        }
      }
    }
  }
}

TEST_CASE("StopReasonNames", "[anytime]") {
  CHECK(std::string(ToString(StopReason::kNone)) == "none");
  CHECK(std::string(ToString(StopReason::kPass)) == "pass");
  CHECK(std::string(ToString(StopReason::kFail)) == "fail");
  CHECK(std::string(ToString(StopReason::kBudget)) == "budget");
  CHECK(std::string(ToString(StopReason::kNotApplicable)) == "not-applicable");
}

TEST_CASE("AnAnytimeClaimRunsTheMaximaAndThePValuesOfItsMembers", "[anytime]") {
  AnytimeClaim claim(0.1, 3, 0.01);
  CHECK(claim.PPass() == 1.0);
  CHECK(claim.PFail() == 1.0);
  CHECK(claim.EPass() == 1.0);
  CHECK(claim.EFail() == 1.0);
  CHECK(claim.Decision() == StopReason::kNone);
  const std::int64_t b0[] = {0, 1, 4};
  const std::int64_t b1[] = {0, 0, 0};
  claim.AddBatch(10, b0);
  claim.AddBatch(20, b1);
  CHECK(claim.trials() == 30);
  CHECK(claim.batches() == 2);
  CHECK(claim.trials_per_batch() == std::vector<std::int64_t>{10, 20});
  CHECK(claim.violations_per_batch() ==
        std::vector<std::vector<std::int64_t>>{{0, 0}, {1, 0}, {4, 0}});
  // PASS: the member with the most violations has the smallest E_pass; its running
  // maximum over n = 10 (k = 4) and n = 30 (k = 4).
  const double max_pass_2 = std::max(LogEPass(0.1, 10, 4), LogEPass(0.1, 30, 4));
  CHECK(claim.LogOfEPass() == max_pass_2);
  CHECK(claim.PPass() == std::min(1.0, std::exp(-max_pass_2)));
  // FAIL: member 2's E_fail peaked after the first batch (4 of 10 at delta = 0.1).
  const double max_fail_2 = std::max(LogEFail(0.1, 10, 4), LogEFail(0.1, 30, 4));
  CHECK(max_fail_2 == LogEFail(0.1, 10, 4));
  CHECK(claim.LogOfEFail() == max_fail_2);
  CHECK(claim.PFail() == std::min(1.0, 3.0 * std::exp(-max_fail_2)));
  CHECK(claim.EFail() == Approx(DirectEFail(0.1, 10, 4)).epsilon(1e-13));
  CHECK(claim.alpha_stop() == 0.01);
  CHECK(claim.members() == 3);
  CHECK(claim.delta() == 0.1);
}

TEST_CASE("TheDecisionIsTheVerdictRuleAtAlphaStopTiesIncluded", "[anytime]") {
  // Zero violations: PASS at the first n with p_pass <= alpha_stop.
  AnytimeClaim pass(0.1, 1, 0.05);
  const std::int64_t none[] = {0};
  while (pass.Decision() == StopReason::kNone) pass.AddBatch(1, none);
  CHECK(pass.Decision() == StopReason::kPass);
  CHECK(pass.PPass() <= 0.05);
  // All violations: FAIL.
  AnytimeClaim fail(0.1, 1, 0.05);
  const std::int64_t all[] = {5};
  fail.AddBatch(5, all);
  CHECK(fail.Decision() == StopReason::kFail);
  CHECK(fail.PFail() < 0.05);
  // The tie: alpha_stop equal to the p-value itself (pass: p <= alpha decides; fail:
  // p < alpha does not).
  const double p_pass = pass.PPass();
  AnytimeClaim tie_pass(0.1, 1, p_pass);
  for (std::int64_t i = 0; i < pass.trials(); ++i) tie_pass.AddBatch(1, none);
  CHECK(tie_pass.PPass() == p_pass);
  CHECK(tie_pass.Decision() == StopReason::kPass);
  const double p_fail = fail.PFail();
  AnytimeClaim tie_fail(0.1, 1, p_fail);
  tie_fail.AddBatch(5, all);
  CHECK(tie_fail.PFail() == p_fail);
  CHECK(tie_fail.Decision() == StopReason::kNone);
}

TEST_CASE("ZeroViolationsPassAfterAbout130TrialsAtAlphaOver20", "[anytime]") {
  // delta = 0.05, alpha_stop = 0.05 / 20: the first n with E_pass(n, 0) >= 400. The q_0
  // term alone needs (1/2) 0.95^-n >= 400, n >= ln 800 / -ln 0.95 = 130.3; the other
  // terms bring it to 129. A fixed n needs 0.95^n <= 0.0025: n >= 117 (10 % fewer).
  AnytimeClaim claim(0.05, 1, 0.0025);
  const std::int64_t none[] = {0};
  while (claim.Decision() == StopReason::kNone) claim.AddBatch(1, none);
  CHECK(claim.trials() == 129);
  CHECK(DirectEPass(0.05, 128, 0) < 400.0);
  CHECK(DirectEPass(0.05, 129, 0) >= 400.0);
  std::int64_t fixed_n = 1;
  while (TestProbabilityClaim(fixed_n, 0, 0.05, 0.0025).outcome != TestOutcome::kPass) ++fixed_n;
  CHECK(fixed_n == 117);
  // In batches of 50: the stop at 150 trials, 3 batches.
  const OperatingPoint at_zero =
      PlanAt({.delta = 0.05, .alpha_stop = 0.0025, .batch_size = 50, .budget = 1000}, 0.0);
  CHECK(at_zero.p_pass == 1.0);
  CHECK(at_zero.expected_trials == 150.0);
  CHECK(at_zero.trials_q90 == 150);
}

TEST_CASE("ClaimsRejectArgumentsOutsideTheirDomains", "[anytime]") {
  CHECK_THROWS_WITH(AnytimeClaim(0.0, 1, 0.05), "AnytimeClaim: delta is 0, but must be in (0, 1)");
  CHECK_THROWS_WITH(AnytimeClaim(0.1, 0, 0.05), "AnytimeClaim: members is 0, but must be >= 1");
  CHECK_THROWS_WITH(AnytimeClaim(0.1, 1, 0.5),
                    "AnytimeClaim: alpha_stop is 0.5, but must be in (0, 0.5)");
  CHECK_THROWS_AS(AnytimeClaim(std::nan(""), 1, 0.05), InputError);
  AnytimeClaim claim(0.1, 2, 0.05);
  const std::int64_t one[] = {1};
  const std::int64_t two[] = {1, 3};
  CHECK_THROWS_WITH(claim.AddBatch(2, one),
                    "AnytimeClaim::AddBatch: violations has 1 entries, but must have 2 (one per "
                    "member)");
  CHECK_THROWS_WITH(claim.AddBatch(2, two),
                    "AnytimeClaim::AddBatch: violations[1] is 3, but must be in [0, 2]");
  CHECK_THROWS_WITH(claim.AddBatch(0, two),
                    "AnytimeClaim::AddBatch: trials is 0, but must be >= 1");
  CHECK(claim.batches() == 0);  // nothing was added
  CHECK_THROWS_WITH(LogEPass(0.1, 3, 4), "LogEPass: k is 4, but must be in [0, 3]");
  CHECK_THROWS_WITH(LogEFail(1.0, 3, 1), "LogEFail: delta is 1, but must be in (0, 1)");
  CHECK_THROWS_WITH(LogEFail(0.5, -1, 0), "LogEFail: n is -1, but must be >= 0");
  CHECK_THROWS_WITH(PlanAt({}, 1.5), "PlanAt: rate is 1.5, but must be in [0, 1]");
  CHECK_THROWS_WITH(PlanAt({.batch_size = 0}, 0.1), "PlanAt: batch_size is 0, but must be >= 1");
  CHECK_THROWS_WITH(PlanAt({.budget = 0}, 0.1), "PlanAt: budget is 0, but must be >= 1");
  CHECK_THROWS_WITH(PlanAt({.members = 0}, 0.1), "PlanAt: members is 0, but must be >= 1");
  CHECK_THROWS_WITH(PlanAt({.alpha_stop = 0.0}, 0.1),
                    "PlanAt: alpha_stop is 0, but must be in (0, 0.5)");
}

// Every path of Bernoulli outcomes of a tiny design through AnytimeClaim (the members
// other than the first always at 0 violations, as the planner models a family), its
// probability summed by the outcome: the planner's operating characteristic.
OperatingPoint EnumeratedPoint(const AnytimeDesign& d, double p) {
  OperatingPoint out;
  out.rate = p;
  const int N = static_cast<int>(d.budget);
  std::vector<std::pair<std::int64_t, double>> stops;  // (trials used, probability)
  for (std::uint32_t bits = 0; bits < (1u << N); ++bits) {
    double prob = 1.0;
    for (int t = 0; t < N; ++t) prob *= (bits >> t & 1u) ? p : 1.0 - p;
    AnytimeClaim claim(d.delta, d.members, d.alpha_stop);
    StopReason reason = StopReason::kBudget;
    for (std::int64_t from = 0; from < N; from += d.batch_size) {
      const std::int64_t to = std::min<std::int64_t>(N, from + d.batch_size);
      std::vector<std::int64_t> v(d.members, 0);
      for (std::int64_t t = from; t < to; ++t) v[0] += (bits >> t) & 1u;
      claim.AddBatch(to - from, v);
      if (claim.Decision() != StopReason::kNone) {
        reason = claim.Decision();
        break;
      }
    }
    (reason == StopReason::kPass   ? out.p_pass
     : reason == StopReason::kFail ? out.p_fail
                                   : out.p_inconclusive) += prob;
    out.expected_trials += prob * static_cast<double>(claim.trials());
    stops.emplace_back(claim.trials(), prob);
  }
  std::sort(stops.begin(), stops.end());
  double cum = 0.0;
  for (const auto& [trials, prob] : stops) {
    cum += prob;
    if (cum >= 0.9 * (1 - 1e-12)) {
      out.trials_q90 = trials;
      break;
    }
  }
  return out;
}

TEST_CASE("ThePlannerIsTheEnumerationOfEveryPathOnTinyDesigns", "[anytime]") {
  // delta = 0.3, alpha_stop = 0.45: both PASS (E_pass >= 2.2 after 4-6 clean trials)
  // and FAIL (2 of 2 give E_fail = 5.08) are reachable within 6 trials.
  const std::vector<AnytimeDesign> designs = {
      {.delta = 0.3, .alpha_stop = 0.45, .batch_size = 2, .budget = 6},
      {.delta = 0.3, .alpha_stop = 0.45, .batch_size = 3, .budget = 7},  // a short last batch
      {.delta = 0.3, .alpha_stop = 0.45, .batch_size = 1, .budget = 9},
      {.delta = 0.3, .alpha_stop = 0.3, .batch_size = 2, .budget = 8, .members = 2},
      {.delta = 0.7, .alpha_stop = 0.4, .batch_size = 2, .budget = 6},  // the single r
  };
  for (const AnytimeDesign& d : designs) {
    bool some_pass = false, some_fail = false;
    for (const double p : {0.0, 0.1, 0.3, 0.5, 0.9, 1.0}) {
      const OperatingPoint planned = PlanAt(d, p);
      const OperatingPoint enumerated = EnumeratedPoint(d, p);
      INFO("delta " << d.delta << " budget " << d.budget << " batch " << d.batch_size << " members "
                    << d.members << " p " << p);
      CHECK(planned.rate == p);
      CHECK(planned.p_pass == Approx(enumerated.p_pass).margin(kEnumerationTol));
      CHECK(planned.p_fail == Approx(enumerated.p_fail).margin(kEnumerationTol));
      CHECK(planned.p_inconclusive == Approx(enumerated.p_inconclusive).margin(kEnumerationTol));
      CHECK(planned.expected_trials == Approx(enumerated.expected_trials).epsilon(1e-13));
      CHECK(planned.trials_q90 == enumerated.trials_q90);
      CHECK(planned.p_pass + planned.p_fail + planned.p_inconclusive ==
            Approx(1.0).margin(kMassTol));
      some_pass = some_pass || planned.p_pass > 0.01;
      some_fail = some_fail || planned.p_fail > 0.01;
    }
    CHECK(some_pass);
    CHECK(some_fail);
  }
}

// The regions of section 3 at a batch boundary: PASS = {k <= k_pass(n)}, FAIL =
// {k >= k_fail(n)}, nothing between.
TEST_CASE("ThePassAndFailRegionsAreMonotoneInTheViolations", "[anytime]") {
  for (const double delta : {0.01, 0.05, 0.1, 0.5}) {
    const Rule rule = AnytimeRule(delta, 0.0025);
    for (std::int64_t n = 50; n <= 2000; n += 50) {
      int phase = 0;  // 0: PASS, 1: none, 2: FAIL
      for (std::int64_t k = 0; k <= n; ++k) {
        const StopReason r = rule(n, k);
        const int here = r == StopReason::kPass ? 0 : r == StopReason::kNone ? 1 : 2;
        CHECK(here >= phase);
        phase = std::max(phase, here);
      }
    }
  }
}

TEST_CASE("ThePlannerIsAPlainDpOverEveryKAndItsMassSumsToOne", "[anytime]") {
  for (const double delta : {0.05, 0.1}) {
    const AnytimeDesign d{.delta = delta, .alpha_stop = 0.0025, .batch_size = 50, .budget = 1000};
    for (const double f : {0.0, 0.1, 0.5, 1.0, 1.5, 2.0, 3.0}) {
      const OperatingPoint planned = PlanAt(d, f * delta);
      const Characteristic plain =
          CharacteristicOf(AnytimeRule(delta, 0.0025), 50, 1000, f * delta);
      CHECK(planned.p_pass == Approx(plain.pass).margin(1e-12));
      CHECK(planned.p_fail == Approx(plain.fail).margin(1e-12));
      CHECK(planned.p_inconclusive == Approx(plain.inconclusive).margin(1e-12));
      CHECK(planned.expected_trials == Approx(plain.expected_trials).epsilon(1e-12));
      CHECK(planned.p_pass + planned.p_fail + planned.p_inconclusive ==
            Approx(1.0).margin(kMassTol));
      CHECK(planned.trials_q90 % 50 == 0);
      CHECK(planned.trials_q90 >= 50);
      CHECK(planned.trials_q90 <= 1000);
    }
  }
}

// Issue 28 item 6, exactly. delta = 0.1, alpha = 0.05, batches of 10 up to 500 trials (50
// looks): the anytime rule's false PASS (PASS at p = delta, where "p >= delta" holds)
// and false FAIL (FAIL at p <= delta) stay below alpha at the data-dependent stop; the
// same harness with Clopper-Pearson peeking exceeds alpha by a factor of 3-4 (its
// negative control), and the one-look Clopper-Pearson design does not.
constexpr double kDelta = 0.1, kAlpha = 0.05;
constexpr std::int64_t kBatch = 10, kBudget = 500;

TEST_CASE("FalsePassAndFalseFailStayBelowAlphaAtADataDependentStopExactly", "[anytime]") {
  const AnytimeDesign d{
      .delta = kDelta, .alpha_stop = kAlpha, .batch_size = kBatch, .budget = kBudget};
  // False PASS at and above delta, false FAIL at and below it.
  for (const double p : {0.1, 0.105, 0.12}) CHECK(PlanAt(d, p).p_pass <= kAlpha);
  for (const double p : {0.0, 0.05, 0.095, 0.1}) CHECK(PlanAt(d, p).p_fail <= kAlpha);
  // Looking after every trial (500 looks) keeps it too.
  const AnytimeDesign every{
      .delta = kDelta, .alpha_stop = kAlpha, .batch_size = 1, .budget = kBudget};
  CHECK(PlanAt(every, kDelta).p_pass <= kAlpha);
  CHECK(PlanAt(every, kDelta).p_fail <= kAlpha);
  CHECK(PlanAt(every, 0.095).p_fail <= kAlpha);
  // The planner's rates are the plain DP's of the same rule.
  const Characteristic anytime =
      CharacteristicOf(AnytimeRule(kDelta, kAlpha), kBatch, kBudget, kDelta);
  CHECK(PlanAt(d, kDelta).p_pass == Approx(anytime.pass).margin(1e-12));
  // The negative control: Clopper-Pearson peeking at the same 50 looks.
  const Rule peeking = PeekingRule(kDelta, kAlpha);
  const Characteristic peek_at = CharacteristicOf(peeking, kBatch, kBudget, kDelta);
  const Characteristic peek_below = CharacteristicOf(peeking, kBatch, kBudget, 0.095);
  CHECK(peek_at.pass > 3 * kAlpha);     // 0.193
  CHECK(peek_below.fail > 2 * kAlpha);  // 0.141
  // One look at the budget is the fixed design, valid: P(PASS at delta) <= alpha.
  CHECK(CharacteristicOf(peeking, kBudget, kBudget, kDelta).pass <= kAlpha);
  CHECK(CharacteristicOf(peeking, kBudget, kBudget, 0.095).fail <= kAlpha);
}

// The same by simulation, seeded: 2000 runs at p = delta and 2000 at p = 0.095, each
// rule stopping at its first decisive batch on the same trials. A correct rule fails
// this with probability <= 0.001 (never, for the fixed seed); peeking cannot pass it.
TEST_CASE("SimulatedRunsStopWithFewerErrorsThanAlphaAndPeekingDoesNot", "[anytime]") {
  constexpr int kRuns = 2000;
  constexpr double kConfidence = 0.001;
  std::mt19937_64 engine(20261225);
  auto uniform = [&engine] { return (static_cast<double>(engine() >> 11) + 0.5) * 0x1.0p-53; };
  const Rule peeking = PeekingRule(kDelta, kAlpha);
  // The stop of a rule on one sequence of trials.
  auto run = [](const std::vector<int>& trials,
                const std::function<StopReason(std::int64_t, std::int64_t)>& rule) {
    std::int64_t n = 0, k = 0;
    while (n < kBudget) {
      for (std::int64_t t = 0; t < kBatch; ++t) k += trials[n + t];
      n += kBatch;
      const StopReason r = rule(n, k);
      if (r != StopReason::kNone) return r;
    }
    return StopReason::kBudget;
  };
  for (const double p : {kDelta, 0.095}) {
    const StopReason error = p == kDelta ? StopReason::kPass : StopReason::kFail;
    std::int64_t anytime_errors = 0, peeking_errors = 0;
    std::vector<int> trials(kBudget);
    for (int r = 0; r < kRuns; ++r) {
      for (int& t : trials) t = uniform() < p ? 1 : 0;
      // The anytime rule through AnytimeClaim itself, batch by batch.
      AnytimeClaim claim(kDelta, 1, kAlpha);
      StopReason reason = StopReason::kBudget;
      for (std::int64_t from = 0; from < kBudget && reason == StopReason::kBudget; from += kBatch) {
        std::int64_t v[] = {0};
        for (std::int64_t t = from; t < from + kBatch; ++t) v[0] += trials[t];
        claim.AddBatch(kBatch, v);
        if (claim.Decision() != StopReason::kNone) reason = claim.Decision();
      }
      anytime_errors += reason == error;
      peeking_errors += run(trials, peeking) == error;
    }
    INFO("p " << p << ": anytime errors " << anytime_errors << ", peeking errors " << peeking_errors
              << " of " << kRuns);
    // The anytime rule: the observed rate is consistent with <= alpha, and with the
    // planner's exact rate.
    CHECK(ClopperPearsonLower(kRuns, anytime_errors, kConfidence) <= kAlpha);
    const OperatingPoint exact =
        PlanAt({.delta = kDelta, .alpha_stop = kAlpha, .batch_size = kBatch, .budget = kBudget}, p);
    const double exact_error = p == kDelta ? exact.p_pass : exact.p_fail;
    CHECK(ClopperPearsonLower(kRuns, anytime_errors, kConfidence / 2) <= exact_error);
    CHECK(ClopperPearsonUpper(kRuns, anytime_errors, kConfidence / 2) >= exact_error);
    // Peeking: the observed rate is significantly above alpha.
    CHECK(ClopperPearsonLower(kRuns, peeking_errors, kConfidence) > kAlpha);
  }
}

// Power (issue 28 item 4's promise): at a planted rate of 2 delta the default design
// (batches of 50, budget 1000, alpha / 20) FAILs with high probability; at rate 0 it
// PASSes at 150 trials, at delta / 10 almost surely.
TEST_CASE("APlantedRateOfTwiceDeltaFailsWithinTheBudget", "[anytime]") {
  for (const double delta : {0.05, 0.1}) {
    const AnytimeDesign d{.delta = delta, .alpha_stop = 0.0025, .batch_size = 50, .budget = 1000};
    const OperatingPoint twice = PlanAt(d, 2 * delta);
    CHECK(twice.p_fail >= (delta == 0.05 ? 0.98 : 0.9999));
    CHECK(twice.p_pass < 1e-6);
    CHECK(twice.trials_q90 <= (delta == 0.05 ? 700 : 350));
    CHECK(PlanAt(d, delta / 10).p_pass > 0.999999);
    CHECK(PlanAt(d, delta).p_pass <= 0.0025);
    CHECK(PlanAt(d, delta).p_fail <= 0.0025);
  }
  // docs/checker.md's table (values of an independent DP in Python, 4 digits).
  const AnytimeDesign d05{.delta = 0.05, .alpha_stop = 0.0025, .batch_size = 50, .budget = 1000};
  const OperatingPoint twice05 = PlanAt(d05, 0.1);
  CHECK(twice05.p_fail == Approx(0.9875).epsilon(1e-4));
  CHECK(twice05.expected_trials == Approx(425.6).epsilon(1e-4));
  CHECK(twice05.trials_q90 == 700);
  const OperatingPoint half05 = PlanAt(d05, 0.025);
  CHECK(half05.p_pass == Approx(0.6030).epsilon(1e-4));
  CHECK(half05.expected_trials == Approx(808.7).epsilon(1e-4));
  CHECK(PlanAt(d05, 0.005).expected_trials == Approx(229.4).epsilon(1e-4));
  const OperatingPoint at05 = PlanAt(d05, 0.05);
  CHECK(at05.p_pass == Approx(7.636e-4).epsilon(1e-3));
  CHECK(at05.p_fail == Approx(2.572e-4).epsilon(1e-3));
  // A family of 12 taus planned as its deciding tau: FAIL at alpha_stop / 12.
  AnytimeDesign family = d05;
  family.members = 12;
  CHECK(PlanAt(family, 0.1).p_fail == Approx(0.9533).epsilon(1e-4));
  CHECK(PlanAt(family, 0.1).trials_q90 == 850);
  CHECK(PlanAt(family, 0.1).p_pass == twice05.p_pass);
}

}  // namespace
}  // namespace anytime_test
}  // namespace boundcheck::stats
