configure_file(tsph/backend.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tsph/backend.hpp @ONLY)

# Host-only code (scene files, CGAL triangulation, file output, analytic solutions): built by the
# host compiler, no Kokkos, so a device compiler never has to digest these libraries' headers.
add_library(tsph_host STATIC
  src/scene.cpp
  src/scene_toml.cpp
  src/output.cpp
  src/analytic.cpp
  src/triangulation.cpp
  src/initial_state.cpp
  src/sif.cpp
  src/checkpoint.cpp
  src/stability.cpp
  src/run_folder.cpp
)
add_library(tsph::host ALIAS tsph_host)
target_include_directories(tsph_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tsph_host PUBLIC tsph::options
                                PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
                                        CGAL::CGAL ZLIB::ZLIB)

# The engine: particle sets, neighbour search, time loop (Kokkos).
add_library(tsph_engine STATIC
  src/info.cpp
  src/run.cpp
  src/run_1d.cpp
  src/run_2d.cpp
)
add_library(tsph::engine ALIAS tsph_engine)
target_include_directories(tsph_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                              ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(tsph_engine PUBLIC tsph::host tsph::kernels tsph::options Kokkos::kokkos)

add_executable(tsph_cli src/main.cpp)
set_target_properties(tsph_cli PROPERTIES OUTPUT_NAME tsph-engine)
target_link_libraries(tsph_cli PRIVATE tsph::engine CLI11::CLI11)
