# boundcheck_precompile(TARGET [HEADER...]): precompile the heavy third-party
# headers nearly every file includes (BOUNDCHECK_PCH_HEADERS, plus HEADERs), so
# that each target parses them once instead of once per file. Most of the
# compiler's time in a file is parsing and instantiating these; CI has two cores
# and no compiler cache. Used by the main build and by fuzz/CMakeLists.txt.
option(BOUNDCHECK_PCH "Precompile the heavy third-party headers (Eigen, fmt, nlohmann-json, Catch2)" ON)
set(BOUNDCHECK_PCH_HEADERS <algorithm> <cmath> <cstdint> <functional> <map> <memory> <optional>
  <stdexcept> <string> <string_view> <vector> <Eigen/Dense> <fmt/format.h> <nlohmann/json.hpp>)
function(boundcheck_precompile target)
  if(BOUNDCHECK_PCH)
    target_precompile_headers(${target} PRIVATE ${BOUNDCHECK_PCH_HEADERS} ${ARGN})
  endif()
endfunction()
