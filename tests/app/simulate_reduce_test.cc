// ReduceSimulationOverRanks (app/shard/simulate_run.h), boundcheck-mpi's
// simulate without --dump, with threads as ranks: the quantiles and the header
// equal the one-process run's, every rank gets them, and parts that do not tile
// the run are refused on every rank.
#include <catch2/catch.hpp>

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "app/cli/json_outputs.h"
#include "app/shard/simulate_run.h"
#include "app/shard/trial_split_impl.h"
#include "lib/errors.h"
#include "lib/sim/simulator.h"
#include "tests/support/example_plants.h"

namespace boundcheck::shard {
namespace simulate_reduce_test {
namespace {

// shard::Exchange over threads: every collective meets at a barrier.
class ThreadExchange : public Exchange {
 public:
  struct Shared {
    explicit Shared(int n) : slots(static_cast<std::size_t>(n)) {}
    std::mutex mutex;
    std::condition_variable cv;
    std::vector<std::vector<char>> slots, result;
    int arrived = 0;
    long generation = 0;
  };
  ThreadExchange(Shared& shared, int rank) : shared_(shared), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return static_cast<int>(shared_.slots.size()); }
  std::vector<std::vector<char>> AllGather(std::span<const char> mine) override {
    std::unique_lock<std::mutex> lock(shared_.mutex);
    shared_.slots[static_cast<std::size_t>(rank_)].assign(mine.begin(), mine.end());
    const long generation = shared_.generation;
    if (++shared_.arrived == size()) {
      shared_.result = shared_.slots;
      shared_.arrived = 0;
      ++shared_.generation;
      shared_.cv.notify_all();
    } else {
      shared_.cv.wait(lock, [&] { return shared_.generation != generation; });
    }
    return shared_.result;
  }
  std::vector<std::vector<char>> Gather(std::span<const char> mine) override {
    std::vector<std::vector<char>> all = AllGather(mine);
    if (rank_ != 0) all.clear();
    return all;
  }

 private:
  Shared& shared_;
  int rank_;
};

sim::Options Small(std::int64_t from, std::int64_t to) {
  sim::Options o;
  o.trials = 300;
  o.horizon = 60;
  o.threads = 1;
  o.subsampled_norm = false;
  o.estimation_error = false;
  o.trials_from = from;
  o.trials_to = to;
  return o;
}

// Each rank simulates ranges[rank] and reduces; returns every rank's result
// (or rethrows the first rank's exception).
std::vector<MergedSimulation> OverRanks(const std::vector<std::pair<std::int64_t, std::int64_t>>& ranges) {
  const Problem problem = sim::Plant1Problem();
  const int n = static_cast<int>(ranges.size());
  ThreadExchange::Shared shared(n);
  std::vector<MergedSimulation> out(static_cast<std::size_t>(n));
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n));
  {
    std::vector<std::jthread> threads;
    for (int r = 0; r < n; ++r) {
      threads.emplace_back([&, r] {
        try {
          ThreadExchange exchange(shared, r);
          const auto [from, to] = ranges[static_cast<std::size_t>(r)];
          out[static_cast<std::size_t>(r)] =
              ReduceSimulationOverRanks(sim::Simulate(problem, Small(from, to)), exchange);
        } catch (...) {
          errors[static_cast<std::size_t>(r)] = std::current_exception();
        }
      });
    }
  }
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return out;
}

TEST_CASE("ReducedSimulationOverRanksEqualsTheOneProcessRun", "[simulate_reduce]") {
  const sim::Result whole = sim::Simulate(sim::Plant1Problem(), Small(0, -1));
  const GridQuantiles expected = cli::SimulateGridQuantiles(whole);
  for (const auto& ranges : std::vector<std::vector<std::pair<std::int64_t, std::int64_t>>>{
           {{0, 150}, {150, 300}}, {{0, 1}, {1, 299}, {299, 300}}, {{0, 300}}}) {
    const std::vector<MergedSimulation> got = OverRanks(ranges);
    for (const MergedSimulation& m : got) {
      CHECK(m.quantiles == expected);
      CHECK(m.header.trials_from == 0);
      CHECK(m.header.trials_to == 300);
      CHECK(m.header.t_grid == whole.t_grid);
      CHECK(m.header.fallback_solves == whole.fallback_solves);
      CHECK(m.header.state_norm.empty());
      CHECK(m.header.seconds > 0.0);
    }
  }
}

TEST_CASE("ReducedSimulationRefusesPartsThatDoNotTileTheRun", "[simulate_reduce]") {
  CHECK_THROWS_AS(OverRanks({{0, 150}, {160, 300}}), InputError);  // a gap
  CHECK_THROWS_AS(OverRanks({{0, 150}, {140, 300}}), InputError);  // an overlap
  CHECK_THROWS_AS(OverRanks({{0, 150}, {150, 290}}), InputError);  // short of the run
  CHECK_THROWS_AS(OverRanks({{150, 300}, {0, 150}}), InputError);  // not in rank order
}

}  // namespace
}  // namespace simulate_reduce_test
}  // namespace boundcheck::shard
