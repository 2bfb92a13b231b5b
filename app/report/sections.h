#pragma once
// The sections of report.md as a list (docs/report.md): each section is an
// anchor, a heading level, a title and the function that writes its body.
// Sections are numbered when rendered (level 2: "3.", level 3: "3.1"), so
// adding one is one function plus one list entry, and prose refers to a
// section by its anchor (SectionRef), never by a number written by hand.

#include <string>
#include <string_view>
#include <vector>

#include "app/report/certify_run.h"
#include "app/report/escape.h"
#include "app/report/report_figures.h"

namespace boundcheck::report {

// Anchors of the sections that other text refers to.
inline constexpr std::string_view kSummarySection = "summary";
inline constexpr std::string_view kPlantSection = "plant-and-settings";
inline constexpr std::string_view kAssumptionsSection = "assumptions";
inline constexpr std::string_view kConstantsSection = "constants";
inline constexpr std::string_view kBmsbSection = "bmsb-certificate";
inline constexpr std::string_view kBoundCurvesSection = "bound-curves";
inline constexpr std::string_view kStabilityBoundSection = "stability-bound";
inline constexpr std::string_view kEstimationBoundSection = "estimation-bound";
inline constexpr std::string_view kStateNormSection = "state-norm";
inline constexpr std::string_view kTrajectoriesSection = "sample-trajectories";
inline constexpr std::string_view kChecksSection = "checks";
inline constexpr std::string_view kOperatingCharacteristicSection = "operating-characteristic";
inline constexpr std::string_view kLedgerSection = "slack-ledger";
inline constexpr std::string_view kFindingsSection = "paper-findings";
inline constexpr std::string_view kErrataSection = "errata";
inline constexpr std::string_view kReproducibilitySection = "reproducibility";
inline constexpr std::string_view kRunSection = "this-run";

// Writes Markdown lines.
class MarkdownOut {
 public:
  void Line(const std::string& s = "") { text_ += s + "\n"; }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// What a section reads.
struct SectionInput {
  const CertifyData& data;
  const std::vector<FigureOutcome>& figures;
};

struct Section {
  std::string_view anchor;
  int level;  // 2 (##) or 3 (###, numbered within the preceding level-2 section)
  std::string_view title;
  void (*render)(const SectionInput&, MarkdownOut&);  // the body (after the heading)
  bool run_specific = false;                          // between kRunSectionBegin and kRunSectionEnd
  bool numbered = true;                               // false: "## Title" (the summary)
  // Null: always in the report. Else the section is left out where it returns false (a
  // level-3 section last in its level-2 section, so that no other number moves).
  bool (*present)(const CertifyData&) = nullptr;
};

// The sections of report.md, in order.
const std::vector<Section>& ReportSections();

// "3.1" for the section with this anchor (throws std::logic_error for an
// anchor that is not in ReportSections()).
std::string SectionNumber(std::string_view anchor);
// "section 3.1" (plain text: the verdict line, which also goes to stdout).
std::string SectionRef(std::string_view anchor);
// "[section 3.1](#31-bmsb-certificate-assumpbmsb)": a link to the heading's
// GFM identifier (GitHub's and pandoc's gfm_auto_identifiers), for report.md.
std::string SectionLink(std::string_view anchor);
// The heading text of a section as rendered ("3.1 BMSB certificate (...)").
std::string SectionHeadingText(std::string_view anchor);
// GFM identifier of a heading text: lower case, spaces as '-', ASCII
// punctuation other than '-' and '_' dropped.
std::string GfmSlug(std::string_view heading);

// The section bodies (markdown_*.cc).
void RenderPlantAndSettings(const SectionInput& in, MarkdownOut& out);
void RenderAssumptions(const SectionInput& in, MarkdownOut& out);
void RenderConstants(const SectionInput& in, MarkdownOut& out);
void RenderBmsbCertificate(const SectionInput& in, MarkdownOut& out);
void RenderBoundCurves(const SectionInput& in, MarkdownOut& out);
void RenderStabilityBound(const SectionInput& in, MarkdownOut& out);
void RenderEstimationBound(const SectionInput& in, MarkdownOut& out);
void RenderStateNorm(const SectionInput& in, MarkdownOut& out);
void RenderTrajectories(const SectionInput& in, MarkdownOut& out);  // markdown_trajectories.cc
void RenderSummary(const SectionInput& in, MarkdownOut& out);
void RenderChecks(const SectionInput& in, MarkdownOut& out);
void RenderOperatingCharacteristic(const SectionInput& in, MarkdownOut& out);  // markdown_plan.cc
void RenderLedger(const SectionInput& in, MarkdownOut& out);  // markdown_ledger.cc (certify --ledger)
// Whether the run used the anytime design (the operating-characteristic section's present).
bool SectionHasAnytimeDesign(const CertifyData& d);
void RenderPaperFindings(const SectionInput& in, MarkdownOut& out);
void RenderErrata(const SectionInput& in, MarkdownOut& out);
void RenderReproducibility(const SectionInput& in, MarkdownOut& out);
void RenderThisRun(const SectionInput& in, MarkdownOut& out);

// Shared by the section bodies: the figure `name` with its data links, or
// why it is missing.
void RenderFigure(const SectionInput& in, const std::string& name, MarkdownOut& out);
// tau_0' as the report prints it: exact when it fits in 64 bits, else ~double.
std::string Tau0Text(const bounds::Quantities& q);
// "Algorithm 1 (alg:control-algorithm)" or "uncontrolled (U_t = 0)".
std::string ModeName(const CertifyData& d);

}  // namespace boundcheck::report
