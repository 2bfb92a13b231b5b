cmake_minimum_required(VERSION 3.20)
project(boundcheck VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 compiles a C probe

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BOUNDCHECK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The instruction set the libraries are compiled for. Results follow it: Eigen's
# reductions and products sum in an order set by the vector width, so the
# adversarial searches' last digits differ between an AVX2 and an AVX-512 build
# (docs/report.md, "Reproducible across CPUs"). By default every CPU that
# runs x86-64-v3 (AVX2, FMA) gets the same bits, the committed reports included;
# BOUNDCHECK_NATIVE=ON trades that for -march=native (the AVX-512 lane backend).
option(BOUNDCHECK_NATIVE "Optimise for the build machine's CPU (-march=native); results then follow its vector width" OFF)
set(BOUNDCHECK_ARCH "auto" CACHE STRING
  "-march level when BOUNDCHECK_NATIVE is OFF: auto (x86-64-v3 if the build machine runs it, else the compiler's default), a level such as x86-64-v3, or none")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
# The C++ API (libnlopt-cxx-dev) ships its own config beside the C one.
find_package(NLopt CONFIG REQUIRED NAMES NLopt PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_package(Catch2 2.13 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
# Shard files and simulate --dump (app/shard/); Debian's libhdf5-dev (serial).
find_package(HDF5 REQUIRED COMPONENTS C)
# boundcheck-mpi (app/mpi/) is built when MPI is found (Debian: libopenmpi-dev).
find_package(MPI COMPONENTS CXX)

include(GNUInstallDirs)
include(cmake/BoundcheckArch.cmake)
include(cmake/BoundcheckEigenAlignment.cmake)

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
  # -O1, no -march=native: the sanitizer build's own light flags (at -O3 the
  # instrumented fixed-size kernels took 17+ minutes and 3.4 GB each; at -O1 about a
  # minute). The last -O on the line wins. scripts/sanitize.sh builds and runs the
  # Catch2 tests this way.
  target_compile_options(boundcheck_warnings INTERFACE -O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(boundcheck_warnings INTERFACE -fsanitize=address,undefined)
endif()

# Build time (CI has two cores and no compiler cache): each library precompiles the
# heavy third-party headers once (cmake/BoundcheckPrecompile.cmake), and the four test
# executables share one precompiled header; the command layer (app/), which calls the
# numerical libraries, is compiled at -O1 (about a third less than -O3) and the test
# files at -O0; lib, bounds and checks keep the build type's flags (-O2 instead of
# -O3 saves nothing on the lane kernels); the sanitizer build is -O1 throughout; app/
# and the tests compile in unity batches (BOUNDCHECK_UNITY, below). The
# benches are not part of `all`. scripts/test.sh builds the fuzzer beside the main
# build.
include(cmake/BoundcheckPrecompile.cmake)

# Unity batches for app/, its executables and the tests (boundcheck_unity,
# cmake/BoundcheckUnity.cmake); lib, bounds and checks stay one file per
# translation unit, so their machine code (and every result) does not depend on it.
include(cmake/BoundcheckUnity.cmake)

# The Python module links the static libraries into a shared object. Debian's
# interpreter by default: its dist-packages hold numpy, pytest and jsonschema.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(Python3_FOUND AND pybind11_FOUND)
  set(BOUNDCHECK_PYTHON_DEFAULT ON)
else()
  set(BOUNDCHECK_PYTHON_DEFAULT OFF)
endif()
option(BOUNDCHECK_PYTHON "Build the Python module boundcheck (python/)" ${BOUNDCHECK_PYTHON_DEFAULT})

# Every layer is one library, built from the .cc files of its folder; a layer
# links only the layer below it (lib <- bounds <- checks <- the command).
# The warnings and -march=native (boundcheck_warnings) are for this build only
# ($<BUILD_INTERFACE:...>): an installed consumer gets neither, but it does get
# the Eigen alignment the libraries were built with (BOUNDCHECK_EIGEN_ALIGN_BYTES,
# cmake/BoundcheckEigenAlignment.cmake), since Eigen objects cross the boundary.
add_library(boundcheck_random123 INTERFACE)
target_include_directories(boundcheck_random123 INTERFACE $<BUILD_INTERFACE:${RANDOM123_INCLUDE_DIR}>)

file(GLOB_RECURSE BOUNDCHECK_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/*.cc)
add_library(boundcheck_lib STATIC ${BOUNDCHECK_LIB_SOURCES})
boundcheck_precompile(boundcheck_lib)
target_include_directories(boundcheck_lib PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/boundcheck>)
target_link_libraries(boundcheck_lib PUBLIC Eigen3::Eigen Boost::boost fmt::fmt tomlplusplus::tomlplusplus
  nlohmann_json::nlohmann_json Threads::Threads $<BUILD_INTERFACE:boundcheck_random123>
  $<INSTALL_INTERFACE:boundcheck::random123> $<BUILD_INTERFACE:boundcheck_warnings>)
target_compile_definitions(boundcheck_lib PUBLIC BOUNDCHECK_VERSION="${PROJECT_VERSION}"
  EIGEN_MAX_ALIGN_BYTES=${BOUNDCHECK_EIGEN_ALIGN_BYTES}
  EIGEN_MAX_STATIC_ALIGN_BYTES=${BOUNDCHECK_EIGEN_ALIGN_BYTES})

file(GLOB_RECURSE BOUNDCHECK_BOUNDS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bounds/*.cc)
add_library(boundcheck_bounds STATIC ${BOUNDCHECK_BOUNDS_SOURCES})
boundcheck_precompile(boundcheck_bounds)
target_link_libraries(boundcheck_bounds PUBLIC boundcheck_lib NLopt::nlopt_cxx)

file(GLOB_RECURSE BOUNDCHECK_CHECKS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/checks/*.cc)
add_library(boundcheck_checks STATIC ${BOUNDCHECK_CHECKS_SOURCES})
boundcheck_precompile(boundcheck_checks)
target_link_libraries(boundcheck_checks PUBLIC boundcheck_bounds)

# boundcheck::boundcheck: what a consumer links (cmake/boundcheckConfig.cmake.in).
add_library(boundcheck_all INTERFACE)
target_link_libraries(boundcheck_all INTERFACE boundcheck_checks)
set_target_properties(boundcheck_lib PROPERTIES EXPORT_NAME lib)
set_target_properties(boundcheck_bounds PROPERTIES EXPORT_NAME bounds)
set_target_properties(boundcheck_checks PROPERTIES EXPORT_NAME checks)
set_target_properties(boundcheck_all PROPERTIES EXPORT_NAME boundcheck)
if(BOUNDCHECK_PYTHON)
  set_target_properties(boundcheck_lib boundcheck_bounds boundcheck_checks PROPERTIES
    POSITION_INDEPENDENT_CODE ON)
endif()

# The top floor (app/): the certify run, the report renderers and the
# command's subcommands; app/cli/main.cc is the `boundcheck` executable.
file(GLOB_RECURSE BOUNDCHECK_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/*.cc)
list(FILTER BOUNDCHECK_APP_SOURCES EXCLUDE REGEX "/app/cli/main\\.cc$")
list(FILTER BOUNDCHECK_APP_SOURCES EXCLUDE REGEX "/app/mpi/")
add_library(boundcheck_app STATIC ${BOUNDCHECK_APP_SOURCES})
boundcheck_precompile(boundcheck_app <CLI/CLI.hpp>)
boundcheck_unity(boundcheck_app)
# The command layer parses options, reads and writes files and renders reports; the
# numerics it calls live in the libraries below, so -O1 (after the build type's
# -O3) costs little at run time and about a third of its compile time. The same
# flags for everything built on it: the executables and the Python bindings.
set(BOUNDCHECK_COMMAND_LAYER_OPT -O1)
target_compile_options(boundcheck_app PRIVATE ${BOUNDCHECK_COMMAND_LAYER_OPT})
target_link_libraries(boundcheck_app PUBLIC boundcheck_checks CLI11::CLI11 ${HDF5_LIBRARIES})
target_include_directories(boundcheck_app PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(boundcheck_app PUBLIC ${HDF5_DEFINITIONS})
target_compile_definitions(boundcheck_app PRIVATE BOUNDCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(BOUNDCHECK_PYTHON)
  set_target_properties(boundcheck_app PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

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

include(cmake/BoundcheckInstall.cmake)
if(BOUNDCHECK_PYTHON)
  add_subdirectory(python)
endif()

# Benchmarks: each bench/*.cc is an executable, built on demand (not by `all`, which
# CI builds: they are about 1.5 CPU-minutes of compiling that no test runs):
# `cmake --build build --target bench_sim` builds one, `--target bench` builds and
# runs them all.
file(GLOB BOUNDCHECK_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cc)
add_custom_target(bench)
foreach(src ${BOUNDCHECK_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} EXCLUDE_FROM_ALL ${src})
  target_link_libraries(${name} PRIVATE boundcheck_checks)
  target_compile_definitions(${name} PRIVATE BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>")
  add_dependencies(${name} boundcheck)
  add_custom_command(TARGET bench POST_BUILD COMMAND $<TARGET_FILE:${name}> VERBATIM)
  add_dependencies(bench ${name})
endforeach()
# bench_mpi runs the commands themselves.
target_compile_definitions(bench_mpi PRIVATE BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>")
add_dependencies(bench_mpi boundcheck)
if(MPI_CXX_FOUND)
  target_compile_definitions(bench_mpi PRIVATE BOUNDCHECK_MPI_BINARY="$<TARGET_FILE:boundcheck-mpi>"
    MPIEXEC_BINARY="${MPIEXEC_EXECUTABLE}")
  add_dependencies(bench_mpi boundcheck-mpi)
endif()

# Tests: one Catch2 executable per layer, each test case registered with ctest.
enable_testing()
include(Catch)
add_library(boundcheck_catch_main OBJECT ${PROJECT_SOURCE_DIR}/tests/catch_main.cc)
target_link_libraries(boundcheck_catch_main PUBLIC Catch2::Catch2 boundcheck_warnings)
target_compile_options(boundcheck_catch_main PRIVATE -O0)  # Catch2's runner: 50 s at -O3, 36 s at -O1
# Each layer's tests link that layer's library (tests/app also runs the built command).
set(BOUNDCHECK_TEST_LIBRARY_lib boundcheck_lib)
set(BOUNDCHECK_TEST_LIBRARY_bounds boundcheck_bounds)
set(BOUNDCHECK_TEST_LIBRARY_checks boundcheck_checks)
set(BOUNDCHECK_TEST_LIBRARY_app boundcheck_app)
foreach(layer lib bounds checks app)
  file(GLOB_RECURSE layer_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${layer}/*_test.cc)
  if(layer_tests)
    add_executable(test_${layer} ${layer_tests} $<TARGET_OBJECTS:boundcheck_catch_main>)
    target_link_libraries(test_${layer} PRIVATE ${BOUNDCHECK_TEST_LIBRARY_${layer}} Catch2::Catch2)
    # One precompiled header for the four test executables: test_lib makes it and the
    # others reuse it (their flags differ only in macros and include paths the header
    # does not use, -DNLOPT_DLL and HDF5's; GCC's -Winvalid-pch, on, would say if it
    # were refused). A precompiled header costs 50-100 CPU-s; CI has two cores.
    if(layer STREQUAL "lib")
      boundcheck_precompile(test_lib <catch2/catch.hpp>)
    elseif(BOUNDCHECK_PCH)
      target_precompile_headers(test_${layer} REUSE_FROM test_lib)
    endif()
    # -O0 after the build type's -O3 (the last -O wins): a fifth less compile time than
    # -O1; the suite ran no slower (the work the tests wait for runs in the libraries).
    target_compile_options(test_${layer} PRIVATE -O0)
    boundcheck_unity(test_${layer})
    target_compile_definitions(test_${layer} PRIVATE BOUNDCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>")
    add_dependencies(test_${layer} boundcheck)
    catch_discover_tests(test_${layer} TEST_PREFIX "${layer}: " PROPERTIES TIMEOUT 900 LABELS catch2)
  endif()
endforeach()

# Tests that run other tools (shard files, dump, MPI; docs/cluster.md). A
# missing tool makes the test fail, never skip.
add_test(NAME "app: simulate --dump read with h5py"
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/app/dump_h5py_test.py)
set_tests_properties("app: simulate --dump read with h5py" PROPERTIES
  ENVIRONMENT "BOUNDCHECK_BINARY=$<TARGET_FILE:boundcheck>" TIMEOUT 300)
if(MPI_CXX_FOUND)
  add_test(NAME "app: mpirun -np 2 boundcheck-mpi equals boundcheck"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/app/mpi_test.sh $<TARGET_FILE:boundcheck>
      $<TARGET_FILE:boundcheck-mpi> ${MPIEXEC_EXECUTABLE})
  set_tests_properties("app: mpirun -np 2 boundcheck-mpi equals boundcheck" PROPERTIES TIMEOUT 600)
else()
  add_test(NAME "app: mpirun -np 2 boundcheck-mpi equals boundcheck"
    COMMAND sh -c "echo 'MPI was not found at configure time, so boundcheck-mpi was not built (scripts/install-deps.sh installs libopenmpi-dev openmpi-bin)'; exit 1")
endif()
add_test(NAME "app: docs/cluster.md example runs as written"
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/app/cluster_doc_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties("app: docs/cluster.md example runs as written" PROPERTIES TIMEOUT 600)

# The installed package, used by a project of its own (tests/consumer/).
add_test(NAME "consumer: find_package(boundcheck) against a fresh install"
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/consumer/run.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties("consumer: find_package(boundcheck) against a fresh install" PROPERTIES TIMEOUT 600)

# Python tests (pytest under Debian's interpreter; a missing pytest, numpy or
# jsonschema fails them): the module (tests/python/test_module.py) and the
# command's JSON outputs against docs/schema/, --set, JSON plant files and sweep
# (tests/python/test_cli_json.py).
if(NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
set(BOUNDCHECK_PYTEST ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider)
set(BOUNDCHECK_PYTEST_ENV "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "PYTHONDONTWRITEBYTECODE=1"
  "BOUNDCHECK_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "BOUNDCHECK_BINARY=$<TARGET_FILE:boundcheck>")
if(BOUNDCHECK_PYTHON)
  add_test(NAME "python: the module boundcheck"
    COMMAND ${BOUNDCHECK_PYTEST} ${PROJECT_SOURCE_DIR}/tests/python/test_module.py)
else()
  add_test(NAME "python: the module boundcheck"
    COMMAND sh -c "echo 'the Python module was not built: Python3 development files or pybind11 missing' >&2; exit 1")
endif()
add_test(NAME "python: JSON outputs and schemas, --set, JSON plant files, sweep"
  COMMAND ${BOUNDCHECK_PYTEST} ${PROJECT_SOURCE_DIR}/tests/python/test_cli_json.py)
set_tests_properties("python: the module boundcheck"
  "python: JSON outputs and schemas, --set, JSON plant files, sweep"
  PROPERTIES ENVIRONMENT "${BOUNDCHECK_PYTEST_ENV}" TIMEOUT 900)

# The adversarial suite (tests/adversarial/, one pytest file per crossing of
# ../shared/design/trust-boundaries.md: reading, rendering, writing, running):
# hostile, truncated, oversized, forged and concurrent inputs, asserting exit codes,
# files byte-identical and no injected markup. One ctest test per file.
file(GLOB BOUNDCHECK_ADVERSARIAL_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/adversarial/test_*.py)
foreach(src ${BOUNDCHECK_ADVERSARIAL_TESTS})
  get_filename_component(_crossing ${src} NAME_WE)
  string(REPLACE "test_" "" _crossing ${_crossing})
  set(_name "adversarial: ${_crossing}")
  add_test(NAME "${_name}" COMMAND ${BOUNDCHECK_PYTEST} ${src})
  set(_env ${BOUNDCHECK_PYTEST_ENV})
  if(MPI_CXX_FOUND)
    list(APPEND _env "BOUNDCHECK_MPI_BINARY=$<TARGET_FILE:boundcheck-mpi>" "MPIEXEC=${MPIEXEC_EXECUTABLE}")
  endif()
  set_tests_properties("${_name}" PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 900)
endforeach()

# The clang build under AddressSanitizer and UBSan (-O1, its own light flags:
# fuzz/CMakeLists.txt, scripts/fuzz.sh): every layer compiled once, instrumented, with
# the simulator on its run-time-sized and general kernels only
# (BOUNDCHECK_FIXED_KERNELS=OFF there; lib/sim/detail/kernel_dispatch.h), and these tests:
# - its build, a fixture of the others; scripts/test.sh builds it beside the main
#   build, and then this test finds it up to date;
# - one libFuzzer run per reader, each for a bounded time on one core (a finding --
#   crash, sanitizer report, hang -- fails it): the plant-file reader and the bounds
#   (seeded with reports/plants/), the JSON plant reader, --set and the shard reader
#   (seeded from fuzz/corpus/NAME/; scripts/fuzz.sh);
# - the Catch2 tests of lib/ (without the simulator's), lib/sim, bounds/, checks/ and
#   app/ on the same instrumented code; test_sanitized_app runs the sanitized
#   `boundcheck` of that build as a user would, and a sanitizer report in it fails the
#   test too.
# A missing clang fails them. What each costs, in CPU-seconds without a compiler
# cache on the faster machine (docs/architecture.md, "Sanitizers", says more): the
# build about 650 (lib/ and bounds/ 125, lib/sim 125, checks/ 95, app/ 125, the
# command 10, the five test programs 115, the fuzzers 20, links 30; about 450 of it
# came with lib/sim, checks/ and app/); the runs, each on one core: the tests of
# lib 1, sim 60, bounds 55, checks 90 (without [empirical]), app 65; the fuzzers
# 30 + 3 x 20 s (fresh-clone CI of the whole: docs/architecture.md, "Sanitizers").
# BOUNDCHECK_FIXED_KERNELS: the fixed-size lane kernels (lib/sim/detail/kernel_fixed_*.cc) in
# the simulator's dispatch. They give the same bits as the run-time-sized one
# (tests/lib/sim_kernels_test.cc), so OFF changes only speed and Result::kernel's name.
option(BOUNDCHECK_FIXED_KERNELS "Compile the simulator's fixed-size lane kernels (OFF: the run-time-sized lane kernel runs every size, with the same results)" ON)
if(NOT BOUNDCHECK_FIXED_KERNELS)
  target_compile_definitions(boundcheck_lib PUBLIC BOUNDCHECK_FIXED_KERNELS=0)
endif()
add_test(NAME "fuzz: build the clang ASan+UBSan targets"
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --build-only ${PROJECT_BINARY_DIR}/fuzz)
# PROCESSORS 2: when it builds, it builds with two jobs. It also lets the reports test
# (COST 1000) start right after it: with one, a fuzzer would take the other core at
# once, and the reports test, which needs two, would wait until every other test ended.
set_tests_properties("fuzz: build the clang ASan+UBSan targets" PROPERTIES
  FIXTURES_SETUP boundcheck_fuzz_build PROCESSORS 2 TIMEOUT 1800)
# The fuzzers: NAME|SECONDS|what it reads|COST. COST (here and for the sanitized
# tests below): these start right after the reports test, longest first, so that
# their time on one core runs beside the short tests instead of alone at the end;
# it is about six times the seconds each takes on one core of the faster machine
# (docs/architecture.md, "Sanitizers"), and ctest's own timings replace it once a
# build tree has run them.
set(BOUNDCHECK_FUZZ_RUNS
  "plant_fuzzer|30|plant reader and bounds|180"
  "json_plant_fuzzer|20|JSON plant reader|120"
  "set_fuzzer|20|--set overrides|120"
  "shard_fuzzer|20|shard reader and merge validation|120")
foreach(run ${BOUNDCHECK_FUZZ_RUNS})
  string(REPLACE "|" ";" run "${run}")
  list(GET run 0 _fuzzer)
  list(GET run 1 _seconds)
  list(GET run 2 _what)
  list(GET run 3 _cost)
  set(_name "fuzz: ${_what} under ASan+UBSan (libFuzzer, ${_seconds} s)")
  add_test(NAME "${_name}"
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh ${PROJECT_BINARY_DIR}/fuzz ${_seconds} ${_fuzzer})
  set_tests_properties("${_name}" PROPERTIES ENVIRONMENT "FUZZ_NO_BUILD=1"
    FIXTURES_REQUIRED boundcheck_fuzz_build PROCESSORS 1 TIMEOUT 900 COST ${_cost})
endforeach()
# The sanitized Catch2 tests, one ctest test per layer (LAYER|COST; scripts/fuzz.sh
# --tests runs the checks tests without the [empirical] ones and says why).
foreach(run "lib|0" "sim|360" "bounds|340" "checks|530" "app|600")
  string(REPLACE "|" ";" run "${run}")
  list(GET run 0 _layer)
  list(GET run 1 _cost)
  set(_name "sanitize: ${_layer} tests under ASan+UBSan (clang, the fuzzer's build)")
  add_test(NAME "${_name}"
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --tests ${PROJECT_BINARY_DIR}/fuzz ${_layer})
  set_tests_properties("${_name}" PROPERTIES ENVIRONMENT "FUZZ_NO_BUILD=1"
    FIXTURES_REQUIRED boundcheck_fuzz_build PROCESSORS 1 TIMEOUT 1200 COST ${_cost})
endforeach()

# The reports as readers see them (issue 14): every committed report.md and
# checks.md rendered with cmark-gfm (GFM tables, no accidental emphasis), and
# `certify --html` loaded in headless Chromium (figures inline and drawn).
# A missing cmark-gfm, chromium or PIL fails the test. ~20 s.
add_test(NAME "app: ReportsRenderAsGfmAndHtml"
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/app/render_check.py
          $<TARGET_FILE:boundcheck> ${PROJECT_SOURCE_DIR})
set_tests_properties("app: ReportsRenderAsGfmAndHtml" PROPERTIES TIMEOUT 600)

# The committed reports under reports/ regenerate byte for byte (text files; SVGs by
# name): scripts/regenerate-reports.sh --check, 10 certify runs at their committed sizes,
# about 540 s of CPU, most of it reports/example/'s prop:estim-bound-all-time (4-5
# minutes on two free cores). It needs gnuplot like the reports.
add_test(NAME "reports: committed reports regenerate"
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/regenerate-reports.sh --check)
set_tests_properties("reports: committed reports regenerate" PROPERTIES
  ENVIRONMENT "BOUNDCHECK=$<TARGET_FILE:boundcheck>;THREADS=2" PROCESSORS 2 TIMEOUT 1800
  # The longest test (~250 s on two cores) starts first: a fresh build tree has no
  # timing history, and ctest would otherwise start it last, after the fuzzer's
  # 60 s on one core, which little else runs beside.
  COST 1000)
