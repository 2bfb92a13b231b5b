# A project outside boundcheck that uses its installed CMake package: the
# consumer test (tests/consumer/run.sh) configures it against a fresh
# `cmake --install` and runs it on a plant file.
#
# BOUNDCHECK_INSTALLED_HEADERS_DIR (run.sh gives P/include/boundcheck): every header
# installed there is compiled on its own, one generated file each
# (consumer_headers), so an installed header that includes one that is not installed
# fails this build. A precompiled Eigen keeps that at about 30 CPU-s. The consumer's own
# headers of the same names (shadow/) come first on its path and must never be taken.
cmake_minimum_required(VERSION 3.20)
project(boundcheck_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(boundcheck REQUIRED)
# Neither Catch2 nor the benches come with the package.
if(TARGET Catch2::Catch2)
  message(FATAL_ERROR "the boundcheck package must not need Catch2")
endif()

add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE boundcheck::boundcheck)

if(BOUNDCHECK_INSTALLED_HEADERS_DIR)
  file(GLOB_RECURSE installed_headers RELATIVE ${BOUNDCHECK_INSTALLED_HEADERS_DIR}
    ${BOUNDCHECK_INSTALLED_HEADERS_DIR}/*)
  if(NOT installed_headers)
    message(FATAL_ERROR "no headers installed in ${BOUNDCHECK_INSTALLED_HEADERS_DIR}")
  endif()
  set(header_sources "")
  foreach(header IN LISTS installed_headers)
    string(MAKE_C_IDENTIFIER ${header} stem)
    set(source ${CMAKE_CURRENT_BINARY_DIR}/headers/${stem}.cc)
    file(CONFIGURE OUTPUT ${source} CONTENT "#include <boundcheck/${header}>\n")
    list(APPEND header_sources ${source})
  endforeach()
  add_library(consumer_headers OBJECT ${header_sources})
  target_link_libraries(consumer_headers PRIVATE boundcheck::boundcheck)
  target_compile_options(consumer_headers PRIVATE -O0)
  # Eigen alone: a larger precompiled header (fmt, nlohmann-json) costs more to load
  # in each file than it saves.
  target_precompile_headers(consumer_headers PRIVATE <Eigen/Dense>)
  # The consumer's own headers, named as boundcheck's are (lib/problem.h, bounds/...,
  # each an #error), come FIRST on its include path: an installed header that includes
  # another without the boundcheck/ prefix takes the consumer's and fails here.
  foreach(header IN LISTS installed_headers)
    file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/shadow/${header}
      CONTENT "#error \"the consumer's own ${header} was taken for boundcheck's\"\n")
  endforeach()
  target_include_directories(consumer_headers BEFORE PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/shadow)
  target_include_directories(consumer BEFORE PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/shadow)
  list(LENGTH installed_headers count)
  message(STATUS "consumer: ${count} installed headers, each compiled on its own")
endif()
