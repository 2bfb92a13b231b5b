#pragma once
// The simulate command's run in bounded memory, and its output statistics
// from any set of parts (one process, shard files, MPI images): one path, so
// `merge` and boundcheck-mpi print what the unsplit run prints.
//
// RunInChunks runs trials [from, to) as consecutive sim::Simulate calls of at
// most kTrialsPerChunk trials and hands each chunk's Result to a sink (the
// dump / shard file writers): memory is one chunk, whatever the trial count.
// The printed quantiles of |X_t| need every trial's value at one grid time at
// once: with a file they are read back one grid column at a time (8 bytes per
// trial); without one, the |X_t| columns are kept (8 bytes per trial and grid
// time).

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "app/shard/result_h5.h"
#include "app/shard/shard_file.h"
#include "lib/distributed_quantile.h"
#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::shard {

// Trials per sim::Simulate call of a long run (~24 MB of statistics at the
// default grids of a 10^4-step horizon).
inline constexpr std::int64_t kTrialsPerChunk = 16384;

// Runs trials [from, to) of (problem, options) chunk by chunk; `sink` gets each
// chunk in trial order; `progress` the fraction of [from, to) done. Returns the
// run's Result without per-trial arrays (grids, metadata, trials [from, to),
// summed seconds and fallbacks, steps per second).
sim::Result RunInChunks(const Problem& problem, const sim::Options& options, std::int64_t from,
                        std::int64_t to, const std::function<void(const sim::Result&)>& sink,
                        const std::function<void(double)>& progress);

// The median and 90th percentile of |X_t| per t-grid point (sec:sim), exact
// (lib/quantile.h, inverse empirical CDF).
using GridQuantiles = std::vector<std::array<double, 2>>;
GridQuantiles QuantilesOfColumns(std::size_t times,
                                 const std::function<std::vector<double>(std::size_t)>& column);

// Parts of one simulate run (any order): their merged header (trials [first
// from, last to), summed seconds, or the longest part's when the parts ran
// `concurrent`ly, as boundcheck-mpi's ranks do) and the quantiles over all
// their trials, one grid column at a time. Throws InputError unless they tile
// one range of one run exactly.
struct MergedSimulation {
  sim::Result header;
  GridQuantiles quantiles;
};
MergedSimulation MergeSimulationParts(std::vector<const ResultColumns*> parts,
                                      bool concurrent = false);

class Exchange;  // app/shard/trial_split_impl.h

// The collectives of lib/distributed_quantile.h over an Exchange (each an
// AllGather of a few kilobytes; sums in rank order).
sim::SelectionReduce SelectionReduceOver(Exchange& exchange);

// boundcheck-mpi's simulate without --dump: every rank calls it with its own
// in-memory Result of its part (the parts tile [0, trials) in rank order).
// Only a few values per grid time cross ranks: the quantiles come from
// distributed selection (exact, the same bits as Quantiles over every trial),
// the header from a fixed-order reduction: trials [0, trials), fallbacks
// summed, seconds the slowest rank's (the ranks run at once: the wall time
// of the run, not the sum of the ranks'), threads rank 0's. Every rank gets
// the same answer. InputError unless the parts tile one range.
MergedSimulation ReduceSimulationOverRanks(sim::Result mine, Exchange& exchange);

// What the run that a set of simulate shards claims to be must have produced,
// from their options and plant (app/cli/merge_command.cc).
struct SimulateExpectation {
  std::int64_t trials = 0, horizon = 0;
  sim::Mode mode = sim::Mode::kAlgorithm1;
  std::uint64_t seed = 0;
  std::vector<std::int64_t> t_grid;
  int n = 0, m = 0, kappa = 0;
};

// The simulate shard files of one run (CheckShardSet passed), open, each
// validated completely before any of it is used: one part "0" of key
// "simulate" holding the range its K/N must hold, attributes equal to the
// expectation, datasets of the right types and shapes held in full by the
// file, every value read once (a negative norm is InputError, exit 2). NaN or
// inf data throw sim::NonFiniteError (exit 3, as the unsharded run ends), but
// only once every file has passed everything else.
class SimulateShards {
 public:
  SimulateShards(const std::vector<std::string>& paths, const std::vector<RunHeader>& headers,
                 const SimulateExpectation& expected);
  // The merged header and quantiles (MergeSimulationParts).
  MergedSimulation Merge() const;

 private:
  std::vector<H5File> files_;
  std::vector<H5Group> groups_;
  std::vector<std::unique_ptr<ResultColumns>> parts_;
};

}  // namespace boundcheck::shard
