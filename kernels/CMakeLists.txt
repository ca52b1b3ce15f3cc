# Header-only numerics: small KOKKOS_INLINE_FUNCTION pieces, no loops of their own.
add_library(tsph_kernels INTERFACE)
add_library(tsph::kernels ALIAS tsph_kernels)
target_include_directories(tsph_kernels INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tsph_kernels INTERFACE Kokkos::kokkos)
