#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <mutex>
#include <random>
#include <span>
#include <thread>
#include <vector>

#include "lib/distributed_quantile.h"
#include "lib/errors.h"
#include "lib/quantile.h"

namespace boundcheck::sim {
namespace distributed_quantile_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// P parts as P threads, each calling SelectOrderStatistics with its own share:
// the collective calls meet at a barrier (as MPI_Allgather would), so a part
// that made other calls than the others would hang or mismatch the lengths.
class ThreadedParts {
 public:
  explicit ThreadedParts(int parts) : slots_(static_cast<std::size_t>(parts)) {}

  SelectionReduce ReduceOf(int part) {
    return {[this, part](std::vector<std::int64_t> v) {
              std::vector<std::uint64_t> bits(v.begin(), v.end());
              const std::vector<std::uint64_t> r = Meet(part, std::move(bits), true);
              return std::vector<std::int64_t>(r.begin(), r.end());
            },
            [this, part](std::vector<std::uint64_t> v) { return Meet(part, std::move(v), false); }};
  }
  int calls() const { return calls_; }

 private:
  std::vector<std::uint64_t> Meet(int part, std::vector<std::uint64_t> mine, bool sum) {
    std::unique_lock<std::mutex> lock(mutex_);
    slots_[static_cast<std::size_t>(part)] = std::move(mine);
    const long generation = generation_;
    if (++arrived_ == static_cast<int>(slots_.size())) {
      result_.clear();
      if (sum) {
        result_.assign(slots_[0].size(), 0);
        for (const std::vector<std::uint64_t>& s : slots_) {
          REQUIRE(s.size() == result_.size());  // every part sums a vector of the same length
          for (std::size_t i = 0; i < s.size(); ++i) result_[i] += s[i];
        }
      } else {
        for (const std::vector<std::uint64_t>& s : slots_) result_.insert(result_.end(), s.begin(), s.end());
      }
      arrived_ = 0;
      ++generation_;
      ++calls_;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return generation_ != generation; });
    }
    return result_;  // copied under the lock, before any part can start the next call
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::vector<std::uint64_t>> slots_;
  std::vector<std::uint64_t> result_;
  int arrived_ = 0;
  long generation_ = 0;
  int calls_ = 0;
};

using Column = std::vector<double>;

// The answer from one place: the whole column sorted (NaN last).
Column Sorted(Column all) {
  std::sort(all.begin(), all.end(), [](double a, double b) {
    return !std::isnan(a) && (std::isnan(b) || a < b);
  });
  return all;
}

// The same number: bit for bit, except that any NaN equals any NaN and -0 equals +0.
bool Same(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (a == 0.0 && b == 0.0) return true;
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Splits `all` into parts at `cuts` (ascending positions; empty parts allowed).
std::vector<Column> Split(const Column& all, const std::vector<std::size_t>& cuts) {
  std::vector<Column> parts;
  std::size_t from = 0;
  for (const std::size_t c : cuts) {
    parts.emplace_back(all.begin() + static_cast<std::ptrdiff_t>(from), all.begin() + static_cast<std::ptrdiff_t>(c));
    from = c;
  }
  parts.emplace_back(all.begin() + static_cast<std::ptrdiff_t>(from), all.end());
  return parts;
}

// Every rank of `all` that `ranks` lists, selected over `cuts`' parts (one
// thread each, all columns' targets at once), against the sorted column;
// returns the number of collective calls.
int CheckSelection(const std::vector<Column>& columns, const std::vector<std::size_t>& cuts,
                   const std::vector<std::vector<std::int64_t>>& ranks) {
  std::vector<std::vector<Column>> parts;  // parts[c][part]
  for (const Column& c : columns) parts.push_back(Split(c, cuts));
  const int n = static_cast<int>(cuts.size()) + 1;
  std::vector<SelectionTarget> targets;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    for (const std::int64_t k : ranks[c]) targets.push_back({c, k});
  }
  ThreadedParts threaded(n);
  std::vector<std::vector<double>> got(static_cast<std::size_t>(n));
  {
    std::vector<std::jthread> threads;
    for (int p = 0; p < n; ++p) {
      threads.emplace_back([&, p] {
        std::vector<std::span<const double>> mine;
        for (const std::vector<Column>& c : parts) mine.emplace_back(c[static_cast<std::size_t>(p)]);
        got[static_cast<std::size_t>(p)] = SelectOrderStatistics(mine, targets, threaded.ReduceOf(p));
      });
    }
  }
  // One process holding everything gives the same.
  std::vector<std::span<const double>> whole;
  for (const Column& c : columns) whole.emplace_back(c);
  const std::vector<double> local = SelectOrderStatistics(whole, targets, LocalReduce());
  std::vector<Column> sorted;
  for (const Column& c : columns) sorted.push_back(Sorted(c));
  for (std::size_t j = 0; j < targets.size(); ++j) {
    const double expected = sorted[targets[j].column][static_cast<std::size_t>(targets[j].rank)];
    INFO("column " << targets[j].column << ", rank " << targets[j].rank << ": expected " << expected);
    CHECK(Same(local[j], expected));
    for (int p = 0; p < n; ++p) {
      INFO("part " << p << " got " << got[static_cast<std::size_t>(p)][j]);
      CHECK(Same(got[static_cast<std::size_t>(p)][j], expected));
    }
  }
  return threaded.calls();
}

std::vector<std::int64_t> AllRanks(std::size_t n) {
  std::vector<std::int64_t> r;
  for (std::size_t k = 0; k < n; ++k) r.push_back(static_cast<std::int64_t>(k));
  return r;
}

// Ranks spread over [0, n): the ends, the quartiles and a few around the median.
std::vector<std::int64_t> SomeRanks(std::int64_t n) {
  std::vector<std::int64_t> r = {0, n / 4, n / 2 - 1, n / 2, n / 2 + 1, 9 * n / 10, n - 1};
  for (std::int64_t& k : r) k = std::clamp<std::int64_t>(k, 0, n - 1);
  return r;
}

TEST_CASE("DistributedSelectionEqualsTheGatheredSortOnSmallAdversarialColumns",
          "[distributed_quantile]") {
  // Small columns are pooled at once: every rank, every split shape.
  const std::vector<Column> columns = {
      {3.0, 1.0, 2.0, 1.0, 3.0, 1.0, 2.0, 0.0, -0.0, 5.0},           // ties, -0 and +0
      {kNan, 1.0, kInf, -kInf, kNan, 0.5, -2.0, kInf, 7.0, -0.0},    // NaN above +inf
      {4.25, 4.25, 4.25, 4.25, 4.25, 4.25, 4.25, 4.25, 4.25, 4.25},  // all equal
      {1e-300, 5e-324, -5e-324, 1e300, -1e300, 2.0, 2.0, 3.0, 1.0, 0.0}};
  std::vector<std::vector<std::int64_t>> ranks(columns.size(), AllRanks(10));
  for (const std::vector<std::size_t>& cuts : std::vector<std::vector<std::size_t>>{
           {}, {5}, {0}, {10}, {1}, {9}, {3, 3, 7}, {0, 0, 10}, {2, 4, 6, 8}}) {
    INFO("cuts " << cuts.size());
    CheckSelection(columns, cuts, ranks);
  }
}

TEST_CASE("DistributedSelectionEqualsTheGatheredSortOnLargeColumnsOverSeveralRounds",
          "[distributed_quantile]") {
  // Columns above kSelectionGatherLimit: brackets from samples, then counts.
  // Two halves of 2048 x 29 values: each part samples every 29th of its values
  // in the first round (4096 over both).
  constexpr std::size_t n = 2 * 2048 * 29;
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Column random(n), few(n), equal(n, 0.125), sorted(n), periodic(n), special(n);
  for (std::size_t i = 0; i < n; ++i) {
    random[i] = u(rng);
    few[i] = static_cast<double>(rng() % 3);  // three values, each ~40000 times
    sorted[i] = static_cast<double>(i / 7);    // ascending: every part holds one range
    // Every 29th value is huge: a sample taken with a stride of 29 sees only those.
    periodic[i] = i % 29 == 0 ? 1e9 + static_cast<double>(i) : u(rng);
    const std::uint64_t r = rng() % 10;
    special[i] = r == 0 ? kNan : (r == 1 ? kInf : (r == 2 ? -kInf : (r == 3 ? -0.0 : u(rng))));
  }
  std::reverse(sorted.begin() + n / 2, sorted.end());
  const std::vector<Column> columns = {random, few, equal, sorted, periodic, special};
  std::vector<std::vector<std::int64_t>> ranks(columns.size(), SomeRanks(n));
  const int calls_even = CheckSelection(columns, {n / 2}, ranks);
  INFO("collective calls: " << calls_even);
  // 1 + (concat, sum) per round: a few rounds, not one per halving.
  CHECK(calls_even <= 1 + 2 * 6);
  // The sizes known: one call fewer, the same values (checked inside).
  std::vector<std::span<const double>> whole;
  for (const Column& c : columns) whole.emplace_back(c);
  std::vector<SelectionTarget> targets;
  for (std::size_t c = 0; c < columns.size(); ++c) targets.push_back({c, static_cast<std::int64_t>(n / 2)});
  CHECK(SelectOrderStatistics(whole, targets, LocalReduce(), static_cast<std::int64_t>(n)) ==
        SelectOrderStatistics(whole, targets, LocalReduce()));
  CheckSelection(columns, {0}, ranks);              // the first part empty
  CheckSelection(columns, {n}, ranks);              // the last part empty
  CheckSelection(columns, {17, 17, n - 3}, ranks);  // uneven, one empty, one tiny
}

TEST_CASE("DistributedQuantilesEqualQuantilesOfTheWholeColumn", "[distributed_quantile]") {
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> e(1.0);
  for (const std::size_t n : {1, 2, 3, 10, 100, 20000, 70001}) {
    Column all(n);
    for (double& v : all) v = std::floor(8.0 * e(rng)) / 8.0;  // ties at every size
    const std::vector<Column> parts = Split(all, {n / 3, n / 3 + 1});
    std::vector<std::span<const double>> whole = {std::span<const double>(all)};
    const double ps[] = {0.0, 0.07, 0.5, 0.9, 1.0};
    const std::vector<double> expected = Quantiles(all, ps, QuantileDefinition::kInverseEcdf);
    CHECK(DistributedQuantiles(whole, ps, LocalReduce())[0] == expected);
    ThreadedParts threaded(3);
    std::vector<std::vector<double>> got(3);
    {
      std::vector<std::jthread> threads;
      for (int p = 0; p < 3; ++p) {
        threads.emplace_back([&, p] {
          const std::vector<std::span<const double>> mine = {
              std::span<const double>(parts[static_cast<std::size_t>(p)])};
          got[static_cast<std::size_t>(p)] = DistributedQuantiles(mine, ps, threaded.ReduceOf(p))[0];
        });
      }
    }
    for (const std::vector<double>& g : got) CHECK(g == expected);
  }
}

TEST_CASE("DistributedSelectionRefusesAnEmptyColumnAndARankOutside", "[distributed_quantile]") {
  const Column values = {1.0, 2.0};
  const std::vector<std::span<const double>> one = {std::span<const double>(values)};
  const std::vector<std::span<const double>> none = {std::span<const double>()};
  const double ps[] = {0.5};
  CHECK_THROWS_AS(DistributedQuantiles(none, ps, LocalReduce()), InputError);
  const double bad[] = {1.5};
  CHECK_THROWS_AS(DistributedQuantiles(one, bad, LocalReduce()), InputError);
  CHECK_THROWS_AS(SelectOrderStatistics(one, {{0, 2}}, LocalReduce()), InputError);
  CHECK_THROWS_AS(SelectOrderStatistics(one, {{0, -1}}, LocalReduce()), InputError);
  CHECK_THROWS_AS(SelectOrderStatistics(one, {{1, 0}}, LocalReduce()), InputError);
}

}  // namespace
}  // namespace distributed_quantile_test
}  // namespace boundcheck::sim
