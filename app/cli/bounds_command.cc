// `boundcheck bounds PLANT.toml [--json]`: the assumptions with their margins
// and every explicit constant of the paper (bounds/quantities.h).
#include <iostream>
#include <string>

#include "bounds/quantities_io.h"
#include "app/cli/commands.h"
#include "app/cli/options.h"
#include "lib/errors.h"
#include "lib/plant_file.h"

namespace boundcheck::cli {

void RegisterBounds(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "bounds", "Print the assumptions (with margins) and every explicit constant of the paper");
  static std::string plant_path;
  static bool json = false;
  cmd->add_option("plant", plant_path, "plant file (TOML; keys in docs/plant-file.md)")
      ->required();
  cmd->add_flag("--json", json, "print one JSON object instead of a table");
  cmd->callback([&action]() {
    action = []() {
      const Problem problem = LoadPlantFile(plant_path);
      bounds::Quantities q;
      GuardPlantCommand(plant_path, "", [&] {
        q = bounds::ComputeQuantities(problem, {.certified_alternative = true});
        return 0;
      });
      if (json) {
        std::cout << bounds::ToJson(q, problem).dump(2) << "\n";
      } else {
        std::cout << bounds::ToTable(q, problem);
      }
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace boundcheck::cli
