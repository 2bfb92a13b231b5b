#include "app/report/output_dir.h"

#include <unistd.h>

#include <random>
#include <system_error>

#include <fmt/format.h>

#include "lib/errors.h"

namespace boundcheck::report {
namespace fs = std::filesystem;

namespace {

std::string RandomSuffix() {
  std::random_device rd;
  return fmt::format("{:08x}", rd());
}

// An absolute path without "." / ".." parts or a trailing separator, so that
// filename() names the folder itself ("out/" -> ".../out").
fs::path Normalised(const fs::path& target) {
  std::error_code ec;
  fs::path p = fs::absolute(target, ec).lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();
  return p;
}

}  // namespace

void CheckOutputFolderUsable(const fs::path& target) {
  std::error_code ec;
  if (target.empty()) throw InputError("output folder: the path is empty");
  const fs::path absolute = Normalised(target);
  if (fs::exists(absolute, ec) && !fs::is_directory(absolute, ec)) {
    throw InputError(fmt::format("output folder '{}' exists and is not a folder",
                                 target.string()));
  }
  if (fs::exists(absolute, ec) && access(absolute.c_str(), W_OK | X_OK) != 0) {
    throw InputError(fmt::format("output folder '{}' exists and cannot be replaced: it is not "
                                 "writable",
                                 target.string()));
  }
  // Walk up to the first existing ancestor: it must be a writable folder.
  fs::path probe = absolute.parent_path();
  while (!probe.empty() && !fs::exists(probe, ec)) probe = probe.parent_path();
  if (probe.empty() || !fs::is_directory(probe, ec) || access(probe.c_str(), W_OK | X_OK) != 0) {
    throw InputError(fmt::format("output folder '{}' cannot be created: '{}' is not a "
                                 "writable folder",
                                 target.string(), probe.string()));
  }
}

StagedDirectory::StagedDirectory(const fs::path& target) : target_(Normalised(target)) {
  CheckOutputFolderUsable(target_);
  std::error_code ec;
  // Remember the topmost missing parent: it is removed again on failure.
  for (fs::path p = target_.parent_path(); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created_parent_ = p;
    if (p == p.parent_path()) break;
  }
  const auto fail = [&](const std::string& reason) {
    if (!created_parent_.empty()) fs::remove_all(created_parent_, ec);
    throw InputError(
        fmt::format("output folder '{}' cannot be created: {}", target.string(), reason));
  };
  fs::create_directories(target_.parent_path(), ec);
  if (ec) fail(ec.message());
  staging_ = target_.parent_path() / ("." + target_.filename().string() + ".tmp-" + RandomSuffix());
  fs::create_directory(staging_, ec);
  if (ec) fail(ec.message());
}

StagedDirectory::~StagedDirectory() {
  if (!committed_) {
    std::error_code ec;
    if (!staging_.empty()) fs::remove_all(staging_, ec);
    if (!created_parent_.empty()) fs::remove_all(created_parent_, ec);
  }
}

void StagedDirectory::Commit() {
  std::error_code ec;
  fs::path aside;
  if (fs::exists(target_, ec)) {
    aside = target_.parent_path() / ("." + target_.filename().string() + ".old-" + RandomSuffix());
    fs::rename(target_, aside, ec);
    if (ec) throw InputError(fmt::format("cannot replace '{}': {}", target_.string(), ec.message()));
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ignored;
    if (!aside.empty()) fs::rename(aside, target_, ignored);
    throw InputError(fmt::format("cannot write '{}': {}", target_.string(), ec.message()));
  }
  committed_ = true;
  if (!aside.empty()) fs::remove_all(aside, ec);
}

}  // namespace boundcheck::report
