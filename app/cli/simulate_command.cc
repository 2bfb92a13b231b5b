// `boundcheck simulate PLANT.toml [...]`: Monte Carlo of the closed loop of
// Algorithm 1 (lib/sim/simulator.h). Prints, for each grid time, the median and
// 90th percentile of |X_t| across trials (the statistics of sec:sim) and the
// throughput; --json prints one JSON object. The numbers do not depend on
// --threads or on the shard split; only the timing does.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/json_outputs.h"
#include "app/cli/options.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "lib/sim/example_plants.h"
#include "lib/sim/quantile.h"
#include "lib/sim/simulator.h"

namespace boundcheck::cli {

namespace {

struct SimulateArgs {
  std::string plant_path;
  std::string example;  // built-in problem instead of a plant file
  std::optional<std::int64_t> trials, horizon, trials_from, trials_to, replay;
  std::optional<std::uint64_t> seed;
  int threads = 0;
  std::vector<std::int64_t> times;
  int points_per_decade = 10;
  bool uncontrolled = false;
  bool frozen = false;
  bool json = false;
  std::string trajectory;
  std::vector<std::string> sets;  // --set TABLE.KEY=VALUE
};

// A progress bar on stderr, only when stderr is a terminal and the run has
// lasted 2 s; nothing at all on a pipe.
class ProgressBar {
 public:
  ProgressBar() : enabled_(isatty(fileno(stderr)) != 0), start_(std::chrono::steady_clock::now()) {}
  void Update(double fraction) {
    if (!enabled_) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (elapsed < 2.0) return;
    const int width = 40;
    const int filled = static_cast<int>(fraction * width);
    const double eta = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
    std::fprintf(stderr, "\r[%s%s] %3d%%  eta %.0fs ", std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(), static_cast<int>(100 * fraction), eta);
    std::fflush(stderr);
    shown_ = true;
  }
  void Done() {
    if (shown_) std::fprintf(stderr, "\r%s\r", std::string(64, ' ').c_str());
  }

 private:
  bool enabled_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_;
};

Problem LoadProblem(const SimulateArgs& a) {
  if (!a.example.empty()) {
    if (a.example == "plant1") return sim::Plant1Problem();
    if (a.example == "n4m2") return sim::LargerProblem();
    throw InputError("simulate: --example is '" + a.example + "', but must be plant1 or n4m2");
  }
  if (a.plant_path.empty()) throw InputError("simulate: a plant file (or --example) is required");
  return LoadPlant(a.plant_path, a.sets);
}

sim::Options MakeOptions(const SimulateArgs& a) {
  sim::Options o;
  if (a.uncontrolled && a.frozen) throw InputError("simulate: --uncontrolled and --frozen exclude each other");
  o.mode = a.uncontrolled ? sim::Mode::kUncontrolled
                          : (a.frozen ? sim::Mode::kFrozenEstimate : sim::Mode::kAlgorithm1);
  if (a.trials) o.trials = *a.trials;
  if (a.horizon) o.horizon = *a.horizon;
  if (a.seed) o.seed = *a.seed;
  if (a.trials_from) o.trials_from = *a.trials_from;
  if (a.trials_to) o.trials_to = *a.trials_to;
  o.threads = a.threads;
  o.times = a.times;
  o.grid_points_per_decade = a.points_per_decade;
  o.estimation_error = false;  // not printed; saves the exact solves on the grid
  return o;
}

int RunReplay(const Problem& problem, const sim::Options& options, const SimulateArgs& a) {
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!a.trajectory.empty() && a.trajectory != "-") {
    file.open(a.trajectory);
    if (!file) throw InputError("simulate: cannot write --trajectory " + a.trajectory);
    out = &file;
  }
  sim::CsvTrajectoryWriter writer(*out, problem.n(), problem.m());
  const sim::Result r = sim::ReplayTrial(problem, options, *a.replay, &writer);
  writer.Finish();
  if (out != &std::cout) {
    std::cout << fmt::format("trial {} of seed {} ({}, horizon {}): |X_T| = {:.6g}, max |U_t| = {:.6g}; trajectory in {}\n",
                             *a.replay, r.seed, sim::ToString(r.mode), r.horizon,
                             r.state_norm.back(), r.max_control_norm[0], a.trajectory);
  }
  return kExitOk;
}

int RunSimulate(const SimulateArgs& a) {
  RequireNotBoth("simulate", !a.example.empty(), "--example", !a.plant_path.empty(), "a plant file",
                 "--example is the plant");
  RequireNotBoth("simulate", a.replay.has_value(), "--replay", a.trials_from || a.trials_to,
                 "--trials-from/--trials-to", "a replay is one trial");
  RequireNotBoth("simulate", a.replay.has_value(), "--replay", a.json, "--json",
                 "a replay writes a CSV trajectory");
  if (!a.trajectory.empty() && !a.replay)
    throw InputError("simulate: --trajectory is given without --replay (it is the replay's CSV file)");
  const Problem problem = LoadProblem(a);
  sim::Options options = MakeOptions(a);
  if (a.replay) return RunReplay(problem, options, a);
  RequireSimulationMemory(problem, options, a.trials ? "--trials" : "key 'simulation.trials'");
  const std::string source = a.example.empty() ? a.plant_path : "--example " + a.example;
  ProgressBar bar;
  options.progress = [&bar](double f) { bar.Update(f); };
  sim::Result r;
  GuardPlantCommand(source,
                    ReplayCommand(source, a.trials, a.horizon, a.seed, a.uncontrolled, a.frozen),
                    [&]() {
                      r = sim::Simulate(problem, options);
                      return 0;
                    });
  bar.Done();
  if (a.json) {
    std::cout << SimulateJson(problem, r).dump(2) << "\n";
    return kExitOk;
  }
  const sim::QuantileDefinition def = sim::QuantileDefinition::kInverseEcdf;
  const double ps[2] = {0.5, 0.9};
  std::vector<std::array<double, 2>> q;
  for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
    const std::vector<double> v = sim::Quantiles(r.StateNormAt(g), ps, def);
    q.push_back({v[0], v[1]});
  }
  std::cout << fmt::format("plant {} (n = {}, m = {}, kappa = {}), mode {}, W {}\n", problem.name, r.n,
                           r.m, r.kappa, sim::ToString(r.mode), r.disturbance_law);
  if (r.outside_assumption_1) {
    std::cout << fmt::format("WARNING: W is Student-t (dof {}): not sub-Gaussian, outside Assumption 1 "
                             "(assump:disturbance); the paper's bounds do not apply\n",
                             problem.w_dof);
  }
  std::cout << fmt::format("trials [{}, {}) of {}, horizon {}, seed {}\n", r.trials_from, r.trials_to,
                           r.trials, r.horizon, r.seed);
  std::cout << fmt::format("quantiles of |X_t| across trials, {}\n", sim::ToString(def));
  std::cout << fmt::format("{:>12}  {:>14}  {:>14}\n", "t", "median", "p90");
  for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
    std::cout << fmt::format("{:>12}  {:>14.6g}  {:>14.6g}\n", r.t_grid[g], q[g][0], q[g][1]);
  }
  std::cout << fmt::format("throughput: {:.3g} plant steps/s ({:.3g} s, {} thread{}, kernel {})\n",
                           r.steps_per_second, r.seconds, r.threads, r.threads == 1 ? "" : "s",
                           r.kernel);
  return kExitOk;
}

}  // namespace

void RegisterSimulate(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("simulate", "Monte Carlo of the closed loop of Algorithm 1");
  static SimulateArgs args;
  cmd->add_option("plant", args.plant_path, "plant file (TOML or JSON)");
  AddSetOption(cmd, args.sets);
  cmd->add_option("--example", args.example, "built-in problem instead of a plant file: plant1 | n4m2");
  AddInteger(cmd, "--trials", args.trials, "number of trials (default: [simulation] trials)", 1);
  AddInteger(cmd, "--horizon", args.horizon, "horizon T (default: [simulation] horizon)", 1);
  AddInteger(cmd, "--threads", args.threads, "worker threads (0: all cores)", 0);
  AddSeed(cmd, args.seed, "seed (default: [simulation] seed)");
  cmd->add_option("--times", args.times, "extra grid times t1,t2,...")->delimiter(',');
  AddInteger(cmd, "--points-per-decade", args.points_per_decade, "log-spaced grid density", 0, 1000);
  cmd->add_flag("--uncontrolled", args.uncontrolled, "U_t = 0 (no control, no excitation)");
  cmd->add_flag("--frozen", args.frozen, "thetabar fixed to (A0, B0): no learning");
  cmd->add_flag("--json", args.json, "print one JSON object");
  AddInteger(cmd, "--trials-from", args.trials_from, "first trial of this shard", 0);
  AddInteger(cmd, "--trials-to", args.trials_to, "one past the last trial of this shard", 1);
  AddInteger(cmd, "--replay", args.replay, "replay trial I alone and write its trajectory", 0);
  cmd->add_option("--trajectory", args.trajectory, "CSV file for --replay (default: stdout)");
  cmd->callback([&action]() {
    action = []() { return RunSimulate(args); };
  });
}

}  // namespace boundcheck::cli
