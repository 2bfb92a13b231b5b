#include "lib/bounded_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <vector>

namespace boundcheck {

BoundedFile ReadBoundedRegularFile(const std::string& path, std::size_t max_bytes) {
  BoundedFile out;
  const auto refuse = [&out](FileProblem problem, int error = 0) {
    out.problem = problem;
    out.error = error;
    out.text.clear();
    return out;
  };
  // By name first (following links, as open does).
  struct stat named {};
  if (::stat(path.c_str(), &named) != 0) {
    return refuse(FileProblem::kMissing, errno);
  }
  if (S_ISDIR(named.st_mode)) return refuse(FileProblem::kDirectory);
  if (!S_ISREG(named.st_mode)) return refuse(FileProblem::kNotRegular);
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return refuse(FileProblem::kCannotOpen, errno);
  struct Close {
    int fd;
    ~Close() { ::close(fd); }
  } close_fd{fd};
  struct stat opened {};
  if (::fstat(fd, &opened) != 0) return refuse(FileProblem::kReadFailed, errno);
  if (S_ISDIR(opened.st_mode)) return refuse(FileProblem::kDirectory);
  if (!S_ISREG(opened.st_mode)) return refuse(FileProblem::kNotRegular);
  out.size = static_cast<std::uintmax_t>(opened.st_size);
  if (out.size > max_bytes) return refuse(FileProblem::kTooLarge);
  out.text.reserve(static_cast<std::size_t>(out.size));
  std::vector<char> buffer(1 << 16);
  for (;;) {
    const ssize_t got = ::read(fd, buffer.data(), buffer.size());
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) return refuse(FileProblem::kReadFailed, errno);
    if (got == 0) break;
    if (out.text.size() + static_cast<std::size_t>(got) > max_bytes) return refuse(FileProblem::kGrew);
    out.text.append(buffer.data(), static_cast<std::size_t>(got));
  }
  return out;
}

}  // namespace boundcheck
