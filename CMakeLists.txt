# boundcheck: the paper's bounds, the closed-loop simulator and the checks of its claims.
# This file is the map of the build; docs/build-notes.md says how to build, the options,
# and why the build is set up as it is (compile time, the sanitizer builds, CI).
#   1. options            4. the four floors: lib <- bounds <- checks <- app
#   2. dependencies       5. the executables: boundcheck, boundcheck-mpi
#   3. compile flags      6. python/, tests/, bench/, the install
cmake_minimum_required(VERSION 3.20)
project(boundcheck VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 compiles a C probe

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ---- 1. Options ---------------------------------------------------------------------
# The top-level project, or added by add_subdirectory/FetchContent into another one
# (CMake 3.21's PROJECT_IS_TOP_LEVEL, for 3.20).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(BOUNDCHECK_TOP_LEVEL ON)
else()
  set(BOUNDCHECK_TOP_LEVEL OFF)
endif()
if(BOUNDCHECK_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(BOUNDCHECK_BUILD_TESTS "Build the tests (tests/; needs Catch2 2.13)" ${BOUNDCHECK_TOP_LEVEL})
option(BOUNDCHECK_BUILD_BENCHES "Define the benchmark targets (bench/; built on demand, never by all)" ${BOUNDCHECK_TOP_LEVEL})
option(BOUNDCHECK_INSTALL "Define the install rules (cmake --install)" ${BOUNDCHECK_TOP_LEVEL})
option(BOUNDCHECK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The instruction set (cmake/BoundcheckArch.cmake). Results follow it: by default every
# CPU that runs x86-64-v3 gets the same bits, the committed reports included
# (docs/report.md, "Reproducible across CPUs").
option(BOUNDCHECK_NATIVE "Optimise for the build machine's CPU (-march=native); results then follow its vector width" OFF)
set(BOUNDCHECK_ARCH "auto" CACHE STRING
  "-march level when BOUNDCHECK_NATIVE is OFF: auto (x86-64-v3 if the build machine runs it, else the compiler's default), a level such as x86-64-v3, or none")
# The fixed-size lane kernels (lib/sim/detail/kernel_fixed_*.cc) give the same bits as
# the run-time-sized one (tests/lib/sim_kernels_test.cc): OFF changes only speed and
# Result::kernel's name.
option(BOUNDCHECK_FIXED_KERNELS "Compile the simulator's fixed-size lane kernels (OFF: the run-time-sized lane kernel runs every size, with the same results)" ON)
# BOUNDCHECK_PCH (cmake/BoundcheckPrecompile.cmake), BOUNDCHECK_UNITY
# (cmake/BoundcheckUnity.cmake) and BOUNDCHECK_PYTHON (cmake/BoundcheckPython.cmake)
# are defined beside what they switch.

# ---- 2. Dependencies (Debian's packages: scripts/install-deps.sh) ---------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
include(cmake/BoundcheckFindNLopt.cmake)  # BOUNDCHECK_NLOPT_TARGET
if(NOT BOUNDCHECK_NLOPT_TARGET)
  message(FATAL_ERROR "NLopt's C++ API not found (Debian: libnlopt-cxx-dev); set NLopt_DIR "
    "to the folder of its NLoptConfig.cmake")
endif()
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)  # app/shard/: shard files, simulate --dump
find_package(MPI COMPONENTS CXX)          # boundcheck-mpi (app/mpi/) when found
include(cmake/BoundcheckPython.cmake)     # the interpreter, pybind11, BOUNDCHECK_PYTHON
# Catch2: tests/CMakeLists.txt, only when the tests are built.

# ---- 3. Compile flags -----------------------------------------------------------------
include(GNUInstallDirs)
include(cmake/BoundcheckArch.cmake)            # BOUNDCHECK_ARCH_FLAGS
include(cmake/BoundcheckEigenAlignment.cmake)  # BOUNDCHECK_EIGEN_ALIGN_BYTES
include(cmake/BoundcheckWarnings.cmake)        # boundcheck_warnings
include(cmake/BoundcheckPrecompile.cmake)      # boundcheck_precompile(TARGET ...)
include(cmake/BoundcheckUnity.cmake)           # boundcheck_unity(TARGET)
# app/, the executables and the Python bindings at -O1 after the build type's flags
# (the last -O wins): their numerics run in the libraries below
# (docs/build-notes.md, "Build time"). lib, bounds and checks keep the build type's.
set(BOUNDCHECK_COMMAND_LAYER_OPT -O1)

# ---- 4. The four floors: one static library each, built from its folder's .cc files --
# A floor links only the one below it (docs/architecture.md). The warnings and the
# -march flag are for this build only ($<BUILD_INTERFACE:...>); an installed consumer
# gets the Eigen alignment the libraries were built with, since Eigen objects cross
# the boundary (cmake/BoundcheckEigenAlignment.cmake).
add_library(boundcheck_random123 INTERFACE)
target_include_directories(boundcheck_random123 INTERFACE $<BUILD_INTERFACE:${RANDOM123_INCLUDE_DIR}>)

# lib/: the model (linear algebra, plant files, statistics) and lib/sim/, the simulator.
file(GLOB_RECURSE BOUNDCHECK_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/*.cc)
add_library(boundcheck_lib STATIC ${BOUNDCHECK_LIB_SOURCES})
boundcheck_precompile(boundcheck_lib)
target_include_directories(boundcheck_lib PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)  # consumers: <boundcheck/...> only
target_link_libraries(boundcheck_lib PUBLIC Eigen3::Eigen Boost::boost fmt::fmt tomlplusplus::tomlplusplus
  nlohmann_json::nlohmann_json Threads::Threads $<BUILD_INTERFACE:boundcheck_random123>
  $<INSTALL_INTERFACE:boundcheck::random123> $<BUILD_INTERFACE:boundcheck_warnings>)
target_compile_definitions(boundcheck_lib PUBLIC BOUNDCHECK_VERSION="${PROJECT_VERSION}"
  EIGEN_MAX_ALIGN_BYTES=${BOUNDCHECK_EIGEN_ALIGN_BYTES}
  EIGEN_MAX_STATIC_ALIGN_BYTES=${BOUNDCHECK_EIGEN_ALIGN_BYTES})
if(NOT BOUNDCHECK_FIXED_KERNELS)
  target_compile_definitions(boundcheck_lib PUBLIC BOUNDCHECK_FIXED_KERNELS=0)
endif()
# The simulator's lane kernels once more for x86-64-v4, picked at run time
# (cmake/BoundcheckArch.cmake, BOUNDCHECK_DISPATCH); after every setting of the library.
boundcheck_sim_isa_variants(boundcheck_lib)

# bounds/: the paper's explicit quantities.
file(GLOB_RECURSE BOUNDCHECK_BOUNDS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bounds/*.cc)
add_library(boundcheck_bounds STATIC ${BOUNDCHECK_BOUNDS_SOURCES})
boundcheck_precompile(boundcheck_bounds)
target_link_libraries(boundcheck_bounds PUBLIC boundcheck_lib ${BOUNDCHECK_NLOPT_TARGET})

# checks/: the claims of the paper as checks.
file(GLOB_RECURSE BOUNDCHECK_CHECKS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/checks/*.cc)
add_library(boundcheck_checks STATIC ${BOUNDCHECK_CHECKS_SOURCES})
boundcheck_precompile(boundcheck_checks)
target_link_libraries(boundcheck_checks PUBLIC boundcheck_bounds)

# boundcheck::boundcheck: all three, what a consumer links (include/boundcheck/boundcheck.h).
add_library(boundcheck_all INTERFACE)
target_link_libraries(boundcheck_all INTERFACE boundcheck_checks)

# app/: the top floor, the command's subcommands, the certify run and the report
# renderers (not installed; app/cli/main.cc and app/mpi/ are the executables').
file(GLOB_RECURSE BOUNDCHECK_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/*.cc)
list(FILTER BOUNDCHECK_APP_SOURCES EXCLUDE REGEX "/app/cli/main\\.cc$")
list(FILTER BOUNDCHECK_APP_SOURCES EXCLUDE REGEX "/app/mpi/")
add_library(boundcheck_app STATIC ${BOUNDCHECK_APP_SOURCES})
boundcheck_precompile(boundcheck_app <CLI/CLI.hpp>)
boundcheck_unity(boundcheck_app)
target_compile_options(boundcheck_app PRIVATE ${BOUNDCHECK_COMMAND_LAYER_OPT})
target_link_libraries(boundcheck_app PUBLIC boundcheck_checks CLI11::CLI11 ${HDF5_LIBRARIES})
target_include_directories(boundcheck_app PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(boundcheck_app PUBLIC ${HDF5_DEFINITIONS})
target_compile_definitions(boundcheck_app PRIVATE BOUNDCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The same names inside a build that adds boundcheck as a subproject as after
# find_package(boundcheck): boundcheck::lib, ::bounds, ::checks, ::boundcheck (and
# ::app, which is not installed).
set_target_properties(boundcheck_lib PROPERTIES EXPORT_NAME lib)
set_target_properties(boundcheck_bounds PROPERTIES EXPORT_NAME bounds)
set_target_properties(boundcheck_checks PROPERTIES EXPORT_NAME checks)
set_target_properties(boundcheck_all PROPERTIES EXPORT_NAME boundcheck)
add_library(boundcheck::lib ALIAS boundcheck_lib)
add_library(boundcheck::bounds ALIAS boundcheck_bounds)
add_library(boundcheck::checks ALIAS boundcheck_checks)
add_library(boundcheck::app ALIAS boundcheck_app)
add_library(boundcheck::boundcheck ALIAS boundcheck_all)
if(BOUNDCHECK_PYTHON)  # the module links the static libraries into a shared object
  set_target_properties(boundcheck_lib boundcheck_bounds boundcheck_checks boundcheck_app
    PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# ---- 5. The executables -------------------------------------------------------------
add_executable(boundcheck ${PROJECT_SOURCE_DIR}/app/cli/main.cc)
target_link_libraries(boundcheck PRIVATE boundcheck_app)
target_compile_options(boundcheck PRIVATE ${BOUNDCHECK_COMMAND_LAYER_OPT})

# The same subcommands over MPI ranks (docs/cluster.md).
if(MPI_CXX_FOUND)
  file(GLOB BOUNDCHECK_MPI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/mpi/*.cc)
  add_executable(boundcheck-mpi ${BOUNDCHECK_MPI_SOURCES})
  target_link_libraries(boundcheck-mpi PRIVATE boundcheck_app MPI::MPI_CXX)
  target_compile_options(boundcheck-mpi PRIVATE ${BOUNDCHECK_COMMAND_LAYER_OPT})
  boundcheck_unity(boundcheck-mpi)
endif()

# ---- 6. The Python module, the tests, the benches, the install ------------------------
if(BOUNDCHECK_PYTHON)
  add_subdirectory(python)
endif()
if(BOUNDCHECK_BUILD_TESTS)
  enable_testing()  # here, so that ctest runs from the build folder's top
  add_subdirectory(tests)
endif()
if(BOUNDCHECK_BUILD_BENCHES)
  add_subdirectory(bench)
endif()
# What is public: every header of lib/, bounds/, checks/ is in one of the two lists of
# cmake/BoundcheckHeaders.cmake (a warning here, a failing test in tests/, otherwise).
include(cmake/BoundcheckHeaders.cmake)
if(BOUNDCHECK_TOP_LEVEL)
  boundcheck_check_header_lists(${PROJECT_SOURCE_DIR} WARNING)
endif()
if(BOUNDCHECK_INSTALL)
  include(cmake/BoundcheckInstall.cmake)  # the libraries, the public headers, the package
endif()
