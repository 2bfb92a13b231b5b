#pragma once
// The two figures of the slack ledger (docs/ledger.md; ../shared/design/slack-ledger.md
// §3.2), drawn with gnuplot (gnuplot_figure.h) from a ledger::LedgerResult:
//   fig-ledger-waterfall  two panels, log10 tau_0' (with T_0(delta/2)/kappa of each step
//                         as a marker) and log10 B(tau*) (with the simulated (1 - delta)-
//                         quantile of |Xbar_tau*| as a horizontal line): the paper's value,
//                         one bar per cumulative step of the headline chain (calibrated,
//                         else safe) from the value before to the value after it, its
//                         d log10 in the key, filled by class (S solid, C hatched, X
//                         outlined, O and U cross-hatched), the chain's end, and the oracle chain
//                         as a dashed polyline when it was computed;
//   fig-ledger-tornado    two panels, the one-at-a-time d log10 tau_0' and d log10 B(tau*)
//                         of each link with a substitute, sorted by size (largest on top).
// The bars of the waterfall are the rows' cumulative d log10 (LedgerRow::cumulative), so
// they add up to log10(end / paper).

#include <filesystem>
#include <string>
#include <vector>

#include "app/report/gnuplot_figure.h"
#include "app/report/ledger.h"
#include "app/report/report_figures.h"
#include "lib/problem.h"

namespace boundcheck::report {

inline constexpr const char* kLedgerWaterfallFigure = "fig-ledger-waterfall";
inline constexpr const char* kLedgerTornadoFigure = "fig-ledger-tornado";

// The chain the waterfall draws: "calibrated" when computed, else "safe", else the first
// (nullptr when there is none).
const ledger::Chain* HeadlineChain(const ledger::LedgerResult& result, std::string* name = nullptr);

Figure LedgerWaterfallFigure(const Problem& problem, const ledger::LedgerResult& result);
Figure LedgerTornadoFigure(const Problem& problem, const ledger::LedgerResult& result);

// Both figures into `folder` (NAME.svg, .dat, .gp each), as report_figures.h's outcomes.
std::vector<FigureOutcome> DrawLedgerFigures(const Problem& problem,
                                             const ledger::LedgerResult& result,
                                             const std::filesystem::path& folder);

}  // namespace boundcheck::report
