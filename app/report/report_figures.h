#pragma once
// The figures of a certify report (docs/report.md), drawn with gnuplot
// (gnuplot_figure.h) from CertifyData.

#include <filesystem>
#include <string>
#include <vector>

#include "app/report/certify_run.h"

namespace boundcheck::report {

struct FigureOutcome {
  std::string name;   // file stem, e.g. "fig-subsampled-state"
  std::string title;  // the figure's title
  bool ok = false;
  bool skipped = false;  // not drawn on purpose (e.g. bound figures of an uncontrolled run)
  bool failed = false;   // a failed write: gnuplot failed or its files could not be written
                         // (FigureResult::failed); the report must not be committed
  std::string error;     // why it was not made or skipped (ok = false), or a warning
};

// Draws the figures into `folder` (see docs/report.md):
//   fig-subsampled-state    theorem bound vs quantiles of |Xbar_tau|;
//   fig-estimation-error    e(T, delta, x0) vs the (1 - delta)-quantile of
//                           ||thetahat_T - theta_*||;
//   fig-state-norm          median and 90th percentile of |X_t| (sec:sim);
//   fig-control-norm        |U_t| at block starts against u_max;
//   fig-trajectories        X_t and U_t (against ±u_max) of the first trials
//                           (trajectories.h) and their fraction of blocks saturated.
// Time axes are logarithmic from t = 0 (drawn at ZeroOnLogAxis), so that the
// transient of the first steps is as visible as the long run.
// A figure that cannot be made has ok = false and the reason; one whose files
// could not be written (gnuplot missing, failing, killed, an incomplete SVG)
// also has failed = true, and nothing of it is left in `folder`.
std::vector<FigureOutcome> DrawReportFigures(const CertifyData& data,
                                             const std::filesystem::path& folder);

// Throws InputError (exit 2) naming the first figure that failed (FigureOutcome::failed):
// a report with such a figure is not committed into `target` (issue 26, class 11).
void RequireFiguresMade(const std::vector<FigureOutcome>& figures,
                        const std::filesystem::path& target);

}  // namespace boundcheck::report
