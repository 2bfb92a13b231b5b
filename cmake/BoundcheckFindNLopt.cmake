# Finds NLopt and its C++ API (nlopt.hpp) and sets BOUNDCHECK_NLOPT_TARGET to the
# imported target to link, or to "" when there is none:
# - NLopt::nlopt_cxx where the C++ library is a package of its own, as Debian's
#   libnlopt-cxx-dev installs it: <libdir>/cmake/nlopt_cxx/NLoptConfig.cmake, beside
#   the C library's <libdir>/cmake/nlopt/NLoptConfig.cmake;
# - else NLopt::nlopt (an upstream build: one library under nlopt.hpp; boundcheck uses
#   only algorithms of the C library, LN_SBPLX, LN_NELDERMEAD and LN_BOBYQA).
# The package is found by CMake's own rules (NLopt_DIR, CMAKE_PREFIX_PATH, the system
# prefixes); when they find the C package, its sibling folder nlopt_cxx/ is tried
# next. Used by CMakeLists.txt, fuzz/CMakeLists.txt and the installed package's
# boundcheckConfig.cmake (which requires the target the libraries were built with).
if(NOT TARGET NLopt::nlopt_cxx AND NOT TARGET NLopt::nlopt)
  find_package(NLopt CONFIG QUIET)
  if(NLopt_FOUND AND NOT TARGET NLopt::nlopt_cxx)
    get_filename_component(_boundcheck_nlopt_cxx_dir "${NLopt_DIR}/../nlopt_cxx" ABSOLUTE)
    if(EXISTS "${_boundcheck_nlopt_cxx_dir}/NLoptConfig.cmake")
      unset(NLopt_DIR)
      unset(NLopt_DIR CACHE)
      find_package(NLopt CONFIG QUIET HINTS "${_boundcheck_nlopt_cxx_dir}" NO_DEFAULT_PATH)
    endif()
    unset(_boundcheck_nlopt_cxx_dir)
  endif()
endif()
if(TARGET NLopt::nlopt_cxx)
  set(BOUNDCHECK_NLOPT_TARGET NLopt::nlopt_cxx)
elseif(TARGET NLopt::nlopt)
  set(BOUNDCHECK_NLOPT_TARGET NLopt::nlopt)
else()
  set(BOUNDCHECK_NLOPT_TARGET "")
endif()
