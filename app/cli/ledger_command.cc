// `boundcheck ledger PLANT.toml [--tau T] [--chains safe,calibrated,oracle]
//  [--order one,proof,shapley] [--shapley-links] [--link ID=paper|auto|off|VALUE]...
//  [--eps-policy fraction|fixed|min-sup] [--trials N] [--horizon H] [--max-horizon HMAX]
//  [--calibration-start TA] [--alpha A] [--seed S] [--threads K] [--scale X]
//  [--from-results DIR/results.json] [--json] [--out DIR] [--set TABLE.KEY=VALUE]...`:
// the slack ledger of theorem:stability-bound-all-epsilon along its proof (docs/ledger.md;
// ../shared/design/slack-ledger.md §4.1): per link the paper's constant, its substitutes
// and what each costs in orders of T_0, tau_0', ln K, B(tau*) and the first informative
// tau (app/report/ledger.h computes it; ledger_json.h, markdown_ledger.h and
// ledger_figures.h present it). The default output is the text table; --json prints
// "boundcheck.ledger" (docs/schema/ledger.schema.json); --out DIR writes a folder
// (ledger.json, ledger.md, ledger.txt and the two figures) through the one writer
// (app/report/output_dir.h).
//
// Exit codes (lib/errors.h): 0 done; 1 a calibrated substitute failed its fresh-trial
// validation (it is refused, not used); 2 bad input (the plant file, an option, an unknown
// link id or a bad value, a --from-results file that is not this plant's certify results,
// an output that may not be written); 3 a numerical failure.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/json_outputs.h"
#include "app/cli/options.h"
#include "app/cli/progress_line.h"
#include "app/report/format.h"
#include "app/report/ledger.h"
#include "app/report/ledger_figures.h"
#include "app/report/ledger_json.h"
#include "app/report/markdown_ledger.h"
#include "app/report/output_dir.h"
#include "app/report/output_file.h"
#include "bounds/quantities.h"
#include "checks/check.h"
#include "lib/bounded_file.h"
#include "lib/errors.h"
#include "lib/json_output.h"
#include "lib/parallel.h"
#include "lib/plant_source.h"
#include "lib/strings.h"
#include "lib/untrusted_json.h"

namespace boundcheck::cli {
namespace ledger_command {
namespace {

namespace fs = std::filesystem;
using report::FormatNumber;

struct LedgerArgs {
  std::string plant_path;
  std::vector<std::string> sets;
  std::optional<double> tau;
  std::vector<std::string> chains, orders;
  bool shapley_links = false;
  std::vector<std::string> links;  // ID=paper|auto|off|VALUE
  std::vector<std::string> perturb;  // estim-envelope=FACTOR (negative control)
  std::string eps_policy = "fraction";
  std::optional<std::int64_t> trials, horizon, max_horizon, calibration_start;
  double alpha = 0.05;
  std::optional<std::uint64_t> seed;
  int threads = 1;
  double scale = 1.0;
  std::string from_results;
  bool json = false;
  std::string out;
};

// The largest results.json --from-results reads (the summary page's cap: a certify
// report of 10^4 grid points is well below it).
constexpr std::size_t kMaxResultsBytes = std::size_t{16} << 20;
// The longest tau grid read from it.
constexpr std::size_t kMaxResultsGrid = 1'000'000;
// --from-results is accepted when its recorded tau_0' and ln K are this plant's to the
// 10 significant digits results.json keeps.
constexpr double kResultsRelTolerance = 1e-9;

constexpr const char* kChainNames[] = {"safe", "calibrated", "oracle"};
constexpr const char* kOrderNames[] = {"one", "proof", "shapley"};

// A finite real number, strictly: the whole text (std::from_chars), no "nan", "inf", hex.
double ParseReal(const std::string& option, const std::string& text) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v, std::chars_format::general);
  if (text.empty() || ec != std::errc() || ptr != end || !std::isfinite(v)) {
    throw CLI::ValidationError(option,
                               fmt::format("'{}' is not a finite number", PrintableText(text, 60)));
  }
  return v;
}

CLI::Option* AddReal(CLI::App* cmd, const std::string& name, std::optional<double>& value,
                     const std::string& help) {
  return cmd
      ->add_option_function<std::string>(
          name, [&value, name](const std::string& text) { value = ParseReal(name, text); }, help)
      ->type_name("X");
}
CLI::Option* AddReal(CLI::App* cmd, const std::string& name, double& value, const std::string& help) {
  return cmd
      ->add_option_function<std::string>(
          name, [&value, name](const std::string& text) { value = ParseReal(name, text); },
          fmt::format("{} (default: {})", help, value))
      ->type_name("X");
}

// The comma list `given` of --chains / --order: each one of `names`, none twice.
std::vector<std::string> NameList(const std::string& option, const std::vector<std::string>& given,
                                  const std::vector<std::string>& names) {
  std::vector<std::string> out;
  for (std::string v : given) {
    v.erase(std::remove(v.begin(), v.end(), ' '), v.end());
    if (v.empty()) continue;
    if (std::find(names.begin(), names.end(), v) == names.end()) {
      throw InputError(fmt::format("ledger: {} names '{}', but must name {}", option,
                                   PrintableText(v, 60), Join(names, ", ")));
    }
    if (std::find(out.begin(), out.end(), v) != out.end()) {
      throw InputError(fmt::format("ledger: {} names '{}' twice, but must name each once", option, v));
    }
    out.push_back(v);
  }
  if (out.empty()) {
    throw InputError(fmt::format("ledger: {} is empty, but must name at least one of {}", option,
                                 Join(names, ", ")));
  }
  return out;
}

std::string LinkIdList() { return ledger::kLinkIdNames.List("", ", "); }

// --link ID=paper|auto|off|VALUE, each link once.
std::map<ledger::LinkId, ledger::LinkChoice> LinkChoices(const std::vector<std::string>& given) {
  std::map<ledger::LinkId, ledger::LinkChoice> out;
  for (const std::string& g : given) {
    const std::size_t eq = g.find('=');
    if (eq == std::string::npos) {
      throw InputError(fmt::format("ledger: --link is '{}', but must be ID=paper|auto|off|VALUE "
                                   "with ID one of {}",
                                   PrintableText(g, 60), LinkIdList()));
    }
    const std::string id_text = g.substr(0, eq), mode = g.substr(eq + 1);
    const std::optional<ledger::LinkId> id = ledger::LinkIdFromString(id_text);
    if (!id) {
      throw InputError(fmt::format("ledger: --link names the link '{}', but must name one of {}",
                                   PrintableText(id_text, 60), LinkIdList()));
    }
    if (out.count(*id)) {
      throw InputError(fmt::format("ledger: --link gives the link '{}' twice, but must give each "
                                   "link at most once",
                                   id_text));
    }
    ledger::LinkChoice c;
    if (mode == "paper") {
      c.mode = ledger::LinkMode::kPaper;
    } else if (mode == "auto") {
      c.mode = ledger::LinkMode::kAuto;
    } else if (mode == "off") {
      c.mode = ledger::LinkMode::kOff;
    } else {
      double v = 0.0;
      const char* end = mode.data() + mode.size();
      const auto [ptr, ec] = std::from_chars(mode.data(), end, v, std::chars_format::general);
      if (mode.empty() || ec != std::errc() || ptr != end || !std::isfinite(v)) {
        throw InputError(fmt::format("ledger: --link {} is '{}', but must be paper, auto, off or "
                                     "a finite number",
                                     id_text, PrintableText(mode, 60)));
      }
      c.mode = ledger::LinkMode::kValue;
      c.value = v;
    }
    out[*id] = c;
  }
  return out;
}

// What --from-results gives the ledger: the simulated (1 - delta)-quantile of |Xbar_tau| at
// the last tau of its grid <= tau_star (nullopt, with the reason in `why`, when the run
// simulated no Algorithm 1 or its grid starts after tau_star).
struct FromResults {
  std::optional<double> quantile;
  double tau = 0.0;
  std::string why;
  std::string note;  // set when the quantile is taken at a tau other than tau_star
};

[[noreturn]] void RefuseResults(const std::string& path, const std::string& what,
                                const std::string& rule) {
  throw InputError(fmt::format("ledger: --from-results '{}': {}, but must be {}",
                               PrintableText(path, 200), what, rule));
}

bool CloseTo(double a, double b) {
  return std::abs(a - b) <= kResultsRelTolerance * std::max(std::abs(a), std::abs(b));
}

// Reads a certify run's results.json (an untrusted file: lib/bounded_file.h and
// lib/untrusted_json.h) and checks that it is this plant's: format "boundcheck.results",
// the plant's name, and the run's tau_0' and ln K equal to this plant's. Its tau grid
// and quantiles are checked before use (increasing, nonnegative, finite or null, as long
// as each other, at most kMaxResultsGrid points).
FromResults ReadFromResults(const std::string& path, const Problem& problem,
                            const bounds::Quantities& q, double tau_star) {
  const BoundedFile read = ReadBoundedRegularFile(path, kMaxResultsBytes);
  if (read.problem) {
    switch (*read.problem) {
      case FileProblem::kMissing:
      case FileProblem::kReadFailed:
      case FileProblem::kCannotOpen:
        RefuseResults(path, fmt::format("cannot be read ({})", std::strerror(read.error)),
                      "a readable file");
      case FileProblem::kDirectory:
      case FileProblem::kNotRegular: RefuseResults(path, "is not a regular file", "a regular file");
      case FileProblem::kTooLarge:
      case FileProblem::kGrew:
        RefuseResults(path, fmt::format("is larger than {} bytes", kMaxResultsBytes),
                      fmt::format("at most {} bytes", kMaxResultsBytes));
    }
  }
  const nlohmann::json j = ParseUntrustedJson(read.text, "ledger: --from-results '" + path + "'",
                                              kMaxResultsBytes);
  if (!j.is_object() || !j.contains("format") || j.at("format") != "boundcheck.results") {
    RefuseResults(path, "is not a certify report's results.json (its format is not "
                        "\"boundcheck.results\")",
                  "the results.json of `boundcheck certify`");
  }
  if (!j.contains("version") || j.at("version") != kJsonFormatVersion) {
    RefuseResults(path, "has another version", fmt::format("version {}", kJsonFormatVersion));
  }
  const nlohmann::json& plant = j.contains("plant") ? j.at("plant") : nlohmann::json();
  if (!plant.is_object() || !plant.contains("name") || !plant.at("name").is_string() ||
      plant.at("name").get<std::string>() != problem.name) {
    RefuseResults(path, "is not of this plant (its plant.name differs)",
                  fmt::format("a report of the plant '{}'", PrintableText(problem.name, 60)));
  }
  // The run's baseline: the same tau_0' and ln K as this plant's (a --set, another file
  // of the same name or an edited results.json is refused).
  const nlohmann::json* quantities = nullptr;
  if (j.contains("bounds") && j.at("bounds").is_object() && j.at("bounds").contains("quantities")) {
    quantities = &j.at("bounds").at("quantities");
  }
  if (quantities == nullptr || !quantities->is_object()) {
    RefuseResults(path, "has no bounds.quantities", "a certify report's results.json");
  }
  const auto same = [&](const char* key, std::optional<double> ours) {
    const nlohmann::json& v = quantities->contains(key) ? quantities->at(key) : nlohmann::json();
    if (!ours || !std::isfinite(*ours)) return;  // the ledger refuses such a plant itself
    if (!v.is_number() || !CloseTo(v.get<double>(), *ours)) {
      RefuseResults(path,
                    fmt::format("records bounds.quantities.{} = {}", key,
                                v.is_number() ? FormatNumber(v.get<double>()) : v.dump()),
                    fmt::format("this plant's {} (the run of this plant file and its --set "
                                "values)",
                                FormatNumber(*ours)));
    }
  };
  same("tau0_prime_approx", q.tau0_prime_approx);
  same("log_K", q.log_K);

  FromResults out;
  const nlohmann::json& settings = j.contains("settings") ? j.at("settings") : nlohmann::json();
  const nlohmann::json& sim = j.contains("simulation") ? j.at("simulation") : nlohmann::json();
  if (!settings.is_object() || !settings.contains("mode") ||
      settings.at("mode") != sim::ToString(sim::Mode::kAlgorithm1) || sim.is_null()) {
    out.why = "the report simulated no Algorithm 1 (--uncontrolled or no simulation)";
    return out;
  }
  if (!sim.is_object() || !sim.contains("subsampled_norm") ||
      !sim.at("subsampled_norm").is_object()) {
    RefuseResults(path, "has no simulation.subsampled_norm", "a certify report's results.json");
  }
  const nlohmann::json& sub = sim.at("subsampled_norm");
  const nlohmann::json& tau = sub.contains("tau") ? sub.at("tau") : nlohmann::json();
  const nlohmann::json& qs =
      sub.contains("quantile_1_minus_delta") ? sub.at("quantile_1_minus_delta") : nlohmann::json();
  if (!tau.is_array() || !qs.is_array() || tau.size() != qs.size() || tau.size() > kMaxResultsGrid) {
    RefuseResults(path,
                  "simulation.subsampled_norm.tau and .quantile_1_minus_delta are not two arrays "
                  "of one length",
                  fmt::format("two arrays of one length, at most {}", kMaxResultsGrid));
  }
  double previous = -1.0;
  for (std::size_t i = 0; i < tau.size(); ++i) {
    if (!tau[i].is_number() || !(tau[i].get<double>() > previous)) {
      RefuseResults(path, fmt::format("simulation.subsampled_norm.tau[{}] is {}", i, tau[i].dump()),
                    "a number above the one before it (an increasing grid from 0)");
    }
    previous = tau[i].get<double>();
    if (!(qs[i].is_null() || (qs[i].is_number() && qs[i].get<double>() >= 0.0))) {
      RefuseResults(path,
                    fmt::format("simulation.subsampled_norm.quantile_1_minus_delta[{}] is {}", i,
                                qs[i].dump()),
                    "a nonnegative number or null");
    }
    if (previous <= tau_star) {
      out.tau = previous;
      out.quantile = qs[i].is_null() ? std::nullopt : std::optional<double>(qs[i].get<double>());
    }
  }
  if (tau.empty() || tau[0].get<double>() > tau_star) {
    out.quantile.reset();
    out.why = "the report's tau grid starts after tau_star";
  } else if (!out.quantile) {
    out.why = fmt::format("the report's quantile at tau = {} is null", FormatNumber(out.tau));
  } else if (out.tau != tau_star) {
    out.note = fmt::format("the observed quantile is the report's at tau = {}, the last point of "
                           "its grid before tau* = {}",
                           FormatNumber(out.tau), FormatNumber(tau_star));
  }
  return out;
}

int RunLedger(const LedgerArgs& a) {
  // 1. Everything that can be refused without the plant's quantities.
  ledger::LedgerSettings settings;
  if (a.tau) {
    if (!(*a.tau > 0.0)) {
      throw InputError(fmt::format("ledger: --tau is {}, but must be > 0 (a block time)",
                                   FormatNumber(*a.tau)));
    }
    settings.tau_star = *a.tau;
  }
  if (!a.chains.empty()) {
    settings.chains = NameList("--chains", a.chains, {std::begin(kChainNames), std::end(kChainNames)});
  }
  if (!a.orders.empty()) {
    settings.orders = NameList("--order", a.orders, {std::begin(kOrderNames), std::end(kOrderNames)});
  }
  settings.shapley_links = a.shapley_links;
  settings.links = LinkChoices(a.links);
  const std::optional<ledger::EpsPolicy> policy = ledger::EpsPolicyFromString(a.eps_policy);
  if (!policy) {
    throw InputError(fmt::format("ledger: --eps-policy is '{}', but must be {}",
                                 PrintableText(a.eps_policy, 60), ledger::kEpsPolicyNames.List()));
  }
  settings.eps_policy = *policy;
  checks::RequireAlpha("--alpha", a.alpha);
  settings.alpha = a.alpha;
  checks::RequireSizeScale("--scale", a.scale);
  // The measurements (checks/ledger_measurements.h): their defaults unless given.
  ledger::MeasurementSettings& m = settings.measure;
  if (a.trials) m.trials = *a.trials;
  const double scaled = std::ceil(static_cast<double>(m.trials) * a.scale);
  if (!(scaled <= 1e9)) {
    throw InputError(fmt::format("ledger: --trials x --scale is {}, but must be at most 10^9",
                                 FormatNumber(scaled)));
  }
  m.trials = static_cast<std::int64_t>(scaled);
  if (a.horizon) m.horizon = *a.horizon;
  if (a.max_horizon) m.max_horizon = *a.max_horizon;
  if (a.calibration_start) m.calibration_start = *a.calibration_start;
  if (a.horizon && a.max_horizon && *a.horizon > *a.max_horizon) {
    throw InputError(fmt::format("ledger: --horizon is {}, but must be at most --max-horizon ({})",
                                 *a.horizon, *a.max_horizon));
  }
  if (a.calibration_start && a.horizon && *a.calibration_start >= *a.horizon) {
    throw InputError(fmt::format("ledger: --calibration-start is {}, but must be below --horizon ({})",
                                 *a.calibration_start, *a.horizon));
  }
  // --perturb ID=FACTOR, the negative control of the calibration (as check's --perturb for a
  // claim's bound): only the link whose substitute is validated on fresh trials.
  if (a.perturb.size() > 1) {
    throw InputError("ledger: --perturb is given more than once, but must be given at most once");
  }
  for (const std::string& text : a.perturb) {
    const auto [id, factor] = checks::ParsePerturbation(text);
    if (id != ledger::ToString(ledger::LinkId::kEstimEnvelope)) {
      throw InputError(fmt::format("ledger: --perturb names the link '{}', but must name {} (the "
                                   "one substitute validated on fresh trials)",
                                   PrintableText(id, 60),
                                   ledger::ToString(ledger::LinkId::kEstimEnvelope)));
    }
    m.envelope_perturb = factor;
  }
  m.alpha_envelope = a.alpha / 2.0;
  m.alpha_growth = a.alpha / 2.0;
  m.threads = ResolveThreads(a.threads);
  if (!a.from_results.empty()) {
    settings.from_results = a.from_results;
    settings.measure_links = false;  // no simulation: the C links are unavailable
  }
  if (a.plant_path.empty()) throw InputError("ledger: a plant file is required");

  // 2. Every output, before any work (app/report/output_file.h, output_dir.h).
  report::OutputPlan outputs("ledger");
  outputs.AddInput(a.plant_path);
  if (!a.from_results.empty()) outputs.AddInput(a.from_results);
  if (!a.out.empty()) outputs.AddFolder(a.out, "--out");
  outputs.Check();

  const Problem problem = LoadPlant(a.plant_path, a.sets);
  m.seed = a.seed.value_or(problem.simulation.seed);

  {
    bounds::Quantities q;
    {
      PhaseProgress progress("boundcheck ledger");
      bounds::QuantitiesOptions options{.certified_alternative = false, .design_queries = false};
      options.on_phase = [&progress](int phase, std::string_view what) {
        progress.Phase(phase, bounds::kQuantityPhases, std::string(what));
      };
      q = bounds::ComputeQuantities(problem, options);
    }
    if (!q.epsilon || !q.log_K) {
      throw InputError(fmt::format(
          "ledger: the theorem's quantities of plant {} are undefined (epsilon or ln K; "
          "`boundcheck bounds {}` says which assumption fails), but must be defined for its "
          "proof to have a ledger",
          problem.name, a.plant_path));
    }
    // A user value the link cannot take is refused before any measurement.
    for (const auto& [id, choice] : settings.links) {
      if (choice.mode != ledger::LinkMode::kValue) continue;
      ledger::ChainOverrides scratch;
      ledger::ApplyUserValue(id, choice.value, problem, q, scratch);
    }
    const double tau_star = settings.tau_star > 0.0
                                ? settings.tau_star
                                : static_cast<double>(problem.simulation.horizon) / problem.kappa;
    std::string from_results_note;
    if (!a.from_results.empty()) {
      const FromResults fr = ReadFromResults(a.from_results, problem, q, tau_star);
      settings.observed_quantile_at_tau = fr.quantile;
      if (!fr.quantile) from_results_note = "--from-results: no observed quantile: " + fr.why;
      if (!fr.note.empty()) from_results_note = "--from-results: " + fr.note;
    }
    ProgressLine line("boundcheck ledger: measurements");
    settings.measure.progress = [&line](double f) { line.Update(f); };
    ledger::LedgerResult result = ledger::ComputeLedger(problem, q, settings);
    line.Done();
    if (!from_results_note.empty()) result.notes.push_back(from_results_note);
    if (m.envelope_perturb != 1.0) {
      result.notes.push_back(fmt::format(
          "--perturb estim-envelope={}: the calibrated S-hat multiplied by {} before its "
          "fresh-trial validation (a negative control, not a substitute)",
          FormatNumber(m.envelope_perturb), FormatNumber(m.envelope_perturb)));
    }
    if (!result.observed_quantile_at_tau) {
      result.observed_quantile_at_tau = settings.observed_quantile_at_tau;
    }

    const std::string text = report::LedgerText(problem, result);
    const nlohmann::json json = report::LedgerJson(problem, result);
    if (!a.out.empty()) {
      report::StagedDirectory staged(a.out);
      const std::vector<report::FigureOutcome> figures =
          report::DrawLedgerFigures(problem, result, staged.path());
      report::RequireFiguresMade(figures, staged.target());
      report::WriteTextFile(staged.path() / "ledger.json", json.dump(2) + "\n");
      report::WriteTextFile(staged.path() / "ledger.txt", text);
      report::WriteTextFile(staged.path() / "ledger.md",
                            report::LedgerMarkdownPage(problem, result, figures));
      staged.Commit();
      std::cerr << "ledger: " << (staged.target() / "ledger.md").string() << "\n";
    }
    std::cout << (a.json ? json.dump(2) + "\n" : text) << std::flush;
    return result.validation_failed ? kExitCheckFailed : kExitOk;
  }
}

}  // namespace
}  // namespace ledger_command

void RegisterLedger(CLI::App& app, Action& action) {
  using ledger_command::AddReal;
  auto* cmd = app.add_subcommand(
      "ledger",
      "The slack ledger of theorem:stability-bound-all-epsilon: what each link of its proof "
      "costs in orders of T_0, tau_0', ln K and the bound, with safe substitutes (docs/ledger.md)");
  static ledger_command::LedgerArgs args;
  cmd->add_option("plant", args.plant_path, "plant file (TOML or JSON)")->required();
  AddSetOption(cmd, args.sets);
  AddReal(cmd, "--tau", args.tau, "the block time tau* of B(tau*) (default: the horizon / kappa)");
  cmd->add_option("--chains", args.chains, "the chains: safe, calibrated, oracle (default: safe,calibrated)")
      ->allow_extra_args(false)
      ->delimiter(',')
      ->type_name("NAME,...");
  cmd->add_option("--order", args.orders, "the effects: one, proof, shapley (default: all three)")
      ->allow_extra_args(false)
      ->delimiter(',')
      ->type_name("NAME,...");
  cmd->add_flag("--shapley-links", args.shapley_links,
                "also the Shapley values over links (2^L chain evaluations, seconds)");
  cmd->add_option("--link", args.links,
                  "ID=paper|auto|off|VALUE (repeatable): force a link's substitute; VALUE is "
                  "user-given (class U). IDs: " + ledger_command::LinkIdList())
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->type_name("ID=MODE");
  cmd->add_option("--eps-policy", args.eps_policy,
                  "how eps follows a moved epsilon_max: fraction, fixed or min-sup")
      ->capture_default_str();
  AddInteger(cmd, "--trials", args.trials,
             "trials of each calibration (pilot; the validation uses as many fresh ones)", 10,
             100'000'000);
  AddInteger(cmd, "--horizon", args.horizon, "the first calibration horizon H (steps)", 2,
             2'000'000'000);
  AddInteger(cmd, "--max-horizon", args.max_horizon, "HMAX, the longest horizon (steps; default 2e7)",
             2, 2'000'000'000);
  AddInteger(cmd, "--calibration-start", args.calibration_start,
             "T_a, where the calibrated envelope starts (default max(1000, 100 (n + m)))", 1,
             2'000'000'000);
  AddReal(cmd, "--alpha", args.alpha, "the ledger's confidence budget, split evenly over its C links");
  AddSeed(cmd, args.seed);
  AddThreads(cmd, args.threads);
  AddReal(cmd, "--scale", args.scale, "multiplies the calibration trials");
  cmd->add_option("--perturb", args.perturb,
                  "estim-envelope=FACTOR: multiply the calibrated S-hat by FACTOR before its "
                  "fresh-trial validation (negative control: a large FACTOR must FAIL it, exit 1)")
      ->type_name("ID=FACTOR");
  cmd->add_option("--from-results", args.from_results,
                  "DIR/results.json of a certify run of this plant: no simulation (C links "
                  "unavailable), its simulated quantile beside the bound")
      ->type_name("FILE");
  cmd->add_flag("--json", args.json, "print one JSON object (docs/schema/ledger.schema.json)");
  AddOutputPath(cmd, "--out", args.out,
                "DIR: write ledger.json, ledger.md, ledger.txt and the two figures there");
  AddOptionRules(cmd, {{OptionRule::Kind::kExcludes,
                        {cmd->get_option("--from-results")},
                        {cmd->get_option("--trials"), cmd->get_option("--horizon"),
                         cmd->get_option("--max-horizon"), cmd->get_option("--calibration-start"),
                         cmd->get_option("--scale"), cmd->get_option("--perturb")},
                        "--from-results runs no simulation"}});
  cmd->callback([&action]() {
    action = []() {
      return GuardPlantCommand(args.plant_path, "", [] { return ledger_command::RunLedger(args); });
    };
  });
}

}  // namespace boundcheck::cli
