# The libFuzzer target (fuzz/plant_fuzzer.cc), a project of its own because it
# needs clang: cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++.
# scripts/fuzz.sh configures, builds and runs it. It compiles the sources it
# needs (lib/ without the simulator, bounds/) with -O1 and the sanitizers,
# toml++ and fmt header-only so that the reader is instrumented too.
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
add_executable(plant_fuzzer ${PROJECT_SOURCE_DIR}/plant_fuzzer.cc ${SOURCES}
  ${CMAKE_CURRENT_BINARY_DIR}/noise_both.cc)
target_include_directories(plant_fuzzer PRIVATE ${ROOT})
target_compile_definitions(plant_fuzzer PRIVATE TOML_HEADER_ONLY=1 FMT_HEADER_ONLY=1
  BOUNDCHECK_VERSION="fuzz")
# toml++'s own assertions off as in the release build (fuzz/toml_assert_off.h says why).
target_compile_options(plant_fuzzer PRIVATE -include ${PROJECT_SOURCE_DIR}/toml_assert_off.h)
# -gline-tables-only: file and line in the sanitizers' reports at a fifth less build
# time than -g (bounds/noise.cc: 172 s against 215 s of clang on two cores).
target_compile_options(plant_fuzzer PRIVATE -O1 -gline-tables-only -fno-omit-frame-pointer
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-math-errno)
target_link_options(plant_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
include(${ROOT}/cmake/BoundcheckPrecompile.cmake)
boundcheck_precompile(plant_fuzzer)
# Unity batches: the fuzzer's sources compile as a few larger translation units
# (its machine code is never compared with the release build's, so nothing here
# depends on how the files are batched).
include(${ROOT}/cmake/BoundcheckUnity.cmake)
boundcheck_unity(plant_fuzzer)
target_link_libraries(plant_fuzzer PRIVATE Eigen3::Eigen Boost::boost NLopt::nlopt_cxx
  nlohmann_json::nlohmann_json)
