# BOUNDCHECK_ARCH_FLAGS: the -march flag of this build (CMakeLists.txt,
# BOUNDCHECK_NATIVE and BOUNDCHECK_ARCH), and BOUNDCHECK_ARCH_USED, its name.
#
# auto picks x86-64-v3 (AVX2, FMA, BMI2) when the build machine runs it: one
# instruction set for every recent x86-64 CPU, so a build on an AVX-512 machine
# and one on an AVX2 machine compute the same bits (the committed reports,
# scripts/regenerate-reports.sh --check, are made this way). A machine without
# it gets the compiler's default (x86-64, SSE2), whose results may differ in
# the last digits of the adversarial searches.
set(BOUNDCHECK_ARCH_FLAGS "")
set(BOUNDCHECK_ARCH_USED "compiler default")
if(BOUNDCHECK_SANITIZE)
  set(BOUNDCHECK_ARCH_USED "compiler default (sanitizer build)")
elseif(BOUNDCHECK_NATIVE)
  set(BOUNDCHECK_ARCH_FLAGS -march=native)
  set(BOUNDCHECK_ARCH_USED native)
elseif(BOUNDCHECK_ARCH STREQUAL "auto")
  set(_arch_dir ${PROJECT_BINARY_DIR}/arch-probe)
  file(WRITE ${_arch_dir}/probe.cc [=[
int main() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
         __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("movbe") ? 0 : 1;
}
]=])
  try_run(_arch_run _arch_compiled ${_arch_dir}/build ${_arch_dir}/probe.cc)
  if(_arch_compiled AND _arch_run EQUAL 0)
    set(BOUNDCHECK_ARCH_FLAGS -march=x86-64-v3)
    set(BOUNDCHECK_ARCH_USED x86-64-v3)
  endif()
elseif(NOT BOUNDCHECK_ARCH STREQUAL "none" AND NOT BOUNDCHECK_ARCH STREQUAL "")
  set(BOUNDCHECK_ARCH_FLAGS -march=${BOUNDCHECK_ARCH})
  set(BOUNDCHECK_ARCH_USED ${BOUNDCHECK_ARCH})
endif()
message(STATUS "boundcheck: instruction set ${BOUNDCHECK_ARCH_USED}")

# Run-time dispatch of the simulator's lane kernels (lib/sim/detail/kernel_dispatch.h,
# docs/build-notes.md "The instruction set"): where this build is x86-64-v3 (auto on an
# x86-64-v3 machine) and the compiler takes -march=x86-64-v4, the lane kernels are
# compiled a second time for x86-64-v4 (AVX-512), into the same static library, and
# each run takes the best the CPU runs (BOUNDCHECK_ISA / simulate --isa force one).
# Both give the same bits: the same per-lane operations in the same order
# (lib/sim/detail/lanes.h), FMA contraction off in both (BOUNDCHECK_SIM_KERNEL_FLAGS),
# no Eigen arithmetic in these files (the eigenvalue routine they share,
# lib/sim/detail/lane_eigenvalue.cc, is compiled once); tests/lib/sim_isa_test.cc.
option(BOUNDCHECK_DISPATCH "Compile the simulator's lane kernels for x86-64-v4 too and pick at run time (default build on x86-64-v3 only)" ON)
set(BOUNDCHECK_SIM_DISPATCH OFF)
if(BOUNDCHECK_DISPATCH AND BOUNDCHECK_ARCH_USED STREQUAL "x86-64-v3")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=x86-64-v4 BOUNDCHECK_COMPILER_TAKES_V4)
  if(BOUNDCHECK_COMPILER_TAKES_V4)
    set(BOUNDCHECK_SIM_DISPATCH ON)
  endif()
endif()
if(BOUNDCHECK_SIM_DISPATCH)
  message(STATUS "boundcheck: lane kernels for x86-64-v3 and x86-64-v4, chosen at run time")
endif()
# The translation units compiled once per instruction set (lib/sim/detail/), and the
# flags of every lane-kernel file in both variants: no FMA contraction (every multiply-add
# of the kernels is an explicit Fma; -ffp-contract=off keeps the compiler from fusing a
# product and a sum on one variant and not on the other).
set(BOUNDCHECK_SIM_ISA_SOURCES kernel_fixed_small.cc kernel_fixed_large.cc kernel_fixed_3x2.cc
  kernel_fixed_5x2.cc kernel_runtime.cc)
set(BOUNDCHECK_SIM_KERNEL_FLAGS -ffp-contract=off)

# boundcheck_sim_isa_variants(TARGET): the kernel flags on TARGET's lane-kernel files, the
# build's instruction-set name, and, with dispatch, the x86-64-v4 objects (an OBJECT
# library TARGET_v4 with TARGET's include paths, definitions and options but -march,
# namespace isa_v4; -fno-weak makes every inline function and template instantiation
# it emits local to its object, so that the linker never hands AVX-512 code to the
# x86-64-v3 callers of the same std or Eigen function).
function(boundcheck_sim_isa_variants target)
  set(_sources "")
  foreach(_src ${BOUNDCHECK_SIM_ISA_SOURCES})
    list(APPEND _sources ${PROJECT_SOURCE_DIR}/lib/sim/detail/${_src})
  endforeach()
  # Without the precompiled header: GCC takes the optimisation options the header was
  # compiled with, -ffp-contract included, over the file's own (measured: the kernels
  # were contracted under the header despite -ffp-contract=off), and the x86-64-v4
  # objects cannot share the header of other flags anyway.
  set_source_files_properties(${_sources} PROPERTIES COMPILE_OPTIONS "${BOUNDCHECK_SIM_KERNEL_FLAGS}"
    SKIP_PRECOMPILE_HEADERS ON)
  target_compile_definitions(${target} PRIVATE BOUNDCHECK_SIM_BASE_ISA="${BOUNDCHECK_ARCH_USED}")
  if(NOT BOUNDCHECK_SIM_DISPATCH)
    return()
  endif()
  target_compile_definitions(${target} PRIVATE BOUNDCHECK_SIM_DISPATCH=1)
  add_library(${target}_v4 OBJECT ${_sources})
  set_target_properties(${target}_v4 PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target}_v4 SYSTEM PRIVATE $<TARGET_PROPERTY:${target},INCLUDE_DIRECTORIES>)
  target_compile_definitions(${target}_v4 PRIVATE $<TARGET_PROPERTY:${target},COMPILE_DEFINITIONS>
    BOUNDCHECK_SIM_ISA_NS=isa_v4)
  target_compile_options(${target}_v4 PRIVATE
    $<FILTER:$<TARGET_PROPERTY:${target},COMPILE_OPTIONS>,EXCLUDE,^-march=> -march=x86-64-v4 -fno-weak)
  target_sources(${target} PRIVATE $<TARGET_OBJECTS:${target}_v4>)
endfunction()
