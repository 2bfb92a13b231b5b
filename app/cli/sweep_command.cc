// `boundcheck sweep PLANT --set KEY=LO:STEP:HI --set KEY=V1,V2,... [--csv|--json]
//  [--quantities K1,K2,...] [--plot X:Y --out FILE.svg] [--threads K] [--design]`: the
// explicit quantities of the paper over a grid of design points.
//
// The points are the product of the --set grids (the first --set varies
// slowest); each is the plant file with those overrides (lib/plant_source.h),
// and its quantities are those of `boundcheck bounds PLANT --set ... --json [--design]` at
// that point (the same computation, the same JSON numbers). One row per point,
// in grid order whatever --threads: the swept keys (named as given), the
// quantities (default: every key of `quantities` holding a number at some
// point), theorem_applies and reason. A point where an assumption fails, or
// whose plant is invalid (e.g. controller.excitation >= controller.u_max), or
// where a numerical method fails keeps its row, with nulls and the reason.
// Only when every point is invalid does the sweep exit 2 (with the first
// point's message). Progress goes to stderr when it is a terminal.
// --plot X:Y --out F.svg: checked before any point is computed (X and Y columns
// holding numbers, --quantities keys, the three files writable, gnuplot running);
// the figure marks the points where the theorem does not apply with their reason,
// labels its axes with the quantities' symbols, and its three files (F.svg, F.dat,
// F.gp) are named on stderr and, with --json, under "figure".
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/json_outputs.h"
#include "app/cli/options.h"
#include "app/report/gnuplot_figure.h"
#include "app/report/output_file.h"
#include "app/report/paper_citations.h"
#include "app/report/process.h"
#include "bounds/quantities.h"
#include "bounds/quantities_io.h"
#include "lib/errors.h"
#include "lib/strings.h"
#include "lib/sweep_axis.h"
#include "lib/json_output.h"
#include "lib/parallel.h"
#include "lib/plant_source.h"

namespace boundcheck::cli {
namespace {

struct SweepArgs {
  std::string plant_path;
  std::vector<std::string> sets;
  bool csv = false;
  bool json = false;
  std::vector<std::string> quantities;
  std::string plot;
  std::string out;
  bool force = false;  // --out may replace FILE.svg/.dat/.gp that boundcheck did not write
  int threads = 0;
  bool design = false;
};

struct PointResult {
  std::vector<std::string> overrides;  // KEY=VALUE per axis
  std::optional<nlohmann::json> bounds;  // BoundsJson at the point
  bool invalid = false;                  // the plant file rejected the point
  bool theorem_applies = false;
  std::string reason;  // why the theorem does not apply / why there are no numbers
};

PointResult Evaluate(const std::string& plant_path, std::vector<std::string> overrides,
                     bool design) {
  PointResult p;
  p.overrides = std::move(overrides);
  try {
    const Problem problem = LoadPlant(plant_path, p.overrides);
    // As `bounds [--design]`: the certified BMSB alternative is no column, so not computed.
    const bounds::Quantities q = bounds::ComputeQuantities(
        problem, {.certified_alternative = false, .design_queries = design});
    p.bounds = BoundsJson(problem, q);
    p.theorem_applies = q.TheoremApplies();
    for (const bounds::AssumptionStatus* a : bounds::FailingEvaluated(q, bounds::kTheoremResult))
      p.reason += (p.reason.empty() ? "" : "; ") + a->id + " fails: " + a->detail;
  } catch (const InputError& e) {
    p.invalid = true;
    p.reason = std::string("invalid plant: ") + e.what();
  } catch (const NumericalError& e) {
    p.reason = std::string("numerical failure: ") + e.what();
  }
  return p;
}

// The overrides of point `index` of the product grid (first axis slowest).
std::vector<std::string> PointOverrides(const std::vector<SweepAxis>& axes, std::size_t index) {
  std::vector<std::string> out(axes.size());
  for (std::size_t a = axes.size(); a-- > 0;) {
    const std::size_t size = axes[a].values.size();
    out[a] = axes[a].key + "=" + axes[a].values[index % size];
    index /= size;
  }
  return out;
}

std::string CsvField(const nlohmann::json& v) {
  if (v.is_null()) return "";
  std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string quoted = "\"";
  for (char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

// The axis label of a column: a quantity's symbol and paper label ("λ(ε)
// (lambda; def:lambda)"), theorem_applies as 0/1, a swept key as given.
std::string AxisLabel(const std::string& column) {
  if (column == "theorem_applies") return "theorem applies (1 = yes, 0 = no)";
  if (const bounds::QuantityDescriptor* d = bounds::FindQuantityDescriptor(column)) {
    return report::NumberPaperLabels(fmt::format("{} ({}; {})", d->symbol, d->key, d->label));
  }
  return column;
}

// A short form of a point's reason for the figure's key: the failing
// assumptions' ids ("assump:large-sat-level fails"), or the kind of failure.
std::string ShortReason(const std::string& reason) {
  if (reason.rfind("invalid plant", 0) == 0) return "invalid plant";
  if (reason.rfind("numerical failure", 0) == 0) return "numerical failure";
  // Evaluate's reason: "ID fails: DETAIL; ID fails: DETAIL" (a DETAIL may hold "; ").
  std::string ids;
  static const std::regex failing("(^|; )([A-Za-z0-9_:/-]+) fails: ");
  for (auto it = std::sregex_iterator(reason.begin(), reason.end(), failing);
       it != std::sregex_iterator(); ++it) {
    ids += (ids.empty() ? "" : ", ") + (*it)[2].str();
  }
  return ids.empty() ? "see the reason column" : ids + " fails";
}

// The three files of the figure --out names (report::DrawSvg).
std::vector<std::string> FigureFiles(const std::string& svg) {
  std::filesystem::path p(svg);
  return {svg, std::filesystem::path(p).replace_extension(".dat").string(),
          std::filesystem::path(p).replace_extension(".gp").string()};
}

// Draws Y over X: one line per combination of the other swept keys, and the
// points where the theorem does not apply marked (one marker kind per reason;
// a point whose Y is null is marked at the bottom of the drawn values).
void DrawPlot(const SweepArgs& a, const std::vector<SweepAxis>& axes, const nlohmann::json& rows,
              const std::vector<std::string>& columns, bool replace) {
  const std::vector<std::string> xy = SplitTopLevel(a.plot, ':');
  const auto known = [&](const std::string& c) {
    return std::find(columns.begin(), columns.end(), c) != columns.end();
  };
  if (xy.size() != 2 || !known(xy[0]) || !known(xy[1]))
    throw InputError(fmt::format("sweep: --plot '{}': must be X:Y with X and Y columns of the "
                                 "sweep (swept keys or quantities)",
                                 a.plot));
  const auto number = [](const nlohmann::json& v) {
    if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
    return v.is_number() ? v.get<double>() : NAN;
  };
  // One series per combination of the other swept keys.
  report::Figure figure;
  const bounds::QuantityDescriptor* y_quantity = bounds::FindQuantityDescriptor(xy[1]);
  figure.title = fmt::format("{} over {}", y_quantity ? std::string(y_quantity->symbol) : xy[1], xy[0]);
  figure.xlabel = AxisLabel(xy[0]);
  figure.ylabel = AxisLabel(xy[1]);
  std::vector<std::string> titles;
  for (const nlohmann::json& row : rows) {
    std::string title;
    for (const SweepAxis& axis : axes) {
      if (axis.key != xy[0]) title += (title.empty() ? "" : ", ") + axis.key + " = " + CsvField(row[axis.key]);
    }
    auto it = std::find(titles.begin(), titles.end(), title);
    if (it == titles.end()) {
      titles.push_back(title);
      report::Series s;
      s.title = title.empty() ? xy[1] : title;
      s.style = "linespoints";
      s.color = static_cast<int>((titles.size() - 1) % 8) + 1;
      figure.series.push_back(s);
      it = titles.end() - 1;
    }
    report::Series& s = figure.series[static_cast<std::size_t>(it - titles.begin())];
    s.x.push_back(number(row[xy[0]]));
    s.y.push_back(number(row[xy[1]]));
  }
  // The points where the theorem does not apply, by reason.
  double y_bottom = NAN;
  for (const report::Series& s : figure.series) {
    for (double y : s.y) {
      if (std::isfinite(y) && !(y_bottom <= y)) y_bottom = y;
    }
  }
  std::vector<std::string> reasons;
  std::vector<report::Series> marks;
  constexpr int kMarkPointTypes[] = {6, 4, 8, 12, 2, 1};  // open circle, open square, ...
  for (const nlohmann::json& row : rows) {
    if (row["theorem_applies"].get<bool>()) continue;
    const double x = number(row[xy[0]]);
    double y = number(row[xy[1]]);
    const bool missing = !std::isfinite(y);
    if (missing) y = y_bottom;
    // Short: gnuplot drops a key whose titles do not fit (the figure's title says what a mark is).
    const std::string reason = report::NumberPaperLabels(
        ShortReason(row["reason"].get<std::string>()) + (missing ? " (no value)" : ""));
    auto it = std::find(reasons.begin(), reasons.end(), reason);
    if (it == reasons.end()) {
      reasons.push_back(reason);
      report::Series m;
      m.title = reason;
      const std::size_t k = reasons.size() - 1;
      m.style = fmt::format("points pointtype {} pointsize 1.5",
                            kMarkPointTypes[k % std::size(kMarkPointTypes)]);
      m.color = 7;  // black over the coloured lines
      marks.push_back(m);
      it = reasons.end() - 1;
    }
    report::Series& m = marks[static_cast<std::size_t>(it - reasons.begin())];
    m.x.push_back(x);
    m.y.push_back(y);
  }
  figure.series.insert(figure.series.end(), marks.begin(), marks.end());
  if (!marks.empty()) {
    figure.title += " (black marks: the theorem does not apply; no value: at the bottom)";
  }
  const report::FigureResult r = report::DrawSvg(figure, a.out, replace);
  if (!r.ok) throw InputError(fmt::format("sweep: --out '{}' was not drawn: {}", a.out, r.error));
  const std::vector<std::string> files = FigureFiles(a.out);
  std::cerr << fmt::format("sweep: wrote {} (the figure), {} (its points) and {} (the gnuplot "
                           "script: cd to its folder and run gnuplot on it to redraw){}\n",
                           files[0], files[1], files[2],
                           r.error.empty() ? "" : " (" + r.error + ")");
}

int RunSweep(const SweepArgs& a) {
  // --csv/--json and --plot/--out: the parser's (RegisterSweep).
  if (!a.out.empty() && (a.out.size() < 4 || a.out.substr(a.out.size() - 4) != ".svg"))
    throw InputError(fmt::format("sweep: --out is '{}', but must name an .svg file", a.out));
  if (a.sets.empty()) throw InputError("sweep: at least one --set KEY=LO:STEP:HI or KEY=V1,V2,... is required");
  RequireDistinctOverrideKeys(a.sets);  // a key swept twice lost its first values (issue 26)
  std::vector<SweepAxis> axes;
  std::size_t points = 1;
  for (const std::string& s : a.sets) {
    axes.push_back(ParseSweepAxis(s));
    points *= axes.back().values.size();
    if (points > kMaxSweepPoints)
      throw InputError(fmt::format("sweep: the grid has more than {} points", kMaxSweepPoints));
  }
  // --quantities before any point: every key must be one of bounds --json's quantities.
  for (const std::string& k : a.quantities) {
    if (bounds::FindQuantityDescriptor(k) == nullptr) {
      std::vector<std::string> known;
      for (const bounds::QuantityDescriptor& d : bounds::QuantityDescriptors()) known.emplace_back(d.key);
      throw InputError(fmt::format(
          "sweep: --quantities '{}' is not a key of bounds --json's quantities; known: {}", k,
          Join(known, ", ")));
    }
  }
  bool replace_figure = false;  // the plan allowed replacing an existing file of the figure
  if (!a.plot.empty()) {
    // --plot and --out before any point is computed (issue 26, class 11): X and
    // Y must be columns the sweep can have, and the figure's three files must
    // be writable without replacing anything of the user's or the plant file.
    const std::vector<std::string> xy = SplitTopLevel(a.plot, ':');
    std::vector<std::string> possible = {"theorem_applies"};
    for (const SweepAxis& axis : axes) possible.push_back(axis.key);
    if (!a.quantities.empty()) {
      possible.insert(possible.end(), a.quantities.begin(), a.quantities.end());
    } else {
      for (const bounds::QuantityDescriptor& d : bounds::QuantityDescriptors())
        possible.emplace_back(d.key);
    }
    const auto known = [&](const std::string& c) {
      return std::find(possible.begin(), possible.end(), c) != possible.end();
    };
    if (xy.size() != 2 || !known(xy[0]) || !known(xy[1]))
      throw InputError(fmt::format("sweep: --plot is '{}', but must be X:Y with X and Y columns "
                                   "of the sweep (swept keys or quantities)",
                                   a.plot));
    // Both must be numbers at every point that has them: a quantity of a number
    // format, a swept key whose values are numbers.
    for (const std::string& c : xy) {
      if (const bounds::QuantityDescriptor* d = bounds::FindQuantityDescriptor(c);
          d && d->format == bounds::QuantityFormat::kText) {
        throw InputError(fmt::format("sweep: --plot is '{}', but {} is a text quantity; X and Y "
                                     "must be numbers",
                                     a.plot, c));
      }
      for (const SweepAxis& axis : axes) {
        if (axis.key != c) continue;
        for (const std::string& v : axis.values) {
          const nlohmann::json j = OverrideValueJson(v);
          if (!j.is_number() && !j.is_boolean()) {
            throw InputError(fmt::format("sweep: --plot is '{}', but the swept key {} has the "
                                         "value {}, which is not a number",
                                         a.plot, c, v));
          }
        }
      }
    }
    // gnuplot must run before hours of points are computed for it.
    const report::ProgramResult gnuplot =
        report::RunProgram({report::GnuplotExecutable(), "--version"}, {},
                           report::StandardError::kDiscarded);
    if (!gnuplot.ok()) {
      throw InputError(fmt::format("sweep: --out is '{}', but gnuplot ('{}', BOUNDCHECK_GNUPLOT) "
                                   "does not run ({}); it must, to draw --plot",
                                   a.out, report::GnuplotExecutable(), gnuplot.Describe()));
    }
    const std::filesystem::path svg(a.out);
    report::OutputPlan plan("sweep");
    plan.AddInput(a.plant_path);
    plan.AddFile(svg, "--out", a.force, report::FigureFilesMadeByBoundcheck);
    plan.AddFile(std::filesystem::path(svg).replace_extension(".dat"), "--out (its .dat)", a.force,
                 report::FigureFilesMadeByBoundcheck);
    plan.AddFile(std::filesystem::path(svg).replace_extension(".gp"), "--out (its .gp)", a.force,
                 report::FigureFilesMadeByBoundcheck);
    plan.Check();
    for (const char* ext : {".svg", ".dat", ".gp"}) {
      std::filesystem::path file = svg;
      if (file.extension() != ext) file.replace_extension(ext);
      replace_figure = replace_figure || plan.Replaces(file);
    }
  }
  // The first point alone (for --quantities' names), then the rest in parallel.
  std::vector<PointResult> results(points);
  results[0] = Evaluate(a.plant_path, PointOverrides(axes, 0), a.design);
  if (results[0].bounds) {
    const nlohmann::json& q = (*results[0].bounds)["quantities"];
    for (const std::string& k : a.quantities) {
      if (!q.contains(k)) {
        std::string known;
        for (const auto& [name, v] : q.items()) known += (known.empty() ? "" : ", ") + name;
        throw InputError(fmt::format("sweep: --quantities '{}' is not a key of bounds --json's "
                                     "quantities; known: {}",
                                     k, known));
      }
    }
  }
  const bool tty = isatty(fileno(stderr)) != 0;
  std::atomic<std::size_t> done{1};
  std::mutex progress_mutex;
  // Points 1.. on contiguous ranges (lib/parallel.h): a throw on any thread reaches
  // the command boundary; each point depends on its index only.
  ParallelFor(static_cast<std::int64_t>(points) - 1, ResolveThreads(a.threads),
              [&](std::int64_t begin, std::int64_t end) {
                for (std::int64_t k = begin; k < end; ++k) {
                  const auto i = static_cast<std::size_t>(k) + 1;
                  results[i] = Evaluate(a.plant_path, PointOverrides(axes, i), a.design);
                  const std::size_t d = ++done;
                  if (tty) {
                    std::lock_guard<std::mutex> lock(progress_mutex);
                    std::fprintf(stderr, "\rsweep: %zu / %zu points", d, points);
                    std::fflush(stderr);
                  }
                }
              });
  if (tty) std::fprintf(stderr, "\r%s\r", std::string(40, ' ').c_str());
  if (std::all_of(results.begin(), results.end(), [](const PointResult& p) { return p.invalid; }))
    throw InputError(results[0].reason.substr(std::string("invalid plant: ").size()));

  // Columns: the swept keys, the quantities, theorem_applies, reason.
  std::vector<std::string> quantities = a.quantities;
  if (quantities.empty()) {
    for (const PointResult& p : results) {
      if (!p.bounds) continue;
      for (const auto& [name, v] : (*p.bounds)["quantities"].items()) {
        if (v.is_number() && std::find(quantities.begin(), quantities.end(), name) == quantities.end())
          quantities.push_back(name);
      }
    }
    std::sort(quantities.begin(), quantities.end());
  }
  std::vector<std::string> columns;
  for (const SweepAxis& axis : axes) columns.push_back(axis.key);
  columns.insert(columns.end(), quantities.begin(), quantities.end());
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < points; ++i) {
    const PointResult& p = results[i];
    nlohmann::json row = nlohmann::json::object();
    for (std::size_t k = 0; k < axes.size(); ++k)
      row[axes[k].key] = OverrideValueJson(p.overrides[k].substr(axes[k].key.size() + 1));
    for (const std::string& name : quantities)
      row[name] = p.bounds ? (*p.bounds)["quantities"].value(name, nlohmann::json()) : nlohmann::json();
    row["theorem_applies"] = p.theorem_applies;
    row["reason"] = p.reason;
    rows.push_back(row);
  }
  // The figure first: the JSON lists its files, and a figure that cannot be
  // drawn fails the command before any row is printed.
  columns.push_back("theorem_applies");
  if (!a.plot.empty()) DrawPlot(a, axes, rows, columns, replace_figure);
  columns.pop_back();
  if (a.json) {
    nlohmann::json j;
    j["source"] = a.plant_path;
    j["swept"] = nlohmann::json::array();
    for (const SweepAxis& axis : axes) j["swept"].push_back({{"key", axis.key}, {"values", axis.values}});
    j["quantities"] = quantities;
    j["columns"] = columns;
    j["rows"] = rows;
    if (!a.plot.empty()) {
      const std::vector<std::string> files = FigureFiles(a.out);
      j["figure"] = {{"svg", files[0]}, {"dat", files[1]}, {"gp", files[2]}};
    }
    std::cout << VersionedJson("sweep", std::move(j)).dump(2) << "\n";
  } else {
    std::string header;
    for (const std::string& c : columns) header += c + ",";
    std::cout << header << "theorem_applies,reason\n";
    for (const nlohmann::json& row : rows) {
      std::string line;
      for (const std::string& c : columns) line += CsvField(row[c]) + ",";
      std::cout << line << (row["theorem_applies"].get<bool>() ? "true" : "false") << ","
                << CsvField(row["reason"]) << "\n";
    }
  }
  return kExitOk;
}

}  // namespace

void RegisterSweep(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "sweep", "The explicit quantities over a grid of design points (one row per point)");
  static SweepArgs args;
  cmd->add_option("plant", args.plant_path, "plant file (TOML or JSON)")->required();
  cmd->add_option("--set", args.sets,
                  "KEY=LO:STEP:HI or KEY=V1,V2,...: a swept key of the plant file (one value: "
                  "fixed); repeatable, the grid is their product")
      ->take_all()
      ->allow_extra_args(false);
  CLI::Option* csv = cmd->add_flag("--csv", args.csv, "print CSV (the default)");
  CLI::Option* json = cmd->add_flag("--json", args.json, "print one JSON object");
  cmd->add_option("--quantities", args.quantities,
                  "K1,K2,...: keys of bounds --json's quantities (default: every number)")
      ->delimiter(',');
  CLI::Option* plot = cmd->add_option("--plot", args.plot, "X:Y: draw column Y over column X (with --out)");
  CLI::Option* out =
      AddOutputPath(cmd, "--out", args.out, "FILE.svg for --plot (gnuplot; .dat and .gp beside it)");
  AddOptionRules(cmd, {{OptionRule::Kind::kExcludes, {csv}, {json}, ""},
                       {OptionRule::Kind::kNeeds, {plot}, {out}, "the figure's FILE.svg"},
                       {OptionRule::Kind::kNeeds, {out}, {plot}, "the columns it draws"}});
  cmd->add_flag("--force", args.force,
                "--out may replace FILE.svg, FILE.dat and FILE.gp that boundcheck did not write "
                "(never the plant file)");
  AddThreads(cmd, args.threads);
  cmd->add_flag("--design", args.design,
                "also the design queries min_u_max_fixed_ratio and epsilon_min_sup_bound (as "
                "bounds --design)");
  cmd->callback([&action]() {
    action = []() { return RunSweep(args); };
  });
}

}  // namespace boundcheck::cli
