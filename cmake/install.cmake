# `cmake --install`: headers, the static library, the CLI and a CMake package, so that an
# outside project does find_package(dstmd) and links dstmd::dstmd (examples/README.md).
# The exported target carries the install tree's include directory, cxx_std_17, OpenMP and
# (link-only) fmt; none of dstmd's own flags (dstmd_build_flags is BUILD_INTERFACE only).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(DSTMD_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/dstmd CACHE STRING
    "Where dstmdConfig.cmake is installed, relative to the prefix")

install(TARGETS dstmd_lib EXPORT dstmdTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(DSTMD_BUILD_CLI)
  install(TARGETS dstmd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
# The layers' headers, and the kernels' headers (the engine's templates include them) in
# the place the link include/dstmd/kernels points to: the link itself is not installed
# (it would dangle), the files it points to are copied under include/dstmd/kernels/.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/dstmd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp" PATTERN kernels EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/kernels/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dstmd/kernels
        FILES_MATCHING PATTERN "*.hpp")
install(EXPORT dstmdTargets NAMESPACE dstmd:: DESTINATION ${DSTMD_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/dstmdConfig.cmake.in
  ${PROJECT_BINARY_DIR}/dstmdConfig.cmake
  INSTALL_DESTINATION ${DSTMD_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API, so find_package(dstmd 0.1) accepts 0.1.* only.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dstmdConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dstmdConfig.cmake
              ${PROJECT_BINARY_DIR}/dstmdConfigVersion.cmake
        DESTINATION ${DSTMD_INSTALL_CMAKEDIR})
