# The Python package `boundcheck` (docs/python.md): the pure-Python layer
# python/boundcheck/*.py (signatures, docstrings, set=, progress=) over the pybind11
# extension boundcheck._boundcheck (boundcheck_module.cc). Both go to
# ${PROJECT_BINARY_DIR}/python/boundcheck/, so from the build tree:
# PYTHONPATH=build/python python3 -c "import boundcheck" (the interpreter of
# cmake/BoundcheckPython.cmake). `cmake --install` puts the package in
# P/${BOUNDCHECK_PYTHON_INSTALL_DIR}/boundcheck; `pip install .` (setup.py at the top)
# builds this target and packs the same files.
# NO_EXTRAS: no LTO (a serial LTO link of the static libraries costs minutes in CI).
pybind11_add_module(boundcheck_python MODULE NO_EXTRAS boundcheck_module.cc)
set(BOUNDCHECK_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/boundcheck)
set_target_properties(boundcheck_python PROPERTIES OUTPUT_NAME _boundcheck
  LIBRARY_OUTPUT_DIRECTORY ${BOUNDCHECK_PYTHON_PACKAGE_DIR})
target_link_libraries(boundcheck_python PRIVATE boundcheck_app)
# The bindings convert arguments and call the libraries: the command layer's flags.
target_compile_options(boundcheck_python PRIVATE ${BOUNDCHECK_COMMAND_LAYER_OPT})
# The pure-Python files, copied beside the extension whenever they change.
file(GLOB BOUNDCHECK_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/boundcheck/*.py)
set(_boundcheck_python_copies)
foreach(src ${BOUNDCHECK_PYTHON_SOURCES})
  get_filename_component(_name ${src} NAME)
  add_custom_command(OUTPUT ${BOUNDCHECK_PYTHON_PACKAGE_DIR}/${_name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${BOUNDCHECK_PYTHON_PACKAGE_DIR}/${_name}
    DEPENDS ${src} VERBATIM)
  list(APPEND _boundcheck_python_copies ${BOUNDCHECK_PYTHON_PACKAGE_DIR}/${_name})
endforeach()
add_custom_target(boundcheck_python_files DEPENDS ${_boundcheck_python_copies})
add_dependencies(boundcheck_python boundcheck_python_files)
# The bare module of earlier builds (build/python/boundcheck*.so) would still import
# when the package folder lacked its __init__.py: removed.
file(GLOB _boundcheck_stale_module ${PROJECT_BINARY_DIR}/python/boundcheck.*so)
if(_boundcheck_stale_module)
  file(REMOVE ${_boundcheck_stale_module})
endif()
if(BOUNDCHECK_INSTALL)
  set(BOUNDCHECK_PYTHON_INSTALL_DIR
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    CACHE STRING "where cmake --install puts the Python package boundcheck (relative to the prefix)")
  install(TARGETS boundcheck_python LIBRARY DESTINATION ${BOUNDCHECK_PYTHON_INSTALL_DIR}/boundcheck)
  install(FILES ${BOUNDCHECK_PYTHON_SOURCES} DESTINATION ${BOUNDCHECK_PYTHON_INSTALL_DIR}/boundcheck)
endif()
