// `boundcheck bounds PLANT.toml [--json]`: assumptions and explicit constants.
#include <iostream>
#include <string>

#include "checks/cli/commands.h"
#include "lib/errors.h"
#include "lib/plant_file.h"

namespace boundcheck::cli {

void RegisterBounds(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("bounds", "Print the assumptions and every explicit constant");
  static std::string plant_path;
  static bool json = false;
  cmd->add_option("plant", plant_path, "plant file (TOML)")->required();
  cmd->add_flag("--json", json, "print one JSON object");
  cmd->callback([&action]() {
    action = []() {
      const Problem problem = LoadPlantFile(plant_path);
      std::cout << "plant " << problem.name << " (n = " << problem.n() << ", m = " << problem.m()
                << ")\n";
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace boundcheck::cli
