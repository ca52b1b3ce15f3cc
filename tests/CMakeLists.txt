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
# END scene

# BEGIN output (owner: output)
# END output

# BEGIN reference (owner: serial reference)
# END reference

# BEGIN solver (owner: solver)
# END solver
