# A project outside boundcheck that uses its installed CMake package: the
# consumer test (tests/consumer/run.sh) configures it against a fresh
# `cmake --install` and runs it on a plant file.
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
