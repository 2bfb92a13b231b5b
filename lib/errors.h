#pragma once
// Error types and process exit codes shared by every layer.
//
// Bad user input throws InputError (exit code 2); a numerical method that
// fails throws NumericalError carrying the best value found (exit code 3).
// Programming errors abort through BOUNDCHECK_ASSERT, which is always on.

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

namespace boundcheck {

// Exit codes of the `boundcheck` command (a contract: CI scripts rely on them).
// One rule for check, certify, merge, boundcheck-mpi and (as exception types) the
// Python module (checks::ExitCodeOf, checks/check.h; docs/checker.md "Exit codes"):
// a FAILed corrected claim 1, else a numerical failure anywhere in the run 3 (also
// inside one check: a run with one is never CERTIFIED), else an inapplicable theorem
// 4, else 0. An exception at a command's boundary maps by type: InputError 2,
// NumericalError and any other exception 3 (cli::ExitCodeOfException).
enum ExitCode : int {
  kExitOk = 0,             // certified / nothing failed
  kExitCheckFailed = 1,    // at least one check FAILed
  kExitBadInput = 2,       // bad plant file, option or output folder
  kExitNumerical = 3,      // a numerical method failed
  kExitNotApplicable = 4,  // an assumption of the theorem fails for this plant
};

// Bad input from the user: a plant file, a key, an option value.
// what() is the full message, e.g.
//   "plant.toml: key 'controller.u_max' is -1, but must be > 0"
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// A numerical method did not converge or met a non-finite value.
class NumericalError : public std::runtime_error {
 public:
  NumericalError(const std::string& message, double best_value)
      : std::runtime_error(message), best_value_(best_value) {}
  double best_value() const { return best_value_; }

 private:
  double best_value_;
};

// Memory ran out (std::bad_alloc) once a command's work had begun: an exit 3 as a numerical
// failure is (the run could not finish), but said as what it is (app/cli/options.cc).
class OutOfMemoryError : public NumericalError {
 public:
  explicit OutOfMemoryError(const std::string& message)
      : NumericalError(message, std::numeric_limits<double>::quiet_NaN()) {}
};

[[noreturn]] inline void AssertionFailed(const char* condition, const char* file, int line,
                                         const char* message) {
  std::fprintf(stderr, "boundcheck: internal error: %s (%s) at %s:%d\n", message, condition, file,
               line);
  std::abort();
}

}  // namespace boundcheck

// Always-on check for programming errors (never for user input).
#define BOUNDCHECK_ASSERT(condition, message)                                      \
  do {                                                                             \
    if (!(condition)) ::boundcheck::AssertionFailed(#condition, __FILE__, __LINE__, \
                                                    message);                      \
  } while (false)
