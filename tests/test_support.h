#pragma once
// Helpers shared by the test files: temporary folders, the committed plant
// files, whole-file reads and writes, and running the `boundcheck` binary
// (BOUNDCHECK_BINARY) as a user would.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "lib/errors.h"
#include "lib/plant_file.h"

namespace boundcheck::testing {

// A fresh folder under the system temporary folder, removed with everything in
// it when the object goes out of scope. Its name is boundcheck_<stem>_<pid>_<n>,
// <stem> naming the test file that makes it (the default argument is the file of
// the call; __builtin_FILE rather than std::source_location, which Debian's clang
// 14, the fuzzer's compiler, cannot build with libstdc++ 12).
class TempDir {
 public:
  explicit TempDir(const char* caller_file = __builtin_FILE()) {
    static int counter = 0;
    const std::string prefix =
        "boundcheck_" + std::filesystem::path(caller_file).stem().string();
    path_ = std::filesystem::temp_directory_path() /
            (prefix + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The certifiable example plant (reports/plants/example.toml) with a small
// simulation: NAME_LINE first, then every table, then SIMULATION (the keys of
// [simulation]). Shared by the command's tests.
inline std::string SmallExamplePlant(const std::string& name_line, const std::string& simulation) {
  return name_line + "\n" + R"([plant]
A  = [[0.5657, 0.5657], [-0.5657, 0.5657]]
B  = [[0.5], [0.0]]
x0 = [1.0, 1.0]
[disturbance]
law = "gaussian"
covariance = [[0.01, 0.0], [0.0, 0.01]]
[controller]
u_max = 2.48
excitation = 0.4
kappa = 2
excitation_law = "uniform-ball"
A0 = [[1.03, 1.64], [-0.97, -1.39]]
B0 = [[1.15], [0.07]]
[bmsb]
k = 2
gamma_sb = 0.01
p = 0.05
[bound]
delta = 0.05
epsilon = 5.98e-5
[simulation]
)" + simulation;
}

// The whole file, byte for byte ("" when it cannot be read).
inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// The path of a committed plant file, reports/plants/FILE.
inline std::string CommittedPlant(const std::string& file) {
  return std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/" + file;
}

// TEXT with the first occurrence of FROM replaced by TO; a FROM that TEXT does not
// hold fails the test (an edit of a plant file that no longer applies).
inline std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  INFO("replacing '" << from << "'");
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// The text of reports/plants/example.toml with a Student-t W of 4 degrees of
// freedom (outside assump:disturbance) in place of the Gaussian.
inline std::string StudentTExampleText() {
  return Replaced(Slurp(CommittedPlant("example.toml")), "law = \"gaussian\"",
                  "law = \"student-t\"\ndof = 4");
}

// sim::ClosedLoop (lib/sim/closed_loop.h) continuing a trial and the simulator
// compute the same arithmetic in a different order (Eigen products vs explicit
// fma loops, the fixed-size kernel's certified block-start formulas vs the exact
// estimator); over a few dozen steps of a contracting loop the rounding
// differences stay far below this.
inline constexpr double kClosedLoopTrajectoryTolerance = 1e-9;

struct Run {
  int rc = -1;      // exit code (-1: killed by a signal)
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `[env] boundcheck ARGS` through the shell: stdout captured by a pipe (so
// the command sees no terminal), stderr through a temporary file.
inline Run RunBoundcheck(const std::string& args, const std::string& env = "") {
  static int counter = 0;
  const std::filesystem::path err_path =
      std::filesystem::temp_directory_path() /
      ("boundcheck_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".err");
  const std::string cmd =
      env + " " + std::string(BOUNDCHECK_BINARY) + " " + args + " 2>" + err_path.string();
  Run r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buf[4096];
  std::size_t k;
  while ((k = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, k);
  const int status = ::pclose(pipe);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = Slurp(err_path);
  std::filesystem::remove(err_path);
  return r;
}

// python3 -m jsonschema's rule, as tests/python/conftest.py's validate: 0 when `document` (a
// file) matches `schema` (a file, which must itself be a valid 2020-12 schema).
inline int ValidateWithJsonSchema(const std::string& schema, const std::filesystem::path& document) {
  const std::string code =
      "import json, sys, jsonschema; s = json.load(open(sys.argv[1])); "
      "jsonschema.Draft202012Validator.check_schema(s); "
      "jsonschema.Draft202012Validator(s).validate(json.load(open(sys.argv[2])))";
  const std::string cmd = "python3 -c '" + code + "' " + schema + " " + document.string() + " 2>/dev/null";
  return std::system(cmd.c_str());
}

// The message of the InputError that parsing the plant-file text `text` throws ("" if
// it parses), with "plant.toml" as its path.
inline std::string PlantParseError(const std::string& text) {
  try {
    ParsePlantToml(text, "plant.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace boundcheck::testing
