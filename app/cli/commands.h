#pragma once
// The subcommands of `boundcheck`. Each Register* adds its subcommand to `app`
// and sets `action` (run when that subcommand was chosen; returns the exit code).

#include <functional>

#include <CLI/CLI.hpp>

namespace boundcheck::cli {

using Action = std::function<int()>;

void RegisterBounds(CLI::App& app, Action& action);
void RegisterSimulate(CLI::App& app, Action& action);
// `boundcheck check` (named so as not to clash with checks::RegisterCheck).
void RegisterCheckCommand(CLI::App& app, Action& action);
void RegisterCertify(CLI::App& app, Action& action);
void RegisterSummary(CLI::App& app, Action& action);
void RegisterSweep(CLI::App& app, Action& action);

}  // namespace boundcheck::cli
