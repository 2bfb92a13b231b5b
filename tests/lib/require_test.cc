#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <string>

#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/require.h"

namespace boundcheck {
namespace require_test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The message Require* throws for v, or "" when v is accepted.
template <class F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_CASE("RejectArgumentHasTheOneMessageShapeWithAndWithoutALabel", "[require]") {
  CHECK(MessageOf([] { RejectArgument("F", "x", "3", "in [0, 1]", "def:q_1"); }) ==
        "F: x is 3, but must be in [0, 1] (def:q_1)");
  CHECK(MessageOf([] { RejectArgument("F", "x", "3", "in [0, 1]"); }) ==
        "F: x is 3, but must be in [0, 1]");
  CHECK(MessageOf([] { RejectValue("F", "x", 0.1, "> 1"); }) == "F: x is 0.1, but must be > 1");
  CHECK(MessageOf([] { RejectArguments("F", "A and B disagree", "eqn:open-system"); }) ==
        "F: A and B disagree (eqn:open-system)");
  CHECK_THROWS_AS(RejectArgument("F", "x", "3", "in [0, 1]"), InputError);
}

TEST_CASE("RequireFiniteRefusesNaNInfinityAndTheWrongSide", "[require]") {
  CHECK(MessageOf([] { RequireFinitePositive("F", "C", 1e-300); }).empty());
  CHECK(MessageOf([] { RequireFinitePositive("F", "C", 0.0, "assump:exciting-noise"); }) ==
        "F: C is 0, but must be finite and > 0 (assump:exciting-noise)");
  CHECK(MessageOf([] { RequireFinitePositive("F", "C", kInf); }) ==
        "F: C is inf, but must be finite and > 0");
  CHECK(MessageOf([] { RequireFinitePositive("F", "C", kNaN); }) ==
        "F: C is nan, but must be finite and > 0");

  CHECK(MessageOf([] { RequireFiniteNonnegative("F", "D", 0.0); }).empty());
  CHECK(MessageOf([] { RequireFiniteNonnegative("F", "D", -0.5); }) ==
        "F: D is -0.5, but must be finite and >= 0");
  CHECK(MessageOf([] { RequireFiniteNonnegative("F", "D", -kInf); }) ==
        "F: D is -inf, but must be finite and >= 0");

  CHECK(MessageOf([] { RequireFiniteAtLeast("F", "T", 1.0, 1.0); }).empty());
  CHECK(MessageOf([] { RequireFiniteAtLeast("F", "T", 0.5, 1.0, "prop:estim-bound"); }) ==
        "F: T is 0.5, but must be finite and >= 1 (prop:estim-bound)");
  CHECK(MessageOf([] { RequireFiniteAtLeast("F", "T", kInf, 1.0); }) ==
        "F: T is inf, but must be finite and >= 1");
}

TEST_CASE("RequireInIntervalHonoursEachEndAndPrintsItsBrackets", "[require]") {
  const Interval closed{0.0, 1.0};
  const Interval open{0.0, 1.0, true, true};
  const Interval half{0.0, kInf, false, true};
  CHECK(MessageOf([&] { RequireInInterval("F", "p", 0.0, closed); }).empty());
  CHECK(MessageOf([&] { RequireInInterval("F", "p", 1.0, closed); }).empty());
  CHECK(MessageOf([&] { RequireInInterval("F", "p", 1.5, closed); }) ==
        "F: p is 1.5, but must be in [0, 1]");
  CHECK(MessageOf([&] { RequireInInterval("F", "p", 0.0, open); }) ==
        "F: p is 0, but must be in (0, 1)");
  CHECK(MessageOf([&] { RequireInInterval("F", "p", 1.0, open); }) ==
        "F: p is 1, but must be in (0, 1)");
  CHECK(MessageOf([&] { RequireInInterval("F", "p", kNaN, closed); }) ==
        "F: p is nan, but must be in [0, 1]");
  CHECK(MessageOf([&] { RequireInInterval("F", "eps", 1e300, half); }).empty());
  CHECK(MessageOf([&] { RequireInInterval("F", "eps", kInf, half, "def:q_6"); }) ==
        "F: eps is inf, but must be in [0, inf) (def:q_6)");
}

TEST_CASE("RequireAtLeastAndInRangeForCounts", "[require]") {
  CHECK(MessageOf([] { RequireAtLeast("F", "kappa", 1, 1); }).empty());
  CHECK(MessageOf([] { RequireAtLeast("F", "kappa", 0, 1, "assump:reachable"); }) ==
        "F: kappa is 0, but must be >= 1 (assump:reachable)");
  const std::int64_t big = std::numeric_limits<std::int64_t>::min();
  CHECK(MessageOf([&] { RequireAtLeast("F", "trials", big, 0); }) ==
        "F: trials is -9223372036854775808, but must be >= 0");
  CHECK(MessageOf([] { RequireInRange("F", "kappa", 2, 1, 2); }).empty());
  CHECK(MessageOf([] { RequireInRange("F", "kappa", 3, 1, 2, "def:tau_0'"); }) ==
        "F: kappa is 3, but must be in [1, 2] (def:tau_0')");
}

enum class Colour { kRed, kGreen, kBlue };

constexpr auto kColourNames = MakeEnumNames<Colour>(
    {{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}});
static_assert(kColourNames.InOrder());
// What MakeEnumNames refuses to compile: rows swapped, a row missing in between.
static_assert(!EnumNames<Colour, 2>{{{{Colour::kGreen, "green"}, {Colour::kRed, "red"}}}}.InOrder());
static_assert(!EnumNames<Colour, 2>{{{{Colour::kRed, "red"}, {Colour::kBlue, "blue"}}}}.InOrder());

TEST_CASE("EnumNames: one table gives the name of a value and the value of a name", "[lib][enum]") {
  for (const auto& row : kColourNames.rows) {
    CHECK(std::string(kColourNames.Name(row.value)) == row.name);
    CHECK(kColourNames.Find(row.name) == row.value);
  }
  CHECK(std::string(kColourNames.Name(static_cast<Colour>(3))) == "?");
  CHECK(std::string(kColourNames.Name(static_cast<Colour>(-1))) == "?");
  CHECK_FALSE(kColourNames.Find("Red").has_value());
  CHECK_FALSE(kColourNames.Find("").has_value());
  CHECK(kColourNames.List() == "red, green or blue");
  CHECK(kColourNames.List("\"", ", ") == "\"red\", \"green\", \"blue\"");
  CHECK(MakeEnumNames<Colour>({{Colour::kRed, "red"}}).List() == "red");
}

}  // namespace
}  // namespace require_test
}  // namespace boundcheck
