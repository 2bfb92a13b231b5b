// `boundcheck simulate PLANT.toml [...]`: Monte Carlo of the closed loop of
// Algorithm 1 (lib/sim/simulator.h). Prints, for each grid time, the median and
// 90th percentile of |X_t| across trials (the statistics of sec:sim) and the
// throughput; --json prints one JSON object. The numbers do not depend on
// --threads or on the shard split; only the timing does.
// --shard K/N --save FILE.h5: part K of N, saved for `boundcheck merge`;
// --dump FILE.h5: every trial's statistics (app/shard/result_h5.h); both in
// chunks of trials (app/shard/simulate_run.h), memory independent of --trials.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/json_outputs.h"
#include "app/cli/merge_command.h"
#include "app/cli/options.h"
#include "app/cli/progress_line.h"
#include "app/cli/simulate_command.h"
#include "app/report/output_file.h"
#include "app/report/report_writer.h"
#include "app/shard/result_h5.h"
#include "app/shard/shard_file.h"
#include "app/shard/simulate_run.h"
#include "app/shard/trial_split_impl.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "app/cli/builtin_plants.h"
#include "lib/quantile.h"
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
  std::string shard;  // "K/N"
  std::string save;   // shard file
  std::string dump;   // per-trial HDF5 export
  bool force = false;  // --dump, --save, --trajectory may replace a file boundcheck did not write
  std::vector<std::string> sets;  // --set TABLE.KEY=VALUE
  std::string isa = "auto";       // --isa: the lane kernels' instruction set (sim::Isa)
};

// The problem and, for a plant file, its text as used (--set applied; a shard file keeps it).
PlantSource LoadSource(const SimulateArgs& a) {
  if (!a.example.empty()) {
    if (a.example == "plant1") return {cli::Plant1Problem(), ""};
    if (a.example == "n4m2") return {cli::LargerProblem(), ""};
    throw InputError("simulate: --example is '" + a.example + "', but must be plant1 or n4m2");
  }
  if (a.plant_path.empty()) throw InputError("simulate: a plant file (or --example) is required");
  return ReadPlantSource(a.plant_path, a.sets);
}

Problem LoadProblem(const SimulateArgs& a) { return LoadSource(a).problem; }

sim::Options MakeOptions(const SimulateArgs& a) {
  sim::Options o;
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
  // Not printed; saves the exact solves on the grid unless the dump holds it.
  o.estimation_error = !a.dump.empty();
  o.isa = sim::IsaFromOption(a.isa, "simulate: --isa");
  return o;
}

int RunReplay(const Problem& problem, const sim::Options& options, const SimulateArgs& a,
              const report::OutputPlan& plan) {
  // The CSV goes to a temporary file, renamed into place only once the replay
  // succeeded: a refused or failed replay leaves the old file (or none).
  std::optional<report::AtomicFile> atomic;
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!a.trajectory.empty() && a.trajectory != "-") {
    atomic.emplace(a.trajectory, plan.Replaces(a.trajectory));
    file.open(atomic->path(), std::ios::binary | std::ios::trunc);
    if (!file) throw InputError("simulate: cannot write --trajectory " + a.trajectory);
    out = &file;
  }
  sim::CsvTrajectoryWriter writer(*out, problem.n(), problem.m());
  const sim::Result r = sim::ReplayTrial(problem, options, *a.replay, &writer);
  writer.Finish();
  if (atomic) {
    file.close();
    if (!file) throw InputError("simulate: cannot write --trajectory " + a.trajectory);
    atomic->Commit();
  }
  if (out != &std::cout) {
    std::cout << fmt::format("trial {} of seed {} ({}, horizon {}): |X_T| = {:.6g}, max |U_t| = {:.6g}; trajectory in {}\n",
                             *a.replay, r.seed, sim::ToString(r.mode), r.horizon,
                             r.state_norm.back(), r.max_control_norm[0], a.trajectory);
  }
  return kExitOk;
}

// What a merge must agree on: every option that changes a number.
std::string OptionsText(const SimulateArgs& a, const Problem& problem, const sim::Options& o) {
  nlohmann::json j;
  j["example"] = a.example;
  j["source"] = problem.source_path;
  j["overrides"] = problem.overrides;
  j["mode"] = sim::ToString(o.mode);
  j["trials"] = o.trials >= 0 ? o.trials : problem.simulation.trials;
  j["horizon"] = o.horizon >= 0 ? o.horizon : problem.simulation.horizon;
  j["times"] = o.times;
  j["points_per_decade"] = o.grid_points_per_decade;
  return j.dump();
}

// The trials this process runs and the shard it is (1/1 when not split).
struct Range {
  std::int64_t from = 0, to = 0;
  shard::ShardSpec spec;
};

Range ResolveRange(const SimulateArgs& a, const Problem& problem, const sim::Options& o,
                   shard::Exchange* exchange) {
  const std::int64_t total = o.trials >= 0 ? o.trials : problem.simulation.trials;
  // The pairs of options (--trials-from/--trials-to, --shard, --save, MPI): the parser's.
  if (total < 1) throw InputError(fmt::format("simulate: --trials is {}, but must be >= 1", total));
  Range r;
  if (exchange != nullptr) {
    r.spec = {exchange->rank() + 1, exchange->size()};
  } else if (!a.shard.empty()) {
    r.spec = shard::ParseShard(a.shard);
  } else {
    r.from = o.trials_from;
    r.to = o.trials_to >= 0 ? o.trials_to : total;
    return r;
  }
  std::tie(r.from, r.to) = shard::RequirePart("simulate", total, r.spec);
  return r;
}

// One open output file: its writer of the trials' rows.
struct OutputFile {
  explicit OutputFile(shard::H5File f) : file(std::move(f)), root(file.Root()) {}
  shard::H5File file;
  shard::H5Group root;
  std::optional<shard::H5Group> part;  // the group the rows go to (root for the dump)
  std::unique_ptr<shard::ResultWriter> writer;
};

std::unique_ptr<OutputFile> OpenShardOutput(shard::H5File file, const shard::RunHeader& header,
                                            std::int64_t total, const Range& range) {
  auto out = std::make_unique<OutputFile>(std::move(file));
  shard::WriteRunHeader(out->root, header);
  out->part.emplace(shard::PartsGroup(out->root).CreateGroup("0"));
  shard::Part p;
  p.key = "simulate";
  p.from = range.from;
  p.to = range.to;
  p.total = total;
  shard::WritePartAttributes(*out->part, p);
  return out;
}

// boundcheck-mpi: the dump of the whole run, written by rank 0 alone from the
// gathered parts (one rank's rows at a time, in trial order).
void WriteGatheredDump(const std::string& path, bool replace,
                       const std::vector<shard::H5Group>& parts, const sim::Result& merged) {
  report::AtomicFile atomic(path, replace);
  {
    OutputFile dump(shard::H5File::Create(atomic.path().string()));
    std::vector<sim::Result> rows;
    for (const shard::H5Group& g : parts) rows.push_back(shard::ReadResult(g));
    std::sort(rows.begin(), rows.end(), [](const sim::Result& x, const sim::Result& y) {
      return x.trials_from < y.trials_from;
    });
    dump.writer = std::make_unique<shard::ResultWriter>(dump.root, rows.front(), merged.trials_from,
                                                        merged.trials_to);
    for (const sim::Result& part : rows) dump.writer->Append(part);
    dump.writer->Finish(merged.threads, merged.seconds, merged.fallback_solves);
  }
  atomic.Commit();
}

int RunSimulate(const SimulateArgs& a, shard::Exchange* exchange) {
  // The pairs of options that exclude each other: the parser's (RegisterSimulate).
  // Every file this run writes, checked before any work (app/report/output_file.h).
  report::OutputPlan plan("simulate");
  plan.AddInput(a.plant_path);
  if (a.replay && !a.trajectory.empty() && a.trajectory != "-")
    plan.AddFile(a.trajectory, "--trajectory", a.force, IsTrajectoryCsv);
  if (!a.dump.empty()) plan.AddFile(a.dump, "--dump", a.force, MadeByBoundcheckHdf5);
  if (!a.save.empty()) plan.AddFile(a.save, "--save", a.force, MadeByBoundcheckHdf5);
  plan.Check();
  const PlantSource plant = LoadSource(a);
  const Problem& problem = plant.problem;
  sim::Options options = MakeOptions(a);
  if (a.replay) {
    // One trial: under MPI rank 0 replays it and writes (or prints) it alone.
    if (exchange != nullptr && exchange->rank() != 0) return kExitOk;
    return RunReplay(problem, options, a, plan);
  }
  const Range range = ResolveRange(a, problem, options, exchange);
  {
    // Memory: one chunk of trials, plus the |X_t| columns when no file holds them.
    sim::Options chunk = options;
    const bool to_file = !a.dump.empty() || !a.save.empty();
    chunk.trials = to_file ? std::min<std::int64_t>(range.to - range.from, shard::kTrialsPerChunk)
                           : range.to - range.from;
    chunk.trials_from = 0;
    chunk.trials_to = -1;
    RequireSimulationMemory(problem, chunk, a.trials ? "--trials" : "key 'simulation.trials'");
  }
  const std::string source = a.example.empty() ? a.plant_path : "--example " + a.example;
  const std::int64_t total = options.trials >= 0 ? options.trials : problem.simulation.trials;
  shard::RunHeader header;
  header.command = "simulate";
  header.plant_name = problem.name;
  header.plant = plant.toml_text;
  header.options = OptionsText(a, problem, options);
  header.seed = options.seed.value_or(problem.simulation.seed);
  header.shard = range.spec;

  // Files first, so that an unwritable path fails before any work; each under
  // a temporary name, renamed into place only after the run succeeded (a
  // non-finite run leaves nothing). Under MPI, rank 0 alone writes the dump,
  // from every rank's part once gathered.
  std::optional<report::AtomicFile> dump_file, save_file;
  std::unique_ptr<OutputFile> dump, save, image;
  if (!a.dump.empty() && exchange == nullptr) {
    dump_file.emplace(a.dump, plan.Replaces(a.dump));
    dump = std::make_unique<OutputFile>(shard::H5File::Create(dump_file->path().string()));
  }
  if (!a.save.empty()) {
    save_file.emplace(a.save, plan.Replaces(a.save));
    save = OpenShardOutput(shard::H5File::Create(save_file->path().string()), header, total, range);
  }
  if (exchange != nullptr && !a.dump.empty()) {
    // The dump needs every trial's row: the parts go to rank 0 whole.
    image = OpenShardOutput(shard::H5File::CreateInMemory("simulate part"), header, total, range);
  }
  // Without a file, the run stays in memory and the quantiles are taken from it.
  const bool keep_columns = !dump && !save && !image;
  const auto sink = [&](const sim::Result& chunk) {
    for (OutputFile* f : {dump.get(), save.get(), image.get()}) {
      if (f == nullptr) continue;
      if (!f->writer) {
        f->writer = std::make_unique<shard::ResultWriter>(f->part ? *f->part : f->root, chunk,
                                                          range.from, range.to);
      }
      f->writer->Append(chunk);
    }
  };
  ProgressLine progress("boundcheck simulate");
  sim::Result r;
  GuardPlantCommand(source,
                    ReplayCommand(source, a.trials, a.horizon, a.seed, a.uncontrolled, a.frozen),
                    [&]() {
                      const auto update = [&progress](double f) { progress.Update(f); };
                      if (keep_columns) {
                        // Nothing goes to a file: one run over the whole range, its
                        // columns read in place (chunks would only add copies and
                        // per-chunk start-up; the memory check above counted all trials).
                        sim::Options whole = options;
                        whole.trials_from = range.from;
                        whole.trials_to = range.to;
                        whole.progress = update;
                        whole.subsampled_norm = false;  // the command prints |X_t| only
                        r = sim::Simulate(problem, whole);
                      } else {
                        r = shard::RunInChunks(problem, options, range.from, range.to, sink, update);
                      }
                      return 0;
                    });
  progress.Done();
  for (OutputFile* f : {dump.get(), save.get(), image.get()}) {
    if (f != nullptr) f->writer->Finish(r.threads, r.seconds, r.fallback_solves);
  }

  shard::GridQuantiles q;
  if (exchange != nullptr && !image) {
    // No dump: each rank keeps its columns; the quantiles by distributed selection.
    shard::MergedSimulation merged = shard::ReduceSimulationOverRanks(std::move(r), *exchange);
    if (exchange->rank() != 0) return kExitOk;
    r = std::move(merged.header);
    q = std::move(merged.quantiles);
  } else if (exchange != nullptr) {
    // Every rank's part as an HDF5 image to rank 0, merged as `merge` merges files.
    const std::vector<char> mine = image->file.Image();
    image.reset();
    const std::vector<std::vector<char>> images = exchange->Gather(mine);
    if (exchange->rank() != 0) return kExitOk;
    std::vector<shard::H5File> files;
    std::vector<shard::H5Group> groups;
    std::vector<std::unique_ptr<shard::ResultColumns>> parts;
    std::vector<const shard::ResultColumns*> views;
    for (std::size_t k = 0; k < images.size(); ++k) {
      files.push_back(shard::H5File::OpenImage(images[k], fmt::format("rank {}", k)));
      groups.push_back(shard::PartsGroup(files.back().Root()).OpenGroup("0"));
      parts.push_back(std::make_unique<shard::ResultColumns>(groups.back()));
      views.push_back(parts.back().get());
    }
    shard::MergedSimulation merged = shard::MergeSimulationParts(views, /*concurrent=*/true);
    merged.header.threads = r.threads;
    merged.header.isa = r.isa;  // not in the parts' files: rank 0's, as without --dump
    r = std::move(merged.header);
    q = std::move(merged.quantiles);
    if (!a.dump.empty()) WriteGatheredDump(a.dump, plan.Replaces(a.dump), groups, r);
  } else if (keep_columns) {
    q = SimulateGridQuantiles(r);
  } else {
    // Read back one grid column at a time from the file just written.
    OutputFile* f = dump ? dump.get() : save.get();
    const shard::ResultColumns read(f->part ? *f->part : f->root);
    q = shard::QuantilesOfColumns(r.t_grid.size(), [&](std::size_t g) { return read.StateNorm(g); });
  }
  dump.reset();  // closes the files: then they are renamed into place
  save.reset();
  if (dump_file) dump_file->Commit();
  if (save_file) save_file->Commit();
  PrintSimulation(problem, r, q, a.json);
  return kExitOk;
}

}  // namespace

bool MadeByBoundcheckHdf5(const std::filesystem::path& path) {
  try {
    const shard::H5File file = shard::H5File::OpenReadOnly(path.string());
    const shard::H5Group root = file.Root();
    if (root.HasAttribute("format")) return root.GetString("format") == "boundcheck-shard";
    // A dump: the per-trial layout at the root (app/shard/result_h5.h).
    return root.HasAttribute("quantile_definition") && root.HasAttribute("plant_name") &&
           root.HasAttribute("trials_from") && root.Has("state_norm");
  } catch (const std::exception&) {
    return false;
  }
}

bool IsTrajectoryCsv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line, '\n') || line.size() > 4096) return false;
  static const std::regex header("t(,x[0-9]+)+(,u[0-9]+)+(,w[0-9]+)+(,v[0-9]+)+,norm_x");
  return std::regex_match(line, header);
}

void PrintSimulation(const Problem& problem, const sim::Result& r, const shard::GridQuantiles& q,
                     bool json) {
  const sim::QuantileDefinition def = sim::QuantileDefinition::kInverseEcdf;
  if (json) {
    std::cout << SimulateJson(problem, r, q).dump(2) << "\n";
    return;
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
  std::cout << fmt::format("throughput: {:.3g} plant steps/s ({:.3g} s, {} thread{}, kernel {}{}{})\n",
                           r.steps_per_second, r.seconds, r.threads, r.threads == 1 ? "" : "s",
                           r.kernel, r.isa.empty() ? "" : ", ", r.isa);
  // Where the certified fast estimate and gain fail often (docs/simulator.md, "Fast certified
  // path"), every such block start takes the exact routines: the same numbers, many times
  // slower. Said when it is at least 1 % of the learning block starts (tau >= 1, t < T).
  if (r.fallbacks_frequent()) {
    const std::int64_t starts = r.learning_block_starts();
    std::cout << fmt::format(
        "note: the certified fast estimate and gain fell back to the exact routines at {} of {} "
        "block starts ({:.3g} %): the same numbers, computed many times slower. A large |x0| does "
        "this: X_0 X_0^T keeps the Gram matrix ill-conditioned for ever (docs/simulator.md, \"Fast "
        "certified path\")\n",
        r.fallback_solves, starts, 100.0 * static_cast<double>(r.fallback_solves) / static_cast<double>(starts));
  }
}

Problem SimulateProblemOf(const shard::RunHeader& header) {
  const nlohmann::json o = ShardOptions(header, "simulate");
  SimulateArgs a;
  a.example = o.value("example", "");
  if (!a.example.empty()) return LoadProblem(a);
  return ShardPlant(header, o);
}

void RegisterSimulate(CLI::App& app, Action& action, shard::Exchange* exchange) {
  auto* cmd = app.add_subcommand("simulate", "Monte Carlo of the closed loop of Algorithm 1");
  static SimulateArgs args;
  CLI::Option* plant = cmd->add_option("plant", args.plant_path, "plant file (TOML or JSON)");
  CLI::Option* set = AddSetOption(cmd, args.sets);
  CLI::Option* example =
      cmd->add_option("--example", args.example, "built-in problem instead of a plant file: plant1 | n4m2");
  AddInteger(cmd, "--trials", args.trials, "number of trials (default: [simulation] trials)", 1);
  AddInteger(cmd, "--horizon", args.horizon, "horizon T (default: [simulation] horizon)", 1);
  AddThreads(cmd, args.threads);
  AddSeed(cmd, args.seed);
  cmd->add_option("--isa", args.isa,
                  "instruction set of the lane kernels: auto (default; BOUNDCHECK_ISA when set, else "
                  "the best this CPU runs), v3 or v4; the same results with each");
  cmd->add_option("--times", args.times, "extra grid times t1,t2,...")->delimiter(',');
  AddInteger(cmd, "--points-per-decade", args.points_per_decade, "log-spaced grid density", 0, 1000);
  CLI::Option* uncontrolled =
      cmd->add_flag("--uncontrolled", args.uncontrolled, "U_t = 0 (no control, no excitation)");
  CLI::Option* frozen = cmd->add_flag("--frozen", args.frozen, "thetabar fixed to (A0, B0): no learning");
  CLI::Option* json = cmd->add_flag("--json", args.json, "print one JSON object");
  const std::vector<CLI::Option*> range = {
      AddInteger(cmd, "--trials-from", args.trials_from, "first trial of this shard", 0),
      AddInteger(cmd, "--trials-to", args.trials_to, "one past the last trial of this shard", 1)};
  CLI::Option* replay =
      AddInteger(cmd, "--replay", args.replay, "replay trial I alone and write its trajectory", 0);
  CLI::Option* trajectory =
      AddOutputPath(cmd, "--trajectory", args.trajectory, "CSV file for --replay (default: stdout)");
  CLI::Option* shard_option = AddShardOptions(cmd, args.shard, args.save, exchange);
  using Kind = OptionRule::Kind;
  std::vector<OptionRule> rules = {
      {Kind::kExcludes, {uncontrolled}, {frozen}, ""},
      {Kind::kExcludes, {example}, {plant}, "--example is the plant", "a plant file"},
      {Kind::kExcludes, {set}, {example}, "--set overrides a key of a plant file; a built-in example has none"},
      {Kind::kExcludes, {replay}, range, "a replay is one trial"},
      {Kind::kExcludes, {replay}, {json}, "a replay writes a CSV trajectory"},
      {Kind::kNeeds, {trajectory}, {replay}, "it is the replay's CSV file"},
      {Kind::kExcludes, range, {shard_option}, "the shard is the range"}};
  if (exchange != nullptr) {
    rules.push_back({Kind::kRefused, range, {}, "is for one process; boundcheck-mpi splits the "
                                                "trials over its ranks"});
  }
  AddOptionRules(cmd, std::move(rules));
  AddOutputPath(cmd, "--dump", args.dump, "every trial's statistics to an HDF5 file");
  cmd->add_flag("--force", args.force,
                "--dump, --save and --trajectory may replace an existing file that boundcheck "
                "did not write (never an input of the run)");
  cmd->callback([&action, exchange]() {
    action = [exchange]() { return RunSimulate(args, exchange); };
  });
}

}  // namespace boundcheck::cli
