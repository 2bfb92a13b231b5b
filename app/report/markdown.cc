#include "app/report/markdown.h"

#include <fmt/format.h>

#include <cctype>
#include <sstream>
#include <stdexcept>

#include "app/report/format.h"
#include "app/report/paper_citations.h"
#include "app/report/sections.h"
#include "app/report/verdict.h"

namespace boundcheck::report {

const std::vector<Section>& ReportSections() {
  static const std::vector<Section> kSections = {
      {kSummarySection, 2, "Summary", RenderSummary, false, /*numbered=*/false},
      {kPlantSection, 2, "Plant and settings", RenderPlantAndSettings},
      {kAssumptionsSection, 2, "Assumptions", RenderAssumptions},
      {kConstantsSection, 2, "Constants", RenderConstants},
      {kBmsbSection, 3, "BMSB certificate (assump:bmsb)", RenderBmsbCertificate},
      {kBoundCurvesSection, 2, "Bound curves", RenderBoundCurves},
      {kStabilityBoundSection, 3, "The stability bound on |X̄_τ|", RenderStabilityBound},
      {kEstimationBoundSection, 3, "The estimation error bound", RenderEstimationBound},
      {kStateNormSection, 3, "|X_t| (as in sec:sim)", RenderStateNorm},
      {kTrajectoriesSection, 3, "Sample trajectories", RenderTrajectories, false, true,
       [](const CertifyData& d) { return !d.options.uncontrolled; }},  // U_t = 0: nothing to show
      {kChecksSection, 2, "Checks", RenderChecks},
      {kOperatingCharacteristicSection, 3, "Operating characteristic of the probability checks",
       RenderOperatingCharacteristic, false, true, SectionHasAnytimeDesign},
      {kLedgerSection, 2, "Slack ledger (theorem:stability-bound-all-epsilon)", RenderLedger},
      {kFindingsSection, 2, "Paper findings", RenderPaperFindings},
      {kErrataSection, 2, "Errata applied", RenderErrata},
      {kReproducibilitySection, 2, "Reproducibility", RenderReproducibility},
      {kRunSection, 2, "This run (varies between runs)", RenderThisRun, /*run_specific=*/true},
  };
  return kSections;
}

namespace {

// The number of every section, in list order.
std::vector<std::string> SectionNumbers() {
  std::vector<std::string> out;
  int major = 0, minor = 0;
  for (const Section& s : ReportSections()) {
    if (!s.numbered) {
      out.push_back("");
    } else if (s.level == 2) {
      ++major;
      minor = 0;
      out.push_back(fmt::format("{}", major));
    } else {
      ++minor;
      out.push_back(fmt::format("{}.{}", major, minor));
    }
  }
  return out;
}

}  // namespace

std::string SectionNumber(std::string_view anchor) {
  static const std::vector<std::string> kNumbers = SectionNumbers();
  const std::vector<Section>& sections = ReportSections();
  for (std::size_t i = 0; i < sections.size(); ++i) {
    if (sections[i].anchor == anchor) return kNumbers[i];
  }
  throw std::logic_error(fmt::format("report: no section with anchor '{}'", anchor));
}

std::string SectionRef(std::string_view anchor) { return "section " + SectionNumber(anchor); }

std::string SectionHeadingText(std::string_view anchor) {
  for (const Section& s : ReportSections()) {
    if (s.anchor != anchor) continue;
    const std::string number = SectionNumber(anchor);
    // The paper's numbers beside its labels, as in the text (paper_citations.h).
    const std::string title = NumberPaperLabels(s.title);
    if (number.empty()) return title;
    return s.level == 2 ? fmt::format("{}. {}", number, title) : fmt::format("{} {}", number, title);
  }
  throw std::logic_error(fmt::format("report: no section with anchor '{}'", anchor));
}

std::string GfmSlug(std::string_view heading) {
  std::string out;
  for (const char c : heading) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x80 || std::isalnum(u) || c == '-' || c == '_') {
      out += static_cast<char>(u < 0x80 ? std::tolower(u) : u);
    } else if (c == ' ') {
      out += '-';
    }
  }
  return out;
}

std::string SectionLink(std::string_view anchor) {
  return fmt::format("[{}](#{})", SectionRef(anchor), GfmSlug(SectionHeadingText(anchor)));
}

std::string ModeName(const CertifyData& d) {
  return d.options.uncontrolled ? "uncontrolled (U_t = 0)" : "Algorithm 1 (alg:control-algorithm)";
}

std::string Tau0Text(const bounds::Quantities& q) {
  if (q.tau0_prime) return fmt::format("{}", *q.tau0_prime);
  if (q.tau0_prime_approx) return "~" + FormatNumber(*q.tau0_prime_approx);
  if (q.tau0_prime_outside_approx) {
    return fmt::format("— (no theorem ε); at ε = m_q/2 = {}: {}",
                       FormatNumber(*q.tau0_prime_outside_eps),
                       q.tau0_prime_outside ? fmt::format("{}", *q.tau0_prime_outside)
                                            : "~" + FormatNumber(*q.tau0_prime_outside_approx));
  }
  return "—";
}

void RenderFigure(const SectionInput& in, const std::string& name, MarkdownOut& out) {
  for (const FigureOutcome& f : in.figures) {
    if (f.name != name) continue;
    if (f.ok) {
      out.Line(fmt::format("![{}]({}.svg)", MarkdownLinkText(f.title), MarkdownLinkTarget(f.name)));
      out.Line();
      out.Line(fmt::format("Data: [`{0}.dat`]({0}.dat), script: [`{0}.gp`]({0}.gp).{1}", f.name,
                           f.error.empty() ? "" : " Note: " + MarkdownText(f.error) + "."));
    } else if (f.skipped) {
      out.Line(fmt::format("Figure `{}.svg` not drawn: {}.", f.name, MarkdownText(f.error)));
    } else {
      out.Line(fmt::format("**Figure `{}.svg` could not be made:** {}.", f.name,
                           MarkdownText(f.error)));
    }
    out.Line();
    return;
  }
  out.Line(fmt::format("**Figure `{}.svg` was not drawn.**", name));
  out.Line();
}

std::string RenderMarkdown(const CertifyData& d, const std::vector<FigureOutcome>& figures) {
  const SectionInput in{d, figures};
  MarkdownOut out;
  out.Line(fmt::format("# boundcheck certificate: {}", MarkdownText(d.problem.name)));
  out.Line();
  // The verdict line names check labels, which a merged shard carries: plain text.
  out.Line(fmt::format("**{}** (exit code {})", MarkdownText(VerdictLine(d)), ExitCodeOf(d)));
  out.Line();
  for (const Section& s : ReportSections()) {
    if (s.present != nullptr && !s.present(d)) continue;
    if (s.run_specific) out.Line(kRunSectionBegin);
    out.Line(std::string(s.level, '#') + " " + SectionHeadingText(s.anchor));
    out.Line();
    s.render(in, out);
    if (s.anchor == kSummarySection) {
      out.Line(fmt::format(
          "Paper: \"Stability Bounds for Learning-Based Adaptive Control of Discrete-Time "
          "Multi-Dimensional Stochastic Linear Systems with Input Constraints\" (Siriya, Zhu, "
          "Nešić, Pu). Claims are cited as the paper numbers them, with their LaTeX labels; the "
          "errata applied are listed in "
          "{}. Generated by `boundcheck certify` (docs/report.md explains every section); the "
          "details of every check are in [checks.md](checks.md).",
          SectionLink(kErrataSection)));
      out.Line();
    }
    if (s.run_specific) out.Line(kRunSectionEnd);
  }
  return GfmEscape(NumberPaperLabels(out.text()));
}

std::string StripRunSection(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string line, out;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line == kRunSectionBegin) inside = true;
    if (!inside) out += line + "\n";
    if (line == kRunSectionEnd) inside = false;
  }
  return out;
}

void RenderErrata(const SectionInput& in, MarkdownOut& out) {
  out.Line("From ../shared/paper/ERRATA.md; every number above uses the corrected forms.");
  out.Line();
  for (const auto& e : in.data.quantities.errata) {
    out.Line(fmt::format("- **{}** {}", e.id, e.summary));
  }
  out.Line();
}

void RenderReproducibility(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  out.Line(fmt::format("- boundcheck version: {}", BOUNDCHECK_VERSION));
  out.Line(
      fmt::format("- seed: {} (every number depends only on the plant file, the seed and the "
                  "settings; not on --threads)",
                  d.problem.simulation.seed));
  if (!d.problem.overrides.empty()) {
    std::string sets;
    for (const std::string& o : d.problem.overrides) sets += " --set " + MarkdownText(o);
    out.Line(fmt::format("- overrides:{} (applied in `plant.toml`, the plant file as used)", sets));
  }
  out.Line(fmt::format("- to reproduce, in this folder: {}", CodeSpan(CanonicalCommand(d))));
  if (d.simulation) {
    const sim::Result& r = d.simulation->result;
    out.Line(fmt::format("- simulation kernel: {}", MarkdownText(r.kernel)));
    if (r.fallbacks_frequent()) {
      out.Line(fmt::format(
          "- the certified fast estimate and gain fell back to the exact routines at {} of {} "
          "learning block starts ({:.3g} %): the same numbers, computed many times slower. A large "
          "|x0| does this (X_0 X_0^T keeps the Gram matrix ill-conditioned; docs/simulator.md, "
          "\"Fast certified path\")",
          r.fallback_solves, r.learning_block_starts(),
          100.0 * static_cast<double>(r.fallback_solves) / static_cast<double>(r.learning_block_starts())));
    }
  }
  out.Line(
      "- files: `report.md`, `results.json` (every number of this report), `plant.toml` (the "
      "plant file as used), and per figure `.svg`, `.dat`, `.gp`");
  out.Line();
}

void RenderThisRun(const SectionInput& in, MarkdownOut& out) {
  const CertifyData& d = in.data;
  if (d.options.deterministic) {
    out.Line(
        "Omitted (--deterministic): the command line as typed, git commit, machine, threads and "
        "run time are not recorded, so that regenerating this report changes it only where "
        "results change.");
    return;
  }
  // The command line as typed may hold anything (a backtick, a newline): one code
  // span that nothing in it can close (escape.h).
  out.Line(fmt::format("- command line: {}", CodeSpan(d.options.command_line)));
  out.Line(fmt::format("- git commit: {}", MarkdownText(d.run.git_commit)));
  out.Line(fmt::format("- machine: {}, {} hardware threads; {} threads used",
                       MarkdownText(d.run.machine), d.run.nproc, d.run.threads));
  out.Line(fmt::format(
      "- run time: {:.2f} s (bounds {:.2f} s, simulation {:.2f} s, checks {:.2f} s)",
      d.run.seconds_total, d.run.seconds_bounds, d.run.seconds_simulation, d.run.seconds_checks));
}

}  // namespace boundcheck::report
