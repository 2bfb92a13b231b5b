// `boundcheck plan PLANT.toml [--claims LABEL,...] [--alpha A] [--trials N] [--batch-size B]
//  [--scale X] [--set K=V]... [--json] [--out FILE] [--figure FILE.svg] [--force]
//  [--threads K]`: before any simulation, the design of each probability claim under the
// anytime design (checks::ProbabilityDesigns, with the context `check` and `certify` build)
// and its exact operating characteristic (stats::PlanAt: P(PASS), P(FAIL),
// P(INCONCLUSIVE), the expected and the 90th-percentile trials at the true rates 0, δ/10,
// δ/2, δ, 2δ), as a table or JSON ("boundcheck.plan", docs/schema/plan.schema.json), and
// the operating-characteristic figure (app/report/plan.h; docs/checker.md, "The planner").
// Exit codes (lib/errors.h): 0, 2 bad input (plant file, unknown claim, no probability
// claim among --claims, bad --alpha / --trials / --batch-size / --scale, an output that
// may not be written), 3 a numerical failure of the plant's quantities.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/json_outputs.h"
#include "app/cli/options.h"
#include "app/report/check_run.h"
#include "app/report/gnuplot_figure.h"
#include "app/report/output_file.h"
#include "app/report/plan.h"
#include "checks/registry.h"
#include "checks/sequential.h"
#include "lib/bounded_file.h"
#include "lib/errors.h"
#include "lib/json_output.h"
#include "lib/plant_source.h"
#include "lib/strings.h"

namespace boundcheck::cli {
namespace {

struct PlanArgs {
  std::string plant_path;
  // --claims, --alpha, --scale, --batch-size, --stopping, --threads (and --perturb, --seed)
  report::CheckOptions options;
  std::optional<std::int64_t> trials;  // [simulation] trials, as certify --trials
  bool batch_size_given = false;       // --batch-size was given
  std::vector<std::string> sets;
  bool json = false;
  std::string out;     // the table or the JSON into FILE instead of stdout
  std::string figure;  // FILE.svg (and FILE.dat, FILE.gp)
  bool force = false;
};

// The most trials a claim's budget may have here: the planner's dynamic programming keeps
// the distribution of the violation count (up to the budget) at every batch, so its work
// grows with the batches times the count's window; 10^6 trials in batches of 50 take 2 s
// for the five rates on one core.
constexpr std::int64_t kPlanMaxTrials = 1'000'000;
// And at most this many batches: 10^5 batches of one trial take about 6 s for the five
// rates on one core; 10^6 would take minutes.
constexpr std::int64_t kPlanMaxBatches = 100'000;

// Whether `path` is an output of an earlier `plan --out` (replaced without --force): a text
// table starting with its heading, or JSON of format "boundcheck.plan".
bool MadeByBoundcheckPlan(const std::filesystem::path& path) {
  const BoundedFile f = ReadBoundedRegularFile(path.string(), std::size_t{64} << 20);
  if (f.problem) return false;
  if (f.text.rfind("boundcheck plan: ", 0) == 0) return true;
  const nlohmann::json j = nlohmann::json::parse(f.text, nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.value("format", std::string()) == "boundcheck.plan";
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

int RunPlan(const PlanArgs& a) {
  // The options of the checks, validated as check and certify validate them.
  checks::CheckContext ctx = report::CheckContextOf(a.options, "plan");
  if (ctx.stopping != checks::Stopping::kAnytime) {
    throw InputError(fmt::format("plan: --stopping is '{}', but must be anytime: the fixed design "
                                 "looks once, at the budget, and has no stopping to plan",
                                 a.options.stopping));
  }
  if (a.plant_path.empty()) throw InputError("plan: a plant file is required");
  if (!a.figure.empty() && !EndsWith(a.figure, ".svg")) {
    throw InputError(fmt::format("plan: --figure is '{}', but must name an .svg file", a.figure));
  }
  // Every output, before any work (app/report/output_file.h).
  report::OutputPlan outputs("plan");
  outputs.AddInput(a.plant_path);
  if (!a.out.empty()) outputs.AddFile(a.out, "--out", a.force, MadeByBoundcheckPlan);
  std::vector<std::filesystem::path> figure_files;
  if (!a.figure.empty()) {
    const std::filesystem::path svg(a.figure);
    figure_files = {svg, std::filesystem::path(svg).replace_extension(".dat"),
                    std::filesystem::path(svg).replace_extension(".gp")};
    outputs.AddFile(figure_files[0], "--figure", a.force, report::FigureFilesMadeByBoundcheck);
    outputs.AddFile(figure_files[1], "--figure (its .dat)", a.force,
                    report::FigureFilesMadeByBoundcheck);
    outputs.AddFile(figure_files[2], "--figure (its .gp)", a.force,
                    report::FigureFilesMadeByBoundcheck);
  }
  outputs.Check();

  Problem problem = LoadPlant(a.plant_path, a.sets);
  if (a.trials) problem.simulation.trials = *a.trials;
  const std::int64_t trials = problem.simulation.trials;
  const std::string trials_name = a.trials ? "--trials" : "key 'simulation.trials'";
  const std::int64_t batch = ctx.batch_size;  // --batch-size, validated by CheckContextOf
  if (a.batch_size_given && batch > trials) {
    throw InputError(fmt::format(
        "plan: --batch-size is {}, but must be in [1, {}] (the trials, {}): a batch larger "
        "than the budget is the fixed design",
        batch, trials, trials_name));
  }
  std::vector<std::string> claims = a.options.claims;
  if (claims.empty()) {
    for (const checks::CheckSpec& s : checks::AllChecks()) claims.push_back(s.label);
  }
  ctx.problem = &problem;
  ctx.seed = a.options.seed.value_or(problem.simulation.seed);
  ctx.family_size = checks::StatisticalFamilySize(a.options.claims);
  ctx.quantities_once = checks::MakeQuantitiesOnce();
  const std::vector<checks::ClaimDesign> designs = checks::ProbabilityDesigns(ctx, claims);
  if (designs.empty()) {
    throw InputError(fmt::format("plan: --claims names no probability claim ({}): plan plans the "
                                 "probability claims' trials",
                                 Join(claims, ", ")));
  }
  for (const checks::ClaimDesign& d : designs) {
    if (d.budget > kPlanMaxTrials) {
      throw InputError(fmt::format(
          "plan: the budget of {} is {} trials ({} x --scale), but must be at most {} to plan",
          d.claim, d.budget, trials_name, kPlanMaxTrials));
    }
    const std::int64_t batches = (d.budget + d.batch_size - 1) / d.batch_size;
    if (batches > kPlanMaxBatches) {
      throw InputError(fmt::format(
          "plan: {} has {} batches (budget {} / --batch-size {}), but must have at most {} to plan",
          d.claim, batches, d.budget, d.batch_size, kPlanMaxBatches));
    }
  }

  const std::vector<report::ClaimPlan> plans = report::PlanClaims(designs, ctx.threads);
  std::string text;
  if (a.json) {
    nlohmann::json body = report::PlanJson(plans);
    body["source"] = problem.source_path;
    body["plant"] = problem.name;
    body["overrides"] = problem.overrides;
    body["scale"] = ctx.size_scale;
    text = VersionedJson("plan", std::move(body)).dump(2) + "\n";
  } else {
    const checks::ClaimDesign& d = designs.front();
    text = report::PlanTable(
        fmt::format("boundcheck plan: plant {} ({}), alpha {}, m = {} statistical claim{} "
                    "(alpha_stop = alpha/m = {}), batches of {}, scale {}",
                    problem.name, problem.source_path, d.alpha, d.family_size,
                    d.family_size == 1 ? "" : "s", fmt::format("{:.6g}", d.alpha_stop), batch,
                    ctx.size_scale),
        plans);
  }
  if (a.out.empty()) {
    std::cout << text << std::flush;
  } else {
    report::WriteFileAtomically(a.out, text, outputs.Replaces(a.out));
  }
  if (!a.figure.empty()) {
    bool replace = false;
    for (const auto& f : figure_files) replace = replace || outputs.Replaces(f);
    const report::Figure figure =
        report::OperatingCharacteristicFigure(problem.name, designs, ctx.threads);
    const report::FigureResult r = report::DrawSvg(figure, a.figure, replace);
    if (!r.ok) {
      throw InputError(fmt::format("plan: --figure '{}' was not drawn: {}", a.figure, r.error));
    }
    std::cerr << "plan: figure " << r.path << (r.error.empty() ? "" : " (" + r.error + ")") << "\n";
  }
  return kExitOk;
}

}  // namespace

void RegisterPlan(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "plan",
      "Before any simulation: each probability claim's design and its exact operating "
      "characteristic (P(PASS), P(FAIL), P(INCONCLUSIVE), trials) against the true rate");
  static PlanArgs args;
  cmd->add_option("plant", args.plant_path, "plant file (TOML or JSON)")->required();
  AddSetOption(cmd, args.sets);
  AddCheckOptions(cmd, args.options);
  AddInteger(cmd, "--trials", args.trials,
             "the [simulation] trials, as certify --trials: the budget of the per-tau claims "
             "(the others have their own, times --scale)",
             1, kPlanMaxTrials);
  cmd->add_flag("--json", args.json, "print one JSON object (docs/schema/plan.schema.json)");
  AddOutputPath(cmd, "--out", args.out, "FILE: write the table (or the JSON) there, not to stdout");
  AddOutputPath(cmd, "--figure", args.figure,
                "FILE.svg: the operating-characteristic figure (gnuplot; .dat and .gp beside it)");
  cmd->add_flag("--force", args.force,
                "--out and --figure may replace files boundcheck did not write (never the plant "
                "file)");
  // The options of the checks that change no design: refused, with the reason.
  AddOptionRules(cmd, {{OptionRule::Kind::kRefused,
                        {cmd->get_option(std::string(report::kPerturbOption.flag))},
                        {},
                        "changes a claim's bound, not its design: plan simulates nothing"},
                       {OptionRule::Kind::kRefused,
                        {cmd->get_option(std::string(report::kSeedOption.flag))},
                        {},
                        "chooses the trials, not the design: plan simulates nothing"}});
  cmd->callback([&action, cmd]() {
    args.batch_size_given = cmd->get_option(std::string(report::kBatchSizeOption.flag))->count() > 0;
    action = []() {
      return GuardPlantCommand(args.plant_path, "", [] { return RunPlan(args); });
    };
  });
}

}  // namespace boundcheck::cli
