# `cmake --install BUILD --prefix P`: the libraries, their public headers under
# P/include/boundcheck/ (with their lib/, bounds/, checks/ sub-paths, their includes of
# each other prefixed boundcheck/, so that a consumer's include path is P/include alone;
# the list is cmake/BoundcheckHeaders.cmake), the executables
# and the CMake package boundcheck (P/lib/cmake/boundcheck/). A consumer:
#   find_package(boundcheck REQUIRED)
#   target_link_libraries(app PRIVATE boundcheck::boundcheck)
#   #include <boundcheck/boundcheck.h>
# Neither Catch2 nor the benches are installed or needed.
include(CMakePackageConfigHelpers)
set(BOUNDCHECK_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/boundcheck)

# Random123 is header-only; the installed package finds it again (the config).
install(TARGETS boundcheck_lib boundcheck_bounds boundcheck_checks boundcheck_all
  EXPORT boundcheckTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS boundcheck RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET boundcheck-mpi)
  install(TARGETS boundcheck-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
# The installed headers are the public ones with their includes of each other under the
# prefix boundcheck/ (cmake/BoundcheckPrefixIncludes.cmake), generated in the build
# folder (target boundcheck_installed_headers, part of every build) and installed from
# there: a consumer has P/include on its path, nothing else of boundcheck's.
set(installed_headers "")
foreach(header IN LISTS BOUNDCHECK_PUBLIC_HEADERS ITEMS include/boundcheck/boundcheck.h)
  string(REGEX REPLACE "^include/boundcheck/" "" relative ${header})
  set(generated ${PROJECT_BINARY_DIR}/installed-include/boundcheck/${relative})
  add_custom_command(OUTPUT ${generated}
    COMMAND ${CMAKE_COMMAND} -DIN=${PROJECT_SOURCE_DIR}/${header} -DOUT=${generated}
      -P ${PROJECT_SOURCE_DIR}/cmake/BoundcheckPrefixIncludes.cmake
    DEPENDS ${PROJECT_SOURCE_DIR}/${header} ${PROJECT_SOURCE_DIR}/cmake/BoundcheckPrefixIncludes.cmake
    COMMENT "prefixing the includes of ${header}" VERBATIM)
  list(APPEND installed_headers ${generated})
  get_filename_component(header_dir ${relative} DIRECTORY)
  install(FILES ${generated} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/boundcheck/${header_dir})
endforeach()
add_custom_target(boundcheck_installed_headers ALL DEPENDS ${installed_headers})
install(EXPORT boundcheckTargets NAMESPACE boundcheck:: DESTINATION ${BOUNDCHECK_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/boundcheckConfig.cmake.in
  ${PROJECT_BINARY_DIR}/boundcheckConfig.cmake INSTALL_DESTINATION ${BOUNDCHECK_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/boundcheckConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/boundcheckConfig.cmake
  ${PROJECT_BINARY_DIR}/boundcheckConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/BoundcheckFindNLopt.cmake DESTINATION ${BOUNDCHECK_INSTALL_CMAKEDIR})
