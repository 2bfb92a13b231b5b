// `boundcheck bounds PLANT.toml [--json] [--certified-alternative] [--design] [--all]`:
// the assumptions with their margins and every explicit constant of the paper
// (bounds/quantities.h). The certified BMSB alternative and the design queries that
// cost a search are opt-in (null, named in `not_computed`, without them): what each
// part costs is in docs/bounds-cost.md.
#include <iostream>
#include <string>
#include <vector>

#include "bounds/quantities_io.h"
#include "app/cli/commands.h"
#include "app/cli/json_outputs.h"
#include "app/cli/options.h"
#include "app/cli/progress_line.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"

namespace boundcheck::cli {

void RegisterBounds(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "bounds", "Print the assumptions (with margins) and every explicit constant of the paper");
  static std::string plant_path;
  static bool json = false;
  static std::vector<std::string> sets;
  cmd->add_option("plant", plant_path, "plant file (TOML or JSON; keys in docs/plant-file.md)")
      ->required();
  AddSetOption(cmd, sets);
  cmd->add_flag("--json", json, "print one JSON object instead of a table");
  static bool certified_alternative = false, design = false, all = false;
  cmd->add_flag("--certified-alternative", certified_alternative,
                "with hand-given BMSB constants, also the certified alternative (a BMSB "
                "certificate search: seconds for m >= 2; docs/bounds-cost.md)");
  cmd->add_flag("--design", design,
                "also the design queries min_u_max_fixed_ratio and epsilon_min_sup_bound");
  cmd->add_flag("--all", all, "everything certify computes: --certified-alternative --design");
  cmd->callback([&action]() {
    action = []() {
      const Problem problem = LoadPlant(plant_path, sets);
      bounds::Quantities q;
      GuardPlantCommand(plant_path, "", [&] {
        // Large plants take minutes (docs/bounds-cost.md): say which part runs.
        PhaseProgress progress("boundcheck bounds");
        bounds::QuantitiesOptions options{.certified_alternative = certified_alternative || all,
                                          .design_queries = design || all};
        options.on_phase = [&progress](int phase, std::string_view what) {
          progress.Phase(phase, bounds::kQuantityPhases, std::string(what));
        };
        q = bounds::ComputeQuantities(problem, options);
        return 0;
      });
      if (json) {
        std::cout << BoundsJson(problem, q).dump(2) << "\n";
      } else {
        std::cout << bounds::ToTable(q, problem);
      }
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace boundcheck::cli
