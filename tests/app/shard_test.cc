// --shard K/N --save, `boundcheck merge`, simulate --dump and the progress
// lines (issue: scale out). The merged output must equal the unsharded one:
// the tests compare whole outputs, not a few numbers.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/shard/hdf5_file.h"
#include "app/shard/result_h5.h"
#include "app/shard/shard_file.h"
#include "app/shard/simulate_run.h"
#include "lib/untrusted_json.h"
#include "app/shard/trial_split_impl.h"
#include "lib/errors.h"
#include "tests/support/example_plants.h"
#include "lib/quantile.h"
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
  // (and the run's instruction set, "isa": a shard file does not keep it)
  for (const char* key : {"seconds", "steps_per_second", "threads", "isa"}) j.erase(key);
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

// The anytime design (checks/sequential.h): a shard runs every batch of the budget, and
// merge replays the sequence, stops where the one-process run stops (here: a negative
// control FAILs after batch 0 of 2) and drops the stored batch after it.
TEST_CASE("AnytimeShardsMergeToTheRunThatStoppedEarly", "[shard][cli][sequential]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const std::string base = "check " + (tmp / "small.toml").string() +
                           " --claims prop:stability-random-varying-param --scale 0.25 "
                           "--batch-size 4 --perturb prop:stability-random-varying-param=1e-6 "
                           "--threads 1";
  const Run whole = RunBoundcheck(base + " --json");
  INFO(whole.err);
  REQUIRE(whole.rc == 1);  // the negative control FAILs
  const auto w = nlohmann::json::parse(whole.out);
  const nlohmann::json& seq = w["checks"][0]["sequential"];
  REQUIRE(seq.is_object());
  CHECK(seq["budget"] == 8);
  CHECK(seq["batches"] == 1);
  CHECK(seq["reason"] == "fail");
  const std::string a = (tmp / "a.h5").string(), b = (tmp / "b.h5").string();
  REQUIRE(RunBoundcheck(base + " --shard 1/2 --save " + a).rc == 0);
  REQUIRE(RunBoundcheck(base + " --shard 2/2 --save " + b).rc == 0);
  const Run merged = RunBoundcheck("merge " + a + " " + b + " --json");
  INFO(merged.err);
  CHECK(merged.rc == 1);
  CHECK(WithoutTiming(nlohmann::json::parse(merged.out)) == WithoutTiming(w));
  // Another batch size is another run.
  const std::string c = (tmp / "c.h5").string();
  std::string other = base;
  other.replace(other.find("--batch-size 4"), 14, "--batch-size 2");
  REQUIRE(RunBoundcheck(other + " --shard 2/2 --save " + c).rc == 0);
  const Run mixed = RunBoundcheck("merge " + a + " " + c);
  CHECK(mixed.rc == 2);
  // A batch of fewer trials than parts is refused, naming --batch-size.
  std::string uneven = base;
  uneven.replace(uneven.find("--batch-size 4"), 14, "--batch-size 7");
  const Run few = RunBoundcheck(uneven + " --shard 1/2 --save " + (tmp / "d.h5").string());
  CHECK(few.rc == 2);
  CHECK(few.err.find("--batch-size") != std::string::npos);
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

TEST_CASE("APartLargerThanMergeReadsIsRefusedBeforeItsSimulation", "[shard][cli]") {
  // 2e6 trials a part x 70+ grid points: over the 2^27 values a part read whole may hold
  // (result_h5.h), within this machine's memory. It used to simulate for minutes, write the
  // shard file, and have merge refuse it.
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const std::string f = (tmp / "c1.h5").string();
  const auto start = std::chrono::steady_clock::now();
  const Run r = RunBoundcheck("certify " + (tmp / "small.toml").string() +
                              " --no-checks --trials 4000000 --horizon 1000000 --threads 1 --shard 1/2 --save " + f);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  INFO(r.out << r.err);
  CHECK(r.rc == 2);
  CHECK(r.err.find("that a part of a sharded or MPI run may hold") != std::string::npos);
  CHECK(r.err.find("use more parts") != std::string::npos);
  CHECK(seconds < 20.0);
  CHECK(!fs::exists(f));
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


// ---- Reading untrusted shards (issue 26; docs/cluster.md, "What merge checks") ----

TEST_CASE("ForgedAttributesAreCheckedBeforeTheyAreRead", "[shard][reading]") {
  TempDir tmp;
  const std::string path = (tmp / "a.h5").string();
  {
    const shard::H5File file = shard::H5File::Create(path);
    const shard::H5Group root = file.Root();
    // An array of 50 strings where one string is expected (it overwrote the stack).
    {
      const hsize_t dims[1] = {50};
      shard::H5Id type(H5Tcopy(H5T_C_S1));
      H5Tset_size(type.get(), H5T_VARIABLE);
      shard::H5Id space(H5Screate_simple(1, dims, nullptr));
      shard::H5Id attr(H5Acreate2(root.id(), "strings", type.get(), space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT));
      std::vector<const char*> values(50, "a string");
      REQUIRE(H5Awrite(attr.get(), type.get(), values.data()) >= 0);
    }
    root.SetInt("int", 5);
    root.SetInt("negative", -1);
    root.SetUint("huge", std::numeric_limits<std::uint64_t>::max());
    root.SetString("text", "x");
    root.SetDouble("half", 0.5);
    const std::vector<std::int64_t> list = {1, 2, 3};
    root.SetInts("list", list);
    root.CreateGroup("group");
    REQUIRE(H5Lcreate_soft("/group", root.id(), "soft", H5P_DEFAULT, H5P_DEFAULT) >= 0);
    // 2^30 rows declared, nothing written: the file stays small.
    (void)shard::H5Matrix::Create(root, "declared", std::int64_t{1} << 30, 19);
    const shard::H5Matrix written = shard::H5Matrix::Create(root, "written", 3, 2);
    const std::vector<double> column = {1.0, 2.0, 3.0};
    written.WriteColumn(0, 0, std::span<const double>(column));
    written.WriteColumn(1, 0, std::span<const double>(column));
  }
  CHECK(fs::file_size(path) < (std::uintmax_t{1} << 20));
  const shard::H5File file = shard::H5File::OpenReadOnly(path);
  const shard::H5Group root = file.Root();
  using boundcheck::InputError;
  CHECK_THROWS_AS(root.GetString("strings"), InputError);
  CHECK_THROWS_AS(root.GetString("int"), InputError);
  CHECK_THROWS_AS(root.GetInt("text"), InputError);
  CHECK_THROWS_AS(root.GetInt("half"), InputError);      // no silent truncation
  CHECK_THROWS_AS(root.GetUint("negative"), InputError);  // no silent clipping
  CHECK_THROWS_AS(root.GetInt("huge"), InputError);
  CHECK_THROWS_AS(root.GetInt("list"), InputError);
  CHECK_THROWS_AS(root.GetInts("list", 2), InputError);
  CHECK_THROWS_AS(root.GetString("missing"), InputError);
  CHECK(root.GetInts("list") == std::vector<std::int64_t>{1, 2, 3});
  CHECK(root.GetDouble("int") == 5.0);
  CHECK(root.GetString("text", 1) == "x");
  CHECK_THROWS_AS(root.GetString("text", 0), InputError);
  CHECK_THROWS_AS(root.OpenGroup("soft"), InputError);  // links are never followed
  CHECK_THROWS_AS(root.LinkNames(), InputError);
  CHECK_THROWS_AS(root.OpenGroup("written"), InputError);  // a dataset is no group
  CHECK_THROWS_AS(shard::H5Matrix::Open(root, "declared"), InputError);
  CHECK_THROWS_AS(shard::H5Matrix::Open(root, "written", shard::H5Matrix::Type::kInt64),
                  InputError);
  const shard::H5Matrix m = shard::H5Matrix::Open(root, "written");
  CHECK(m.rows() == 3);
  CHECK(m.cols() == 2);
  CHECK(m.ReadColumn(1, 0, 3) == std::vector<double>{1.0, 2.0, 3.0});
}

TEST_CASE("OnlyRegularFilesAreOpenedAsShards", "[shard][reading]") {
  TempDir tmp;
  const fs::path fifo = tmp / "fifo.h5";
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THROWS_AS(shard::H5File::OpenReadOnly(fifo.string()), boundcheck::InputError);  // no block
  CHECK_THROWS_AS(shard::H5File::OpenReadOnly(tmp.path().string()), boundcheck::InputError);
  CHECK_THROWS_AS(shard::H5File::OpenReadOnly((tmp / "none.h5").string()), boundcheck::InputError);
  CHECK_THROWS_AS(shard::LoadShardFile("/dev/null"), boundcheck::InputError);
}

TEST_CASE("UntrustedJsonIsLimitedBeforeItIsParsed", "[shard][reading]") {
  using boundcheck::InputError;
  CHECK(boundcheck::ParseUntrustedJson(R"({"a": [1, 2.5, "x"], "b": {"a": 1}})", "t")["b"]["a"] == 1);
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson(R"({"a": 1, "a": 1})", "t"), InputError);
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson(R"({"a": {"b": 1, "b": 2}})", "t"), InputError);
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson(R"({"a": 1e400})", "t"), InputError);
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson(R"({"a": NaN})", "t"), InputError);
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson("[1, 2", "t"), InputError);
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson("[1, 2]", "t", 3), InputError);
  const auto nested = [](int depth) {
    return std::string(static_cast<std::size_t>(depth), '[') +
           std::string(static_cast<std::size_t>(depth), ']');
  };
  CHECK_NOTHROW(boundcheck::ParseUntrustedJson(nested(boundcheck::kMaxJsonDepth), "t"));
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson(nested(boundcheck::kMaxJsonDepth + 1), "t"), InputError);
  CHECK_THROWS_AS(boundcheck::ParseUntrustedJson(nested(50000), "t"), InputError);
  // Brackets inside strings do not count.
  CHECK_NOTHROW(boundcheck::ParseUntrustedJson("[\"" + nested(100) + "\\\"[[\"]", "t"));
}

TEST_CASE("OneRuleForEveryKOfASplit", "[shard][reading]") {
  // 21 parts of 20 trials: refused for every K (21/21 ran while 1/21 was refused).
  for (int k : {1, 11, 21}) {
    INFO(k);
    CHECK_THROWS_AS(shard::RequirePart("simulate", 20, {k, 21}), boundcheck::InputError);
  }
  for (int k = 1; k <= 20; ++k) {
    const auto [a, b] = shard::RequirePart("simulate", 20, {k, 20});
    CHECK(b - a == 1);
  }
  CHECK_THROWS_AS(shard::ParseShard("1/100000"), boundcheck::InputError);
  CHECK(shard::ParseShard("1/65536").n == 65536);
}

TEST_CASE("AStoredCheckResultMustBeOneThatARunWrites", "[shard][reading]") {
  shard::Part p;
  p.key = "lemma:sat-func-bound#0";
  p.kind = shard::PartKind::kWhole;
  p.from = 0;
  p.to = p.total = 1;
  nlohmann::json r = {{"claim", "lemma:sat-func-bound"}, {"verdict", "PASS"}, {"bound", 4.0},
                      {"observed", 4.0}, {"trials", 10}, {"violations", 0},
                      {"interval", {4.0, 4.0}}, {"slack", 1.0},
                      {"violation_trials", nlohmann::json::array()}};
  p.whole = r.dump();
  CHECK(shard::WholeResultOf(p, "t").trials == 10);
  const auto refused = [&](const char* key, const nlohmann::json& value) {
    nlohmann::json bad = r;
    bad[key] = value;
    shard::Part q = p;
    q.whole = bad.dump();
    INFO(key << " = " << value.dump());
    CHECK_THROWS_AS(shard::WholeResultOf(q, "t"), boundcheck::InputError);
  };
  refused("violations", 1000);  // 1000 violations in 10 trials
  refused("violations", -1);
  refused("trials", -5);
  refused("violation_trials", {3});  // more recorded than counted
  refused("claim", "lemma:control-error");
  refused("p_fail", 2.0);
  refused("verdict", 7);
}

}  // namespace
}  // namespace shard_test
