// libFuzzer target over the plant-file reader and the bounds (issue: a plant
// file someone else wrote must never crash boundcheck). Every input is read
// with ParsePlantToml; a plant it accepts goes through
// bounds::ComputeQuantities. The only acceptable outcomes are a Problem and
// Quantities, or an exception, which the command boundary reports
// (app/cli/options.h: GuardPlantCommand); an abort, a sanitizer report
// (AddressSanitizer, UndefinedBehaviorSanitizer), a hang (-timeout) or an
// escaped non-standard exception is a finding.
//
// Built and run by scripts/fuzz.sh, seeded with reports/plants/; the ctest suite
// runs it for 60 s ("fuzz: ..." in CMakeLists.txt; ~3 min of clang build first).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "bounds/quantities.h"
#include "lib/errors.h"
#include "lib/plant_file.h"

namespace {

// The bounds of larger plants cost seconds each (n^3 per certificate): the
// fuzzer explores the reader's paths on those and the numerics on small ones.
constexpr int kMaxFuzzedDimension = 4;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const boundcheck::Problem problem = boundcheck::ParsePlantToml(text, "fuzz.toml");
    if (problem.n() <= kMaxFuzzedDimension && problem.m() <= kMaxFuzzedDimension) {
      // Without the certified alternative (a search over ~1200 certificates,
      // seconds per input under the sanitizers).
      (void)boundcheck::bounds::ComputeQuantities(problem, {.certified_alternative = false});
    }
  } catch (const std::exception&) {
    // InputError (exit 2), NumericalError and the rest (exit 3): reported by
    // the command boundary.
  }
  return 0;
}
