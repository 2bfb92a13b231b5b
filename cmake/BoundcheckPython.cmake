# The Python interpreter of the module (python/, BOUNDCHECK_PYTHON) and of the pytest
# tests (BOUNDCHECK_TEST_PYTHON, tests/CMakeLists.txt).
#
# Python3_EXECUTABLE, FindPython's own hint, chooses the interpreter. When it is not
# given, the first python3 on PATH that imports numpy is taken (the module returns
# numpy arrays; a python3 ahead of it on PATH, a pyenv shim or a bare virtual
# environment, may have no numpy), and FindPython searches as usual when none does.
# The module is built for that interpreter, and the tests run under it unless
# BOUNDCHECK_TEST_PYTHON names another (they need pytest, numpy, jsonschema, h5py and
# PIL; Debian: python3-pytest python3-numpy python3-jsonschema python3-h5py python3-pil,
# scripts/install-deps.sh). A missing module fails its test, never skips it.
if(NOT DEFINED Python3_EXECUTABLE)
  string(REPLACE ":" ";" _boundcheck_path "$ENV{PATH}")
  foreach(_dir IN LISTS _boundcheck_path)
    if(_dir AND EXISTS "${_dir}/python3" AND NOT IS_DIRECTORY "${_dir}/python3")
      execute_process(COMMAND "${_dir}/python3" -c "import numpy"
        RESULT_VARIABLE _numpy_missing OUTPUT_QUIET ERROR_QUIET)
      if(_numpy_missing EQUAL 0)
        set(Python3_EXECUTABLE "${_dir}/python3" CACHE FILEPATH
          "the Python interpreter of the module and the tests (default: the first python3 on PATH with numpy)")
        break()
      endif()
    endif()
  endforeach()
  unset(_boundcheck_path)
  unset(_numpy_missing)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(Python3_FOUND AND pybind11_FOUND AND BOUNDCHECK_TOP_LEVEL)
  set(_boundcheck_python_default ON)
else()
  set(_boundcheck_python_default OFF)
endif()
option(BOUNDCHECK_PYTHON "Build the Python module boundcheck (python/; default: when Python 3's development files and pybind11 are found and boundcheck is the top-level project)"
  ${_boundcheck_python_default})
