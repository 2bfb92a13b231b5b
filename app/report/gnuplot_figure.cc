#include "app/report/gnuplot_figure.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "app/report/gnuplot_text.h"
#include "app/report/output_file.h"
#include "app/report/process.h"
#include "lib/errors.h"

namespace boundcheck::report {
namespace {

namespace fs = std::filesystem;

// True when the file ends with "</svg>" (and white space): gnuplot writes it
// last, so a figure cut short by a killed or failing gnuplot lacks it.
bool SvgIsComplete(const fs::path& svg) {
  std::ifstream in(svg, std::ios::binary);
  if (!in) return false;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size <= 0) return false;
  const std::streamoff keep = std::min<std::streamoff>(size, 256);
  in.seekg(size - keep);
  std::string tail(static_cast<std::size_t>(keep), '\0');
  in.read(tail.data(), keep);
  while (!tail.empty() && std::isspace(static_cast<unsigned char>(tail.back()))) tail.pop_back();
  return tail.size() >= 6 && tail.compare(tail.size() - 6, 6, "</svg>") == 0;
}

std::string Head(const fs::path& p, std::size_t bytes) {
  std::ifstream in(p, std::ios::binary);
  std::string text(bytes, '\0');
  in.read(text.data(), static_cast<std::streamsize>(bytes));
  text.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return text;
}

// Titles up to this many characters fit a two-column key of an 800-pixel figure.
constexpr std::size_t kTwoColumnKeyTitleLength = 48;

std::size_t Utf8Length(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return n;
}

// The range of the points drawn in one panel.
struct Extent {
  double x_lo = HUGE_VAL, x_hi = -HUGE_VAL, y_lo = HUGE_VAL, y_hi = -HUGE_VAL;
  void Add(double x, double y) {
    x_lo = std::min(x_lo, x);
    x_hi = std::max(x_hi, x);
    y_lo = std::min(y_lo, y);
    y_hi = std::max(y_hi, y);
  }
  bool empty() const { return x_lo > x_hi; }
};

double Decades(double lo, double hi) { return lo > 0 && hi > lo ? std::log10(hi / lo) : 0.0; }

// Tic text of a power of ten (enhanced text: the figure's tic labels are).
std::string PowerOfTen(int e) { return e == 1 ? "10" : fmt::format("10^{{{}}}", e); }

// The tics of a log_log_y axis over [lo, hi] (lo > 0) and its range: 1, 2, 5
// times the powers of ten up to 10 (from the decade below lo), then 10^2, 10^4,
// 10^8, ... (equally spaced on log10(log10(1 + y))) up to the first >= hi.
std::string LogLogYAxis(double lo, double hi) {
  std::vector<std::pair<double, std::string>> tics;
  constexpr int kLowestDecade = -12;  // log10(1 + y) loses y below ~1e-16
  const int e0 = std::max(kLowestDecade, static_cast<int>(std::floor(std::log10(lo))));
  for (int e = std::min(e0, 0); e <= 0; ++e) {
    for (int m : {1, 2, 5}) {
      const double v = m * std::pow(10.0, e);
      if (v >= std::pow(10.0, e0)) {
        tics.emplace_back(v, e >= -4 ? fmt::format("{:g}", v) : fmt::format("{}·{}", m, PowerOfTen(e)));
      }
    }
  }
  tics.emplace_back(10.0, "10");
  int top_exponent = 1;
  for (int e = 2; e <= 256 && std::pow(10.0, top_exponent) < hi; e *= 2) {
    tics.emplace_back(std::pow(10.0, e), PowerOfTen(e));
    top_exponent = e;
  }
  // The top: the first 1-2-5 tic >= hi when hi <= 10, else hi^1.15 (a
  // little room above it on this axis), the tics above it dropped.
  double top = tics.back().first;
  if (hi > 10.0) {
    top = std::pow(10.0, 1.15 * std::log10(hi));
  } else {
    for (const auto& [v, text] : tics) {
      if (v >= hi) {
        top = v;
        break;
      }
    }
  }
  std::string list;
  for (const auto& [v, text] : tics) {
    if (v > top) break;
    list += fmt::format("{}{} {:.10g}", list.empty() ? "" : ", ", GnuplotString(text), v);
  }
  return "set nonlinear y via log10(log10(1+y)) inverse 10**(10**y)-1\n" +
         fmt::format("set yrange [{:.10g}:{:.10g}]\n", std::pow(10.0, e0), top) +
         "set ytics (" + list + ")\nset mytics 1\n";
}

std::string ScriptHeader(const std::string& script_name) {
  // The name came from outside (--out): a newline in it would end the comment and
  // the rest of the name would run as gnuplot commands.
  return "# Redraw with: gnuplot " + GnuplotCommentText(script_name) + " (in this folder)\n";
}

}  // namespace

double ZeroOnLogAxis(double t_hi) {
  constexpr double kHalfDecade = 0.30103;  // log10(2)
  constexpr double kAxisFraction = 1.0 / 15.0;
  const double decades = t_hi > 1.0 ? std::log10(t_hi) : 0.0;
  return std::pow(10.0, -std::max(kHalfDecade, kAxisFraction * decades));
}

bool FigureFilesMadeByBoundcheck(const fs::path& path) {
  fs::path gp = path;
  gp.replace_extension(".gp");
  const std::string header = ScriptHeader(gp.filename().string());
  if (Head(gp, header.size()) != header) return false;
  const std::string ext = path.extension().string();
  if (ext == ".gp") return true;
  if (ext == ".dat") return Head(path, 2) == "# ";
  if (ext == ".svg") {
    const std::string head = Head(path, 4096);
    return head.rfind("<?xml", 0) == 0 && head.find("Produced by GNUPLOT") != std::string::npos;
  }
  return false;
}

std::string GnuplotExecutable() {
  const char* env = std::getenv("BOUNDCHECK_GNUPLOT");
  return env && *env ? env : "gnuplot";
}

FigureResult DrawSvg(const Figure& figure, const std::string& svg_path, bool replace) {
  FigureResult result;
  result.path = svg_path;
  const fs::path svg(svg_path);
  fs::path folder = svg.parent_path();
  if (folder.empty()) folder = ".";
  const std::string stem = svg.stem().string();
  const std::string svg_name = svg.filename().string();
  const std::string data_name = stem + ".dat";
  const std::string script_name = stem + ".gp";

  // The panels: this figure, then figure.panels (one data block per series
  // of each, in order).
  std::vector<const Figure*> panels{&figure};
  for (const Figure& p : figure.panels) panels.push_back(&p);
  std::vector<bool> has_points;
  std::vector<Extent> extents(panels.size());
  std::string dat;
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const Figure* panel = panels[k];
    const bool positive_y = panel->log_y || panel->log_log_y;
    for (const Series& s : panel->series) {
      std::size_t kept = 0;
      dat += "# " + GnuplotCommentText(s.title) + "\n";
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        const double x = s.x[i], y = s.y[i];
        if (!std::isfinite(x) || !std::isfinite(y)) continue;
        if ((panel->log_x && x <= 0) || (positive_y && y <= 0)) continue;
        dat += fmt::format("{:.10g} {:.10g}\n", x, y);
        extents[k].Add(x, y);
        ++kept;
      }
      if (kept == 0) dat += "nan nan\n";  // keeps the block index of later series
      dat += "\n\n";
      has_points.push_back(kept > 0);
    }
  }

  // The plot commands, one per panel, naming the data file `data`.
  int plotted = 0;
  std::string missing;
  const auto plots_of = [&](const std::string& data) {
    std::vector<std::string> plots;
    std::size_t index = 0;
    plotted = 0;
    missing.clear();
    for (const Figure* panel : panels) {
      std::string plot;
      int in_panel = 0;
      for (const Series& s : panel->series) {
        const std::size_t i = index++;
        if (!has_points[i]) {
          missing += (missing.empty() ? "" : ", ") + s.title;
          continue;
        }
        const std::string color =
            s.color >= 1 && s.color <= 8
                ? fmt::format(" linecolor rgb {}", GnuplotString(kPalette[s.color - 1]))
                : "";
        plot += fmt::format("{}{} index {} using 1:2 with {} dashtype {}{} linewidth 2 {}",
                            in_panel == 0 ? "plot " : ", \\\n     ", GnuplotString(data), i,
                            s.style, s.dash, color,
                            s.title.empty() ? "notitle" : "title " + GnuplotString(s.title));
        ++in_panel;
        ++plotted;
      }
      plots.push_back(plot);
    }
    return plots;
  };
  // The script drawing `data` into `output`.
  const auto script = [&](const std::string& data, const std::string& output) {
    const std::vector<std::string> plots = plots_of(data);
    std::string gp;
    gp += ScriptHeader(script_name);
    gp += "set encoding utf8\n";
    const int height = panels.size() == 1 ? 500 : 460 * static_cast<int>(panels.size());
    gp += fmt::format(
        "set terminal svg size 800,{} fixed enhanced font 'Helvetica,12' background '#ffffff'\n",
        height);
    gp += "set output " + GnuplotString(output) + "\n";
    if (panels.size() > 1) gp += fmt::format("set multiplot layout {},1\n", panels.size());
    for (std::size_t k = 0; k < panels.size(); ++k) {
      const Figure& panel = *panels[k];
      const Extent& e = extents[k];
      if (k > 0) {
        gp += "unset logscale\nunset nonlinear y\nunset object\nunset label\n"
              "set format x '% h'\nset format y '% h'\nset autoscale\n"
              "set xtics autofreq\nset ytics autofreq\nset mxtics default\nset mytics default\n";
      }
      gp += "set title " + GnuplotString(panel.title) + " noenhanced\n";
      gp += "set xlabel " + GnuplotString(panel.xlabel) + " noenhanced\n";
      gp += "set ylabel " + GnuplotString(panel.ylabel) + " noenhanced\n";
      // Below the plot, at most two columns (a third ran off the right edge), and
      // one line more than gnuplot reserves (its first row met the x label).
      // A title too long for half the width gets the whole (gnuplot drops a key
      // that does not fit).
      if (k == 0) {
        std::size_t longest = 0;
        for (const Figure* p : panels) {
          for (const Series& s : p->series) longest = std::max(longest, Utf8Length(s.title));
        }
        gp += fmt::format("set key below noenhanced maxcols {} width 1 height 1\nset grid\n",
                          longest > kTwoColumnKeyTitleLength ? 1 : 2);
      }
      if (panel.log_x) {
        gp += "set logscale x\nset format x '10^{%L}'\n";
        if (Decades(e.x_lo, e.x_hi) > kMaxDecadesWithMinorTics || !panel.x_tics.empty())
          gp += "set mxtics 1\n";
      }
      if (panel.log_y && !panel.log_log_y) {
        gp += "set logscale y\nset format y '10^{%L}'\n";
        if (Decades(e.y_lo, e.y_hi) > kMaxDecadesWithMinorTics) gp += "set mytics 1\n";
      }
      if (panel.log_log_y && !e.empty()) gp += LogLogYAxis(e.y_lo, e.y_hi);
      if (panel.x_hi > panel.x_lo) {
        gp += fmt::format("set xrange [{:.10g}:{:.10g}]\n", panel.x_lo, panel.x_hi);
      }
      if (panel.y_hi > panel.y_lo && !panel.log_log_y) {
        gp += fmt::format("set yrange [{:.10g}:{:.10g}]\n", panel.y_lo, panel.y_hi);
      }
      for (const Tic& t : panel.x_tics) {
        gp += fmt::format("set xtics add ({} {:.10g})\n", GnuplotString(t.text), t.at);
      }
      int band_id = 0;
      for (const Band& b : panel.bands) {
        if (!(b.x_hi > b.x_lo)) continue;
        ++band_id;
        gp += fmt::format(
            "set object {} rect from first {:.10g}, graph 0 to first {:.10g}, graph 1 behind "
            "fillcolor rgb '#ececec' fillstyle solid 1.0 noborder\n",
            band_id, b.x_lo, b.x_hi);
        if (!b.text.empty()) {
          gp += fmt::format("set label {} {} at first {:.10g}, graph 0.62 left offset 0.5,0 front "
                            "noenhanced\n",
                            band_id, GnuplotString(b.text), b.x_lo);
        }
      }
      gp += (plots[k].empty() ? "plot NaN notitle" : plots[k]) + "\n";
    }
    if (panels.size() > 1) gp += "unset multiplot\n";
    return gp;
  };
  // The script kept beside the figure names its files relative to the folder.
  const std::string kept_script = script(data_name, svg_name);
  if (plotted == 0) {
    result.error = "no series has a point to draw" +
                   (missing.empty() ? std::string() : " (empty: " + missing + ")");
    return result;
  }

  // Everything under temporary names (output_file.h); gnuplot draws into a
  // temporary SVG from a temporary script naming the temporary data file, and
  // the three are renamed into place only when gnuplot succeeded and the SVG
  // is complete. A failure leaves nothing under the final names.
  result.failed = true;
  try {
    AtomicFile dat_file(folder / data_name, replace);
    AtomicFile gp_file(folder / script_name, replace);
    AtomicFile svg_file(folder / svg_name, replace);
    AtomicFile run_file(folder / script_name, false);  // never committed
    const auto write = [](const AtomicFile& f, const std::string& text) {
      std::ofstream out(f.path(), std::ios::binary | std::ios::trunc);
      out << text;
      out.close();
      if (!out) throw InputError("cannot write " + f.target().string());
    };
    write(dat_file, dat);
    write(gp_file, kept_script);
    // Names relative to the folder gnuplot runs in: the temporary names are safe
    // characters, while the folder's path may hold a backtick or a newline, which
    // GnuplotString cannot carry into a script unchanged.
    write(run_file, script(dat_file.path().filename().string(), svg_file.path().filename().string()));
    // An absolute script path: never read as an option by gnuplot.
    const ProgramResult run =
        RunProgram({GnuplotExecutable(), SafeFileArgument(run_file.path())}, folder);
    std::string output = run.output;
    while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
    if (!run.ok() || !SvgIsComplete(svg_file.path())) {
      std::string how;
      if (!run.started) {
        how = "exit status 127";  // as a shell reports a program that cannot be started
        if (output.empty()) output = run.error;
      } else if (run.signal != 0) {
        how = fmt::format("killed by signal {}", run.signal);
      } else if (run.exit_status != 0) {
        how = fmt::format("exit status {}", run.exit_status);
      } else {
        how = "exit status 0 but an incomplete SVG (no closing </svg>)";
      }
      result.error = fmt::format("gnuplot ('{}') failed with {}{}", GnuplotExecutable(), how,
                                 output.empty() ? "" : ": " + output);
      return result;
    }
    dat_file.Commit();
    gp_file.Commit();
    svg_file.Commit();
  } catch (const InputError& e) {
    result.error = e.what();
    return result;
  }
  result.failed = false;
  result.ok = true;
  if (!missing.empty()) result.error = "series without drawable points: " + missing;
  return result;
}

}  // namespace boundcheck::report
