#pragma once
// Anytime-valid tests of a probability claim "P(violation) <= delta" (issue 28;
// docs/checker.md, "Anytime-valid probability checks"): mixture e-processes for
// PASS and for FAIL, valid at any data-dependent stopping time by Ville's
// inequality, their anytime p-values, the stopping rule of a claim with G members
// (the per-tau families), and the planner's exact operating characteristic.
//
// The e-processes (method "e-process-mixture-v1"; the grids are a contract that
// scripts/recheck.py recomputes independently):
//   E_pass(n, k) = sum_j w_j (q_j/delta)^k ((1 - q_j)/(1 - delta))^(n - k),
//     q_0 = 0 (w_0 = 1/2), q_j = delta j / 10 for j = 1..9 (w_j = 1/18);
//     a nonnegative supermartingale under every p >= delta (the claim fails).
//   E_fail(n, k) = same form over r_j = c_j delta with c = 3/2, 2, 3, 4, 6, 8, 12, ...
//     kept while r_j < 1, equal weights (the single r = (1 + delta)/2 when none is
//     kept); a supermartingale under every p <= delta (the claim holds).
//   The anytime p-value of a member after batch b: min(1, 1 / max_{s<=b} E_s).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace boundcheck::stats {

// The method's name in every record that uses these e-processes (check JSON, results.json,
// the planner's JSON and notes); scripts/recheck.py refuses any other.
inline constexpr const char* kAnytimeMethod = "e-process-mixture-v1";

// log E_pass(n, k) and log E_fail(n, k) for delta in (0, 1), 0 <= k <= n.
double LogEPass(double delta, std::int64_t n, std::int64_t k);
double LogEFail(double delta, std::int64_t n, std::int64_t k);

// The FAIL grid r_j (ascending) and the PASS grid q_j (q_0 = 0 first), for tests and
// for the notes.
std::vector<double> FailAlternatives(double delta);
std::vector<double> PassAlternatives(double delta);

enum class StopReason { kNone, kPass, kFail, kBudget, kNotApplicable };
// "none" | "pass" | "fail" | "budget" | "not-applicable".
const char* ToString(StopReason reason);

// One claim's running e-processes: G members (one per tau of a per-tau family; G = 1
// for a single claim), all seeing the same trials. Fed batch by batch in index order.
class AnytimeClaim {
 public:
  // delta in (0, 1), members >= 1, alpha_stop in (0, 0.5). Throws InputError otherwise.
  AnytimeClaim(double delta, int members, double alpha_stop);

  // Adds one batch: `trials` >= 1 trials, violations[g] of them violating member g
  // (violations.size() == members, each in [0, trials]).
  void AddBatch(std::int64_t trials, std::span<const std::int64_t> violations);

  // After the batches added so far (1 and 1 before any):
  //   p_pass = max_g min(1, 1 / max_s E_pass,g,s),
  //   p_fail = min(1, G min_g min(1, 1 / max_s E_fail,g,s)).
  double PPass() const;
  double PFail() const;
  // The largest E over the batches so far of the member that decides each p
  // (pass: the member with the largest p_pass; fail: the smallest p_fail; ties: the
  // first); 1 (E at n = 0) before any batch. E can overflow a double (50 violations
  // in a batch at delta = 1e-7 give E_fail ~ 1e350): the logs are always finite.
  double EPass() const;
  double EFail() const;
  double LogOfEPass() const;
  double LogOfEFail() const;
  // kPass iff PassDecided(PPass(), alpha_stop), else kFail iff FailDecided(PFail(),
  // alpha_stop) (checks/verdict.h's rule, ties included), else kNone.
  StopReason Decision() const;

  std::int64_t trials() const { return n_; }
  int batches() const { return static_cast<int>(trials_per_batch_.size()); }
  const std::vector<std::int64_t>& trials_per_batch() const { return trials_per_batch_; }
  // [member][batch]
  const std::vector<std::vector<std::int64_t>>& violations_per_batch() const {
    return violations_per_batch_;
  }
  double delta() const { return delta_; }
  int members() const { return members_; }
  double alpha_stop() const { return alpha_stop_; }

 private:
  double delta_;
  int members_;
  double alpha_stop_;
  std::int64_t n_ = 0;
  std::vector<std::int64_t> k_;         // per member, cumulative
  std::vector<double> max_log_e_pass_;  // per member, over the batches so far
  std::vector<double> max_log_e_fail_;
  std::vector<std::int64_t> trials_per_batch_;
  std::vector<std::vector<std::int64_t>> violations_per_batch_;
};

// The planner: the design of one member and its exact operating characteristic at a
// true violation rate p (dynamic programming over the batches on the distribution of
// the violation count among the paths not yet stopped; binomial increments).
struct AnytimeDesign {
  double delta = 0.05;
  double alpha_stop = 0.05;
  std::int64_t batch_size = 32;  // checks::kDefaultBatchSize
  std::int64_t budget = 1000;
  // G: a family is planned as its deciding member with every other member at rate 0
  // (they pass whenever it does and never fail), so FAIL needs G p_fail < alpha_stop.
  int members = 1;
};
struct OperatingPoint {
  double rate = 0.0;
  double p_pass = 0.0, p_fail = 0.0, p_inconclusive = 0.0;  // sum to 1
  double expected_trials = 0.0;
  std::int64_t trials_q90 = 0;  // the 90th percentile of the trials used
};
// Throws InputError unless delta in (0, 1), alpha_stop in (0, 0.5), batch_size >= 1,
// budget >= 1, members >= 1 and rate in [0, 1]. Cost: O(batches x window x batch_size),
// the window being the k of the paths not yet stopped.
OperatingPoint PlanAt(const AnytimeDesign& design, double rate);

}  // namespace boundcheck::stats
