# What is public: every header of lib/, lib/sim/, bounds/ and checks/ outside detail/
# is in exactly one of the two lists below. A new header goes into one of them.
#
# BOUNDCHECK_PUBLIC_HEADERS are installed (cmake/BoundcheckInstall.cmake) under
# P/include/boundcheck/ with their paths, beside include/boundcheck/boundcheck.h: what
# a program using the libraries calls, or whose types it receives (the plant and the
# problem, the bounds, the simulator, the checks, and the errors and statistics they
# return). Each must compile on its own from the install prefix, so a public header
# includes public headers only (the consumer test compiles one file per installed
# header, tests/consumer/).
#
# BOUNDCHECK_INTERNAL_HEADERS are not installed: helpers the floors share among
# themselves (validation, limits, threads, strings, the JSON envelope, the readers of
# untrusted files, shell quoting). detail/ folders are internal without a list.
#
# The ctest test "install: every header is public or internal" runs
# boundcheck_check_header_lists (below) and fails on a header in neither list, in both,
# or listed but gone; a configure prints the same as a warning.
set(BOUNDCHECK_PUBLIC_HEADERS
  lib/anytime.h
  lib/enum_names.h
  lib/errors.h
  lib/linalg.h
  lib/noise_law.h
  lib/paper_numbers.h
  lib/plant_file.h
  lib/plant_source.h
  lib/problem.h
  lib/quantile.h
  lib/distributed_quantile.h
  lib/stats.h
  lib/sim/bound_curve.h
  lib/sim/closed_loop.h
  lib/sim/estimator.h
  lib/sim/finite_check.h
  lib/sim/philox.h
  lib/sim/random_stream.h
  lib/sim/simulator.h
  lib/sim/variates.h
  bounds/assumptions.h
  bounds/bmsb.h
  bounds/bmsb_select.h
  bounds/counterfactual.h
  bounds/design_queries.h
  bounds/drift.h
  bounds/estim_bound_all_time.h
  bounds/estim_bound_fixed_t.h
  bounds/noise_constants.h
  bounds/perturbation.h
  bounds/plant_inputs.h
  bounds/quantities.h
  bounds/quantities_io.h
  bounds/reachability.h
  bounds/stability.h
  checks/adversarial_check.h
  checks/adversarial_search.h
  checks/bmsb_checks.h
  checks/check.h
  checks/claim_labels.h
  checks/deterministic_checks.h
  checks/expectation_checks.h
  checks/ledger_measurements.h
  checks/matrix_lemma_checks.h
  checks/probability_checks.h
  checks/random.h
  checks/registry.h
  checks/sequential.h
  checks/trial_split.h
  checks/verdict.h)
set(BOUNDCHECK_INTERNAL_HEADERS
  lib/bounded_file.h    # the capped reader of whole files from outside
  lib/constants.h       # kInf, kNaN, kEps, kPi for the project's own files
  lib/json_output.h     # the envelope of the command's JSON outputs
  lib/memory_limit.h    # the one memory limit of a run (simulator, checks, command)
  lib/numerics.h        # LogSumExp and other helpers that are not the paper's
  lib/parallel.h        # ParallelFor and the --threads limit
  lib/plant_table.h     # the plant reader's validation path behind plant_file.h, plant_source.h
  lib/require.h         # the library floors' validation helper and message shape
  lib/shell_word.h      # shell quoting of the command lines boundcheck prints
  lib/strings.h         # Join
  lib/sweep_axis.h      # the sweep command's --set axes (and the --set fuzzer's)
  lib/untrusted_json.h) # reading JSON from files boundcheck may not have written

# boundcheck_check_header_lists(SOURCE_DIR MODE): MODE is WARNING or FATAL_ERROR.
function(boundcheck_check_header_lists source_dir mode)
  file(GLOB_RECURSE found RELATIVE ${source_dir}
    ${source_dir}/lib/*.h ${source_dir}/lib/*.inc ${source_dir}/bounds/*.h ${source_dir}/bounds/*.inc
    ${source_dir}/checks/*.h ${source_dir}/checks/*.inc)
  list(FILTER found EXCLUDE REGEX "(^|/)detail/")
  set(problems "")
  foreach(header IN LISTS found)
    list(FIND BOUNDCHECK_PUBLIC_HEADERS ${header} in_public)
    list(FIND BOUNDCHECK_INTERNAL_HEADERS ${header} in_internal)
    if(in_public EQUAL -1 AND in_internal EQUAL -1)
      string(APPEND problems "\n  ${header} is in neither list")
    elseif(NOT in_public EQUAL -1 AND NOT in_internal EQUAL -1)
      string(APPEND problems "\n  ${header} is in both lists")
    endif()
  endforeach()
  foreach(header IN LISTS BOUNDCHECK_PUBLIC_HEADERS BOUNDCHECK_INTERNAL_HEADERS)
    if(NOT EXISTS ${source_dir}/${header})
      string(APPEND problems "\n  ${header} is listed but does not exist")
    elseif(header MATCHES "(^|/)detail/")
      string(APPEND problems "\n  ${header} is listed but detail/ is internal without a list")
    endif()
  endforeach()
  if(problems)
    message(${mode} "cmake/BoundcheckHeaders.cmake: every header of lib/, bounds/ and checks/ "
      "outside detail/ must be in BOUNDCHECK_PUBLIC_HEADERS or BOUNDCHECK_INTERNAL_HEADERS:${problems}")
  endif()
endfunction()

# cmake -DBOUNDCHECK_SOURCE_DIR=DIR -P cmake/BoundcheckHeaders.cmake: the check alone.
if(CMAKE_SCRIPT_MODE_FILE STREQUAL CMAKE_CURRENT_LIST_FILE)
  boundcheck_check_header_lists(${BOUNDCHECK_SOURCE_DIR} FATAL_ERROR)
  message(STATUS "every header of lib/, bounds/ and checks/ is public or internal")
endif()
