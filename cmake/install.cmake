# `cmake --install`: headers, the static library, the CLI and a CMake package, so that an
# outside project does find_package(dstmd) and links dstmd::dstmd (examples/consumer).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS dstmd_lib EXPORT dstmdTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(DSTMD_BUILD_CLI)
  install(TARGETS dstmd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
# The layers' headers, and the kernels' headers (the engine's templates include them) in
# the place the link include/dstmd/kernels points to.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/dstmd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN kernels EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/kernels/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dstmd/kernels
        FILES_MATCHING PATTERN "*.hpp")
install(EXPORT dstmdTargets NAMESPACE dstmd::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dstmd)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/dstmdConfig.cmake.in
  ${PROJECT_BINARY_DIR}/dstmdConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dstmd)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dstmdConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dstmdConfig.cmake
              ${PROJECT_BINARY_DIR}/dstmdConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dstmd)
