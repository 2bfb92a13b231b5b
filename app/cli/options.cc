#include "app/cli/options.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <new>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/parallel.h"
#include "lib/plant_file.h"
#include "lib/sim/finite_check.h"
#include "lib/strings.h"

namespace boundcheck::cli {
namespace {

std::string RangeText(std::int64_t min, std::int64_t max) {
  const auto bound = [](std::int64_t v) {
    if (v == std::numeric_limits<std::int64_t>::max()) return std::string("2^63 - 1");
    if (v == std::numeric_limits<std::int64_t>::min()) return std::string("-2^63");
    if (v == std::numeric_limits<int>::max()) return std::string("2^31 - 1");
    return fmt::format("{}", v);
  };
  return fmt::format("[{}, {}]", bound(min), bound(max));
}

// Decimal digits with an optional leading '-', nothing else.
bool IsDecimal(const std::string& text) {
  const std::size_t start = !text.empty() && text[0] == '-' ? 1 : 0;
  if (text.size() == start || text.size() > 40) return false;
  for (std::size_t i = start; i < text.size(); ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
  }
  return true;
}

[[noreturn]] void Refuse(const std::string& option, const std::string& text, const std::string& expected) {
  throw CLI::ValidationError(option, fmt::format("'{}' is not {}", PrintableText(text, 60), expected));
}

std::string HumanBytes(double bytes) {
  const char* units[] = {"bytes", "KB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (bytes >= 1000.0 && u < 6) {
    bytes /= 1000.0;
    ++u;
  }
  return fmt::format("{:.3g} {}", bytes, units[u]);
}

// `message`, led by the plant file unless it names it already.
std::string WithPlant(const std::string& plant_path, const std::string& message) {
  if (plant_path.empty() || message.find(plant_path) != std::string::npos) return message;
  return plant_path + ": " + message;
}

}  // namespace

std::int64_t ParseInteger(const std::string& option, const std::string& text, std::int64_t min,
                          std::int64_t max) {
  const std::string expected = "an integer in " + RangeText(min, max);
  if (!IsDecimal(text)) Refuse(option, text, expected);
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || v < min || v > max)
    Refuse(option, text, expected);
  return v;
}

std::uint64_t ParseUnsigned(const std::string& option, const std::string& text) {
  const std::string expected = "an integer in [0, 2^64 - 1]";
  if (!IsDecimal(text) || text[0] == '-') Refuse(option, text, expected);
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size()) Refuse(option, text, expected);
  return v;
}

CLI::Option* AddInteger(CLI::App* cmd, const std::string& name, std::optional<std::int64_t>& value,
                        const std::string& help, std::int64_t min, std::int64_t max) {
  return cmd
      ->add_option_function<std::string>(
          name, [&value, name, min, max](const std::string& text) { value = ParseInteger(name, text, min, max); },
          help)
      ->type_name("INT");
}

CLI::Option* AddInteger(CLI::App* cmd, const std::string& name, int& value, const std::string& help,
                        int min, int max) {
  return cmd
      ->add_option_function<std::string>(
          name,
          [&value, name, min, max](const std::string& text) {
            value = static_cast<int>(ParseInteger(name, text, min, max));
          },
          fmt::format("{} (default: {})", help, value))
      ->type_name("INT");
}

CLI::Option* AddSeed(CLI::App* cmd, std::optional<std::uint64_t>& seed) {
  const std::string name(report::kSeedOption.flag);
  return cmd
      ->add_option_function<std::string>(
          name, [&seed, name](const std::string& text) { seed = ParseUnsigned(name, text); },
          std::string(report::kSeedOption.help))
      ->type_name("UINT64");
}

CLI::Option* AddOutputPath(CLI::App* cmd, const std::string& name, std::string& value,
                           const std::string& help) {
  return cmd->add_option(name, value, help)
      ->check(CLI::Validator(
          [](std::string& text) {
            return text.empty() ? std::string("is empty, but must name a file or folder")
                                : std::string();
          },
          "PATH"));
}

CLI::Option* AddThreads(CLI::App* cmd, int& value) {
  return AddInteger(cmd, std::string(report::kThreadsOption.flag), value,
                    std::string(report::kThreadsOption.help), 0, MaxThreads());
}

void AddCheckOptions(CLI::App* cmd, report::CheckOptions& o) {
  const std::string claims(report::kClaimsOption.flag);
  cmd->add_option_function<std::vector<std::string>>(
         claims,
         [&o, claims](const std::vector<std::string>& given) {
           std::vector<std::string> labels;
           for (std::string label : given) {  // CLI11 split the values at commas
             label.erase(std::remove(label.begin(), label.end(), ' '), label.end());
             if (!label.empty()) labels.push_back(label);
           }
           try {
             o.claims = report::ClaimList(labels, claims);
           } catch (const InputError& e) {
             throw CLI::ValidationError(e.what());  // a parse error: exit 2
           }
         },
         std::string(report::kClaimsOption.help))
      ->allow_extra_args(false)  // one value per --claims: never the plant file after it
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->delimiter(',')
      ->type_name("LABEL,...");
  cmd->add_option(std::string(report::kAlphaOption.flag), o.alpha,
                  std::string(report::kAlphaOption.help))
      ->capture_default_str();
  cmd->add_option(std::string(report::kPerturbOption.flag), o.perturb,
                  std::string(report::kPerturbOption.help))
      ->allow_extra_args(false)  // one LABEL=FACTOR per --perturb: never the plant file after it
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->type_name("LABEL=FACTOR");
  cmd->add_option(std::string(report::kScaleOption.flag), o.scale,
                  std::string(report::kScaleOption.help))
      ->capture_default_str();
  cmd->add_option(std::string(report::kStoppingOption.flag), o.stopping,
                  std::string(report::kStoppingOption.help))
      ->capture_default_str()
      ->type_name("anytime|fixed");
  cmd->add_option(std::string(report::kBatchSizeOption.flag), o.batch_size,
                  std::string(report::kBatchSizeOption.help))
      ->capture_default_str()
      ->type_name("N");
  AddThreads(cmd, o.threads);
  AddSeed(cmd, o.seed);
}

namespace {

// What the rules of each subcommand are (AddOptionRules appends; the parser reads them).
std::map<const CLI::App*, std::vector<OptionRule>>& RulesOf() {
  static std::map<const CLI::App*, std::vector<OptionRule>> rules;
  return rules;
}

bool Given(const std::vector<CLI::Option*>& side) {
  return std::any_of(side.begin(), side.end(), [](const CLI::Option* o) { return o->count() > 0; });
}

std::string NameOf(const std::vector<CLI::Option*>& side) {
  std::vector<std::string> names;
  for (const CLI::Option* o : side) names.push_back(o->get_name());
  return Join(names, "/");
}

void CheckRules(const CLI::App* cmd) {
  for (const OptionRule& r : RulesOf()[cmd]) {
    if (!Given(r.a) || (r.kind != OptionRule::Kind::kRefused && Given(r.b) == (r.kind == OptionRule::Kind::kNeeds)))
      continue;
    const std::string a = NameOf(r.a);
    const std::string b = r.b_name.empty() ? NameOf(r.b) : r.b_name;
    const std::string why = r.reason.empty() ? "" : " (" + r.reason + ")";
    switch (r.kind) {
      case OptionRule::Kind::kExcludes:
        throw CLI::ValidationError(
            fmt::format("{}: {} and {} exclude each other{}", cmd->get_name(), a, b, why));
      case OptionRule::Kind::kNeeds:
        throw CLI::ValidationError(fmt::format("{}: {} is given without {}{}", cmd->get_name(), a, b, why));
      case OptionRule::Kind::kRefused:
        throw CLI::ValidationError(fmt::format("{}: {} {}", cmd->get_name(), a, r.reason));
    }
  }
}

}  // namespace

void AddOptionRules(CLI::App* cmd, std::vector<OptionRule> rules) {
  std::vector<OptionRule>& all = RulesOf()[cmd];
  for (OptionRule& r : rules) {
    BOUNDCHECK_ASSERT(!r.a.empty() && (r.kind == OptionRule::Kind::kRefused) == r.b.empty(),
                      "an option rule needs its options");
    all.push_back(std::move(r));
  }
  cmd->parse_complete_callback([cmd] { CheckRules(cmd); });
}

CLI::Option* AddShardOptions(CLI::App* cmd, std::string& shard, std::string& save,
                             const shard::Exchange* exchange) {
  CLI::Option* shard_option =
      cmd->add_option("--shard", shard, "run part K of N of every Monte Carlo range (K/N)")
          ->type_name("K/N");
  CLI::Option* save_option =
      AddOutputPath(cmd, "--save", save, "with --shard: the shard file for `boundcheck merge` (HDF5)");
  std::vector<OptionRule> rules = {
      {OptionRule::Kind::kNeeds, {shard_option}, {save_option}, "the part is only useful merged"},
      {OptionRule::Kind::kNeeds, {save_option}, {shard_option}, "use --shard 1/1 for one part"}};
  if (exchange != nullptr) {
    rules.push_back({OptionRule::Kind::kRefused, {shard_option}, {},
                     "is for separate processes; boundcheck-mpi splits over its ranks"});
  }
  AddOptionRules(cmd, std::move(rules));
  return shard_option;
}

void RequireSimulationMemory(const Problem& problem, const sim::Options& options,
                             const std::string& trials_key, double extra_per_trial) {
  const std::int64_t trials = options.trials >= 0 ? options.trials : problem.simulation.trials;
  const std::int64_t from = options.trials_from;
  const std::int64_t to = options.trials_to >= 0 ? options.trials_to : trials;
  const std::int64_t horizon = options.horizon >= 0 ? options.horizon : problem.simulation.horizon;
  if (trials < 1 || horizon < 1 || to <= from || problem.kappa < 1) return;  // Simulate says why
  // The grids are logarithmic: a few hundred points at most.
  const double t_points = static_cast<double>(
      sim::MakeGrid(horizon, options.grid_points_per_decade, options.times, "times").size());
  const double tau_points = static_cast<double>(
      sim::MakeGrid(horizon / problem.kappa, options.grid_points_per_decade, options.block_times,
                    "block_times")
          .size());
  const double per_trial =
      sim::ResultBytes(1, static_cast<std::size_t>(t_points), static_cast<std::size_t>(tau_points),
                       options.estimation_error, options.bounds.size()) +
      extra_per_trial;
  const double count = static_cast<double>(to - from);
  const double needed = per_trial * count;
  const double limit = MemoryLimitBytes();
  if (needed <= limit) return;
  const auto max_trials = static_cast<std::int64_t>(std::floor(limit / per_trial));
  throw InputError(fmt::format(
      "{}: {} is {}, but must be at most {} on this machine: the Monte Carlo keeps {:.0f} bytes "
      "per trial ({} + {} grid points), so {} trials need {}, more than {:.0f}% of this machine's "
      "memory ({})",
      problem.source_path.empty() ? problem.name : problem.source_path, trials_key, to - from,
      max_trials, per_trial, t_points, tau_points, to - from, HumanBytes(needed),
      100 * kMemoryFraction, HumanBytes(PhysicalMemoryBytes())));
}

int ExitCodeOfException(std::exception_ptr error, std::string& message) {
  try {
    std::rethrow_exception(error);
  } catch (const InputError& e) {
    message = fmt::format("error: {}", e.what());
    return kExitBadInput;
  } catch (const OutOfMemoryError& e) {
    message = fmt::format("out of memory: {}", e.what());
    return kExitNumerical;
  } catch (const NumericalError& e) {
    // A best value is printed where there is one (a search's, a root finder's).
    message = std::isnan(e.best_value())
                  ? fmt::format("numerical failure: {}", e.what())
                  : fmt::format("numerical failure: {} (best value {})", e.what(), e.best_value());
    return kExitNumerical;
  } catch (const std::bad_alloc&) {
    message = "out of memory";
    return kExitNumerical;
  } catch (const std::exception& e) {
    message = fmt::format("numerical failure: {}", e.what());
    return kExitNumerical;
  } catch (...) {
    message = "numerical failure: an unknown exception";
    return kExitNumerical;
  }
}

std::string ReplayCommand(const std::string& plant_path, std::optional<std::int64_t> trials,
                          std::optional<std::int64_t> horizon, std::optional<std::uint64_t> seed,
                          bool uncontrolled, bool frozen) {
  std::string s = "boundcheck simulate " + plant_path + " --replay TRIAL --trajectory trial-TRIAL.csv";
  if (trials) s += fmt::format(" --trials {}", *trials);
  if (horizon) s += fmt::format(" --horizon {}", *horizon);
  if (seed) s += fmt::format(" --seed {}", *seed);
  if (uncontrolled) s += " --uncontrolled";
  if (frozen) s += " --frozen";
  return s;
}

int GuardPlantCommand(const std::string& plant_path, const std::string& replay,
                      const std::function<int()>& body) {
  try {
    return body();
  } catch (const sim::NonFiniteError& e) {
    std::string command = replay;
    const std::string trial = fmt::format("{}", e.trial());
    for (std::size_t at; (at = command.find("TRIAL")) != std::string::npos;)
      command.replace(at, 5, trial);
    throw NumericalError(WithPlant(plant_path, fmt::format("the simulation is not finite: {}",
                                                           e.what())) +
                             fmt::format("; nothing is written. Its trajectory: {}", command),
                         e.best_value());
  } catch (const InputError&) {
    throw;  // names its file or option already
  } catch (const OutOfMemoryError&) {
    throw;
  } catch (const NumericalError& e) {
    throw NumericalError(WithPlant(plant_path, e.what()), e.best_value());
  } catch (const std::bad_alloc&) {
    throw OutOfMemoryError(WithPlant(plant_path, "fewer trials, a shorter horizon or a smaller "
                                                 "--scale need less"));
  } catch (const std::exception& e) {
    throw NumericalError(WithPlant(plant_path, fmt::format("internal numerical failure: {}", e.what())),
                         std::nan(""));
  }
}

}  // namespace boundcheck::cli
