// The simulation mode's names (lib/sim/simulator.h): a contract of results.json's
// settings.mode and of the summary reader, written once in kModeNames.
#include <catch2/catch.hpp>

#include <string>

#include "lib/sim/simulator.h"

namespace boundcheck::sim {

TEST_CASE("SimulationModeNamesRoundTripAndRefuseOthers", "[lib][sim][enum_names]") {
  const auto names = ModeNames();
  REQUIRE(names.size() == 3);
  CHECK(std::string(names[0]) == "algorithm1");
  CHECK(std::string(names[1]) == "uncontrolled");
  CHECK(std::string(names[2]) == "frozen-estimate");
  for (const Mode m : {Mode::kAlgorithm1, Mode::kUncontrolled, Mode::kFrozenEstimate}) {
    const auto back = ModeFromString(ToString(m));
    REQUIRE(back.has_value());
    CHECK(*back == m);
  }
  CHECK_FALSE(ModeFromString("").has_value());
  CHECK_FALSE(ModeFromString("Algorithm1").has_value());
  CHECK_FALSE(ModeFromString("algorithm1 ").has_value());
}

}  // namespace boundcheck::sim
