// `boundcheck simulate`: JSON output, independence of --threads and shards,
// nothing but results on a pipe.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace sim_cli_test {
namespace {

using boundcheck::testing::Run;

Run Execute(const std::string& args) {
  return boundcheck::testing::RunBoundcheck("simulate " + args);
}

TEST_CASE("SimulateJsonGridDoesNotDependOnThreads", "[sim][cli]") {
  const std::string base = "--example plant1 --trials 40 --horizon 300 --json --times 7,77";
  const Run one = Execute(base + " --threads 1");
  const Run two = Execute(base + " --threads 2");
  REQUIRE(one.rc == 0);
  REQUIRE(two.rc == 0);
  CHECK(one.err.empty());  // no progress bar on a pipe
  const auto a = nlohmann::json::parse(one.out), b = nlohmann::json::parse(two.out);
  CHECK(a["grid"] == b["grid"]);
  CHECK(a["steps_per_second"].get<double>() > 0.0);
  bool has7 = false;
  for (const auto& g : a["grid"]) has7 |= g["t"] == 7;
  CHECK(has7);
  CHECK(a["grid"].back()["t"] == 300);
  CHECK(a["grid"].back()["p90"].get<double>() >= a["grid"].back()["median"].get<double>());
}

TEST_CASE("SimulateSaysWhenTheCertifiedFastPathFallsBackOften", "[sim][cli]") {
  // |x0| = 1e6: X_0 X_0^T dominates the Gram matrix, so the fast estimate's condition
  // certificate fails at every block start and the exact routines run instead.
  const std::string base =
      boundcheck::testing::CommittedPlant("example.toml") + " --trials 16 --horizon 200";
  const Run large = Execute(base + " --set 'plant.x0=[1e6, 0.0]'");
  REQUIRE(large.rc == 0);
  INFO(large.out << large.err);
  CHECK(large.out.find("note: the certified fast estimate and gain fell back to the exact routines at ") !=
        std::string::npos);
  CHECK(large.out.find(" of 1584 block starts (") != std::string::npos);  // 16 trials x 99 block starts
  // The plant's own x0: no fallback worth a note.
  const Run plain = Execute(base);
  REQUIRE(plain.rc == 0);
  CHECK(plain.out.find("fell back") == std::string::npos);
  // Nor in the uncontrolled run, which learns nothing.
  const Run uncontrolled = Execute(base + " --uncontrolled --set 'plant.x0=[1e6, 0.0]'");
  REQUIRE(uncontrolled.rc == 0);
  CHECK(uncontrolled.out.find("fell back") == std::string::npos);
  // The JSON carries the counts the note is made of (and the Python module's simulate, which
  // returns this object).
  const Run large_json = Execute(base + " --set 'plant.x0=[1e6, 0.0]' --json");
  REQUIRE(large_json.rc == 0);
  const auto lj = nlohmann::json::parse(large_json.out);
  CHECK(lj.at("learning_block_starts") == 1584);
  CHECK(lj.at("fallback_solves").get<std::int64_t>() >= 1584 / 100);
  CHECK(large.out.find(fmt::format("at {} of 1584 block starts", lj.at("fallback_solves").get<std::int64_t>())) !=
        std::string::npos);
  const auto pj = nlohmann::json::parse(Execute(base + " --json").out);
  CHECK(pj.at("learning_block_starts") == 1584);
  CHECK(pj.at("fallback_solves").get<std::int64_t>() < 1584 / 100);
  const auto uj = nlohmann::json::parse(Execute(base + " --uncontrolled --json").out);
  CHECK(uj.at("learning_block_starts") == 0);
  CHECK(uj.at("fallback_solves") == 0);
}

TEST_CASE("SimulateRefusesSetWithABuiltInExample", "[sim][cli]") {
  // --set overrides a key of a plant file; with --example it used to be ignored in silence.
  const Run r = Execute("--example plant1 --trials 16 --horizon 20 --set 'plant.x0=[1e6, 0.0]'");
  CHECK(r.rc == 2);
  CHECK(r.out.empty());
  CHECK(r.err.find("--set overrides a key of a plant file; a built-in example has none") != std::string::npos);
}

TEST_CASE("SimulateReportsAMissingPlantFileAsBadInput", "[sim][cli]") {
  const Run r = Execute("/nonexistent/plant.toml");
  CHECK(r.rc == 2);
  CHECK(!r.err.empty());
}

TEST_CASE("SimulateReplayWritesTheTrajectory", "[sim][cli]") {
  const std::string path = std::string("/tmp/boundcheck_sim_cli_traj_") + std::to_string(::getpid()) + ".csv";
  const Run r = Execute("--example plant1 --trials 10 --horizon 6 --replay 4 --trajectory " + path);
  REQUIRE(r.rc == 0);
  std::ifstream f(path);
  std::string line;
  int lines = 0;
  std::getline(f, line);
  CHECK(line == "t,x1,x2,u1,w1,w2,v1,norm_x");
  while (std::getline(f, line)) ++lines;
  CHECK(lines == 7);  // t = 0..6
  std::remove(path.c_str());
}

}  // namespace
}  // namespace sim_cli_test
