#include "app/report/report_writer.h"

#include <fmt/format.h>
#include <stdlib.h>

#include <algorithm>
#include <cstdlib>
#include <system_error>

#include "app/report/escape.h"
#include "app/report/ledger_figures.h"
#include "app/report/markdown_ledger.h"
#include "app/report/plan.h"
#include "app/report/process.h"
#include "lib/errors.h"

namespace boundcheck::report {

namespace fs = std::filesystem;

namespace {

std::string PandocExecutable() {
  const char* env = std::getenv("BOUNDCHECK_PANDOC");
  return env && *env ? env : "pandoc";
}

// A private temporary folder (mkdtemp), removed with what is in it when the
// object goes: it holds only pandoc's intermediate files of this process.
class TemporaryFolder {
 public:
  TemporaryFolder() {
    std::error_code ec;
    const fs::path base = fs::temp_directory_path(ec);
    std::string pattern = ((ec ? fs::path("/tmp") : base) / "boundcheck-html.XXXXXX").string();
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~TemporaryFolder() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string PandocFailure(const ProgramResult& run) {
  std::string output = run.output;
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  return fmt::format("pandoc ('{}') failed with {}{}", PandocExecutable(), run.Describe(),
                     output.empty() ? "" : ": " + output);
}

}  // namespace

std::string WriteHtml(const fs::path& folder, const std::string& title,
                      const std::vector<std::string>& figure_files) {
  const TemporaryFolder tmp;
  if (tmp.path().empty()) return "cannot create a temporary folder for pandoc";
  const fs::path markdown = fs::absolute(folder / "report.md");
  const fs::path read = tmp.path() / "read.json";
  const fs::path safe = tmp.path() / "safe.json";
  const fs::path page = tmp.path() / "report.html";
  // 1. GFM to pandoc's document. raw_html stays on in the reader so that raw HTML
  //    becomes Raw elements, which step 2 removes whatever the pandoc version
  //    (2.17's gfm reader ignores -raw_html); no YAML metadata block.
  const ProgramResult parse =
      RunProgram({PandocExecutable(), "--sandbox", "--from", "gfm-yaml_metadata_block", "--to",
                  "json", "--output", SafeFileArgument(read), SafeFileArgument(markdown)},
                 tmp.path());
  if (!parse.ok()) return PandocFailure(parse);
  // 2. The document made safe (escape.h); the figures embedded by us.
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(ReadTextFile(read));
  } catch (const nlohmann::json::exception& e) {
    return fmt::format("pandoc ('{}') wrote a document that is not JSON: {}", PandocExecutable(),
                       e.what());
  } catch (const InputError& e) {
    return e.what();
  }
  const auto figure = [&](const std::string& target) -> std::optional<std::string> {
    // Only a figure this report drew, by its bare file name, as a regular file.
    if (std::find(figure_files.begin(), figure_files.end(), target) == figure_files.end()) {
      return std::nullopt;
    }
    std::error_code ec;
    const fs::path file = folder / target;
    if (!fs::is_regular_file(fs::symlink_status(file, ec))) return std::nullopt;
    try {
      return "data:image/svg+xml;base64," + Base64(ReadTextFile(file));
    } catch (const InputError&) {
      return std::nullopt;
    }
  };
  try {
    WriteTextFile(safe, SafeHtmlDocument(document, title, figure).dump());
  } catch (const InputError& e) {
    return e.what();
  }
  // 3. The safe document to standalone HTML: pandoc reads nothing else (no
  //    --self-contained: there is nothing left for it to embed or fetch).
  const ProgramResult write = RunProgram(
      {PandocExecutable(), "--sandbox", "--from", "json", "--to", "html5", "--standalone",
       "--variable", "maxwidth=62em", "--output", SafeFileArgument(page), SafeFileArgument(safe)},
      tmp.path());
  if (!write.ok()) return PandocFailure(write);
  try {
    WriteTextFile(folder / "report.html", ReadTextFile(page));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<FigureOutcome> WriteReportFiles(const CertifyData& d,
                                            const std::filesystem::path& folder,
                                            std::string* html_error) {
  std::vector<FigureOutcome> figures = DrawReportFigures(d, folder);
  // The planner's figure, under the anytime design only (app/report/plan.h).
  for (FigureOutcome& f : DrawPlanFigure(d, folder)) figures.push_back(std::move(f));
  // certify --ledger: its two figures and the whole ledger as ledger.md (docs/ledger.md).
  std::vector<FigureOutcome> ledger_figures;
  if (d.ledger) ledger_figures = DrawLedgerFigures(d.problem, *d.ledger, folder);
  for (const FigureOutcome& f : ledger_figures) figures.push_back(f);
  WriteTextFile(folder / "plant.toml", d.plant_text);
  WriteTextFile(folder / "results.json", ResultsJson(d, figures).dump(1) + "\n");
  WriteTextFile(folder / "report.md", RenderMarkdown(d, figures));
  WriteTextFile(folder / "checks.md", RenderChecksMarkdown(d));
  if (d.ledger) {
    WriteTextFile(folder / "ledger.md", LedgerMarkdownPage(d.problem, *d.ledger, ledger_figures));
  }
  if (d.options.html) {
    std::vector<std::string> figure_files;
    for (const FigureOutcome& f : figures) {
      if (f.ok) figure_files.push_back(f.name + ".svg");
    }
    const std::string error =
        WriteHtml(folder, "boundcheck certificate: " + d.problem.name, figure_files);
    if (html_error) *html_error = error;
  }
  return figures;
}

}  // namespace boundcheck::report
