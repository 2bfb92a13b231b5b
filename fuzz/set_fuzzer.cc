// libFuzzer target over `--set TABLE.KEY=VALUE` (lib/plant_source.h: the override
// parser and its application to a plant; issue 26: a newline in a value injected a
// table into the report's plant.toml, TABLE={...} dropped the table's other keys, a
// key set twice was accepted). The input is split at NUL bytes into up to
// kMaxOverrides assignments, applied in order to a valid plant (the example plant as
// the Python module's dict), which is then validated; a plant that is accepted is
// written out as TOML and must read back to the same plant (fuzz/same_plant.h). Each
// assignment's value is also read alone as `sweep` reads its values
// (OverrideValueJson) and as a sweep axis (ParseSweepAxis). Any std::exception is the command boundary's (InputError:
// exit 2); an abort, a sanitizer report, a hang or another exception is a finding.
//
// Built and run by scripts/fuzz.sh (set_fuzzer), seeded with fuzz/corpus/set/.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz/same_plant.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "lib/sweep_axis.h"

namespace {

constexpr std::size_t kMaxOverrides = 4;

// The example plant (reports/plants/example.toml) with small Monte Carlo settings.
const char* const kPlant = R"({
  "name": "fuzz",
  "plant": {"A": [[0.5657, 0.5657], [-0.5657, 0.5657]], "B": [[0.5], [0.0]], "x0": [1.0, 1.0]},
  "disturbance": {"law": "gaussian", "covariance": [[0.01, 0.0], [0.0, 0.01]]},
  "controller": {"u_max": 2.48, "excitation": 0.4, "kappa": 2, "excitation_law": "uniform-ball",
                 "A0": [[1.03, 1.64], [-0.97, -1.39]], "B0": [[1.15], [0.07]]},
  "bmsb": {"k": 2, "gamma_sb": 0.01, "p": 0.05},
  "bound": {"delta": 0.05, "epsilon": 5.98e-5, "constants": {"c_T": 10}},
  "simulation": {"trials": 16, "horizon": 100, "seed": 3}
})";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const nlohmann::ordered_json plant = nlohmann::ordered_json::parse(kPlant);
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  for (std::size_t begin = 0; begin <= text.size() && overrides.size() < kMaxOverrides;) {
    const std::size_t end = std::min(text.find('\0', begin), text.size());
    overrides.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  for (const std::string& o : overrides) {
    try {
      (void)boundcheck::OverrideValueJson(boundcheck::SplitOverride(o).second);
    } catch (const std::exception&) {
    }
    // And as `sweep --set` reads it: an axis (lib/sweep_axis.h), at most kMaxSweepPoints values.
    try {
      const boundcheck::SweepAxis axis = boundcheck::ParseSweepAxis(o);
      if (axis.values.empty() || axis.values.size() > boundcheck::kMaxSweepPoints) __builtin_trap();
    } catch (const std::exception&) {
    }
  }
  try {
    const boundcheck::PlantSource source = boundcheck::PlantFromJson(plant, "fuzz", overrides);
    boundcheck::fuzz::RequireSamePlant(boundcheck::ParsePlantToml(source.toml_text, "fuzz"),
                                       source.problem);
  } catch (const std::exception&) {
    // InputError (exit 2): reported by the command boundary.
  }
  return 0;
}
