#include "app/shard/trial_split_impl.h"

#include <fmt/format.h>

#include "app/shard/result_h5.h"
#include "lib/errors.h"
#include "lib/sim/finite_check.h"

namespace boundcheck::shard {

namespace {

std::int64_t TotalTrials(const Problem& problem, const sim::Options& options) {
  return options.trials >= 0 ? options.trials : problem.simulation.trials;
}

// The range [begin, end) of the run's [0, total) that options ask for: the whole, or
// one batch of the anytime design (checks/sequential.h).
std::pair<std::int64_t, std::int64_t> RangeOf(const std::string& key, std::int64_t total,
                                              const sim::Options& options) {
  const std::int64_t begin = options.trials_from;
  const std::int64_t end = options.trials_to < 0 ? total : options.trials_to;
  if (begin < 0 || begin >= end || end > total) {
    throw InputError(fmt::format("range '{}': [{}, {}) is not a range of the run's {} trials",
                                 key, begin, end, total));
  }
  return {begin, end};
}

Part SimulationPart(const std::string& key, const Problem& problem, const sim::Options& options,
                    ShardSpec spec) {
  Part p;
  p.key = key;
  p.kind = PartKind::kSimulation;
  p.total = TotalTrials(problem, options);
  const auto [begin, end] = RangeOf(key, p.total, options);
  if (begin != 0 || end != p.total) {
    p.begin = begin;
    p.end = end;
  }
  if (end - begin < spec.n && (begin != 0 || end != p.total)) {
    throw InputError(fmt::format(
        "range '{}' is the batch [{}, {}) of the anytime design, {} trials: too few to split "
        "into {} parts (every batch, the last included, needs at least one trial per part); "
        "use a --batch-size that divides the budget of {} trials, a larger one, or fewer parts",
        key, begin, end, end - begin, spec.n, p.total));
  }
  std::tie(p.from, p.to) = RequirePart(key, end - begin, spec);
  p.from += begin;
  p.to += begin;
  sim::Options o = options;
  o.trials_from = p.from;
  o.trials_to = p.to;
  // The part is read back whole (merge, the other ranks): refused before its simulation if
  // it would hold more than they read, not after.
  o.array_limit = kMaxPartValues;
  o.array_limit_reason = fmt::format(
      "that a part of a sharded or MPI run may hold (range '{}'; merge and the ranks read each "
      "part whole): use more parts (--shard K/N with a larger N, or more ranks)",
      key);
  p.result = sim::Simulate(problem, o);
  return p;
}

Part SamplePart(const std::string& key, std::int64_t count, int width,
                const checks::SampleFill& fill, ShardSpec spec) {
  Part p;
  p.key = key;
  p.kind = PartKind::kSamples;
  p.total = count;
  p.width = width;
  std::tie(p.from, p.to) = RequirePart(key, count, spec);
  p.samples.resize(static_cast<std::size_t>((p.to - p.from) * width));
  fill(p.from, p.to, p.samples.data());
  return p;
}

Part WholePart(const std::string& key, const checks::CheckResult& result) {
  Part p;
  p.key = key;
  p.kind = PartKind::kWhole;
  p.from = 0;
  p.to = p.total = 1;
  p.whole = checks::ToJson(result).dump();
  return p;
}

checks::CheckResult ResultOf(const Part& p) {
  return WholeResultOf(p, fmt::format("merge: the stored result of '{}'", p.key));
}

// The result a shard that does not own a whole check returns (never reported:
// a shard run prints no verdicts).
checks::CheckResult NotHere(const std::string& label, int owner, int n) {
  return checks::NotApplicableResult(label, "", checks::ClaimKind::kDeterministic,
                                     fmt::format("run by shard {}/{}", owner, n));
}

}  // namespace

std::pair<std::int64_t, std::int64_t> RequirePart(const std::string& key, std::int64_t total,
                                                  ShardSpec spec) {
  // One rule for every K: N parts need N trials at least (then no part is
  // empty). Testing only part K's range refused 1/21 of 20 trials but ran 21/21.
  // The reader refuses a part of more than kMaxRangeTotal trials, so no shard is
  // written that merge would refuse; it also keeps total * k (PartRange) inside int64.
  if (total > kMaxRangeTotal) {
    throw InputError(fmt::format(
        "range '{}' has {} trials, but a sharded range must have at most {} (docs/cluster.md)",
        key, total, kMaxRangeTotal));
  }
  if (total < spec.n) {
    throw InputError(fmt::format(
        "range '{}' has {} trials: too few to split into {} parts (some part would be empty), "
        "but must have at least N = {}; use fewer parts or more trials",
        key, total, spec.n, spec.n));
  }
  return PartRange(total, spec.k, spec.n);
}

// ---- ShardSplit ----

sim::Result ShardSplit::Simulate(const std::string& key, const Problem& problem,
                                 const sim::Options& options) {
  parts_.push_back(SimulationPart(NextKey(key), problem, options, spec_));
  return parts_.back().result;
}

std::vector<double> ShardSplit::Sample(const std::string& key, std::int64_t count, int width,
                                       const checks::SampleFill& fill) {
  parts_.push_back(SamplePart(NextKey(key), count, width, fill, spec_));
  return parts_.back().samples;
}

checks::CheckResult ShardSplit::Whole(const std::string& label,
                                      const std::function<checks::CheckResult()>& run) {
  int index = 0;
  const std::string key = NextWholeKey(label, &index);
  const int owner = index % spec_.n + 1;
  if (owner != spec_.k) return NotHere(label, owner, spec_.n);
  const checks::CheckResult r = run();
  parts_.push_back(WholePart(key, r));
  return r;
}

// ---- MergeSplit ----

MergeSplit::MergeSplit(std::vector<ShardFile> files) {
  for (ShardFile& f : files) {
    for (Part& p : f.parts) parts_[p.key].push_back(std::move(p));
  }
}

Part MergeSplit::Take(const std::string& key, PartKind kind) {
  const auto it = parts_.find(key);
  if (it == parts_.end() || it->second.empty()) {
    throw InputError(
        fmt::format("merge: the shard files hold no part of range '{}' (shards of "
                    "another run, or of other options?)",
                    key));
  }
  Part merged = MergeParts(std::move(it->second));
  parts_.erase(it);
  if (merged.kind != kind) {
    throw InputError(fmt::format("merge: range '{}' holds data of another kind", key));
  }
  return merged;
}

sim::Result MergeSplit::Simulate(const std::string& key, const Problem& problem,
                                 const sim::Options& options) {
  const std::string k = NextKey(key);
  const std::int64_t total = TotalTrials(problem, options);
  const auto [begin, end] = RangeOf(k, total, options);
  Part p = Take(k, PartKind::kSimulation);
  if (p.begin != begin || p.RangeEnd() != end) {
    throw InputError(fmt::format(
        "merge: range '{}' holds trials [{}, {}), but this run asks for [{}, {}) (shards of "
        "another run, or of other options?)",
        k, p.begin, p.RangeEnd(), begin, end));
  }
  const sim::Result& r = p.result;
  const std::int64_t horizon = options.horizon >= 0 ? options.horizon : problem.simulation.horizon;
  const std::uint64_t seed = options.seed.value_or(problem.simulation.seed);
  const std::vector<std::int64_t> grid =
      sim::MakeGrid(horizon, options.grid_points_per_decade, options.times, "times");
  bool curves_match = r.violations.size() == options.bounds.size();
  for (std::size_t c = 0; curves_match && c < r.violations.size(); ++c) {
    curves_match = r.violations[c].quantity == options.bounds[c].quantity &&
                   r.violations[c].start == options.bounds[c].start;
  }
  if (r.trials != total || r.horizon != horizon || r.seed != seed || r.mode != options.mode ||
      r.t_grid != grid || !curves_match || r.n != problem.n() || r.m != problem.m() ||
      r.kappa != problem.kappa || r.estimation_error.empty() == options.estimation_error) {
    throw InputError(fmt::format(
        "merge: range '{}' was simulated with other settings (stored: {} trials, horizon {}, seed "
        "{}; now: {} trials, horizon {}, seed {})",
        k, r.trials, r.horizon, r.seed, total, horizon, seed));
  }
  // The finiteness check of a run (sim::Simulate ends with it): NaN or inf in
  // the merged data ends this range as it ends the unsharded one (exit 3).
  sim::RequireFinite(r);
  return std::move(p.result);
}

std::vector<double> MergeSplit::Sample(const std::string& key, std::int64_t count, int width,
                                       const checks::SampleFill& fill) {
  const std::string k = NextKey(key);
  Part p = Take(k, PartKind::kSamples);
  if (p.total != count || p.width != width) {
    throw InputError(fmt::format("merge: range '{}' holds {} x {} samples, the run needs {} x {}",
                                 k, p.total, p.width, count, width));
  }
  return std::move(p.samples);
}

void MergeSplit::Skip(const std::string& key, std::int64_t count) {
  // A shard run ran every batch (its Decides() is false); the batches after the stop
  // are in the files, and are taken and dropped so that RequireAllUsed holds.
  for (std::int64_t i = 0; i < count; ++i) (void)Take(NextKey(key), PartKind::kSimulation);
}

checks::CheckResult MergeSplit::Whole(const std::string& label,
                                      const std::function<checks::CheckResult()>& run) {
  int index = 0;
  return ResultOf(Take(NextWholeKey(label, &index), PartKind::kWhole));
}

void MergeSplit::RequireAllUsed() const {
  for (const auto& [key, parts] : parts_) {
    if (!parts.empty()) {
      throw InputError(fmt::format(
          "merge: the shard files hold range '{}', which this run does not have (shards of "
          "another run?)",
          key));
    }
  }
}

// ---- ExchangeSplit ----

Part ExchangeSplit::Reduce(const Part& mine) {
  const std::vector<std::vector<char>> images = exchange_.AllGather(PartImage(mine));
  std::vector<Part> parts;
  for (std::size_t r = 0; r < images.size(); ++r) {
    parts.push_back(PartFromImage(images[r], fmt::format("{} from rank {}", mine.key, r)));
  }
  return MergeParts(std::move(parts));
}

sim::Result ExchangeSplit::Simulate(const std::string& key, const Problem& problem,
                                    const sim::Options& options) {
  return Reduce(SimulationPart(NextKey(key), problem, options, spec())).result;
}

std::vector<double> ExchangeSplit::Sample(const std::string& key, std::int64_t count, int width,
                                          const checks::SampleFill& fill) {
  return Reduce(SamplePart(NextKey(key), count, width, fill, spec())).samples;
}

checks::CheckResult ExchangeSplit::Whole(const std::string& label,
                                         const std::function<checks::CheckResult()>& run) {
  int index = 0;
  const std::string key = NextWholeKey(label, &index);
  const int owner = index % exchange_.size();
  std::vector<char> mine;
  if (owner == exchange_.rank()) mine = PartImage(WholePart(key, run()));
  const std::vector<std::vector<char>> images = exchange_.AllGather(mine);
  return ResultOf(PartFromImage(images[static_cast<std::size_t>(owner)], key));
}

}  // namespace boundcheck::shard
