#pragma once
// A summary page over several certify reports (`boundcheck summary`): figures
// that combine the |X_t| statistics of several reports (the paper's sec:sim
// figures: fig:sim-compare-sys-v2 and fig:sim-compare-x0), and one table of
// the assumptions of every plant, stating plainly which fail, by what margin,
// and which u_max would satisfy assump:large-sat-level. It reads only the
// reports' results.json, so it never reruns anything; its text is a function
// of those files alone (fully deterministic).

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace boundcheck::report {

struct SummaryFigure {
  std::string name;   // file stem of the SVG, e.g. "fig-sim-compare-sys-v2"
  std::string title;  // figure title
  std::vector<std::filesystem::path> reports;  // report folders (each with results.json)
};

// Parses "NAME|TITLE|DIR,DIR,..." (the --figure option). Throws InputError,
// e.g. "--figure: 'x' must be NAME|TITLE|DIR[,DIR...]".
SummaryFigure ParseSummaryFigure(const std::string& text);

struct SummaryOptions {
  std::string title = "Summary";
  std::vector<std::string> intro;  // paragraphs, in order
  std::vector<SummaryFigure> figures;
};

struct LoadedReport {
  std::filesystem::path folder;  // absolute
  nlohmann::json results;        // its results.json
};

// Reads results.json of every report folder named by the figures (once per
// folder, in order of first mention). Throws InputError naming a folder
// without a readable results.json of format "boundcheck.results" (version 1) or
// "boundcheck-certify/1" (earlier reports).
std::vector<LoadedReport> LoadSummaryReports(const SummaryOptions& options);

// Draws the figures into `folder` and writes report.md there; links to the
// reports are relative to `link_base` (the summary's final folder, not the
// staging folder). Returns the markdown written.
std::string WriteSummary(const SummaryOptions& options, const std::vector<LoadedReport>& reports,
                         const std::filesystem::path& folder,
                         const std::filesystem::path& link_base);

}  // namespace boundcheck::report
