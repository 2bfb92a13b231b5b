#include "app/cli/commands.h"

#include <iterator>

#include "app/cli/options.h"
#include "lib/errors.h"

namespace boundcheck::cli {
namespace {

// The one list of subcommands, in --help order, with the ones whose Monte Carlo ranges
// split over an Exchange (boundcheck-mpi's ranks).
struct SubcommandEntry {
  const char* name;
  bool splits;
  void (*add)(CLI::App& app, Action& action, shard::Exchange* exchange);
};

constexpr SubcommandEntry kSubcommands[] = {
    {"bounds", false, [](CLI::App& app, Action& action, shard::Exchange*) { RegisterBounds(app, action); }},
    {"plan", false, [](CLI::App& app, Action& action, shard::Exchange*) { RegisterPlan(app, action); }},
    {"simulate", true,
     [](CLI::App& app, Action& action, shard::Exchange* e) { RegisterSimulate(app, action, e); }},
    {"check", true,
     [](CLI::App& app, Action& action, shard::Exchange* e) { RegisterCheckCommand(app, action, e); }},
    {"certify", true,
     [](CLI::App& app, Action& action, shard::Exchange* e) { RegisterCertify(app, action, e); }},
    {"summary", false, [](CLI::App& app, Action& action, shard::Exchange*) { RegisterSummary(app, action); }},
    {"merge", false, [](CLI::App& app, Action& action, shard::Exchange*) { RegisterMerge(app, action); }},
    {"sweep", false, [](CLI::App& app, Action& action, shard::Exchange*) { RegisterSweep(app, action); }},
    {"ledger", false, [](CLI::App& app, Action& action, shard::Exchange*) { RegisterLedger(app, action); }},
};

}  // namespace

void RegisterCommands(CLI::App& app, Action& action, shard::Exchange* exchange) {
  for (const SubcommandEntry& c : kSubcommands) {
    c.add(app, action, c.splits ? exchange : nullptr);
    BOUNDCHECK_ASSERT(
        app.get_subcommands([&c](CLI::App* sub) { return sub->get_name() == c.name; }).size() == 1,
        "kSubcommands: a name differs from its subcommand's");
  }
}

bool SplitsOverRanks(const std::string& command) {
  for (const SubcommandEntry& c : kSubcommands) {
    if (command == c.name) return c.splits;
  }
  return false;
}

std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv, bool print) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every refused command line exits 2 (lib/errors.h).
    const int rc = print ? app.exit(e) : e.get_exit_code();
    return rc == 0 ? kExitOk : kExitBadInput;
  }
}

int RunAction(const Action& action, const std::function<void(const std::string&, int)>& on_error) {
  try {
    return action ? action() : kExitBadInput;
  } catch (...) {
    // One rule for every exception (ExitCodeOfException, app/cli/options.h).
    std::string message;
    const int code = ExitCodeOfException(std::current_exception(), message);
    on_error(message, code);
    return code;
  }
}

}  // namespace boundcheck::cli
