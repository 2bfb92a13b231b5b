#pragma once
// The one reader of a whole file from outside whose size is capped (a plant file, a
// report folder's results.json read back by `summary`): a regular file only, checked
// by name before it is opened (so that a device is never opened: opening one can have
// effects) and again by the opened descriptor (a FIFO put there meanwhile cannot block:
// the open is non-blocking), at most `max_bytes` before and while it is read.
// The caller words the refusal in its own message shape from the typed problem.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace boundcheck {

enum class FileProblem {
  kMissing,      // stat(2) of the name failed: no such file, or it cannot be resolved
  kDirectory,    // a directory
  kNotRegular,   // a device, a FIFO, a socket
  kCannotOpen,   // open(2) failed
  kReadFailed,   // fstat(2) or read(2) failed
  kTooLarge,     // larger than max_bytes when opened (`size` is its size)
  kGrew,         // grew past max_bytes while it was read
};

struct BoundedFile {
  std::string text;                    // the bytes, when `problem` is empty
  std::optional<FileProblem> problem;  // why it was not read
  std::uintmax_t size = 0;             // the size stat(2) gave (kTooLarge)
  int error = 0;                       // errno of the failed call, 0 when none
};

// Never throws for a property of the file; std::bad_alloc only.
BoundedFile ReadBoundedRegularFile(const std::string& path, std::size_t max_bytes);

}  // namespace boundcheck
