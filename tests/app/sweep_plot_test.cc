// `boundcheck sweep --plot X:Y --out F.svg` (issue 30 item 5): every check of
// --plot, --out and --quantities happens before any point is computed, the
// points where the theorem does not apply are marked with their reason, the
// axes are labelled with the quantities' symbols, and the three files are named
// on stderr and in the JSON. Cost: about a second (small grids of `bounds`).
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace sweep_plot_test {
namespace {

using namespace boundcheck::testing;  // tests/test_support.h
namespace fs = std::filesystem;

// Every point of this grid is an invalid plant (C >= u_max): a sweep that got as
// far as computing one would exit 2 with the plant's message, not the option's.
const std::string kInvalidGrid = " --set controller.u_max=0.1,0.2";

TEST_CASE("SweepRefusesBadPlotAndOutBeforeAnyPoint", "[sweep][cli]") {
  TempDir tmp;
  const std::string plant = CommittedPlant("example.toml");
  const std::string out = (tmp / "s.svg").string();
  struct Case {
    std::string args, env, message;
  };
  const std::vector<Case> cases = {
      {"--plot controller.u_max:no_such_quantity --out " + out, "", "sweep: --plot is"},
      {"--plot controller.u_max --out " + out, "", "must be X:Y"},
      {"--plot controller.u_max:lambda:beta --out " + out, "", "must be X:Y"},
      {"--plot controller.u_max:M_Wbar_method --out " + out, "", "M_Wbar_method is a text quantity"},
      {"--set controller.excitation_law='\"gaussian\"','\"uniform-ball\"' "
       "--plot controller.excitation_law:lambda --out " + out,
       "", "which is not a number"},
      {"--plot controller.u_max:lambda --out " + (tmp / "s.png").string(), "", "must name an .svg"},
      {"--plot controller.u_max:lambda --out " + (tmp / "no-folder" / "s.svg").string(), "", "--out"},
      {"--plot controller.u_max:lambda --out " + out, "BOUNDCHECK_GNUPLOT=/nonexistent/gnuplot",
       "gnuplot ('/nonexistent/gnuplot', BOUNDCHECK_GNUPLOT) does not run"},
      {"--quantities lambda,no_such_key", "", "--quantities 'no_such_key' is not a key"},
  };
  for (const Case& c : cases) {
    INFO(c.args << " " << c.env);
    const Run r = RunBoundcheck("sweep " + plant + kInvalidGrid + " " + c.args, c.env);
    CHECK(r.rc == 2);
    CHECK(r.err.find(c.message) != std::string::npos);
    CHECK(r.err.find("invalid plant") == std::string::npos);  // no point was computed
    CHECK(r.out.empty());
    CHECK(!fs::exists(out));
    CHECK(!fs::exists(tmp / "s.dat"));
  }
  // Negative control: the same grid without the bad option does reach the points.
  const Run reached = RunBoundcheck("sweep " + plant + kInvalidGrid);
  CHECK(reached.rc == 2);
  CHECK(reached.err.find("excitation") != std::string::npos);
}

TEST_CASE("SweepPlotMarksWhereTheTheoremDoesNotApplyAndNamesItsFiles", "[sweep][cli]") {
  TempDir tmp;
  const fs::path svg = tmp / "s.svg";
  // u_max = 1.5 fails assump:large-sat-level (it needs u_max > 1.655 with C = 0.4).
  const Run r = RunBoundcheck("sweep " + CommittedPlant("example.toml") +
                              " --set controller.u_max=1.5,2.5,3.0 --quantities lambda,bound_limit"
                              " --plot controller.u_max:lambda --out " + svg.string() + " --json");
  REQUIRE(r.rc == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j.at("figure").at("svg") == svg.string());
  CHECK(j.at("figure").at("dat") == (tmp / "s.dat").string());
  CHECK(j.at("figure").at("gp") == (tmp / "s.gp").string());
  CHECK(r.err.find("sweep: wrote " + svg.string() + " (the figure), " + (tmp / "s.dat").string() +
                   " (its points) and " + (tmp / "s.gp").string()) != std::string::npos);
  CHECK(j.at("rows").at(0).at("theorem_applies") == false);
  CHECK(j.at("rows").at(1).at("theorem_applies") == true);
  const std::string gp = Slurp(tmp / "s.gp");
  // The axis from the quantity's symbol, the mark with its reason (the paper's number beside it).
  CHECK(gp.find("set ylabel 'λ(ε) (lambda; def:lambda)'") != std::string::npos);
  CHECK(gp.find("title 'Assumption 4 (assump:large-sat-level) fails (no value)'") !=
        std::string::npos);
  CHECK(gp.find("with points pointtype") != std::string::npos);
  CHECK(gp.find("black marks: the theorem does not apply") != std::string::npos);
  // The mark sits at the bottom of the drawn values (lambda is null there): the
  // smallest lambda of the applicable points.
  const double lowest = std::min(j.at("rows").at(1).at("lambda").get<double>(),
                                 j.at("rows").at(2).at("lambda").get<double>());
  const std::string dat = Slurp(tmp / "s.dat");
  CHECK(dat.find(fmt::format("1.5 {:.10g}\n", lowest)) != std::string::npos);
  // Negative control: every point applicable, no mark and no such title.
  const fs::path svg2 = tmp / "t.svg";
  REQUIRE(RunBoundcheck("sweep " + CommittedPlant("example.toml") +
                        " --set controller.u_max=2.5,3.0 --plot controller.u_max:lambda --out " +
                        svg2.string())
              .rc == 0);
  CHECK(Slurp(tmp / "t.gp").find("with points") == std::string::npos);
}

}  // namespace
}  // namespace sweep_plot_test
