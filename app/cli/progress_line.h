#pragma once
// Progress of a long run on stderr, with an ETA. On a terminal: one line
// redrawn in place (a bar) once the run has lasted 2 s. Not on a terminal (a
// batch job's log): a plain text line every 10 s after the first 2 s,
//   "boundcheck simulate: 37% done, 12 s elapsed, eta 20 s"
// (BOUNDCHECK_PROGRESS_SECONDS=S sets the interval and the 2 s delay to S;
// 0 prints every update; BOUNDCHECK_PROGRESS=off: nothing). Never on stdout,
// never changes a result.

#include <chrono>
#include <string>

namespace boundcheck::cli {

class ProgressLine {
 public:
  explicit ProgressLine(std::string what);
  void Update(double fraction);
  void Done();  // clears the terminal line

 private:
  double Elapsed() const;
  std::string what_;
  bool terminal_;
  double delay_, interval_;
  double last_ = -1.0;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace boundcheck::cli
