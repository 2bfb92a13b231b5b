#include "app/report/figure.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "app/report/gnuplot_text.h"

namespace boundcheck::report {
namespace {


// Runs `program script` in `folder` without a shell (fork and exec: no word
// of the command is ever interpreted), stdout and stderr captured in
// `output`; returns the wait status, or -1 if it could not be started.
int RunInFolder(const std::string& folder, const std::string& program, const std::string& script,
                std::string& output) {
  int fds[2];
  if (pipe(fds) != 0) return -1;
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>(script.c_str()),
                             nullptr};
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return -1;
  }
  if (pid == 0) {
    close(fds[0]);
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    close(fds[1]);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    if (chdir(folder.c_str()) != 0) _exit(126);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  close(fds[1]);
  char buffer[512];
  ssize_t k;
  while ((k = read(fds[0], buffer, sizeof buffer)) != 0) {
    if (k < 0) {
      if (errno == EINTR) continue;
      break;
    }
    output.append(buffer, static_cast<std::size_t>(k));
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return status;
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
  // The panels: this figure, then figure.panels (one data block per series
  // of each, in order).
  std::vector<const Figure*> panels{&figure};
  for (const Figure& p : figure.panels) panels.push_back(&p);
  std::vector<bool> has_points;
  for (const Figure* panel : panels) {
    for (const Series& s : panel->series) {
      std::size_t kept = 0;
      dat << "# " << GnuplotCommentText(s.title) << "\n";
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        const double x = s.x[i], y = s.y[i];
        if (!std::isfinite(x) || !std::isfinite(y)) continue;
        if ((panel->log_x && x <= 0) || (panel->log_y && y <= 0)) continue;
        dat << fmt::format("{:.10g} {:.10g}\n", x, y);
        ++kept;
      }
      if (kept == 0) dat << "nan nan\n";  // keeps the block index of later series
      dat << "\n\n";
      has_points.push_back(kept > 0);
    }
  }
  dat.close();
  if (!dat) {
    result.error = "cannot write " + (folder / data_name).string();
    return result;
  }

  std::vector<std::string> plots;  // one plot command per panel
  int plotted = 0;
  std::string missing;
  std::size_t index = 0;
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
                          in_panel == 0 ? "plot " : ", \\\n     ", GnuplotString(data_name), i,
                          s.style, s.dash, color, s.title.empty() ? "notitle" : "title " + GnuplotString(s.title));
      ++in_panel;
      ++plotted;
    }
    plots.push_back(plot);
  }
  if (plotted == 0) {
    result.error = "no series has a point to draw" +
                   (missing.empty() ? std::string() : " (empty: " + missing + ")");
    return result;
  }

  std::ofstream gp(folder / script_name);
  gp << "# Redraw with: gnuplot " << script_name << " (in this folder)\n";
  gp << "set encoding utf8\n";
  const int height = panels.size() == 1 ? 500 : 460 * static_cast<int>(panels.size());
  gp << "set terminal svg size 800," << height
     << " fixed enhanced font 'Helvetica,12' background '#ffffff'\n";
  gp << "set output " << GnuplotString(svg_name) << "\n";
  if (panels.size() > 1) gp << "set multiplot layout " << panels.size() << ",1\n";
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const Figure& panel = *panels[k];
    if (k > 0) gp << "unset logscale\nset format x '% h'\nset format y '% h'\nset autoscale\n";
    gp << "set title " << GnuplotString(panel.title) << " noenhanced\n";
    gp << "set xlabel " << GnuplotString(panel.xlabel) << " noenhanced\n";
    gp << "set ylabel " << GnuplotString(panel.ylabel) << " noenhanced\n";
    if (k == 0) gp << "set key below noenhanced\nset grid\n";
    if (panel.log_x) gp << "set logscale x\nset format x '10^{%L}'\n";
    if (panel.log_y) gp << "set logscale y\nset format y '10^{%L}'\n";
    if (panel.x_hi > panel.x_lo) {
      gp << fmt::format("set xrange [{:.10g}:{:.10g}]\n", panel.x_lo, panel.x_hi);
    }
    gp << (plots[k].empty() ? "plot NaN notitle" : plots[k]) << "\n";
  }
  if (panels.size() > 1) gp << "unset multiplot\n";
  gp.close();
  if (!gp) {
    result.error = "cannot write " + (folder / script_name).string();
    return result;
  }

  std::error_code ec;
  fs::remove(svg, ec);  // a stale SVG must not pass for a new one
  std::string output;
  const int status = RunInFolder(folder.string(), GnuplotExecutable(), script_name, output);
  if (status == -1) {
    result.error = "cannot start gnuplot";
    return result;
  }
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  if (status != 0 || !fs::exists(svg) || fs::file_size(svg) == 0) {
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;  // 127: not found
    result.error = fmt::format("gnuplot ('{}') failed with exit status {}{}", GnuplotExecutable(),
                               code, output.empty() ? "" : ": " + output);
    return result;
  }
  result.ok = true;
  if (!missing.empty()) result.error = "series without drawable points: " + missing;
  return result;
}

}  // namespace boundcheck::report
