# `cmake --install`: the libraries, their public headers, tsph-engine and a CMake package, so that
# another project uses the engine with find_package(tsph) and tsph::engine (docs/setup.md,
# "Install"; tests/install_consumer is the check). The Python module installs itself
# (python/CMakeLists.txt).
include(CMakePackageConfigHelpers)

set(TSPH_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/tsph)
# Installed under the names of the aliases the build uses: tsph::engine, tsph::host, ...
set_target_properties(tsph_options PROPERTIES EXPORT_NAME options)
set_target_properties(tsph_kernels PROPERTIES EXPORT_NAME kernels)
set_target_properties(tsph_host PROPERTIES EXPORT_NAME host)
set_target_properties(tsph_engine PROPERTIES EXPORT_NAME engine)
install(TARGETS tsph_options tsph_kernels tsph_host tsph_engine EXPORT tsphTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS tsph_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/engine/tsph ${PROJECT_SOURCE_DIR}/kernels/tsph
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/engine/generated/tsph/backend.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tsph)
install(EXPORT tsphTargets NAMESPACE tsph:: DESTINATION ${TSPH_INSTALL_CMAKEDIR})

# The static libraries' own dependencies (linked privately, so a consumer links them too) are
# found again by tsphConfig.cmake; Kokkos first where this build found it.
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/tsphConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/tsphConfig.cmake
                              INSTALL_DESTINATION ${TSPH_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tsphConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/tsphConfig.cmake ${PROJECT_BINARY_DIR}/tsphConfigVersion.cmake
        DESTINATION ${TSPH_INSTALL_CMAKEDIR})
