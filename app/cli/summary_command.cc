// `boundcheck summary --out DIR --figure 'NAME|TITLE|DIR,DIR,...' [...]`: one
// page over several certify reports, with combined |X_t| figures
// (app/report/summary_page.h). Used for reports/paper-section5/.
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "app/cli/commands.h"
#include "app/cli/options.h"
#include "app/report/output_dir.h"
#include "app/report/output_file.h"
#include "app/report/summary_page.h"
#include "lib/errors.h"

namespace boundcheck::cli {

void RegisterSummary(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "summary", "One page over several certify reports: combined |X_t| figures and the "
                 "assumptions of every plant");
  static std::string out;
  static std::string title = "Summary";
  static std::vector<std::string> intro;
  static std::vector<std::string> figures;
  AddOutputPath(cmd, "--out", out, "summary folder (replaced only once complete)")->required();
  cmd->add_option("--title", title, "page title")->capture_default_str();
  cmd->add_option("--intro", intro, "a paragraph of text under the title; repeatable");
  cmd->add_option("--figure", figures,
                  "NAME|TITLE|DIR,DIR,...: a figure of the median and 90th percentile of |X_t| "
                  "of these report folders; repeatable")
      ->required();
  cmd->callback([&action]() {
    action = []() {
      report::SummaryOptions options;
      options.title = title;
      options.intro = intro;
      std::set<std::string> names;
      for (const std::string& f : figures) {
        options.figures.push_back(report::ParseSummaryFigure(f));
        // Two figures of one name would write the same files.
        if (!names.insert(options.figures.back().name).second) {
          throw InputError(fmt::format("summary: --figure NAME is '{}' twice, but must be "
                                       "different for every figure",
                                       options.figures.back().name));
        }
      }
      // Before reading anything: the folder written must be none of the
      // report folders read, nor hold one (app/report/output_file.h).
      report::OutputPlan plan("summary");
      for (const report::SummaryFigure& f : options.figures) {
        for (const std::filesystem::path& dir : f.reports) plan.AddInput(dir);
      }
      plan.AddFolder(out, "--out");
      plan.Check();
      const std::vector<report::LoadedReport> reports = report::LoadSummaryReports(options);
      report::StagedDirectory staged(out);
      report::WriteSummary(options, reports, staged.path(), staged.target());
      // A figure that could not be drawn is a failed write: nothing is committed.
      for (const report::SummaryFigure& f : options.figures) {
        if (!std::filesystem::is_regular_file(staged.path() / (f.name + ".svg"))) {
          throw InputError(fmt::format("summary: figure {} could not be made (see report.md's "
                                       "reason: gnuplot failed); no summary was written to '{}'",
                                       f.name, staged.target().string()));
        }
      }
      staged.Commit();
      std::cout << "summary: " << (staged.target() / "report.md").string() << "\n";
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace boundcheck::cli
