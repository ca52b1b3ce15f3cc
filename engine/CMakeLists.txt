configure_file(tsph/backend.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tsph/backend.hpp @ONLY)

# The engine: particle sets, neighbour search, scenes, time loop, I/O.
add_library(tsph_engine STATIC
  src/info.cpp
)
add_library(tsph::engine ALIAS tsph_engine)
target_include_directories(tsph_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                              ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(tsph_engine PUBLIC tsph::kernels tsph::options Kokkos::kokkos
                                         nlohmann_json::nlohmann_json)

add_executable(tsph_cli src/main.cpp)
set_target_properties(tsph_cli PROPERTIES OUTPUT_NAME tsph-engine)
target_link_libraries(tsph_cli PRIVATE tsph::engine CLI11::CLI11)
