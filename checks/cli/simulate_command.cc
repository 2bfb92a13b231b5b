// `boundcheck simulate`: placeholder until the Monte Carlo engine lands.
#include <iostream>

#include "checks/cli/commands.h"
#include "lib/errors.h"

namespace boundcheck::cli {

void RegisterSimulate(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("simulate", "Monte Carlo of the closed loop of Algorithm 1");
  cmd->callback([&action]() {
    action = []() {
      std::cerr << "boundcheck: simulate is not built yet\n";
      return static_cast<int>(kExitNumerical);
    };
  });
}

}  // namespace boundcheck::cli
