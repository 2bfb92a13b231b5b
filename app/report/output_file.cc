#include "app/report/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>
#include <system_error>

#include <fmt/format.h>

#include "app/report/output_dir.h"
#include "lib/errors.h"

#ifndef RENAME_NOREPLACE
#define RENAME_NOREPLACE (1 << 0)
#endif

namespace boundcheck::report {
namespace fs = std::filesystem;

namespace {

std::string ErrnoText() { return std::strerror(errno); }

void SyncToDisk(const fs::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// `p` is `base` or below it (both absolute and normalised).
bool LexicallyInside(const fs::path& p, const fs::path& base) {
  const fs::path rel = p.lexically_relative(base);
  return !rel.empty() && *rel.begin() != "..";
}

}  // namespace

fs::path NormalisedPath(const fs::path& path) {
  std::error_code ec;
  fs::path p = fs::absolute(path, ec).lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();
  return p;
}

fs::path TemporarySibling(const fs::path& target, const char* kind) {
  std::random_device rd;
  return target.parent_path() /
         fmt::format(".{}.{}-{:08x}", target.filename().string(), kind, rd());
}

bool SameFile(const fs::path& a, const fs::path& b) {
  struct stat sa {}, sb {};
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

bool IsWithin(const fs::path& inner, const fs::path& outer) {
  std::error_code ec;
  fs::path p = fs::canonical(inner, ec);
  if (ec) return false;
  for (;;) {
    if (SameFile(p, outer)) return true;
    if (p == p.parent_path() || p.empty()) return false;
    p = p.parent_path();
  }
}

fs::path ResolveOutputFile(const fs::path& path, const std::string& what) {
  fs::path p = NormalisedPath(path);
  std::error_code ec;
  // The folder with its symbolic links resolved: one file, one spelling.
  const fs::path folder = fs::weakly_canonical(p.parent_path(), ec);
  if (!ec && !p.filename().empty()) p = folder / p.filename();
  ec.clear();
  if (fs::is_symlink(fs::symlink_status(p, ec))) {
    const fs::path resolved = fs::canonical(p, ec);
    if (ec) {
      std::error_code ignored;
      throw InputError(fmt::format(
          "{} is '{}', but must not be a symbolic link that {} (it points to '{}')", what,
          path.string(),
          ec == std::errc::too_many_symbolic_link_levels ? "loops" : "leads nowhere",
          fs::read_symlink(p, ignored).string()));
    }
    p = resolved;  // written through: the link stays
  }
  return p;
}

// ------------------------------------------------------------------ OutputPlan

void OutputPlan::AddInput(const fs::path& path) {
  if (!path.empty()) inputs_.push_back(path);
}

void OutputPlan::AddFile(const fs::path& path, const std::string& option, bool force,
                         MadeByBoundcheck made) {
  outputs_.push_back({path, option, false, force, std::move(made)});
}

void OutputPlan::AddFolder(const fs::path& path, const std::string& option) {
  outputs_.push_back({path, option, true, false, {}});
}

void OutputPlan::Check() {
  std::vector<fs::path> resolved;
  for (Output& o : outputs_) {
    const std::string what = fmt::format("{}: {}", command_, o.option);
    const auto refuse = [&](const std::string& rule) {
      throw InputError(fmt::format("{} is '{}', but must {}", what, o.path.string(), rule));
    };
    if (o.path.empty()) {
      throw InputError(fmt::format("{} is empty, but must name a {}", what,
                                   o.folder ? "folder" : "file"));
    }
    fs::path target;
    std::error_code ec;
    if (o.folder) {
      target = CheckOutputFolderUsable(o.path);
      for (const fs::path& input : inputs_) {
        if (IsWithin(input, target))
          refuse(fmt::format("not be or hold '{}', an input of this run", input.string()));
      }
    } else {
      target = ResolveOutputFile(o.path, what);
      const std::string name = target.filename().string();
      if (name.empty() || name == "." || name == "..") refuse("name a file");
      const fs::file_status status = fs::status(target, ec);
      for (const fs::path& input : inputs_) {
        if (SameFile(target, input))
          refuse(fmt::format("not be '{}', an input of this run", input.string()));
      }
      if (fs::exists(status)) {
        if (fs::is_directory(status)) refuse("name a file, not an existing folder");
        if (!fs::is_regular_file(status))
          refuse("name a regular file (it exists and is a FIFO, device or socket)");
        if (!(o.made && o.made(target)) && !o.force)
          refuse("not be an existing file that boundcheck did not write (give --force to "
                 "replace it)");
        o.replaces = true;
      }
      const fs::path parent = target.parent_path();
      if (!fs::is_directory(parent, ec) || ::access(parent.c_str(), W_OK | X_OK) != 0)
        refuse(fmt::format("be in a writable folder ('{}' is not one)", parent.string()));
    }
    // Nothing is written inside a folder this run reads (a summary's report
    // folders): it would change that input, or make it the user's folder.
    {
      fs::path existing = target.parent_path();
      while (!existing.empty() && !fs::exists(existing, ec) && existing != existing.parent_path())
        existing = existing.parent_path();
      for (const fs::path& input : inputs_) {
        if (fs::is_directory(input, ec) && IsWithin(existing, input))
          refuse(fmt::format("not be inside '{}', a folder this run reads", input.string()));
      }
    }
    for (std::size_t k = 0; k < resolved.size(); ++k) {
      const Output& other = outputs_[k];
      const bool same = resolved[k] == target || SameFile(resolved[k], target);
      const bool nested = (other.folder && LexicallyInside(target, resolved[k])) ||
                          (o.folder && LexicallyInside(resolved[k], target));
      if (same || nested)
        refuse(fmt::format("not be or hold the output of {} ('{}')", other.option,
                           other.path.string()));
    }
    resolved.push_back(target);
  }
}

bool OutputPlan::Replaces(const fs::path& path) const {
  for (const Output& o : outputs_) {
    if (o.path == path) return o.replaces;
  }
  return false;
}

// ------------------------------------------------------------------ AtomicFile

AtomicFile::AtomicFile(const fs::path& target, bool replace)
    : target_(ResolveOutputFile(target, "output file")), replace_(replace) {
  for (int attempt = 0;; ++attempt) {
    temp_ = TemporarySibling(target_, "tmp");
    const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return;
    }
    if (errno == EEXIST && attempt < 16) continue;
    const std::string why = ErrnoText();
    temp_.clear();
    throw InputError(fmt::format("cannot write '{}': {}", target_.string(), why));
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_ && !temp_.empty()) ::unlink(temp_.c_str());
}

void AtomicFile::Commit() {
  SyncToDisk(temp_, O_RDONLY);
  int rc = 0;
  if (replace_) {
    // The replacement keeps the permissions of the file it replaces (a 0600 dump
    // stays private), not those a new file gets from the umask.
    struct stat old {};
    if (::stat(target_.c_str(), &old) == 0) ::chmod(temp_.c_str(), old.st_mode & 07777);
    rc = std::rename(temp_.c_str(), target_.c_str());
  } else {
    rc = ::renameat2(AT_FDCWD, temp_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE);
    if (rc != 0 && (errno == EINVAL || errno == ENOSYS)) {
      // A file system without RENAME_NOREPLACE: link() never replaces either.
      rc = ::link(temp_.c_str(), target_.c_str());
      if (rc == 0) ::unlink(temp_.c_str());
    }
  }
  if (rc != 0) {
    const std::string why =
        errno == EEXIST ? "it appeared while this run was writing it, and is kept" : ErrnoText();
    ::unlink(temp_.c_str());
    temp_.clear();
    throw InputError(fmt::format("cannot write '{}': {}", target_.string(), why));
  }
  committed_ = true;
  SyncToDisk(target_.parent_path(), O_RDONLY | O_DIRECTORY);
}

void WriteFileAtomically(const fs::path& target, const std::string& text, bool replace) {
  AtomicFile file(target, replace);
  {
    std::FILE* f = std::fopen(file.path().c_str(), "wb");
    const bool ok = f && std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const bool closed = f && std::fclose(f) == 0;
    if (!ok || !closed)
      throw InputError(fmt::format("cannot write '{}': {}", file.target().string(), ErrnoText()));
  }
  file.Commit();
}

}  // namespace boundcheck::report
