// Section "Sample trajectories" of report.md (sections.h): X_t and U_t of the
// first trials and how often the certainty-equivalent input was saturated
// (fig-trajectories, report_figures.h; the data: trajectories.h).
#include <fmt/format.h>

#include <cmath>

#include "app/report/format.h"
#include "app/report/sections.h"
#include "lib/paper_numbers.h"

namespace boundcheck::report {

void RenderTrajectories(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  const Problem& p = d.problem;
  out.Line(fmt::format(
      "Trials 0 to {} of the run, replayed alone (bit for bit the Monte Carlo's trials; "
      "`boundcheck simulate plant.toml --replay I --trajectory trial-I.csv` writes one as CSV): "
      "the components of X_t, of U_t against ±u_max (|U_t| ≤ D + C = u_max by "
      "{}), and the running fraction of blocks in which the certainty-equivalent part "
      "ū_τ = sat_D(−g(Ā_τ, B̄_τ) X̄_τ) was saturated (|ū_τ| = D). Time axes are logarithmic from "
      "t = 0, every step drawn up to t = {} and a log grid of {} points per decade after it.",
      kSampleTrajectoryCount - 1, CiteLabel("alg:control-algorithm"), kEveryStepUpTo,
      kTrajectoryPointsPerDecade));
  out.Line();
  RenderFigure(in, "fig-trajectories", out);
  if (d.trajectories.empty()) return;
  out.Line("| trial | \\|X_T\\| | blocks saturated | of blocks |");
  out.Line("| --- | --- | --- | --- |");
  for (const SampleTrajectory& t : d.trajectories) {
    double norm = 0.0;
    for (const std::vector<double>& xi : t.x) norm += xi.back() * xi.back();
    out.Line(fmt::format("| {} | {} | {} | {} |", t.trial, FormatNumber(std::sqrt(norm)),
                         t.saturated_blocks, t.blocks));
  }
  out.Line();
  out.Line(fmt::format("T = {}, κ = {}, D = u_max − C = {}.", p.simulation.horizon, p.kappa,
                       FormatNumber(p.D())));
  out.Line();
}

}  // namespace boundcheck::report
