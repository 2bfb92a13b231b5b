// `boundcheck certify`: exit codes, bad input (exit 2, a message, nothing
// written), an existing report never half-overwritten, figures rendered,
// deterministic report text. Runs the real binary on small plants
// (tens of trials, short horizons, a tiny check budget): each case takes
// about a second.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/report/report_writer.h"
#include "tests/test_support.h"

namespace certify_test {
namespace {

namespace fs = std::filesystem;

using namespace boundcheck::testing;  // tests/test_support.h
// Runs `boundcheck certify ARGS` (with an optional environment prefix).
Run Certify(const std::string& args, const std::string& env = "") {
  return boundcheck::testing::RunBoundcheck("certify " + args, env);
}

// `certify` of the paper's plant 1 (reports/plants/paper-plant-1.toml, outside the
// theorem) with OPTIONS into a temporary folder: exit code 4, and the report it
// writes all the same.
struct PaperPlantOneReport {
  explicit PaperPlantOneReport(const std::string& options)
      : run(Certify(boundcheck::testing::CommittedPlant("paper-plant-1.toml") + " " + options +
                    " --out " + out.string())) {
    INFO(run.out << run.err);
    REQUIRE(run.rc == 4);
    md = Slurp(out / "report.md");
    results = nlohmann::json::parse(Slurp(out / "results.json"));
  }
  TempDir tmp;
  const fs::path out = tmp / "report";
  const Run run;
  std::string md;          // report.md
  nlohmann::json results;  // results.json
};

// The certifiable example plant (reports/plants/example.toml) with a small simulation.
const std::string kPlant =
    SmallExamplePlant(R"(name = "small")", "trials = 32\nhorizon = 200\nseed = 3\n");

// One cheap deterministic check (the others of the registry may be slow or
// land later); its negative control is a factor 0.5 (docs/checker.md).
const std::string kCheap = " --claims lemma:sat-func-bound --scale 0.02 ";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// Every entry of `folder`'s parent whose name starts with "." + name: staging
// folders left behind.
std::vector<std::string> Leftovers(const fs::path& folder) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(folder.parent_path())) {
    const std::string n = e.path().filename().string();
    if (n.rfind("." + folder.filename().string() + ".", 0) == 0) out.push_back(n);
  }
  return out;
}

nlohmann::json WithoutRun(nlohmann::json j) {
  j.erase("run");
  return j;
}

TEST_CASE("CertifiesTheExamplePlantWithExitCodeZero", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const fs::path out = tmp / "report";
  const Run r = Certify((tmp / "small.toml").string() + " --out " + out.string() + kCheap,
                        "BOUNDCHECK_PROGRESS=off");
  INFO(r.out << r.err);
  REQUIRE(r.rc == 0);
  CHECK(r.err.empty());  // nothing on stderr with the progress off
  CHECK(r.out.find("CERTIFIED") == 0);
  for (const char* f : {"report.md", "results.json", "plant.toml", "fig-subsampled-state.svg",
                        "fig-estimation-error.svg", "fig-state-norm.svg", "fig-state-norm.dat",
                        "fig-state-norm.gp"}) {
    INFO(f);
    CHECK(fs::is_regular_file(out / f));
  }
  CHECK(Slurp(out / "plant.toml") == kPlant);  // the plant file as used, byte for byte
  const std::string md = Slurp(out / "report.md");
  CHECK(md.find("**CERTIFIED") != std::string::npos);
  CHECK(md.find("| Lemma 9 (lemma:sat-func-bound) | deterministic | PASS |") != std::string::npos);
  CHECK(md.find("Assumption 4 (assump:large-sat-level) holds with margin 0.196208") !=
        std::string::npos);
  const auto j = nlohmann::json::parse(Slurp(out / "results.json"));
  CHECK(j["status"]["exit_code"] == 0);
  CHECK(j["status"]["theorem_applies"] == true);
  CHECK(j["simulation"]["trials"] == 32);
  CHECK(j["checks"]["checks"].size() == 1);
  CHECK(j["bounds"]["quantities"]["T0"] == 2150822);  // docs: T0 ~ 2.15e6 for example.toml
  CHECK(!j["theorem_bound_curve"].is_null());
  CHECK(Leftovers(out).empty());
}

TEST_CASE("AReportSaysWhenTheCertifiedFastPathFellBackOften", "[certify][cli]") {
  // |x0| = 1e6: the fast estimate's certificate fails at (almost) every block start, so the
  // run is slow for a reason the report names, with the counts in results.json.
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const auto certify = [&](const std::string& name, const std::string& set) {
    const fs::path out = tmp / name;
    const Run r = Certify((tmp / "small.toml").string() + " --out " + out.string() + " --no-checks" + set,
                          "BOUNDCHECK_PROGRESS=off");
    INFO(r.out << r.err);
    REQUIRE((r.rc == 0 || r.rc == 4));
    return std::make_pair(Slurp(out / "report.md"), nlohmann::json::parse(Slurp(out / "results.json")));
  };
  const auto [large_md, large] = certify("large", " --set 'plant.x0=[1e6, 0.0]'");
  const nlohmann::json& s = large.at("simulation");
  CHECK(s.at("learning_block_starts") == 32 * 99);  // 32 trials, tau = 1..99 at horizon 200
  const std::int64_t fallbacks = s.at("fallback_solves");
  CHECK(fallbacks >= 32 * 99 / 100);
  CHECK(large_md.find(fmt::format("- the certified fast estimate and gain fell back to the exact routines at {} of "
                                  "3168 learning block starts (",
                                  fallbacks)) != std::string::npos);
  const auto [plain_md, plain] = certify("plain", "");
  CHECK(plain.at("simulation").at("learning_block_starts") == 32 * 99);
  CHECK(plain.at("simulation").at("fallback_solves").get<std::int64_t>() < 32 * 99 / 100);
  CHECK(plain_md.find("fell back") == std::string::npos);
}

TEST_CASE("AFailingCheckGivesExitCodeOne", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const fs::path out = tmp / "report";
  const Run r = Certify((tmp / "small.toml").string() + " --out " + out.string() + kCheap +
                        " --perturb lemma:sat-func-bound=0.5");
  INFO(r.out << r.err);
  REQUIRE(r.rc == 1);
  CHECK(r.out.find("CHECK FAILED") == 0);
  const std::string md = Slurp(out / "report.md");
  CHECK(md.find("| **FAIL** |") != std::string::npos);
  CHECK(md.find("(×0.5)") != std::string::npos);
  CHECK(Slurp(out / "checks.md").find("violating point") != std::string::npos);
}

// issue 14: the verdict is about the plant. A check of the paper's printed
// constants that FAILs (here made to, by a negative control) is a paper
// finding: shown apart, marked FINDING, and the exit code stays that of the
// corrected claims.
TEST_CASE("APaperFindingIsShownApartAndNeverChangesTheExitCode", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const fs::path base = tmp / "base", out = tmp / "report";
  const Run plain = Certify((tmp / "small.toml").string() + " --out " + base.string() + kCheap);
  const Run r = Certify((tmp / "small.toml").string() + " --out " + out.string() +
                        " --claims lemma:sat-func-bound,lemma:bound-time-stable/printed --scale 0.02"
                        " --perturb lemma:bound-time-stable/printed=1e-30");
  INFO(r.out << r.err);
  REQUIRE(r.rc == plain.rc);
  CHECK(r.rc != 1);
  const std::string md = Slurp(out / "report.md");
  CHECK(md.find("| **FAIL** (FINDING) |") != std::string::npos);
  CHECK(md.find("## 7. Paper findings") != std::string::npos);
  CHECK(md.find("FAILs on this plant: the erratum is confirmed here") != std::string::npos);
  CHECK(r.out.find("paper findings, which do not decide the verdict: 1 of 1") != std::string::npos);
  // The summary opens the report, within its first 40 lines.
  std::istringstream lines(md);
  std::string line;
  int at = 0;
  for (int i = 1; std::getline(lines, line) && i <= 40; ++i) {
    if (line == "## Summary") at = i;
  }
  CHECK(at > 0);
  const nlohmann::json j = nlohmann::json::parse(Slurp(out / "results.json"));
  CHECK(j.at("status").at("paper_findings").at(0).at("verdict") == "FAIL");
  // `check` lists it marked FINDING; its exit code follows the corrected claims.
  const Run c = boundcheck::testing::RunBoundcheck(
      "check " + (tmp / "small.toml").string() +
      " --claims lemma:bound-time-stable/printed --scale 0.02"
      " --perturb lemma:bound-time-stable/printed=1e-30");
  INFO(c.out << c.err);
  CHECK(c.rc == 0);
  CHECK(c.out.find("FAIL FINDING") != std::string::npos);
}

TEST_CASE("APlantOutsideTheTheoremGivesExitCodeFourAndAReportSayingWhy", "[certify][cli][assump:large-sat-level]") {
  PaperPlantOneReport p1("--trials 20 --horizon 100 --no-checks");
  INFO(p1.run.out << p1.run.err);
  CHECK(p1.run.out.find("NOT CERTIFIED: the theorem does not apply to this plant: "
                        "assump:large-sat-level fails (margin -2.26898)") == 0);
  CHECK(p1.md.find("**does not apply**") != std::string::npos);
  // What would satisfy it: the smallest u_max with C fixed (bounds::Quantities::min_u_max_fixed_C).
  CHECK(p1.md.find("With C = 0.4 fixed it holds for u_max > 5.19252 (this plant: u_max = 1)") !=
        std::string::npos);
  CHECK(p1.md.find("The bound is undefined for this plant") != std::string::npos);
  CHECK(p1.results["status"]["failing_assumptions"] ==
        nlohmann::json::array({"assump:large-sat-level"}));
  CHECK(p1.results["theorem_bound_curve"].is_null());
}

TEST_CASE("UncontrolledRunSkipsChecksAndTheBoundFiguresButSaysSo", "[certify][cli]") {
  PaperPlantOneReport p1("--trials 20 --horizon 300 --uncontrolled");
  INFO(p1.run.out << p1.run.err);
  CHECK(p1.md.find("No checks were run: --uncontrolled") != std::string::npos);
  CHECK(p1.md.find("Figure `fig-subsampled-state.svg` not drawn: an uncontrolled run (U_t = 0): "
                   "the bound is about Algorithm 1.") != std::string::npos);
  CHECK(p1.run.out.find("figure fig-estimation-error not drawn: ") != std::string::npos);
  CHECK(fs::is_regular_file(p1.out / "fig-state-norm.svg"));
  CHECK(p1.results["settings"]["mode"] == "uncontrolled");
  CHECK(p1.results["simulation"]["max_control_norm"] == 0.0);  // U_t = 0
  // An uncontrolled random walk with a rotation grows: median |X_T| far above |x0|.
  CHECK(p1.results["simulation"]["state_norm"]["median"].back().get<double>() > 5.0);
}

struct BadInput {
  const char* what;
  std::string plant;      // plant file text
  const char* expect;     // a part of the message
};

TEST_CASE("BadInputExitsTwoWithAMessageAndWritesNothing", "[certify][cli]") {
  const std::vector<BadInput> cases = {
      {"malformed TOML", Replace(kPlant, "[plant]", "[plant"), "malformed TOML"},
      {"wrong shape", Replace(kPlant, "B  = [[0.5], [0.0]]", "B  = [[0.5], [0.0], [1.0]]"), "plant.B"},
      {"NaN", Replace(kPlant, "u_max = 2.48", "u_max = nan"), "controller.u_max"},
      {"inf", Replace(kPlant, "x0 = [1.0, 1.0]", "x0 = [1.0, inf]"), "plant.x0"},
      {"covariance not positive definite",
       Replace(kPlant, "covariance = [[0.01, 0.0], [0.0, 0.01]]", "covariance = [[0.01, 0.0], [0.0, -0.01]]"),
       "disturbance.covariance"},
      {"covariance not symmetric",
       Replace(kPlant, "covariance = [[0.01, 0.0], [0.0, 0.01]]", "covariance = [[0.01, 0.005], [0.0, 0.01]]"),
       "disturbance.covariance"},
      {"C >= u_max", Replace(kPlant, "excitation = 0.4", "excitation = 2.48"), "controller.excitation"},
      {"delta = 1", Replace(kPlant, "delta = 0.05", "delta = 1.0"), "bound.delta"},
      {"p = 0", Replace(kPlant, "p = 0.05", "p = 0.0"), "bmsb.p"},
      {"kappa = 0", Replace(kPlant, "kappa = 2", "kappa = 0"), "controller.kappa"},
      {"unknown law", Replace(kPlant, "law = \"gaussian\"", "law = \"cauchy\""), "disturbance.law"},
      {"mistyped key", Replace(kPlant, "u_max = 2.48", "u_mx = 2.48"), "did you mean"},
      {"missing section", Replace(kPlant, "[bound]\ndelta = 0.05\nepsilon = 5.98e-5\n", ""), "bound"},
      {"empty file", "", "empty"},
      // Found only while computing the bounds (epsilon above epsilon_max):
      // still nothing written.
      {"epsilon too large", Replace(kPlant, "epsilon = 5.98e-5", "epsilon = 0.5"), "bound.epsilon"},
  };
  for (const BadInput& c : cases) {
    DYNAMIC_SECTION(c.what) {
      TempDir tmp;
      WriteFile(tmp / "bad.toml", c.plant);
      const fs::path out = tmp / "nested" / "report";
      const Run r = Certify((tmp / "bad.toml").string() + " --out " + out.string() + kCheap);
      INFO(r.out << r.err);
      CHECK(r.rc == 2);
      CHECK(r.err.find("boundcheck: error: ") == 0);
      CHECK(r.err.find(c.expect) != std::string::npos);
      CHECK(r.out.empty());
      CHECK(!fs::exists(tmp / "nested"));  // not even the parent folder
    }
  }
}

TEST_CASE("BadOptionsAndUnusableOutputFoldersExitTwoAndWriteNothing", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  WriteFile(tmp / "a-file", "x");
  const std::string plant = (tmp / "small.toml").string();
  const std::string out = " --out " + (tmp / "nested" / "report").string();
  struct Case {
    std::string args, expect;  // the section is named by `expect` (fixed across reruns)
  };
  const std::vector<Case> cases = {
      {plant + " --out " + (tmp / "a-file" / "report").string(), "cannot be created"},
      {plant + " --out " + (tmp / "a-file").string(), "is not a folder"},
      {plant + out + " --alpha 0.7", "--alpha is 0.7"},
      {plant + out + " --trials 0", "--trials: '0' is not an integer in [1, "},
      {plant + out + " --claims lemma:nope", "'lemma:nope' is not a registered check"},
      {plant + out + " --perturb lemma:sat-func-bound=abc", "must be LABEL=FACTOR"},
      {plant + out + " --perturb lemma:nope=0.5", "--perturb 'lemma:nope=0.5': 'lemma:nope' is not"},
      {(tmp / "missing.toml").string() + out, "cannot read the plant file"},
  };
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.expect) {
      const Run r = Certify(c.args);
      INFO(r.out << r.err);
      CHECK(r.rc == 2);
      CHECK(r.err.find(c.expect) != std::string::npos);
      CHECK(!fs::exists(tmp / "nested"));
      CHECK(Slurp(tmp / "a-file") == "x");
    }
  }
}

TEST_CASE("AFailedRunLeavesTheExistingReportIntact", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const fs::path out = tmp / "report";
  REQUIRE(Certify((tmp / "small.toml").string() + " --out " + out.string() + kCheap).rc == 0);
  const std::string before = Slurp(out / "report.md");
  const std::string json_before = Slurp(out / "results.json");

  // Fails on validation (bad plant), then during the work (epsilon found too
  // large by the bounds layer): the old report stays as it was.
  WriteFile(tmp / "bad.toml", Replace(kPlant, "delta = 0.05", "delta = 1.0"));
  CHECK(Certify((tmp / "bad.toml").string() + " --out " + out.string() + kCheap).rc == 2);
  WriteFile(tmp / "bad2.toml", Replace(kPlant, "epsilon = 5.98e-5", "epsilon = 0.5"));
  CHECK(Certify((tmp / "bad2.toml").string() + " --out " + out.string() + kCheap).rc == 2);
  CHECK(Slurp(out / "report.md") == before);
  CHECK(Slurp(out / "results.json") == json_before);
  CHECK(Leftovers(out).empty());

  // A file of the user's in it makes it the user's folder: refused, kept
  // (app/report/output_dir.h); without it a successful run replaces it whole.
  WriteFile(out / "stale.txt", "old");
  CHECK(Certify((tmp / "small.toml").string() + " --out " + out.string() + kCheap + " --seed 9").rc == 2);
  CHECK(Slurp(out / "stale.txt") == "old");
  fs::remove(out / "stale.txt");
  REQUIRE(Certify((tmp / "small.toml").string() + " --out " + out.string() + kCheap + " --seed 9").rc == 0);
  CHECK(Slurp(out / "report.md") != before);
  CHECK(Leftovers(out).empty());
}

TEST_CASE("AFigureThatCannotBeMadeIsReportedNotSkipped", "[certify][cli]") {
  // A figure gnuplot could not draw is a failed write (issue 26, class 11;
  // docs/report.md "Outputs"): exit 2 naming the figure and gnuplot's status,
  // no report committed, nothing CERTIFIED.
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const fs::path out = tmp / "report";
  const Run r = Certify((tmp / "small.toml").string() + " --out " + out.string() + " --no-checks",
                        "BOUNDCHECK_GNUPLOT=/bin/false");
  INFO(r.out << r.err);
  REQUIRE(r.rc == 2);
  CHECK(r.err.find("figure fig-subsampled-state could not be made (gnuplot ('/bin/false') failed "
                   "with exit status 1)") != std::string::npos);
  CHECK(r.out.find("CERTIFIED") == std::string::npos);
  CHECK(!fs::exists(out));
  CHECK(Leftovers(out).empty());
}

TEST_CASE("ReportFiguresRenderWithTheirSeriesTitles", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const fs::path out = tmp / "report";
  REQUIRE(Certify((tmp / "small.toml").string() + " --out " + out.string() + " --no-checks").rc == 0);
  struct Expect {
    const char* file;
    std::vector<std::string> titles;
  };
  const std::vector<Expect> figures = {
      {"fig-subsampled-state.svg", {"bound (holds w.p. ≥ 1-δ at each τ)", "median", "90th percentile", "0.95-quantile"}},
      {"fig-estimation-error.svg", {"e(T, δ, x_0) (claimed for T ≥ T_0)", "T_0(δ, x_0)", "0.95-quantile"}},
      {"fig-state-norm.svg", {"median", "90th percentile"}},
  };
  for (const Expect& e : figures) {
    INFO(e.file);
    const std::string svg = Slurp(out / e.file);
    REQUIRE(svg.size() > 1000);
    CHECK(svg.find("<svg") != std::string::npos);
    CHECK(svg.find("</svg>") != std::string::npos);
    for (const std::string& t : e.titles) {
      INFO(t);
      CHECK(svg.find(t) != std::string::npos);
    }
  }
  const std::string md = Slurp(out / "report.md");
  CHECK(md.find("![small: |X_t| at block starts t = κτ over 32 trials (Algorithm 1)](fig-state-norm.svg)") !=
        std::string::npos);
}

TEST_CASE("TwoRunsWithTheSameSeedGiveTheSameReportApartFromTheMarkedSection", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const fs::path out = tmp / "report";
  const std::string base = (tmp / "small.toml").string() + " --out " + out.string() + kCheap;
  REQUIRE(Certify(base + " --threads 1").rc == 0);
  const std::string md1 = Slurp(out / "report.md");
  const std::string json1 = Slurp(out / "results.json");
  const std::string dat1 = Slurp(out / "fig-subsampled-state.dat");
  const std::string gp1 = Slurp(out / "fig-subsampled-state.gp");
  REQUIRE(Certify(base + " --threads 2").rc == 0);
  const std::string md2 = Slurp(out / "report.md");
  CHECK(md1 != md2);  // the marked section differs (threads, run time)
  CHECK(boundcheck::report::StripRunSection(md1) == boundcheck::report::StripRunSection(md2));
  CHECK(WithoutRun(nlohmann::json::parse(json1)) ==
        WithoutRun(nlohmann::json::parse(Slurp(out / "results.json"))));
  CHECK(dat1 == Slurp(out / "fig-subsampled-state.dat"));
  CHECK(gp1 == Slurp(out / "fig-subsampled-state.gp"));
  CHECK(gp1.find(tmp.path().string()) == std::string::npos);  // no absolute paths in scripts
  // The marked section is there, once, at the end.
  CHECK(md1.find(boundcheck::report::kRunSectionBegin) != std::string::npos);
  CHECK(md1.find("- git commit: ") != std::string::npos);

  // --deterministic: the whole report is identical, and the section says it was omitted.
  REQUIRE(Certify(base + " --threads 1 --deterministic").rc == 0);
  const std::string d1 = Slurp(out / "report.md");
  const std::string j1 = Slurp(out / "results.json");
  REQUIRE(Certify(base + " --threads 2 --deterministic").rc == 0);
  CHECK(d1 == Slurp(out / "report.md"));
  CHECK(j1 == Slurp(out / "results.json"));
  CHECK(d1.find("Omitted (--deterministic)") != std::string::npos);
  CHECK(boundcheck::report::StripRunSection(d1) == boundcheck::report::StripRunSection(md1));
  CHECK(nlohmann::json::parse(j1)["run"].is_null());

  // A different seed changes the results (the test can fail).
  REQUIRE(Certify(base + " --deterministic --seed 4").rc == 0);
  CHECK(d1 != Slurp(out / "report.md"));
}

TEST_CASE("DefaultOutputFolderIsReportsSlashName", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const Run r = Certify((tmp / "small.toml").string() + " --no-checks --trials 8 --horizon 50",
                        "cd " + tmp.path().string() + " &&");
  INFO(r.out << r.err);
  REQUIRE(r.rc == 0);
  CHECK(fs::is_regular_file(tmp / "reports" / "small" / "report.md"));
}

// The committed reports (reports/) regenerating to the same text is the ctest test
// "reports: committed reports regenerate" (CMakeLists.txt).

TEST_CASE("CertifyProgressOffATerminalIsPlainLinesPerPhase", "[certify][cli]") {
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const Run r = Certify((tmp / "small.toml").string() + " --out " +
                            (tmp / "report").string() + kCheap,
                        "BOUNDCHECK_PROGRESS_SECONDS=0");
  INFO(r.err);
  REQUIRE(r.rc == 0);
  // One line per phase (the simulation's "% done, ... eta" lines come from the
  // simulator's progress calls, which a run this short may not make; the same
  // ProgressLine is tested by ProgressLinesArePlainTextWithAnEtaOffATerminal).
  CHECK(r.err.find("boundcheck certify: bounds\n") != std::string::npos);
  CHECK(r.err.find("boundcheck certify: simulation") != std::string::npos);
  CHECK(r.err.find("boundcheck certify: checks\n") != std::string::npos);
  CHECK(r.err.find("boundcheck certify: figures and report") != std::string::npos);
  CHECK(r.err.find('\r') == std::string::npos);
  CHECK(r.err.find("\033") == std::string::npos);
}

TEST_CASE("CertifyProgressNamesEachCheckAndShowsItsFraction", "[certify][cli]") {
  // The checks are most of a certify: each is named as it runs, with the lines of its own
  // progress (a probability claim reports its trials) off a terminal.
  TempDir tmp;
  WriteFile(tmp / "small.toml", kPlant);
  const Run r = Certify((tmp / "small.toml").string() + " --out " + (tmp / "report").string() +
                            " --claims lemma:sat-func-bound,prop:estim-bound --scale 0.05",
                        "BOUNDCHECK_PROGRESS_SECONDS=0");
  INFO(r.err);
  REQUIRE(r.rc == 0);
  const std::size_t checks = r.err.find("boundcheck certify: checks\n");
  const std::size_t second = r.err.find("boundcheck certify: checks [2/2] prop:estim-bound: ");
  REQUIRE(checks != std::string::npos);
  REQUIRE(second != std::string::npos);
  CHECK(checks < second);
  CHECK(r.err.find("% done", second) != std::string::npos);
  CHECK(r.err.find("boundcheck certify: figures and report", second) != std::string::npos);
}

}  // namespace
}  // namespace certify_test
