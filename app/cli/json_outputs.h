#pragma once
// The JSON outputs of the subcommands, one writer each, shared by the command
// (`bounds --json`, `simulate --json`, `check --json`) and the Python module
// (python/). Each is versioned (lib/json_output.h) and has a JSON Schema in
// docs/schema/; every non-finite number is null with its reason in "notes".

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
void AddSetOption(CLI::App* cmd, std::vector<std::string>& sets);

// `bounds --json`: bounds::ToJson with the envelope and "source", "overrides".
nlohmann::json BoundsJson(const Problem& problem, const bounds::Quantities& q);

// The grid rows of `simulate --json`: {"t", "median", "p90"} of |X_t| across
// trials (inverse empirical CDF, lib/sim/quantile.h).
nlohmann::json SimulateGrid(const sim::Result& r);

// `simulate --json`.
nlohmann::json SimulateJson(const Problem& problem, const sim::Result& r);

// `check --json`: checks::ReportToJson with the run's settings.
nlohmann::json CheckJson(const Problem& problem, const checks::CheckContext& ctx,
                         const std::vector<checks::CheckResult>& results,
                         const checks::FamilywiseSummary& familywise, double seconds);

}  // namespace boundcheck::cli
