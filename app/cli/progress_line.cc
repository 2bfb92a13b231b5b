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

// The delay before the first line and the interval between plain lines, from the
// environment (progress_line.h); both infinite when BOUNDCHECK_PROGRESS=off.
void ReadProgressTiming(double& delay, double& interval) {
  delay = kDelaySeconds;
  interval = kPlainIntervalSeconds;
  if (const char* off = std::getenv("BOUNDCHECK_PROGRESS"); off && std::string(off) == "off") {
    delay = interval = std::numeric_limits<double>::infinity();
  } else if (const char* env = std::getenv("BOUNDCHECK_PROGRESS_SECONDS")) {
    char* end = nullptr;
    const double s = std::strtod(env, &end);
    if (end != env && s >= 0.0) delay = interval = s;
  }
}

}  // namespace

ProgressLine::ProgressLine(std::string what)
    : what_(std::move(what)),
      terminal_(isatty(fileno(stderr)) != 0),
      delay_(kDelaySeconds),
      interval_(kPlainIntervalSeconds),
      start_(std::chrono::steady_clock::now()) {
  ReadProgressTiming(delay_, interval_);
}

double ProgressLine::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressLine::Update(double fraction) {
  const double elapsed = Elapsed();
  if (elapsed < delay_) return;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const std::string eta =
      fraction > 0.0 ? Seconds(elapsed * (1.0 - fraction) / fraction) : std::string("unknown");
  if (terminal_) {
    const int width = 30;
    const int filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r\033[K%s [%s%s] %3d%%  eta %s", what_.c_str(),
                 std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(),
                 static_cast<int>(100 * fraction), eta.c_str());
    shown_ = true;
  } else {
    if (last_ >= 0.0 && elapsed - last_ < interval_) return;
    last_ = elapsed;
    std::fprintf(stderr, "%s: %d%% done, %s elapsed, eta %s\n", what_.c_str(),
                 static_cast<int>(100 * fraction), Seconds(elapsed).c_str(), eta.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::Note(const std::string& text) {
  if (terminal_ || Elapsed() < delay_) return;
  std::fprintf(stderr, "%s: %s\n", what_.c_str(), text.c_str());
  std::fflush(stderr);
}

void ProgressLine::Done() {
  if (shown_) std::fprintf(stderr, "\r\033[K");
  shown_ = false;
}

PhaseProgress::PhaseProgress(std::string what)
    : what_(std::move(what)),
      terminal_(isatty(fileno(stderr)) != 0),
      delay_(kDelaySeconds),
      interval_(kPlainIntervalSeconds),
      start_(std::chrono::steady_clock::now()) {
  ReadProgressTiming(delay_, interval_);
  if (!std::isfinite(delay_)) return;  // BOUNDCHECK_PROGRESS=off: no thread, nothing printed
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

double PhaseProgress::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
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
  const double elapsed = Elapsed();
  if (elapsed < delay_ || index_ == 0) return;
  if (terminal_) {
    std::fprintf(stderr, "\r\033[K%s: part %d of %d, %s, %s", what_.c_str(), index_, count_,
                 text_.c_str(), Seconds(elapsed).c_str());
    shown_ = true;
  } else {
    const bool due = !printed_phase_ || last_ < 0.0 || elapsed - last_ >= interval_;
    if (!due) return;
    std::fprintf(stderr, "%s: part %d of %d%s: %s, %s elapsed\n", what_.c_str(), index_, count_,
                 printed_phase_ ? " still running" : "", text_.c_str(), Seconds(elapsed).c_str());
    printed_phase_ = true;
    last_ = elapsed;
  }
  std::fflush(stderr);
}

}  // namespace boundcheck::cli
