#include "app/report/report_writer.h"

#include <fmt/format.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>

namespace boundcheck::report {

namespace {

std::string PandocExecutable() {
  const char* env = std::getenv("BOUNDCHECK_PANDOC");
  return env && *env ? env : "pandoc";
}

}  // namespace

std::string WriteHtml(const std::filesystem::path& folder, const std::string& title) {
  // --self-contained embeds the SVGs (data URIs), so report.html stands alone;
  // gfm input gives the headings GitHub's identifiers, which the report's
  // cross-references link to.
  const std::string command = fmt::format(
      "cd {} && {} --from gfm --to html5 --standalone --self-contained --metadata pagetitle={} "
      "--variable maxwidth=62em --output report.html report.md 2>&1",
      ShellWord(folder.string()), ShellWord(PandocExecutable()), ShellWord(title));
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return "cannot start pandoc";
  std::string output;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  if (status != 0 || !std::filesystem::exists(folder / "report.html")) {
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return fmt::format("pandoc ('{}') failed with exit status {}{}", PandocExecutable(), code,
                       output.empty() ? "" : ": " + output);
  }
  return "";
}

std::vector<FigureOutcome> WriteReportFiles(const CertifyData& d,
                                            const std::filesystem::path& folder,
                                            std::string* html_error) {
  std::vector<FigureOutcome> figures = DrawReportFigures(d, folder);
  WriteTextFile(folder / "plant.toml", d.plant_text);
  WriteTextFile(folder / "results.json", ResultsJson(d, figures).dump(1) + "\n");
  WriteTextFile(folder / "report.md", RenderMarkdown(d, figures));
  WriteTextFile(folder / "checks.md", RenderChecksMarkdown(d));
  if (d.options.html) {
    const std::string error = WriteHtml(folder, "boundcheck certificate: " + d.problem.name);
    if (html_error) *html_error = error;
  }
  return figures;
}

}  // namespace boundcheck::report
