#include "lib/distributed_quantile.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "lib/errors.h"
#include "lib/quantile.h"
#include "lib/require.h"

namespace boundcheck::sim {

namespace {

using Key = std::uint64_t;
constexpr Key kSignBit = Key{1} << 63;
constexpr Key kNanKey = ~Key{0};
constexpr Key kPositiveInfinityBits = 0x7ff0000000000000;

// The order of lib/quantile.h as unsigned integers: -inf < ... < -0 = +0 < ... <
// +inf < NaN (every NaN the same key).
// Branch-free (the passes over a column are most of the selection's time).
Key KeyOf(double v) {
  Key u = std::bit_cast<Key>(v);
  u = u == kSignBit ? 0 : u;  // -0 ties +0
  const Key negative = static_cast<Key>(static_cast<std::int64_t>(u) >> 63);
  const Key key = u ^ (negative | kSignBit);  // ~u if negative, else u with the sign bit set
  return (u & ~kSignBit) > kPositiveInfinityBits ? kNanKey : key;
}

double ValueOf(Key k) {
  if (k == kNanKey) return std::numeric_limits<double>::quiet_NaN();
  return std::bit_cast<double>((k & kSignBit) != 0 ? (k & ~kSignBit) : ~k);
}

// Values of a column pooled per round: a few thousand per open order statistic.
constexpr std::int64_t kRoundSample = 4096;

// One order statistic being found. The bracket [lo, hi] (keys) holds it: `below`
// values of the column (over all parts) lie under lo, `inside` in the bracket.
struct Search {
  std::int64_t rank = 0;
  Key lo = 0, hi = kNanKey;
  std::int64_t below = 0, inside = 0;
  bool done = false;
  double value = 0.0;
  // This part's values in the bracket; while `whole`, they are the whole column
  // (not copied).
  bool whole = true;
  std::vector<Key> mine;
  Key p_lo = 0, p_hi = 0;  // this round's pivots
  std::vector<Key> between;  // this part's candidates strictly between them
};

// This part's candidates of `s`: calls f(key) for each, in storage order.
template <class F>
void ForEachCandidate(const Search& s, std::span<const double> column, F&& f) {
  if (s.whole) {
    for (const double v : column) f(KeyOf(v));
  } else {
    for (const Key k : s.mine) f(k);
  }
}

std::size_t LocalCount(const Search& s, std::span<const double> column) {
  return s.whole ? column.size() : s.mine.size();
}

// The keys of this part's candidates at `count` evenly spaced positions.
void AppendSample(const Search& s, std::span<const double> column, std::size_t count,
                  std::vector<Key>& out) {
  const std::size_t c = LocalCount(s, column);
  for (std::size_t i = 0; i < count; ++i) {
    // floor(i c / count) without overflow: c = q count + r.
    const std::size_t at = i * (c / count) + i * (c % count) / count;
    out.push_back(s.whole ? KeyOf(column[at]) : s.mine[at]);
  }
}

// One pass over n candidates (key(i) the i-th): the counts below and up to lo
// and hi, and into `buf` those strictly between. Counters in locals, so that the
// stores to buf (uint64, which may alias int64) do not force them to memory.
struct PassCounts {
  std::int64_t lt_lo = 0, le_lo = 0, lt_hi = 0, le_hi = 0;
  std::size_t between = 0;
};
template <class Load>
PassCounts CountPass(std::size_t n, Load key, Key lo, Key hi, Key* buf) {
  std::size_t lt_lo = 0, le_lo = 0, lt_hi = 0, le_hi = 0, between = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Key k = key(i);
    lt_lo += static_cast<std::size_t>(k < lo);
    le_lo += static_cast<std::size_t>(k <= lo);
    lt_hi += static_cast<std::size_t>(k < hi);
    le_hi += static_cast<std::size_t>(k <= hi);
    buf[between] = k;
    between += static_cast<std::size_t>((k > lo) & (k < hi));
  }
  return {static_cast<std::int64_t>(lt_lo), static_cast<std::int64_t>(le_lo),
          static_cast<std::int64_t>(lt_hi), static_cast<std::int64_t>(le_hi), between};
}

// Keeps only this part's candidates of `s` in [lo, hi].
void Narrow(Search& s, std::span<const double> column, Key lo, Key hi) {
  std::vector<Key> kept;
  ForEachCandidate(s, column, [&](Key k) {
    if (k >= lo && k <= hi) kept.push_back(k);
  });
  s.mine = std::move(kept);
  s.whole = false;
}

}  // namespace

SelectionReduce LocalReduce() {
  return {[](std::vector<std::int64_t> v) { return v; },
          [](std::vector<std::uint64_t> v) { return v; }};
}

namespace {

// Every column's size over all parts (a collective call unless `total` is known).
std::vector<std::int64_t> TotalsOf(const std::vector<std::span<const double>>& columns,
                                   const SelectionReduce& reduce, std::int64_t total) {
  if (total >= 0) return std::vector<std::int64_t>(columns.size(), total);
  std::vector<std::int64_t> sizes;
  for (const std::span<const double> c : columns) sizes.push_back(static_cast<std::int64_t>(c.size()));
  return reduce.sum(std::move(sizes));
}

std::vector<double> Select(const std::vector<std::span<const double>>& columns,
                           const std::vector<SelectionTarget>& targets,
                           const SelectionReduce& reduce, const std::vector<std::int64_t>& totals) {
  std::vector<Search> searches(targets.size());
  for (std::size_t j = 0; j < targets.size(); ++j) {
    const SelectionTarget& t = targets[j];
    if (t.column >= columns.size()) {
      RejectValue("SelectOrderStatistics", "a target's column", t.column,
                  fmt::format("below the number of columns, {}", columns.size()));
    }
    const std::int64_t n = totals[t.column];
    if (t.rank < 0 || t.rank >= n) {
      RejectValue("SelectOrderStatistics", "a target's rank", t.rank,
                  fmt::format("in [0, {}) (the size of column {} over all parts)", n, t.column));
    }
    searches[j].rank = t.rank;
    searches[j].inside = n;
  }
  const auto column_of = [&](std::size_t j) { return columns[targets[j].column]; };
  for (;;) {
    std::vector<std::size_t> open;
    for (std::size_t j = 0; j < searches.size(); ++j) {
      if (!searches[j].done) open.push_back(j);
    }
    if (open.empty()) break;
    // A search still on its whole column, sampled, after another of the same
    // column: the same sample (every part decides alike), sent once.
    const auto shares_previous = [&](std::size_t i) {
      if (i == 0) return false;
      const Search& s = searches[open[i]];
      const Search& prev = searches[open[i - 1]];
      return s.whole && prev.whole && s.inside > kSelectionGatherLimit &&
             prev.inside > kSelectionGatherLimit &&
             targets[open[i]].column == targets[open[i - 1]].column;
    };
    // This part's message: per open search, its candidates (a small bracket) or a
    // sample of them, each preceded by its length.
    std::vector<Key> message;
    for (std::size_t i = 0; i < open.size(); ++i) {
      if (shares_previous(i)) continue;
      const std::size_t j = open[i];
      const Search& s = searches[j];
      const std::size_t c = LocalCount(s, column_of(j));
      std::size_t count = c;
      if (s.inside > kSelectionGatherLimit) {
        // A share of kRoundSample proportional to this part's candidates (>= 1 if any).
        count = static_cast<std::size_t>(
            (c * static_cast<std::size_t>(kRoundSample) + static_cast<std::size_t>(s.inside) - 1) /
            static_cast<std::size_t>(s.inside));
        count = std::min(count, c);
      }
      message.push_back(count);
      AppendSample(s, column_of(j), count, message);
    }
    const std::vector<Key> all = reduce.concat(std::move(message));
    std::vector<std::vector<Key>> pooled(open.size());
    for (std::size_t at = 0; at < all.size();) {
      for (std::size_t i = 0; i < open.size(); ++i) {
        if (shares_previous(i)) continue;
        const std::size_t len = static_cast<std::size_t>(all.at(at++));
        BOUNDCHECK_ASSERT(at + len <= all.size(), "SelectOrderStatistics: a truncated message");
        pooled[i].insert(pooled[i].end(), all.begin() + static_cast<std::ptrdiff_t>(at),
                         all.begin() + static_cast<std::ptrdiff_t>(at + len));
        at += len;
      }
    }
    for (std::size_t i = 0; i < open.size(); ++i) {
      if (shares_previous(i)) pooled[i] = pooled[i - 1];
    }
    // Pooled brackets: select. Sampled ones: two pivots each, then count.
    std::vector<std::size_t> counted;
    std::vector<std::int64_t> counts;
    std::vector<Key> scratch, column_keys;
    std::size_t keys_column = columns.size();  // the column whose keys column_keys holds
    for (std::size_t i = 0; i < open.size(); ++i) {
      Search& s = searches[open[i]];
      std::vector<Key>& p = pooled[i];
      const std::int64_t t = s.rank - s.below;
      if (s.inside <= kSelectionGatherLimit) {
        BOUNDCHECK_ASSERT(static_cast<std::int64_t>(p.size()) == s.inside,
                          "SelectOrderStatistics: the parts' candidates do not add up");
        std::nth_element(p.begin(), p.begin() + t, p.end());
        s.value = ValueOf(p[static_cast<std::size_t>(t)]);
        s.done = true;
        s.mine = {};
        continue;
      }
      BOUNDCHECK_ASSERT(!p.empty(), "SelectOrderStatistics: an empty sample");
      std::sort(p.begin(), p.end());
      const double size = static_cast<double>(p.size());
      // The rank's place in the sample has standard deviation <= sqrt(size) / 2:
      // the pivots lie +-4 of those around it.
      const double pos = (static_cast<double>(t) + 0.5) / static_cast<double>(s.inside) * size;
      const double margin = 2.0 * std::sqrt(size) + 1.0;
      const double a = std::floor(pos - margin), b = std::ceil(pos + margin);
      s.p_lo = p[a <= 0.0 ? 0 : static_cast<std::size_t>(std::min(a, size - 1.0))];
      s.p_hi = p[b >= size - 1.0 ? p.size() - 1 : static_cast<std::size_t>(std::max(b, 0.0))];
      // This part's candidates below and up to each pivot, in one branch-free
      // pass that also keeps those between the pivots (the likely next bracket).
      const std::span<const double> column = column_of(open[i]);
      const std::size_t c = LocalCount(s, column);
      scratch.resize(std::max(scratch.size(), c));
      const Key* keys = s.mine.data();
      if (s.whole) {
        // The column's keys once for its targets (consecutive in `targets` when
        // they come from DistributedQuantiles).
        if (keys_column != targets[open[i]].column) {
          keys_column = targets[open[i]].column;
          column_keys.resize(column.size());
          for (std::size_t k = 0; k < column.size(); ++k) column_keys[k] = KeyOf(column[k]);
        }
        keys = column_keys.data();
      }
      const PassCounts pc =
          CountPass(c, [keys](std::size_t k) { return keys[k]; }, s.p_lo, s.p_hi, scratch.data());
      s.between.assign(scratch.data(), scratch.data() + pc.between);
      counted.push_back(open[i]);
      counts.insert(counts.end(), {pc.lt_lo, pc.le_lo, pc.lt_hi, pc.le_hi});
    }
    if (counted.empty()) continue;
    const std::vector<std::int64_t> sums = reduce.sum(std::move(counts));
    for (std::size_t i = 0; i < counted.size(); ++i) {
      Search& s = searches[counted[i]];
      const std::span<const double> column = column_of(counted[i]);
      const std::int64_t lt_lo = sums[4 * i], le_lo = sums[4 * i + 1];
      const std::int64_t lt_hi = sums[4 * i + 2], le_hi = sums[4 * i + 3];
      const std::int64_t t = s.rank - s.below;
      bool kept = false;  // the new bracket is (p_lo, p_hi): this part's candidates are kept
      if (t >= lt_lo && t < le_lo) {
        s.value = ValueOf(s.p_lo);
        s.done = true;
      } else if (t >= lt_hi && t < le_hi) {
        s.value = ValueOf(s.p_hi);
        s.done = true;
      } else if (t < lt_lo) {  // some value lies below p_lo, so p_lo > lo
        s.hi = s.p_lo - 1;
        s.inside = lt_lo;
      } else if (t < lt_hi) {  // between the pivots (p_lo < p_hi, both excluded)
        s.lo = s.p_lo + 1;
        s.hi = s.p_hi - 1;
        s.below += le_lo;
        s.inside = lt_hi - le_lo;
        s.mine = std::move(s.between);
        s.whole = false;
        kept = true;
      } else {  // above p_hi, so p_hi < hi
        s.lo = s.p_hi + 1;
        s.below += le_hi;
        s.inside -= le_hi;
      }
      if (s.done) {
        s.mine = {};
      } else if (!kept) {
        Narrow(s, column, s.lo, s.hi);
      }
      s.between = {};
    }
  }
  std::vector<double> out;
  out.reserve(searches.size());
  for (const Search& s : searches) out.push_back(s.value);
  return out;
}

}  // namespace

std::vector<double> SelectOrderStatistics(const std::vector<std::span<const double>>& columns,
                                          const std::vector<SelectionTarget>& targets,
                                          const SelectionReduce& reduce, std::int64_t total) {
  return Select(columns, targets, reduce, TotalsOf(columns, reduce, total));
}

std::vector<std::vector<double>> DistributedQuantiles(
    const std::vector<std::span<const double>>& columns, std::span<const double> ps,
    const SelectionReduce& reduce, std::int64_t total) {
  for (const double p : ps) RequireInInterval("Quantile", "p", p, {0.0, 1.0});
  const std::vector<std::int64_t> totals = TotalsOf(columns, reduce, total);
  std::vector<SelectionTarget> targets;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    RequireAtLeast("Quantile", "the sample size", totals[c], 1);
    for (const double p : ps) {
      const std::size_t k = InverseEcdfRank(static_cast<std::size_t>(totals[c]), p);
      targets.push_back({c, static_cast<std::int64_t>(k) - 1});
    }
  }
  const std::vector<double> values = Select(columns, targets, reduce, totals);
  std::vector<std::vector<double>> out(columns.size());
  for (std::size_t j = 0; j < targets.size(); ++j) out[targets[j].column].push_back(values[j]);
  return out;
}

}  // namespace boundcheck::sim
