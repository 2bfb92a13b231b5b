#include "app/shard/result_h5.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <span>

#include "app/shard/shard_file.h"  // kMaxRangeTotal
#include "lib/errors.h"
#include "lib/parallel.h"  // kMaxThreads
#include "lib/plant_file.h"
#include "lib/sim/finite_check.h"
#include "lib/untrusted_json.h"
#include "lib/sim/philox.h"
#include "lib/quantile.h"

namespace boundcheck::shard {

namespace {

sim::Mode ModeFromString(const std::string& text, const std::string& where) {
  if (const std::optional<sim::Mode> mode = sim::ModeFromString(text)) return *mode;
  throw InputError(fmt::format("{}: mode is '{}', not a simulation mode", where, text));
}

sim::BoundQuantity QuantityFromString(const std::string& text, const std::string& where) {
  for (sim::BoundQuantity q :
       {sim::BoundQuantity::kStateNorm, sim::BoundQuantity::kSubsampledStateNorm,
        sim::BoundQuantity::kEstimationError}) {
    if (text == sim::ToString(q)) return q;
  }
  throw InputError(fmt::format("{}: curve quantity '{}' is unknown", where, text));
}

void WriteHeader(const H5Group& g, const sim::Result& r, std::int64_t from, std::int64_t to) {
  g.SetString("plant_name", r.problem_name);
  g.SetString("mode", sim::ToString(r.mode));
  g.SetInt("n", r.n);
  g.SetInt("m", r.m);
  g.SetInt("kappa", r.kappa);
  g.SetUint("seed", r.seed);
  g.SetInt("trials", r.trials);
  g.SetInt("trials_from", from);
  g.SetInt("trials_to", to);
  g.SetInt("horizon", r.horizon);
  g.SetString("disturbance_law", r.disturbance_law);
  g.SetInt("outside_assumption_1", r.outside_assumption_1 ? 1 : 0);
  g.SetString("version", BOUNDCHECK_VERSION);
  g.SetString("quantile_definition", sim::ToString(sim::QuantileDefinition::kInverseEcdf));
  g.SetString("kernel", r.kernel);
  nlohmann::json names = nlohmann::json::array(), quantities = nlohmann::json::array();
  std::vector<std::int64_t> starts;
  for (const sim::ViolationRecord& v : r.violations) {
    names.push_back(v.name);
    quantities.push_back(sim::ToString(v.quantity));
    starts.push_back(v.start);
  }
  g.SetString("curve_names", names.dump());
  g.SetString("curve_quantities", quantities.dump());
  g.SetInts("curve_starts", starts);
  g.WriteInts("t", r.t_grid);
  g.WriteInts("tau", r.tau_grid);
}

// An integer attribute in [lo, hi] ("<where>: attribute 'n' is 0, but must be in [1, 4096]").
std::int64_t IntIn(const H5Group& g, const char* name, std::int64_t lo, std::int64_t hi) {
  const std::int64_t v = g.GetInt(name);
  if (v < lo || v > hi) {
    throw InputError(fmt::format("{}: attribute '{}' is {}, but must be in [{}, {}]", g.where(),
                                 name, v, lo, hi));
  }
  return v;
}

// A grid attribute: strictly increasing values in [0, hi].
void RequireGrid(const std::vector<std::int64_t>& grid, std::int64_t hi, const char* name,
                 const std::string& where) {
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (grid[i] < 0 || grid[i] > hi || (i > 0 && grid[i] <= grid[i - 1])) {
      throw InputError(fmt::format("{}: dataset '{}'[{}] is {}, but the grid must increase "
                                   "strictly within [0, {}]",
                                   where, name, i, grid[i], hi));
    }
  }
}

// A JSON list of at most kMaxCurves strings.
constexpr std::size_t kMaxCurves = 1024;
std::vector<std::string> StringList(const H5Group& g, const char* name) {
  const nlohmann::json j =
      ParseUntrustedJson(g.GetString(name, 1 << 20), fmt::format("{} attribute '{}'", g.where(), name));
  if (!j.is_array() || j.size() > kMaxCurves) {
    throw InputError(fmt::format("{}: attribute '{}' is not a list of at most {} strings, but must "
                                 "be one",
                                 g.where(), name, kMaxCurves));
  }
  std::vector<std::string> out;
  for (const nlohmann::json& v : j) {
    if (!v.is_string()) {
      throw InputError(fmt::format("{}: attribute '{}' holds {}, but must hold strings only",
                                   g.where(), name, PrintableText(v.dump(), 40)));
    }
    out.push_back(v.get<std::string>());
  }
  return out;
}

sim::Result ReadHeader(const H5Group& g) {
  sim::Result r;
  r.problem_name = g.GetShortText("plant_name");
  r.mode = ModeFromString(g.GetShortText("mode"), g.where());
  r.n = static_cast<int>(IntIn(g, "n", 1, kMaxDimension));
  r.m = static_cast<int>(IntIn(g, "m", 1, kMaxDimension));
  r.kappa = static_cast<int>(IntIn(g, "kappa", 1, r.n));
  r.seed = g.GetUint("seed");
  r.trials = IntIn(g, "trials", 1, kMaxRangeTotal);
  r.trials_from = g.GetInt("trials_from");
  r.trials_to = g.GetInt("trials_to");
  r.horizon = IntIn(g, "horizon", 1, sim::kMaxStreamSteps);
  r.disturbance_law = g.GetShortText("disturbance_law");
  r.outside_assumption_1 = IntIn(g, "outside_assumption_1", 0, 1) != 0;
  r.kernel = g.GetShortText("kernel");
  if (g.HasAttribute("threads")) {
    r.threads = static_cast<int>(IntIn(g, "threads", 0, kMaxThreads));
    r.seconds = g.GetDouble("seconds");
    r.fallback_solves = IntIn(g, "fallback_solves", 0, std::numeric_limits<std::int64_t>::max());
    if (!(r.seconds >= 0.0 && r.seconds < 1e12)) {
      throw InputError(fmt::format("{}: attribute 'seconds' is {}, but must be finite and >= 0",
                                   g.where(), r.seconds));
    }
  }
  if (r.trials_from < 0 || r.trials_to < r.trials_from || r.trials_to > r.trials) {
    throw InputError(fmt::format("{}: trial range [{}, {}) of {} is not a range, but must be one "
                                 "with 0 <= from <= to <= trials",
                                 g.where(), r.trials_from, r.trials_to, r.trials));
  }
  const std::vector<std::string> names = StringList(g, "curve_names");
  const std::vector<std::string> quantities = StringList(g, "curve_quantities");
  const std::vector<std::int64_t> starts = g.GetInts("curve_starts", kMaxCurves);
  if (names.size() != starts.size() || quantities.size() != starts.size()) {
    throw InputError(fmt::format("{}: the curve attributes hold {} names, {} quantities and {} "
                                 "starts, but must hold as many of each",
                                 g.where(), names.size(), quantities.size(), starts.size()));
  }
  for (std::size_t c = 0; c < starts.size(); ++c) {
    sim::ViolationRecord v;
    v.name = names[c];
    v.quantity = QuantityFromString(quantities[c], g.where());
    v.start = starts[c];
    if (v.start < 0 || v.start > r.horizon) {
      throw InputError(fmt::format("{}: curve_starts[{}] is {}, but must be in [0, horizon = {}]",
                                   g.where(), c, v.start, r.horizon));
    }
    r.violations.push_back(std::move(v));
  }
  r.t_grid = g.ReadInts("t");
  r.tau_grid = g.ReadInts("tau");
  RequireGrid(r.t_grid, r.horizon, "t", g.where());
  RequireGrid(r.tau_grid, r.horizon / r.kappa, "tau", g.where());
  if (r.t_grid.empty()) {
    throw InputError(g.where() + ": dataset 't' is empty, but the t-grid must have a point");
  }
  return r;
}

// A column of norms: never negative (NaN and inf are the run's own failure,
// found by sim::RequireFinite).
void RequireNorms(std::span<const double> values, const char* name, std::int64_t col,
                  const std::string& where) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i] < 0.0) {
      throw InputError(fmt::format("{}: dataset '{}'[{}, {}] is {}, but must be >= 0 (a norm)",
                                   where, name, i, col, values[i]));
    }
  }
}

void RequireShape(const H5Matrix& m, std::int64_t rows, std::int64_t cols, const std::string& what,
                  const std::string& where) {
  if (m.rows() != rows || m.cols() != cols) {
    throw InputError(fmt::format("{}: dataset {} is {} x {}, but the attributes say {} x {}", where,
                                 what, m.rows(), m.cols(), rows, cols));
  }
}

}  // namespace

ResultWriter::ResultWriter(const H5Group& group, const sim::Result& layout, std::int64_t from,
                           std::int64_t to)
    : group_(group), from_(from), to_(to), next_(from) {
  WriteHeader(group, layout, from, to);
  const std::int64_t rows = to - from;
  const auto times = static_cast<std::int64_t>(layout.t_grid.size());
  state_ = std::make_unique<H5Matrix>(H5Matrix::Create(group, "state_norm", rows, times));
  subsampled_ = std::make_unique<H5Matrix>(H5Matrix::Create(
      group, "subsampled_state_norm", rows, static_cast<std::int64_t>(layout.tau_grid.size())));
  if (!layout.estimation_error.empty()) {
    estimation_ =
        std::make_unique<H5Matrix>(H5Matrix::Create(group, "estimation_error", rows, times));
  }
  max_u_ = std::make_unique<H5Matrix>(
      H5Matrix::Create(group, "max_abs_u", rows, 1, H5Matrix::Type::kDouble, true));
  if (!layout.violations.empty()) {
    first_violation_ = std::make_unique<H5Matrix>(H5Matrix::Create(
        group, "first_violation", rows, static_cast<std::int64_t>(layout.violations.size()),
        H5Matrix::Type::kInt64));
  }
}

void ResultWriter::Append(const sim::Result& chunk) {
  if (chunk.trials_from != next_ || chunk.trials_to > to_) {
    throw InputError(fmt::format("ResultWriter: rows [{}, {}) do not follow row {} of [{}, {})",
                                 chunk.trials_from, chunk.trials_to, next_, from_, to_));
  }
  const std::int64_t row = chunk.trials_from - from_;
  for (std::size_t g = 0; g < chunk.t_grid.size(); ++g) {
    state_->WriteColumn(static_cast<std::int64_t>(g), row, chunk.StateNormAt(g));
    if (estimation_ && !chunk.estimation_error.empty()) {
      estimation_->WriteColumn(static_cast<std::int64_t>(g), row, chunk.EstimationErrorAt(g));
    }
  }
  for (std::size_t g = 0; g < chunk.tau_grid.size(); ++g) {
    subsampled_->WriteColumn(static_cast<std::int64_t>(g), row, chunk.SubsampledNormAt(g));
  }
  max_u_->WriteColumn(0, row, std::span<const double>(chunk.max_control_norm));
  for (std::size_t c = 0; c < chunk.violations.size(); ++c) {
    first_violation_->WriteColumn(
        static_cast<std::int64_t>(c), row,
        std::span<const std::int64_t>(chunk.violations[c].first_violation));
  }
  next_ = chunk.trials_to;
}

void ResultWriter::Finish(int threads, double seconds, std::int64_t fallback_solves) {
  if (next_ != to_) {
    throw InputError(
        fmt::format("ResultWriter: rows [{}, {}) written of [{}, {})", from_, next_, from_, to_));
  }
  group_.SetInt("threads", threads);
  group_.SetDouble("seconds", seconds);
  group_.SetInt("fallback_solves", fallback_solves);
}

sim::Result ReadResult(const H5Group& group) {
  sim::Result r = ReadHeader(group);
  const std::int64_t rows = r.count();
  const auto times = static_cast<std::int64_t>(r.t_grid.size());
  const auto taus = static_cast<std::int64_t>(r.tau_grid.size());
  const auto read_grid_major = [&](const char* name, std::int64_t cols) {
    const H5Matrix m = H5Matrix::Open(group, name);
    RequireShape(m, rows, cols, name, group.where());
    if (rows * cols > kMaxPartValues) {
      throw InputError(fmt::format("{}: dataset '{}' holds {} x {} values, but a part read whole "
                                   "must hold at most {}",
                                   group.where(), name, rows, cols, kMaxPartValues));
    }
    std::vector<double> out;
    out.reserve(static_cast<std::size_t>(rows * cols));
    for (std::int64_t g = 0; g < cols; ++g) {
      const std::vector<double> col = m.ReadColumn(g, 0, rows);
      RequireNorms(col, name, g, group.where());
      out.insert(out.end(), col.begin(), col.end());
    }
    return out;
  };
  r.state_norm = read_grid_major("state_norm", times);
  r.subsampled_norm = read_grid_major("subsampled_state_norm", taus);
  if (group.Has("estimation_error"))
    r.estimation_error = read_grid_major("estimation_error", times);
  r.max_control_norm = read_grid_major("max_abs_u", 1);
  if (!r.violations.empty()) {
    const H5Matrix m = H5Matrix::Open(group, "first_violation", H5Matrix::Type::kInt64);
    RequireShape(m, rows, static_cast<std::int64_t>(r.violations.size()), "first_violation",
                 group.where());
    for (std::size_t c = 0; c < r.violations.size(); ++c) {
      sim::ViolationRecord& v = r.violations[c];
      v.first_violation = m.ReadIntColumn(static_cast<std::int64_t>(c), 0, rows);
      for (std::int64_t i = 0; i < rows; ++i) {
        const std::int64_t t = v.first_violation[static_cast<std::size_t>(i)];
        if (t < -1 || t > r.horizon) {
          throw InputError(fmt::format("{}: dataset 'first_violation'[{}, {}] is {}, but must be "
                                       "-1 (none) or a time in [0, horizon = {}]",
                                       group.where(), i, c, t, r.horizon));
        }
        if (t >= 0) {
          v.violating_trials.push_back(r.trials_from + i);
        }
      }
    }
  }
  return r;
}

ResultColumns::ResultColumns(const H5Group& group)
    : header_(ReadHeader(group)),
      where_(group.where()),
      state_(H5Matrix::Open(group, "state_norm")),
      subsampled_(H5Matrix::Open(group, "subsampled_state_norm")),
      max_u_(H5Matrix::Open(group, "max_abs_u")) {
  const std::int64_t rows = header_.count();
  const auto times = static_cast<std::int64_t>(header_.t_grid.size());
  RequireShape(state_, rows, times, "state_norm", where_);
  RequireShape(subsampled_, rows, static_cast<std::int64_t>(header_.tau_grid.size()),
               "subsampled_state_norm", where_);
  RequireShape(max_u_, rows, 1, "max_abs_u", where_);
  if (group.Has("estimation_error")) {
    estimation_.emplace(H5Matrix::Open(group, "estimation_error"));
    RequireShape(*estimation_, rows, times, "estimation_error", where_);
  }
  if (!header_.violations.empty()) {
    first_violation_.emplace(H5Matrix::Open(group, "first_violation", H5Matrix::Type::kInt64));
    RequireShape(*first_violation_, rows, static_cast<std::int64_t>(header_.violations.size()),
                 "first_violation", where_);
  }
}

std::optional<NonFinite> ResultColumns::CheckValues() const {
  std::optional<NonFinite> first;
  const std::int64_t rows = header_.count();
  const auto note = [&](const char* quantity, std::int64_t t, std::int64_t i, double v) {
    const std::int64_t trial = header_.trials_from + i;
    if (!first || t < first->t || (t == first->t && trial < first->trial)) {
      first = NonFinite{quantity, trial, t, v};
    }
  };
  const auto scan = [&](const H5Matrix& m, const char* name, const char* quantity,
                        const std::vector<std::int64_t>& grid, std::int64_t step,
                        std::size_t from_g) {
    for (std::int64_t g = 0; g < m.cols(); ++g) {
      const std::vector<double> col = m.ReadColumn(g, 0, rows);
      RequireNorms(col, name, g, where_);
      if (static_cast<std::size_t>(g) < from_g) continue;
      for (std::int64_t i = 0; i < rows; ++i) {
        const double v = col[static_cast<std::size_t>(i)];
        if (!std::isfinite(v)) note(quantity, grid.empty() ? header_.horizon : grid[g] * step, i, v);
      }
    }
  };
  scan(state_, "state_norm", "|X_t|", header_.t_grid, 1, 0);
  scan(subsampled_, "subsampled_state_norm", "|Xbar_tau| = |X_{kappa tau}|", header_.tau_grid,
       header_.kappa, 0);
  if (estimation_) {
    scan(*estimation_, "estimation_error", "the estimation error ||thetahat_t - theta_*||",
         header_.t_grid, 1, 1);
  }
  scan(max_u_, "max_abs_u", "max_t |U_t|", {}, 1, 0);
  if (first_violation_) {
    for (std::int64_t c = 0; c < first_violation_->cols(); ++c) {
      const std::vector<std::int64_t> col = first_violation_->ReadIntColumn(c, 0, rows);
      for (std::size_t i = 0; i < col.size(); ++i) {
        if (col[i] < -1 || col[i] > header_.horizon) {
          throw InputError(fmt::format("{}: dataset 'first_violation'[{}, {}] is {}, but must be "
                                       "-1 (none) or a time in [0, horizon = {}]",
                                       where_, i, c, col[i], header_.horizon));
        }
      }
    }
  }
  return first;
}

[[noreturn]] void ThrowNonFinite(const NonFinite& f, const sim::Result& r) {
  throw sim::NonFiniteError(
      fmt::format("{} of trial {} is {} at t = {} (seed {}, horizon {}, mode {}); no statistic of "
                  "this run can be trusted",
                  f.quantity, f.trial, f.value, f.t, r.seed, r.horizon, sim::ToString(r.mode)),
      f.quantity, f.trial, f.t, f.value);
}

std::vector<double> ResultColumns::StateNorm(std::size_t g) const {
  return state_.ReadColumn(static_cast<std::int64_t>(g), 0, header_.count());
}
std::vector<double> ResultColumns::SubsampledNorm(std::size_t g) const {
  return subsampled_.ReadColumn(static_cast<std::int64_t>(g), 0, header_.count());
}

}  // namespace boundcheck::shard
