#pragma once
// Writing a report folder so that an existing report is never half-overwritten:
// everything goes into a temporary folder beside the target
// (".<name>.tmp-XXXXXXXX"), which replaces the target only once complete
// (rename), and is removed on failure, together with any parent folder the
// staging had to create. A failed run thus leaves the old report (or nothing)
// behind.

#include <filesystem>
#include <string>

namespace boundcheck::report {

class StagedDirectory {
 public:
  // Creates a fresh temporary folder beside `target` (throws InputError if the
  // parent cannot be created or written).
  explicit StagedDirectory(const std::filesystem::path& target);
  ~StagedDirectory();  // removes the staging folder unless Commit() succeeded
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  const std::filesystem::path& path() const { return staging_; }  // write here
  const std::filesystem::path& target() const { return target_; }

  // Replaces `target` by the staged folder (the old one is moved aside first
  // and deleted only after the new one is in place).
  void Commit();

 private:
  std::filesystem::path target_, staging_;
  std::filesystem::path created_parent_;  // the topmost parent folder created here, if any
  bool committed_ = false;
};

// Checks, before any work is done, that `target`'s parent can be created and
// written; throws InputError naming the folder otherwise.
void CheckOutputFolderUsable(const std::filesystem::path& target);

}  // namespace boundcheck::report
