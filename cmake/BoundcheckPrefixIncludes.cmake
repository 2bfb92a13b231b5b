# cmake -DIN=SOURCE_HEADER -DOUT=INSTALLED_HEADER -P cmake/BoundcheckPrefixIncludes.cmake
#
# The installed copy of a public header (cmake/BoundcheckInstall.cmake): the same text,
# except that its includes of boundcheck's own headers name them under the package's
# prefix, `#include "lib/problem.h"` -> `#include "boundcheck/lib/problem.h"` (likewise
# bounds/ and checks/). A consumer then has P/include on its path and nothing of
# boundcheck's layout: a consumer's own include/lib/problem.h can never be taken for
# boundcheck's (tests/consumer/run.sh checks both). In the source tree the floors
# include each other by their folder names, with the repository root on the path.
if(NOT DEFINED IN OR NOT DEFINED OUT)
  message(FATAL_ERROR "BoundcheckPrefixIncludes.cmake: give -DIN=... and -DOUT=...")
endif()
file(READ "${IN}" text)
string(REGEX REPLACE "#include \"(lib|bounds|checks)/" "#include \"boundcheck/\\1/" prefixed "${text}")
# Write only on a change, so that a rebuild does not touch (and reinstall) what is current.
if(EXISTS "${OUT}")
  file(READ "${OUT}" current)
  if(current STREQUAL prefixed)
    return()
  endif()
endif()
file(WRITE "${OUT}" "${prefixed}")
