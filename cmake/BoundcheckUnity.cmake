# boundcheck_unity(TARGET): compile TARGET's sources in unity batches of 16
# (BOUNDCHECK_UNITY, default ON), each batch instantiating the templates of fmt,
# nlohmann-json, CLI11, Eigen and Catch2 once instead of once per file. Used for
# the layers whose files are many and short and whose numerics live below them
# (CMakeLists.txt), and by the fuzzer's own build (fuzz/CMakeLists.txt).
# docs/build-notes.md, "Build time", gives the rule for file-local names.
option(BOUNDCHECK_UNITY "Compile app/, the tests and the fuzzer as unity batches (less compile time; off for quicker edits of one file)" ON)
set(BOUNDCHECK_UNITY_BATCH 16)
function(boundcheck_unity target)
  set_target_properties(${target} PROPERTIES UNITY_BUILD ${BOUNDCHECK_UNITY}
    UNITY_BUILD_MODE BATCH UNITY_BUILD_BATCH_SIZE ${BOUNDCHECK_UNITY_BATCH})
endfunction()
