// The report writer, in process: number formats, the staged output folder,
// gnuplot figures (rendered and inspected), exit-code precedence, the
// summary page.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/report/gnuplot_figure.h"
#include "app/report/output_dir.h"
#include "app/report/report_writer.h"
#include "app/report/summary_page.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "tests/test_support.h"

namespace boundcheck::report {
namespace report_test {
namespace {

namespace fs = std::filesystem;

using testing::Slurp;
using testing::TempDir;

bool HaveTool(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (had_) ::setenv(name_, old_.c_str(), 1); else ::unsetenv(name_);
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

Problem SmallPlant(const std::string& file) {
  Problem p = LoadPlantFile(std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/" + file);
  p.simulation.trials = 16;
  p.simulation.horizon = 100;
  return p;
}

TEST_CASE("NumbersHaveOneFixedFormat", "[report]") {
  CHECK(FormatNumber(0.19620832) == "0.196208");
  CHECK(FormatNumber(2150822.0) == "2.15082e+06");
  CHECK(FormatNumber(-2.2689753) == "-2.26898");
  CHECK(FormatNumber(1.0) == "1");
  CHECK(FormatNumber(-0.0) == "0");
  CHECK(FormatNumber(std::numeric_limits<double>::infinity()) == "+inf");
  CHECK(FormatNumber(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(FormatNumber(std::nan("")) == "nan");
  Eigen::MatrixXd M(2, 2);
  M << 0.5657, 0.5657, -0.5657, 0.5657;
  CHECK(FormatMatrix(M) == "[[0.5657, 0.5657], [-0.5657, 0.5657]]");
  CHECK(FormatVector(Eigen::Vector2d(1.0, -2.5)) == "[1, -2.5]");
}

TEST_CASE("JsonNumbersAreRoundedToTenDigitsAndNothingElseChanges", "[report]") {
  const nlohmann::json in = {{"a", 0.12345678901234},
                             {"b", {1, 2.00000000001, "x"}},
                             {"c", {{"d", std::nan("")}}},
                             {"e", std::uint64_t{283542708667694497}},
                             {"f", true}};
  const nlohmann::json out = RoundNumbers(in);
  CHECK(out["a"].get<double>() == 0.123456789);
  CHECK(out["b"][0] == 1);
  CHECK(out["b"][1].get<double>() == 2.0);
  CHECK(out["b"][2] == "x");
  CHECK(out["c"]["d"].is_null());
  CHECK(out["e"].get<std::uint64_t>() == 283542708667694497ull);  // integers stay exact
  CHECK(out["f"] == true);
}

TEST_CASE("StripRunSectionRemovesExactlyTheMarkedLines", "[report]") {
  const std::string md = std::string("# a\nb\n") + kRunSectionBegin + "\n## 8\nvaries\n" +
                         kRunSectionEnd + "\nafter\n";
  CHECK(StripRunSection(md) == "# a\nb\nafter\n");
  CHECK(StripRunSection("no marks\n") == "no marks\n");
}

TEST_CASE("DrawSvgRendersAFigureWithItsSeriesTitles", "[report][figure]") {
  TempDir tmp;
  Figure f;
  f.title = "A title";
  f.xlabel = "t";
  f.ylabel = "y";
  f.log_x = f.log_y = true;
  f.series.push_back({"first series", {1, 10, 100}, {1, 0.1, 0.01}, "lines", 1, 1});
  f.series.push_back({"second series", {1, 10, 100}, {2, 3, 4}, "lines", 2, 2});
  f.series.push_back({"nothing drawable", {-1, 0}, {1, 2}});  // non-positive x on a log axis
  const FigureResult r = DrawSvg(f, (tmp / "fig.svg").string());
  INFO(r.error);
  REQUIRE(r.ok);
  CHECK(r.error == "series without drawable points: nothing drawable");
  const std::string svg = Slurp(tmp / "fig.svg");
  REQUIRE(!svg.empty());
  CHECK(svg.find("<svg") != std::string::npos);
  CHECK(svg.find("</svg>") != std::string::npos);
  CHECK(svg.find("first series") != std::string::npos);
  CHECK(svg.find("second series") != std::string::npos);
  CHECK(svg.find("A title") != std::string::npos);
  // The script names its files relative to its folder (redraws anywhere).
  const std::string gp = Slurp(tmp / "fig.gp");
  CHECK(gp.find("set output 'fig.svg'") != std::string::npos);
  CHECK(gp.find(tmp.path().string()) == std::string::npos);
  const std::string dat = Slurp(tmp / "fig.dat");
  CHECK(dat.find("# first series\n1 1\n10 0.1\n100 0.01\n") == 0);
  CHECK(dat.find("# nothing drawable\nnan nan\n") != std::string::npos);
  // Well-formed XML, and convertible to PNG, when the tools are there (not required).
  if (HaveTool("xmllint")) {
    CHECK(std::system(("xmllint --noout " + (tmp / "fig.svg").string()).c_str()) == 0);
  } else if (HaveTool("python3")) {
    CHECK(std::system(("python3 -c 'import sys, xml.dom.minidom as m; m.parse(sys.argv[1])' " +
                       (tmp / "fig.svg").string())
                          .c_str()) == 0);
  }
  if (HaveTool("rsvg-convert")) {
    CHECK(std::system(("rsvg-convert -o " + (tmp / "fig.png").string() + " " + (tmp / "fig.svg").string())
                          .c_str()) == 0);
    CHECK(fs::file_size(tmp / "fig.png") > 0);
  }
}

TEST_CASE("DrawSvgReportsWhyAFigureCannotBeMade", "[report][figure]") {
  TempDir tmp;
  Figure f;
  f.title = "t";
  f.series.push_back({"s", {1, 2}, {1, 2}});
  SECTION("no gnuplot") {
    ScopedEnv env("BOUNDCHECK_GNUPLOT", "/nonexistent/gnuplot");
    std::ofstream(tmp / "fig.svg") << "stale";
    const FigureResult r = DrawSvg(f, (tmp / "fig.svg").string());
    CHECK(!r.ok);
    CHECK(r.error.find("gnuplot ('/nonexistent/gnuplot') failed with exit status 127") == 0);
    // Nothing is renamed into place: the file of that name is left as it was,
    // and no temporary file stays (app/report/output_file.h).
    CHECK(Slurp(tmp / "fig.svg") == "stale");
    CHECK(!fs::exists(tmp / "fig.dat"));
    CHECK(!fs::exists(tmp / "fig.gp"));
  }
  SECTION("no drawable point") {
    f.log_y = true;
    f.series[0].y = {0, -1};
    const FigureResult r = DrawSvg(f, (tmp / "fig.svg").string());
    CHECK(!r.ok);
    CHECK(r.error == "no series has a point to draw (empty: s)");
  }
  SECTION("unwritable folder") {
    const FigureResult r = DrawSvg(f, (tmp / "missing" / "fig.svg").string());
    CHECK(!r.ok);
    CHECK(r.error.find("cannot write") == 0);
  }
}

TEST_CASE("StagedDirectoryReplacesTheTargetOnlyOnCommit", "[report][output]") {
  TempDir tmp;
  const fs::path target = tmp / "out";
  {  // a report folder made by boundcheck (it carries the marker)
    StagedDirectory first(target);
    std::ofstream(first.path() / "old.txt") << "old";
    first.Commit();
  }
  {
    StagedDirectory staged(target);
    std::ofstream(staged.path() / "new.txt") << "new";
    CHECK(fs::exists(target / "old.txt"));  // untouched until Commit
  }  // no Commit: the staging folder goes, the old report stays
  CHECK(fs::exists(target / "old.txt"));
  CHECK(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()) == 1);
  {
    StagedDirectory staged(tmp.path() / "out/");  // a trailing separator names the same folder
    std::ofstream(staged.path() / "new.txt") << "new";
    staged.Commit();
  }
  CHECK(!fs::exists(target / "old.txt"));
  CHECK(Slurp(target / "new.txt") == "new");
  CHECK(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()) == 1);
}

TEST_CASE("StagedDirectoryRemovesTheParentsItCreatedWhenNotCommitted", "[report][output]") {
  TempDir tmp;
  {
    StagedDirectory staged(tmp / "a" / "b" / "out");
    CHECK(fs::is_directory(tmp / "a" / "b"));
  }
  CHECK(!fs::exists(tmp / "a"));
}

TEST_CASE("OutputFolderUnderARegularFileIsBadInput", "[report][output]") {
  TempDir tmp;
  std::ofstream(tmp / "file") << "x";
  CHECK_THROWS_WITH(CheckOutputFolderUsable(tmp / "file" / "out"),
                    Catch::Contains("cannot be created") && Catch::Contains("is not a writable folder"));
  CHECK_THROWS_WITH(CheckOutputFolderUsable(tmp / "file"), Catch::Contains("exists and is not a folder"));
  CHECK_THROWS_AS(StagedDirectory(tmp / "file" / "out"), InputError);
  CHECK_NOTHROW(CheckOutputFolderUsable(tmp / "new" / "deeper" / "out"));
  CHECK(!fs::exists(tmp / "new"));  // checking writes nothing
}

TEST_CASE("ValidateCertifyOptionsNamesTheOptionAndTheValue", "[report]") {
  CertifyOptions o;
  CHECK_NOTHROW(ValidateCertifyOptions(o));
  o.alpha = 0.5;
  CHECK_THROWS_WITH(ValidateCertifyOptions(o), "certify: --alpha is 0.5, but must be in (0, 0.5)");
  o = {};
  o.scale = 0.0;
  CHECK_THROWS_WITH(ValidateCertifyOptions(o), "certify: --scale is 0, but must be finite and > 0");
  o = {};
  o.horizon = 0;
  CHECK_THROWS_WITH(ValidateCertifyOptions(o), "certify: --horizon is 0, but must be >= 1");
  o = {};
  o.claims = {"lemma:nope"};
  CHECK_THROWS_WITH(ValidateCertifyOptions(o), Catch::StartsWith("certify: --claims 'lemma:nope' is not a "
                                                                 "registered check (registered: "));
}

TEST_CASE("ARefutedClaimOutranksAnInapplicableTheorem", "[report][assump:large-sat-level]") {
  CertifyOptions o;
  o.no_checks = true;
  CertifyData d = RunCertify(SmallPlant("paper-plant-1.toml"), "", o);
  REQUIRE(!d.quantities.TheoremApplies());
  CHECK(ExitCodeOf(d) == kExitNotApplicable);
  d.checks = checks::RunReport{};
  checks::CheckResult pass;
  pass.claim = "x";
  pass.verdict = checks::Verdict::kPass;
  d.checks->results.push_back(pass);
  CHECK(ExitCodeOf(d) == kExitNotApplicable);
  checks::CheckResult fail = pass;
  fail.verdict = checks::Verdict::kFail;
  d.checks->results.push_back(fail);
  CHECK(ExitCodeOf(d) == kExitCheckFailed);
  CHECK(VerdictLine(d).find("CHECK FAILED") == 0);
  CHECK(VerdictLine(d).find("the theorem does not apply to this plant either") != std::string::npos);

  CertifyData e = RunCertify(SmallPlant("example.toml"), "", o);
  REQUIRE(e.quantities.TheoremApplies());
  CHECK(ExitCodeOf(e) == kExitOk);
  e.checks = d.checks;
  CHECK(ExitCodeOf(e) == kExitCheckFailed);
}

TEST_CASE("TheTheoremBoundCurveReachesItsLimitBeyondTau0Prime", "[report][theorem:stability-bound-all-epsilon]") {
  CertifyOptions o;
  o.no_checks = true;
  const CertifyData d = RunCertify(SmallPlant("example.toml"), "", o);
  const Curve& c = d.theorem_bound;
  REQUIRE(c.x.size() > 100);
  REQUIRE(d.quantities.tau0_prime_approx);
  // Starts with tau = 0 at x = 1 (the supremum) and ends at its limit, far beyond tau_0'.
  CHECK(c.x.front() == 1.0);
  CHECK(c.y.front() == Approx(*d.quantities.bound_sup).epsilon(1e-12));
  CHECK(c.x.back() >= 999.0 * *d.quantities.tau0_prime_approx);
  CHECK(c.y.back() == Approx(*d.quantities.bound_limit).epsilon(1e-12));
  for (std::size_t i = 1; i < c.x.size(); ++i) {
    CHECK(c.x[i] > c.x[i - 1]);
    CHECK(c.y[i] <= c.y[i - 1] * (1 + 1e-15));  // nonincreasing in tau (lambda < 1)
  }
  // e(T, delta, x0) decreases for large T and passes e(T_0) at T_0.
  REQUIRE(!d.estimation_bound.x.empty());
  bool at_T0 = false;
  for (std::size_t i = 0; i < d.estimation_bound.x.size(); ++i) {
    if (d.estimation_bound.x[i] == static_cast<double>(*d.quantities.T0)) {
      at_T0 = true;
      CHECK(d.estimation_bound.y[i] == Approx(*d.quantities.e_at_T0).epsilon(1e-12));
    }
  }
  CHECK(at_T0);
}

TEST_CASE("EveryCertifiableReportShowsTheCertificateAndWhatFollowsFromIt", "[report][assump:bmsb]") {
  CertifyOptions o;
  o.no_checks = true;
  // Hand-given, not proven: the verdict says so; section 3.1 has both columns.
  const CertifyData given = RunCertify(SmallPlant("example.toml"), "", o);
  REQUIRE(given.quantities.bmsb_certified != nullptr);
  const bounds::Quantities& alt = *given.quantities.bmsb_certified;
  const std::string md = RenderMarkdown(given, {});
  CHECK(md.find("### 3.1 BMSB certificate (Assumption 5 (assump:bmsb))") != std::string::npos);
  CHECK(md.find("the given p = 0.05 is **not proven by the certificate**") != std::string::npos);
  CHECK(md.find("| T_0(δ, x_0) (def:T_0) | 2150822 | " + std::to_string(*alt.T0) + " |") != std::string::npos);
  CHECK(md.find("| certified p ≤ p\\* ≤ p_upper | " + FormatNumber(*alt.bmsb_p)) != std::string::npos);
  CHECK(VerdictLine(given).find("rests on constants given by hand that boundcheck does not prove") !=
        std::string::npos);
  // Hand-given and proven (paper plant): no caveat would be needed; tau_0' outside the theorem.
  const CertifyData paper = RunCertify(SmallPlant("paper-plant-1.toml"), "", o);
  const std::string pmd = RenderMarkdown(paper, {});
  CHECK(pmd.find("the given p = 0.05 is **proven**") != std::string::npos);
  CHECK(pmd.find("— (no theorem ε); at ε = m_q/2") != std::string::npos);
  // Certified: the certificate in use, no comparison table, no caveat.
  const CertifyData certified = RunCertify(SmallPlant("example-certified.toml"), "", o);
  const std::string cmd = RenderMarkdown(certified, {});
  CHECK(cmd.find("**certified** (`[bmsb] certify = true`)") != std::string::npos);
  CHECK(cmd.find("certified alternative |") == std::string::npos);
  CHECK(VerdictLine(certified).find("given by hand") == std::string::npos);
  // Student-t W: the reason, no certificate.
  Problem student = SmallPlant("example.toml");
  student.w_law = DisturbanceLaw::kStudentT;
  student.w_dof = 5.0;
  const std::string smd = RenderMarkdown(RunCertify(student, "", o), {});
  CHECK(smd.find("No certificate for this plant:") != std::string::npos);
}

TEST_CASE("SummaryCombinesReportsAndSaysWhichFailTheAssumption", "[report][summary][assump:large-sat-level]") {
  TempDir tmp;
  CertifyOptions o;
  o.no_checks = true;
  o.deterministic = true;
  for (const char* name : {"example", "paper-plant-1"}) {
    const CertifyData d = RunCertify(SmallPlant(std::string(name) + ".toml"), "", o);
    fs::create_directories(tmp / name);
    WriteReportFiles(d, tmp / name);
  }
  SummaryOptions s;
  s.title = "Two plants";
  s.intro = {"An intro."};
  s.figures.push_back(ParseSummaryFigure("fig-both|Both plants|" + (tmp / "example").string() + "," +
                                         (tmp / "paper-plant-1").string()));
  const std::vector<LoadedReport> reports = LoadSummaryReports(s);
  REQUIRE(reports.size() == 2);
  fs::create_directories(tmp / "summary");
  const std::string md = WriteSummary(s, reports, tmp / "summary", tmp / "summary");
  CHECK(md.find("# Two plants\n\nAn intro.\n") == 0);
  CHECK(md.find("**1 of the 2 plants do not satisfy assump:large-sat-level**") != std::string::npos);
  CHECK(md.find("- paper-plant-1: assump:large-sat-level (margin -2.26898). assump:large-sat-level "
                "would hold for u_max > 5.19252 with C = 0.4 fixed.") != std::string::npos);
  CHECK(md.find("[paper-plant-1](../paper-plant-1/report.md)") != std::string::npos);
  CHECK(md.find("![Both plants](fig-both.svg)") != std::string::npos);
  const std::string svg = Slurp(tmp / "summary" / "fig-both.svg");
  CHECK(svg.find("example median") != std::string::npos);
  CHECK(svg.find("paper-plant-1 90th pct") != std::string::npos);

  CHECK_THROWS_WITH(ParseSummaryFigure("no-bars"), "--figure: 'no-bars' must be NAME|TITLE|DIR[,DIR...]");
  CHECK_THROWS_WITH(ParseSummaryFigure("a|b|"), Catch::Contains("must be NAME|TITLE|DIR"));
  SummaryOptions bad;
  bad.figures.push_back(ParseSummaryFigure("f|t|" + (tmp / "nowhere").string()));
  CHECK_THROWS_WITH(LoadSummaryReports(bad), Catch::Contains("has no readable results.json"));
}

}  // namespace
}  // namespace report_test
}  // namespace boundcheck::report
