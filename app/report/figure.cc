#include "app/report/figure.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

namespace boundcheck::report {
namespace {

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''"; else out += c;
  }
  return out + "'";
}

}  // namespace

std::string GnuplotExecutable() {
  const char* env = std::getenv("BOUNDCHECK_GNUPLOT");
  return env && *env ? env : "gnuplot";
}

FigureResult DrawSvg(const Figure& figure, const std::string& svg_path) {
  FigureResult result;
  result.path = svg_path;
  namespace fs = std::filesystem;
  const fs::path svg(svg_path);
  fs::path folder = svg.parent_path();
  if (folder.empty()) folder = ".";
  const std::string stem = svg.stem().string();
  const std::string svg_name = svg.filename().string();
  const std::string data_name = stem + ".dat";
  const std::string script_name = stem + ".gp";

  std::ofstream dat(folder / data_name);
  if (!dat) {
    result.error = "cannot write " + (folder / data_name).string();
    return result;
  }
  std::vector<bool> has_points;
  for (const Series& s : figure.series) {
    std::size_t kept = 0;
    dat << "# " << s.title << "\n";
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double x = s.x[i], y = s.y[i];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      if ((figure.log_x && x <= 0) || (figure.log_y && y <= 0)) continue;
      dat << fmt::format("{:.10g} {:.10g}\n", x, y);
      ++kept;
    }
    if (kept == 0) dat << "nan nan\n";  // keeps the block index of later series
    dat << "\n\n";
    has_points.push_back(kept > 0);
  }
  dat.close();
  if (!dat) {
    result.error = "cannot write " + (folder / data_name).string();
    return result;
  }

  std::string plot;
  int plotted = 0;
  std::string missing;
  for (std::size_t i = 0; i < figure.series.size(); ++i) {
    if (!has_points[i]) {
      missing += (missing.empty() ? "" : ", ") + figure.series[i].title;
      continue;
    }
    const Series& s = figure.series[i];
    const std::string color =
        s.color >= 1 && s.color <= 8 ? fmt::format(" linecolor rgb {}", Quote(kPalette[s.color - 1]))
                                     : "";
    plot += fmt::format("{}{} index {} using 1:2 with {} dashtype {}{} linewidth 2 title {}",
                        plotted == 0 ? "plot " : ", \\\n     ", Quote(data_name), i, s.style,
                        s.dash, color, Quote(s.title));
    ++plotted;
  }
  if (plotted == 0) {
    result.error = "no series has a point to draw" +
                   (missing.empty() ? std::string() : " (empty: " + missing + ")");
    return result;
  }

  std::ofstream gp(folder / script_name);
  gp << "# Redraw with: gnuplot " << script_name << " (in this folder)\n";
  gp << "set encoding utf8\n";
  gp << "set terminal svg size 800,500 fixed enhanced font 'Helvetica,12' background '#ffffff'\n";
  gp << "set output " << Quote(svg_name) << "\n";
  gp << "set title " << Quote(figure.title) << " noenhanced\n";
  gp << "set xlabel " << Quote(figure.xlabel) << " noenhanced\n";
  gp << "set ylabel " << Quote(figure.ylabel) << " noenhanced\n";
  gp << "set key below noenhanced\nset grid\n";
  if (figure.log_x) gp << "set logscale x\nset format x '10^{%L}'\n";
  if (figure.log_y) gp << "set logscale y\nset format y '10^{%L}'\n";
  gp << plot << "\n";
  gp.close();
  if (!gp) {
    result.error = "cannot write " + (folder / script_name).string();
    return result;
  }

  std::error_code ec;
  fs::remove(svg, ec);  // a stale SVG must not pass for a new one
  const std::string command = fmt::format("cd {} && {} {} 2>&1", ShellQuote(folder.string()),
                                          ShellQuote(GnuplotExecutable()), ShellQuote(script_name));
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) {
    result.error = "cannot start gnuplot";
    return result;
  }
  std::string output;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  if (status != 0 || !fs::exists(svg) || fs::file_size(svg) == 0) {
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.error = fmt::format("gnuplot ('{}') failed with exit status {}{}", GnuplotExecutable(),
                               code, output.empty() ? "" : ": " + output);
    return result;
  }
  result.ok = true;
  if (!missing.empty()) result.error = "series without drawable points: " + missing;
  return result;
}

}  // namespace boundcheck::report
