#pragma once
// Writing a report folder (certify --out, summary --out) without ever losing
// anything of the user's:
//
// - Which folders may be written (CheckOutputFolderUsable, before any work):
//   a path that does not exist (its missing parents are created), an empty
//   folder, or a folder that boundcheck made and that holds nothing else. A
//   folder boundcheck made carries the marker file kReportMarker, which lists
//   the files boundcheck wrote there; any other entry (the user's notes, a
//   subfolder, a symbolic link) makes it the user's folder again and it is
//   refused. Report folders written before the marker existed are recognised
//   by their content (only report.md, results.json, plant.toml and figure
//   files, and a report.md or results.json that boundcheck writes).
//   Everything else is InputError (exit 2) naming the folder and why: a file
//   in the way, a dangling or looping symbolic link, no write permission, a
//   folder that is not empty and not a report folder, "/" or ".".
// - Symbolic links are written through: `--out LINK` with LINK -> DIR writes
//   DIR (under the rules above) and leaves LINK as it is.
// - Atomic replacement: everything goes into a staging folder beside the
//   target (".<name>.tmp-XXXXXXXX", marked with kStagingMarker: process id,
//   process start time, host), which replaces the target only once complete
//   (rename; the old report is moved aside first and deleted after). A failed
//   run removes its staging folder and the parent folders it created itself,
//   each only while it is empty: another run's report or a file of the user's
//   put there meanwhile keeps its folder (issue 26, class 1).
// - The rules are those of the one writer (output_file.h): the temporary
//   names, the plan checked before any work, cleanup of only what this
//   process made.
// - Debris of interrupted runs (a killed process leaves its staging folder)
//   is swept by the next run that writes into the same parent folder: only
//   folders carrying kStagingMarker whose process is gone are removed.

#include <filesystem>
#include <string>
#include <vector>

namespace boundcheck::report {

// The marker of a report folder made by boundcheck; its text lists the files
// written (one a line, after a header line).
inline constexpr const char* kReportMarker = ".boundcheck-report";
// The marker of a staging folder (removed when the staging folder is renamed
// into place).
inline constexpr const char* kStagingMarker = ".boundcheck-staging";

class StagedDirectory {
 public:
  // Checks `target` (CheckOutputFolderUsable), sweeps stale staging folders
  // beside it and creates a fresh staging folder (throws InputError if the
  // parent cannot be created or written).
  explicit StagedDirectory(const std::filesystem::path& target);
  ~StagedDirectory();  // removes the staging folder unless Commit() succeeded
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  const std::filesystem::path& path() const { return staging_; }  // write here
  // The folder replaced (symbolic links resolved: a link to a folder is
  // written through).
  const std::filesystem::path& target() const { return target_; }

  // Writes kReportMarker and replaces `target` by the staged folder (the old
  // one is moved aside first and deleted only after the new one is in place).
  // The target is checked again first: a folder that became the user's in the
  // meantime is not replaced (InputError).
  void Commit();

 private:
  std::filesystem::path target_, staging_;
  // The parent folders this process created, outermost first (removed again
  // on failure, innermost first, each only while empty).
  std::vector<std::filesystem::path> created_;
  bool committed_ = false;
};

// Checks, before any work is done, that `target` may be written (see above);
// throws InputError naming the folder and why otherwise. Writes nothing.
// Returns the folder that will be written (`target` absolute, normalised,
// symbolic links resolved).
std::filesystem::path CheckOutputFolderUsable(const std::filesystem::path& target);

// Removes the staging folders in `parent` left by boundcheck processes that
// are gone (see above); returns how many were removed. Never throws.
int SweepStaleStaging(const std::filesystem::path& parent);

}  // namespace boundcheck::report
