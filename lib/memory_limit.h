#pragma once
// The one limit on what a run may hold in memory: kMemoryFraction of this
// machine's physical memory (the rest is left to the checks and the OS). The
// simulator's statistics (lib/sim/simulator.cc), the checks' samples
// (checks/expectation_checks.cc) and the command's up-front refusal
// (app/cli/options.h) all compare against it.

#include <unistd.h>

namespace boundcheck {

inline constexpr double kMemoryFraction = 0.5;

// This machine's physical memory in bytes (8e9 when it cannot be asked: a small machine).
inline double PhysicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 8e9;
  return static_cast<double>(pages) * static_cast<double>(page);
}

// The bytes a run may hold: kMemoryFraction of PhysicalMemoryBytes().
inline double MemoryLimitBytes() { return kMemoryFraction * PhysicalMemoryBytes(); }

}  // namespace boundcheck
