#pragma once
// The one writer (issue 26, item 1; ../shared/design/trust-boundaries.md,
// "Writing"): every file boundcheck writes goes through this module, and every
// folder through StagedDirectory (output_dir.h), which follows the same rules.
//
// 1. Plan, before any work. A command lists in an OutputPlan the files and
//    folders it will write and the files it reads (the plant file, shard
//    inputs, summary report folders); OutputPlan::Check() refuses
//    (InputError, exit 2, naming the path and the option) when an output
//    - is an input of the same run, compared by filesystem identity
//      (st_dev + st_ino: a hard link, a symbolic link or another spelling of
//      an input is the input), a folder that holds an input, or an output
//      inside a folder the run reads;
//    - names the same file as another output of the run;
//    - exists and boundcheck did not make it, unless the option's --force
//      was given (a file: a recogniser of the caller says whether a previous
//      boundcheck run wrote it; a folder: output_dir.h's marker rules);
//    - is a folder, a FIFO, a device, a dangling or looping symbolic link, or
//      lies in a folder that does not exist or cannot be written.
//    A symbolic link to a file is written through (the link stays).
// 2. Write under a temporary name. An AtomicFile is the temporary file
//    ".NAME.tmp-XXXXXXXX" beside the target; the writer writes path(), and
//    Commit() flushes it to disk (fsync) and renames it onto the target. Until
//    then nothing exists under the final name; the destructor removes the
//    temporary file of a run that failed. Without replace, Commit() never
//    replaces a file that appeared meanwhile (renameat2 RENAME_NOREPLACE).
// 3. Cleanup removes only what this process created: its temporary files and
//    staging folders, and parent folders it created only while they are empty.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace boundcheck::report {

// True when the existing regular file at the path was written by boundcheck
// (a previous run of the same kind): it is then replaced without --force.
using MadeByBoundcheck = std::function<bool(const std::filesystem::path&)>;

class OutputPlan {
 public:
  // `command` starts every message ("simulate: --dump ...").
  explicit OutputPlan(std::string command) : command_(std::move(command)) {}

  // A file or folder this run reads (ignored when empty or missing).
  void AddInput(const std::filesystem::path& path);
  // A file this run writes, named by `option` in messages ("--dump").
  // `force`: an existing regular file may be replaced (--force was given).
  void AddFile(const std::filesystem::path& path, const std::string& option, bool force,
               MadeByBoundcheck made = {});
  // A folder this run writes (StagedDirectory, output_dir.h's rules).
  void AddFolder(const std::filesystem::path& path, const std::string& option);

  // Checks every output against the rules above; throws InputError naming the
  // first path refused. Writes nothing.
  void Check();
  // After Check(): whether the output `path` (as added) exists and may be
  // replaced; the AtomicFile's `replace`. False for a file that did not exist
  // then, so that one appearing meanwhile is never replaced.
  bool Replaces(const std::filesystem::path& path) const;

 private:
  struct Output {
    std::filesystem::path path;
    std::string option;
    bool folder = false;
    bool force = false;
    MadeByBoundcheck made;
    bool replaces = false;  // set by Check()
  };
  std::string command_;
  std::vector<std::filesystem::path> inputs_;
  std::vector<Output> outputs_;
};

// The file that writing `path` writes: absolute, normalised, a symbolic link
// resolved (written through). Throws InputError for a dangling or looping link.
std::filesystem::path ResolveOutputFile(const std::filesystem::path& path,
                                        const std::string& what);

class AtomicFile {
 public:
  // Creates the empty temporary file ".NAME.tmp-XXXXXXXX" beside
  // ResolveOutputFile(target) (throws InputError when it cannot). `replace`:
  // Commit() may replace an existing file (the plan allowed it).
  AtomicFile(const std::filesystem::path& target, bool replace);
  ~AtomicFile();  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& path() const { return temp_; }      // write here
  const std::filesystem::path& target() const { return target_; }  // the final name
  // fsync, then rename onto target(); throws InputError (the temporary file is
  // removed) when it cannot, or when !replace and the target exists.
  void Commit();
  bool committed() const { return committed_; }

 private:
  std::filesystem::path target_, temp_;
  bool replace_ = false;
  bool committed_ = false;
};

// `text` into `target` through an AtomicFile.
void WriteFileAtomically(const std::filesystem::path& target, const std::string& text,
                         bool replace);

// The temporary name beside `target`: ".NAME.<kind>-XXXXXXXX" (kind "tmp" or
// "old"), XXXXXXXX random hex. Shared with StagedDirectory.
std::filesystem::path TemporarySibling(const std::filesystem::path& target, const char* kind);

// An absolute path without "." / ".." parts or a trailing separator, so that
// filename() names the last component ("out/" -> ".../out").
std::filesystem::path NormalisedPath(const std::filesystem::path& path);

// True when `a` and `b` exist and are the same file or folder (st_dev, st_ino).
bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b);

// True when the existing file or folder `inner` is `outer` or lies inside it
// (by identity: every ancestor of `inner`, symbolic links resolved, compared
// with `outer`).
bool IsWithin(const std::filesystem::path& inner, const std::filesystem::path& outer);

}  // namespace boundcheck::report
