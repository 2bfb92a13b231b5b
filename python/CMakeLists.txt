# The Python module `boundcheck` (pybind11; numpy through pybind11/eigen.h).
# Built for Python3_EXECUTABLE (cmake/BoundcheckPython.cmake); from the build tree:
# PYTHONPATH=build/python python3 -c "import boundcheck" (that interpreter).
# `cmake --install` puts it in P/${BOUNDCHECK_PYTHON_INSTALL_DIR}.
# NO_EXTRAS: no LTO (a serial LTO link of the static libraries costs minutes in CI).
pybind11_add_module(boundcheck_python MODULE NO_EXTRAS boundcheck_module.cc)
set_target_properties(boundcheck_python PROPERTIES OUTPUT_NAME boundcheck
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(boundcheck_python PRIVATE boundcheck_app)
# The bindings convert arguments and call the libraries: the command layer's flags.
target_compile_options(boundcheck_python PRIVATE ${BOUNDCHECK_COMMAND_LAYER_OPT})
if(BOUNDCHECK_INSTALL)
  set(BOUNDCHECK_PYTHON_INSTALL_DIR
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    CACHE STRING "where cmake --install puts the Python module (relative to the prefix)")
  install(TARGETS boundcheck_python LIBRARY DESTINATION ${BOUNDCHECK_PYTHON_INSTALL_DIR})
endif()
