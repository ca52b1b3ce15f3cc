configure_file(tsph/backend.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tsph/backend.hpp @ONLY)

# Host-only code (scene files, CGAL triangulation, file output, analytic solutions): built by the
# host compiler, no Kokkos, so a device compiler never has to digest these libraries' headers.
add_library(tsph_host STATIC
  src/scene.cpp
  src/formula.cpp
  src/scene/functions.cpp
  src/scene/body.cpp
  src/scene/boundaries.cpp
  src/scene/options.cpp
  src/scene/document.cpp
  src/output.cpp
  src/analytic.cpp
  src/triangulation.cpp
  src/initial_state/layout.cpp
  src/initial_state/cracks.cpp
  src/initial_state/polygon.cpp
  src/initial_state/points_file.cpp
  src/initial_state/combinations.cpp
  src/initial_state/checks.cpp
  src/initial_state/build.cpp
  src/sif.cpp
  src/checkpoint.cpp
  src/stability.cpp
  src/run_folder.cpp
)
add_library(tsph::host ALIAS tsph_host)
target_include_directories(tsph_host PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tsph_host PUBLIC tsph::options
                                PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
                                        CGAL::CGAL ZLIB::ZLIB muparser::muparser)

# The engine: particle sets, neighbour search, time loop (Kokkos).
# One translation unit per dimension and set of effect flags (tsph/effects.hpp; 1D has no
# Jaumann flag), so the instantiations compile in parallel.
file(STRINGS tsph/effects.hpp effect_count REGEX "all = \\(1u << [0-9]+\\)")
string(REGEX REPLACE ".*<< ([0-9]+).*" "\\1" effect_count "${effect_count}")
math(EXPR last_flags "(1 << ${effect_count}) - 1")
set(tsph_run_units)
foreach(TSPH_DIM 1 2)
  foreach(TSPH_FLAGS RANGE 0 ${last_flags})
    math(EXPR jaumann "${TSPH_FLAGS} & 2")
    if(TSPH_DIM EQUAL 1 AND NOT jaumann EQUAL 0)
      continue()
    endif()
    set(unit ${CMAKE_CURRENT_BINARY_DIR}/generated/run_${TSPH_DIM}d_effects_${TSPH_FLAGS}.cpp)
    configure_file(src/run_effects.cpp.in ${unit} @ONLY)
    list(APPEND tsph_run_units ${unit})
  endforeach()
endforeach()
add_library(tsph_engine STATIC
  src/info.cpp
  src/run.cpp
  src/run/setup.cpp
  ${tsph_run_units}
)
target_include_directories(tsph_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(tsph::engine ALIAS tsph_engine)
target_include_directories(tsph_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                              $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tsph_engine PUBLIC tsph::host tsph::kernels tsph::options Kokkos::kokkos)

add_executable(tsph_cli src/main.cpp)
set_target_properties(tsph_cli PROPERTIES OUTPUT_NAME tsph-engine)
target_link_libraries(tsph_cli PRIVATE tsph::engine CLI11::CLI11)
