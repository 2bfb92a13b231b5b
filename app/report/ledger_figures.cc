#include "app/report/ledger_figures.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "app/report/format.h"

namespace boundcheck::report {

// File-local helpers in a named namespace: app/ compiles in unity batches.
namespace ledger_figures {
namespace {

using ledger::ChainState;
using ledger::SubstituteClass;

constexpr double kHalfWidth = 0.35;  // half a bar's width (x units: one per step)

double Log10OrNan(double v) { return v > 0 && std::isfinite(v) ? std::log10(v) : std::nan(""); }

// A bar as a closed polygon: [x - w, x + w] x [lo, hi].
Series Bar(std::string title, double x, double lo, double hi, const std::string& fill, int color,
           double half_width = kHalfWidth) {
  Series s;
  s.title = std::move(title);
  s.x = {x - half_width, x - half_width, x + half_width, x + half_width, x - half_width};
  s.y = {lo, hi, hi, lo, lo};
  // An outlined bar is its closed polygon drawn as a line (gnuplot fills "fillstyle empty").
  s.style = fill == "empty" ? "lines" : "filledcurves closed fillstyle " + fill + " border";
  s.color = color;
  return s;
}
// The same lying down (the tornado): [0, d] x [y - w, y + w].
Series HorizontalBar(std::string title, double y, double d, const std::string& fill, int color) {
  Series s;
  s.title = std::move(title);
  s.x = {0.0, d, d, 0.0, 0.0};
  s.y = {y - kHalfWidth, y - kHalfWidth, y + kHalfWidth, y + kHalfWidth, y - kHalfWidth};
  s.style = fill == "empty" ? "lines" : "filledcurves closed fillstyle " + fill + " border";
  s.color = color;
  return s;
}

// Fill and colour by class: S solid, C hatched, X outlined, U cross-hatched, O dotted.
std::string FillOf(SubstituteClass c) {
  switch (c) {
    case SubstituteClass::kSound: return "solid 0.5";
    case SubstituteClass::kCalibrated: return "pattern 4";
    case SubstituteClass::kExtrapolated: return "empty";
    case SubstituteClass::kOracle: return "pattern 1";
    case SubstituteClass::kUser: return "pattern 2";
  }
  return "empty";
}
int ColorOf(SubstituteClass c) {
  switch (c) {
    case SubstituteClass::kSound: return 3;
    case SubstituteClass::kCalibrated: return 1;
    case SubstituteClass::kExtrapolated: return 2;
    case SubstituteClass::kOracle: return 5;
    case SubstituteClass::kUser: return 4;
  }
  return 7;
}
constexpr const char* kPaperFill = "solid 0.25";
constexpr int kPaperColor = 8;

std::string Signed(double d) { return std::isfinite(d) ? fmt::format("{:+.2f}", d) : "n/a"; }

// The states of a chain: the baseline, then one per step.
std::vector<const ChainState*> StatesOf(const ledger::LedgerResult& r, const ledger::Chain& c) {
  std::vector<const ChainState*> out{&r.baseline};
  for (const ChainState& s : c.steps) out.push_back(&s);
  return out;
}

// One panel of the waterfall: value(state) in log10 along the chain.
// The top panel's key names each bar with both of its Δ (`other`: the bottom panel's
// quantity); the bottom panel's bars have no key entry of their own.
Figure WaterfallPanel(const ledger::LedgerResult& r, const ledger::Chain& chain,
                      const std::string& chain_name, double (*value)(const ChainState&),
                      double (*other)(const ChainState&)) {
  const bool with_titles = other != nullptr;
  Figure panel;
  const std::vector<const ChainState*> states = StatesOf(r, chain);
  const double base = Log10OrNan(value(r.baseline));
  panel.series.push_back(
      Bar(with_titles ? fmt::format("0 the paper: log10 τ_0' {:.2f}, log10 B {:.2f}", base,
                                    Log10OrNan(other(r.baseline)))
                      : "",
          0.0, 0.0, base, kPaperFill, kPaperColor));
  for (std::size_t i = 1; i < states.size(); ++i) {
    const double before = Log10OrNan(value(*states[i - 1])), after = Log10OrNan(value(*states[i]));
    const SubstituteClass cls = i - 1 < chain.classes.size() ? chain.classes[i - 1] : SubstituteClass::kSound;
    const std::string title =
        with_titles ? fmt::format("{} {} ({}): τ_0' {}, B {}", i, ToString(chain.links[i - 1]),
                                  ToString(cls), Signed(after - before),
                                  Signed(Log10OrNan(other(*states[i])) -
                                         Log10OrNan(other(*states[i - 1]))))
                    : std::string();
    panel.series.push_back(Bar(title, static_cast<double>(i), before, after, FillOf(cls), ColorOf(cls)));
  }
  const double end = Log10OrNan(value(chain.final_state));
  const double k = static_cast<double>(states.size());
  panel.series.push_back(Bar(fmt::format("{} end of the {} chain: {:.2f}, total {}", states.size(),
                                         chain_name, end, Signed(end - base)),
                             k, 0.0, end, kPaperFill, 7));
  if (const auto it = r.chains.find("oracle"); it != r.chains.end() && &it->second != &chain) {
    Series oracle{with_titles ? "the oracle chain (O: a floor, never a bound)" : "", {}, {}, "linespoints", 2, 5};
    const std::vector<const ChainState*> os = StatesOf(r, it->second);
    for (std::size_t i = 0; i < os.size(); ++i) {
      oracle.x.push_back(static_cast<double>(i));
      oracle.y.push_back(Log10OrNan(value(*os[i])));
    }
    panel.series.push_back(oracle);
  }
  panel.x_lo = -0.6;
  panel.x_hi = k + 0.6;
  return panel;
}

double Tau0(const ChainState& s) { return s.tau0_prime_approx; }
double BoundAtTau(const ChainState& s) { return s.bound_at_tau; }

}  // namespace
}  // namespace ledger_figures

const ledger::Chain* HeadlineChain(const ledger::LedgerResult& r, std::string* name) {
  for (const char* c : {"calibrated", "safe"}) {
    if (const auto it = r.chains.find(c); it != r.chains.end()) {
      if (name) *name = c;
      return &it->second;
    }
  }
  if (r.chains.empty()) return nullptr;
  if (name) *name = r.chains.begin()->first;
  return &r.chains.begin()->second;
}

Figure LedgerWaterfallFigure(const Problem& problem, const ledger::LedgerResult& r) {
  using namespace ledger_figures;
  std::string name;
  const ledger::Chain* chain = HeadlineChain(r, &name);
  if (chain == nullptr) {
    Figure empty;
    empty.title = problem.name + ": no chain computed";
    return empty;
  }
  Figure top = WaterfallPanel(r, *chain, name, &Tau0, &BoundAtTau);
  top.title = fmt::format(
      "{}: where the orders of τ_0' go ({} chain, cumulative in proof order; S solid, C hatched, "
      "X outlined)",
      problem.name, name);
  top.xlabel = "step (see the key)";
  top.ylabel = "log10 τ_0' (blocks)";
  Series t0{"T_0(δ/2)/κ after each step (τ_0' ≥ it)", {}, {}, "points", 1, 7};
  const std::vector<const ledger::ChainState*> states = StatesOf(r, *chain);
  for (std::size_t i = 0; i < states.size(); ++i) {
    t0.x.push_back(static_cast<double>(i));
    t0.y.push_back(Log10OrNan(states[i]->T0_half_delta.approx / problem.kappa));
  }
  top.series.push_back(t0);
  Figure bottom = WaterfallPanel(r, *chain, name, &BoundAtTau, nullptr);
  bottom.title = fmt::format("log10 B(τ*) at τ* = {} blocks", FormatNumber(r.tau_star));
  bottom.xlabel = "step";
  bottom.ylabel = "log10 B(τ*)";
  if (r.observed_quantile_at_tau) {
    const double q = Log10OrNan(*r.observed_quantile_at_tau);
    bottom.series.push_back(Series{fmt::format("simulated (1 − δ)-quantile of |X̄_τ*|: {}",
                                               FormatNumber(*r.observed_quantile_at_tau)),
                                   {bottom.x_lo, bottom.x_hi}, {q, q}, "lines", 3, 2});
  }
  top.panels.push_back(std::move(bottom));
  return top;
}

Figure LedgerTornadoFigure(const Problem& problem, const ledger::LedgerResult& r) {
  using namespace ledger_figures;
  struct Entry {
    std::string id;
    SubstituteClass cls;
    double d;
  };
  const auto panel_of = [&r](double ledger::ChainState::*field) {
    std::vector<Entry> entries;
    for (const ledger::LedgerRow& row : r.rows) {
      if (!row.one_at_a_time || row.substitutes.empty()) continue;
      const double d = row.one_at_a_time->d_log10.*field;
      if (!std::isfinite(d) || d == 0.0) continue;
      SubstituteClass cls = row.substitutes.front().cls;
      for (const char* c : {"calibrated", "safe", "oracle"}) {
        const auto it = row.used.find(c);
        if (it != row.used.end() && it->second >= 0 &&
            static_cast<std::size_t>(it->second) < row.substitutes.size()) {
          cls = row.substitutes[static_cast<std::size_t>(it->second)].cls;
          break;
        }
      }
      entries.push_back({ToString(row.info.id), cls, d});
    }
    // Largest |d| on top; ties by id, so the order is a function of the numbers.
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
      return std::abs(a.d) != std::abs(b.d) ? std::abs(a.d) < std::abs(b.d) : a.id > b.id;
    });
    Figure panel;
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const Entry& e = entries[i];
      panel.series.push_back(HorizontalBar(fmt::format("{} ({}): {}", e.id, ToString(e.cls), Signed(e.d)),
                                           static_cast<double>(i + 1), e.d, FillOf(e.cls), ColorOf(e.cls)));
    }
    if (entries.empty()) panel.series.push_back(Series{"no substitute moves it", {}, {}, "lines"});
    return panel;
  };
  Figure top = panel_of(&ledger::ChainState::tau0_prime_approx);
  top.title = fmt::format("{}: one link at a time, Δlog10 τ_0' (largest on top; S solid, C hatched, "
                          "X outlined, O and U cross-hatched)",
                          problem.name);
  top.xlabel = "Δlog10 τ_0'";
  top.ylabel = "link (rank)";
  Figure bottom = panel_of(&ledger::ChainState::bound_at_tau);
  bottom.title = fmt::format("one link at a time, Δlog10 B(τ*) at τ* = {}", FormatNumber(r.tau_star));
  bottom.xlabel = "Δlog10 B(τ*)";
  bottom.ylabel = "link (rank)";
  top.panels.push_back(std::move(bottom));
  return top;
}

std::vector<FigureOutcome> DrawLedgerFigures(const Problem& problem, const ledger::LedgerResult& r,
                                             const std::filesystem::path& folder) {
  std::vector<FigureOutcome> out;
  const auto draw = [&](const char* name, const std::string& title, const Figure& figure) {
    FigureOutcome o;
    o.name = name;
    o.title = title;
    const FigureResult fr = DrawSvg(figure, (folder / (o.name + ".svg")).string());
    o.ok = fr.ok;
    o.failed = fr.failed;
    o.error = fr.error;
    out.push_back(o);
  };
  draw(kLedgerWaterfallFigure,
       fmt::format("{}: slack ledger waterfall (log10 τ_0' and log10 B(τ*))", problem.name),
       LedgerWaterfallFigure(problem, r));
  draw(kLedgerTornadoFigure, fmt::format("{}: slack ledger, one link at a time", problem.name),
       LedgerTornadoFigure(problem, r));
  return out;
}

}  // namespace boundcheck::report
