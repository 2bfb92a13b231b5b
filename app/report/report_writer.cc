#include "app/report/report_writer.h"

namespace boundcheck::report {

std::vector<FigureOutcome> WriteReportFiles(const CertifyData& d,
                                            const std::filesystem::path& folder) {
  std::vector<FigureOutcome> figures = DrawReportFigures(d, folder);
  WriteTextFile(folder / "plant.toml", d.plant_text);
  WriteTextFile(folder / "results.json", ResultsJson(d, figures).dump(1) + "\n");
  WriteTextFile(folder / "report.md", RenderMarkdown(d, figures));
  return figures;
}

}  // namespace boundcheck::report
