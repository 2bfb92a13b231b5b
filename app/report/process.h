#pragma once
// The one way boundcheck runs another program (gnuplot, pandoc, git): argv as
// given, never through a shell, so no word of it can be read as shell syntax;
// standard input from /dev/null; standard output and error captured together.
// Callers pass file names that cannot be read as options (absolute, or "./"
// in front of a name that starts with '-').

#include <filesystem>
#include <string>
#include <vector>

namespace boundcheck::report {

struct ProgramResult {
  bool started = false;   // false: the program could not be started (`error` says why)
  int exit_status = -1;   // its exit status, when it exited
  int signal = 0;         // the signal that ended it, else 0
  std::string output;     // standard output (and error, when merged); at most kMaxProgramOutput bytes
  std::string error;      // why it could not be started or waited for
  bool ok() const { return started && signal == 0 && exit_status == 0; }
  // "exit status 2", "killed by signal 9", or `error`.
  std::string Describe() const;
};

// Bytes of a program's output kept in ProgramResult::output (the rest is read and dropped).
inline constexpr std::size_t kMaxProgramOutput = 1 << 20;

// What becomes of the program's standard error.
enum class StandardError { kMerged, kDiscarded };

// Runs argv[0] (looked up in PATH when it holds no '/') with arguments argv[1..], in
// `cwd` when it is not empty, and waits for it. Never throws for a program that fails
// or cannot be started: the result says so. argv must not be empty.
ProgramResult RunProgram(const std::vector<std::string>& argv,
                         const std::filesystem::path& cwd = {},
                         StandardError standard_error = StandardError::kMerged);

// A file name as an argument that no program reads as an option: "./-x" for "-x".
std::string SafeFileArgument(const std::filesystem::path& p);

}  // namespace boundcheck::report
