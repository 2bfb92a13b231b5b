#pragma once
// Figures for reports, drawn by gnuplot (Debian package gnuplot-nox) as SVG.
// A figure that cannot be made is reported (FigureResult::ok = false with the
// reason), never silently skipped.

#include <string>
#include <vector>

namespace boundcheck::report {

struct Series {
  std::string title;
  std::vector<double> x, y;
  std::string style = "lines";  // gnuplot style: "lines", "points", "linespoints"
  int dash = 1;                 // gnuplot dashtype
};

struct Figure {
  std::string title;
  std::string xlabel, ylabel;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
};

struct FigureResult {
  bool ok = false;
  std::string path;   // the SVG written
  std::string error;  // why it could not be made
};

// Writes `svg_path` with gnuplot. Points with non-finite coordinates, or with
// non-positive ones on a log axis, are dropped (and counted in the error text
// when a whole series is empty).
FigureResult DrawSvg(const Figure& figure, const std::string& svg_path);

// The gnuplot executable used (BOUNDCHECK_GNUPLOT overrides "gnuplot").
std::string GnuplotExecutable();

}  // namespace boundcheck::report
