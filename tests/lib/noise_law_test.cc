// The law descriptors (lib/noise_law.h) and the plant-file reader that takes its
// accepted names and parameters from them.
#include <string>
#include <string_view>
#include <vector>

#include <catch2/catch.hpp>

#include "lib/errors.h"
#include "lib/noise_law.h"
#include "lib/plant_file.h"
#include "tests/test_support.h"

namespace boundcheck {
namespace noise_law_test {
namespace {

const std::string kPlant = testing::SmallExamplePlant("name = \"laws\"", "trials = 10\n");

// kPlant with the single occurrence of `from` replaced by `to`.
std::string Edit(const std::string& from, const std::string& to) {
  std::string text = kPlant;
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// The message of the InputError that parsing `text` throws ("" if none).
constexpr auto ErrorOf = &testing::PlantParseError;

std::string QuotedList(const std::vector<std::string_view>& names) {
  std::string out;
  for (std::string_view n : names) out += (out.empty() ? "\"" : ", \"") + std::string(n) + "\"";
  return out;
}

TEST_CASE("EveryDisturbanceLawOfTheTableIsReadByItsName", "[plant-file][assump:disturbance]") {
  for (const DisturbanceLawInfo& info : kDisturbanceLaws) {
    INFO(info.name);
    CHECK(Describe(info.law).name == info.name);
    CHECK(std::string(ToString(info.law)) == info.name);
    const std::string law = std::string("law = \"") + info.name + "\"" + (info.has_dof ? "\ndof = 5" : "");
    const Problem p = ParsePlantToml(Edit("law = \"gaussian\"", law), "plant.toml");
    CHECK(p.w_law == info.law);
    if (info.has_dof) CHECK(p.w_dof == 5.0);
    // subgaussian_proxy is accepted exactly for the sub-Gaussian laws.
    const std::string with_proxy = law + "\nsubgaussian_proxy = 1";
    CHECK(ErrorOf(Edit("law = \"gaussian\"", with_proxy)).empty() == info.sub_gaussian);
  }
  CHECK(DisturbanceLawNames() == std::vector<std::string_view>{"gaussian", "student-t"});
}

TEST_CASE("TheReaderAcceptsExactlyTheNamesOfTheTables", "[plant-file][assump:exciting-noise]") {
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"laplace\"")) ==
        "plant.toml: key 'disturbance.law' is \"laplace\", but must be one of " +
            QuotedList(DisturbanceLawNames()));
  CHECK(ErrorOf(Edit("excitation_law = \"uniform-ball\"", "excitation_law = \"gaussian\"")) ==
        "plant.toml: key 'controller.excitation_law' is \"gaussian\", but must be one of " +
            QuotedList(ExcitationLawNames()));
  for (const ExcitationLawInfo& info : kExcitationLaws) {
    INFO(info.name);
    const Problem p = ParsePlantToml(
        Edit("excitation_law = \"uniform-ball\"", std::string("excitation_law = \"") + info.name + "\""),
        "plant.toml");
    CHECK(p.v_law == info.law);
    CHECK(std::string(ToString(info.law)) == info.name);
  }
  // Absent: the default law.
  CHECK(ParsePlantToml(Edit("excitation_law = \"uniform-ball\"\n", ""), "plant.toml").v_law ==
        kDefaultExcitationLaw);
}

TEST_CASE("AValueOutsideTheEnumsIsDescribedAsUnknown", "[assump:disturbance]") {
  const DisturbanceLawInfo& w = Describe(static_cast<DisturbanceLaw>(7));
  CHECK(std::string(w.name) == "?");
  CHECK_FALSE(w.sub_gaussian);
  CHECK_FALSE(w.bmsb_certificate);
  const ExcitationLawInfo& v = Describe(static_cast<ExcitationLaw>(7));
  CHECK(std::string(v.name) == "?");
  CHECK_FALSE(v.bmsb_certificate);
  CHECK(BmsbCertificateDisturbanceLaws() == "gaussian");
  CHECK(BmsbCertificateExcitationLaws() == "uniform-ball");
}

}  // namespace
}  // namespace noise_law_test
}  // namespace boundcheck
