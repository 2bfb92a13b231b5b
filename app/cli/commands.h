#pragma once
// The subcommands of `boundcheck`. Each Register* adds its subcommand to `app`
// and sets `action` (run when that subcommand was chosen; returns the exit code).

#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace boundcheck::shard {
class Exchange;
}

namespace boundcheck::cli {

using Action = std::function<int()>;

// simulate, check and certify take an optional Exchange: boundcheck-mpi's
// processes (app/mpi/), over which every trial range is split (null: one process).
void RegisterBounds(CLI::App& app, Action& action);
// `boundcheck plan PLANT.toml [...]`: the probability claims' designs and their exact
// operating characteristic, before any simulation (app/cli/plan_command.cc).
void RegisterPlan(CLI::App& app, Action& action);
void RegisterSimulate(CLI::App& app, Action& action, shard::Exchange* exchange = nullptr);
// `boundcheck check` (named so as not to clash with checks::RegisterCheck).
void RegisterCheckCommand(CLI::App& app, Action& action, shard::Exchange* exchange = nullptr);
void RegisterCertify(CLI::App& app, Action& action, shard::Exchange* exchange = nullptr);
void RegisterSummary(CLI::App& app, Action& action);
// `boundcheck merge FILE.h5... [--json] [--out DIR]`: shard files into the unsplit output.
void RegisterMerge(CLI::App& app, Action& action);
void RegisterSweep(CLI::App& app, Action& action);
// `boundcheck ledger PLANT.toml [...]`: the slack ledger of Theorem 2 (app/cli/ledger_command.cc).
void RegisterLedger(CLI::App& app, Action& action);

// Every subcommand above, in --help order: the one list of `boundcheck` and
// `boundcheck-mpi` (app/mpi/main.cc). simulate, check and certify get `exchange`
// (SplitsOverRanks); the others run on rank 0 alone under MPI.
void RegisterCommands(CLI::App& app, Action& action, shard::Exchange* exchange = nullptr);
// Whether `command` splits its Monte Carlo ranges over an Exchange.
bool SplitsOverRanks(const std::string& command);

// Parses the command line into `app`: nullopt when the chosen subcommand's action is to
// run; otherwise the exit code: 0 after --help or --version, kExitBadInput (2) for any
// refused command line, nothing having been done. CLI11's message is printed when `print`.
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv, bool print = true);

// Runs `action`: its exit code, or, for an exception that escapes it, the exit code of
// ExitCodeOfException (app/cli/options.h), after `on_error(message, code)` (which prints
// it; boundcheck-mpi aborts the job there).
int RunAction(const Action& action, const std::function<void(const std::string&, int)>& on_error);

}  // namespace boundcheck::cli
