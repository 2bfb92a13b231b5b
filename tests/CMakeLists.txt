# The tests (BOUNDCHECK_BUILD_TESTS), each registered with ctest: run them from the build
# folder's top (`ctest`, or one Catch2 executable: ./build/test_bounds "[def:q_5]").
#   - one Catch2 executable per floor, tests/<floor>/*_test.cc (test_lib, test_bounds,
#     test_checks, test_app), each test case a ctest test "<floor>: <name>";
#   - tests that run other tools: the h5py and MPI tests, docs/cluster.md's example,
#     the header lists, the installed package and boundcheck as a subproject
#     (tests/consumer/), the Python module and JSON outputs (tests/python/), the
#     adversarial suite (tests/adversarial/), the clang ASan+UBSan build (fuzz/), the
#     reports as readers see them, the committed reports.
# A missing tool makes its test fail, never skip. What each costs and why the flags
# below are what they are: docs/build-notes.md.
find_package(Catch2 2.13 REQUIRED)
include(Catch)

# The interpreter of the pytest tests and the Python helpers (cmake/BoundcheckPython.cmake).
if(Python3_EXECUTABLE)
  set(_boundcheck_test_python_default ${Python3_EXECUTABLE})
else()
  set(_boundcheck_test_python_default python3)
endif()
set(BOUNDCHECK_TEST_PYTHON ${_boundcheck_test_python_default} CACHE FILEPATH
  "the interpreter of the pytest tests; needs pytest, numpy, jsonschema, h5py, PIL (default: Python3_EXECUTABLE)")

# Every test runs in the build folder's top, and the test executables are built there.
set(BOUNDCHECK_TEST_DIR ${PROJECT_BINARY_DIR})

# ---- The Catch2 tests, one executable per floor ---------------------------------------
add_library(boundcheck_catch_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/catch_main.cc)
target_link_libraries(boundcheck_catch_main PUBLIC Catch2::Catch2 boundcheck_warnings)
target_compile_options(boundcheck_catch_main PRIVATE -O0)  # Catch2's runner
# Each floor's tests link that floor's library (tests/app also runs the built command).
set(BOUNDCHECK_TEST_LIBRARY_lib boundcheck_lib)
set(BOUNDCHECK_TEST_LIBRARY_bounds boundcheck_bounds)
set(BOUNDCHECK_TEST_LIBRARY_checks boundcheck_checks)
set(BOUNDCHECK_TEST_LIBRARY_app boundcheck_app)
foreach(layer lib bounds checks app)
  file(GLOB_RECURSE layer_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cc)
  if(layer_tests)
    add_executable(test_${layer} ${layer_tests} $<TARGET_OBJECTS:boundcheck_catch_main>)
    set_target_properties(test_${layer} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${BOUNDCHECK_TEST_DIR})
    target_link_libraries(test_${layer} PRIVATE ${BOUNDCHECK_TEST_LIBRARY_${layer}} Catch2::Catch2)
    # One precompiled header for the four: test_lib makes it, the others reuse it (their
    # flags differ only in macros and include paths the header does not use; GCC's
    # -Winvalid-pch, on, would say if it were refused).
    if(layer STREQUAL "lib")
      boundcheck_precompile(test_lib <catch2/catch.hpp>)
    elseif(BOUNDCHECK_PCH)
      target_precompile_headers(test_${layer} REUSE_FROM test_lib)
    endif()
    # -O0 after the build type's flags (the last -O wins): the work the tests wait for
    # runs in the libraries.
    target_compile_options(test_${layer} PRIVATE -O0)
    boundcheck_unity(test_${layer})
    target_compile_definitions(test_${layer} PRIVATE BOUNDCHECK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      BOUNDCHECK_BINARY="$<TARGET_FILE:boundcheck>")
    add_dependencies(test_${layer} boundcheck)
    catch_discover_tests(test_${layer} TEST_PREFIX "${layer}: " WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
      PROPERTIES TIMEOUT 900 LABELS catch2)
  endif()
endforeach()

# The lane kernels' instruction sets (tests/lib/sim_isa_test.cc): the v3 / v4 comparison is
# a hidden Catch2 case run here, so that a machine without x86-64-v4 reports it skipped.
add_test(NAME "lib: the v3 and v4 lane kernels give the same bits" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND test_lib "TheV3AndV4LaneKernelsGiveTheSameBits")
set_tests_properties("lib: the v3 and v4 lane kernels give the same bits" PROPERTIES
  SKIP_REGULAR_EXPRESSION "SKIPPED: the v3 / v4 comparison did not run" TIMEOUT 300 LABELS catch2)
if(TARGET boundcheck_lib_v4)  # only the x86-64-v4 code's own names reach the linker
  add_test(NAME "lib: the x86-64-v4 objects define only their own symbols"
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} "-DOBJECTS=$<TARGET_OBJECTS:boundcheck_lib_v4>"
      -P ${PROJECT_SOURCE_DIR}/cmake/BoundcheckIsaSymbols.cmake)
  set_tests_properties("lib: the x86-64-v4 objects define only their own symbols" PROPERTIES TIMEOUT 60)
endif()

# ---- Tests that run other tools (shard files, dump, MPI; docs/cluster.md) -------------
add_test(NAME "app: simulate --dump read with h5py" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${BOUNDCHECK_TEST_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/app/dump_h5py_test.py)
set_tests_properties("app: simulate --dump read with h5py" PROPERTIES
  ENVIRONMENT "BOUNDCHECK_BINARY=$<TARGET_FILE:boundcheck>" TIMEOUT 300)
if(MPI_CXX_FOUND)
  add_test(NAME "app: mpirun -np 2 boundcheck-mpi equals boundcheck" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/mpi_test.sh $<TARGET_FILE:boundcheck>
      $<TARGET_FILE:boundcheck-mpi> ${MPIEXEC_EXECUTABLE})
  set_tests_properties("app: mpirun -np 2 boundcheck-mpi equals boundcheck" PROPERTIES TIMEOUT 600)
else()
  add_test(NAME "app: mpirun -np 2 boundcheck-mpi equals boundcheck" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
    COMMAND sh -c "echo 'MPI was not found at configure time, so boundcheck-mpi was not built (scripts/install-deps.sh installs libopenmpi-dev openmpi-bin)'; exit 1")
endif()
add_test(NAME "app: docs/cluster.md example runs as written" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/cluster_doc_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties("app: docs/cluster.md example runs as written" PROPERTIES TIMEOUT 600)

# ---- The package: what is public, the install, a project of its own (tests/consumer/) --
add_test(NAME "install: every header is public or internal (cmake/BoundcheckHeaders.cmake)"
  WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${CMAKE_COMMAND} -DBOUNDCHECK_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -P ${PROJECT_SOURCE_DIR}/cmake/BoundcheckHeaders.cmake)
add_test(NAME "consumer: find_package(boundcheck) against a fresh install" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
    ${BOUNDCHECK_TEST_PYTHON})
set_tests_properties("consumer: find_package(boundcheck) against a fresh install" PROPERTIES TIMEOUT 600)
add_test(NAME "consumer: add_subdirectory(boundcheck) configures without the tests or Catch2"
  WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/subproject.sh ${PROJECT_SOURCE_DIR})
set_tests_properties("consumer: add_subdirectory(boundcheck) configures without the tests or Catch2"
  PROPERTIES TIMEOUT 300)

# ---- Python: the module (tests/python/test_module.py) and the command's JSON outputs
# against docs/schema/, --set, JSON plant files and sweep (tests/python/test_cli_json.py).
set(BOUNDCHECK_PYTEST ${BOUNDCHECK_TEST_PYTHON} -m pytest -q -p no:cacheprovider)
set(BOUNDCHECK_PYTEST_ENV "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "PYTHONDONTWRITEBYTECODE=1"
  "BOUNDCHECK_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "BOUNDCHECK_BINARY=$<TARGET_FILE:boundcheck>")
if(BOUNDCHECK_PYTHON)
  add_test(NAME "python: the module boundcheck" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
    COMMAND ${BOUNDCHECK_PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py)
else()
  add_test(NAME "python: the module boundcheck" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
    COMMAND sh -c "echo 'the Python module was not built: Python3 development files or pybind11 missing' >&2; exit 1")
endif()
add_test(NAME "python: JSON outputs and schemas, --set, JSON plant files, sweep" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${BOUNDCHECK_PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_cli_json.py)
set_tests_properties("python: the module boundcheck"
  "python: JSON outputs and schemas, --set, JSON plant files, sweep"
  PROPERTIES ENVIRONMENT "${BOUNDCHECK_PYTEST_ENV}" TIMEOUT 900)
# The package API of issue 30 (tests/python/test_api.py, about 5 s) and docs/python.md's
# walk-through and a venv pip install (tests/python/test_docs.py, about 10 s; docs/python.md).
add_test(NAME "python: the package API" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${BOUNDCHECK_PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_api.py)
add_test(NAME "python: docs/python.md walk-through and pip install" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${BOUNDCHECK_PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_docs.py)
set_tests_properties("python: the package API" "python: docs/python.md walk-through and pip install"
  PROPERTIES ENVIRONMENT "${BOUNDCHECK_PYTEST_ENV}" TIMEOUT 900)
# scripts/recheck.py (issue 28 item 5; docs/checker.md, "Re-checking a verdict"): its
# fixtures pass, hand-computed values, forgeries exit 1, malformed files exit 2
# (tests/python/test_recheck.py; standard library and pytest, no build; about 5 s). Then
# every committed results.json re-checked from its counts, exit 0 required (a file without
# sequential records passes with a note; under 1 s).
add_test(NAME "python: recheck.py re-checks verdicts from the counts" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${BOUNDCHECK_PYTEST} --noconftest ${CMAKE_CURRENT_SOURCE_DIR}/python/test_recheck.py)
# Where E leaves the double range, boundcheck's log10 of it against the script's (needs
# the binary; about 1 s).
add_test(NAME "python: recheck.py and boundcheck agree on an e-value past the double range"
  WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${BOUNDCHECK_PYTEST} --noconftest ${CMAKE_CURRENT_SOURCE_DIR}/python/test_recheck_boundcheck.py)
set_tests_properties("python: recheck.py and boundcheck agree on an e-value past the double range"
  PROPERTIES ENVIRONMENT "${BOUNDCHECK_PYTEST_ENV}" TIMEOUT 300)
add_test(NAME "reports: recheck.py agrees with every committed results.json" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND sh -c "exec \"$0\" \"$1/scripts/recheck.py\" \"$1\"/reports/*/results.json"
    ${BOUNDCHECK_TEST_PYTHON} ${PROJECT_SOURCE_DIR})
set_tests_properties("python: recheck.py re-checks verdicts from the counts"
  "reports: recheck.py agrees with every committed results.json"
  PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1" TIMEOUT 120)

# ---- The adversarial suite (tests/adversarial/): one pytest file per crossing of
# ../shared/design/trust-boundaries.md (reading, rendering, writing, running), one
# ctest test each.
file(GLOB BOUNDCHECK_ADVERSARIAL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/adversarial/test_*.py)
foreach(src ${BOUNDCHECK_ADVERSARIAL_TESTS})
  get_filename_component(_crossing ${src} NAME_WE)
  string(REPLACE "test_" "" _crossing ${_crossing})
  set(_name "adversarial: ${_crossing}")
  add_test(NAME "${_name}" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR} COMMAND ${BOUNDCHECK_PYTEST} ${src})
  set(_env ${BOUNDCHECK_PYTEST_ENV})
  if(MPI_CXX_FOUND)
    list(APPEND _env "BOUNDCHECK_MPI_BINARY=$<TARGET_FILE:boundcheck-mpi>" "MPIEXEC=${MPIEXEC_EXECUTABLE}")
  endif()
  set_tests_properties("${_name}" PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 900)
endforeach()

# ---- The clang ASan+UBSan build (fuzz/CMakeLists.txt, scripts/fuzz.sh;
# docs/build-notes.md, "Sanitizers"): its build, a fixture of the others (scripts/test.sh
# builds it beside the main build, and then this test finds it up to date); one
# libFuzzer run per reader; the Catch2 tests of every floor on the same instrumented code.
add_test(NAME "fuzz: build the clang ASan+UBSan targets" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --build-only ${PROJECT_BINARY_DIR}/fuzz)
# PROCESSORS 2: it builds with two jobs, and the reports test (COST 1000) starts right
# after it (docs/build-notes.md, "Test order").
set_tests_properties("fuzz: build the clang ASan+UBSan targets" PROPERTIES
  FIXTURES_SETUP boundcheck_fuzz_build PROCESSORS 2 TIMEOUT 1800)
# The fuzzers: NAME|SECONDS|what it reads|COST. COST (here and for the sanitized tests
# below) orders them longest first right after the reports test, about six times their
# seconds on one core; ctest's own timings replace it once a build tree has run them.
# (Issue 29's second lane-kernel copy costs the CI build about 100 CPU-s: the fuzzers gave
# 25 s of their 90 to keep the whole CI inside its budget. Each commit still fuzzes new
# inputs (the seed comes from the commit); scripts/fuzz.sh runs any length by hand.)
set(BOUNDCHECK_FUZZ_RUNS
  "plant_fuzzer|20|plant reader and bounds|120"
  "json_plant_fuzzer|15|JSON plant reader|90"
  "set_fuzzer|15|--set overrides|90"
  "shard_fuzzer|15|shard reader and merge validation|90")
foreach(run ${BOUNDCHECK_FUZZ_RUNS})
  string(REPLACE "|" ";" run "${run}")
  list(GET run 0 _fuzzer)
  list(GET run 1 _seconds)
  list(GET run 2 _what)
  list(GET run 3 _cost)
  set(_name "fuzz: ${_what} under ASan+UBSan (libFuzzer, ${_seconds} s)")
  add_test(NAME "${_name}" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh ${PROJECT_BINARY_DIR}/fuzz ${_seconds} ${_fuzzer})
  set_tests_properties("${_name}" PROPERTIES ENVIRONMENT "FUZZ_NO_BUILD=1"
    FIXTURES_REQUIRED boundcheck_fuzz_build PROCESSORS 1 TIMEOUT 900 COST ${_cost})
endforeach()
# The sanitized Catch2 tests, one ctest test per floor (LAYER|COST; scripts/fuzz.sh
# --tests runs the checks tests without the [empirical] ones and says why).
foreach(run "lib|0" "sim|360" "bounds|340" "checks|530" "app|600")
  string(REPLACE "|" ";" run "${run}")
  list(GET run 0 _layer)
  list(GET run 1 _cost)
  set(_name "sanitize: ${_layer} tests under ASan+UBSan (clang, the fuzzer's build)")
  add_test(NAME "${_name}" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --tests ${PROJECT_BINARY_DIR}/fuzz ${_layer})
  set_tests_properties("${_name}" PROPERTIES ENVIRONMENT "FUZZ_NO_BUILD=1"
    FIXTURES_REQUIRED boundcheck_fuzz_build PROCESSORS 1 TIMEOUT 1200 COST ${_cost})
endforeach()

# ---- The reports ---------------------------------------------------------------------
# As readers see them (issue 14): every committed report.md and checks.md rendered with
# cmark-gfm (GFM tables, no accidental emphasis), and `certify --html` loaded in
# headless Chromium (figures inline and drawn). A missing cmark-gfm, chromium or PIL
# fails the test.
add_test(NAME "app: ReportsRenderAsGfmAndHtml" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
  COMMAND ${BOUNDCHECK_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/app/render_check.py
          $<TARGET_FILE:boundcheck> ${PROJECT_SOURCE_DIR})
set_tests_properties("app: ReportsRenderAsGfmAndHtml" PROPERTIES TIMEOUT 600)
# The committed reports under reports/ regenerate byte for byte (text files; SVGs by
# name): scripts/regenerate-reports.sh --check, which needs gnuplot like the reports.
# The longest test, so it starts first (COST; docs/build-notes.md, "Test order").
add_test(NAME "reports: committed reports regenerate" WORKING_DIRECTORY ${BOUNDCHECK_TEST_DIR}
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/regenerate-reports.sh --check)
set_tests_properties("reports: committed reports regenerate" PROPERTIES
  ENVIRONMENT "BOUNDCHECK=$<TARGET_FILE:boundcheck>;THREADS=2" PROCESSORS 2 TIMEOUT 1800
  COST 1000)
