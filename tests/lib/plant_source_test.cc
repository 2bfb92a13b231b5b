// JSON plant files, plants from JSON objects and --set overrides
// (lib/plant_source.h): the same validation and messages as TOML files.
#include <catch2/catch.hpp>

#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <sys/stat.h>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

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

// The limits of the plant-input readers (lib/plant_file.h, docs/plant-file.md
// "Limits"), checked before anything is allocated or recursed into: issue 26.
TEST_CASE("JsonPlantNestedDeeperThanTheLimitIsRefusedWithoutRecursing", "[plant-file][json][limits]") {
  const int deep = 50000;  // overflowed the stack before the limit
  const std::string arrays = "{\"plant\": {\"A\": " + std::string(deep, '[') + std::string(deep, ']') + "}}";
  CHECK(ErrorOf([&] { ParsePlantJson(arrays, "p.json"); }).find("but must be nested at most 64 deep") !=
        std::string::npos);
  std::string objects;
  for (int i = 0; i < deep; ++i) objects += "{\"a\":";
  objects += "1" + std::string(deep, '}');
  CHECK(ErrorOf([&] { ParsePlantJson(objects, "p.json"); }).find("p.json: key 'a.a.a") == 0);
  // 64 is allowed (then the plant's own rules speak), 65 is not.
  std::string at_limit = "{\"plant\": {\"x\": " + std::string(62, '[') + std::string(62, ']') + "}}";
  CHECK(ErrorOf([&] { ParsePlantJson(at_limit, "p.json"); }).find("key 'plant.x' is unknown") !=
        std::string::npos);
  std::string past = "{\"plant\": {\"x\": " + std::string(63, '[') + std::string(63, ']') + "}}";
  CHECK(ErrorOf([&] { ParsePlantJson(past, "p.json"); }) ==
        "p.json: key 'plant.x" + [] {
          std::string s;
          for (int i = 0; i < 62; ++i) s += "[0]";
          return s;
        }() + "' is nested 65 deep, but must be nested at most 64 deep (docs/plant-file.md, \"Limits\")");
}

TEST_CASE("JsonPlantDuplicateKeysAndNumbersBeyondADoubleAreRefusedNamingTheKey",
          "[plant-file][json][limits]") {
  const auto edit = [](const std::string& from, const std::string& to) {
    std::string t = kExampleJson;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"u_max\": 2.48", "\"u_max\": 2.48, \"u_max\": 3"), "p.json"); }) ==
        "p.json: key 'controller.u_max' is given twice, but must be given once (a key of a JSON "
        "object is unique in a plant file)");
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"u_max\": 2.48", "\"u_max\": 1e400"), "p.json"); }) ==
        "p.json: key 'controller.u_max' is 1e400, but must be 0 or of magnitude in [1e-100, 1e+100] "
        "(it is beyond the range of a double; docs/plant-file.md)");
  CHECK(ErrorOf([&] { ParsePlantJson(edit("[-0.5657, 0.5657]", "[-0.5657, -1e-400]"), "p.json"); })
            .find("p.json: key 'plant.A[1][1]' is -1e-400, but must be 0 or of magnitude") == 0);
  CHECK_NOTHROW(ParsePlantJson(edit("[-0.5657, 0.5657]", "[-0.5657, 0e-400]"), "p.json"));
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"seed\": 1", "\"seed\": 18446744073709551615"), "p.json"); }) ==
        "p.json: key 'simulation.seed' is the integer 18446744073709551615, but must be an integer below 2^63");
  CHECK(ErrorOf([&] { ParsePlantJson(edit("\"u_max\": 2.48", "\"u_max\": NaN"), "p.json"); })
            .find("p.json: malformed JSON at line") == 0);
}

TEST_CASE("AByteOrderMarkIsIgnoredInBothFormatsOnce", "[plant-file][limits]") {
  const std::string bom = "\xEF\xBB\xBF";
  const Problem toml = LoadPlantFile(kExample);
  CheckSame(ParsePlantJson(bom + kExampleJson, "p.json"), toml);
  CheckSame(ParsePlantToml(bom + testing::Slurp(kExample), "example.toml"), toml);
  CHECK(ErrorOf([&] { ParsePlantJson(bom + bom + kExampleJson, "p.json"); }).find("p.json: malformed JSON") == 0);
  CHECK(ErrorOf([&] { ParsePlantToml(bom + bom + testing::Slurp(kExample), "p.toml"); }).find("p.toml: malformed TOML at line 1") == 0);
}

TEST_CASE("TomlNestedDeeperThanTheLimitIsRefusedBeforeToml", "[plant-file][limits]") {
  const std::string base = testing::Slurp(kExample);
  std::string dotted = "a";
  for (int i = 0; i < 50000; ++i) dotted += ".a";
  for (const std::string& extra : {"\n[plant.x]\n" + dotted + " = 1\n", "\n[" + dotted + "]\n",
                                   "\n[[" + dotted + "]]\n", "\n[plant.x]\ny = {" + dotted + " = 1}\n"}) {
    CHECK(ErrorOf([&] { ParsePlantToml(base + extra, "p.toml"); }).find("but must be at most 64 deep") !=
          std::string::npos);
  }
  // Depth counts tables, dotted keys, arrays and inline tables together.
  std::string inl = "\n[plant.x]\ny = ";
  for (int i = 0; i < 31; ++i) inl += "{a.b = ";  // [plant.x] y: 3, then 2 a level
  inl += "1" + std::string(31, '}') + "\n";
  CHECK(ErrorOf([&] { ParsePlantToml(base + inl, "p.toml"); }).find("is 65 deep, but must be at most 64 deep") !=
        std::string::npos);
}

TEST_CASE("TomlNumbersBeyondADoubleOrSixtyFourBitsAreRefusedNamingTheKey", "[plant-file][limits]") {
  const std::string base = testing::Slurp(kExample);
  const auto edit = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  const std::string range = "0 or of magnitude in [1e-100, 1e+100] (it is beyond the range of a double; docs/plant-file.md)";
  CHECK(ErrorOf([&] { ParsePlantToml(edit("\nu_max = 2.48", "\nu_max = 1e400"), "p.toml"); }) ==
        "p.toml: key 'controller.u_max' is 1e400, but must be " + range);
  CHECK(ErrorOf([&] { ParsePlantToml(edit("[-0.5657, 0.5657]", "[-0.5657, -1_0e-4_00]"), "p.toml"); }) ==
        "p.toml: key 'plant.A[1][1]' is -1_0e-4_00, but must be " + range);
  CHECK(ErrorOf([&] { ParsePlantToml(edit("seed = 1", "seed = 9223372036854775808"), "p.toml"); }) ==
        "p.toml: key 'simulation.seed' is 9223372036854775808, but must be an integer in "
        "[-9223372036854775808, 9223372036854775807] (64 bits)");
  CHECK(ErrorOf([&] { ParsePlantToml(edit("seed = 1", "seed = 0x1_0000_0000_0000_0000"), "p.toml"); })
            .find("p.toml: key 'simulation.seed' is 0x1_0000_0000_0000_0000, but must be an integer in") == 0);
  CHECK(ErrorOf([&] { ParsePlantToml(edit("seed = 1", "seed = 9223372036854775807"), "p.toml"); }).empty());
  CHECK(ErrorOf([&] { ParsePlantToml(edit("seed = 1", "seed = -9223372036854775808"), "p.toml"); }) ==
        "p.toml: key 'simulation.seed' is -9223372036854775808, but must be >= 0");
  // In an inline table and behind a quoted key, the key is named too.
  CHECK(ErrorOf([&] { ParsePlantToml(edit("[bound]\n", "[bound]\nconstants = {\"c_T\" = 1e999}\n"), "p.toml"); })
            .find("p.toml: key 'bound.constants.c_T' is 1e999") == 0);
  // Dates and times are no numbers (the reader then says what is wrong with the type).
  CHECK(ErrorOf([&] { ParsePlantToml(edit("seed = 1", "seed = 1979-05-27T07:32:00"), "p.toml"); }) ==
        "p.toml: key 'simulation.seed' is a date-time, but must be an integer >= 0");
}

TEST_CASE("PlantFilesAreRegularFilesOfAtMostTheLimit", "[plant-file][limits]") {
  testing::TempDir dir;
  const std::string big = (dir / "big.toml").string();
  {
    std::ofstream out(big, std::ios::binary);
    out << testing::Slurp(kExample);
    out.seekp(static_cast<std::streamoff>(kMaxPlantFileBytes));
    out << ' ';
  }
  CHECK(ErrorOf([&] { LoadPlantFile(big); }).find(big + ": cannot read the plant file: it has 16777217 bytes, but a plant file has at most 16777216") == 0);
  CHECK(ErrorOf([&] { LoadPlantFile("/dev/zero"); }) == "/dev/zero: cannot read the plant file: it is not a regular file");
  const std::string fifo = (dir / "p.toml").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(ErrorOf([&] { LoadPlantFile(fifo); }) == fifo + ": cannot read the plant file: it is not a regular file");
  CHECK(ErrorOf([&] { ParsePlantToml(std::string(kMaxPlantFileBytes + 1, ' '), "p.toml"); }) ==
        "p.toml: the plant file has 16777217 bytes, but must have at most 16777216 (docs/plant-file.md, \"Limits\")");
}

TEST_CASE("ASetValueIsOneTomlValueOnOneLineWithoutAComment", "[plant-file][set][limits]") {
  for (const std::string v : {"0.05\n[bound.constants]\nc_T = 1", "0.05\r", "0.05 # x", "0.05#",
                              "\"a\" # \"b\"", "0.05\x7f"}) {
    const std::string e = ErrorOf([&] { LoadPlant(kExample, {"bound.delta=" + v}); });
    CHECK(e.find("--set 'bound.delta=") == 0);
    CHECK(e.find("but must be one TOML value (a number, true/false, a quoted string, an array or an "
                 "inline table) on one line, without a comment") != std::string::npos);
  }
  // A '#' inside a string is no comment; a string may hold an escaped newline.
  CHECK(ErrorOf([] { LoadPlant(kExample, {"disturbance.law=\"gauss#ian\""}); }).find("key 'disturbance.law' is \"gauss#ian\"") != std::string::npos);
  CHECK(ErrorOf([] { LoadPlant(kExample, {"disturbance.law=\"a\\nb\""}); }).find("key 'disturbance.law' is \"a\\x0ab\"") != std::string::npos);
  CHECK(ErrorOf([] { LoadPlant(kExample, {"controller.u_max=1e400"}); }) ==
        "--set 'controller.u_max=1e400': key 'controller.u_max' is 1e400, but must be 0 or of magnitude in "
        "[1e-100, 1e+100] (it is beyond the range of a double; docs/plant-file.md)");
  CHECK(ErrorOf([] { LoadPlant(kExample, {"plant.x0=" + std::string(70, '[') + std::string(70, ']')}); })
            .find("but must be at most 64 deep") != std::string::npos);
}

TEST_CASE("ASetTableValueMergesKeyByKey", "[plant-file][set]") {
  const Problem base = LoadPlantFile(kExample);
  const Problem merged = LoadPlant(kExample, {"bound={delta = 0.1}"});
  CHECK(merged.delta == 0.1);
  CHECK(merged.epsilon == base.epsilon);  // kept: was dropped before (issue 26, class 8)
  const Problem nested = LoadPlant(kExample, {"bound={constants = {c_T = 5}}"});
  CHECK(nested.estim_profile.c_T == 5.0);
  CHECK(nested.delta == base.delta);
  // A table for a key that is no table replaces it, and the reader says what is wrong.
  CHECK(ErrorOf([] { LoadPlant(kExample, {"bound.delta={a = 1}"}); }) ==
        kExample + ": key 'bound.delta' is a table, but must be a number in (0, 1)");
  // The plant as used reads back to the same plant.
  const PlantSource s = ReadPlantSource(kExample, {"bound={delta = 0.1}"});
  CheckSame(ParsePlantToml(s.toml_text, "example.toml"), s.problem);
}

TEST_CASE("AKeySetTwiceOnOneCommandLineIsRefused", "[plant-file][set]") {
  CHECK(ErrorOf([] { LoadPlant(kExample, {"bound.delta=0.1", "bound.delta=0.2"}); }) ==
        "--set 'bound.delta=0.2': key 'bound.delta' is set a second time (first by --set "
        "'bound.delta=0.1'), but must be set at most once");
  CHECK(ErrorOf([] { LoadPlant(kExample, {"bound.delta=0.1", "bound={delta = 0.2}"}); })
            .find("--set 'bound={delta = 0.2}': key 'bound.delta' is set a second time") == 0);
  CHECK(ErrorOf([] { LoadPlant(kExample, {"bound.constants.c_T=2", "bound.constants=3"}); })
            .find("--set 'bound.constants=3': key 'bound.constants' is set a second time") == 0);
  CHECK_NOTHROW(LoadPlant(kExample, {"bound.delta=0.1", "bound.epsilon=1e-5", "bound={constants = {c_T = 2}}"}));
  CHECK(ErrorOf([] { RequireDistinctOverrideKeys({"bound.delta=0.1,0.2", "bound.delta=0.3"}); })
            .find("--set 'bound.delta=0.3': key 'bound.delta' is set a second time") == 0);
  CHECK_NOTHROW(RequireDistinctOverrideKeys({"bound.delta=0.1,0.2", "bound.epsilon=0.3"}));
}

TEST_CASE("APlantFileWithoutANameIsKeptWithItsNameFirst", "[plant-file][set]") {
  testing::TempDir dir;
  std::string text = testing::Slurp(kExample);
  text.replace(text.find("name = \"example\"\n"), 17, "");
  testing::WriteFile(dir / "my-plant.toml", "\xEF\xBB\xBF" + text);
  const PlantSource s = ReadPlantSource((dir / "my-plant.toml").string());
  CHECK(s.problem.name == "my-plant");
  CHECK(s.toml_text == "\xEF\xBB\xBFname = \"my-plant\"\n" + text);
  const Problem back = ParsePlantToml(s.toml_text, "plant.toml");  // the copy's own name
  CheckSame(back, s.problem);
}

TEST_CASE("TomlStringsAreAsciiAndReadBack", "[plant-file][set]") {
  CHECK(TomlString("a\"b\\c\n\x01") == "\"a\\\"b\\\\c\\u000A\\u0001\"");
  CHECK(TomlString("\xCE\xA3\xF0\x9F\x98\x80") == "\"\\u03A3\\U0001F600\"");
  CHECK(TomlString("\xFF\xC3") == "\"\\uFFFD\\uFFFD\"");
  const std::string s = "x\xCE\xA3\"\\\x7f\t";
  const toml::table t = toml::parse("v = " + TomlString(s));
  CHECK(t["v"].value<std::string>() == s);
}

}  // namespace
}  // namespace plant_source_test
}  // namespace boundcheck
