#pragma once
// The certificate report of `boundcheck certify PLANT.toml` (docs/report.md):
// everything the paper says about one plant, set against what was observed.
//
// Flow (each step only after the previous one succeeded, so bad input writes
// nothing):
//   1. ValidateCertifyOptions     options and check labels, before any work
//                                 (certify_run.h);
//   2. RunCertify                 bounds, bound curves, the Monte Carlo of
//                                 Algorithm 1, the registered checks and the
//                                 run's provenance, all in memory (certify_run.h);
//   3. WriteReportFiles           into a folder (the caller stages it with
//                                 report::StagedDirectory): report.md
//                                 (markdown.h), results.json (results_json.h),
//                                 plant.toml (the plant file as used, byte for
//                                 byte) and the figures (report_figures.h: SVG, with
//                                 the .dat and .gp they were drawn from).
//
// Determinism: report.md and results.json are functions of the plant file and
// the options (not of --threads, the output folder or the machine), except for
// the one section between kRunSectionBegin and kRunSectionEnd (command line as
// typed, git commit, machine, threads, run time; results.json: key "run").
// With CertifyOptions::deterministic that section says only that it was
// omitted (and "run" is null): the committed reports are made that way, so a
// regenerated report diffs only where results changed. Numbers are printed
// with fixed formats (format.h) and rounded to 10 significant digits in
// results.json.
//
// The verdict and exit code: verdict.h.

#include <filesystem>
#include <string>
#include <vector>

#include "app/report/certify_run.h"
#include "app/report/report_figures.h"
#include "app/report/format.h"
#include "app/report/markdown.h"
#include "app/report/results_json.h"
#include "app/report/verdict.h"

namespace boundcheck::report {

// Step 3: figures, report.md, checks.md, results.json and plant.toml into
// `folder`, and with CertifyOptions::html report.html (figures inline).
// Throws InputError when a file cannot be written. report.html that cannot be
// made (pandoc missing or failing) is not an error of the run: the reason is
// put in `*html_error` (when given), like a figure that could not be made.
std::vector<FigureOutcome> WriteReportFiles(const CertifyData& data,
                                            const std::filesystem::path& folder,
                                            std::string* html_error = nullptr);

// Converts `folder`/report.md to `folder`/report.html with pandoc >= 2.15
// (Debian's; BOUNDCHECK_PANDOC selects the executable): GFM in, standalone HTML
// out. Sandboxed (docs/report.md, "report.html"): pandoc runs twice with
// --sandbox and without a shell (RunProgram), GFM to its JSON document and
// that document to HTML, in a private temporary folder; between the two,
// SafeHtmlDocument (escape.h) removes every raw HTML element, every link to a
// javascript:/data:/file: URL and every image but the report's figures, which
// it embeds itself as data URIs (`figure_files`: the SVG files of `folder` the
// report drew). pandoc therefore reads report.md and its own document only,
// never an image or any other file a link names, and fetches nothing. Returns
// "" or why it failed.
std::string WriteHtml(const std::filesystem::path& folder, const std::string& title,
                      const std::vector<std::string>& figure_files);

}  // namespace boundcheck::report
