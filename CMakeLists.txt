cmake_minimum_required(VERSION 3.20)
project(boundcheck VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BOUNDCHECK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BOUNDCHECK_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)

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

add_library(boundcheck_warnings INTERFACE)
target_compile_options(boundcheck_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter
  -Wno-maybe-uninitialized  # GCC 12 false positives inside Eigen AVX-512 kernels
  -Wno-restrict             # GCC 12 false positive on std::string concatenation (PR 105329)
  -fno-math-errno)          # no errno from sqrt/log: lets loops calling std::sqrt vectorise (lib/sim)
if(BOUNDCHECK_NATIVE AND NOT BOUNDCHECK_SANITIZE)
  target_compile_options(boundcheck_warnings INTERFACE -march=native)
endif()
if(BOUNDCHECK_SANITIZE)
  # -O1, no -march=native: at -O3 the instrumented lib/sim/kernel_fixed.cc alone
  # takes 17+ minutes and 3.4 GB to compile (the last -O on the line wins).
  target_compile_options(boundcheck_warnings INTERFACE -O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(boundcheck_warnings INTERFACE -fsanitize=address,undefined)
endif()

# Every layer is one library, built from the .cc files of its folder; a layer
# links only the layer below it (lib <- bounds <- checks <- the command).
file(GLOB_RECURSE BOUNDCHECK_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/*.cc)
add_library(boundcheck_lib STATIC ${BOUNDCHECK_LIB_SOURCES})
target_include_directories(boundcheck_lib PUBLIC ${PROJECT_SOURCE_DIR} ${RANDOM123_INCLUDE_DIR})
target_link_libraries(boundcheck_lib PUBLIC Eigen3::Eigen Boost::boost fmt::fmt tomlplusplus::tomlplusplus
  nlohmann_json::nlohmann_json Threads::Threads boundcheck_warnings)
target_compile_definitions(boundcheck_lib PUBLIC BOUNDCHECK_VERSION="${PROJECT_VERSION}")

file(GLOB_RECURSE BOUNDCHECK_BOUNDS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bounds/*.cc)
add_library(boundcheck_bounds STATIC ${BOUNDCHECK_BOUNDS_SOURCES})
target_link_libraries(boundcheck_bounds PUBLIC boundcheck_lib NLopt::nlopt_cxx)

file(GLOB_RECURSE BOUNDCHECK_CHECKS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/checks/*.cc)
add_library(boundcheck_checks STATIC ${BOUNDCHECK_CHECKS_SOURCES})
target_link_libraries(boundcheck_checks PUBLIC boundcheck_bounds)

# The top floor (app/): the certify run, the report renderers and the
# command's subcommands; app/cli/main.cc is the `boundcheck` executable.
file(GLOB_RECURSE BOUNDCHECK_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/*.cc)
list(FILTER BOUNDCHECK_APP_SOURCES EXCLUDE REGEX "/app/cli/main\\.cc$")
add_library(boundcheck_app STATIC ${BOUNDCHECK_APP_SOURCES})
target_link_libraries(boundcheck_app PUBLIC boundcheck_checks CLI11::CLI11)
target_compile_definitions(boundcheck_app PRIVATE BOUNDCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(boundcheck ${PROJECT_SOURCE_DIR}/app/cli/main.cc)
target_link_libraries(boundcheck PRIVATE boundcheck_app)

# Benchmarks: each bench/*.cc is an executable; `cmake --build build --target bench` runs them all.
file(GLOB BOUNDCHECK_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cc)
add_custom_target(bench)
foreach(src ${BOUNDCHECK_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE boundcheck_checks)
  target_compile_definitions(${name} PRIVATE BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>")
  add_dependencies(${name} boundcheck)
  add_custom_command(TARGET bench POST_BUILD COMMAND $<TARGET_FILE:${name}> VERBATIM)
  add_dependencies(bench ${name})
endforeach()

# Tests: one Catch2 executable per layer, each test case registered with ctest.
enable_testing()
include(Catch)
add_library(boundcheck_catch_main OBJECT ${PROJECT_SOURCE_DIR}/tests/catch_main.cc)
target_link_libraries(boundcheck_catch_main PUBLIC Catch2::Catch2 boundcheck_warnings)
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
    target_compile_definitions(test_${layer} PRIVATE BOUNDCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>")
    add_dependencies(test_${layer} boundcheck)
    catch_discover_tests(test_${layer} TEST_PREFIX "${layer}: " PROPERTIES TIMEOUT 900)
  endif()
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
# about 160 s of CPU (2-3 minutes on two free cores). It needs gnuplot like the reports.
add_test(NAME "reports: committed reports regenerate"
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/regenerate-reports.sh --check)
set_tests_properties("reports: committed reports regenerate" PROPERTIES
  ENVIRONMENT "BOUNDCHECK=$<TARGET_FILE:boundcheck>;THREADS=2" PROCESSORS 2 TIMEOUT 1800)
