// The JSON outputs of the subcommands (app/cli/json_outputs.h).
#include "app/cli/json_outputs.h"

#include <array>

#include "bounds/quantities_io.h"
#include "lib/json_output.h"
#include "lib/quantile.h"

namespace boundcheck::cli {
namespace {

// Which plant: its name, the file it came from and the --set overrides applied.
nlohmann::json PlantKeys(const Problem& problem) {
  return {{"plant", problem.name}, {"source", problem.source_path}, {"overrides", problem.overrides}};
}

}  // namespace

CLI::Option* AddSetOption(CLI::App* cmd, std::vector<std::string>& sets) {
  return cmd->add_option("--set", sets,
                  "TABLE.KEY=VALUE: override a key of the plant file (validated as the file is); "
                  "repeatable")
      ->take_all()
      ->allow_extra_args(false);
}

nlohmann::json BoundsJson(const Problem& problem, const bounds::Quantities& q) {
  nlohmann::json j = bounds::ToJson(q, problem);
  // Always present in `bounds --json` (empty when everything was computed).
  if (!j.contains("not_computed")) j["not_computed"] = nlohmann::json::object();
  j["source"] = problem.source_path;
  j["overrides"] = problem.overrides;
  return VersionedJson("bounds", std::move(j));
}

std::vector<std::array<double, 2>> SimulateGridQuantiles(const sim::Result& r) {
  const double ps[2] = {0.5, 0.9};
  std::vector<std::array<double, 2>> q;
  for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
    const std::vector<double> v =
        sim::Quantiles(r.StateNormAt(g), ps, sim::QuantileDefinition::kInverseEcdf);
    q.push_back({v[0], v[1]});
  }
  return q;
}

nlohmann::json SimulateGrid(const sim::Result& r) {
  return SimulateGrid(r.t_grid, SimulateGridQuantiles(r));
}

nlohmann::json SimulateGrid(const std::vector<std::int64_t>& t_grid,
                            const std::vector<std::array<double, 2>>& quantiles) {
  nlohmann::json grid = nlohmann::json::array();
  for (std::size_t g = 0; g < t_grid.size(); ++g) {
    grid.push_back({{"t", t_grid[g]}, {"median", quantiles.at(g)[0]}, {"p90", quantiles.at(g)[1]}});
  }
  return grid;
}

nlohmann::json SimulateJson(const Problem& problem, const sim::Result& r) {
  return SimulateJson(problem, r, SimulateGridQuantiles(r));
}

nlohmann::json SimulateJson(const Problem& problem, const sim::Result& r,
                            const std::vector<std::array<double, 2>>& quantiles) {
  nlohmann::json j = PlantKeys(problem);
  j["mode"] = sim::ToString(r.mode);
  j["n"] = r.n;
  j["m"] = r.m;
  j["kappa"] = r.kappa;
  j["seed"] = r.seed;
  j["trials"] = r.trials;
  j["trials_from"] = r.trials_from;
  j["trials_to"] = r.trials_to;
  j["horizon"] = r.horizon;
  j["disturbance_law"] = r.disturbance_law;
  j["outside_assumption_1"] = r.outside_assumption_1;
  j["quantile_definition"] = sim::ToString(sim::QuantileDefinition::kInverseEcdf);
  j["grid"] = SimulateGrid(r.t_grid, quantiles);
  j["kernel"] = r.kernel;
  if (!r.isa.empty()) j["isa"] = r.isa;  // the lane kernels' instruction set (sim::Result::isa)
  // Block starts that took the exact routines (a failed certificate: the same numbers,
  // many times slower; docs/simulator.md, "Fast certified path"), and how many there were.
  j["fallback_solves"] = r.fallback_solves;
  j["learning_block_starts"] = r.learning_block_starts();
  j["threads"] = r.threads;
  j["seconds"] = r.seconds;
  j["steps_per_second"] = r.steps_per_second;
  return VersionedJson("simulate", std::move(j));
}

nlohmann::json CheckJson(const Problem& problem, const checks::CheckContext& ctx,
                         const std::vector<checks::CheckResult>& results,
                         const checks::FamilywiseSummary& familywise, double seconds) {
  nlohmann::json j = checks::ReportToJson(results, familywise);
  j.update(PlantKeys(problem));
  j["seed"] = ctx.seed;
  j["alpha"] = ctx.alpha;
  j["scale"] = ctx.size_scale;
  j["threads"] = ctx.threads;
  j["seconds"] = seconds;
  if (ctx.stopping == checks::Stopping::kAnytime) {
    j["stopping"] = checks::StoppingJson(results, ctx.batch_size);
  }
  return VersionedJson("check", std::move(j));
}

}  // namespace boundcheck::cli
