// app/report/process.h: programs run from argv without a shell; failures are
// results, not exceptions.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "app/report/process.h"
#include "tests/test_support.h"

namespace process_test {
namespace {

using boundcheck::report::RunProgram;
using boundcheck::testing::TempDir;

TEST_CASE("RunProgramPassesArgumentsWithoutAShell", "[process]") {
  const auto r = RunProgram({"printf", "%s|", "$(touch canary)", "a;b", "`x`"});
  REQUIRE(r.ok());
  CHECK(r.output == "$(touch canary)|a;b|`x`|");
  CHECK_FALSE(std::filesystem::exists("canary"));
}

TEST_CASE("RunProgramReportsExitStatusSignalAndMissingProgram", "[process]") {
  const auto failed = RunProgram({"sh", "-c", "echo out; echo err >&2; exit 3"});
  CHECK(failed.started);
  CHECK(failed.exit_status == 3);
  CHECK_FALSE(failed.ok());
  CHECK(failed.output.find("out") != std::string::npos);
  CHECK(failed.output.find("err") != std::string::npos);

  const auto killed = RunProgram({"sh", "-c", "kill -9 $$"});
  CHECK(killed.started);
  CHECK(killed.signal == 9);
  CHECK_FALSE(killed.ok());

  const auto missing = RunProgram({"boundcheck-no-such-program-xyz"});
  CHECK_FALSE(missing.started);
  CHECK_FALSE(missing.ok());
  CHECK_FALSE(missing.error.empty());
}

TEST_CASE("RunProgramCanDiscardStandardError", "[process]") {
  const auto r = RunProgram({"sh", "-c", "echo out; echo err >&2"}, {},
                            boundcheck::report::StandardError::kDiscarded);
  REQUIRE(r.ok());
  CHECK(r.output == "out\n");
}

TEST_CASE("RunProgramRunsInTheGivenFolderWithStdinClosed", "[process]") {
  TempDir tmp;
  const auto r = RunProgram({"sh", "-c", "pwd; cat"}, tmp.path());
  REQUIRE(r.ok());
  CHECK(r.output == std::filesystem::canonical(tmp.path()).string() + "\n");
}

TEST_CASE("SafeFileArgumentKeepsANameFromReadingAsAnOption", "[process]") {
  CHECK(boundcheck::report::SafeFileArgument("-x.svg") == "./-x.svg");
  CHECK(boundcheck::report::SafeFileArgument("/tmp/-x.svg") == "/tmp/-x.svg");
  CHECK(boundcheck::report::SafeFileArgument("x.svg") == "x.svg");
}

}  // namespace
}  // namespace process_test
