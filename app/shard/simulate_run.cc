#include "app/shard/simulate_run.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <optional>

#include "app/shard/trial_split_impl.h"
#include "lib/errors.h"
#include "lib/quantile.h"

namespace boundcheck::shard {

namespace {
// Plant steps of a chunk above which it reports progress from inside (~1 s).
constexpr double kStepsForInnerProgress = 1e8;
}  // namespace

sim::Result RunInChunks(const Problem& problem, const sim::Options& options, std::int64_t from,
                        std::int64_t to, const std::function<void(const sim::Result&)>& sink,
                        const std::function<void(double)>& progress) {
  sim::Result header;
  double seconds = 0.0;
  std::int64_t fallbacks = 0;
  const double total = static_cast<double>(to - from);
  for (std::int64_t begin = from; begin < to; begin += kTrialsPerChunk) {
    const std::int64_t end = std::min(to, begin + kTrialsPerChunk);
    sim::Options o = options;
    o.trials_from = begin;
    o.trials_to = end;
    // sim::Simulate polls its progress every 0.1 s (and waits that long at
    // least): only long chunks report from inside; every chunk reports at its end.
    const bool long_chunk =
        static_cast<double>(end - begin) * static_cast<double>(options.horizon >= 0
                                                                   ? options.horizon
                                                                   : problem.simulation.horizon) >=
        kStepsForInnerProgress;
    if (progress && long_chunk) {
      o.progress = [&progress, begin, end, from, total](double f) {
        progress((static_cast<double>(begin - from) + f * static_cast<double>(end - begin)) /
                 total);
      };
    }
    sim::Result r = sim::Simulate(problem, o);
    if (progress) progress(static_cast<double>(end - from) / total);
    seconds += r.seconds;
    fallbacks += r.fallback_solves;
    if (sink) sink(r);
    if (begin == from) {
      header = std::move(r);
      header.state_norm.clear();
      header.subsampled_norm.clear();
      header.estimation_error.clear();
      header.max_control_norm.clear();
      for (sim::ViolationRecord& v : header.violations) {
        v.first_violation.clear();
        v.violating_trials.clear();
      }
    }
  }
  header.trials_from = from;
  header.trials_to = to;
  header.seconds = seconds;
  header.fallback_solves = fallbacks;
  header.steps_per_second =
      seconds > 0.0 ? total * static_cast<double>(header.horizon) / seconds : 0.0;
  return header;
}

GridQuantiles QuantilesOfColumns(std::size_t times,
                                 const std::function<std::vector<double>(std::size_t)>& column) {
  const double ps[2] = {0.5, 0.9};
  GridQuantiles q;
  q.reserve(times);
  for (std::size_t g = 0; g < times; ++g) {
    const std::vector<double> values = column(g);
    const std::vector<double> v = sim::Quantiles(values, ps, sim::QuantileDefinition::kInverseEcdf);
    q.push_back({v[0], v[1]});
  }
  return q;
}

namespace {

// Every rank's vector (rank order), through the Exchange's bytes.
template <class T>
std::vector<std::vector<T>> AllGatherOf(Exchange& exchange, const std::vector<T>& mine) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(mine.data()),
                                    mine.size() * sizeof(T));
  std::vector<std::vector<T>> out;
  for (const std::vector<char>& image : exchange.AllGather(bytes)) {
    BOUNDCHECK_ASSERT(image.size() % sizeof(T) == 0, "AllGatherOf: a partial element");
    std::vector<T> v(image.size() / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), image.data(), image.size());
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace

sim::SelectionReduce SelectionReduceOver(Exchange& exchange) {
  return {[&exchange](std::vector<std::int64_t> mine) {
            const std::vector<std::vector<std::int64_t>> all = AllGatherOf(exchange, mine);
            std::vector<std::int64_t> sum(mine.size(), 0);
            for (const std::vector<std::int64_t>& v : all) {
              BOUNDCHECK_ASSERT(v.size() == sum.size(), "SelectionReduceOver: ranks sum unlike vectors");
              for (std::size_t i = 0; i < v.size(); ++i) sum[i] += v[i];
            }
            return sum;
          },
          [&exchange](std::vector<std::uint64_t> mine) {
            std::vector<std::uint64_t> out;
            for (const std::vector<std::uint64_t>& v : AllGatherOf(exchange, mine)) {
              out.insert(out.end(), v.begin(), v.end());
            }
            return out;
          }};
}

MergedSimulation ReduceSimulationOverRanks(sim::Result mine, Exchange& exchange) {
  // simulate checks no bound curves: per-trial violation lists would need every rank's.
  BOUNDCHECK_ASSERT(mine.violations.empty(), "ReduceSimulationOverRanks: a run with bound curves");
  // Each rank's range, fallbacks and seconds (as bits), in rank order.
  const std::vector<std::vector<std::uint64_t>> heads = AllGatherOf(
      exchange, std::vector<std::uint64_t>{static_cast<std::uint64_t>(mine.trials_from),
                                           static_cast<std::uint64_t>(mine.trials_to),
                                           static_cast<std::uint64_t>(mine.fallback_solves),
                                           std::bit_cast<std::uint64_t>(mine.seconds),
                                           static_cast<std::uint64_t>(mine.t_grid.size())});
  std::int64_t next = 0, fallbacks = 0;
  double seconds = 0.0;
  for (std::size_t r = 0; r < heads.size(); ++r) {
    const std::vector<std::uint64_t>& h = heads[r];
    const auto from = static_cast<std::int64_t>(h[0]), to = static_cast<std::int64_t>(h[1]);
    if (from != next || to < from || h[4] != mine.t_grid.size()) {
      throw InputError(fmt::format(
          "boundcheck-mpi: rank {} ran trials [{}, {}) on {} grid times, but must run the part "
          "starting at trial {} on {}",
          r, from, to, h[4], next, mine.t_grid.size()));
    }
    next = to;
    fallbacks += static_cast<std::int64_t>(h[2]);
    seconds = std::max(seconds, std::bit_cast<double>(h[3]));
  }
  if (next != mine.trials) {
    throw InputError(fmt::format("boundcheck-mpi: the ranks ran trials [0, {}), but must run [0, {})",
                                 next, mine.trials));
  }
  // The quantiles of |X_t|: a few thousand values per grid time cross ranks.
  std::vector<std::span<const double>> columns;
  for (std::size_t g = 0; g < mine.t_grid.size(); ++g) columns.push_back(mine.StateNormAt(g));
  const double ps[2] = {0.5, 0.9};
  const std::vector<std::vector<double>> q =
      sim::DistributedQuantiles(columns, ps, SelectionReduceOver(exchange), next);
  MergedSimulation out;
  for (const std::vector<double>& v : q) out.quantiles.push_back({v[0], v[1]});
  columns.clear();
  out.header = std::move(mine);
  sim::Result& h = out.header;
  h.state_norm = {};
  h.subsampled_norm = {};
  h.estimation_error = {};
  h.max_control_norm = {};
  h.trials_from = 0;
  h.trials_to = next;
  h.seconds = seconds;
  h.fallback_solves = fallbacks;
  h.steps_per_second = seconds > 0.0 ? static_cast<double>(next) * static_cast<double>(h.horizon) / seconds
                                     : 0.0;
  return out;
}

SimulateShards::SimulateShards(const std::vector<std::string>& paths,
                               const std::vector<RunHeader>& headers,
                               const SimulateExpectation& e) {
  std::optional<NonFinite> first;
  const sim::Result* first_of = nullptr;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    files_.push_back(H5File::OpenReadOnly(paths[i]));
    const H5Group parts = PartsGroup(files_.back().Root());
    if (CountParts(parts) != 1) {
      throw InputError(fmt::format("{}: a simulate shard holds {} parts, but must hold one",
                                   parts.where(), CountParts(parts)));
    }
    groups_.push_back(parts.OpenGroup("0"));
    const H5Group& g = groups_.back();
    const Part p = ReadPartRange(g);
    if (p.key != "simulate" || p.kind != PartKind::kSimulation) {
      throw InputError(fmt::format("{}: the part is '{}', but a simulate shard's must be the "
                                   "simulation 'simulate'",
                                   g.where(), p.key));
    }
    RequirePartOfShard(p, headers[i].shard, g.where());
    parts_.push_back(std::make_unique<ResultColumns>(g));
    const sim::Result& h = parts_.back()->header();
    if (h.trials != e.trials || h.trials_from != p.from || h.trials_to != p.to ||
        p.total != e.trials || h.horizon != e.horizon || h.mode != e.mode || h.seed != e.seed ||
        h.t_grid != e.t_grid || h.n != e.n || h.m != e.m || h.kappa != e.kappa) {
      throw InputError(fmt::format(
          "{}: the part holds trials [{}, {}) of {}, horizon {}, seed {}, mode {}, {} grid times, "
          "n = {}, m = {}, kappa = {}, but its options and plant give {} trials, horizon {}, seed "
          "{}, mode {}, {} grid times, n = {}, m = {}, kappa = {}",
          g.where(), h.trials_from, h.trials_to, h.trials, h.horizon, h.seed, sim::ToString(h.mode),
          h.t_grid.size(), h.n, h.m, h.kappa, e.trials, e.horizon, e.seed, sim::ToString(e.mode),
          e.t_grid.size(), e.n, e.m, e.kappa));
    }
  }
  // Every file's structure has passed: now every value, once.
  for (const std::unique_ptr<ResultColumns>& p : parts_) {
    const std::optional<NonFinite> f = p->CheckValues();
    if (f && (!first || f->t < first->t || (f->t == first->t && f->trial < first->trial))) {
      first = f;
      first_of = &p->header();
    }
  }
  if (first) ThrowNonFinite(*first, *first_of);
}

MergedSimulation SimulateShards::Merge() const {
  std::vector<const ResultColumns*> views;
  for (const std::unique_ptr<ResultColumns>& p : parts_) views.push_back(p.get());
  return MergeSimulationParts(views);
}

MergedSimulation MergeSimulationParts(std::vector<const ResultColumns*> parts, bool concurrent) {
  if (parts.empty()) throw InputError("merge: no simulation parts");
  std::sort(parts.begin(), parts.end(), [](const ResultColumns* a, const ResultColumns* b) {
    return a->header().trials_from < b->header().trials_from;
  });
  const sim::Result& f = parts.front()->header();
  MergedSimulation out;
  out.header = f;
  out.header.seconds = 0.0;
  out.header.fallback_solves = 0;
  std::int64_t next = f.trials_from;
  for (const ResultColumns* p : parts) {
    const sim::Result& h = p->header();
    if (h.trials_from != next) {
      throw InputError(fmt::format("merge: trials [{}, {}) are {} the simulate shards",
                                   std::min(next, h.trials_from), std::max(next, h.trials_from),
                                   h.trials_from > next ? "missing from" : "twice in"));
    }
    if (h.t_grid != f.t_grid || h.tau_grid != f.tau_grid || h.seed != f.seed ||
        h.horizon != f.horizon || h.mode != f.mode || h.trials != f.trials) {
      throw InputError(
          "merge: the simulate shards come from different runs (grid, seed, "
          "horizon, mode or trial count differ)");
    }
    next = h.trials_to;
    out.header.seconds = concurrent ? std::max(out.header.seconds, h.seconds)
                                    : out.header.seconds + h.seconds;
    out.header.fallback_solves += h.fallback_solves;
  }
  out.header.trials_to = next;
  out.header.steps_per_second =
      out.header.seconds > 0.0 ? static_cast<double>(out.header.count()) *
                                     static_cast<double>(out.header.horizon) / out.header.seconds
                               : 0.0;
  out.quantiles = QuantilesOfColumns(f.t_grid.size(), [&](std::size_t g) {
    std::vector<double> column;
    column.reserve(static_cast<std::size_t>(out.header.count()));
    for (const ResultColumns* p : parts) {
      const std::vector<double> c = p->StateNorm(g);
      column.insert(column.end(), c.begin(), c.end());
    }
    return column;
  });
  return out;
}

}  // namespace boundcheck::shard
