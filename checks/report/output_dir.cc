#include "checks/report/output_dir.h"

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
}  // namespace

void CheckOutputFolderUsable(const fs::path& target) {
  std::error_code ec;
  if (fs::exists(target, ec) && !fs::is_directory(target, ec)) {
    throw InputError(fmt::format("output folder '{}' exists and is not a folder",
                                 target.string()));
  }
  fs::path parent = fs::absolute(target, ec).parent_path();
  // Walk up to the first existing ancestor: it must be a writable folder.
  fs::path probe = parent;
  while (!probe.empty() && !fs::exists(probe, ec)) probe = probe.parent_path();
  if (probe.empty() || !fs::is_directory(probe, ec) || access(probe.c_str(), W_OK | X_OK) != 0) {
    throw InputError(fmt::format("output folder '{}' cannot be created: '{}' is not a "
                                 "writable folder",
                                 target.string(), probe.string()));
  }
}

StagedDirectory::StagedDirectory(const fs::path& target) : target_(fs::absolute(target)) {
  CheckOutputFolderUsable(target_);
  std::error_code ec;
  fs::create_directories(target_.parent_path(), ec);
  if (ec) {
    throw InputError(fmt::format("output folder '{}' cannot be created: {}", target.string(),
                                 ec.message()));
  }
  staging_ = target_.parent_path() / ("." + target_.filename().string() + ".tmp-" + RandomSuffix());
  fs::create_directory(staging_, ec);
  if (ec) {
    throw InputError(fmt::format("output folder '{}' cannot be created: {}", target.string(),
                                 ec.message()));
  }
}

StagedDirectory::~StagedDirectory() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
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
    if (!aside.empty()) fs::rename(aside, target_);
    throw InputError(fmt::format("cannot write '{}': {}", target_.string(), ec.message()));
  }
  committed_ = true;
  if (!aside.empty()) fs::remove_all(aside, ec);
}

}  // namespace boundcheck::report
