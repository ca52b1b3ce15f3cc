# Each component has its own test executable, so one can be built and run alone.
# Kokkos-based suites run once per OpenMP thread count; their typed tests run Serial and OpenMP.
function(tsph_kokkos_test name)
  add_executable(${name} test_main.cpp ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE tsph::engine GTest::gtest)
  foreach(threads 1 2)
    add_test(NAME ${name}.openmp${threads} COMMAND ${name} --kokkos-threads=${threads})
    set_tests_properties(${name}.openmp${threads} PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
  endforeach()
endfunction()

tsph_kokkos_test(unit_foundation test_particle_set.cpp test_cell_list.cpp)

# BEGIN scene (owner: scene parser)
# Plain GoogleTest, no Kokkos: the scene parser is host-only. TSPH_SOURCE_DIR finds cases/ and
# the bad-scene corpus tests/scenes/bad/.
add_executable(unit_scene test_scene.cpp)
target_link_libraries(unit_scene PRIVATE tsph::host GTest::gtest_main)
target_compile_definitions(unit_scene PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME unit_scene COMMAND unit_scene)
# END scene

# BEGIN output (owner: output)
add_executable(unit_output test_output.cpp)
target_link_libraries(unit_output PRIVATE tsph::host nlohmann_json::nlohmann_json GTest::gtest_main)
add_test(NAME unit_output COMMAND unit_output)

# ParaView readability: VTK's own reader (Debian's python3-vtk9, hence /usr/bin/python3) reads
# a known sample back. vtk_readback.py also checks any run's output directory.
add_executable(write_sample_vtp write_sample_vtp.cpp)
target_link_libraries(write_sample_vtp PRIVATE tsph::host)
add_test(NAME output.vtk_readback
         COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && \"$2\" \"$1\" && /usr/bin/python3 \"$3\" \"$1\" --expect-points 7 --sample"
                 sh ${CMAKE_CURRENT_BINARY_DIR}/vtk_sample $<TARGET_FILE:write_sample_vtp>
                 ${CMAKE_CURRENT_SOURCE_DIR}/vtk_readback.py)
# END output

# BEGIN reference (owner: serial reference)
add_library(tsph_reference STATIC reference/reference_solver.cpp)
target_include_directories(tsph_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tsph_reference PUBLIC tsph::host Eigen3::Eigen)
add_executable(unit_reference test_reference_solver.cpp)
target_link_libraries(unit_reference PRIVATE tsph_reference GTest::gtest_main)
add_test(NAME unit_reference COMMAND unit_reference)
# END reference

# BEGIN solver (owner: solver)
tsph_kokkos_test(unit_solver test_solver.cpp)
target_link_libraries(unit_solver PRIVATE tsph_reference)
# END solver

# BEGIN solver-tests (owner: solver tests)
tsph_kokkos_test(unit_kernels test_kernels.cpp)
tsph_kokkos_test(unit_patch test_patch.cpp)
tsph_kokkos_test(unit_objectivity test_objectivity.cpp)

# End to end: cases/*.toml through run_scene into ${CMAKE_CURRENT_BINARY_DIR}/cases_out/<case>;
# one run (not one per thread count), since the runs write shared output directories.
add_executable(unit_cases test_main.cpp test_cases.cpp)
target_link_libraries(unit_cases PRIVATE tsph::engine nlohmann_json::nlohmann_json GTest::gtest)
target_compile_definitions(unit_cases PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              TSPH_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_test(NAME unit_cases COMMAND unit_cases --kokkos-threads=2)
set_tests_properties(unit_cases PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false"
                                           FIXTURES_SETUP cases_output)

# The command line against the bad-scene corpus, and `check` on the good cases.
add_test(NAME cli.bad_scenes
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_scenes.sh $<TARGET_FILE:tsph_cli>
                 ${CMAKE_CURRENT_SOURCE_DIR})

# VTK's own reader on a real run: the shock-bar output written by unit_cases (101 particles).
add_test(NAME output.vtk_readback_run
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/vtk_readback.py
                 ${CMAKE_CURRENT_BINARY_DIR}/cases_out/shock_bar --expect-points 101)
set_tests_properties(output.vtk_readback_run PROPERTIES FIXTURES_REQUIRED cases_output)
# END solver-tests

# Checkpoints: SIGKILL a run at a random moment, resume it, compare with an uninterrupted run.
add_test(NAME cli.checkpoint_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_resume.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/cases)
set_tests_properties(cli.checkpoint_resume PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
