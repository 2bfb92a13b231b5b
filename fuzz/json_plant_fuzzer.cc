// libFuzzer target over the JSON plant reader (lib/plant_source.h: ParsePlantJson,
// and PlantFromJson for the same object already parsed, the Python module's path)
// and the bounds (issue 26: a 50 000-deep JSON plant crashed boundcheck; duplicate
// keys and 1e400 got through or became exit 3). Every input is read with
// ParsePlantJson; a plant it accepts is written out as TOML, which must read back
// to the same plant (fuzz/same_plant.h), and small ones go through
// bounds::ComputeQuantities. The only acceptable outcomes are a Problem (and
// Quantities) or an exception the command boundary reports (app/cli/options.h:
// GuardPlantCommand); an abort, a sanitizer report, a hang (-timeout) or an
// escaped non-standard exception is a finding.
//
// Built and run by scripts/fuzz.sh (json_plant_fuzzer), seeded with
// fuzz/corpus/json_plant/.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include <nlohmann/json.hpp>

#include "bounds/quantities.h"
#include "fuzz/same_plant.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"

namespace {

// As plant_fuzzer: the reader's paths on any plant, the numerics on small ones.
constexpr int kMaxFuzzedDimension = 4;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const boundcheck::Problem problem = boundcheck::ParsePlantJson(text, "fuzz.json");
    // Accepted: nlohmann's own parser reads it too (the reader's limits are
    // narrower than its), and the object read as the Python module's dicts are is
    // the same plant, and so is its TOML written out.
    const auto object = nlohmann::ordered_json::parse(text);
    const boundcheck::PlantSource source = boundcheck::PlantFromJson(object, "fuzz.json");
    boundcheck::fuzz::RequireSamePlant(source.problem, problem);
    boundcheck::fuzz::RequireSamePlant(boundcheck::ParsePlantToml(source.toml_text, "fuzz.json"),
                                       problem);
    if (problem.n() <= kMaxFuzzedDimension && problem.m() <= kMaxFuzzedDimension) {
      (void)boundcheck::bounds::ComputeQuantities(problem, {.certified_alternative = false});
    }
  } catch (const std::exception&) {
    // InputError (exit 2), NumericalError and the rest (exit 3): reported by
    // the command boundary.
  }
  return 0;
}
