// JSON plant files, plants from JSON objects and --set overrides
// (lib/plant_source.h): the same validation and messages as TOML files.
#include <catch2/catch.hpp>

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "tests/test_support.h"

namespace boundcheck {
namespace plant_source_test {
namespace {

const std::string kExample = std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example.toml";

// The example plant as JSON text (what a JSON plant file holds).
const std::string kExampleJson = R"({
  "name": "example",
  "plant": {"A": [[0.5657, 0.5657], [-0.5657, 0.5657]], "B": [[0.5], [0.0]], "x0": [1.0, 1.0]},
  "disturbance": {"law": "gaussian", "covariance": [[0.01, 0.0], [0.0, 0.01]]},
  "controller": {"u_max": 2.48, "excitation": 0.4, "kappa": 2, "excitation_law": "uniform-ball",
                 "A0": [[1.03, 1.64], [-0.97, -1.39]], "B0": [[1.15], [0.07]]},
  "bmsb": {"k": 2, "gamma_sb": 0.01, "p": 0.05},
  "bound": {"delta": 0.05, "epsilon": 5.98e-5},
  "simulation": {"trials": 1000, "horizon": 10000, "seed": 1}
})";

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void CheckSame(const Problem& a, const Problem& b) {
  CHECK(a.name == b.name);
  CHECK(a.A == b.A);
  CHECK(a.B == b.B);
  CHECK(a.x0 == b.x0);
  CHECK(a.Sigma_W == b.Sigma_W);
  CHECK(a.u_max == b.u_max);
  CHECK(a.C == b.C);
  CHECK(a.kappa == b.kappa);
  CHECK(a.A0 == b.A0);
  CHECK(a.B0 == b.B0);
  CHECK(a.bmsb.k == b.bmsb.k);
  CHECK(*a.bmsb.Gamma_sb == *b.bmsb.Gamma_sb);
  CHECK(a.bmsb.p == b.bmsb.p);
  CHECK(a.delta == b.delta);
  CHECK(a.epsilon == b.epsilon);
  CHECK(a.simulation.trials == b.simulation.trials);
}

TEST_CASE("AJsonPlantFileIsTheSamePlantAsItsToml", "[plant-file][json]") {
  const Problem toml = LoadPlantFile(kExample);
  CheckSame(ParsePlantJson(kExampleJson, "example.json"), toml);
  testing::TempDir dir;
  testing::WriteFile(dir / "p.json", kExampleJson);
  const Problem file = LoadPlantFile((dir / "p.json").string());
  CheckSame(file, toml);
  CHECK(file.source_path == (dir / "p.json").string());
}

TEST_CASE("JsonPlantErrorsHaveThePlantFileShapeAndTomlKeys", "[plant-file][json]") {
  const auto edit = [](const std::string& from, const std::string& to) {
    std::string t = kExampleJson;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"u_max\": 2.48", "\"u_max\": -1"), "p.json"); }) ==
        "p.json: key 'controller.u_max' is -1, but must be > 0");
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"k\": 2", "\"k\": 2.0"), "p.json"); }) ==
        "p.json: key 'bmsb.k' is the float 2.0, but must be an integer >= 1 (or set bmsb.certify "
        "= true)");
  CHECK(ErrorOf([&] { ParsePlantJson(edit("[-0.5657, 0.5657]", "[-0.5657, \"x\"]"), "p.json"); }) ==
        "p.json: key 'plant.A[1][1]' is the string \"x\", but must be a number");
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"p\": 0.05", "\"p\": null"), "p.json"); }) ==
        "p.json: key 'bmsb.p' is null, but must be a value (leave the key out instead)");
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"u_max\"", "\"umax\""), "p.json"); })
            .find("p.json: key 'controller.umax' is unknown") == 0);
  CHECK(ErrorOf([&] { ParsePlantJson("[1, 2]", "p.json"); }).find("p.json: the JSON plant file is not an object") == 0);
  CHECK(ErrorOf([&] { ParsePlantJson("{\"plant\": {\n\"A\": [1,, 2]}}", "p.json"); })
            .find("p.json: malformed JSON at line 2, column 9: syntax error while parsing value - unexpected ") == 0);
  CHECK(ErrorOf([&] { ParsePlantJson("{}", "p.json"); }).find("p.json: the plant file is empty") == 0);
}

TEST_CASE("OverridesSetKeysBeforeValidation", "[plant-file][set]") {
  const PlantSource s = ReadPlantSource(
      kExample, {"controller.u_max=3", "plant.x0=[2.0, 0.0]", "disturbance.law=gaussian",
                 "bound.constants.c_err=45", "simulation.seed=7"});
  CHECK(s.problem.u_max == 3.0);
  CHECK(s.problem.x0(0) == 2.0);
  CHECK(s.problem.estim_profile.c_err == 45.0);
  CHECK(s.problem.simulation.seed == 7);
  CHECK(s.problem.overrides.size() == 5);
  CHECK(s.problem.source_path == kExample);
  // The plant file as used reads back as the same plant.
  CHECK(s.toml_text.find("# The plant file example.toml as used, with --set controller.u_max=3") == 0);
  CheckSame(ParsePlantToml(s.toml_text, "example.toml"), s.problem);
  // Without overrides a TOML file is kept byte for byte.
  CHECK(ReadPlantSource(kExample).toml_text == testing::Slurp(kExample));
}

// The plant as used is written by boundcheck's own TOML writer (lib/plant_source.cc
// says why not toml++'s): arrays inline, small and integral floats kept floats, every
// double read back to the bit, strings escaped.
TEST_CASE("ThePlantAsUsedIsWrittenAsTomlThatReadsBackToTheBit", "[plant-file][set]") {
  const PlantSource s = ReadPlantSource(
      kExample, {"controller.u_max=3.0", "bound.epsilon=1.2345678901234567e-17",
                 "controller.B0=[[1.15], [0.07]]"});
  const std::string& t = s.toml_text;
  CHECK(t.find("\ncovariance = [[0.01, 0.0], [0.0, 0.01]]\n") != std::string::npos);
  CHECK(t.find("\nB0 = [[1.15], [0.07]]\n") != std::string::npos);
  CHECK(t.find("\nu_max = 3.0\n") != std::string::npos);
  CHECK(t.find("\nepsilon = 1.2345678901234567e-17\n") != std::string::npos);
  CHECK(t.find("\nname = \"example\"\n") != std::string::npos);
  CHECK(t.find("\n[bound]\n") != std::string::npos);
  const Problem back = ParsePlantToml(t, "example.toml");
  CheckSame(back, s.problem);
  CHECK(back.epsilon == s.problem.epsilon);  // bit for bit
  CHECK(back.B0(1, 0) == 0.07);
}

TEST_CASE("BadOverridesAreInputErrorsNamingTheKey", "[plant-file][set]") {
  CHECK(ErrorOf([] { LoadPlant(kExample, {"controller.excitation=2.5"}); }) ==
        kExample + ": key 'controller.excitation' is 2.5, but must be < controller.u_max = 2.48");
  CHECK(ErrorOf([] { LoadPlant(kExample, {"controller.u_max=\"2\""}); }) ==
        kExample + ": key 'controller.u_max' is the string \"2\", but must be a number > 0");
  CHECK(ErrorOf([] { LoadPlant(kExample, {"plant.A.x=1"}); }) ==
        kExample + ": key 'plant.A' is not a table, but must be a table for --set 'plant.A.x=1'");
  CHECK(ErrorOf([] { LoadPlant(kExample, {"controller.u_max"}); }).find("--set 'controller.u_max': must be TABLE.KEY=VALUE") == 0);
  CHECK(ErrorOf([] { LoadPlant(kExample, {"controller.=1"}); }).find("--set 'controller.=1': must be") == 0);
  CHECK(ErrorOf([] { LoadPlant(kExample, {"plant.x0=[1, 2"}); }).find("--set 'plant.x0=[1, 2': the value") == 0);
  CHECK(ErrorOf([] { LoadPlant(kExample, {"extra.key=1"}); }).find(kExample + ": key 'extra' is unknown") == 0);
}

TEST_CASE("APlantFromAJsonObjectIsValidatedAsAFile", "[plant-file][json]") {
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(kExampleJson);
  const PlantSource s = PlantFromJson(j, "plant");
  CheckSame(s.problem, LoadPlantFile(kExample));
  CheckSame(ParsePlantToml(s.toml_text, "plant"), s.problem);
  CHECK(ErrorOf([&] { PlantFromJson(j, "plant", {"bound.delta=1.5"}); }) ==
        "plant: key 'bound.delta' is 1.5, but must be in (0, 1)");
}

TEST_CASE("OverrideValuesAsJson", "[plant-file][set]") {
  CHECK(OverrideValueJson("2.5") == 2.5);
  CHECK(OverrideValueJson("3").is_number_integer());
  CHECK(OverrideValueJson("gaussian") == "gaussian");
  CHECK(OverrideValueJson("[1, 2]") == nlohmann::json::array({1, 2}));
  CHECK(OverrideValueJson("true") == true);
}

}  // namespace
}  // namespace plant_source_test
}  // namespace boundcheck
