// boundcheck: certify a plant against the paper's bounds.
//   boundcheck bounds PLANT.toml [--json]
//   boundcheck simulate PLANT.toml [...]
//   boundcheck check PLANT.toml [--claims ...] [--perturb LABEL=FACTOR] [--json] [...]
//   boundcheck certify PLANT.toml [--out DIR] [...]
//   boundcheck summary --out DIR --figure NAME|TITLE|DIR,DIR,... [...]
//   boundcheck merge FILE.h5... [--json] [--out DIR]
//   boundcheck sweep PLANT.toml --set KEY=LO:STEP:HI --set KEY=V1,V2,... [--csv|--json] [...]
// Exit codes: lib/errors.h (0 ok, 1 a check failed, 2 bad input, 3 numerical
// failure, 4 the theorem does not apply).

#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "app/cli/options.h"
#include "lib/errors.h"

int main(int argc, char** argv) {
  CLI::App app{"boundcheck: explicit bounds, Monte Carlo and empirical checks for "
               "certainty-equivalent saturated deadbeat control (Algorithm 1)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(BOUNDCHECK_VERSION));
  boundcheck::cli::Action action;
  boundcheck::cli::RegisterBounds(app, action);
  boundcheck::cli::RegisterSimulate(app, action);
  boundcheck::cli::RegisterCheckCommand(app, action);
  boundcheck::cli::RegisterCertify(app, action);
  boundcheck::cli::RegisterSummary(app, action);
  boundcheck::cli::RegisterMerge(app, action);
  boundcheck::cli::RegisterSweep(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : boundcheck::kExitBadInput;
  }
  try {
    return action ? action() : boundcheck::kExitBadInput;
  } catch (...) {
    // One rule for every exception (app/cli/options.h ExitCodeOfException).
    std::string message;
    const int code = boundcheck::cli::ExitCodeOfException(std::current_exception(), message);
    std::cerr << "boundcheck: " << message << "\n";
    return code;
  }
}
