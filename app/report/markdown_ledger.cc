// Section "Slack ledger (theorem:stability-bound-all-epsilon)" of report.md (sections.h;
// docs/ledger.md), the terminal table of `boundcheck ledger` and the summary's sentence
// (markdown_ledger.h). Presentation only: every number comes from ledger::LedgerResult.
#include "app/report/markdown_ledger.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "app/report/format.h"
#include "app/report/ledger_figures.h"
#include "app/report/sections.h"
#include "lib/strings.h"

namespace boundcheck::report {

// File-local helpers in a named namespace: app/ compiles in unity batches.
namespace markdown_ledger {
namespace {

using ledger::ChainState;
using ledger::LedgerResult;
using ledger::LedgerRow;
using ledger::LinkId;
using ledger::Substitute;
using ledger::SubstituteClass;

// The link's name in prose (the summary sentence, the substitutes list).
const char* LinkName(LinkId id) {
  switch (id) {
    case LinkId::kBmsb: return "The BMSB selection";
    case LinkId::kGramUpper: return "The Gram-matrix upper bound";
    case LinkId::kEstimConstants: return "The constant c_err";
    case LinkId::kUnionT: return "The union over T";
    case LinkId::kEstimEnvelope: return "The estimation envelope";
    case LinkId::kCeError: return "The control-error chain";
    case LinkId::kNoiseJoint: return "The noise split";
    case LinkId::kNominalDrift: return "The nominal drift";
    case LinkId::kDriftCe: return "The control error in the drift";
    case LinkId::kEpsUniform: return "The ε-uniformisation";
    case LinkId::kGrowth: return "The worst-case growth";
    case LinkId::kFoldK: return "Folding into Kλ^τ";
    case LinkId::kMarkov: return "The Markov step";
    case LinkId::kBoundTime: return "The burn-in bound";
  }
  return "";
}

const char* ClassName(SubstituteClass c) {
  switch (c) {
    case SubstituteClass::kSound: return "sound (proved)";
    case SubstituteClass::kCalibrated: return "calibrated (fresh-trial validated)";
    case SubstituteClass::kExtrapolated: return "extrapolated (stated assumption)";
    case SubstituteClass::kOracle: return "oracle (searched or point value: never a bound)";
    case SubstituteClass::kUser: return "user-given (unproven)";
  }
  return "";
}

std::string MainLabel(const ledger::LinkInfo& info) {
  return info.labels.empty() ? std::string() : info.labels.front();
}

// The substitute a row shows: the one the calibrated chain uses, else the safe chain's,
// else the oracle's, else the first one (nullptr when there is none).
const Substitute* Shown(const LedgerRow& r) {
  for (const char* chain : {"calibrated", "safe", "oracle"}) {
    const auto it = r.used.find(chain);
    if (it != r.used.end() && it->second >= 0 &&
        static_cast<std::size_t>(it->second) < r.substitutes.size()) {
      return &r.substitutes[static_cast<std::size_t>(it->second)];
    }
  }
  return r.substitutes.empty() ? nullptr : &r.substitutes.front();
}

std::string SubstituteText(const LedgerRow& r) {
  const Substitute* s = Shown(r);
  if (s == nullptr) return r.choice.mode == ledger::LinkMode::kOff ? "off" : "—";
  return fmt::format("{} ({})", FormatNumber(s->value), ToString(s->cls));
}

// A d log10 as the tables print it: "—" when the quantity did not move (or is undefined).
std::string D(double d) {
  if (!std::isfinite(d)) return "—";
  if (d == 0.0) return "—";
  return fmt::format("{:+.2f}", d);
}

// The five quantities of an effect, in column order.
std::vector<double> DValues(const ChainState& d) {
  return {d.T0.approx, d.tau0_prime_approx, d.log_K, d.bound_at_tau, d.tau_informative};
}

std::vector<std::string> DCells(const std::optional<ledger::Effect>& e) {
  if (!e) return {"—", "—", "—", "—", "—"};
  std::vector<std::string> out;
  for (double d : DValues(e->d_log10)) out.push_back(D(d));
  return out;
}

std::string Count(const ledger::ExactCount& c) {
  return c.fits_uint64 ? std::to_string(c.value) : "~" + FormatNumber(c.approx);
}

// The states of a chain: the baseline, then one per step.
std::vector<const ChainState*> States(const LedgerResult& r, const ledger::Chain& c) {
  std::vector<const ChainState*> out{&r.baseline};
  for (const ChainState& s : c.steps) out.push_back(&s);
  return out;
}

double Log10Ratio(double now, double before) {
  return (now > 0 && before > 0) ? std::log10(now) - std::log10(before) : std::nan("");
}

// Table 1's cells of one row.
std::vector<std::string> Table1Row(const LedgerRow& r) {
  std::vector<std::string> cells = {
      std::string("`") + ToString(r.info.id) + "`",
      Join(r.info.labels, ", "),
      r.constant,
      FormatNumber(r.paper_value),
      SubstituteText(r),
      FormatNumber(r.link_slack),
      fmt::format("{} / {}", FormatNumber(r.elasticity_tau0), FormatNumber(r.elasticity_logK))};
  for (std::string& c : DCells(r.one_at_a_time)) cells.push_back(c);
  for (std::string& c : DCells(r.cumulative)) cells.push_back(c);
  return cells;
}

// A plain-text table: columns padded to their widest cell (code points).
std::string TextTable(const std::vector<std::string>& header,
                      const std::vector<std::vector<std::string>>& rows) {
  const auto width = [](const std::string& s) {
    std::size_t n = 0;
    for (unsigned char c : s) n += (c & 0xC0) != 0x80;  // UTF-8 lead bytes
    return n;
  };
  std::vector<std::size_t> w(header.size(), 0);
  for (std::size_t i = 0; i < header.size(); ++i) w[i] = width(header[i]);
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size() && i < w.size(); ++i) w[i] = std::max(w[i], width(row[i]));
  }
  const auto line = [&](const std::vector<std::string>& row) {
    std::string s;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const std::string cell = i < row.size() ? row[i] : "";
      s += cell + std::string(w[i] - std::min(w[i], width(cell)) + (i + 1 < w.size() ? 2 : 0), ' ');
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s + "\n";
  };
  std::string out = line(header);
  std::size_t total = 0;
  for (std::size_t x : w) total += x + 2;
  out += std::string(total - 2, '-') + "\n";
  for (const auto& row : rows) out += line(row);
  return out;
}

void MarkdownTable(const std::vector<std::string>& header,
                   const std::vector<std::vector<std::string>>& rows, MarkdownOut& out) {
  std::string h = "|", sep = "|";
  for (const std::string& c : header) {
    h += " " + Cell(c) + " |";
    sep += " --- |";
  }
  out.Line(h);
  out.Line(sep);
  for (const auto& row : rows) {
    std::string s = "|";
    for (const std::string& c : row) s += " " + Cell(c) + " |";
    out.Line(s);
  }
  out.Line();
}

const std::vector<std::string> kTable1Header = {
    "link", "labels", "constant", "paper value", "substitute (class)", "link slack",
    "elasticity τ_0' / ln K", "one: ΔT_0", "one: Δτ_0'", "one: Δln K", "one: ΔB(τ*)",
    "one: Δτ_inf", "cum.: ΔT_0", "cum.: Δτ_0'", "cum.: Δln K", "cum.: ΔB(τ*)", "cum.: Δτ_inf"};

const std::vector<std::string> kTable2Header = {"step", "link (class)", "ε", "T_0(δ/2)", "τ_0'",
                                                "ln K", "B(τ*)", "τ_inf", "Δτ_0'", "ΔB(τ*)"};

std::vector<std::vector<std::string>> Table2Rows(const LedgerResult& r, const ledger::Chain& c) {
  std::vector<std::vector<std::string>> rows;
  const std::vector<const ChainState*> states = States(r, c);
  for (std::size_t i = 0; i < states.size(); ++i) {
    const ChainState& s = *states[i];
    std::string link = "paper (baseline)";
    std::string dt = "", db = "";
    if (i > 0) {
      const std::size_t k = i - 1;
      link = fmt::format("`{}` ({})", ToString(c.links[k]),
                         k < c.classes.size() ? ToString(c.classes[k]) : "?");
      dt = D(Log10Ratio(s.tau0_prime_approx, states[i - 1]->tau0_prime_approx));
      db = D(Log10Ratio(s.bound_at_tau, states[i - 1]->bound_at_tau));
    }
    rows.push_back({std::to_string(i), link, FormatNumber(s.epsilon), Count(s.T0_half_delta),
                    Count(s.tau0_prime), FormatNumber(s.log_K), FormatNumber(s.bound_at_tau),
                    FormatNumber(s.tau_informative), dt, db});
  }
  if (r.observed_quantile_at_tau && !states.empty()) {
    rows.push_back({"—", "`markov`: observed (1 − δ)-quantile", "", "", "", "",
                    FormatNumber(*r.observed_quantile_at_tau), "", "",
                    D(Log10Ratio(*r.observed_quantile_at_tau, states.back()->bound_at_tau))});
  }
  return rows;
}

const std::vector<std::string> kQuantities = {"T0", "tau0_prime", "log_K", "bound_at_tau",
                                              "tau_informative"};

std::vector<std::vector<std::string>> ShapleyRows(const ledger::Shapley& s) {
  std::vector<std::string> groups;
  for (const auto& [quantity, by_group] : s.d_log10) {
    for (const auto& [group, value] : by_group) {
      if (std::find(groups.begin(), groups.end(), group) == groups.end()) groups.push_back(group);
    }
  }
  // Branches in their enum order, then anything else (links, for --shapley-links).
  std::vector<std::string> ordered;
  for (ledger::Branch b : {ledger::Branch::kEstimation, ledger::Branch::kPerturbation,
                           ledger::Branch::kDrift, ledger::Branch::kAssembly,
                           ledger::Branch::kTerminal}) {
    if (std::find(groups.begin(), groups.end(), ToString(b)) != groups.end()) ordered.push_back(ToString(b));
  }
  for (const std::string& g : groups) {
    if (std::find(ordered.begin(), ordered.end(), g) == ordered.end()) ordered.push_back(g);
  }
  std::vector<std::vector<std::string>> rows;
  const auto value = [&s](const std::string& quantity, const std::string& group) {
    const auto q = s.d_log10.find(quantity);
    if (q == s.d_log10.end()) return std::string("—");
    const auto g = q->second.find(group);
    return g == q->second.end() ? std::string("—") : D(g->second);
  };
  for (const std::string& g : ordered) {
    std::vector<std::string> row{g};
    for (const std::string& q : kQuantities) row.push_back(value(q, g));
    rows.push_back(row);
  }
  std::vector<std::string> total{"total"};
  for (const std::string& q : kQuantities) {
    const auto t = s.total.find(q);
    total.push_back(t == s.total.end() ? "—" : D(t->second));
  }
  rows.push_back(total);
  return rows;
}

const std::vector<std::string> kShapleyHeader = {"branch", "ΔT_0", "Δτ_0'", "Δln K", "ΔB(τ*)",
                                                 "Δτ_inf"};

std::vector<std::vector<std::string>> FactorRows(const ledger::StaticFactors& f) {
  const auto l = [](double v) { return fmt::format("{:+.2f}", v); };
  return {{"c_err²", l(f.terms.c_err2), "`estim-constants` (prop:estim-bound)"},
          {"σ² (variance proxy, E4)", l(f.terms.sigma2), "the noise scale"},
          {"p⁻²", l(f.terms.p_inv2), "`bmsb` (assump:bmsb)"},
          {"λ_min(Γ_sb)⁻¹", l(f.terms.lambda_min_inv), "`bmsb` (assump:bmsb)"},
          {"ε⁻²", l(f.terms.eps_inv2), "`ce-error` … `drift-ce` (through ε_max)"},
          {fmt::format("L(T_ε) = {}", FormatNumber(f.L)), l(f.terms.L),
           "`gram-upper`, `union-T`, `bmsb`, `markov` (below)"},
          {"κ⁻¹", l(f.terms.kappa_inv), ""},
          {"log10 of their product", l(f.log10_tau0_prime),
           f.T0_binds ? "T_0(δ/2)/κ binds instead: τ_0' is not this product" : "= log10 τ_0' (up to the ceiling)"}};
}

std::vector<std::vector<std::string>> LPartRows(const ledger::StaticFactors& f) {
  const auto v = [](double x) { return FormatNumber(x); };
  return {{"union over T, 2(N+1) ln(T+1)", v(f.L_parts.union_T), "`union-T`"},
          {"moment growth, N ln f_2(T)", v(f.L_parts.moment_growth), "`gram-upper`"},
          {"−ln det Γ_sb", v(f.L_parts.log_det_Gamma_inv), "`bmsb`"},
          {"covering, n + N ln(c_p/p)", v(f.L_parts.covering), "`estim-constants`"},
          {"δ/2, (N+1) ln(2c/δ)", v(f.L_parts.delta), "`markov`"}};
}

std::string ValidationText(const Substitute& s) {
  if (!s.validation) return "";
  const ledger::Validation& v = *s.validation;
  return fmt::format("; validated on {} fresh trials: {} violations, Clopper–Pearson [{}, {}], {}",
                     v.trials, v.violations, FormatNumber(v.lower), FormatNumber(v.upper), v.verdict);
}

// What every substitute rests on, one line each (Markdown list items or text lines).
std::vector<std::string> SubstituteLines(const LedgerResult& r, bool markdown) {
  std::vector<std::string> out;
  const auto text = [markdown](const std::string& s) { return markdown ? MarkdownText(s) : s; };
  for (const LedgerRow& row : r.rows) {
    const std::string id = markdown ? fmt::format("`{}`", ToString(row.info.id)) : ToString(row.info.id);
    for (const Substitute& s : row.substitutes) {
      std::string line = fmt::format(
          "{} ({}): {} — class {}, {}; value {}", id, text(MainLabel(row.info)), text(s.method),
          ToString(s.cls), ClassName(s.cls), FormatNumber(s.value));
      if (!s.assumption.empty()) line += "; rests on: " + text(s.assumption);
      if (!s.valid_on.empty()) line += "; valid on " + text(s.valid_on);
      if (s.level > 0) line += fmt::format("; level α_i = {}", FormatNumber(s.level));
      line += text(ValidationText(s));
      if (s.validation && s.validation->verdict == "FAIL") {
        line += markdown ? " — **refused: not used in any chain**" : " — refused: not used in any chain";
      }
      out.push_back(line);
    }
    if (!row.note.empty()) out.push_back(fmt::format("{}: {}", id, text(row.note)));
  }
  return out;
}

const char* kCertificateSentence =
    "The paper's chain (the baseline, every link at its paper value: the numbers of `bounds`) "
    "stays the certificate. Every other number here is a counterfactual: with class S "
    "substitutes only it is still a theorem; with C it holds with the confidence stated below "
    "over the ledger's own simulation; X adds a stated assumption; O (searched values, the "
    "unsafe direction) and U (user-given) are never a bound.";

std::string HeadlineText(const LedgerResult& r) {
  std::string name;
  const ledger::Chain* c = HeadlineChain(r, &name);
  if (c == nullptr) return "";
  const ChainState& f = c->final_state;
  std::string s = fmt::format(
      "The {} chain ends at τ_0' = {} (from {}) and B(τ* = {}) = {} (from {})", name,
      Count(f.tau0_prime), Count(r.baseline.tau0_prime), FormatNumber(r.tau_star),
      FormatNumber(f.bound_at_tau), FormatNumber(r.baseline.bound_at_tau));
  if (r.observed_quantile_at_tau) {
    s += fmt::format(", against a simulated (1 − δ)-quantile of {}", FormatNumber(*r.observed_quantile_at_tau));
  }
  return s + ".";
}

}  // namespace
}  // namespace markdown_ledger

std::string LedgerSummarySentence(const ledger::LedgerResult& r) {
  using namespace markdown_ledger;
  const LedgerRow* best = nullptr;
  double best_d = 0.0;
  for (const LedgerRow& row : r.rows) {
    const Substitute* s = Shown(row);
    if (s == nullptr || !row.one_at_a_time) continue;
    if (s->cls == SubstituteClass::kOracle || s->cls == SubstituteClass::kUser) continue;
    const double d = row.one_at_a_time->d_log10.tau0_prime_approx;
    if (std::isfinite(d) && d < best_d) {
      best_d = d;
      best = &row;
    }
  }
  if (best == nullptr) return "";
  const double total = r.baseline.tau0_prime_approx > 0 ? std::log10(r.baseline.tau0_prime_approx) : 0.0;
  return fmt::format("{} of {} costs {:.1f} of the {:.1f} orders of τ_0' (class {}, one at a time). {}",
                     LinkName(best->info.id), MainLabel(best->info), -best_d, total,
                     ToString(Shown(*best)->cls), HeadlineText(r));
}

void WriteLedgerMarkdown(const ledger::LedgerResult& r, const std::vector<FigureOutcome>& figures,
                         MarkdownOut& out) {
  using namespace markdown_ledger;
  out.Line(
      "Where the orders of magnitude of the theorem's bound go, link by link along its proof "
      "(docs/ledger.md): each link's constant is replaced by a substitute, one at a time and "
      "cumulatively in proof order, and the chain is evaluated again by the same functions as "
      "the paper's numbers. Δ columns are log10 of the ratio to the baseline (one at a time) or "
      "to the step before (cumulative); \"—\" means unchanged.");
  out.Line();
  out.Line(MarkdownText(kCertificateSentence));
  out.Line();
  const std::string summary = LedgerSummarySentence(r);
  if (!summary.empty()) {
    out.Line(MarkdownText(summary));
    out.Line();
  }
  out.Line(fmt::format("**Table 1.** The links (τ* = {} blocks; ε policy {}).",
                       FormatNumber(r.tau_star), ToString(r.settings.eps_policy)));
  out.Line();
  std::vector<std::vector<std::string>> rows;
  for (const LedgerRow& row : r.rows) rows.push_back(Table1Row(row));
  MarkdownTable(kTable1Header, rows, out);
  for (const auto& [name, chain] : r.chains) {
    out.Line(fmt::format("**Table 2 ({}).** The running values of the {} chain.", MarkdownText(name),
                         MarkdownText(name)));
    out.Line();
    MarkdownTable(kTable2Header, Table2Rows(r, chain), out);
  }
  out.Line("**Table 3.** Shapley values by branch (order-free; they sum to the total).");
  out.Line();
  MarkdownTable(kShapleyHeader, ShapleyRows(r.shapley), out);
  if (r.shapley_links) {
    out.Line("**Table 3b.** Shapley values by link.");
    out.Line();
    std::vector<std::string> header = kShapleyHeader;
    header[0] = "link";
    MarkdownTable(header, ShapleyRows(*r.shapley_links), out);
  }
  out.Line("**Static factors of τ_0'** (design §1.4; no simulation): log10 of each factor.");
  out.Line();
  MarkdownTable({"factor", "log10", "link"}, FactorRows(r.factors), out);
  MarkdownTable({"part of L(T_ε)", "nats", "link"}, LPartRows(r.factors), out);
  RenderFigure(SectionInput{CertifyData{}, figures}, kLedgerWaterfallFigure, out);
  RenderFigure(SectionInput{CertifyData{}, figures}, kLedgerTornadoFigure, out);
  out.Line("**The substitutes and what each rests on.**");
  out.Line();
  for (const std::string& line : SubstituteLines(r, true)) out.Line("- " + line);
  out.Line();
  out.Line(fmt::format("Confidence: {} (α total {}).", MarkdownText(r.confidence.statement),
                       FormatNumber(r.confidence.alpha_total)));
  if (r.confidence.extrapolation_needed) {
    out.Line();
    out.Line(MarkdownText(fmt::format(
        "Extrapolated by a factor {} beyond the simulated horizon, assuming: {}. Diagnostic: {}.",
        FormatNumber(r.confidence.extrapolation_factor), r.confidence.extrapolation_assumption,
        r.confidence.extrapolation_diagnostic)));
  }
  if (r.validation_failed) {
    out.Line();
    out.Line("**A calibrated substitute failed its fresh-trial validation** (exit code 1): it was "
             "refused and no chain uses it.");
  }
  out.Line();
  for (const std::string& n : r.notes) out.Line("- " + MarkdownText(n));
  if (!r.notes.empty()) out.Line();
}

std::string LedgerMarkdownPage(const Problem& problem, const ledger::LedgerResult& r,
                               const std::vector<FigureOutcome>& figures) {
  MarkdownOut out;
  out.Line(fmt::format("# Slack ledger (theorem:stability-bound-all-epsilon): {}",
                       MarkdownText(problem.name)));
  out.Line();
  WriteLedgerMarkdown(r, figures, out);
  return GfmEscape(out.text());
}

std::string LedgerText(const Problem& problem, const ledger::LedgerResult& r) {
  using namespace markdown_ledger;
  std::string s = fmt::format(
      "boundcheck ledger: plant {} ({}), theorem:stability-bound-all-epsilon, tau* = {} blocks, "
      "eps policy {}\n\n",
      problem.name, problem.source_path, FormatNumber(r.tau_star), ToString(r.settings.eps_policy));
  s += std::string(kCertificateSentence) + "\n\n";
  const std::string summary = LedgerSummarySentence(r);
  if (!summary.empty()) s += summary + "\n\n";
  // Table 1 in two parts (a terminal is narrower than a report).
  std::vector<std::vector<std::string>> what, one_cum;
  for (const LedgerRow& row : r.rows) {
    std::vector<std::string> cells = Table1Row(row);
    cells[0] = ToString(row.info.id);
    what.push_back({cells[0], MainLabel(row.info), cells[2], cells[3], cells[4], cells[5], cells[6]});
    std::vector<std::string> d{cells[0]};
    for (std::size_t i = 7; i < cells.size(); ++i) d.push_back(cells[i]);
    one_cum.push_back(d);
  }
  s += "Table 1a. The links\n";
  s += TextTable({"link", "label", "constant", "paper value", "substitute (class)", "link slack",
                  "elasticity tau0'/lnK"},
                 what);
  s += "\nTable 1b. d log10, one at a time | cumulative in proof order (\"—\": unchanged)\n";
  s += TextTable({"link", "T0", "tau0'", "ln K", "B(tau*)", "tau_inf", "| T0", "tau0'", "ln K",
                  "B(tau*)", "tau_inf"},
                 [&] {
                   auto rows = one_cum;
                   for (auto& row : rows) row[6] = "| " + row[6];
                   return rows;
                 }());
  for (const auto& [name, chain] : r.chains) {
    s += fmt::format("\nTable 2 ({}). Running values of the {} chain\n", name, name);
    auto rows = Table2Rows(r, chain);
    for (auto& row : rows) {
      for (std::string& c : row) c.erase(std::remove(c.begin(), c.end(), '`'), c.end());
    }
    s += TextTable(kTable2Header, rows);
  }
  s += "\nTable 3. Shapley values by branch (d log10; they sum to the total)\n";
  s += TextTable(kShapleyHeader, ShapleyRows(r.shapley));
  if (r.shapley_links) {
    s += "\nTable 3b. Shapley values by link\n";
    std::vector<std::string> header = kShapleyHeader;
    header[0] = "link";
    s += TextTable(header, ShapleyRows(*r.shapley_links));
  }
  s += "\nStatic factors of tau0' (log10)\n";
  auto factors = FactorRows(r.factors);
  for (auto& row : factors) {
    for (std::string& c : row) c.erase(std::remove(c.begin(), c.end(), '`'), c.end());
  }
  s += TextTable({"factor", "log10", "link"}, factors);
  auto parts = LPartRows(r.factors);
  for (auto& row : parts) {
    for (std::string& c : row) c.erase(std::remove(c.begin(), c.end(), '`'), c.end());
  }
  s += TextTable({"part of L(T_eps)", "nats", "link"}, parts);
  s += "\nSubstitutes and what each rests on\n";
  for (const std::string& line : SubstituteLines(r, false)) s += "  " + line + "\n";
  s += fmt::format("\nConfidence: {} (alpha total {})\n", r.confidence.statement,
                   FormatNumber(r.confidence.alpha_total));
  if (r.confidence.extrapolation_needed) {
    s += fmt::format("Extrapolated by a factor {} beyond the simulated horizon, assuming: {}. "
                     "Diagnostic: {}\n",
                     FormatNumber(r.confidence.extrapolation_factor),
                     r.confidence.extrapolation_assumption, r.confidence.extrapolation_diagnostic);
  }
  if (r.validation_failed) {
    s += "A calibrated substitute FAILED its fresh-trial validation: refused, not used (exit 1).\n";
  }
  for (const std::string& n : r.notes) s += "note: " + n + "\n";
  return s;
}

void RenderLedger(const SectionInput& in, MarkdownOut& out) {
  using namespace markdown_ledger;
  if (!in.data.ledger) {
    out.Line(in.data.ledger_missing.empty()
                 ? std::string("Not computed in this run: `certify --ledger` adds it (docs/ledger.md).")
                 : "Not computed: " + MarkdownText(in.data.ledger_missing) + ".");
    out.Line();
    return;
  }
  // Compact (report.md stays short, tests/app/render_check.py): the full ledger, with
  // Tables 1-3, the static factors, the tornado figure and every substitute, is ledger.md.
  const ledger::LedgerResult& r = *in.data.ledger;
  out.Line(MarkdownText(std::string("Where the orders of magnitude of the theorem's bound go, link by "
                                    "link along its proof (docs/ledger.md). ") +
                        kCertificateSentence));
  out.Line();
  const std::string summary = LedgerSummarySentence(r);
  if (!summary.empty()) {
    out.Line(MarkdownText(summary));
    out.Line();
  }
  RenderFigure(in, kLedgerWaterfallFigure, out);
  out.Line(fmt::format(
      "The whole ledger (Table 1 per link, Table 2 the running values of each chain, Table 3 the "
      "Shapley values by branch, the static factors of τ_0', the tornado figure and what every "
      "substitute rests on): [ledger.md](ledger.md){}.",
      r.validation_failed ? "; **a calibrated substitute failed its fresh-trial validation and "
                            "was refused**"
                          : ""));
  out.Line();
}

}  // namespace boundcheck::report
