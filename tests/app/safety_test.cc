// Untrusted plant files, report folders and command lines (docs/plant-file.md,
// app/report/output_dir.h): no command runs (a canary file is never
// created), nothing of the user's is deleted, bad input exits 2 with a
// message naming the key or the folder. Runs the built binary as a user
// would, on small plants (each case about a second).
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <sstream>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/report/gnuplot_figure.h"
#include "app/report/gnuplot_text.h"
#include "app/report/output_dir.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "tests/test_support.h"

namespace safety_test {
namespace {

namespace fs = std::filesystem;
using boundcheck::InputError;
using namespace boundcheck::testing;  // tests/test_support.h

Run Boundcheck(const std::string& args, const std::string& env = "") {
  return boundcheck::testing::RunBoundcheck(args, env);
}

// A small plant that the theorem covers; NAME_LINE is its first line.
std::string Plant(const std::string& name_line) {
  return SmallExamplePlant(name_line, "trials = 16\nhorizon = 100\nseed = 3\n");
}

const std::string kFast = " --no-checks --threads 1 ";

// Writes the plant-file text PLANT as p.toml in TMP and returns its path.
std::string WritePlant(const TempDir& tmp, const std::string& plant) {
  WriteFile(tmp / "p.toml", plant);
  return (tmp / "p.toml").string();
}

std::string ShellWord(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// A folder of the user's: a file and a subfolder with a file.
void MakeUserFolder(const fs::path& dir) {
  fs::create_directories(dir / "sub");
  WriteFile(dir / "thesis.tex", "\\documentclass{article}");
  WriteFile(dir / "sub" / "data.csv", "1,2\n");
}

void CheckUserFolderIntact(const fs::path& dir) {
  CHECK(Slurp(dir / "thesis.tex") == "\\documentclass{article}");
  CHECK(Slurp(dir / "sub" / "data.csv") == "1,2\n");
  CHECK(Entries(dir) == std::vector<std::string>{"sub", "thesis.tex"});
}

// ------------------------------------------------------------ no command runs

TEST_CASE("UnsafePlantNamesAreRejectedNamingTheKey", "[safety][name]") {
  TempDir tmp;
  const fs::path canary = tmp / "CANARY";
  const std::vector<std::string> names = {
      "demo`touch " + canary.string() + "`",
      "$(touch " + canary.string() + ")",
      "a'b\"c",
      ".",
      "..",
      ".hidden",
      "",
      "a/b",
      "../escape",
      "x y",
      "tab\there",
      "new\nline",
      "system(\"touch " + canary.string() + "\")",
      "@macro",
      std::string(101, 'a'),
      "caf\xc3\xa9",
  };
  for (const std::string& name : names) {
    INFO("name = " << name);
    WriteFile(tmp / "p.toml", Plant("name = " + boundcheck::TomlString(name)));
    for (const char* command : {"bounds", "certify"}) {
      const Run r = Boundcheck(std::string(command) + " " + (tmp / "p.toml").string() +
                                   (command == std::string("certify") ? kFast : ""),
                               "cd " + ShellWord(tmp.path().string()) + " &&");
      INFO(command << ": " << r.out << r.err);
      CHECK(r.rc == 2);
      CHECK(r.err.find("key 'name' is ") != std::string::npos);
      CHECK(r.err.find("letters, digits, '.', '_' or '-', not starting with '.'") != std::string::npos);
      CHECK(r.err.find('\t') == std::string::npos);  // control characters are not echoed
    }
    CHECK(!fs::exists(canary));
    CHECK(!fs::exists(tmp / "reports"));
  }
  // The longest admissible name and the characters of the safe set pass.
  CHECK(boundcheck::IsSafePlantName(std::string(100, 'a')));
  CHECK(boundcheck::IsSafePlantName("Plant-1_v2.3"));
  CHECK(!boundcheck::IsSafePlantName("-" + std::string(100, 'a')));
}

TEST_CASE("TheDefaultNameFromAHostileFileNameIsMadeSafe", "[safety][name]") {
  CHECK(boundcheck::DefaultPlantName("dir/foo.toml") == "foo");
  CHECK(boundcheck::DefaultPlantName("..toml") == "plant");
  CHECK(boundcheck::DefaultPlantName("...toml") == "plant");
  CHECK(boundcheck::DefaultPlantName("a`touch x`.toml") == "a_touch_x_");
  CHECK(boundcheck::DefaultPlantName(".hidden.toml") == "hidden");
  CHECK(boundcheck::DefaultPlantName(std::string(300, 'b') + ".toml") == std::string(100, 'b'));

  TempDir tmp;
  const fs::path canary = tmp / "CANARY";
  const fs::path plant = tmp / "x`touch CANARY`.toml";  // run in tmp
  WriteFile(plant, Plant("# no name: the file stem is used"));
  fs::create_directories(tmp / "reports" / "keep");
  WriteFile(tmp / "reports" / "keep" / "notes.txt", "mine");
  const Run r = Boundcheck("certify " + ShellWord(plant.string()) + kFast,
                           "cd " + ShellWord(tmp.path().string()) + " &&");
  INFO(r.out << r.err);
  CHECK((r.rc == 0 || r.rc == 4));
  CHECK(!fs::exists(canary));
  CHECK(Slurp(tmp / "reports" / "keep" / "notes.txt") == "mine");
  // One new report folder, a child of reports/ with a safe name.
  const std::vector<std::string> entries = Entries(tmp / "reports");
  REQUIRE(entries.size() == 2);
  for (const std::string& e : entries) CHECK(boundcheck::IsSafePlantName(e));
}

TEST_CASE("GnuplotTextIsOneInertSingleQuotedString", "[safety][gnuplot]") {
  using boundcheck::report::GnuplotString;
  CHECK(GnuplotString("plain |X_t|") == "'plain |X_t|'");
  CHECK(GnuplotString("it's") == "'it''s'");
  CHECK(GnuplotString("a`b`") == "'a''b'''");
  CHECK(GnuplotString("line\nbreak\r\x1b[2J") == "'line break  [2J'");
  CHECK(boundcheck::report::GnuplotCommentText("a\nb") == "a b");

  // Titles, labels and key entries that would run a command if they reached
  // gnuplot unquoted or double-quoted: the canary must not appear.
  TempDir tmp;
  const fs::path canary = tmp / "CANARY";
  const std::string touch = "touch " + canary.string();
  boundcheck::report::Figure f;
  f.title = "t`" + touch + "`";
  f.xlabel = "\"; system(\"" + touch + "\"); \"";
  f.ylabel = "y'\nsystem('" + touch + "')\n'";
  f.series.push_back({"s`" + touch + "` @x \\\" ' ", {1, 2, 3}, {1, 4, 9}});
  f.series.push_back({"second\n!" + touch, {1, 2}, {2, 3}});
  const boundcheck::report::FigureResult r = boundcheck::report::DrawSvg(f, (tmp / "fig.svg").string());
  INFO(r.error);
  CHECK(r.ok);
  CHECK(!fs::exists(canary));
  const std::string gp = Slurp(tmp / "fig.gp");
  CHECK(gp.find('`') == std::string::npos);
  // Every line of the script is a gnuplot command we wrote (no line injected).
  std::istringstream lines(gp);
  std::string line;
  while (std::getline(lines, line)) {
    INFO(line);
    CHECK((line.empty() || line.rfind("set ", 0) == 0 || line.rfind("# ", 0) == 0 ||
           line.rfind("plot ", 0) == 0 || line.rfind("     '", 0) == 0));
  }
}

// ------------------------------------------------------- nothing is deleted

TEST_CASE("OutIntoAUserFolderIsRefusedBeforeAnyWork", "[safety][out]") {
  TempDir tmp;
  WriteFile(tmp / "p.toml", Plant("name = \"p\""));
  const fs::path user = tmp / "thesis";
  MakeUserFolder(user);
  const Run r = Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " + user.string());
  INFO(r.out << r.err);
  CHECK(r.rc == 2);
  CHECK(r.err.find("output folder '" + user.string() + "' cannot be written") != std::string::npos);
  CHECK(r.err.find("it is not empty and not a report folder that boundcheck made") !=
        std::string::npos);
  CHECK(r.out.empty());
  CheckUserFolderIntact(user);
  CHECK(Entries(tmp.path()) == std::vector<std::string>{"p.toml", "thesis"});  // no debris

  // A report folder into which the user put a file of their own is theirs again.
  const fs::path rep = tmp / "rep";
  REQUIRE(Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " + rep.string()).rc == 0);
  CHECK(fs::is_regular_file(rep / boundcheck::report::kReportMarker));
  REQUIRE(Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " + rep.string()).rc == 0);
  WriteFile(rep / "my-notes.txt", "keep me");
  const Run again = Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " + rep.string());
  CHECK(again.rc == 2);
  CHECK(again.err.find("it holds 'my-notes.txt', which boundcheck did not write there") != std::string::npos);
  CHECK(Slurp(rep / "my-notes.txt") == "keep me");

  // The same for summary --out.
  const Run s = Boundcheck("summary --out " + user.string() + " --figure 'f|F|" + (tmp / "p").string() + "'");
  CHECK(s.rc == 2);
  CHECK(s.err.find("output folder '" + user.string() + "' cannot be written") != std::string::npos);
  CheckUserFolderIntact(user);
}

TEST_CASE("OutputLocationsThatCannotBeWrittenAreRefusedNamingWhy", "[safety][out]") {
  TempDir tmp;
  WriteFile(tmp / "p.toml", Plant("name = \"p\""));
  WriteFile(tmp / "file", "x");
  fs::create_symlink(tmp / "nowhere", tmp / "dangling");
  fs::create_symlink(tmp / "loop2", tmp / "loop1");
  fs::create_symlink(tmp / "loop1", tmp / "loop2");
  fs::create_symlink(tmp / "file", tmp / "link-to-file");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {(tmp / "file").string(), "it exists and is not a folder"},
      {(tmp / "file" / "below").string(), "is not a writable folder"},
      {(tmp / "dangling").string(), "which does not exist"},
      {(tmp / "dangling" / "below").string(), "is a dangling symbolic link"},
      {(tmp / "loop1").string(), "cannot be resolved"},
      {(tmp / "link-to-file").string(), "it exists and is not a folder"},
      {"/", "it is the root folder"},
      {".", "it holds the current folder"},
  };
  for (const auto& [out, why] : cases) {
    INFO("--out " << out);
    const Run r = Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " + out,
                             "cd " + ShellWord(tmp.path().string()) + " &&");
    INFO(r.out << r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find(why) != std::string::npos);
  }
  if (geteuid() != 0) {  // root may write anywhere
    fs::create_directories(tmp / "ro");
    fs::permissions(tmp / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    const Run r = Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " +
                             (tmp / "ro" / "out").string());
    CHECK(r.rc == 2);
    CHECK(r.err.find("is not a writable folder") != std::string::npos);
    fs::permissions(tmp / "ro", fs::perms::owner_all);
  }
  CHECK(Entries(tmp.path()) == std::vector<std::string>{"dangling", "file", "link-to-file", "loop1",
                                                         "loop2", "p.toml"});
}

TEST_CASE("ASymlinkedOutIsWrittenThroughAndStaysALink", "[safety][out]") {
  TempDir tmp;
  WriteFile(tmp / "p.toml", Plant("name = \"p\""));
  fs::create_directories(tmp / "real");
  fs::create_symlink(tmp / "real", tmp / "link");
  for (int run = 0; run < 2; ++run) {  // empty folder, then our own report
    const Run r = Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " +
                             (tmp / "link").string());
    INFO(r.out << r.err);
    CHECK(r.rc == 0);
    CHECK(fs::is_symlink(tmp / "link"));
    CHECK(fs::read_symlink(tmp / "link") == tmp / "real");
    CHECK(fs::is_regular_file(tmp / "real" / "report.md"));
  }
  // A link to a folder of the user's is refused like the folder.
  MakeUserFolder(tmp / "user");
  fs::create_symlink(tmp / "user", tmp / "userlink");
  const Run r = Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " +
                           (tmp / "userlink").string());
  CHECK(r.rc == 2);
  CheckUserFolderIntact(tmp / "user");
  CHECK(fs::is_symlink(tmp / "userlink"));
}

TEST_CASE("StaleStagingFoldersOfDeadRunsAreSweptOthersKept", "[safety][out]") {
  TempDir tmp;
  namespace report = boundcheck::report;
  // A process that is gone: a child that has exited and been reaped.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  REQUIRE(child > 0);
  waitpid(child, nullptr, 0);
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  const auto staging = [&](const std::string& name, long pid, const std::string& start) {
    fs::create_directories(tmp / name);
    WriteFile(tmp / name / "report.md", "half");
    WriteFile(tmp / name / report::kStagingMarker,
              "boundcheck staging folder\npid " + std::to_string(pid) + "\nstart " + start +
                  "\nhost " + host + "\n");
  };
  staging(".rep.tmp-0000dead", child, "1");
  staging(".other.tmp-00000bad", child, "1");
  staging(".rep.tmp-0000a11e", getpid(), "0");  // our id, another start time: the id was reused
  {
    report::StagedDirectory live(tmp / "live");  // a run in progress (this process)
    const fs::path live_staging = live.path();
    fs::create_directories(tmp / ".rep.tmp-0000beef");  // no marker: not ours, kept
    fs::create_directories(tmp / "user.tmp-00000000");
    report::StagedDirectory next(tmp / "rep");  // the next run sweeps
    CHECK(!fs::exists(tmp / ".rep.tmp-0000dead"));
    CHECK(!fs::exists(tmp / ".other.tmp-00000bad"));
    CHECK(!fs::exists(tmp / ".rep.tmp-0000a11e"));
    CHECK(fs::exists(live_staging));
    CHECK(fs::exists(tmp / ".rep.tmp-0000beef"));
    CHECK(fs::exists(tmp / "user.tmp-00000000"));
    next.Commit();
  }
  CHECK(fs::is_regular_file(tmp / "rep" / report::kReportMarker));
  CHECK(!fs::exists(tmp / "rep" / report::kStagingMarker));

  // Interrupted between moving the old report aside and the new one in: the
  // old report is put back.
  fs::rename(tmp / "rep", tmp / ".rep.old-0000cafe");
  WriteFile(tmp / ".rep.old-0000cafe" / report::kStagingMarker,
            "boundcheck staging folder\npid " + std::to_string(child) + "\nstart 1\nhost " + host + "\n");
  CHECK(report::SweepStaleStaging(tmp.path()) == 0);
  CHECK(fs::is_regular_file(tmp / "rep" / report::kReportMarker));
  CHECK(!fs::exists(tmp / ".rep.old-0000cafe"));
}

// -------------------------------------------- summary over a foreign report

TEST_CASE("SummaryOverAHostileReportFolderRunsNothingAndNamesTheKey", "[safety][summary]") {
  TempDir tmp;
  WriteFile(tmp / "p.toml", Plant("name = \"p\""));
  REQUIRE(Boundcheck("certify " + (tmp / "p.toml").string() + kFast + " --out " + (tmp / "good").string()).rc == 0);
  const nlohmann::json good = nlohmann::json::parse(Slurp(tmp / "good" / "results.json"));
  const fs::path canary = tmp / "CANARY";
  const std::string touch = "touch " + canary.string();
  struct Case {
    std::string key;
    std::function<void(nlohmann::json&)> edit;
  };
  const std::vector<Case> cases = {
      {"plant.name", [&](auto& j) { j["plant"]["name"] = "x`" + touch + "`"; }},
      {"plant.name", [&](auto& j) { j["plant"]["name"] = "x\nsystem('" + touch + "')"; }},
      {"plant.name", [&](auto& j) { j["plant"]["name"] = 3; }},
      {"plant.name", [&](auto& j) { j["plant"].erase("name"); }},
      {"settings.mode", [&](auto& j) { j["settings"]["mode"] = "`" + touch + "`"; }},
      {"simulation.mode", [&](auto& j) { j["simulation"]["mode"] = "x"; }},
      {"bounds.assumptions[0].id", [&](auto& j) { j["bounds"]["assumptions"][0]["id"] = "a|b"; }},
      {"bounds.assumptions[1].holds", [&](auto& j) { j["bounds"]["assumptions"][1]["holds"] = "yes"; }},
      {"simulation.state_norm.median", [&](auto& j) { j["simulation"]["state_norm"]["median"] = nlohmann::json::array(); }},
      {"simulation.state_norm.p90", [&](auto& j) { j["simulation"]["state_norm"]["p90"].push_back(1); }},
      {"simulation.state_norm.t[0]", [&](auto& j) { j["simulation"]["state_norm"]["t"][0] = "0"; }},
      {"plant.D", [&](auto& j) { j["plant"]["D"] = nullptr; }},
      {"plant.Sigma_W", [&](auto& j) { j["plant"]["Sigma_W"] = 1; }},
      {"bounds.quantities.M_Vbar", [&](auto& j) { j["bounds"]["quantities"].erase("M_Vbar"); }},
      {"status", [&](auto& j) { j.erase("status"); }},
  };
  for (const Case& c : cases) {
    INFO(c.key);
    fs::remove_all(tmp / "bad");
    fs::create_directories(tmp / "bad");
    nlohmann::json j = good;
    c.edit(j);
    WriteFile(tmp / "bad" / "results.json", j.dump(1));
    const Run r = Boundcheck("summary --out " + (tmp / "sum").string() + " --figure 'f|F|" +
                             (tmp / "good").string() + "," + (tmp / "bad").string() + "'");
    INFO(r.out << r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find("results.json: key '" + c.key + "' is ") != std::string::npos);
    CHECK(!fs::exists(canary));
    CHECK(!fs::exists(tmp / "sum"));
  }
  // A figure name or title that would reach the script.
  const Run bad_name = Boundcheck("summary --out " + (tmp / "sum").string() + " --figure " +
                                  ShellWord("f`" + touch + "`|F|" + (tmp / "good").string()));
  CHECK(bad_name.rc == 2);
  CHECK(bad_name.err.find("--figure: NAME") != std::string::npos);
  const Run title = Boundcheck("summary --out " + (tmp / "sum").string() + " --figure " +
                               ShellWord("f|T`" + touch + "`|" + (tmp / "good").string()));
  INFO(title.out << title.err);
  CHECK(title.rc == 0);
  CHECK(!fs::exists(canary));
}

// -------------------------------------------------- failure is not success

TEST_CASE("ANonFiniteSimulationExitsThreeNamingTrialTimeAndReplay", "[safety][nonfinite]") {
  TempDir tmp;
  // An unstable uncontrolled plant: |X_t| overflows to inf after ~800 steps.
  const std::string p =
      WritePlant(tmp, Replaced(Plant("name = \"blowup\""), "[[0.5657, 0.5657], [-0.5657, 0.5657]]",
                               "[[1.5, 0.5657], [-0.5657, 1.5]]"));
  for (const std::string& command :
       {"simulate " + p + " --uncontrolled --horizon 3000", "simulate " + p + " --uncontrolled --horizon 3000 --json",
        "certify " + p + " --uncontrolled --horizon 3000 --out " + (tmp / "rep").string()}) {
    INFO(command);
    const Run r = Boundcheck(command);
    INFO(r.out << r.err);
    CHECK(r.rc == 3);
    CHECK(r.err.find(p + ": the simulation is not finite: ") != std::string::npos);
    CHECK(r.err.find(" of trial 0 is inf at t = ") != std::string::npos);
    CHECK(r.err.find("boundcheck simulate " + p + " --replay 0 --trajectory trial-0.csv --horizon 3000 "
                     "--uncontrolled") != std::string::npos);
    CHECK(r.out.find("CERTIFIED") == std::string::npos);
    CHECK(r.out.find("nan") == std::string::npos);
    CHECK(!fs::exists(tmp / "rep"));
  }
  // The replay command it names works and shows the trajectory going non-finite.
  const Run replay = Boundcheck("simulate " + p + " --replay 0 --trajectory " + (tmp / "t.csv").string() +
                                " --horizon 3000 --uncontrolled");
  CHECK(replay.rc == 0);
  CHECK(Slurp(tmp / "t.csv").find("nan") != std::string::npos);
}

// ------------------------------------------------------------ command line

TEST_CASE("OutOfRangeAndContradictoryOptionsExitTwoWithTheReason", "[safety][cli]") {
  TempDir tmp;
  const std::string p = WritePlant(tmp, Plant("name = \"p\""));
  const std::string out = " --out " + (tmp / "rep").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"simulate " + p + " --seed -1", "--seed: '-1' is not an integer in [0, 2^64 - 1]"},
      {"simulate " + p + " --seed 18446744073709551616", "--seed: '18446744073709551616' is not"},
      {"simulate " + p + " --seed 99999999999999999999", "--seed: '99999999999999999999' is not"},
      {"simulate " + p + " --seed 0x10", "--seed: '0x10' is not"},
      {"simulate " + p + " --seed 1e3", "--seed: '1e3' is not"},
      {"certify " + p + out + " --seed -5", "--seed: '-5' is not"},
      {"check " + p + " --seed +3", "--seed: '+3' is not"},
      {"simulate " + p + " --trials 0", "--trials: '0' is not an integer in [1, 2^63 - 1]"},
      {"simulate " + p + " --trials 99999999999999999999", "--trials: '99999999999999999999' is not"},
      {"simulate " + p + " --horizon -4", "--horizon: '-4' is not"},
      {"simulate " + p + " --threads -1", "--threads: '-1' is not an integer in [0, 1024]"},
      {"simulate " + p + " --threads 4294967297", "--threads: '4294967297' is not"},
      {"certify " + p + out + " --trials 1e12", "--trials: '1e12' is not"},
      {"simulate " + p + " --replay -1", "--replay: '-1' is not"},
      {"certify " + p + out + " --uncontrolled --claims lemma:sat-func-bound",
       "--uncontrolled and --claims exclude each other"},
      {"certify " + p + out + " --uncontrolled --perturb lemma:sat-func-bound=0.5",
       "--uncontrolled and --perturb exclude each other"},
      {"certify " + p + out + " --no-checks --claims lemma:sat-func-bound",
       "--no-checks and --claims exclude each other (--no-checks runs no check)"},
      {"certify " + p + out + " --no-checks --perturb lemma:sat-func-bound=0.5",
       "--no-checks and --perturb exclude each other"},
      {"simulate " + p + " --trajectory " + (tmp / "t.csv").string(), "--trajectory is given without --replay"},
      {"simulate " + p + " --example plant1", "--example and a plant file exclude each other"},
      {"simulate " + p + " --replay 0 --trials-from 2", "--replay and --trials-from/--trials-to exclude"},
  };
  for (const auto& [args, expect] : cases) {
    INFO(args);
    const Run r = Boundcheck(args);
    INFO(r.out << r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find(expect) != std::string::npos);
    CHECK(!fs::exists(tmp / "rep"));
    CHECK(!fs::exists(tmp / "t.csv"));
  }
  // The edges of the ranges pass.
  CHECK(Boundcheck("simulate " + p + " --seed 18446744073709551615 --trials 1 --horizon 5").rc == 0);
  CHECK(Boundcheck("simulate " + p + " --seed 0 --trials 1 --horizon 1").rc == 0);
}

TEST_CASE("TooMuchMemoryIsRefusedUpFrontNamingTheKey", "[safety][limits]") {
  TempDir tmp;
  const std::string p =
      WritePlant(tmp, Replaced(Plant("name = \"p\""), "trials = 16", "trials = 1000000000000"));
  for (const std::string& command : {"simulate " + p, "certify " + p + " --no-checks --out " + (tmp / "rep").string()}) {
    const Run r = Boundcheck(command);
    INFO(command << ": " << r.out << r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find(p + ": key 'simulation.trials' is 1000000000000, but must be at most ") != std::string::npos);
    CHECK(r.err.find(" trials need ") != std::string::npos);
  }
  const Run r = Boundcheck("simulate " + (tmp / "p.toml").string() + " --trials 999999999999");
  CHECK(r.rc == 2);
  CHECK(r.err.find("--trials is 999999999999, but must be at most ") != std::string::npos);
  CHECK(!fs::exists(tmp / "rep"));
}

TEST_CASE("APlantFileThatIsADeviceOrAPipeIsRefusedNotReadForever", "[safety][limits]") {
  TempDir tmp;
  REQUIRE(mkfifo((tmp / "fifo.toml").c_str(), 0600) == 0);
  for (const std::string& path : {std::string("/dev/zero"), (tmp / "fifo.toml").string()}) {
    const Run r = Boundcheck("bounds " + path);
    INFO(r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find(path + ": cannot read the plant file: it is not a regular file") != std::string::npos);
  }
}

TEST_CASE("BoundsShowsWhichPartRunsOffATerminalAndNothingOnStdout", "[safety][limits][progress]") {
  TempDir tmp;
  const std::string p = WritePlant(tmp, Plant("name = \"p\""));
  const Run quiet = Boundcheck("bounds " + p + " --json", "BOUNDCHECK_PROGRESS=off");
  const Run shown = Boundcheck("bounds " + p + " --json", "BOUNDCHECK_PROGRESS_SECONDS=0");
  INFO(shown.err);
  REQUIRE(quiet.rc == 0);
  REQUIRE(shown.rc == 0);
  CHECK(quiet.err.empty());
  // One plain line per part, in order, on stderr only; stdout is the same.
  std::size_t at = 0;
  for (int part = 1; part <= 6; ++part) {
    const std::size_t next = shown.err.find(fmt::format("boundcheck bounds: part {} of 6: ", part), at);
    CHECK(next != std::string::npos);
    if (next != std::string::npos) at = next;
  }
  CHECK(shown.err.find("part 3 of 6: noise constants") != std::string::npos);
  CHECK(shown.err.find('\r') == std::string::npos);
  CHECK(quiet.out == shown.out);
}

// Representable values far from the unit scale: the BMSB certificate finding nothing
// usable is a result (assump:bmsb not certified, exit 4 for certify), and what the
// bounds cannot compute is exit 3 naming the file and the keys involved.
TEST_CASE("HopelessScalesAreAResultOrNameTheKeysNeverAnInternalMessage", "[safety][ranges]") {
  TempDir tmp;
  const std::string p = std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example-certified.toml";
  {
    const Run r = Boundcheck("bounds " + p + " --json --set controller.u_max=2.48e6");
    INFO(r.err);
    REQUIRE(r.rc == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    bool seen = false;
    for (const auto& a : j["assumptions"]) {
      if (a["id"] != "assump:bmsb") continue;
      seen = true;
      CHECK(a["holds"] == false);
      CHECK(a["detail"].get<std::string>().find("NOT certified") != std::string::npos);
    }
    CHECK(seen);
    const Run c = Boundcheck("certify " + p + " --set controller.u_max=2.48e6 --no-checks --trials 8 "
                             "--horizon 50 --out " + (tmp / "rep").string());
    INFO(c.err);
    CHECK(c.rc == 4);
  }
  // Handled: the extreme scales of B that once failed inside the M_V̄ cube
  // quadrature (a peak narrower than its nodes) or q_4 (N^2 overflowing) now
  // compute, and M_V̄ grows with B as ln E e^{|R V|} must (about C |R_*| each).
  double previous_M_Vbar = 0.0;
  for (const char* b : {"1e-99", "1e4", "1e8", "1e12"}) {
    const Run r = Boundcheck("bounds " + p + " --json --set 'plant.B=[[" + std::string(b) +
                             "],[0]]'");
    INFO(b << ": " << r.err);
    REQUIRE(r.rc == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    const double M_Vbar = j["quantities"]["M_Vbar"].get<double>();
    CHECK(std::isfinite(M_Vbar));
    CHECK(M_Vbar > previous_M_Vbar);
    previous_M_Vbar = M_Vbar;
  }
  // Refused by the reader (exit 2, the key named): a cube peak narrower than
  // the spacing of doubles next to its vertex (B = 1e15, which failed inside
  // the quadrature), and a 2-input plant whose RQMC points could not resolve
  // the peak (B = 1e6 I, which once came out as ln E = -inf and an internal
  // message naming no key).
  for (const std::string& set : {std::string("plant.B=[[1e15],[0]]"),
                                std::string("plant.B=[[1e6,0],[0,1e6]]' --set "
                                            "'controller.B0=[[1,0],[0,1]]")}) {
    const Run r = Boundcheck("bounds " + p + " --set '" + set + "'");
    INFO(set << ": " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find(p + ": key 'controller.excitation' is 0.4, but must be at most") !=
          std::string::npos);
    CHECK(r.err.find("docs/plant-file.md") != std::string::npos);
  }
}

}  // namespace
}  // namespace safety_test
