// --shard K/N --save, `boundcheck merge`, simulate --dump and the progress
// lines (issue: scale out). The merged output must equal the unsharded one:
// the tests compare whole outputs, not a few numbers.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/shard/hdf5_file.h"
#include "app/shard/result_h5.h"
#include "app/shard/shard_file.h"
#include "app/shard/simulate_run.h"
#include "lib/errors.h"
#include "lib/sim/example_plants.h"
#include "lib/sim/quantile.h"
#include "tests/test_support.h"

namespace shard_test {
namespace {

namespace fs = std::filesystem;
using namespace boundcheck::testing;  // tests/test_support.h
namespace shard = boundcheck::shard;
namespace sim = boundcheck::sim;

// The certifiable example plant with a small simulation (tests/test_support.h).
const std::string kPlant = boundcheck::testing::SmallExamplePlant(R"(name = "small")",
                                                                  "trials = 32\nhorizon = 200\nseed = 3\n");

// A Monte Carlo probability check, a sample-based expectation check and a
// deterministic search: the three kinds of part (simulation, samples, whole).
const std::string kClaims =
    " --claims lemma:sat-func-bound,prop:stability-random-varying-param,"
    "lemma:stability-deterministic-param --scale 0.02 ";

nlohmann::json WithoutTiming(nlohmann::json j) {
  for (const char* key : {"seconds", "steps_per_second", "threads"}) j.erase(key);
  return j;
}

// Everything but the timing lines ("throughput:", "total ... s") and the
// threads of the check table's first line.
std::string WithoutTimingLines(const std::string& text) {
  std::string out, line;
  std::istringstream in(text);
  while (std::getline(in, line)) {
    if (line.rfind("throughput:", 0) == 0 || line.rfind("total ", 0) == 0) continue;
    const std::size_t threads = line.find(" thread");
    if (line.rfind("plant ", 0) == 0 && threads != std::string::npos) {
      line = line.substr(0, line.rfind(',', threads));
    }
    out += line + "\n";
  }
  return out;
}

TEST_CASE("ShardSpecsParseAndPartsTileTheRange", "[shard]") {
  const shard::ShardSpec s = shard::ParseShard("2/5");
  CHECK(s.k == 2);
  CHECK(s.n == 5);
  for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0", "-1/2", "1/2/3", ""}) {
    INFO(bad);
    CHECK_THROWS_AS(shard::ParseShard(bad), boundcheck::InputError);
  }
  for (std::int64_t total : {1, 7, 1000, 1001}) {
    std::int64_t next = 0;
    for (int k = 1; k <= 7; ++k) {
      const auto [a, b] = shard::PartRange(total, k, 7);
      CHECK(a == next);
      CHECK(b >= a);
      CHECK(b - a <= total / 7 + 1);
      next = b;
    }
    CHECK(next == total);
  }
}

TEST_CASE("PartsRoundTripThroughHdf5AndMergeToTheWholeRunBitForBit", "[shard]") {
  const boundcheck::Problem problem = sim::Plant1Problem();
  sim::Options o;
  o.trials = 50;
  o.horizon = 120;
  o.seed = 9;
  o.bounds.push_back(
      sim::BoundCurve::Constant("low", sim::BoundQuantity::kStateNorm, 10, 0.3));
  const sim::Result whole = sim::Simulate(problem, o);
  std::vector<shard::Part> parts;
  for (int k : {3, 1, 2}) {  // any order
    shard::Part p;
    p.key = "range#0";
    p.total = 50;
    std::tie(p.from, p.to) = shard::PartRange(50, k, 3);
    sim::Options ok = o;
    ok.trials_from = p.from;
    ok.trials_to = p.to;
    p.result = sim::Simulate(problem, ok);
    // Through an HDF5 image and back, as boundcheck-mpi exchanges it.
    parts.push_back(shard::PartFromImage(shard::PartImage(p), "test"));
  }
  const shard::Part merged = shard::MergeParts(parts);
  CHECK(merged.from == 0);
  CHECK(merged.to == 50);
  const sim::Result& r = merged.result;
  CHECK(r.state_norm == whole.state_norm);  // NaN-free: exact equality of every value
  CHECK(r.subsampled_norm == whole.subsampled_norm);
  CHECK(r.max_control_norm == whole.max_control_norm);
  REQUIRE(r.violations.size() == 1);
  CHECK(r.violations[0].first_violation == whole.violations[0].first_violation);
  CHECK(r.violations[0].violating_trials == whole.violations[0].violating_trials);
  CHECK(!whole.violations[0].violating_trials.empty());  // the curve is violated: not vacuous
  // The estimation error is NaN at t = 0: compare bit patterns.
  REQUIRE(r.estimation_error.size() == whole.estimation_error.size());
  CHECK(std::equal(r.estimation_error.begin(), r.estimation_error.end(),
                   whole.estimation_error.begin(), [](double a, double b) {
                     return std::isnan(a) ? std::isnan(b) : a == b;
                   }));

  std::vector<shard::Part> missing = {parts[0], parts[2]};
  CHECK_THROWS_WITH(shard::MergeParts(missing), Catch::Contains("missing"));
  std::vector<shard::Part> twice = {parts[0], parts[1], parts[2], parts[1]};
  CHECK_THROWS_WITH(shard::MergeParts(twice), Catch::Contains("duplicated"));
}

TEST_CASE("SimulateShardsMergeToTheUnshardedOutput", "[shard][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const auto run = [&](const std::string& trials, const std::string& horizon) {
    return "simulate " + (tmp / "small.toml").string() + " --trials " + trials + " --horizon " +
           horizon + " --times 7,77 --threads 1";
  };
  const std::string base = run("45", "150");
  const Run whole_text = RunBoundcheck(base);
  const Run whole_json = RunBoundcheck(base + " --json");
  REQUIRE(whole_text.rc == 0);
  REQUIRE(whole_json.rc == 0);
  std::vector<std::string> files;
  for (int k = 1; k <= 3; ++k) {
    const std::string f = (tmp / ("part" + std::to_string(k) + ".h5")).string();
    const Run r = RunBoundcheck(base + " --shard " + std::to_string(k) + "/3 --save " + f);
    INFO(r.err);
    REQUIRE(r.rc == 0);
    files.push_back(f);
  }
  const std::string shuffled = files[2] + " " + files[0] + " " + files[1];
  const Run text = RunBoundcheck("merge " + shuffled);
  const Run json = RunBoundcheck("merge " + shuffled + " --json");
  INFO(text.err << json.err);
  REQUIRE(text.rc == 0);
  REQUIRE(json.rc == 0);
  CHECK(WithoutTimingLines(text.out) == WithoutTimingLines(whole_text.out));
  CHECK(text.out.find("throughput:") != std::string::npos);
  CHECK(WithoutTiming(nlohmann::json::parse(json.out)) ==
        WithoutTiming(nlohmann::json::parse(whole_json.out)));
  CHECK(nlohmann::json::parse(json.out)["trials_to"] == 45);

  SECTION("missing, duplicated and foreign shards are refused, exit 2") {
    const Run missing = RunBoundcheck("merge " + files[0] + " " + files[2]);
    CHECK(missing.rc == 2);
    CHECK(missing.err.find("missing shard 2/3") != std::string::npos);
    CHECK(missing.err.find("2/3") != std::string::npos);
    const Run twice = RunBoundcheck("merge " + files[0] + " " + files[1] + " " + files[1]);
    CHECK(twice.rc == 2);
    CHECK(twice.err.find("given twice") != std::string::npos);
    const std::string other = (tmp / "other.h5").string();
    REQUIRE(RunBoundcheck(base + " --seed 4 --shard 2/3 --save " + other).rc == 0);
    const Run seed = RunBoundcheck("merge " + files[0] + " " + other + " " + files[2]);
    CHECK(seed.rc == 2);
    CHECK(seed.err.find("seeds differ") != std::string::npos);
    REQUIRE(RunBoundcheck(run("45", "151") + " --shard 2/3 --save " + other).rc == 0);
    const Run options = RunBoundcheck("merge " + files[0] + " " + other + " " + files[2]);
    CHECK(options.rc == 2);
    CHECK(options.err.find("options differ") != std::string::npos);
    WriteFile(tmp / "other.toml", std::string(kPlant).replace(kPlant.find("seed = 3"), 8, "seed = 3 "));
    REQUIRE(RunBoundcheck("simulate " + (tmp / "other.toml").string() +
                          " --trials 45 --horizon 150 --times 7,77 --shard 2/3 --save " + other)
                .rc == 0);
    const Run plant = RunBoundcheck("merge " + files[0] + " " + other + " " + files[2]);
    CHECK(plant.rc == 2);
    CHECK(plant.err.find("plants differ") != std::string::npos);
    WriteFile(tmp / "not.h5", "not hdf5");
    const Run junk = RunBoundcheck("merge " + (tmp / "not.h5").string());
    CHECK(junk.rc == 2);
    CHECK(junk.err.find("not.h5") != std::string::npos);
  }
  SECTION("bad --shard values exit 2 and write nothing") {
    const std::string f = (tmp / "bad.h5").string();
    for (const char* bad : {"0/3", "4/3", "x"}) {
      const Run r = RunBoundcheck(base + " --shard " + bad + " --save " + f);
      CHECK(r.rc == 2);
      CHECK(r.err.find("--shard") != std::string::npos);
      CHECK(!fs::exists(f));
    }
    const Run few = RunBoundcheck(run("2", "150") + " --shard 1/3 --save " + f);
    CHECK(few.rc == 2);
    CHECK(few.err.find("too few") != std::string::npos);
    CHECK(!fs::exists(f));
  }
}

TEST_CASE("CheckShardsMergeToTheUnshardedVerdicts", "[shard][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const std::string base = "check " + (tmp / "small.toml").string() + kClaims + " --threads 1";
  const Run whole = RunBoundcheck(base + " --json");
  const Run whole_text = RunBoundcheck(base + " --notes");
  INFO(whole.err);
  REQUIRE(whole.rc == 0);
  const std::string a = (tmp / "a.h5").string(), b = (tmp / "b.h5").string();
  const Run ra = RunBoundcheck(base + " --shard 1/2 --save " + a);
  const Run rb = RunBoundcheck(base + " --shard 2/2 --save " + b);
  INFO(ra.err << rb.err);
  REQUIRE(ra.rc == 0);
  REQUIRE(rb.rc == 0);
  const Run merged = RunBoundcheck("merge " + b + " " + a + " --json");
  INFO(merged.err);
  REQUIRE(merged.rc == 0);
  const auto m = nlohmann::json::parse(merged.out), w = nlohmann::json::parse(whole.out);
  CHECK(WithoutTiming(m) == WithoutTiming(w));
  REQUIRE(w["checks"].size() == 3);
  CHECK(w["checks"][1]["trials"].get<int>() >= 5);  // the Monte Carlo ran (and was split)

  // The text (with --notes, as the shards were run without it) is a run of its own.
  const std::string c = (tmp / "c.h5").string(), d = (tmp / "d.h5").string();
  REQUIRE(RunBoundcheck(base + " --notes --shard 1/2 --save " + c).rc == 0);
  REQUIRE(RunBoundcheck(base + " --notes --shard 2/2 --save " + d).rc == 0);
  const Run text = RunBoundcheck("merge " + c + " " + d);
  REQUIRE(text.rc == 0);
  CHECK(WithoutTimingLines(text.out) == WithoutTimingLines(whole_text.out));
  // Shards of another --scale are another run.
  const Run mixed = RunBoundcheck("merge " + a + " " + d);
  CHECK(mixed.rc == 2);
  CHECK(mixed.err.find("options differ") != std::string::npos);
}

TEST_CASE("CertifyShardsMergeToByteIdenticalDeterministicReports", "[shard][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const std::string base =
      "certify " + (tmp / "small.toml").string() + kClaims + " --threads 1 --deterministic";
  const fs::path whole = tmp / "whole", merged = tmp / "merged";
  const Run w = RunBoundcheck(base + " --out " + whole.string());
  INFO(w.out << w.err);
  REQUIRE(w.rc == 0);
  std::string files;
  for (int k = 1; k <= 2; ++k) {
    const std::string f = (tmp / ("c" + std::to_string(k) + ".h5")).string();
    const Run r = RunBoundcheck(base + " --shard " + std::to_string(k) + "/2 --save " + f);
    INFO(r.out << r.err);
    REQUIRE(r.rc == 0);
    CHECK(!fs::exists(tmp / "reports"));  // a shard writes no report
    files += " " + f;
  }
  const Run m = RunBoundcheck("merge" + files + " --out " + merged.string());
  INFO(m.out << m.err);
  REQUIRE(m.rc == 0);
  CHECK(m.out == Run(w).out.replace(w.out.find(whole.string()), whole.string().size(),
                                    merged.string()));
  for (const char* f : {"report.md", "results.json", "plant.toml", "fig-state-norm.dat",
                        "fig-subsampled-state.dat"}) {
    INFO(f);
    CHECK(Slurp(merged / f) == Slurp(whole / f));
    CHECK(!Slurp(whole / f).empty());
  }
}

TEST_CASE("DumpHoldsEveryTrialAndItsQuantilesEqualTheJsonGrid", "[shard][cli]") {
  TempDir tmp;
  const std::string dump = (tmp / "d.h5").string();
  const std::string base = "simulate --example plant1 --trials 37 --horizon 90 --seed 5";
  const Run json = RunBoundcheck(base + " --json");
  const Run r = RunBoundcheck(base + " --json --dump " + dump);
  INFO(r.err);
  REQUIRE(r.rc == 0);
  CHECK(WithoutTiming(nlohmann::json::parse(r.out)) == WithoutTiming(nlohmann::json::parse(json.out)));
  const shard::H5File file = shard::H5File::OpenReadOnly(dump);
  const shard::H5Group root = file.Root();
  CHECK(root.GetString("plant_name") == "plant1");
  CHECK(root.GetUint("seed") == 5);
  CHECK(root.GetString("version") == BOUNDCHECK_VERSION);
  CHECK(root.GetInt("trials_from") == 0);
  CHECK(root.GetInt("trials_to") == 37);
  CHECK(root.GetString("quantile_definition") ==
        sim::ToString(sim::QuantileDefinition::kInverseEcdf));
  const sim::Result d = shard::ReadResult(root);
  CHECK(d.count() == 37);
  CHECK(d.max_control_norm.size() == 37);
  CHECK(d.estimation_error.size() == d.t_grid.size() * 37);
  CHECK(d.subsampled_norm.size() == d.tau_grid.size() * 37);
  const auto grid = nlohmann::json::parse(r.out)["grid"];
  REQUIRE(grid.size() == d.t_grid.size());
  for (std::size_t g = 0; g < d.t_grid.size(); ++g) {
    CHECK(grid[g]["t"] == d.t_grid[g]);
    CHECK(grid[g]["median"].get<double>() == sim::Quantile(d.StateNormAt(g), 0.5));
    CHECK(grid[g]["p90"].get<double>() == sim::Quantile(d.StateNormAt(g), 0.9));
  }
}

TEST_CASE("ProgressLinesArePlainTextWithAnEtaOffATerminal", "[shard][cli]") {
  const Run r = RunBoundcheck("simulate --example plant1 --trials 64 --horizon 2000",
                              "BOUNDCHECK_PROGRESS_SECONDS=0");
  REQUIRE(r.rc == 0);
  CHECK(r.err.find("boundcheck simulate: ") != std::string::npos);
  CHECK(r.err.find("% done") != std::string::npos);
  CHECK(r.err.find(", eta ") != std::string::npos);
  CHECK(r.err.find('\r') == std::string::npos);  // plain lines, no terminal redraw
  CHECK(r.err.find("\033") == std::string::npos);
  // Without the variable a short run shows nothing (the first line comes after 2 s).
  CHECK(RunBoundcheck("simulate --example plant1 --trials 8 --horizon 50").err.empty());
}

}  // namespace
}  // namespace shard_test
