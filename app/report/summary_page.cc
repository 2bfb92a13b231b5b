#include "app/report/summary_page.h"

#include <cmath>
#include <map>

#include <fmt/format.h>

#include "app/report/gnuplot_figure.h"
#include "app/report/report_writer.h"
#include "app/report/sections.h"
#include "app/report/summary_page_input.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/sim/simulator.h"
#include "lib/strings.h"

namespace boundcheck::report {
namespace fs = std::filesystem;

namespace {

fs::path Absolute(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::absolute(p, ec).lexically_normal();
  if (a.filename().empty() && a.has_parent_path()) a = a.parent_path();
  return a;
}

std::vector<double> Numbers(const nlohmann::json& a) {
  std::vector<double> out;
  if (!a.is_array()) return out;
  for (const auto& v : a) out.push_back(v.is_number() ? v.get<double>() : std::nan(""));
  return out;
}

std::string Num(const nlohmann::json& v) {
  if (v.is_number_unsigned()) return fmt::format("{}", v.get<std::uint64_t>());
  if (v.is_number_integer()) return fmt::format("{}", v.get<std::int64_t>());
  if (v.is_number()) return FormatNumber(v.get<double>());
  return "—";
}

std::string MatrixText(const nlohmann::json& rows) {
  std::string s = "[";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    s += i ? ", [" : "[";
    for (std::size_t j = 0; j < rows[i].size(); ++j) s += (j ? ", " : "") + Num(rows[i][j]);
    s += "]";
  }
  return s + "]";
}

std::string VectorText(const nlohmann::json& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Num(v[i]);
  return s + "]";
}

const nlohmann::json* Assumption(const nlohmann::json& results, const std::string& id) {
  for (const auto& a : results.at("bounds").at("assumptions")) {
    if (a.at("id") == id) return &a;
  }
  return nullptr;
}

std::string Label(const nlohmann::json& r) {
  std::string name = r.at("plant").at("name").get<std::string>();
  if (r.at("settings").at("mode") == sim::ToString(sim::Mode::kUncontrolled)) {
    name += " (uncontrolled)";
  }
  return name;
}

}  // namespace

SummaryFigure ParseSummaryFigure(const std::string& text) {
  const auto fail = [&]() -> SummaryFigure {
    throw InputError(fmt::format("--figure: '{}' must be NAME|TITLE|DIR[,DIR...]", text));
  };
  const std::size_t a = text.find('|');
  if (a == std::string::npos || a == 0) return fail();
  const std::size_t b = text.find('|', a + 1);
  if (b == std::string::npos || b + 1 >= text.size()) return fail();
  SummaryFigure f;
  f.name = text.substr(0, a);
  f.title = text.substr(a + 1, b - a - 1);
  if (!IsSafePlantName(f.name)) {  // it names files and reaches the figure script
    throw InputError(fmt::format("--figure: NAME '{}' must be 1 to {} letters, digits, '.', '_' or "
                                 "'-', not starting with '.'",
                                 PrintableText(f.name), kMaxNameLength));
  }
  std::string cur;
  for (char c : text.substr(b + 1) + ",") {
    if (c == ',') {
      if (!cur.empty()) f.reports.emplace_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (f.reports.empty()) return fail();
  return f;
}

std::vector<LoadedReport> LoadSummaryReports(const SummaryOptions& options) {
  std::vector<LoadedReport> out;
  std::map<std::string, bool> seen;
  for (const SummaryFigure& f : options.figures) {
    for (const fs::path& dir : f.reports) {
      const fs::path abs = Absolute(dir);
      if (seen[abs.string()]) continue;
      seen[abs.string()] = true;
      const fs::path file = abs / "results.json";
      std::error_code ec;
      if (!fs::exists(file, ec)) {
        throw InputError(fmt::format("summary: report folder '{}' has no readable results.json "
                                     "(run boundcheck certify first)",
                                     dir.string()));
      }
      LoadedReport r;
      r.folder = abs;
      // A regular file, size-capped, strict JSON (summary_page_input.h).
      r.results = ReadSummaryInput(file);
      // "boundcheck.results" version 1 (lib/json_output.h), or the format of earlier reports.
      const bool known_format =
          r.results.is_object() &&
          ((r.results.value("format", "") == "boundcheck.results" && r.results.value("version", nlohmann::json()) == 1) ||
           r.results.value("format", "") == "boundcheck-certify/1");
      if (!known_format ||
          !r.results.contains("simulation") || !r.results.at("simulation").is_object()) {
        throw InputError(fmt::format("summary: '{}' is not a boundcheck.results report with a "
                                     "simulation",
                                     file.string()));
      }
      ValidateSummaryInput(r.results, file.string());
      out.push_back(std::move(r));
    }
  }
  return out;
}

std::string WriteSummary(const SummaryOptions& options, const std::vector<LoadedReport>& reports,
                         const fs::path& folder, const fs::path& link_base) {
  std::map<std::string, const LoadedReport*> by_folder;
  for (const LoadedReport& r : reports) by_folder[r.folder.string()] = &r;
  const fs::path base = Absolute(link_base);
  const auto link = [&](const LoadedReport& r) {
    const fs::path rel = r.folder.lexically_relative(base);
    // The folder names are the user's (anything but '/' and NUL): the link text and
    // its destination through their escapers (escape.h).
    return fmt::format("[{}]({})", MarkdownLinkText(Label(r.results)),
                       MarkdownLinkTarget((rel / "report.md").generic_string()));
  };

  std::string md;
  const auto line = [&md](const std::string& s = "") { md += s + "\n"; };
  // The title, the paragraphs and the figure titles are plain text (escape.h).
  line("# " + MarkdownText(options.title));
  line();
  for (const std::string& p : options.intro) {
    line(MarkdownText(p));
    line();
  }

  // Assumptions of every plant.
  line("## The assumptions of the theorem, plant by plant");
  line();
  line("| report | x_0 | Σ_W | u_max, C | theorem applies | assump:large-sat-level margin | "
       "D/‖R_*^†‖ | M_V̄ + M_W̄ | smallest u_max (C fixed) | smallest u_max (C/u_max fixed) |");
  line("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
  int failing_a3 = 0;
  std::vector<std::string> failing_lines;
  for (const LoadedReport& r : reports) {
    const nlohmann::json& j = r.results;
    const nlohmann::json& Q = j.at("bounds").at("quantities");
    const nlohmann::json& plant = j.at("plant");
    const nlohmann::json* a3 = Assumption(j, "assump:large-sat-level");
    const bool a3_holds = a3 && a3->at("holds").get<bool>();
    if (!a3_holds) ++failing_a3;
    const double norm_R_pinv = Q.value("norm_R_pinv", std::nan(""));
    const double D = plant.at("D").get<double>();
    const double mv = Q.at("M_Vbar").is_number() ? Q.at("M_Vbar").get<double>() : std::nan("");
    const double mw = Q.at("M_Wbar").is_number() ? Q.at("M_Wbar").get<double>() : std::nan("");
    const std::string ratio_text =
        Q.at("min_u_max_fixed_ratio").is_number() ? Num(Q.at("min_u_max_fixed_ratio")) : "none";
    line(fmt::format("| {} | {} | {} | {}, {} | {} | {} | {} | {} | {} | {} |", Cell(link(r)),
                     VectorText(plant.at("x0")), MatrixText(plant.at("Sigma_W")), Num(plant.at("u_max")),
                     Num(plant.at("C")), j.at("status").at("theorem_applies").get<bool>() ? "yes" : "**no**",
                     a3 && a3->at("margin").is_number() ? Num(a3->at("margin")) : "—",
                     FormatNumber(D / norm_R_pinv), FormatNumber(mv + mw), Num(Q.at("min_u_max_fixed_C")),
                     ratio_text));
    std::vector<std::string> fails;
    for (const auto& a : j.at("bounds").at("assumptions")) {
      if (!a.at("holds").get<bool>()) {
        fails.push_back(a.at("margin").is_number()
                            ? fmt::format("{} (margin {})", MarkdownText(a.at("id").get<std::string>()),
                                          Num(a.at("margin")))
                            : MarkdownText(a.at("id").get<std::string>()));
      }
    }
    if (!fails.empty()) {
      std::string s = fmt::format("- {}: {}", MarkdownText(Label(j)), Join(fails, "; "));
      if (!a3_holds && Q.at("min_u_max_fixed_C").is_number()) {
        s += fmt::format(". assump:large-sat-level would hold for u_max > {} with C = {} fixed",
                         Num(Q.at("min_u_max_fixed_C")), Num(plant.at("C")));
      }
      failing_lines.push_back(s + ".");
    }
  }
  line();
  if (failing_a3 > 0) {
    line(fmt::format("**{} of the {} plants do not satisfy assump:large-sat-level** "
                     "(D/‖R_*^†‖ > M_V̄ + M_W̄), so the theorem's bound does not apply to them; their "
                     "simulations show what Algorithm 1 does outside the theorem.",
                     failing_a3, reports.size()));
  } else {
    line(fmt::format("All {} plants satisfy assump:large-sat-level.", reports.size()));
  }
  line();
  if (!failing_lines.empty()) {
    line("Failing assumptions:");
    line();
    for (const std::string& s : failing_lines) line(s);
    line();
  }

  // Paper findings: checks of the paper's printed forms, apart from the
  // plants' verdicts (verdict.h).
  line("## Paper findings (about the paper, not the plants)");
  line();
  line("Checks of forms as printed in the paper, before the errata (e.g. ERRATA E5, "
       "lemma:bound-time-stable/printed); they never decide a plant's verdict or exit code.");
  line();
  line("| report | exit code | check of a printed form | verdict |");
  line("| --- | --- | --- | --- |");
  for (const LoadedReport& r : reports) {
    const nlohmann::json& status = r.results.at("status");
    const nlohmann::json none = nlohmann::json::array();
    const nlohmann::json& findings = status.contains("paper_findings") ? status.at("paper_findings") : none;
    if (findings.empty()) {
      line(fmt::format("| {} | {} | none run | — |", Cell(link(r)), Num(status.at("exit_code"))));
    }
    for (const auto& f : findings) {
      line(fmt::format("| {} | {} | {} | {} |", Cell(link(r)), Num(status.at("exit_code")),
                       Cell(MarkdownText(f.at("claim").get<std::string>())),
                       Cell(MarkdownText(f.at("verdict").get<std::string>()))));
    }
  }
  line();

  // Figures.
  for (const SummaryFigure& f : options.figures) {
    line("## " + MarkdownText(f.title));
    line();
    Figure fig;
    fig.title = f.title;
    fig.xlabel = "t";
    fig.ylabel = "|X_t|";
    std::vector<const LoadedReport*> members;
    for (const fs::path& dir : f.reports) members.push_back(by_folder.at(Absolute(dir).string()));
    int color = 1;
    for (const LoadedReport* r : members) {
      const nlohmann::json& sn = r->results.at("simulation").at("state_norm");
      const std::vector<double> t = Numbers(sn.at("t"));
      fig.series.push_back({Label(r->results) + " median", t, Numbers(sn.at("median")), "lines", 1, color});
      fig.series.push_back({Label(r->results) + " 90th pct", t, Numbers(sn.at("p90")), "lines", 2, color});
      color = color % 8 + 1;
    }
    const FigureResult fr = DrawSvg(fig, (folder / (f.name + ".svg")).string());
    if (fr.ok) {
      line(fmt::format("![{}]({}.svg)", MarkdownLinkText(f.title), MarkdownLinkTarget(f.name)));
      line();
      line(fmt::format("Data: [`{0}.dat`]({0}.dat), script: [`{0}.gp`]({0}.gp).", f.name));
    } else {
      line(fmt::format("**Figure `{}.svg` could not be made:** {}.", f.name, MarkdownText(fr.error)));
    }
    line();
    line("Solid: median of |X_t| across trials; dashed: 90th percentile (exact order statistics).");
    line();
    line("| report | mode | trials | horizon T | median \\|X_T\\| | 90th percentile \\|X_T\\| | max \\|U_t\\| |");
    line("| --- | --- | --- | --- | --- | --- | --- |");
    for (const LoadedReport* r : members) {
      const nlohmann::json& s = r->results.at("simulation");
      const nlohmann::json& sn = s.at("state_norm");
      line(fmt::format("| {} | {} | {} | {} | {} | {} | {} |", Cell(link(*r)),
                       Cell(MarkdownText(s.at("mode").get<std::string>())),
                       Num(s.at("trials")), Num(s.at("horizon")), Num(sn.at("median").back()),
                       Num(sn.at("p90").back()), Num(s.at("max_control_norm"))));
    }
    line();
  }
  line("Generated by `boundcheck summary` from the results.json of the reports linked above "
       "(docs/report.md).");
  md = GfmEscape(md);
  WriteTextFile(folder / "report.md", md);
  return md;
}

}  // namespace boundcheck::report
