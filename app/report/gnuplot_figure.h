#pragma once
// Figures for reports, drawn by gnuplot (Debian package gnuplot-nox) as SVG.
// A figure that cannot be made is reported (FigureResult::ok = false with the
// reason), never silently skipped.
//
// DrawSvg(figure, "DIR/name.svg") writes three files into DIR:
//   name.dat  the points drawn, one gnuplot data block per series ("x y" lines,
//             10 significant digits; a series without drawable points is the
//             single line "nan nan", so the block index of later series holds);
//   name.gp   the gnuplot script; it names name.dat and name.svg relative to
//             DIR, so `cd DIR && gnuplot name.gp` redraws the figure, and the
//             script does not depend on where DIR is;
//   name.svg  the figure (gnuplot's svg terminal, 800 x 500, UTF-8 text; a
//             figure with panels: 800 x 460 per panel). The legend is below
//             the plot, in at most two columns, a line below the x label.
// The three are deterministic functions of `figure` (for a given gnuplot
// version), so a regenerated report diffs only where results changed.

#include <filesystem>
#include <string>
#include <vector>

namespace boundcheck::report {

struct Series {
  std::string title;
  std::vector<double> x, y;
  std::string style = "lines";  // gnuplot style: "lines", "points", "linespoints"
  int dash = 1;                 // gnuplot dashtype
  int color = 0;                // 1..8: a fixed colour of kPalette; 0: gnuplot's next default
};

// Eight distinguishable colours (index 1..8 of Series::color).
inline constexpr const char* kPalette[8] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7",
                                            "#e69f00", "#56b4e9", "#000000", "#999999"};

// A labelled tic added to the x axis ("set xtics add"), e.g. "0" where a log
// axis draws t = 0 (ZeroOnLogAxis).
struct Tic {
  double at = 0.0;
  std::string text;
};

// A shaded x interval of a panel, behind the curves, with a text at its left edge
// (e.g. where a bound is vacuous).
struct Band {
  double x_lo = 0.0, x_hi = 0.0;
  std::string text;
};

// Where a log time axis up to t_hi draws t = 0 (with a Tic "0" there): half a
// decade below 1, or a fifteenth of the axis' decades when that is more, so that
// the tic "0" keeps clear of the tic of 10^0.
double ZeroOnLogAxis(double t_hi);

// A log axis whose points span more than this many decades has no minor tics
// (gnuplot's minor tics between majors 10^5 apart are drawn as blobs); nor has a
// log x axis with an added tic (x_tics: the minor tics below 1 would crowd it).
inline constexpr double kMaxDecadesWithMinorTics = 10.0;

struct Figure {
  std::string title;
  std::string xlabel, ylabel;
  bool log_x = false, log_y = false;
  // The y axis drawn as log10(log10(1 + y)) (gnuplot's `set nonlinear`; y > 0):
  // below 10 it reads like a log axis, and 10^2, 10^4, 10^8, 10^16, ... are
  // equally spaced above, so that a bound of 10^17 and values near 1 are both
  // curves. Its tics (in y's units) and range come from the points drawn. Implies
  // !log_y.
  bool log_log_y = false;
  std::vector<Series> series = {};
  // Optional x range of this panel (both set: "set xrange [lo:hi]").
  double x_lo = 0.0, x_hi = 0.0;
  // Optional y range of this panel (both set; not with log_log_y).
  double y_lo = 0.0, y_hi = 0.0;
  std::vector<Tic> x_tics = {};
  std::vector<Band> bands = {};
  // More panels, drawn below this one in one SVG (gnuplot multiplot, each
  // with its own title, axes and series; 800 x 460 per panel). Their series
  // follow this figure's in name.dat; the panels' own `panels` are ignored.
  std::vector<Figure> panels = {};
};

struct FigureResult {
  bool ok = false;
  // Its files could not be written or gnuplot failed (not started, an exit
  // status, a signal, an incomplete SVG): a failed write of the run, unlike a
  // figure without a drawable point. Nothing is left under the final names.
  bool failed = false;
  std::string path;   // the SVG written
  std::string error;  // why it could not be made (or, when ok, a warning: series without points)
};

// Writes `svg_path` (and the .dat and .gp beside it, see above) with gnuplot.
// Points with non-finite coordinates, or with non-positive ones on a log axis,
// are dropped; a series left without points is named in `error` (the figure is
// still made when some other series has points).
// The three files are written under temporary names (output_file.h) and renamed
// into place together once gnuplot exited with status 0 and the SVG is complete
// (ends with </svg>); otherwise none of them is, and the files of those names
// are left as they were. `replace`: an existing file of those names may be
// replaced (the caller's OutputPlan allowed it); otherwise one that appeared
// meanwhile makes the figure fail. gnuplot gets the script as an absolute path,
// never as a word starting with '-'.
FigureResult DrawSvg(const Figure& figure, const std::string& svg_path, bool replace = true);

// True when the existing file `path` (NAME.svg, NAME.dat or NAME.gp) is one
// of a figure DrawSvg wrote: NAME.gp beside it begins with DrawSvg's header
// line, and the file itself looks like DrawSvg's (the recogniser of
// OutputPlan::AddFile: such files are replaced without --force).
bool FigureFilesMadeByBoundcheck(const std::filesystem::path& path);

// The gnuplot executable used (BOUNDCHECK_GNUPLOT overrides "gnuplot").
std::string GnuplotExecutable();

}  // namespace boundcheck::report
