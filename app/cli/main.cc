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

#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"boundcheck: explicit bounds, Monte Carlo and empirical checks for "
               "certainty-equivalent saturated deadbeat control (Algorithm 1)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(BOUNDCHECK_VERSION));
  boundcheck::cli::Action action;
  boundcheck::cli::RegisterCommands(app, action);
  if (const std::optional<int> rc = boundcheck::cli::ParseCommandLine(app, argc, argv)) return *rc;
  return boundcheck::cli::RunAction(action, [](const std::string& message, int) {
    std::cerr << "boundcheck: " << message << "\n";
  });
}
