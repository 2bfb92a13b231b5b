# `cmake --install BUILD --prefix P`: the libraries, their headers under
# P/include/boundcheck/ (with their lib/, bounds/, checks/ sub-paths, so that
# their own includes resolve), the executables and the CMake package
# boundcheck (P/lib/cmake/boundcheck/). A consumer:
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
foreach(layer lib bounds checks)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${layer}/
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/boundcheck/${layer}
    FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/include/boundcheck/boundcheck.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/boundcheck)
install(EXPORT boundcheckTargets NAMESPACE boundcheck:: DESTINATION ${BOUNDCHECK_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/boundcheckConfig.cmake.in
  ${PROJECT_BINARY_DIR}/boundcheckConfig.cmake INSTALL_DESTINATION ${BOUNDCHECK_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/boundcheckConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/boundcheckConfig.cmake
  ${PROJECT_BINARY_DIR}/boundcheckConfigVersion.cmake DESTINATION ${BOUNDCHECK_INSTALL_CMAKEDIR})
