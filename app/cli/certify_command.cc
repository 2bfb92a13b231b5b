// `boundcheck certify PLANT.toml [--out DIR] [...]`: the main job. Computes
// every quantity of the paper for the plant, checks its assumptions, simulates
// Algorithm 1, runs the registered checks and writes a report folder
// (app/report/report_writer.h, docs/report.md). Bad input writes nothing;
// an existing report is replaced only once the new one is complete.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include <functional>

#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/merge_command.h"
#include "app/cli/json_outputs.h"
#include "app/cli/options.h"
#include "app/cli/progress_line.h"
#include "app/shard/trial_split_impl.h"
#include "app/cli/simulate_command.h"
#include "app/report/output_dir.h"
#include "app/report/output_file.h"
#include "app/report/report_writer.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"

namespace boundcheck::cli {

namespace {

struct CertifyArgs {
  std::string plant_path;
  std::string out;
  report::CertifyOptions options;
  std::string shard;   // "K/N"
  std::string save;    // shard file
  bool force = false;  // --save may replace a file boundcheck did not write
  std::vector<std::string> sets;  // --set TABLE.KEY=VALUE
};

// The options a merge must agree on (and re-runs with), as JSON.
nlohmann::json OptionsJson(const report::CertifyOptions& o, const Problem& problem,
                           const std::string& out) {
  nlohmann::json j = {{"source", problem.source_path}, {"out", out}, {"overrides", problem.overrides},
                      {"html", o.html},
                      {"trials", o.trials ? nlohmann::json(*o.trials) : nlohmann::json()},
                      {"horizon", o.horizon ? nlohmann::json(*o.horizon) : nlohmann::json()},
                      {"seed", o.seed ? nlohmann::json(*o.seed) : nlohmann::json()},
                      {"no_checks", o.no_checks}, {"uncontrolled", o.uncontrolled},
                      {"deterministic", o.deterministic}};
  report::WriteCheckOptions(o, j);
  return j;
}

report::CertifyOptions OptionsFromJson(const nlohmann::json& j) {
  report::CertifyOptions o;
  if (!j.at("trials").is_null()) o.trials = j.at("trials").get<std::int64_t>();
  if (!j.at("horizon").is_null()) o.horizon = j.at("horizon").get<std::int64_t>();
  if (!j.at("seed").is_null()) o.seed = j.at("seed").get<std::uint64_t>();
  report::ReadCheckOptions(j, o);  // the keys are there: the merge checked them
  o.no_checks = j.at("no_checks").get<bool>();
  o.uncontrolled = j.at("uncontrolled").get<bool>();
  o.deterministic = j.at("deterministic").get<bool>();
  o.html = j.value("html", false);
  return o;
}

// Progress on stderr. On a terminal: the phase (in the checks, the check), and a bar for
// the simulation or the check once it has run for a second. Off a terminal (a batch job's log), after 2 s: a plain
// line per phase and, during the simulation, one every 10 s with an ETA
// (app/cli/progress_line.h, whose variables apply). Never on stdout.
class CertifyProgress {
 public:
  CertifyProgress() : run_("boundcheck certify") {}
  void Phase(const std::string& what) { Begin(what, /*note=*/true); }
  // The checks phase, check by check: "checks [3/20] prop:estim-bound" (its bar as a
  // phase's; off a terminal no line of its own, only its progress lines once it has run
  // for the delay).
  void Check(std::size_t index, std::size_t count, const std::string& label) {
    Begin(fmt::format("checks [{}/{}] {}", index + 1, count, label), /*note=*/false);
  }
  void Fraction(double f) {
    if (!run_.terminal()) {
      if (plain_) plain_->Update(f);
      return;
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (elapsed < 1.0) return;
    Clear();
    std::fprintf(stderr, "boundcheck certify: %s %s", phase_.c_str(), ProgressBar(f).c_str());
    std::fflush(stderr);
    shown_ = true;
  }
  void Done() { Clear(); }

 private:
  // A part begins: on a terminal its line; off one its plain lines (and with `note` a line
  // saying it began, after the delay).
  void Begin(const std::string& what, bool note) {
    phase_ = what;
    start_ = std::chrono::steady_clock::now();
    if (!run_.terminal()) {
      if (note) run_.Note(what);
      plain_.emplace("boundcheck certify: " + what);
      return;
    }
    Clear();
    std::fprintf(stderr, "boundcheck certify: %s ...", what.c_str());
    std::fflush(stderr);
    shown_ = true;
  }
  void Clear() {
    if (shown_) std::fprintf(stderr, "\r\033[K");
    shown_ = false;
  }
  ProgressLine run_;                  // the whole run: its clock, terminal or not
  std::optional<ProgressLine> plain_;  // off a terminal: the current phase's lines
  bool shown_ = false;
  std::string phase_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Bytes per trial that the certify run keeps besides the simulator's Result
// (its summary copies the per-trial columns it takes quantiles of).
constexpr double kSummaryBytesPerTrial = 16.0;

int Finish(const report::CertifyData& data, const std::vector<report::FigureOutcome>& figures,
           const std::filesystem::path& target, const std::string& html_error);

// Steps 2 and 3 of the flow: the work in memory, then the report staged
// beside the target and renamed into place (rank 0 only under MPI).
int CertifyInto(const Problem& problem, std::string plant_text, const report::CertifyOptions& options,
                const std::filesystem::path& target, bool write,
                const std::function<void()>& before_writing = {}) {
  CertifyProgress progress;
  report::Progress hooks;
  hooks.phase = [&progress](const std::string& what) { progress.Phase(what); };
  hooks.check = [&progress](std::size_t i, std::size_t n, const std::string& label) {
    progress.Check(i, n, label);
  };
  hooks.fraction = [&progress](double f) { progress.Fraction(f); };
  const report::CertifyData data = report::RunCertify(problem, std::move(plant_text), options, hooks);
  if (before_writing) before_writing();
  if (!write) {
    progress.Done();
    // A shard part in which a check failed numerically exits 3, as the unsharded run.
    return report::ExitCodeOf(data) == kExitNumerical ? kExitNumerical : kExitOk;
  }
  progress.Phase("figures and report");
  report::StagedDirectory staged(target);
  std::string html_error;
  const std::vector<report::FigureOutcome> figures =
      report::WriteReportFiles(data, staged.path(), &html_error);
  // A figure whose files could not be written (gnuplot missing, failing or
  // killed, an incomplete SVG) is a failed write: no report is committed (the
  // staging folder goes, the old report stays) and nothing says CERTIFIED.
  progress.Done();
  report::RequireFiguresMade(figures, target);
  staged.Commit();
  return Finish(data, figures, target, html_error);
}

int RunCertifyCommand(CertifyArgs& a, shard::Exchange* exchange) {
  // 1. Validate everything before doing any work: the plant file, the
  //    options, the output folder. Any problem: exit 2, nothing written.
  PlantSource source = ReadPlantSource(a.plant_path, a.sets);
  const Problem problem = std::move(source.problem);
  std::string plant_text = std::move(source.toml_text);  // plant.toml: the file as used
  report::ValidateCertifyOptions(a.options);
  // The default folder is always a child of reports/: the parser admits only
  // safe names (lib/plant_file.h), checked here again because it decides
  // what is replaced.
  if (a.out.empty() && !IsSafePlantName(problem.name))
    throw InputError("certify: the plant name '" + PrintableText(problem.name) +
                     "' cannot name a report folder; give --out");
  const report::CertifyOptions& o = a.options;
  {
    sim::Options so;
    so.trials = o.trials.value_or(problem.simulation.trials);
    so.horizon = o.horizon.value_or(problem.simulation.horizon);
    RequireSimulationMemory(problem, so, o.trials ? "--trials" : "key 'simulation.trials'",
                            kSummaryBytesPerTrial);
  }
  const std::string replay =
      ReplayCommand(a.plant_path, o.trials, o.horizon, o.seed, o.uncontrolled, false);
  const std::filesystem::path target =
      a.out.empty() ? std::filesystem::path("reports") / problem.name : std::filesystem::path(a.out);
  const bool write = exchange == nullptr || exchange->rank() == 0;
  // Every output, checked before any work (app/report/output_file.h): a shard
  // run writes its --save file, any other run its report folder (rank 0).
  report::OutputPlan plan("certify");
  plan.AddInput(a.plant_path);
  if (!a.shard.empty()) {
    plan.AddFile(a.save, "--save", a.force, MadeByBoundcheckHdf5);
  } else if (write) {
    plan.AddFolder(target, a.out.empty() ? "the report folder" : "--out");
  }
  plan.Check();
  if (!a.shard.empty()) {
    shard::RunHeader header;
    header.command = "certify";
    header.plant_name = problem.name;
    header.plant = plant_text;
    header.seed = a.options.seed.value_or(problem.simulation.seed);
    header.options = OptionsJson(a.options, problem, a.out).dump();
    header.shard = shard::ParseShard(a.shard);
    shard::ShardSplit split(header.shard);
    report::CertifyOptions options = a.options;
    options.split = &split;
    const int rc = GuardPlantCommand(a.plant_path, replay, [&] {
      return CertifyInto(problem, std::move(plant_text), options, target, false);
    });
    {
      report::AtomicFile file(a.save, plan.Replaces(a.save));
      shard::SaveShardFile(file.path().string(), header, split.parts());
      file.Commit();
    }
    std::cout << fmt::format("certify shard {}/{} of plant {}: {} parts saved to {}; `boundcheck "
                             "merge` the {} shard files for the report\n",
                             header.shard.k, header.shard.n, problem.name, split.parts().size(),
                             a.save, header.shard.n);
    return rc;
  }
  if (exchange == nullptr) {
    return GuardPlantCommand(a.plant_path, replay, [&] {
      return CertifyInto(problem, std::move(plant_text), a.options, target, true);
    });
  }
  shard::ExchangeSplit split(*exchange);
  report::CertifyOptions options = a.options;
  options.split = &split;
  return GuardPlantCommand(a.plant_path, replay, [&] {
    return CertifyInto(problem, std::move(plant_text), options, target, write);
  });
}

int Finish(const report::CertifyData& data, const std::vector<report::FigureOutcome>& figures,
           const std::filesystem::path& target, const std::string& html_error) {
  std::cout << report::VerdictLine(data) << "\n";
  for (const auto& f : figures) {
    if (!f.ok) {
      std::cout << fmt::format("figure {} {}: {}\n", f.name, f.skipped ? "not drawn" : "not made", f.error);
    }
  }
  if (!html_error.empty()) std::cout << "report.html not made: " << html_error << "\n";
  std::cout << fmt::format("report: {}\n", (target / "report.md").string());
  if (data.options.html && html_error.empty()) {
    std::cout << fmt::format("html: {}\n", (target / "report.html").string());
  }
  return report::ExitCodeOf(data);
}

// The command line as typed, from /proc/self/cmdline (Linux); "" elsewhere.
std::string CommandLineAsTyped() {
  std::FILE* f = std::fopen("/proc/self/cmdline", "rb");
  if (!f) return "";
  std::string raw;
  char buffer[4096];
  std::size_t k;
  while ((k = std::fread(buffer, 1, sizeof buffer, f)) > 0) raw.append(buffer, k);
  std::fclose(f);
  std::vector<std::string> words;
  std::string cur;
  for (char c : raw) {
    if (c == '\0') {
      words.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::string& w = i == 0 ? std::string("boundcheck") : words[i];
    s += (i ? " " : "") + report::ShellWord(w);  // escape.h: a quote or newline kept right
  }
  return s;
}

}  // namespace

int MergeCertifyShards(std::vector<shard::ShardFile> files, const std::string& out) {
  const shard::RunHeader h = files.front().header;  // a copy: files move below
  nlohmann::json j;
  report::CertifyOptions options;
  try {
    j = nlohmann::json::parse(h.options);
    options = OptionsFromJson(j);
  } catch (const nlohmann::json::exception&) {
    throw InputError("merge: the options of the certify shards are not readable");
  }
  const Problem problem = ShardPlant(h, j);
  options.command_line = CommandLineAsTyped();
#ifdef BOUNDCHECK_SOURCE_DIR
  options.source_dir = BOUNDCHECK_SOURCE_DIR;
#endif
  report::ValidateCertifyOptions(options);
  // The report folder comes from this command line only: a folder named
  // inside a shard file (which may come from anywhere) is never written.
  if (out.empty()) {
    throw InputError("merge: --out is not given, but must name the report folder of certify "
                     "shards (the folder recorded in a shard is not used)");
  }
  const std::filesystem::path target(out);
  report::OutputPlan plan("merge");
  for (const shard::ShardFile& f : files) plan.AddInput(f.path);
  plan.AddFolder(target, "--out");
  plan.Check();
  shard::MergeSplit split(std::move(files));
  options.split = &split;
  return CertifyInto(problem, h.plant, options, target, true, [&split] { split.RequireAllUsed(); });
}

void RegisterCertify(CLI::App& app, Action& action, shard::Exchange* exchange) {
  auto* cmd = app.add_subcommand(
      "certify",
      "Certify a plant: assumptions, constants, bound curves against simulation, every "
      "registered check; writes a report folder (report.md, figures, results.json)");
  static CertifyArgs args;
#ifdef BOUNDCHECK_SOURCE_DIR
  args.options.source_dir = BOUNDCHECK_SOURCE_DIR;
#endif
  cmd->add_option("plant", args.plant_path, "plant file (TOML or JSON; keys in docs/plant-file.md)")->required();
  AddSetOption(cmd, args.sets);
  AddOutputPath(cmd, "--out", args.out, "report folder (default: reports/<name>/)");
  AddInteger(cmd, "--trials", args.options.trials, "Monte Carlo trials (default: [simulation] trials)", 1);
  AddInteger(cmd, "--horizon", args.options.horizon, "horizon T (default: [simulation] horizon)", 1);
  AddCheckOptions(cmd, args.options);
  CLI::Option* no_checks = cmd->add_flag("--no-checks", args.options.no_checks, "skip the checks");
  CLI::Option* uncontrolled =
      cmd->add_flag("--uncontrolled", args.options.uncontrolled,
                    "simulate with U_t = 0 (the paper's uncontrolled run); implies no checks");
  // Options of the checks that a run without checks would silently drop.
  const std::vector<CLI::Option*> of_checks = {cmd->get_option("--claims"),
                                               cmd->get_option("--perturb")};
  std::vector<OptionRule> rules;
  for (CLI::Option* c : of_checks) {
    rules.push_back({OptionRule::Kind::kExcludes, {uncontrolled}, {c},
                     "an uncontrolled run has no checks: they are about Algorithm 1"});
    rules.push_back({OptionRule::Kind::kExcludes, {no_checks}, {c}, "--no-checks runs no check"});
  }
  AddOptionRules(cmd, std::move(rules));
  cmd->add_flag("--html", args.options.html,
                "also write report.html beside report.md, with the figures inline (pandoc)");
  cmd->add_flag("--ledger", args.options.ledger,
                "also the slack ledger of theorem:stability-bound-all-epsilon after the checks "
                "(a section, ledger.md, two figures, results.json \"ledger\"; docs/ledger.md)");
  cmd->add_flag("--deterministic", args.options.deterministic,
                "omit the run-specific section (command line, commit, machine, run time)");
  AddShardOptions(cmd, args.shard, args.save, exchange);
  cmd->add_flag("--force", args.force,
                "--save may replace an existing file that boundcheck did not write (never the "
                "plant file)");
  cmd->callback([&action, exchange]() {
    args.options.command_line = CommandLineAsTyped();
    action = [exchange]() { return RunCertifyCommand(args, exchange); };
  });
}

}  // namespace boundcheck::cli
