#include "app/shard/result_h5.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "lib/errors.h"
#include "lib/sim/quantile.h"

namespace boundcheck::shard {

namespace {

sim::Mode ModeFromString(const std::string& text, const std::string& where) {
  for (sim::Mode m :
       {sim::Mode::kAlgorithm1, sim::Mode::kUncontrolled, sim::Mode::kFrozenEstimate}) {
    if (text == sim::ToString(m)) return m;
  }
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

sim::Result ReadHeader(const H5Group& g) {
  sim::Result r;
  r.problem_name = g.GetString("plant_name");
  r.mode = ModeFromString(g.GetString("mode"), g.where());
  r.n = static_cast<int>(g.GetInt("n"));
  r.m = static_cast<int>(g.GetInt("m"));
  r.kappa = static_cast<int>(g.GetInt("kappa"));
  r.seed = g.GetUint("seed");
  r.trials = g.GetInt("trials");
  r.trials_from = g.GetInt("trials_from");
  r.trials_to = g.GetInt("trials_to");
  r.horizon = g.GetInt("horizon");
  r.disturbance_law = g.GetString("disturbance_law");
  r.outside_assumption_1 = g.GetInt("outside_assumption_1") != 0;
  r.kernel = g.GetString("kernel");
  if (g.HasAttribute("threads")) {
    r.threads = static_cast<int>(g.GetInt("threads"));
    r.seconds = g.GetDouble("seconds");
    r.fallback_solves = g.GetInt("fallback_solves");
  }
  if (r.trials_from < 0 || r.trials_to < r.trials_from || r.trials_to > r.trials) {
    throw InputError(fmt::format("{}: trial range [{}, {}) of {} is not a range", g.where(),
                                 r.trials_from, r.trials_to, r.trials));
  }
  nlohmann::json names, quantities;
  try {
    names = nlohmann::json::parse(g.GetString("curve_names"));
    quantities = nlohmann::json::parse(g.GetString("curve_quantities"));
  } catch (const nlohmann::json::exception&) {
    throw InputError(g.where() + ": curve_names / curve_quantities are not JSON lists");
  }
  const std::vector<std::int64_t> starts = g.GetInts("curve_starts");
  if (!names.is_array() || !quantities.is_array() || names.size() != starts.size() ||
      quantities.size() != starts.size()) {
    throw InputError(g.where() + ": the curve attributes do not match");
  }
  for (std::size_t c = 0; c < starts.size(); ++c) {
    sim::ViolationRecord v;
    v.name = names[c].get<std::string>();
    v.quantity = QuantityFromString(quantities[c].get<std::string>(), g.where());
    v.start = starts[c];
    r.violations.push_back(std::move(v));
  }
  r.t_grid = g.ReadInts("t");
  r.tau_grid = g.ReadInts("tau");
  return r;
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
    std::vector<double> out;
    out.reserve(static_cast<std::size_t>(rows * cols));
    for (std::int64_t g = 0; g < cols; ++g) {
      const std::vector<double> col = m.ReadColumn(g, 0, rows);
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
    const H5Matrix m = H5Matrix::Open(group, "first_violation");
    RequireShape(m, rows, static_cast<std::int64_t>(r.violations.size()), "first_violation",
                 group.where());
    for (std::size_t c = 0; c < r.violations.size(); ++c) {
      sim::ViolationRecord& v = r.violations[c];
      v.first_violation = m.ReadIntColumn(static_cast<std::int64_t>(c), 0, rows);
      for (std::int64_t i = 0; i < rows; ++i) {
        if (v.first_violation[static_cast<std::size_t>(i)] >= 0) {
          v.violating_trials.push_back(r.trials_from + i);
        }
      }
    }
  }
  return r;
}

ResultColumns::ResultColumns(const H5Group& group)
    : header_(ReadHeader(group)),
      state_(H5Matrix::Open(group, "state_norm")),
      subsampled_(H5Matrix::Open(group, "subsampled_state_norm")) {
  RequireShape(state_, header_.count(), static_cast<std::int64_t>(header_.t_grid.size()),
               "state_norm", group.where());
  RequireShape(subsampled_, header_.count(), static_cast<std::int64_t>(header_.tau_grid.size()),
               "subsampled_state_norm", group.where());
}

std::vector<double> ResultColumns::StateNorm(std::size_t g) const {
  return state_.ReadColumn(static_cast<std::int64_t>(g), 0, header_.count());
}
std::vector<double> ResultColumns::SubsampledNorm(std::size_t g) const {
  return subsampled_.ReadColumn(static_cast<std::int64_t>(g), 0, header_.count());
}

}  // namespace boundcheck::shard
