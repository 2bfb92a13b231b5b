// lib/bounded_file.h: the one capped reader of a file from outside.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "lib/bounded_file.h"

namespace boundcheck {
namespace bounded_file_test {
namespace {

std::filesystem::path Scratch(const std::string& leaf) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("boundcheck-bounded-file-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / leaf;
}

void Write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

}  // namespace
}  // namespace bounded_file_test

TEST_CASE("BoundedFileReadsARegularFileWithinItsCap", "[lib][bounded_file]") {
  using namespace bounded_file_test;
  const auto p = Scratch("ok.txt");
  Write(p, std::string("a\0b", 3));
  const BoundedFile f = ReadBoundedRegularFile(p.string(), 3);
  REQUIRE_FALSE(f.problem.has_value());
  CHECK(f.text == std::string("a\0b", 3));
  std::filesystem::remove(p);
}

TEST_CASE("BoundedFileRefusesWhatIsNotASmallRegularFile", "[lib][bounded_file]") {
  using namespace bounded_file_test;
  const auto big = Scratch("big.txt");
  Write(big, std::string(11, 'x'));
  const BoundedFile too_large = ReadBoundedRegularFile(big.string(), 10);
  REQUIRE(too_large.problem == FileProblem::kTooLarge);
  CHECK(too_large.size == 11);
  CHECK(too_large.text.empty());

  CHECK(ReadBoundedRegularFile(Scratch("absent").string(), 10).problem == FileProblem::kMissing);
  CHECK(ReadBoundedRegularFile(big.parent_path().string(), 10).problem == FileProblem::kDirectory);
  // A FIFO is refused by name, never opened (an open would block without a writer).
  const auto fifo = Scratch("fifo");
  std::filesystem::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(ReadBoundedRegularFile(fifo.string(), 10).problem == FileProblem::kNotRegular);
  // A character device (reading /dev/zero would never end).
  CHECK(ReadBoundedRegularFile("/dev/zero", 10).problem == FileProblem::kNotRegular);
  std::filesystem::remove_all(big.parent_path());
}

}  // namespace boundcheck
