#pragma once
// The stopping design of the probability claims (issue 28; docs/checker.md,
// "Anytime-valid probability checks"): trials in fixed-size batches in index order,
// each claim's e-processes (lib/anytime.h) updated batch by batch, and the stop
// decided from batches 0..b only, so threads, shards and MPI ranks stop at the same
// batch. `--stopping fixed` is the design before issue 28: one look at the budget.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lib/anytime.h"

namespace boundcheck::checks {

struct CheckContext;
struct CheckResult;

enum class Stopping { kAnytime, kFixed };
// "anytime" | "fixed"; StoppingFromString throws InputError on anything else.
const char* ToString(Stopping stopping);
Stopping StoppingFromString(const std::string& text);

// Trials per batch of the anytime design: two groups of the simulator's 16 lanes
// (lib/sim/detail/lanes.h), so that no batch simulates padding lanes and a batch splits
// evenly over 1 or 2 threads, with at most 31 trials beyond the deciding one (50 ran 4
// groups for 3.1 groups of trials: a stop at 150 cost 12 groups, at 160 in batches of
// 32 it costs 10, at 128 8). On more than 2 threads the next batches are simulated
// meanwhile (BatchesAhead below; docs/checker.md, "Cost and validity, exactly").
inline constexpr std::int64_t kDefaultBatchSize = 32;

// The design a probability claim runs under (what `boundcheck plan` prints).
struct ClaimDesign {
  std::string claim;   // the paper's label
  double delta = 0.0;  // the claimed failure probability
  std::int64_t budget = 0;
  std::int64_t batch_size = kDefaultBatchSize;
  int members = 1;  // G: the taus of a per-tau family
  double alpha = 0.05;
  int family_size = 1;  // m: statistical claims in the run
  double alpha_stop = 0.05;  // alpha / m
  Stopping stopping = Stopping::kAnytime;
  bool may_stop = true;  // false in a shard run (TrialSplit::Decides)
  std::string note;  // e.g. how the family is planned
};

// The designs of the probability claims among `claims` (registered labels) for the
// plant of ctx, before any simulation. Throws what the claims' own setup throws
// (InputError for a claim that is not registered).
std::vector<ClaimDesign> ProbabilityDesigns(const CheckContext& ctx,
                                            const std::vector<std::string>& claims);

// Runs a claim's trials batch by batch: `run_batch(from, to, violations)` simulates
// trials [from, to) (the caller keeps their values) and fills violations[g] with the
// count of those trials that violate member g; it returns false when the bound is
// undefined (nothing can be decided: the claim stops after that batch). Under
// Stopping::kFixed one call over [0, budget) and no e-process. With
// design.may_stop false (a shard run, which sees only its part of each batch) every
// batch runs and `merge` decides.
struct SequentialRun {
  std::int64_t trials_used = 0;
  stats::StopReason reason = stats::StopReason::kNone;
  std::optional<stats::AnytimeClaim> anytime;  // absent under kFixed
};
using BatchRunner = std::function<bool(std::int64_t from, std::int64_t to,
                                       std::vector<std::int64_t>& violations)>;
SequentialRun RunInBatches(const ClaimDesign& design, const BatchRunner& run_batch);

// The number of batches of the design (1 under kFixed).
std::int64_t BatchesOf(const ClaimDesign& design);

// How many batches of an anytime design one process simulates at once, on `threads`
// threads with a kernel that runs `trials_per_group` trials in lockstep
// (sim::TrialsPerGroup): a batch of B trials keeps ceil(B / trials_per_group) threads
// busy (2 at the default B = 32 on a lane kernel), so more threads simulate the next
// batches meanwhile, threads / ahead each. 1 (one batch at a time) under kFixed, in a
// shard or MPI run (`sharded`: every part must see the same batches) and when one batch
// fills the threads; never more than the design's batches. The stop is still decided
// batch by batch in index order from batches 0..b only; batches simulated past it are
// dropped and an error raised in one is reported only if the run reaches it, so the
// numbers, the stop and the trials used do not depend on it.
int BatchesAhead(const ClaimDesign& design, int threads, bool sharded, int trials_per_group);

// The "sequential" JSON object of a claim (spec in docs/checker.md; null under kFixed).
// members_tau: the tau of each member (empty for a single claim).
nlohmann::json SequentialJson(const ClaimDesign& design, const SequentialRun& run,
                              const std::vector<std::int64_t>& members_tau);

// True for a claim's "sequential" record (SequentialJson) of the anytime design: what the
// planner's figure and the report's trial totals read back.
bool IsAnytimeRecord(const nlohmann::json& sequential);

// The run's summary of the anytime design (results.json, check JSON: "stopping"):
// {"rule": "anytime", "batch_size": B, "trials_used": the sum over the claims with a
// sequential record, "budget": the sum of their budgets, "claims": their number}.
nlohmann::json StoppingJson(const std::vector<CheckResult>& results,
                            std::int64_t batch_size);

// One notes line: the design, where and why the claim stopped, its anytime p-values.
std::string SequentialNote(const ClaimDesign& design, const SequentialRun& run);

}  // namespace boundcheck::checks
