#pragma once
// Splitting the Monte Carlo of a run over processes (shards or MPI ranks).
//
// A check (and the certify run) does every Monte Carlo range through
// SimulateTrials / SampleTrials, naming the range by a key (the claim's label;
// the implementation appends a per-key call count, so a check may run several
// ranges). Without a split (null) these are sim::Simulate and one fill of the
// whole range: nothing changes. With one (app/shard/trial_split_impl.h), the
// range [0, trials) is cut into equal contiguous parts, this process runs its
// part, and the split decides what comes back: the merged result of all parts
// (MPI: exchanged; `boundcheck merge`: read back from shard files) or only this
// part (a shard run that saves it). Every number is a function of (seed, trial
// index), so the merged range equals the one-process run bit for bit.
//
// A check that does not split its work (CheckSpec::splits_trials false: the
// adversarial searches, the BMSB test) is run whole by one part (Whole), and
// its result is shared with the others.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "checks/check.h"
#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::checks {

// Fills rows [begin, end) of a sample range (width doubles per row); `out`
// points at row `begin`.
using SampleFill = std::function<void(std::int64_t begin, std::int64_t end, double* out)>;

class TrialSplit {
 public:
  virtual ~TrialSplit() = default;
  // The Monte Carlo over options' trial range [trials_from, trials_to) of a run of
  // options.trials trials (trials_to -1: the whole [0, trials); the anytime design asks
  // for one batch at a time).
  virtual sim::Result Simulate(const std::string& key, const Problem& problem,
                               const sim::Options& options) = 0;
  // count x width samples, row i a function of i only (row-major).
  virtual std::vector<double> Sample(const std::string& key, std::int64_t count, int width,
                                     const SampleFill& fill) = 0;
  // A check run whole by one part; `run` gives its result before family-wise control.
  virtual CheckResult Whole(const std::string& label, const std::function<CheckResult()>& run) = 0;
  // Whether what Simulate returns is the whole range (so a check may stop on it: MPI,
  // merge) or this process's part only (a shard run: every batch runs, merge decides).
  virtual bool Decides() const { return true; }
  // A check stopped early and makes no more calls with `key`: `count` ranges it ran in
  // a shard run are not needed (merge takes and drops them).
  virtual void Skip(const std::string& key, std::int64_t count) {}
};

// split == nullptr: sim::Simulate(problem, options).
sim::Result SimulateTrials(TrialSplit* split, const std::string& key, const Problem& problem,
                           const sim::Options& options);
// split == nullptr: fill(0, count, out) into a count x width vector.
std::vector<double> SampleTrials(TrialSplit* split, const std::string& key, std::int64_t count,
                                 int width, const SampleFill& fill);

}  // namespace boundcheck::checks
