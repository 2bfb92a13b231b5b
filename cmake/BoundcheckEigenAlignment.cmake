# BOUNDCHECK_EIGEN_ALIGN_BYTES: the alignment Eigen uses for its heap and
# fixed-size objects under this build's flags (BOUNDCHECK_ARCH_FLAGS: 64 with AVX-512,
# 32 with AVX, else 16).
#
# Eigen objects (Problem's matrices, Quantities) are created inside the
# libraries and destroyed in the caller's code; the two must agree on how Eigen
# allocates (with an alignment above 16 Eigen uses its own aligned allocator,
# not malloc). The value is made PUBLIC on boundcheck_lib, so a consumer
# compiled without the -march flag still uses the libraries' alignment. Defining
# it to the value Eigen would choose anyway leaves this build unchanged.
set(_probe_dir ${PROJECT_BINARY_DIR}/eigen-alignment-probe)
file(WRITE ${_probe_dir}/probe.cc [=[
#include <cstdio>
#include <Eigen/Core>
int main() { std::printf("%d;%d", int(EIGEN_MAX_ALIGN_BYTES), int(EIGEN_MAX_STATIC_ALIGN_BYTES)); }
]=])
set(_probe_flags ${BOUNDCHECK_ARCH_FLAGS})  # cmake/BoundcheckArch.cmake
try_run(_probe_run _probe_compiled ${_probe_dir}/build ${_probe_dir}/probe.cc
  COMPILE_DEFINITIONS ${_probe_flags}
  CMAKE_FLAGS "-DINCLUDE_DIRECTORIES=${EIGEN3_INCLUDE_DIRS}"
  RUN_OUTPUT_VARIABLE _probe_output)
if(NOT _probe_compiled OR NOT _probe_run EQUAL 0)
  message(FATAL_ERROR "cannot determine Eigen's alignment under this build's flags")
endif()
list(GET _probe_output 0 _max_align)
list(GET _probe_output 1 _static_align)
if(NOT _max_align EQUAL _static_align)
  message(FATAL_ERROR "Eigen alignment probe: heap ${_max_align} != static ${_static_align}")
endif()
set(BOUNDCHECK_EIGEN_ALIGN_BYTES ${_max_align})
message(STATUS "boundcheck: Eigen alignment ${BOUNDCHECK_EIGEN_ALIGN_BYTES} bytes")
