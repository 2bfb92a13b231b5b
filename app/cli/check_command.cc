// `boundcheck check PLANT.toml [--claims LABEL,...] [--alpha A] [--perturb LABEL=FACTOR]...
//  [--json] [--notes] [--seed S] [--threads K] [--scale X]`: runs the registered checks
// (checks/registry.h) on one plant and reports a verdict per claim of the paper.
// Checks of the paper's printed forms (CheckSpec::printed_form, e.g.
// lemma:bound-time-stable/printed, ERRATA E5) are listed marked FINDING: a
// finding about the paper, which never changes the exit code.
// Exit codes (lib/errors.h): 0 no check of a corrected claim FAILed, 1 some
// check of a corrected claim FAILed, 2 bad input (plant file, unknown claim,
// bad --perturb / --alpha / --scale / --threads), 3 a numerical failure
// (inside any check, or outside one) and nothing FAILed: checks::ExitCodeOf, the one
// rule of every command (checks/check.h).
// Progress goes to stderr only when stderr is a terminal.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "checks/check.h"
#include "app/cli/commands.h"
#include "app/cli/merge_command.h"
#include "app/cli/json_outputs.h"
#include "app/cli/options.h"
#include "app/cli/progress_line.h"
#include "app/cli/simulate_command.h"
#include "app/report/check_run.h"
#include "app/report/output_file.h"
#include "app/report/report_writer.h"
#include "app/shard/trial_split_impl.h"
#include "checks/probability_checks.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"

namespace boundcheck::cli {
namespace {

struct CheckArgs {
  std::string plant_path;
  report::CheckOptions options;  // --claims, --alpha, --perturb, --scale, --threads, --seed
  bool json = false;
  bool notes = false;
  std::string shard;  // "K/N"
  std::string save;   // shard file
  bool force = false;  // --save may replace a file boundcheck did not write
  std::vector<std::string> sets;  // --set TABLE.KEY=VALUE
};

// The options a merge must agree on (and re-runs with), as JSON.
nlohmann::json ArgsJson(const CheckArgs& a, const Problem& problem, std::uint64_t seed) {
  nlohmann::json j = {{"source", problem.source_path}, {"notes", a.notes}, {"seed", seed},
                      {"overrides", problem.overrides}};
  report::WriteCheckOptions(a.options, j);
  return j;
}

// One status line per check on stderr, with a bar for long checks. Off a terminal
// (a batch job's log), once a check has run for 2 s: plain lines every 10 s with an
// ETA, and its verdict when it ends (app/cli/progress_line.h, whose variables apply).
class CheckProgress {
 public:
  CheckProgress() : enabled_(isatty(fileno(stderr)) != 0) {}
  void Start(std::size_t index, std::size_t count, const std::string& label) {
    prefix_ = fmt::format("[{}/{}] {}", index + 1, count, label);
    start_ = std::chrono::steady_clock::now();
    if (!enabled_) {
      plain_.emplace("boundcheck check " + prefix_);
      return;
    }
    std::fprintf(stderr, "\r\033[K%s ...", prefix_.c_str());
    std::fflush(stderr);
  }
  void Update(double fraction) {
    if (!enabled_) {
      if (plain_) plain_->Update(fraction);
      return;
    }
    const double elapsed = Elapsed();
    const double eta = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
    std::fprintf(stderr, "\r\033[K%s %s eta %.0fs", prefix_.c_str(), ProgressBar(fraction).c_str(),
                 eta);
    std::fflush(stderr);
  }
  void Done(const checks::CheckResult& r) {
    const std::string verdict = fmt::format("{} ({:.1f} s)", checks::ToString(r.verdict), Elapsed());
    if (!enabled_) {
      if (plain_) plain_->Note(verdict);
      return;
    }
    std::fprintf(stderr, "\r\033[K%s: %s\n", prefix_.c_str(), verdict.c_str());
    std::fflush(stderr);
  }

 private:
  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  bool enabled_;  // stderr is a terminal
  std::optional<ProgressLine> plain_;
  std::string prefix_;
  std::chrono::steady_clock::time_point start_;
};

std::string Num(double v) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.4g}", v);
}

void PrintTable(const Problem& problem, const checks::CheckContext& ctx,
                const std::vector<checks::CheckResult>& results,
                const checks::FamilywiseSummary& fw, bool notes, double seconds) {
  std::cout << fmt::format("plant {} ({}), seed {}, alpha {}, scale {}, {} thread{}\n",
                           problem.name, problem.source_path, ctx.seed, ctx.alpha, ctx.size_scale,
                           ctx.threads, ctx.threads == 1 ? "" : "s");
  std::size_t w = 5;
  for (const auto& r : results) w = std::max(w, r.claim.size());
  std::cout << fmt::format("{:<{}}  {:<14}  {:>10}  {:>10}  {:>8}  {:>6}  {:<21}  {:>10}\n", "claim",
                           w, "verdict", "bound", "observed", "N", "k", "interval", "slack");
  for (const auto& r : results) {
    std::string verdict = checks::ToString(r.verdict);
    if (r.verdict_unadjusted) verdict += "*";
    if (checks::IsPrintedFormCheck(r.claim)) verdict += " FINDING";
    const std::string interval = fmt::format("[{}, {}]", Num(r.interval_lo), Num(r.interval_hi));
    std::cout << fmt::format("{:<{}}  {:<14}  {:>10}  {:>10}  {:>8}  {:>6}  {:<21}  {:>10}\n",
                             r.claim, w, verdict, Num(r.bound), Num(r.observed), r.trials,
                             r.violations, interval, Num(r.slack));
  }
  std::cout << fmt::format(
      "family-wise control: {} over {} statistical checks at alpha {} ({} FAIL and {} PASS "
      "downgraded to INCONCLUSIVE, marked *)\n",
      fw.method, fw.family_size, fw.alpha, fw.downgraded_fail, fw.downgraded_pass);
  if (std::any_of(results.begin(), results.end(),
                  [](const auto& r) { return checks::IsPrintedFormCheck(r.claim); })) {
    std::cout << "FINDING: a check of a form as printed in the paper (before the errata); its "
                 "verdict is a finding about the paper and does not change the exit code\n";
  }
  for (const auto& r : results) {
    if (r.perturb_factor != 1.0) {
      std::cout << fmt::format("perturbed: {} bound x {}\n", r.claim, r.perturb_factor);
    }
  }
  if (notes) {
    for (const auto& r : results) {
      std::cout << "\n== " << r.claim << ": " << r.title << "\n" << r.notes << "\n";
      if (!r.familywise.empty()) std::cout << r.familywise << "\n";
    }
  }
  std::cout << fmt::format("total {:.1f} s\n", seconds);
}

struct CheckRun {
  checks::CheckContext ctx;
  std::vector<checks::CheckResult> results;
  checks::FamilywiseSummary fw;
};

// Before any check runs: the Monte Carlo of the probability checks keeps the statistics
// of ScaledTrials(simulation.trials, --scale) trials (checks/probability_checks.h), so
// too many for this machine are refused now (exit 2), not by the first check that
// allocates.
void RequireCheckMemory(const CheckArgs& a, const Problem& problem) {
  const bool probability = std::any_of(
      checks::AllChecks().begin(), checks::AllChecks().end(), [&](const checks::CheckSpec& s) {
        return s.kind == checks::ClaimKind::kProbability &&
               (a.options.claims.empty() ||
                std::find(a.options.claims.begin(), a.options.claims.end(), s.label) !=
                    a.options.claims.end());
      });
  if (!probability) return;
  sim::Options so;
  so.trials = checks::ScaledTrials(problem.simulation.trials, a.options.scale);
  so.horizon = problem.simulation.horizon;
  so.estimation_error = true;
  RequireSimulationMemory(problem, so, "key 'simulation.trials' x --scale");
}

// The selected checks, one at a time with a progress line each, then the family-wise
// control over all of them (report::RunChecksInTurn, as the Python module's check()).
CheckRun ExecuteChecks(const CheckArgs& a, checks::CheckContext ctx, const Problem& problem,
                       checks::TrialSplit* split) {
  ctx.problem = &problem;
  ctx.seed = a.options.seed.value_or(problem.simulation.seed);
  ctx.split = split;
  CheckProgress progress;
  ctx.progress = [&progress](double f) { progress.Update(f); };
  report::CheckTurnHooks hooks;
  hooks.before = [&progress](std::size_t i, std::size_t n, const std::string& label) {
    progress.Start(i, n, label);
  };
  hooks.after = [&progress](const checks::CheckResult& r) { progress.Done(r); };
  checks::RunReport turn = report::RunChecksInTurn(ctx, a.options.claims, hooks);
  CheckRun run;
  run.results = std::move(turn.results);
  run.fw = turn.familywise;
  ctx.progress = nullptr;
  ctx.split = nullptr;
  run.ctx = std::move(ctx);
  return run;
}

int ReportChecks(const CheckArgs& a, const Problem& problem, const CheckRun& run, double seconds) {
  const checks::CheckContext& ctx = run.ctx;
  const std::vector<checks::CheckResult>& results = run.results;
  if (a.json) {
    std::cout << CheckJson(problem, ctx, results, run.fw, seconds).dump(2) << "\n";
  } else {
    PrintTable(problem, ctx, results, run.fw, a.notes, seconds);
  }
  // The one exit-code rule (checks/check.h ExitCodeOf): a refuted corrected claim 1,
  // else a numerical failure in any check 3, else 0 (check does not decide the theorem).
  const std::vector<std::string> failed = checks::NumericalFailures(results);
  if (!failed.empty() && !a.json) {
    std::string claims;
    for (const std::string& c : failed) claims += (claims.empty() ? "" : ", ") + c;
    std::cerr << "check: numerical failure in " << claims << ": verdict unknown (see --notes)\n";
  }
  return checks::ExitCodeOf(results);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int RunCheck(const CheckArgs& a, shard::Exchange* exchange) {
  const auto start = std::chrono::steady_clock::now();
  // The options, before the plant is read (--shard/--save: the parser, AddShardOptions).
  const checks::CheckContext ctx = report::CheckContextOf(a.options, "check");
  if (a.plant_path.empty()) throw InputError("check: a plant file is required");
  // The --save file, checked before any work (app/report/output_file.h).
  report::OutputPlan plan("check");
  plan.AddInput(a.plant_path);
  if (!a.save.empty()) plan.AddFile(a.save, "--save", a.force, MadeByBoundcheckHdf5);
  plan.Check();
  // The plant as used (--set applied): a shard file holds its text, the merge reads it back.
  const PlantSource source = ReadPlantSource(a.plant_path, a.sets);
  const Problem& problem = source.problem;
  RequireCheckMemory(a, problem);
  if (exchange != nullptr) {
    shard::ExchangeSplit split(*exchange);
    const CheckRun run = ExecuteChecks(a, ctx, problem, &split);
    if (exchange->rank() != 0) return kExitOk;
    return ReportChecks(a, problem, run, SecondsSince(start));
  }
  if (a.shard.empty()) return ReportChecks(a, problem, ExecuteChecks(a, ctx, problem, nullptr),
                                           SecondsSince(start));
  shard::RunHeader header;
  header.command = "check";
  header.plant_name = problem.name;
  header.plant = source.toml_text;
  header.seed = a.options.seed.value_or(problem.simulation.seed);
  header.options = ArgsJson(a, problem, header.seed).dump();
  header.shard = shard::ParseShard(a.shard);
  shard::ShardSplit split(header.shard);
  const CheckRun run = ExecuteChecks(a, ctx, problem, &split);
  {
    report::AtomicFile file(a.save, plan.Replaces(a.save));
    shard::SaveShardFile(file.path().string(), header, split.parts());
    file.Commit();
  }
  std::cout << fmt::format("check shard {}/{} of plant {}: {} parts saved to {} ({:.1f} s); "
                           "`boundcheck merge` the {} shard files for the verdicts\n",
                           header.shard.k, header.shard.n, problem.name, split.parts().size(),
                           a.save, SecondsSince(start), header.shard.n);
  // A check that failed numerically here makes this part exit 3, as the unsharded run
  // would (its result is in the shard file: the merge exits 3 too).
  return checks::NumericalFailures(run.results).empty() ? kExitOk : kExitNumerical;
}

}  // namespace

int MergeCheckShards(std::vector<shard::ShardFile> files, bool json) {
  const auto start = std::chrono::steady_clock::now();
  const shard::RunHeader h = files.front().header;  // a copy: files move below
  const nlohmann::json o = ShardOptions(h, "check");
  CheckArgs a;
  report::ReadCheckOptions(o, a.options);
  a.notes = o.value("notes", false);
  a.options.seed = o.value("seed", std::uint64_t{1});
  a.json = json;
  const Problem problem = ShardPlant(h, o);
  const checks::CheckContext ctx = report::CheckContextOf(a.options, "check");
  shard::MergeSplit split(std::move(files));
  const CheckRun run = ExecuteChecks(a, ctx, problem, &split);
  split.RequireAllUsed();
  return ReportChecks(a, problem, run, SecondsSince(start));
}

void RegisterCheckCommand(CLI::App& app, Action& action, shard::Exchange* exchange) {
  auto* cmd = app.add_subcommand("check", "Monte Carlo / adversarial checks of the paper's claims");
  static CheckArgs args;
  cmd->add_option("plant", args.plant_path, "plant file (TOML or JSON)")->required();
  AddSetOption(cmd, args.sets);
  AddCheckOptions(cmd, args.options);
  cmd->add_flag("--json", args.json, "print one JSON object");
  cmd->add_flag("--notes", args.notes, "print each check's notes after the table");
  AddShardOptions(cmd, args.shard, args.save, exchange);
  cmd->add_flag("--force", args.force,
                "--save may replace an existing file that boundcheck did not write");
  cmd->callback([&action, exchange]() {
    action = [exchange]() {
      return GuardPlantCommand(args.plant_path,
                               ReplayCommand(args.plant_path, {}, {}, args.options.seed, false, false),
                               [exchange] { return RunCheck(args, exchange); });
    };
  });
}

}  // namespace boundcheck::cli
