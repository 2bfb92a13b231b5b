#include "app/cli/progress_line.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace boundcheck::cli {

namespace {

// Delay before the first line and interval between plain lines.
constexpr double kDelaySeconds = 2.0;
constexpr double kPlainIntervalSeconds = 10.0;

std::string Seconds(double s) {
  return s < 100.0 ? fmt::format("{:.0f} s", s)
                   : (s < 7200.0 ? fmt::format("{:.0f} min", s / 60.0)
                                 : fmt::format("{:.1f} h", s / 3600.0));
}

}  // namespace

// The delay and the interval from the environment (progress_line.h): both infinite
// when BOUNDCHECK_PROGRESS=off.
ProgressClock::ProgressClock(std::string what_in)
    : what(std::move(what_in)),
      terminal(isatty(fileno(stderr)) != 0),
      delay(kDelaySeconds),
      interval(kPlainIntervalSeconds),
      start(std::chrono::steady_clock::now()) {
  if (const char* off = std::getenv("BOUNDCHECK_PROGRESS"); off && std::string(off) == "off") {
    delay = interval = std::numeric_limits<double>::infinity();
  } else if (const char* env = std::getenv("BOUNDCHECK_PROGRESS_SECONDS")) {
    char* end = nullptr;
    const double s = std::strtod(env, &end);
    if (end != env && s >= 0.0) delay = interval = s;
  }
}

double ProgressClock::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string ProgressBar(double fraction) {
  constexpr int kWidth = 30;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const int filled = static_cast<int>(fraction * kWidth);
  return fmt::format("[{}{}] {:3d}%", std::string(filled, '#'), std::string(kWidth - filled, ' '),
                     static_cast<int>(100 * fraction));
}

ProgressLine::ProgressLine(std::string what) : clock_(std::move(what)) {}

void ProgressLine::Update(double fraction) {
  const double elapsed = clock_.Elapsed();
  if (elapsed < clock_.delay) return;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const std::string eta =
      fraction > 0.0 ? Seconds(elapsed * (1.0 - fraction) / fraction) : std::string("unknown");
  if (clock_.terminal) {
    std::fprintf(stderr, "\r\033[K%s %s  eta %s", clock_.what.c_str(),
                 ProgressBar(fraction).c_str(), eta.c_str());
    shown_ = true;
  } else {
    if (last_ >= 0.0 && elapsed - last_ < clock_.interval) return;
    last_ = elapsed;
    std::fprintf(stderr, "%s: %d%% done, %s elapsed, eta %s\n", clock_.what.c_str(),
                 static_cast<int>(100 * fraction), Seconds(elapsed).c_str(), eta.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::Note(const std::string& text) {
  if (clock_.terminal || clock_.Elapsed() < clock_.delay) return;
  std::fprintf(stderr, "%s: %s\n", clock_.what.c_str(), text.c_str());
  std::fflush(stderr);
}

void ProgressLine::Done() {
  if (shown_) std::fprintf(stderr, "\r\033[K");
  shown_ = false;
}

PhaseProgress::PhaseProgress(std::string what) : clock_(std::move(what)) {
  if (!std::isfinite(clock_.delay)) return;  // BOUNDCHECK_PROGRESS=off: no thread, nothing printed
  thread_ = std::thread([this] { Run(); });
}

PhaseProgress::~PhaseProgress() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (shown_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }
}

void PhaseProgress::Phase(int index, int count, std::string text) {
  const std::lock_guard lock(mutex_);
  index_ = index;
  count_ = count;
  text_ = std::move(text);
  printed_phase_ = false;
  if (thread_.joinable()) PrintLocked();
}

void PhaseProgress::Run() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, std::chrono::milliseconds(250));
    if (!stop_) PrintLocked();
  }
}

void PhaseProgress::PrintLocked() {
  const double elapsed = clock_.Elapsed();
  if (elapsed < clock_.delay || index_ == 0) return;
  if (clock_.terminal) {
    std::fprintf(stderr, "\r\033[K%s: part %d of %d, %s, %s", clock_.what.c_str(), index_, count_,
                 text_.c_str(), Seconds(elapsed).c_str());
    shown_ = true;
  } else {
    const bool due = !printed_phase_ || last_ < 0.0 || elapsed - last_ >= clock_.interval;
    if (!due) return;
    std::fprintf(stderr, "%s: part %d of %d%s: %s, %s elapsed\n", clock_.what.c_str(), index_,
                 count_, printed_phase_ ? " still running" : "", text_.c_str(),
                 Seconds(elapsed).c_str());
    printed_phase_ = true;
    last_ = elapsed;
  }
  std::fflush(stderr);
}

}  // namespace boundcheck::cli
