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
  std::vector<bool> has_points;
  for (const Series& s : figure.series) {
    std::size_t kept = 0;
    dat << "# " << GnuplotCommentText(s.title) << "\n";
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
        s.color >= 1 && s.color <= 8 ? fmt::format(" linecolor rgb {}", GnuplotString(kPalette[s.color - 1]))
                                     : "";
    plot += fmt::format("{}{} index {} using 1:2 with {} dashtype {}{} linewidth 2 title {}",
                        plotted == 0 ? "plot " : ", \\\n     ", GnuplotString(data_name), i, s.style,
                        s.dash, color, GnuplotString(s.title));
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
  gp << "set output " << GnuplotString(svg_name) << "\n";
  gp << "set title " << GnuplotString(figure.title) << " noenhanced\n";
  gp << "set xlabel " << GnuplotString(figure.xlabel) << " noenhanced\n";
  gp << "set ylabel " << GnuplotString(figure.ylabel) << " noenhanced\n";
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
