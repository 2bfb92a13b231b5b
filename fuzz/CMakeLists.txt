# The clang build under AddressSanitizer and UndefinedBehaviorSanitizer: the libFuzzer
# targets (fuzz/*_fuzzer.cc) and the Catch2 tests of every layer on the same
# instrumented code, a project of its own because it needs clang:
# cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++. scripts/fuzz.sh
# configures, builds and runs them. It compiles every layer once, with -O1 and the
# sanitizers, toml++ and fmt header-only so that the readers are instrumented too:
# lib/ (with the simulator's run-time-sized and general kernels only:
# BOUNDCHECK_FIXED_KERNELS=0, lib/sim/detail/kernel_dispatch.h), bounds/, checks/ and app/
# (the command's layer, HDF5 and CLI11; not MPI), and links a sanitized `boundcheck`.
cmake_minimum_required(VERSION 3.20)
project(boundcheck_fuzz LANGUAGES C CXX)  # C: FindHDF5 compiles a C probe
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzer needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(ROOT ${PROJECT_SOURCE_DIR}/..)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
include(${ROOT}/cmake/BoundcheckFindNLopt.cmake)  # BOUNDCHECK_NLOPT_TARGET, as the main build
if(NOT BOUNDCHECK_NLOPT_TARGET)
  message(FATAL_ERROR "NLopt's C++ API not found (Debian: libnlopt-cxx-dev)")
endif()
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Catch2 2 REQUIRED)
include(${ROOT}/cmake/BoundcheckPrecompile.cmake)
# Unity batches: the sources compile as a few larger translation units (this machine
# code is never compared with the release build's, so nothing here depends on how
# the files are batched).
include(${ROOT}/cmake/BoundcheckUnity.cmake)

# -gline-tables-only: file and line in the sanitizers' reports at a fifth less build
# time than -g (bounds/noise_constants.cc: 172 s against 215 s of clang on two cores).
set(SANITIZE_FLAGS -gline-tables-only -fno-omit-frame-pointer -fsanitize=address,undefined
  -fno-sanitize-recover=undefined -fno-math-errno)

# One static library per layer, as in the release build (lib <- bounds <- checks <-
# app). -fsanitize=fuzzer-no-link adds libFuzzer's coverage counters (the tests pay a
# few per cent for them) without libFuzzer's main: on the code the fuzzers read
# through (lib/ and bounds/, app/ for the shard reader), not on the simulator and the
# checks, which no fuzzer reaches and the tests run longest.
function(boundcheck_sanitized_layer target)
  cmake_parse_arguments(ARG "COVERAGE;NO_UNITY" "" "SOURCES;PRECOMPILE" ${ARGN})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_compile_options(${target} PRIVATE -O1 ${SANITIZE_FLAGS})
  if(ARG_COVERAGE)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  boundcheck_precompile(${target} ${ARG_PRECOMPILE})
  if(NOT ARG_NO_UNITY)
    boundcheck_unity(${target})
  endif()
endfunction()

# lib/ and bounds/: what plant_fuzzer, json_plant_fuzzer and set_fuzzer read through.
file(GLOB SOURCES ${ROOT}/lib/*.cc ${ROOT}/bounds/*.cc)
# bounds/noise_constants.cc and bounds/noise_uniform_ball.cc share their quadrature and RQMC code
# (bounds/detail/noise_detail.h, internal linkage, so each file compiles its own copy):
# here they are one translation unit, which costs clang with these flags about
# 130 CPU-s against 180 for the two apart. The release build keeps them apart.
list(FILTER SOURCES EXCLUDE REGEX "/bounds/noise_(constants|uniform_ball)\\.cc$")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/noise_both.cc
  CONTENT "#include \"bounds/noise_constants.cc\"\n#include \"bounds/noise_uniform_ball.cc\"\n")
boundcheck_sanitized_layer(boundcheck_sanitized COVERAGE
  SOURCES ${SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/noise_both.cc)
target_include_directories(boundcheck_sanitized PUBLIC ${ROOT} ${RANDOM123_INCLUDE_DIR})
# BOUNDCHECK_FIXED_KERNELS=0: the simulator dispatches to its run-time-sized and
# general kernels only (lib/sim/detail/kernel_dispatch.h); the fixed-size instantiations,
# about 250 CPU-s each here, are not compiled (their files are left out below).
target_compile_definitions(boundcheck_sanitized PUBLIC TOML_HEADER_ONLY=1 FMT_HEADER_ONLY=1
  BOUNDCHECK_VERSION="fuzz" BOUNDCHECK_FIXED_KERNELS=0)
# toml++'s own assertions off as in the release build (fuzz/toml_assert_off.h says why).
target_compile_options(boundcheck_sanitized PUBLIC -include ${PROJECT_SOURCE_DIR}/toml_assert_off.h)
target_link_options(boundcheck_sanitized PUBLIC -fsanitize=address,undefined)
target_link_libraries(boundcheck_sanitized PUBLIC Eigen3::Eigen Boost::boost ${BOUNDCHECK_NLOPT_TARGET}
  nlohmann_json::nlohmann_json Threads::Threads)

# The simulator (lib/sim/ and lib/sim/detail/ but the fixed-size kernels).
file(GLOB SIM_SOURCES ${ROOT}/lib/sim/*.cc ${ROOT}/lib/sim/detail/*.cc)
list(FILTER SIM_SOURCES EXCLUDE REGEX "/lib/sim/detail/kernel_fixed_[a-z0-9]+\\.cc$")
boundcheck_sanitized_layer(boundcheck_sanitized_sim SOURCES ${SIM_SOURCES})
target_link_libraries(boundcheck_sanitized_sim PUBLIC boundcheck_sanitized)
# The lane kernel's branches for N == P == 2 are compiled, dead, in its N == 1
# instantiations (plain `if` on template constants: the run-time-sized kernel shares
# the code), and clang's -Warray-bounds reads them as live; the release build turns
# GCC's same warning off for the same reason (the root CMakeLists.txt).
target_compile_options(boundcheck_sanitized_sim PRIVATE -Wno-array-bounds)
set(BOUNDCHECK_SANITIZED_sim_TEST_FLAGS -Wno-array-bounds)  # its tests include the kernel too

# checks/ in unity batches too (the release build keeps one file per translation unit:
# its machine code must not depend on BOUNDCHECK_UNITY, and nothing here is compared bit
# for bit with it): 60 CPU-s here against 134 for one file to a unit.
file(GLOB CHECKS_SOURCES ${ROOT}/checks/*.cc)
boundcheck_sanitized_layer(boundcheck_sanitized_checks SOURCES ${CHECKS_SOURCES})
target_link_libraries(boundcheck_sanitized_checks PUBLIC boundcheck_sanitized_sim)

# The command's layer (app/ but app/mpi/ and the executable's main).
file(GLOB_RECURSE APP_SOURCES ${ROOT}/app/*.cc)
list(FILTER APP_SOURCES EXCLUDE REGEX "/app/cli/main\\.cc$")
list(FILTER APP_SOURCES EXCLUDE REGEX "/app/mpi/")
boundcheck_sanitized_layer(boundcheck_sanitized_app COVERAGE SOURCES ${APP_SOURCES}
  PRECOMPILE <CLI/CLI.hpp>)
target_link_libraries(boundcheck_sanitized_app PUBLIC boundcheck_sanitized_checks CLI11::CLI11
  ${HDF5_LIBRARIES})
target_include_directories(boundcheck_sanitized_app PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(boundcheck_sanitized_app PUBLIC ${HDF5_DEFINITIONS})
target_compile_definitions(boundcheck_sanitized_app PRIVATE BOUNDCHECK_SOURCE_DIR="${ROOT}")

# The sanitized command, which test_sanitized_app runs as a user would.
add_executable(boundcheck ${ROOT}/app/cli/main.cc)
target_compile_options(boundcheck PRIVATE -O1 ${SANITIZE_FLAGS})
target_link_libraries(boundcheck PRIVATE boundcheck_sanitized_app)

# The libFuzzer targets, one per reader (docs/build-notes.md, "Sanitizers"): each
# fuzz/NAME.cc defines LLVMFuzzerTestOneInput and links the layer it reads through.
# scripts/fuzz.sh runs each for a bounded time (ctest: one test each), seeded with
# fuzz/corpus/NAME/ where that folder exists (scripts/fuzz.sh says what else).
# plant_fuzzer: the plant-file reader and the bounds; json_plant_fuzzer: the JSON plant
# reader; set_fuzzer: --set (both also write the plant as TOML and read it back);
# shard_fuzzer: the shard-file reader and merge's validation, on forged HDF5 files.
set(BOUNDCHECK_FUZZERS plant_fuzzer json_plant_fuzzer set_fuzzer shard_fuzzer)
set(BOUNDCHECK_FUZZER_LAYER_plant_fuzzer boundcheck_sanitized)
set(BOUNDCHECK_FUZZER_LAYER_json_plant_fuzzer boundcheck_sanitized)
set(BOUNDCHECK_FUZZER_LAYER_set_fuzzer boundcheck_sanitized)
set(BOUNDCHECK_FUZZER_LAYER_shard_fuzzer boundcheck_sanitized_app)
foreach(name ${BOUNDCHECK_FUZZERS})
  add_executable(${name} ${PROJECT_SOURCE_DIR}/${name}.cc)
  target_compile_options(${name} PRIVATE -O1 ${SANITIZE_FLAGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${BOUNDCHECK_FUZZER_LAYER_${name}})
endforeach()

# The Catch2 tests of every layer under the same sanitizers (scripts/fuzz.sh --tests),
# each run by a ctest test "sanitize: ...": test_sanitized_lib (lib/ without the
# simulator: the plant-file reader, its JSON and --set front-ends, the noise laws,
# linalg, stats), test_sanitized_sim (tests/lib/sim_*), test_sanitized_bounds,
# test_sanitized_checks and test_sanitized_app (tests/app/, which runs the sanitized
# `boundcheck` above through BOUNDCHECK_BINARY). docs/build-notes.md, "Sanitizers",
# gives what each costs. The test files themselves at -O0, as in the release build.
# Catch2's runner apart from the batches and the precompiled header: it defines
# CATCH_CONFIG_MAIN before including catch.hpp, which neither would keep. It is
# not instrumented (not our code; half the compile time): ASan and UBSan check the
# code compiled with them, and libstdc++'s container annotations, which would have
# to agree across objects, are off unless _GLIBCXX_SANITIZE_VECTOR is defined.
add_library(sanitized_catch_main OBJECT ${ROOT}/tests/catch_main.cc)
target_compile_options(sanitized_catch_main PRIVATE -O0)
target_link_libraries(sanitized_catch_main PRIVATE Catch2::Catch2)
file(GLOB SANITIZED_LIB_TESTS ${ROOT}/tests/lib/*_test.cc)
set(SANITIZED_SIM_TESTS ${SANITIZED_LIB_TESTS})
list(FILTER SANITIZED_LIB_TESTS EXCLUDE REGEX "/tests/lib/sim_[a-z_]*_test\\.cc$")
list(FILTER SANITIZED_SIM_TESTS INCLUDE REGEX "/tests/lib/sim_[a-z_]*_test\\.cc$")
file(GLOB SANITIZED_BOUNDS_TESTS ${ROOT}/tests/bounds/*_test.cc)
file(GLOB SANITIZED_CHECKS_TESTS ${ROOT}/tests/checks/*_test.cc)
file(GLOB SANITIZED_APP_TESTS ${ROOT}/tests/app/*_test.cc)
set(SANITIZED_LAYER_lib boundcheck_sanitized)
set(SANITIZED_LAYER_sim boundcheck_sanitized_sim)
set(SANITIZED_LAYER_bounds boundcheck_sanitized)
set(SANITIZED_LAYER_checks boundcheck_sanitized_checks)
set(SANITIZED_LAYER_app boundcheck_sanitized_app)
foreach(layer lib sim bounds checks app)
  string(TOUPPER ${layer} LAYER)
  add_executable(test_sanitized_${layer} ${SANITIZED_${LAYER}_TESTS}
    $<TARGET_OBJECTS:sanitized_catch_main>)
  target_compile_options(test_sanitized_${layer} PRIVATE -O0 ${SANITIZE_FLAGS}
    ${BOUNDCHECK_SANITIZED_${layer}_TEST_FLAGS})
  target_link_libraries(test_sanitized_${layer} PRIVATE ${SANITIZED_LAYER_${layer}} Catch2::Catch2)
  boundcheck_precompile(test_sanitized_${layer} <catch2/catch.hpp>)
  boundcheck_unity(test_sanitized_${layer})
  if(layer MATCHES "^(checks|app)$")
    # tests/app and one test of tests/checks (`boundcheck check`'s exit codes) run the
    # command: the sanitized one above.
    target_compile_definitions(test_sanitized_${layer} PRIVATE BOUNDCHECK_SOURCE_DIR="${ROOT}"
      BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>")
    add_dependencies(test_sanitized_${layer} boundcheck)
  else()
    # No test of these layers runs the command; one that did would fail here ("false").
    target_compile_definitions(test_sanitized_${layer} PRIVATE BOUNDCHECK_SOURCE_DIR="${ROOT}"
      BOUNDCHECK_BINARY="false")
  endif()
endforeach()
