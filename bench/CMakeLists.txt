# Benchmarks: each bench/*.cc is an executable, built on demand, never by `all`
# (docs/build-notes.md, "Benches"): `cmake --build build --target bench_sim` builds one
# (./build/bench_sim), `--target bench` builds and runs them all.
file(GLOB BOUNDCHECK_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_custom_target(bench)
foreach(src ${BOUNDCHECK_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} EXCLUDE_FROM_ALL ${src})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_link_libraries(${name} PRIVATE boundcheck_checks)
  target_compile_definitions(${name} PRIVATE BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>"
                                             BOUNDCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} boundcheck)
  add_custom_command(TARGET bench POST_BUILD COMMAND $<TARGET_FILE:${name}> VERBATIM)
  add_dependencies(bench ${name})
endforeach()
# bench_sim's yardstick for run-time dispatch (issue 29 item 1): an independent 8-lane
# kernel of plant 1 (bench/independent/), compiled for the build machine (-march=native,
# not this build's instruction set) without the project's flags; -fno-weak keeps its
# inline functions to itself (cmake/BoundcheckArch.cmake says why).
add_library(bench_independent_native OBJECT EXCLUDE_FROM_ALL ${CMAKE_CURRENT_SOURCE_DIR}/independent/plant1_lanes8.cc)
target_include_directories(bench_independent_native PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(bench_independent_native PRIVATE -march=native -fno-math-errno -fno-weak)
target_link_libraries(bench_sim PRIVATE bench_independent_native)
# bench_mpi runs the commands themselves, boundcheck-mpi under mpiexec when MPI is found.
if(MPI_CXX_FOUND)
  target_compile_definitions(bench_mpi PRIVATE BOUNDCHECK_MPI_BINARY="$<TARGET_FILE:boundcheck-mpi>"
    MPIEXEC_BINARY="${MPIEXEC_EXECUTABLE}")
  add_dependencies(bench_mpi boundcheck-mpi)
endif()
