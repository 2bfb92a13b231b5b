#pragma once
// The subcommands of `boundcheck`. Each Register* adds its subcommand to `app`
// and sets `action` (run when that subcommand was chosen; returns the exit code).

#include <functional>

#include <CLI/CLI.hpp>

namespace boundcheck::shard {
class Exchange;
}

namespace boundcheck::cli {

using Action = std::function<int()>;

// simulate, check and certify take an optional Exchange: boundcheck-mpi's
// processes (app/mpi/), over which every trial range is split (null: one process).
void RegisterBounds(CLI::App& app, Action& action);
void RegisterSimulate(CLI::App& app, Action& action, shard::Exchange* exchange = nullptr);
// `boundcheck check` (named so as not to clash with checks::RegisterCheck).
void RegisterCheckCommand(CLI::App& app, Action& action, shard::Exchange* exchange = nullptr);
void RegisterCertify(CLI::App& app, Action& action, shard::Exchange* exchange = nullptr);
void RegisterSummary(CLI::App& app, Action& action);
// `boundcheck merge FILE.h5... [--json] [--out DIR]`: shard files into the unsplit output.
void RegisterMerge(CLI::App& app, Action& action);
void RegisterSweep(CLI::App& app, Action& action);

}  // namespace boundcheck::cli
