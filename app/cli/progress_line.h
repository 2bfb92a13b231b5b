#pragma once
// Progress of a long run on stderr, with an ETA. On a terminal: one line
// redrawn in place (a bar) once the run has lasted 2 s. Not on a terminal (a
// batch job's log): a plain text line every 10 s after the first 2 s,
//   "boundcheck simulate: 37% done, 12 s elapsed, eta 20 s"
// (BOUNDCHECK_PROGRESS_SECONDS=S sets the interval and the 2 s delay to S;
// 0 prints every update; BOUNDCHECK_PROGRESS=off: nothing). Never on stdout,
// never changes a result.

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace boundcheck::cli {

// What the two displays below share: the name, whether stderr is a terminal, the
// delay before the first line and the interval between plain lines (from the
// environment, as above) and the start time.
struct ProgressClock {
  explicit ProgressClock(std::string what);
  double Elapsed() const;  // seconds since start
  std::string what;
  bool terminal;
  double delay, interval;
  std::chrono::steady_clock::time_point start;
};

// "[#########                     ]  30%": the one bar of every terminal progress line
// (ProgressLine, check's per-check line, certify's phases); `fraction` is clamped to [0, 1].
std::string ProgressBar(double fraction);

class ProgressLine {
 public:
  explicit ProgressLine(std::string what);
  void Update(double fraction);
  void Done();  // clears the terminal line
  // Off a terminal, after the delay: writes "WHAT: TEXT" as one plain line (a phase
  // begun, a check finished); nothing on a terminal or before the delay.
  void Note(const std::string& text);
  bool terminal() const { return clock_.terminal; }

 private:
  ProgressClock clock_;
  double last_ = -1.0;
  bool shown_ = false;
};

// Progress of a computation made of parts of unknown length (`bounds`: the parts of
// bounds::ComputeQuantities). After the same delay as ProgressLine: on a terminal one line
// redrawn in place, "WHAT: part 3 of 6, noise constants (M_W̄, M_V̄), 14 s"; off a terminal
// a plain line when a part begins and every interval while it runs (same environment
// variables as ProgressLine). A thread of its own keeps the elapsed time moving while a
// part runs; Phase may be called from any one thread.
class PhaseProgress {
 public:
  explicit PhaseProgress(std::string what);
  ~PhaseProgress();  // stops the thread and clears the terminal line
  PhaseProgress(const PhaseProgress&) = delete;
  PhaseProgress& operator=(const PhaseProgress&) = delete;
  void Phase(int index, int count, std::string text);

 private:
  void Run();
  void PrintLocked();
  ProgressClock clock_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false, shown_ = false, printed_phase_ = true;
  int index_ = 0, count_ = 0;
  std::string text_;
  double last_ = -1.0;
  std::thread thread_;
};

}  // namespace boundcheck::cli
