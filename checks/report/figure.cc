#include "checks/report/figure.h"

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
  const fs::path data = fs::path(svg_path).replace_extension(".dat");
  const fs::path script = fs::path(svg_path).replace_extension(".gp");

  std::ofstream dat(data);
  if (!dat) {
    result.error = "cannot write " + data.string();
    return result;
  }
  std::vector<bool> has_points;
  for (const Series& s : figure.series) {
    std::size_t kept = 0;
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

  std::ofstream gp(script);
  gp << "set terminal svg size 800,500 dynamic enhanced font 'Helvetica,12' background '#ffffff'\n";
  gp << "set output " << Quote(svg.string()) << "\n";
  gp << "set title " << Quote(figure.title) << " noenhanced\n";
  gp << "set xlabel " << Quote(figure.xlabel) << " noenhanced\n";
  gp << "set ylabel " << Quote(figure.ylabel) << " noenhanced\n";
  gp << "set key outside right top noenhanced\nset grid\n";
  if (figure.log_x) gp << "set logscale x\nset format x '10^{%L}'\n";
  if (figure.log_y) gp << "set logscale y\nset format y '10^{%L}'\n";
  std::string plot;
  int plotted = 0;
  std::string missing;
  for (std::size_t i = 0; i < figure.series.size(); ++i) {
    if (!has_points[i]) {
      missing += (missing.empty() ? "" : ", ") + figure.series[i].title;
      continue;
    }
    const Series& s = figure.series[i];
    plot += fmt::format("{}{} index {} using 1:2 with {} dashtype {} linewidth 2 title {}",
                        plotted == 0 ? "plot " : ", ", Quote(data.string()), i, s.style,
                        s.dash, Quote(s.title));
    ++plotted;
  }
  if (plotted == 0) {
    result.error = "no series has a point to draw";
    return result;
  }
  gp << plot << "\n";
  gp.close();

  const std::string command =
      fmt::format("{} {} 2>&1", ShellQuote(GnuplotExecutable()), ShellQuote(script.string()));
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) {
    result.error = "cannot start gnuplot";
    return result;
  }
  std::string output;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  if (status != 0 || !fs::exists(svg) || fs::file_size(svg) == 0) {
    result.error = fmt::format("gnuplot failed (status {}): {}", status, output);
    return result;
  }
  result.ok = true;
  if (!missing.empty()) result.error = "series without drawable points: " + missing;
  return result;
}

}  // namespace boundcheck::report
