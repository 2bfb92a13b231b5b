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

std::string ScriptHeader(const std::string& script_name) {
  // The name came from outside (--out): a newline in it would end the comment and
  // the rest of the name would run as gnuplot commands.
  return "# Redraw with: gnuplot " + GnuplotCommentText(script_name) + " (in this folder)\n";
}

}  // namespace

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
  std::string dat;
  for (const Figure* panel : panels) {
    for (const Series& s : panel->series) {
      std::size_t kept = 0;
      dat += "# " + GnuplotCommentText(s.title) + "\n";
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        const double x = s.x[i], y = s.y[i];
        if (!std::isfinite(x) || !std::isfinite(y)) continue;
        if ((panel->log_x && x <= 0) || (panel->log_y && y <= 0)) continue;
        dat += fmt::format("{:.10g} {:.10g}\n", x, y);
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
      if (k > 0) gp += "unset logscale\nset format x '% h'\nset format y '% h'\nset autoscale\n";
      gp += "set title " + GnuplotString(panel.title) + " noenhanced\n";
      gp += "set xlabel " + GnuplotString(panel.xlabel) + " noenhanced\n";
      gp += "set ylabel " + GnuplotString(panel.ylabel) + " noenhanced\n";
      if (k == 0) gp += "set key below noenhanced\nset grid\n";
      if (panel.log_x) gp += "set logscale x\nset format x '10^{%L}'\n";
      if (panel.log_y) gp += "set logscale y\nset format y '10^{%L}'\n";
      if (panel.x_hi > panel.x_lo) {
        gp += fmt::format("set xrange [{:.10g}:{:.10g}]\n", panel.x_lo, panel.x_hi);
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
