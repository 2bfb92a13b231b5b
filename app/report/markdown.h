#pragma once
// report.md of a certify report (docs/report.md): the title, the verdict and
// the sections of sections.h, numbered as they are rendered.

#include <string>
#include <vector>

#include "app/report/certify_run.h"
#include "app/report/report_figures.h"

namespace boundcheck::report {

inline constexpr const char* kRunSectionBegin = "<!-- run-specific section: begin -->";
inline constexpr const char* kRunSectionEnd = "<!-- run-specific section: end -->";

std::string RenderMarkdown(const CertifyData& data, const std::vector<FigureOutcome>& figures);

// checks.md, beside report.md: each check's notes, family-wise decision,
// violating trials and points (the table of verdicts stays in report.md).
std::string RenderChecksMarkdown(const CertifyData& data);

// `markdown` without the lines from kRunSectionBegin to kRunSectionEnd.
std::string StripRunSection(const std::string& markdown);

}  // namespace boundcheck::report
