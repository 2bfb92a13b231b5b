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
