#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Cholesky>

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

TEST_CASE("RequireNumberGreaterAndOpenProbability", "[require]") {
  CHECK(MessageOf([] { RequireNumber("F", "rho", kInf); }).empty());
  CHECK(MessageOf([] { RequireNumber("F", "rho", kNaN); }) == "F: rho is nan, but must be a number");
  CHECK(MessageOf([] { RequireGreater("F", "dof", 2.5, 2.0); }).empty());
  CHECK(MessageOf([] { RequireGreater("F", "dof", 2.0, 2.0, "assump:disturbance"); }) ==
        "F: dof is 2, but must be > 2 (assump:disturbance)");
  CHECK(MessageOf([] { RequireGreater("F", "dof", kNaN, 2.0); }) ==
        "F: dof is nan, but must be > 2");
  CHECK(MessageOf([] { RequireOpenProbability("F", "delta", 0.5); }).empty());
  CHECK(MessageOf([] { RequireOpenProbability("F", "delta", 1.0, "def:T_0"); }) ==
        "F: delta is 1, but must be in (0, 1) (def:T_0)");
  CHECK(MessageOf([] { RequireOpenProbability("F", "delta", 0.0); }) ==
        "F: delta is 0, but must be in (0, 1)");
}

TEST_CASE("ShapeHelpersSpellTheShapeOneWay", "[require]") {
  const Eigen::MatrixXd M23 = Eigen::MatrixXd::Ones(2, 3);
  const Eigen::VectorXd v3 = Eigen::VectorXd::Ones(3);
  CHECK(ShapeText(2, 3) == "2x3");
  CHECK(MessageOf([&] { RequireShape("F", "B", M23, 2, 3); }).empty());
  CHECK(MessageOf([&] { RequireShape("F", "B", M23, 2, 2, "eqn:open-system", " like A"); }) ==
        "F: B is 2x3, but must be 2x2 like A (eqn:open-system)");
  CHECK(MessageOf([&] { RequireShape("F", "x0", v3, 2, 1); }) == "F: x0 is 3x1, but must be 2x1");
  CHECK(MessageOf([&] { RequireRows("F", "N1", M23, 2); }).empty());
  CHECK(MessageOf([&] { RequireRows("F", "N1", v3, 2, "def:q_9", " like M1"); }) ==
        "F: N1 is 3x1, but must have 2 rows like M1 (def:q_9)");
  CHECK(MessageOf([&] { RequireSquare("F", "A", M23, "def:q_10"); }) ==
        "F: A is 2x3, but must be square and nonempty (def:q_10)");
  CHECK(MessageOf([] { RequireSquare("F", "A", Eigen::MatrixXd(0, 0)); }) ==
        "F: A is 0x0, but must be square and nonempty");
  Eigen::MatrixXd bad = M23;
  bad(1, 2) = kNaN;
  CHECK(MessageOf([&] { RequireAllFinite("F", "A", M23); }).empty());
  CHECK(MessageOf([&] { RequireAllFinite("F", "A", bad, "assump:reachable"); }) ==
        "F: A has a non-finite entry, but must be finite (assump:reachable)");
}

// The one symmetry rule (kSymmetryRelTol relative to the largest entry) and the one
// definiteness rule, decided the same way for the simulator's SPD and the bounds' PSD
// checks: a matrix just inside the tolerance is accepted by both, one just outside is
// refused by both, and a non-symmetric Sigma_W is refused (BlockMap and ClosedLoop once
// factored its lower triangle and accepted it).
TEST_CASE("OneSymmetryRuleForPositiveDefiniteAndSemidefinite", "[require]") {
  Eigen::MatrixXd inside(2, 2), outside(2, 2), lower_only(2, 2);
  inside << 2.0, 0.5, 0.5 + 0.5 * kSymmetryRelTol * 2.0, 1.0;
  outside << 2.0, 0.5, 0.5 + 2.0 * kSymmetryRelTol * 2.0, 1.0;
  lower_only << 2.0, 0.0, 0.5, 1.0;
  CHECK_FALSE(AsymmetricPair(inside).has_value());
  REQUIRE(AsymmetricPair(outside).has_value());
  CHECK(*AsymmetricPair(outside) == std::pair<Eigen::Index, Eigen::Index>{0, 1});
  CHECK(MessageOf([&] { RequireSymmetricPositiveDefinite("F", "Sigma_W", inside); }).empty());
  CHECK(MessageOf([&] { RequireSymmetricPositiveSemidefinite("F", "Sigma_W", inside); }).empty());
  CHECK(MessageOf([&] { RequireSymmetricPositiveDefinite("F", "Sigma_W", lower_only, "x"); }) ==
        "F: Sigma_W has asymmetry 0.5, but must be symmetric (x)");
  CHECK(MessageOf([&] { RequireSymmetricPositiveSemidefinite("F", "Sigma", lower_only); }) ==
        "F: Sigma has asymmetry 0.5, but must be symmetric");
  CHECK_FALSE(MessageOf([&] { RequireSymmetricPositiveDefinite("F", "S", outside); }).empty());
  CHECK_FALSE(MessageOf([&] { RequireSymmetricPositiveSemidefinite("F", "S", outside); }).empty());

  // The factor is that of the symmetrised matrix, and of M itself when M is symmetric.
  Eigen::MatrixXd spd(2, 2);
  spd << 2.0, 0.5, 0.5, 1.0;
  const Eigen::MatrixXd L = RequireSymmetricPositiveDefinite("F", "S", spd);
  CHECK(L == Eigen::MatrixXd(Eigen::LLT<Eigen::MatrixXd>(spd).matrixL()));

  // Definiteness: a singular PSD matrix passes the semidefinite rule only.
  Eigen::MatrixXd singular(2, 2);
  singular << 1.0, 1.0, 1.0, 1.0;
  CHECK(MessageOf([&] { RequireSymmetricPositiveSemidefinite("F", "S", singular); }).empty());
  CHECK_THAT(MessageOf([&] { RequireSymmetricPositiveDefinite("F", "S", singular); }),
             Catch::StartsWith("F: S has eigenvalue ") &&
                 Catch::EndsWith(", but must be positive definite"));
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1.0, 0.0, 0.0, -0.25;
  CHECK(MessageOf([&] { RequireSymmetricPositiveSemidefinite("F", "S", indefinite, "l"); }) ==
        "F: S has eigenvalue -0.25, but must be positive semidefinite (l)");
  // Rounding-level negative eigenvalues of a computed covariance are within kPsdRelTol.
  Eigen::MatrixXd rounded(2, 2);
  rounded << 1.0, 0.0, 0.0, -1e-13;
  CHECK(MessageOf([&] { RequireSymmetricPositiveSemidefinite("F", "S", rounded); }).empty());
  CHECK(PositiveDefiniteFloor(3, 2.0) == 6.0 * std::numeric_limits<double>::epsilon());
  CHECK(PositiveDefiniteFloor(3, -1.0) == 0.0);
  CHECK(MessageOf([] { RequireSymmetricPositiveDefinite("F", "S", Eigen::MatrixXd::Ones(2, 3)); }) ==
        "F: S is 2x3, but must be square and nonempty");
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
