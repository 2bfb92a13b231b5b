#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "lib/plant_table.h"
#include "tests/test_support.h"

namespace boundcheck {
namespace plant_file_test {
namespace {

// A complete, valid plant file (the example plant); the bad-input tests change
// one thing in it.
// What a `name` must be (lib/plant_file.h: the safe set).
const std::string kNameRule =
    "a string of 1 to 100 letters, digits, '.', '_' or '-', not starting with '.' (it names the "
    "report folder and appears in figure titles)";

const std::string kValid =
    testing::SmallExamplePlant(R"(name = "example")", "trials = 1000\nhorizon = 10000\nseed = 1\n");

// kValid with the single occurrence of `from` replaced by `to`.
std::string Edit(const std::string& from, const std::string& to, std::string text = kValid) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  REQUIRE(text.find(from, at + 1) == std::string::npos);
  return text.replace(at, from.size(), to);
}

// The message of the InputError that parsing `text` throws ("" if none).
constexpr auto ErrorOf = &testing::PlantParseError;

std::string LoadErrorOf(const std::string& path) {
  try {
    LoadPlantFile(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A fresh scratch folder for file tests.
std::filesystem::path ScratchDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("boundcheck_plant_file_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// The plant files decimals are parsed to the nearest double; values derived
// from them agree to rounding.
constexpr double kRoundingTol = 1e-15;

TEST_CASE("ParsesTheExamplePlantCompletely", "[plant-file]") {
  const Problem p = ParsePlantToml(kValid, "plant.toml");
  CHECK(p.name == "example");
  CHECK(p.source_path.empty());
  REQUIRE(p.n() == 2);
  REQUIRE(p.m() == 1);
  CHECK(p.A(1, 0) == -0.5657);
  CHECK(p.B(0, 0) == 0.5);
  CHECK(p.x0 == Eigen::Vector2d(1.0, 1.0));
  CHECK(p.w_law == DisturbanceLaw::kGaussian);
  CHECK(p.Sigma_W == 0.01 * Eigen::Matrix2d::Identity());
  CHECK_FALSE(p.w_subgaussian_proxy.has_value());
  CHECK(p.u_max == 2.48);
  CHECK(p.C == 0.4);
  CHECK(p.D() == 2.48 - 0.4);
  CHECK(p.kappa == 2);
  CHECK(p.kappa_given);
  CHECK(p.v_law == ExcitationLaw::kUniformBall);
  CHECK(p.A0(0, 1) == 1.64);
  CHECK(p.B0(1, 0) == 0.07);
  CHECK_FALSE(p.bmsb.certify);
  REQUIRE(p.bmsb.given());
  CHECK(*p.bmsb.k == 2);
  CHECK(*p.bmsb.p == 0.05);
  CHECK(*p.bmsb.Gamma_sb == 0.01 * Eigen::Matrix3d::Identity());
  CHECK(p.delta == 0.05);
  CHECK(*p.epsilon == 5.98e-5);
  CHECK(p.simulation.trials == 1000);
  CHECK(p.simulation.horizon == 10000);
  CHECK(p.simulation.seed == 1);
}

TEST_CASE("AppliesTheDefaultsOfOptionalKeys", "[plant-file]") {
  std::string text = Edit("name = \"example\"\n", "");
  text = Edit("kappa = 2\n", "", text);
  text = Edit("excitation_law = \"uniform-ball\"\n", "", text);
  text = Edit("epsilon = 5.98e-5\n", "", text);
  text = Edit("[simulation]\ntrials = 1000\nhorizon = 10000\nseed = 1\n", "", text);
  const Problem p = ParsePlantToml(text, "some/dir/my-plant.toml");
  CHECK(p.name == "my-plant");  // the file stem
  CHECK(p.kappa == 2);          // the controllability index of the example
  CHECK_FALSE(p.kappa_given);
  CHECK(p.v_law == ExcitationLaw::kUniformBall);
  CHECK_FALSE(p.epsilon.has_value());
  CHECK(p.estim_profile.c_err == 90.0);
  CHECK(p.estim_profile.c_T == 10.0);
  CHECK(p.estim_profile.c_p == 10.0);
  CHECK(p.bmsb.target == BmsbTarget::kT0);
  CHECK(p.simulation.trials == 1000);
  CHECK(p.simulation.horizon == 10000);
  CHECK(p.simulation.seed == 1);
}

TEST_CASE("DefaultKappaIsTheControllabilityIndex", "[plant-file][assump:reachable]") {
  // B = I: one step reaches everything, so the index is 1 (and a given
  // kappa = 2 = n is also accepted).
  std::string text = Edit("kappa = 2\n", "");
  text = Edit("B  = [[0.5], [0.0]]", "B = [[1.0, 0.0], [0.0, 1.0]]", text);
  text = Edit("B0 = [[1.15], [0.07]]", "B0 = [[1.0, 0.0], [0.0, 1.0]]", text);
  text = Edit("gamma_sb = 0.01", "gamma_sb = 0.5", text);
  const Problem p = ParsePlantToml(text, "plant.toml");
  CHECK(p.m() == 2);
  CHECK(p.kappa == 1);
  CHECK_FALSE(p.kappa_given);
  CHECK(*p.bmsb.Gamma_sb == 0.5 * Eigen::Matrix4d::Identity());
}

TEST_CASE("ReadsTheExtraKeys", "[plant-file]") {
  std::string text = Edit("law = \"gaussian\"", "law = \"student-t\"\ndof = 5");
  text += "[bound.constants]\nc_err = 45\nc_T = 2.5\nc_p = 20\n";
  Problem p = ParsePlantToml(text, "plant.toml");
  CHECK(p.w_law == DisturbanceLaw::kStudentT);
  CHECK(p.w_dof == 5.0);
  CHECK(p.estim_profile.c_err == 45.0);
  CHECK(p.estim_profile.c_T == 2.5);
  CHECK(p.estim_profile.c_p == 20.0);

  p = ParsePlantToml(Edit("law = \"gaussian\"", "law = \"gaussian\"\nsubgaussian_proxy = 0.02"),
                     "plant.toml");
  CHECK(*p.w_subgaussian_proxy == 0.02);

  // Integers are numbers: u_max = 3.
  p = ParsePlantToml(Edit("u_max = 2.48", "u_max = 3"), "plant.toml");
  CHECK(p.u_max == 3.0);
}

TEST_CASE("CertifiedBmsbMayOmitTheConstants", "[plant-file][assump:bmsb]") {
  const std::string text =
      Edit("k = 2\ngamma_sb = 0.01\np = 0.05\n", "certify = true\ntarget = \"tau0_prime\"\n");
  const Problem p = ParsePlantToml(text, "plant.toml");
  CHECK(p.bmsb.certify);
  CHECK(p.bmsb.target == BmsbTarget::kTau0Prime);
  CHECK_FALSE(p.bmsb.given());
  CHECK_FALSE(p.bmsb.k.has_value());
  // Constants given together with certify = true are still validated and kept.
  const Problem q = ParsePlantToml(Edit("k = 2\n", "certify = true\ntarget = \"bound\"\nk = 3\n"),
                                   "plant.toml");
  CHECK(q.bmsb.target == BmsbTarget::kBound);
  CHECK(*q.bmsb.k == 3);
  CHECK(ErrorOf(Edit("k = 2\n", "certify = true\nk = 0\n")) ==
        "plant.toml: key 'bmsb.k' is 0, but must be >= 1");
}

TEST_CASE("TargetTauIsANonNegativeNumberDefaultingToZero", "[plant-file][assump:bmsb]") {
  CHECK(ParsePlantToml(Edit("k = 2\n", "k = 2\n"), "plant.toml").bmsb.target_tau == 0.0);
  const Problem p = ParsePlantToml(
      Edit("k = 2\n", "certify = true\ntarget = \"bound\"\ntarget_tau = 12.5\n"), "plant.toml");
  CHECK(p.bmsb.target_tau == 12.5);
  CHECK(ErrorOf(Edit("k = 2\n", "k = 2\ntarget_tau = -1\n")) ==
        "plant.toml: key 'bmsb.target_tau' is -1, but must be >= 0");
}

TEST_CASE("BmsbDirectionsAreNoiseOrPropagatedAndPropagatedNeedsBOfRankN",
          "[plant-file][assump:bmsb]") {
  CHECK(ParsePlantToml(kValid, "plant.toml").bmsb.directions == BmsbDirections::kNoise);
  CHECK(ParsePlantToml(Edit("k = 2\n", "k = 2\ndirections = \"noise\"\n"), "plant.toml")
            .bmsb.directions == BmsbDirections::kNoise);
  // B of rank n = 2 (two inputs): accepted.
  const std::string square =
      Edit("B0 = [[1.15], [0.07]]", "B0 = [[1.15, 0.0], [0.07, 1.0]]",
           Edit("B  = [[0.5], [0.0]]", "B  = [[0.5, 0.0], [0.0, 1.0]]"));
  const Problem p =
      ParsePlantToml(Edit("k = 2\n", "certify = true\ndirections = \"propagated\"\n", square),
                     "plant.toml");
  CHECK(p.bmsb.directions == BmsbDirections::kPropagated);
  // n = 2 > m = 1: refused, with the rule.
  CHECK(ErrorOf(Edit("k = 2\n", "k = 2\ndirections = \"propagated\"\n")) ==
        "plant.toml: key 'bmsb.directions' is \"propagated\", but must be \"noise\" when rank B "
        "= 1 < n = 2 (the propagated directions need B of rank n; docs/bmsb-certificate.md, "
        "section 13)");
  // A square B of rank 1.
  const std::string rank_one =
      Edit("B0 = [[1.15], [0.07]]", "B0 = [[1.0, 2.0], [2.0, 4.0]]",
           Edit("B  = [[0.5], [0.0]]", "B  = [[1.0, 2.0], [2.0, 4.0]]"));
  CHECK(ErrorOf(Edit("k = 2\n", "k = 2\ndirections = \"propagated\"\n", rank_one)) ==
        "plant.toml: key 'bmsb.directions' is \"propagated\", but must be \"noise\" when rank B "
        "= 1 < n = 2 (the propagated directions need B of rank n; docs/bmsb-certificate.md, "
        "section 13)");
  // Not a name of the table, or not a string.
  CHECK(ErrorOf(Edit("k = 2\n", "k = 2\ndirections = \"Propagated\"\n")) ==
        "plant.toml: key 'bmsb.directions' is \"Propagated\", but must be one of \"noise\", "
        "\"propagated\"");
  CHECK(ErrorOf(Edit("k = 2\n", "k = 2\ndirections = 1\n")) ==
        "plant.toml: key 'bmsb.directions' is the integer 1, but must be one of \"noise\", "
        "\"propagated\"");
  CHECK(ErrorOf(Edit("k = 2\n", "k = 2\ndirections = [\"noise\"]\n")).rfind(
            "plant.toml: key 'bmsb.directions' is ", 0) == 0);
  CHECK(ErrorOf(Edit("k = 2\n", "k = 2\ndirections = \"\"\n")) ==
        "plant.toml: key 'bmsb.directions' is \"\", but must be one of \"noise\", "
        "\"propagated\"");
  // The committed corner plant reads, with the propagated directions, and so does its
  // TOML as written beside a report (PlantSource::toml_text) and the JSON reader's form.
  const std::string corner = testing::CommittedPlant("informative-corner.toml");
  CHECK(LoadPlantFile(corner).bmsb.directions == BmsbDirections::kPropagated);
  CHECK(ParsePlantToml(ReadPlantSource(corner).toml_text, "plant.toml").bmsb.directions ==
        BmsbDirections::kPropagated);
  const std::string json = testing::Slurp(std::string(BOUNDCHECK_SOURCE_DIR) +
                                          "/fuzz/corpus/json_plant/propagated.json");
  CHECK(ParsePlantJson(json, "p.json").bmsb.directions == BmsbDirections::kPropagated);
  const auto at = json.find("\"propagated\"");
  REQUIRE(at != std::string::npos);
  std::string bad_json = json;
  bad_json.replace(at, 12, "3");
  try {
    ParsePlantJson(bad_json, "p.json");
    FAIL("a number as bmsb.directions was accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) ==
          "p.json: key 'bmsb.directions' is the integer 3, but must be one of \"noise\", "
          "\"propagated\"");
  }
  // --set: the override is validated as the file is.
  CHECK(LoadPlant(corner, {"bmsb.directions=\"noise\""}).bmsb.directions ==
        BmsbDirections::kNoise);
  CHECK_THROWS_AS(LoadPlant(corner, {"bmsb.directions=\"both\""}), InputError);
  CHECK_THROWS_AS(LoadPlant(testing::CommittedPlant("example-certified.toml"),
                            {"bmsb.directions=\"propagated\""}),
                  InputError);
}

TEST_CASE("GammaSbIsAScalarTimesIdentityOrAMatrix", "[plant-file][assump:bmsb]") {
  const Problem scalar = ParsePlantToml(Edit("gamma_sb = 0.01", "gamma_sb = 2"), "plant.toml");
  CHECK(*scalar.bmsb.Gamma_sb == 2.0 * Eigen::Matrix3d::Identity());

  const Problem matrix = ParsePlantToml(
      Edit("gamma_sb = 0.01", "gamma_sb = [[0.01, 0, 0], [0, 0.02, 0.001], [0, 0.001, 0.03]]"),
      "plant.toml");
  Eigen::Matrix3d expected;
  expected << 0.01, 0, 0, 0, 0.02, 0.001, 0, 0.001, 0.03;
  CHECK(*matrix.bmsb.Gamma_sb == expected);

  // Asymmetry within the relative tolerance (1e-9 of the largest entry) is
  // accepted and symmetrised.
  const Problem nearly = ParsePlantToml(
      Edit("gamma_sb = 0.01", "gamma_sb = [[1, 0.5, 0], [0.5000000001, 1, 0], [0, 0, 1]]"),
      "plant.toml");
  CHECK(nearly.bmsb.Gamma_sb->isApprox(nearly.bmsb.Gamma_sb->transpose(), 0.0));
  CHECK((*nearly.bmsb.Gamma_sb)(0, 1) == Approx(0.50000000005).epsilon(kRoundingTol));
}

// ------------------------------------------------------------- file level

TEST_CASE("RejectsAMissingFileADirectoryAndAnEmptyFile", "[plant-file]") {
  const auto dir = ScratchDir("files");
  CHECK(LoadErrorOf((dir / "nope.toml").string()) ==
        (dir / "nope.toml").string() + ": cannot read the plant file: it does not exist");
  CHECK(LoadErrorOf(dir.string()) == dir.string() + ": cannot read the plant file: it is a directory");

  WriteFile(dir / "empty.toml", "");
  const std::string empty_message =
      ": the plant file is empty, but must have the tables [plant], [disturbance], [controller], "
      "[bmsb] and [bound]";
  CHECK(LoadErrorOf((dir / "empty.toml").string()) == (dir / "empty.toml").string() + empty_message);
  // Comments and blank lines only: still empty.
  CHECK(ErrorOf("# nothing here\n\n   \n") == "plant.toml" + empty_message);

  // Unreadable: only testable when permissions bind (not as root).
  WriteFile(dir / "locked.toml", kValid);
  std::filesystem::permissions(dir / "locked.toml", std::filesystem::perms::none);
  if (!std::ifstream(dir / "locked.toml")) {
    CHECK(LoadErrorOf((dir / "locked.toml").string()) ==
          (dir / "locked.toml").string() + ": cannot read the plant file: it cannot be opened");
  } else {
    WARN("running with permission to read a mode-000 file: unreadable-file case not exercised");
  }

  WriteFile(dir / "good.toml", kValid);
  const Problem p = LoadPlantFile((dir / "good.toml").string());
  CHECK(p.source_path == (dir / "good.toml").string());
  CHECK(p.name == "example");
  std::filesystem::remove_all(dir);
}

TEST_CASE("ReportsMalformedTomlWithLineAndColumn", "[plant-file]") {
  CHECK(ErrorOf(Edit("u_max = 2.48", "u_max = ")) ==
        "plant.toml: malformed TOML at line 10, column 9: Error while parsing key-value pair: "
        "expected value, saw '\\n'");
  CHECK(ErrorOf(Edit("k = 2", "k = 2\nk = 3")) ==
        "plant.toml: malformed TOML at line 18, column 5: Error while parsing key-value pair: "
        "cannot redefine existing integer 'k'");
}

// ------------------------------------------------------------- structure

TEST_CASE("RejectsMissingTablesAndKeys", "[plant-file]") {
  CHECK(ErrorOf(Edit("[bmsb]\nk = 2\ngamma_sb = 0.01\np = 0.05\n", "")) ==
        "plant.toml: key 'bmsb' is missing, but must be a table");
  CHECK(ErrorOf(Edit("u_max = 2.48\n", "")) ==
        "plant.toml: key 'controller.u_max' is missing, but must be a number > 0");
  CHECK(ErrorOf(Edit("law = \"gaussian\"\n", "")) ==
        "plant.toml: key 'disturbance.law' is missing, but must be one of \"gaussian\", "
        "\"student-t\"");
  CHECK(ErrorOf(Edit("x0 = [1.0, 1.0]\n", "")) ==
        "plant.toml: key 'plant.x0' is missing, but must be an array of n = 2 numbers (n is the "
        "size of plant.A)");
  CHECK(ErrorOf(Edit("delta = 0.05\n", "")) ==
        "plant.toml: key 'bound.delta' is missing, but must be a number in (0, 1)");
  CHECK(ErrorOf(Edit("k = 2\n", "")) ==
        "plant.toml: key 'bmsb.k' is missing, but must be an integer >= 1 (or set bmsb.certify = "
        "true)");
  CHECK(ErrorOf(Edit("p = 0.05\n", "")) ==
        "plant.toml: key 'bmsb.p' is missing, but must be a number in (0, 1] (or set bmsb.certify "
        "= true)");
  CHECK(ErrorOf(Edit("gamma_sb = 0.01\n", "")) ==
        "plant.toml: key 'bmsb.gamma_sb' is missing, but must be a number > 0 (times the identity) "
        "or an (n+m) x (n+m) = 3 x 3 symmetric positive definite matrix (n + m is the size of Z_t "
        "= (X_{t-1}, U_{t-1})) (or set bmsb.certify = true)");
  CHECK(ErrorOf(Edit("B0 = [[1.15], [0.07]]\n", "")) ==
        "plant.toml: key 'controller.B0' is missing, but must be an n x m = 2 x 1 matrix (the shape "
        "of plant.B)");
}

TEST_CASE("RejectsWrongTypes", "[plant-file]") {
  CHECK(ErrorOf(Edit("u_max = 2.48", "u_max = \"2.48\"")) ==
        "plant.toml: key 'controller.u_max' is the string \"2.48\", but must be a number > 0");
  CHECK(ErrorOf("bound = 3\n" + Edit("[bound]\ndelta = 0.05\nepsilon = 5.98e-5\n", "")) ==
        "plant.toml: key 'bound' is the integer 3, but must be a table");
  CHECK(ErrorOf(Edit("name = \"example\"", "name = 7")) ==
        "plant.toml: key 'name' is the integer 7, but must be " + kNameRule);
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = true")) ==
        "plant.toml: key 'disturbance.law' is the boolean true, but must be one of \"gaussian\", "
        "\"student-t\"");
  CHECK(ErrorOf(Edit("A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]", "A = 0.5")) ==
        "plant.toml: key 'plant.A' is the float 0.5, but must be a square n x n matrix (an array "
        "of n rows of n numbers)");
  CHECK(ErrorOf(Edit("A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]", "A = [0.5, 0.5]")) ==
        "plant.toml: key 'plant.A[0]' is the float 0.5, but must be a row (an array of numbers)");
  CHECK(ErrorOf(Edit("[-0.5657, 0.5657]]", "[-0.5657, \"x\"]]")) ==
        "plant.toml: key 'plant.A[1][1]' is the string \"x\", but must be a number");
  CHECK(ErrorOf(Edit("x0 = [1.0, 1.0]", "x0 = [1.0, [1.0]]")) ==
        "plant.toml: key 'plant.x0[1]' is an array of length 1, but must be a number");
  CHECK(ErrorOf(Edit("k = 2", "k = 2\ncertify = \"yes\"")) ==
        "plant.toml: key 'bmsb.certify' is the string \"yes\", but must be a boolean");
  CHECK(ErrorOf(Edit("seed = 1", "seed = 1979-05-27")) ==
        "plant.toml: key 'simulation.seed' is a date, but must be an integer >= 0");
  CHECK(ErrorOf(Edit("[plant]", "[[plant]]")) ==
        "plant.toml: key 'plant' is an array of length 1, but must be a table");
}

TEST_CASE("RejectsIntegersWrittenAsFloats", "[plant-file]") {
  CHECK(ErrorOf(Edit("kappa = 2", "kappa = 2.5")) ==
        "plant.toml: key 'controller.kappa' is the float 2.5, but must be an integer in [1, n] = "
        "[1, 2]");
  CHECK(ErrorOf(Edit("kappa = 2", "kappa = 2.0")) ==
        "plant.toml: key 'controller.kappa' is the float 2.0, but must be an integer in [1, n] = "
        "[1, 2]");
  CHECK(ErrorOf(Edit("k = 2", "k = 2.0")) ==
        "plant.toml: key 'bmsb.k' is the float 2.0, but must be an integer >= 1 (or set "
        "bmsb.certify = true)");
  CHECK(ErrorOf(Edit("trials = 1000", "trials = 1e3")) ==
        "plant.toml: key 'simulation.trials' is the float 1000.0, but must be an integer >= 1");
}

TEST_CASE("RejectsWrongShapes", "[plant-file]") {
  CHECK(ErrorOf(Edit("[-0.5657, 0.5657]]", "[-0.5657]]")) ==
        "plant.toml: key 'plant.A[1]' is a row of length 1, but must be of length 2, like "
        "plant.A[0]");
  CHECK(ErrorOf(Edit("A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]", "A = [[1, 2, 3], [4, 5, 6]]")) ==
        "plant.toml: key 'plant.A' is a 2 x 3 matrix, but must be square (n x n)");
  CHECK(ErrorOf(Edit("A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]", "A = []")) ==
        "plant.toml: key 'plant.A' is an empty array, but must be a square n x n matrix (an array "
        "of n rows of n numbers)");
  CHECK(ErrorOf(Edit("A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]", "A = [[]]")) ==
        "plant.toml: key 'plant.A[0]' is an empty array, but must be a row with at least one "
        "number");
  CHECK(ErrorOf(Edit("B  = [[0.5], [0.0]]", "B = [[0.5], [0.0], [1.0]]")) ==
        "plant.toml: key 'plant.B' is a 3 x 1 matrix, but must be n x m with n = 2 rows (n is the "
        "size of plant.A)");
  CHECK(ErrorOf(Edit("x0 = [1.0, 1.0]", "x0 = [1.0, 1.0, 1.0]")) ==
        "plant.toml: key 'plant.x0' is an array of length 3, but must be of length n = 2 (n is the "
        "size of plant.A)");
  CHECK(ErrorOf(Edit("covariance = [[0.01, 0.0], [0.0, 0.01]]", "covariance = [[0.01]]")) ==
        "plant.toml: key 'disturbance.covariance' is a 1 x 1 matrix, but must be n x n = 2 x 2 "
        "(symmetric positive definite; n is the size of plant.A)");
  CHECK(ErrorOf(Edit("A0 = [[1.03, 1.64], [-0.97, -1.39]]", "A0 = [[1.03, 1.64]]")) ==
        "plant.toml: key 'controller.A0' is a 1 x 2 matrix, but must be n x n = 2 x 2 (n is the "
        "size of plant.A)");
  CHECK(ErrorOf(Edit("B0 = [[1.15], [0.07]]", "B0 = [[1.15, 0.0], [0.07, 0.0]]")) ==
        "plant.toml: key 'controller.B0' is a 2 x 2 matrix, but must be n x m = 2 x 1 (the shape "
        "of plant.B)");
  CHECK(ErrorOf(Edit("gamma_sb = 0.01", "gamma_sb = [[1, 0], [0, 1]]")) ==
        "plant.toml: key 'bmsb.gamma_sb' is a 2 x 2 matrix, but must be (n+m) x (n+m) = 3 x 3 (n + "
        "m is the size of Z_t = (X_{t-1}, U_{t-1}))");
}

TEST_CASE("RejectsNonFiniteNumbers", "[plant-file]") {
  CHECK(ErrorOf(Edit("u_max = 2.48", "u_max = inf")) ==
        "plant.toml: key 'controller.u_max' is inf, but must be finite");
  CHECK(ErrorOf(Edit("delta = 0.05", "delta = nan")) ==
        "plant.toml: key 'bound.delta' is nan, but must be finite");
  CHECK(ErrorOf(Edit("[-0.5657, 0.5657]]", "[-inf, 0.5657]]")) ==
        "plant.toml: key 'plant.A[1][0]' is -inf, but must be finite");
  CHECK(ErrorOf(Edit("x0 = [1.0, 1.0]", "x0 = [1.0, nan]")) ==
        "plant.toml: key 'plant.x0[1]' is nan, but must be finite");
  CHECK(ErrorOf(Edit("gamma_sb = 0.01", "gamma_sb = +inf")) ==
        "plant.toml: key 'bmsb.gamma_sb' is inf, but must be finite");
  // Finite entries beyond the admissible magnitudes (their norms and products overflow).
  CHECK(ErrorOf(Edit("x0 = [1.0, 1.0]", "x0 = [1e300, 1e300]")) ==
        "plant.toml: key 'plant.x0[0]' is 1e+300, but must be 0 or of magnitude in [1e-100, "
        "1e+100] (beyond it the paper's constants under- or overflow in double precision; "
        "docs/plant-file.md)");
  CHECK(ErrorOf(Edit("excitation = 0.4", "excitation = 5e-324")) ==
        "plant.toml: key 'controller.excitation' is 5e-324, but must be 0 or of magnitude in "
        "[1e-100, 1e+100] (beyond it the paper's constants under- or overflow in double precision; "
        "docs/plant-file.md)");
}

// ------------------------------------------------------------- values

TEST_CASE("RejectsControllerParametersOutsideAlgorithm1", "[plant-file][alg:control-algorithm]") {
  CHECK(ErrorOf(Edit("u_max = 2.48", "u_max = 0")) ==
        "plant.toml: key 'controller.u_max' is 0, but must be > 0");
  CHECK(ErrorOf(Edit("u_max = 2.48", "u_max = -1.5")) ==
        "plant.toml: key 'controller.u_max' is -1.5, but must be > 0");
  CHECK(ErrorOf(Edit("excitation = 0.4", "excitation = 0")) ==
        "plant.toml: key 'controller.excitation' is 0, but must be > 0");
  CHECK(ErrorOf(Edit("excitation = 0.4", "excitation = 2.5")) ==
        "plant.toml: key 'controller.excitation' is 2.5, but must be < controller.u_max = 2.48");
  CHECK(ErrorOf(Edit("excitation = 0.4", "excitation = 2.48")) ==
        "plant.toml: key 'controller.excitation' is 2.48, but must be < controller.u_max = 2.48");
  CHECK(ErrorOf(Edit("kappa = 2", "kappa = 0")) ==
        "plant.toml: key 'controller.kappa' is 0, but must be in [1, n] = [1, 2]");
  CHECK(ErrorOf(Edit("kappa = 2", "kappa = 3")) ==
        "plant.toml: key 'controller.kappa' is 3, but must be in [1, n] = [1, 2]");
  CHECK(ErrorOf(Edit("excitation_law = \"uniform-ball\"", "excitation_law = \"uniform\"")) ==
        "plant.toml: key 'controller.excitation_law' is \"uniform\", but must be one of "
        "\"uniform-ball\"");
  CHECK(ErrorOf(Edit("B0 = [[1.15], [0.07]]", "B0 = [[0], [0.0]]")) ==
        "plant.toml: key 'controller.B0' is [[0], [0]], but must be nonzero");
}

TEST_CASE("RejectsMissingKappaWhenThePlantIsNotControllable", "[plant-file][assump:reachable]") {
  // A diagonal, B along the first axis: the second state is unreachable.
  std::string text = Edit("kappa = 2\n", "");
  text = Edit("A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]", "A = [[0.5, 0.0], [0.0, 0.7]]", text);
  CHECK(ErrorOf(text) ==
        "plant.toml: key 'controller.kappa' is missing, but must be given, because (plant.A, "
        "plant.B) is not controllable (the default is the controllability index)");
  // Given, it is accepted here: reachability is an assumption, checked with a
  // margin by bounds::, not a property of a well-formed file.
  CHECK(ParsePlantToml(Edit("A = [[0.5, 0.0], [0.0, 0.7]]", "A = [[0.5, 0.0], [0.0, 0.7]]\n",
                            Edit("A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]",
                                 "A = [[0.5, 0.0], [0.0, 0.7]]")),
                       "plant.toml")
            .kappa == 2);
}

TEST_CASE("RejectsCovariancesThatAreNotSymmetricPositiveDefinite", "[plant-file]") {
  CHECK(ErrorOf(Edit("covariance = [[0.01, 0.0], [0.0, 0.01]]",
                     "covariance = [[1.0, 0.5], [0.4, 1.0]]")) ==
        "plant.toml: key 'disturbance.covariance' is [[1, 0.5], [0.4, 1]], but must be symmetric "
        "(entries [0][1] = 0.5 and [1][0] = 0.4 differ by more than 1e-09 x the largest |entry|)");
  CHECK(ErrorOf(Edit("covariance = [[0.01, 0.0], [0.0, 0.01]]",
                     "covariance = [[1.0, 0.0], [0.0, -2.0]]")) ==
        "plant.toml: key 'disturbance.covariance' is [[1, 0], [0, -2]], but must be positive "
        "definite (its smallest eigenvalue is -2; it must exceed n x machine epsilon x the largest "
        "eigenvalue = 4.44089e-16)");
  CHECK(ErrorOf(Edit("covariance = [[0.01, 0.0], [0.0, 0.01]]",
                     "covariance = [[1.0, 0.0], [0.0, 0.0]]")) ==
        "plant.toml: key 'disturbance.covariance' is [[1, 0], [0, 0]], but must be positive "
        "definite (its smallest eigenvalue is 0; it must exceed n x machine epsilon x the largest "
        "eigenvalue = 4.44089e-16)");
}

TEST_CASE("RejectsGammaSbThatIsNotPositive", "[plant-file][assump:bmsb]") {
  CHECK(ErrorOf(Edit("gamma_sb = 0.01", "gamma_sb = 0")) ==
        "plant.toml: key 'bmsb.gamma_sb' is 0, but must be > 0");
  CHECK(ErrorOf(Edit("gamma_sb = 0.01", "gamma_sb = -0.01")) ==
        "plant.toml: key 'bmsb.gamma_sb' is -0.01, but must be > 0");
  CHECK(ErrorOf(Edit("gamma_sb = 0.01", "gamma_sb = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]")) ==
        "plant.toml: key 'bmsb.gamma_sb' is [[1, 0, 0], [0, 1, 0], [0, 0, -1]], but must be "
        "positive definite (its smallest eigenvalue is -1; it must exceed n x machine epsilon x "
        "the largest eigenvalue = 6.66134e-16)");
  CHECK(ErrorOf(Edit("gamma_sb = 0.01", "gamma_sb = [[1, 2, 0], [0, 1, 0], [0, 0, 1]]")) ==
        "plant.toml: key 'bmsb.gamma_sb' is [[1, 2, 0], [0, 1, 0], [0, 0, 1]], but must be "
        "symmetric (entries [0][1] = 2 and [1][0] = 0 differ by more than 1e-09 x the largest "
        "|entry|)");
  CHECK(ErrorOf(Edit("gamma_sb = 0.01", "gamma_sb = \"0.01\"")) ==
        "plant.toml: key 'bmsb.gamma_sb' is the string \"0.01\", but must be a number > 0 (times "
        "the identity) or an (n+m) x (n+m) = 3 x 3 symmetric positive definite matrix (n + m is "
        "the size of Z_t = (X_{t-1}, U_{t-1})) (or set bmsb.certify = true)");
}

TEST_CASE("RejectsBmsbAndBoundConstantsOutOfRange", "[plant-file][assump:bmsb]") {
  CHECK(ErrorOf(Edit("k = 2", "k = 0")) == "plant.toml: key 'bmsb.k' is 0, but must be >= 1");
  CHECK(ErrorOf(Edit("k = 2", "k = 3000000000")) ==
        "plant.toml: key 'bmsb.k' is 3000000000, but must be <= 2147483647");
  CHECK(ErrorOf(Edit("p = 0.05", "p = 0")) == "plant.toml: key 'bmsb.p' is 0, but must be in (0, 1]");
  CHECK(ErrorOf(Edit("p = 0.05", "p = 1.5")) ==
        "plant.toml: key 'bmsb.p' is 1.5, but must be in (0, 1]");
  CHECK(ParsePlantToml(Edit("p = 0.05", "p = 1"), "plant.toml").bmsb.p == 1.0);
  CHECK(ErrorOf(Edit("k = 2", "k = 2\ntarget = \"T_0\"")) ==
        "plant.toml: key 'bmsb.target' is \"T_0\", but must be one of \"T0\", \"tau0_prime\", "
        "\"bound\"");
  CHECK(ErrorOf(Edit("delta = 0.05", "delta = 0")) ==
        "plant.toml: key 'bound.delta' is 0, but must be in (0, 1)");
  CHECK(ErrorOf(Edit("delta = 0.05", "delta = 1")) ==
        "plant.toml: key 'bound.delta' is 1, but must be in (0, 1)");
  CHECK(ErrorOf(Edit("epsilon = 5.98e-5", "epsilon = 0.0")) ==
        "plant.toml: key 'bound.epsilon' is 0, but must be > 0");
  CHECK(ErrorOf(Edit("epsilon = 5.98e-5", "epsilon = -5.98e-5")) ==
        "plant.toml: key 'bound.epsilon' is -5.98e-05, but must be > 0");
  CHECK(ErrorOf(kValid + "[bound.constants]\nc_T = 0\n") ==
        "plant.toml: key 'bound.constants.c_T' is 0, but must be > 0");
}

TEST_CASE("RejectsDisturbanceLawsAndTheirParameters", "[plant-file][assump:disturbance]") {
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"cauchy\"")) ==
        "plant.toml: key 'disturbance.law' is \"cauchy\", but must be one of \"gaussian\", "
        "\"student-t\"");
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"student-t\"")) ==
        "plant.toml: key 'disturbance.dof' is missing, but must be a number > 2 when "
        "disturbance.law = \"student-t\"");
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"student-t\"\ndof = 2")) ==
        "plant.toml: key 'disturbance.dof' is 2, but must be > 2");
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"gaussian\"\ndof = 5")) ==
        "plant.toml: key 'disturbance.dof' is 5, but must be absent when disturbance.law = "
        "\"gaussian\"");
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"gaussian\"\nsubgaussian_proxy = 0")) ==
        "plant.toml: key 'disturbance.subgaussian_proxy' is 0, but must be > 0");
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"gaussian\"\nsubgaussian_proxy = 0.005")) ==
        "plant.toml: key 'disturbance.subgaussian_proxy' is 0.005, but must be >= "
        "lambda_max(disturbance.covariance) = 0.01");
  CHECK(ErrorOf(Edit("law = \"gaussian\"",
                     "law = \"student-t\"\ndof = 4\nsubgaussian_proxy = 1")) ==
        "plant.toml: key 'disturbance.subgaussian_proxy' is 1, but must be absent when "
        "disturbance.law = \"student-t\" (a Student-t law is not sub-Gaussian)");
}

TEST_CASE("RejectsSimulationSettingsOutOfRange", "[plant-file]") {
  CHECK(ErrorOf(Edit("trials = 1000", "trials = 0")) ==
        "plant.toml: key 'simulation.trials' is 0, but must be >= 1");
  CHECK(ErrorOf(Edit("horizon = 10000", "horizon = -3")) ==
        "plant.toml: key 'simulation.horizon' is -3, but must be >= 1");
  CHECK(ErrorOf(Edit("seed = 1", "seed = -1")) ==
        "plant.toml: key 'simulation.seed' is -1, but must be >= 0");
  CHECK(ErrorOf(Edit("name = \"example\"", "name = \"\"")) ==
        "plant.toml: key 'name' is \"\", but must be " + kNameRule);
  CHECK(ErrorOf(Edit("name = \"example\"", "name = \"a/b\"")) ==
        "plant.toml: key 'name' is \"a/b\", but must be " + kNameRule);
  CHECK(ErrorOf(Edit("name = \"example\"", "name = \"..\"")) ==
        "plant.toml: key 'name' is \"..\", but must be " + kNameRule);
}

TEST_CASE("RejectsUnknownKeysSuggestingTheNearest", "[plant-file]") {
  CHECK(ErrorOf(Edit("u_max = 2.48", "umax = 2.48")) ==
        "plant.toml: key 'controller.umax' is unknown, but must be one of u_max, excitation, kappa, "
        "excitation_law, A0, B0 (did you mean 'u_max'?)");
  CHECK(ErrorOf(Edit("[controller]", "[controler]")) ==
        "plant.toml: key 'controler' is unknown, but must be one of name, plant, disturbance, "
        "controller, bmsb, bound, simulation (did you mean 'controller'?)");
  CHECK(ErrorOf(Edit("epsilon", "epsilom")) ==
        "plant.toml: key 'bound.epsilom' is unknown, but must be one of delta, epsilon, constants "
        "(did you mean 'epsilon'?)");
  CHECK(ErrorOf(Edit("kappa = 2", "Kappa = 2")) ==
        "plant.toml: key 'controller.Kappa' is unknown, but must be one of u_max, excitation, "
        "kappa, excitation_law, A0, B0 (did you mean 'kappa'?)");
  CHECK(ErrorOf(Edit("x0 = [1.0, 1.0]", "xo = [1.0, 1.0]")) ==
        "plant.toml: key 'plant.xo' is unknown, but must be one of A, B, x0 (did you mean 'x0'?)");
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"gaussian\"\ncovarience = 1")) ==
        "plant.toml: key 'disturbance.covarience' is unknown, but must be one of law, covariance, "
        "dof, subgaussian_proxy (did you mean 'covariance'?)");
  CHECK(ErrorOf(Edit("k = 2", "k = 2\ncertfy = true")) ==
        "plant.toml: key 'bmsb.certfy' is unknown, but must be one of k, gamma_sb, p, certify, "
        "target, target_tau, directions (did you mean 'certify'?)");
  CHECK(ErrorOf(Edit("k = 2", "k = 2\ndirection = \"noise\"")) ==
        "plant.toml: key 'bmsb.direction' is unknown, but must be one of k, gamma_sb, p, certify, "
        "target, target_tau, directions (did you mean 'directions'?)");
  CHECK(ErrorOf(Edit("seed = 1", "seed = 1\ntrails = 3")) ==
        "plant.toml: key 'simulation.trails' is unknown, but must be one of trials, horizon, seed "
        "(did you mean 'trials'?)");
  CHECK(ErrorOf(kValid + "[bound.constants]\nc_t = 3\n") ==
        "plant.toml: key 'bound.constants.c_t' is unknown, but must be one of c_err, c_T, c_p "
        "(did you mean 'c_T'?)");
  CHECK(ErrorOf("titel = \"x\"\n" + kValid) ==
        "plant.toml: key 'titel' is unknown, but must be one of name, plant, disturbance, "
        "controller, bmsb, bound, simulation (did you mean 'name'?)");
  // A nested table that is not a key at all.
  CHECK(ErrorOf(kValid + "[plant.extra]\nq = 1\n") ==
        "plant.toml: key 'plant.extra' is unknown, but must be one of A, B, x0 (did you mean "
        "'A'?)");
}

TEST_CASE("ReportsTheFirstUnknownKeyInDocumentOrder", "[plant-file]") {
  // toml++ keeps keys sorted; "zeta" comes before "alpha" in the file.
  CHECK(ErrorOf(Edit("u_max = 2.48", "zeta = 1\nalpha = 2\nu_max = 2.48")) ==
        "plant.toml: key 'controller.zeta' is unknown, but must be one of u_max, excitation, "
        "kappa, excitation_law, A0, B0 (did you mean 'u_max'?)");
}

// ------------------------------------------------------------- the committed files

std::vector<std::filesystem::path> CommittedPlantFiles() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants")) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST_CASE("EveryCommittedPlantFileParsesWithTheRightShapes", "[plant-file]") {
  const auto files = CommittedPlantFiles();
  REQUIRE(files.size() >= 8);
  for (const auto& path : files) {
    INFO(path.string());
    const Problem p = LoadPlantFile(path.string());
    CHECK(p.name == path.stem().string());
    // The scalar plant of the informative corner: BmsbDirectionsAreNoiseOrPropagated...
    if (p.name == "informative-corner") continue;
    REQUIRE(p.n() == 2);
    REQUIRE(p.m() == 1);
    CHECK(p.B.rows() == 2);
    CHECK(p.x0.size() == 2);
    CHECK(p.Sigma_W.rows() == 2);
    CHECK(p.Sigma_W.cols() == 2);
    CHECK(p.A0.rows() == 2);
    CHECK(p.A0.cols() == 2);
    CHECK(p.B0.rows() == 2);
    CHECK(p.B0.cols() == 1);
    if (p.bmsb.certify) {  // example-certified.toml: the constants are certified, not given
      CHECK_FALSE(p.bmsb.given());
      CHECK(p.bmsb.target == BmsbTarget::kT0);
    } else {
      REQUIRE(p.bmsb.given());
      CHECK(p.bmsb.Gamma_sb->rows() == 3);
      CHECK(*p.bmsb.k == 2);
      CHECK(*p.bmsb.p == 0.05);
      CHECK(*p.bmsb.Gamma_sb == 0.01 * Eigen::Matrix3d::Identity());
    }
    CHECK(p.kappa == 2);
    CHECK(p.delta == 0.05);
    CHECK(p.C == 0.4);
  }
}

TEST_CASE("PaperPlantFilesHoldTheSection5Plants", "[plant-file][sec:sim]") {
  const std::string dir = std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/";
  const double r = std::sqrt(0.5);  // cos(pi/4) = sin(pi/4), correctly rounded
  Eigen::Matrix2d rotation;         // A_1
  rotation << r, r, -r, r;

  const Problem p1 = LoadPlantFile(dir + "paper-plant-1.toml");
  CHECK(p1.A == rotation);
  CHECK(p1.B == Eigen::Vector2d(0.0, 1.0));
  CHECK(p1.Sigma_W == Eigen::Matrix2d::Identity());
  CHECK(p1.u_max == 1.0);
  CHECK(p1.x0 == Eigen::Vector2d(1.0, 1.0));
  CHECK(p1.simulation.trials == 100);
  CHECK(p1.simulation.horizon == 1000);
  CHECK(p1.simulation.seed == 1);
  // A_1 is orthogonal: A_1 A_1^T = I to rounding.
  CHECK((p1.A * p1.A.transpose() - Eigen::Matrix2d::Identity()).norm() < 4 * kRoundingTol);

  const Problem p2 = LoadPlantFile(dir + "paper-plant-2.toml");
  Eigen::Matrix2d a2;
  a2 << 0.0, -1.0, 1.0, 0.0;
  CHECK(p2.A == a2);
  CHECK(p2.B == Eigen::Vector2d(0.3, -0.5));

  const Problem p3 = LoadPlantFile(dir + "paper-plant-3.toml");
  CHECK((p3.A - 0.8 * rotation).cwiseAbs().maxCoeff() < kRoundingTol);
  CHECK(p3.B == Eigen::Vector2d(0.5, 0.0));

  for (int x : {0, 5, 10, 20}) {
    INFO(x);
    const Problem q = LoadPlantFile(dir + "paper-plant-1-x0-" + std::to_string(x) + ".toml");
    CHECK(q.A == rotation);
    CHECK(q.Sigma_W == 0.1 * Eigen::Matrix2d::Identity());
    CHECK(q.x0 == Eigen::Vector2d(x, x));
  }

  const Problem example = LoadPlantFile(dir + "example.toml");
  CHECK(example.u_max == 2.48);
  CHECK(example.Sigma_W == 0.01 * Eigen::Matrix2d::Identity());
  CHECK(*example.epsilon == 5.98e-5);
  CHECK(example.simulation.horizon == 10000);
}

// The exponentiated scales (lib/plant_file.h: kMaxExcitationReach,
// kMaxExcitationReachRqmc, kMaxSubsampledNoiseVariance). The example plant:
// C sum_{i<2} ||A^i B|| = 0.4 (0.5 + 0.8 x 0.5) = 0.36 for B = [[0.5], [0]],
// so B = [[b], [0]] gives 0.72 b (0.8 b = ||A B|| since A = 0.8 rotation).
TEST_CASE("RefusesExponentiatedScalesBeyondWhatIsComputed", "[plant-file][issue-10]") {
  CHECK(ErrorOf(Edit("B  = [[0.5], [0.0]]", "B  = [[1e13], [0.0]]")).empty());  // 7.2e12
  const std::string refused = ErrorOf(Edit("B  = [[0.5], [0.0]]", "B  = [[1.5e13], [0.0]]"));
  CHECK_THAT(refused, Catch::Contains("key 'controller.excitation' is 0.4, but must be at most") &&
                          Catch::Contains("must be <= 1e+13 when kappa m <= 3") &&
                          Catch::Contains("Admissible ranges"));
  // Two inputs, kappa = 2: kappa m = 4, the randomized-QMC limit 1e3.
  auto two_inputs = [](const std::string& b) {
    return Edit("B0 = [[1.15], [0.07]]", "B0 = [[1.0, 0.0], [0.0, 1.0]]",
                Edit("B  = [[0.5], [0.0]]", "B  = [[" + b + ", 0.0], [0.0, " + b + "]]"));
  };
  CHECK(ErrorOf(two_inputs("1e3")).empty());  // 0.4 (1e3 + 0.80002e3) = 720.01
  CHECK_THAT(ErrorOf(two_inputs("2e3")),
             Catch::Contains("key 'controller.excitation'") &&
                 Catch::Contains("= 1440.02 must be <= 1e+03 when kappa m > 3"));
}

TEST_CASE("RefusesANoiseTooLargeForItsRandomizedQmc", "[plant-file][issue-10]") {
  // n = 4, A = I/2, kappa = 1: Sigma_Wbar = Sigma_W.
  auto plant = [](const std::string& first_variance) {
    return std::string(R"(name = "four"
[plant]
A  = [[0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 0.5, 0], [0, 0, 0, 0.5]]
B  = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
x0 = [1, 1, 1, 1]
[disturbance]
law = "gaussian"
covariance = [[)") + first_variance + R"(, 0, 0, 0], [0, 0.01, 0, 0], [0, 0, 0.01, 0], [0, 0, 0, 0.01]]
[controller]
u_max = 2
excitation = 0.1
kappa = 1
A0 = [[0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 0.5, 0], [0, 0, 0, 0.5]]
B0 = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
[bmsb]
k = 1
gamma_sb = 0.01
p = 0.05
[bound]
delta = 0.05
)";
  };
  CHECK(ErrorOf(plant("1e6")).empty());
  CHECK_THAT(ErrorOf(plant("1.5e6")),
             Catch::Contains("key 'disturbance.covariance'") &&
                 Catch::Contains("the largest eigenvalue of Sigma_Wbar") &&
                 Catch::Contains("must be <= 1e+06 when n > 3"));
}

// toml++ 3.x has undefined behaviour on some non-ASCII characters where it
// looks for whitespace (lib/plant_table.h); the fuzzer found
// `x0 = [1.0, 1.\u03E2]` (UBSan: "execution reached an unreachable program
// point" in toml++/impl/unicode_autogenerated.h). Such characters never reach
// it: outside comments and one-line strings they are refused first, with the
// line and column; in comments (Greek symbols, say) they stay allowed.
TEST_CASE("NonAsciiOutsideCommentsAndStringsIsRefusedBeforeTheTomlLibrary",
          "[plant-file][issue-10]") {
  const std::string greek = "\xce\xa3";  // U+03A3, in the range toml++ mishandles
  CHECK_THAT(ErrorOf(Edit("x0 = [1.0, 1.0]", "x0 = [1.0, 1.\xcf\xa2]")),
             Catch::StartsWith("plant.toml: malformed TOML at line ") &&
                 Catch::Contains(", column 14: a non-ASCII character ('\\xcf\\xa2') outside a "
                                 "string or a comment"));
  CHECK_THAT(ErrorOf(Edit("u_max = 2.48", "u_max = 2.48 " + greek)),
             Catch::Contains("outside a string or a comment"));
  // Allowed: comments (also after strings that end in quotes), one-line strings.
  CHECK(ErrorOf("# Sigma_W = 0.01 I, written " + greek + "_W\n" + kValid).empty());
  CHECK(ErrorOf(Edit("u_max = 2.48", "u_max = 2.48 # " + greek)).empty());
  CHECK(ErrorOf(Edit("law = \"gaussian\"", "law = \"gaussian\" # \"" + greek)).empty());
  CHECK_THAT(ErrorOf(Edit(R"(name = "example")", "name = \"a" + greek + "\"")),
             Catch::Contains("key 'name' is"));  // the name rule, not the guard
  CHECK_THAT(ErrorOf(Edit(R"(name = "example")", "name = '''a" + greek + "''' # " + greek)),
             Catch::Contains("key 'name' is"));
  CHECK_THAT(ErrorOf(Edit(R"(name = "example")", R"(name = """ab""""" # )" + greek)),
             Catch::Contains("key 'name' is"));  // """ab""""" is ab"" then a comment
  // Refused in a multi-line basic string (after a line-ending backslash toml++
  // tests each character for whitespace), also as an escape.
  CHECK_THAT(ErrorOf(Edit(R"(name = "example")", "name = \"\"\"a\\\n" + greek + "b\"\"\"")),
             Catch::Contains("line 2, column 1: a non-ASCII character") &&
                 Catch::Contains("in a \"\"\"multi-line\"\"\" string"));
  CHECK_THAT(ErrorOf(Edit(R"(name = "example")", "name = \"\"\"a\\" + greek + "\"\"\"")),
             Catch::Contains("multi-line"));
}

// The scan above must never see less code than toml++ does: a quote opens a string
// only where TOML has a key or a value (after = [ , { . or at the start of a line).
// The fuzzer's `--set` value `[[0"x=[[1\u00A1]]` (2026-12-25, set_fuzzer) had the scan
// read `"x=[[1\u00A1]]` as a string while toml++ read the array, reaching its undefined
// behaviour on U+00A1; and an escape is ASCII.
TEST_CASE("AQuoteOpensAStringOnlyWhereTomlHasAKeyOrAValue", "[plant-file][issue-26]") {
  const std::string inverted_exclamation = "\xc2\xa1";  // U+00A1
  CHECK_THAT(ErrorOf(Edit("x0 = [1.0, 1.0]", "x0 = [[0\"x = [[1" + inverted_exclamation + "02]]")),
             Catch::StartsWith("plant.toml: malformed TOML at line ") &&
                 Catch::Contains("a quote after '0' cannot open a string"));
  CHECK_THAT(ErrorOf(Edit("u_max = 2.48", "u_max = 2.48'" + inverted_exclamation + "'")),
             Catch::Contains("a quote after '8' cannot open a string"));
  CHECK_THAT(ErrorOf(Edit(R"(name = "example")", "name = \"a\\" + inverted_exclamation + "\"")),
             Catch::Contains("a backslash before a non-ASCII character is no TOML escape"));
  // Where TOML has strings, they stay strings: values, array items, inline tables,
  // quoted and dotted keys, table headers.
  CHECK(ErrorOf(Edit(R"(name = "example")", "name = 'example'")).empty());
  CHECK(ErrorOf(Edit(R"(law = "gaussian")", "\"law\" = \"gaussian\"")).empty());
  // A quoted dotted key reads as the bare one (here both name the same unknown key).
  const std::string bare = ErrorOf(Edit("u_max = 2.48", "u_max = 2.48\nbmsb.certify = false"));
  CHECK_FALSE(bare.empty());
  CHECK(ErrorOf(Edit("u_max = 2.48", "u_max = 2.48\n\"bmsb\" . \"certify\" = false")) == bare);
}

// What toml++ reads is ASCII however it tokenises the text (lib/plant_table.h,
// AsciiTomlText): the scan that let non-ASCII text through where it read a string
// was twice read differently by toml++ (the fuzzer's `[[0"x=[[1\u00A1]]` and, with
// FUZZ_SEED=1665076528, a --set value whose `[[1\u00A1` toml++ read inside an inline
// table). Where both read the same TOML the value is the same.
TEST_CASE("TheTextTomlPlusPlusReadsIsAsciiWithTheSameValues", "[plant-file][issue-26]") {
  const auto is_ascii = [](const std::string& t) {
    return std::all_of(t.begin(), t.end(), [](char c) { return static_cast<unsigned char>(c) < 0x80; });
  };
  const std::string sigma = "\xce\xa3", han = "\xe4\xb8\xad", smile = "\xf0\x9f\x98\x80";
  struct Case {
    std::string toml, value;
  };
  const std::vector<Case> cases = {
      {"s = \"a" + sigma + "b\" # " + sigma, "a" + sigma + "b"},
      {"s = \"\\\"" + han + "\\\\\"", "\"" + han + "\\"},
      {"s = 'a\"\\" + smile + "'", "a\"\\" + smile},
      {"s = '''x" + sigma + "'''''", "x" + sigma + "''"},
      {"s = '''\n" + han + "\n\"\"\"'''", han + "\n\"\"\""},
      {"s = 'plain' # " + smile + smile, "plain"},
      {"s = \"\\U0001F600\"", smile},
  };
  for (const Case& c : cases) {
    INFO(c.toml);
    const std::string ascii = AsciiTomlText(c.toml, "t");
    CHECK(is_ascii(ascii));
    const toml::table t = ParseAsciiToml(ascii, "t");
    CHECK(t["s"].value<std::string>() == c.value);
  }
  // Not UTF-8, in a comment or a string: refused with the line and column.
  for (const std::string bad : {"# \xff", "s = \"\xc0\xaf\"", "s = '\xed\xa0\x80'", "# \xe4\xb8"}) {
    CHECK_THAT(ErrorOf("name = \"x\"\n" + bad + "\n"),
               Catch::Contains("line 2, column ") && Catch::Contains("are not UTF-8"));
  }
  // The fuzzer's inputs are refused as malformed TOML (the sanitized build stopped
  // in toml++ on the second before this rule).
  const std::string u00a1 = "\xc2\xa1";
  for (const std::string& value :
       {"[[0\"x=[[1" + u00a1 + "02]]", "[2.law=\"stu`ult-r.A0tu`ent-r.A0=.0[[1" + u00a1 + "srbcnae,0.0]",
        "{a = \"x" + u00a1 + "\", b = 1." + u00a1 + "}"}) {
    CHECK_THROWS_AS(OverrideValueJson(value), InputError);
  }
}

}  // namespace
}  // namespace plant_file_test
}  // namespace boundcheck
