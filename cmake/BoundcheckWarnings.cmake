# boundcheck_warnings: an INTERFACE target with this build's warnings, its -march flag
# (BOUNDCHECK_ARCH_FLAGS, cmake/BoundcheckArch.cmake) and, with BOUNDCHECK_SANITIZE, the
# sanitizers. Every target of the project links it inside $<BUILD_INTERFACE:...>, so an
# installed consumer gets none of them.
add_library(boundcheck_warnings INTERFACE)
target_compile_options(boundcheck_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter
  -Werror=switch            # a switch over an enum (a noise law, lib/noise_law.h) misses a case
  -Wno-maybe-uninitialized  # GCC 12 false positives inside Eigen AVX-512 kernels
  -Wno-restrict             # GCC 12 false positive on std::string concatenation (PR 105329)
  -Wno-array-bounds -Wno-stringop-overflow -Wno-stringop-overread  # the same family of GCC 12
                            # false positives inside std::string's memcpy (bounds/quantities.cc
                            # under -march=x86-64-v3: push_back of a string literal "reads 22
                            # bytes from a region of size 16")
  -fno-math-errno)          # no errno from sqrt/log: lets loops calling std::sqrt vectorise (lib/sim)
if(BOUNDCHECK_ARCH_FLAGS)  # empty in the sanitizer build (cmake/BoundcheckArch.cmake)
  target_compile_options(boundcheck_warnings INTERFACE ${BOUNDCHECK_ARCH_FLAGS})
endif()
if(BOUNDCHECK_SANITIZE)
  # The sanitizer build's own light flags: -O1 (the last -O on the line wins) and no
  # -march (docs/build-notes.md, "Sanitizers"). scripts/sanitize.sh builds and runs
  # the Catch2 tests this way.
  target_compile_options(boundcheck_warnings INTERFACE -O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(boundcheck_warnings INTERFACE -fsanitize=address,undefined)
endif()
