#pragma once
// Command-line validation shared by the subcommands (one place, so that every
// subcommand rejects the same inputs the same way, with exit 2 and the reason):
//
// - Integers are read as text and parsed strictly (decimal digits, an optional
//   '-', no '+', no hex, no exponent, no spaces) and range-checked: CLI11
//   itself saturates ("--seed -1" became 2^64 - 1, "--trials 1e30" the largest
//   int64) instead of refusing.
// - Contradictory options are refused with the reason (RequireNotBoth).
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

#include <CLI/CLI.hpp>

#include "lib/memory_limit.h"  // kMemoryFraction, PhysicalMemoryBytes
#include "lib/problem.h"
#include "lib/sim/simulator.h"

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
CLI::Option* AddSeed(CLI::App* cmd, std::optional<std::uint64_t>& seed, const std::string& help);
// `--threads K` read strictly into `value`: an integer in [0, MaxThreads()] (lib/parallel.h;
// 0: all hardware threads). Every subcommand's --threads goes through it, so that
// "--threads 100000" is refused (exit 2, naming the option and the limit) before any work.
CLI::Option* AddThreads(CLI::App* cmd, int& value, const std::string& help);

// `name FILE` (a file or folder the command writes) into `value`: an empty value is
// refused by the parser (exit 2) rather than read as "not given", so that a job script
// whose $OUT is unset fails instead of writing nothing, or writing elsewhere.
CLI::Option* AddOutputPath(CLI::App* cmd, const std::string& name, std::string& value,
                           const std::string& help);

// Throws InputError "COMMAND: A and B exclude each other (REASON)" when both are given.
void RequireNotBoth(const std::string& command, bool a, const std::string& a_name, bool b,
                    const std::string& b_name, const std::string& reason);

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
