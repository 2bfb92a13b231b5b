# A project that adds boundcheck's source tree as a subproject (as FetchContent does):
# tests/consumer/subproject.sh configures it with Catch2 made unfindable. boundcheck
# must then configure without its tests, benches and Python module, and give the
# targets an installed package gives (docs/build-notes.md, "boundcheck inside another
# CMake project").
cmake_minimum_required(VERSION 3.20)
project(boundcheck_subproject LANGUAGES C CXX)
add_subdirectory(${BOUNDCHECK_SOURCE_DIR} boundcheck)
foreach(target boundcheck::lib boundcheck::bounds boundcheck::checks boundcheck::app
    boundcheck::boundcheck boundcheck)
  if(NOT TARGET ${target})
    message(FATAL_ERROR "subproject: boundcheck defines no target ${target}")
  endif()
endforeach()
foreach(target test_lib test_bounds test_checks test_app bench bench_sim boundcheck_python)
  if(TARGET ${target})
    message(FATAL_ERROR "subproject: boundcheck defines ${target}, which only its own build needs")
  endif()
endforeach()
foreach(option BOUNDCHECK_BUILD_TESTS BOUNDCHECK_BUILD_BENCHES BOUNDCHECK_INSTALL BOUNDCHECK_PYTHON)
  if(${option})
    message(FATAL_ERROR "subproject: ${option} is ON by default in a subproject")
  endif()
endforeach()
add_executable(subproject_app ${CMAKE_CURRENT_SOURCE_DIR}/../consumer.cc)
target_link_libraries(subproject_app PRIVATE boundcheck::boundcheck)
