# The libFuzzer target (fuzz/plant_fuzzer.cc) and the sanitized Catch2 tests of the
# code it fuzzes (test_sanitized_lib, test_sanitized_bounds), a project of its own because it needs clang:
# cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++. scripts/fuzz.sh
# configures, builds and runs them. It compiles the sources they need (lib/ without
# the simulator, bounds/) once, with -O1 and the sanitizers, toml++ and fmt
# header-only so that the reader is instrumented too.
cmake_minimum_required(VERSION 3.20)
project(boundcheck_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzer needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(ROOT ${PROJECT_SOURCE_DIR}/..)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(NLopt CONFIG REQUIRED NAMES NLopt PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_package(nlohmann_json 3 REQUIRED)
# lib/sim/quantile.cc: lib/stats.cc takes its quantiles from there (one definition).
file(GLOB SOURCES ${ROOT}/lib/*.cc ${ROOT}/bounds/*.cc ${ROOT}/lib/sim/quantile.cc)
# bounds/noise.cc and bounds/noise_image.cc share their quadrature and RQMC code
# (bounds/noise_detail.h, internal linkage, so each file compiles its own copy):
# here they are one translation unit, which costs clang with these flags about
# 130 CPU-s against 180 for the two apart. The release build keeps them apart.
list(FILTER SOURCES EXCLUDE REGEX "/bounds/noise(_image)?\\.cc$")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/noise_both.cc
  CONTENT "#include \"bounds/noise.cc\"\n#include \"bounds/noise_image.cc\"\n")
# The instrumented code, one static library for the fuzzer and the sanitized tests:
# -fsanitize=fuzzer-no-link adds libFuzzer's coverage counters (the tests pay a few
# per cent for them) without libFuzzer's main.
add_library(boundcheck_sanitized STATIC ${SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/noise_both.cc)
target_include_directories(boundcheck_sanitized PUBLIC ${ROOT})
target_compile_definitions(boundcheck_sanitized PUBLIC TOML_HEADER_ONLY=1 FMT_HEADER_ONLY=1
  BOUNDCHECK_VERSION="fuzz")
# toml++'s own assertions off as in the release build (fuzz/toml_assert_off.h says why).
target_compile_options(boundcheck_sanitized PUBLIC -include ${PROJECT_SOURCE_DIR}/toml_assert_off.h)
# -gline-tables-only: file and line in the sanitizers' reports at a fifth less build
# time than -g (bounds/noise.cc: 172 s against 215 s of clang on two cores).
set(SANITIZE_FLAGS -gline-tables-only -fno-omit-frame-pointer -fsanitize=address,undefined
  -fno-sanitize-recover=undefined -fno-math-errno)
target_compile_options(boundcheck_sanitized PRIVATE -O1 ${SANITIZE_FLAGS} -fsanitize=fuzzer-no-link)
target_link_options(boundcheck_sanitized PUBLIC -fsanitize=address,undefined)
target_link_libraries(boundcheck_sanitized PUBLIC Eigen3::Eigen Boost::boost NLopt::nlopt_cxx
  nlohmann_json::nlohmann_json)
include(${ROOT}/cmake/BoundcheckPrecompile.cmake)
boundcheck_precompile(boundcheck_sanitized)
# Unity batches: the sources compile as a few larger translation units (this machine
# code is never compared with the release build's, so nothing here depends on how
# the files are batched).
include(${ROOT}/cmake/BoundcheckUnity.cmake)
boundcheck_unity(boundcheck_sanitized)

add_executable(plant_fuzzer ${PROJECT_SOURCE_DIR}/plant_fuzzer.cc)
target_compile_options(plant_fuzzer PRIVATE -O1 ${SANITIZE_FLAGS} -fsanitize=fuzzer)
target_link_options(plant_fuzzer PRIVATE -fsanitize=fuzzer)
target_link_libraries(plant_fuzzer PRIVATE boundcheck_sanitized)

# The Catch2 tests of the code above under the same sanitizers (scripts/fuzz.sh
# --tests), each run by a ctest test "sanitize: ...": test_sanitized_lib, lib/ without
# the simulator (the plant-file reader, its JSON and --set front-ends, the noise laws,
# linalg, stats), and test_sanitized_bounds, bounds/ (docs/architecture.md,
# "Sanitizers", gives what each costs). The test files themselves at -O0, as in the
# release build.
find_package(Catch2 2 REQUIRED)
# Catch2's runner apart from the batches and the precompiled header: it defines
# CATCH_CONFIG_MAIN before including catch.hpp, which neither would keep. It is
# not instrumented (not our code; half the compile time): ASan and UBSan check the
# code compiled with them, and libstdc++'s container annotations, which would have
# to agree across objects, are off unless _GLIBCXX_SANITIZE_VECTOR is defined.
add_library(sanitized_catch_main OBJECT ${ROOT}/tests/catch_main.cc)
target_compile_options(sanitized_catch_main PRIVATE -O0)
target_link_libraries(sanitized_catch_main PRIVATE Catch2::Catch2)
file(GLOB SANITIZED_LIB_TESTS ${ROOT}/tests/lib/*_test.cc)
list(FILTER SANITIZED_LIB_TESTS EXCLUDE REGEX "/tests/lib/sim_[a-z_]*_test\\.cc$")
file(GLOB SANITIZED_BOUNDS_TESTS ${ROOT}/tests/bounds/*_test.cc)
foreach(layer lib bounds)
  string(TOUPPER ${layer} LAYER)
  add_executable(test_sanitized_${layer} ${SANITIZED_${LAYER}_TESTS}
    $<TARGET_OBJECTS:sanitized_catch_main>)
  target_compile_options(test_sanitized_${layer} PRIVATE -O0 ${SANITIZE_FLAGS})
  # Every test case runs: none of tests/lib and tests/bounds runs the command (the
  # tests that do live in tests/app), and one that did would fail here ("false").
  target_compile_definitions(test_sanitized_${layer} PRIVATE BOUNDCHECK_SOURCE_DIR="${ROOT}"
    BOUNDCHECK_BINARY="false")
  target_link_libraries(test_sanitized_${layer} PRIVATE boundcheck_sanitized Catch2::Catch2)
  boundcheck_precompile(test_sanitized_${layer} <catch2/catch.hpp>)
  boundcheck_unity(test_sanitized_${layer})
endforeach()
