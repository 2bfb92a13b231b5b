// `boundcheck summary --out DIR --figure 'NAME|TITLE|DIR,DIR,...' [...]`: one
// page over several certify reports, with combined |X_t| figures
// (app/report/summary.h). Used for reports/paper-section5/.
#include <iostream>
#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "app/report/output_dir.h"
#include "app/report/summary.h"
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
  cmd->add_option("--out", out, "summary folder (replaced only once complete)")->required();
  cmd->add_option("--title", title, "page title")->capture_default_str();
  cmd->add_option("--intro", intro, "a paragraph of text under the title; repeatable");
  cmd->add_option("--figure", figures,
                  "NAME|TITLE|DIR,DIR,...: a figure of the median and 90th percentile of |X_t| "
                  "of these report folders; repeatable")
      ->required();
  cmd->callback([&action]() {
    action = []() {
      report::CheckOutputFolderUsable(out);  // before reading anything
      report::SummaryOptions options;
      options.title = title;
      options.intro = intro;
      for (const std::string& f : figures) options.figures.push_back(report::ParseSummaryFigure(f));
      const std::vector<report::LoadedReport> reports = report::LoadSummaryReports(options);
      report::CheckOutputFolderUsable(out);
      report::StagedDirectory staged(out);
      report::WriteSummary(options, reports, staged.path(), staged.target());
      staged.Commit();
      std::cout << "summary: " << (staged.target() / "report.md").string() << "\n";
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace boundcheck::cli
