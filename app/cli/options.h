#pragma once
// Command-line validation shared by the subcommands (one place, so that every
// subcommand rejects the same inputs the same way, with exit 2 and the reason):
//
// - Integers are read as text and parsed strictly (decimal digits, an optional
//   '-', no '+', no hex, no exponent, no spaces) and range-checked: CLI11
//   itself saturates ("--seed -1" became 2^64 - 1, "--trials 1e30" the largest
//   int64) instead of refusing.
// - The options of the checks (--claims, --alpha, --perturb, --scale, --threads,
//   --seed) are defined once (app/report/check_run.h: name, help, default, rule) and
//   added by AddCheckOptions; --threads and --seed alone by AddThreads and AddSeed.
// - Contradictory options (pairs that exclude each other, one that needs another) are
//   refused by the parser with the reason (AddOptionRules): exit 2, nothing done.
// - Before a Monte Carlo allocates, the memory it keeps is estimated and too
//   much is refused naming the key (RequireSimulationMemory).
// - At the command boundary (GuardPlantCommand), failures reachable from a
//   valid plant file are reported naming the plant file: a non-finite
//   statistic (exit 3, with the trial, the time and the command that replays
//   it), exhausted memory, and any exception of Eigen, Boost, NLopt or the
//   standard library.

#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/report/check_run.h"

#include "lib/memory_limit.h"  // kMemoryFraction, PhysicalMemoryBytes
#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::shard {
class Exchange;
}

namespace boundcheck::cli {

// Parses `text` as a decimal integer in [min, max]; throws CLI::ValidationError
// "OPTION: 'TEXT' is not an integer in [MIN, MAX]" otherwise.
std::int64_t ParseInteger(const std::string& option, const std::string& text, std::int64_t min,
                          std::int64_t max);
std::uint64_t ParseUnsigned(const std::string& option, const std::string& text);  // [0, 2^64)

// `--name VALUE` read strictly into `value` (see above).
CLI::Option* AddInteger(CLI::App* cmd, const std::string& name, std::optional<std::int64_t>& value,
                        const std::string& help, std::int64_t min,
                        std::int64_t max = std::numeric_limits<std::int64_t>::max());
CLI::Option* AddInteger(CLI::App* cmd, const std::string& name, int& value, const std::string& help,
                        int min, int max = std::numeric_limits<int>::max());
// `--seed S` read strictly into `seed` (an integer in [0, 2^64)); help report::kSeedOption.
CLI::Option* AddSeed(CLI::App* cmd, std::optional<std::uint64_t>& seed);
// `--threads K` read strictly into `value`: an integer in [0, MaxThreads()] (lib/parallel.h;
// 0: all hardware threads). Every subcommand's --threads goes through it, so that
// "--threads 100000" is refused (exit 2, naming the option and the limit) before any work.
CLI::Option* AddThreads(CLI::App* cmd, int& value);

// The options of the checks into `options` (check and certify; names, help and defaults:
// app/report/check_run.h): --claims L1,L2 (split at commas, spaces trimmed, read by
// report::ClaimList), --alpha, --perturb LABEL=FACTOR (repeatable), --scale, --threads
// (AddThreads), --seed (AddSeed). Their rules are report::CheckContextOf's, which the
// command calls before any work.
void AddCheckOptions(CLI::App* cmd, report::CheckOptions& options);

// A rule between options of one subcommand, checked by the parser once the subcommand's
// arguments are read (AddOptionRules): exit 2, nothing done. A side is given when any of
// its options is. CLI11's own excludes()/needs() would say "--a excludes --b" and lose
// the reason, so the rules print "COMMAND: A and B exclude each other (REASON)",
// "COMMAND: A is given without B (REASON)" and "COMMAND: A REASON" (kRefused: an option
// this program does not take, e.g. --shard under boundcheck-mpi).
struct OptionRule {
  enum class Kind { kExcludes, kNeeds, kRefused };
  Kind kind;
  std::vector<CLI::Option*> a;
  std::vector<CLI::Option*> b;  // empty for kRefused
  std::string reason;           // "" : none (kExcludes, kNeeds)
  std::string b_name = "";      // how B is named ("": its options' names, joined by '/')
};
void AddOptionRules(CLI::App* cmd, std::vector<OptionRule> rules);

// `--shard K/N` and `--save FILE.h5` (AddOutputPath) of simulate, check and certify, with
// their one rule: each needs the other, and under boundcheck-mpi (`exchange` non-null)
// --shard is refused (the ranks split the work). Returns the --shard option.
CLI::Option* AddShardOptions(CLI::App* cmd, std::string& shard, std::string& save,
                             const shard::Exchange* exchange);

// `name FILE` (a file or folder the command writes) into `value`: an empty value is
// refused by the parser (exit 2) rather than read as "not given", so that a job script
// whose $OUT is unset fails instead of writing nothing, or writing elsewhere.
CLI::Option* AddOutputPath(CLI::App* cmd, const std::string& name, std::string& value,
                           const std::string& help);

// Refuses a Monte Carlo whose statistics (lib/sim/simulator.h: |X_t| and the
// estimation error on the t-grid, |Xbar_tau| on the tau-grid, max |U_t| and one
// first-violation time per bound curve, per trial) would need more memory
// than kMemoryFraction of this machine's: InputError naming `trials_key`
// ("--trials" or "key 'simulation.trials'"), the number of trials and the
// memory needed. `extra_per_trial` bytes are what the caller keeps besides.
void RequireSimulationMemory(const Problem& problem, const sim::Options& options,
                             const std::string& trials_key, double extra_per_trial = 0.0);

// Runs `body` and translates what escapes from it into the messages of a
// plant file (`plant_path`): NonFiniteError -> NumericalError naming the
// trial, the time and `replay` (the simulate command that writes that trial's
// trajectory, with TRIAL standing for the trial index); std::bad_alloc and
// any other std::exception -> NumericalError naming the plant file.
// InputError and NumericalError pass unchanged, except that the plant file
// is named when the message does not name it.
int GuardPlantCommand(const std::string& plant_path, const std::string& replay,
                      const std::function<int()>& body);

// The exit code of an exception that reached a command's boundary (lib/errors.h, one
// rule for boundcheck and boundcheck-mpi): InputError 2, NumericalError 3, any other
// exception 3 (std::bad_alloc, a library's exception, one rethrown from a worker thread
// by ParallelFor); `message` is what to print after "PROGRAM: ".
int ExitCodeOfException(std::exception_ptr error, std::string& message);

// The simulate command that replays trial TRIAL of a run ("boundcheck simulate
// PLANT --replay TRIAL --trajectory trial-TRIAL.csv" with the run's trials,
// horizon, seed and mode, each only when given on the command line).
std::string ReplayCommand(const std::string& plant_path, std::optional<std::int64_t> trials,
                          std::optional<std::int64_t> horizon, std::optional<std::uint64_t> seed,
                          bool uncontrolled, bool frozen);

}  // namespace boundcheck::cli
