#pragma once
// The JSON outputs of the subcommands, one writer each, shared by the command
// (`bounds --json`, `simulate --json`, `check --json`) and the Python module
// (python/). Each is versioned (lib/json_output.h) and has a JSON Schema in
// docs/schema/; every non-finite number is null with its reason in "notes".

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "bounds/quantities.h"
#include "checks/check.h"
#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::cli {

// `--set TABLE.KEY=VALUE`, repeatable, on a subcommand (lib/plant_source.h).
CLI::Option* AddSetOption(CLI::App* cmd, std::vector<std::string>& sets);

// `bounds --json`: bounds::ToJson with the envelope and "source", "overrides".
nlohmann::json BoundsJson(const Problem& problem, const bounds::Quantities& q);

// The grid rows of `simulate --json`: {"t", "median", "p90"} of |X_t| across
// trials (inverse empirical CDF, lib/quantile.h).
nlohmann::json SimulateGrid(const sim::Result& r);
// The same from quantiles already computed (a merge of shards, an MPI run, a dump read
// back column by column): row g is {t_grid[g], quantiles[g][0], quantiles[g][1]}.
nlohmann::json SimulateGrid(const std::vector<std::int64_t>& t_grid,
                            const std::vector<std::array<double, 2>>& quantiles);
// {median, p90} of |X_t| at each grid time of r.
std::vector<std::array<double, 2>> SimulateGridQuantiles(const sim::Result& r);

// `simulate --json`; the second form with the grid quantiles given.
nlohmann::json SimulateJson(const Problem& problem, const sim::Result& r);
nlohmann::json SimulateJson(const Problem& problem, const sim::Result& r,
                            const std::vector<std::array<double, 2>>& quantiles);

// `check --json`: checks::ReportToJson with the run's settings.
nlohmann::json CheckJson(const Problem& problem, const checks::CheckContext& ctx,
                         const std::vector<checks::CheckResult>& results,
                         const checks::FamilywiseSummary& familywise, double seconds);

}  // namespace boundcheck::cli
