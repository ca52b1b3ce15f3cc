add_executable(tsph_tests
  test_main.cpp
  test_particle_set.cpp
  test_cell_list.cpp
)
target_include_directories(tsph_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tsph_tests PRIVATE tsph::engine GTest::gtest)

# The same test bodies on every backend: the typed tests run Serial and OpenMP in one process;
# the process runs once per OpenMP thread count.
foreach(threads 1 2)
  add_test(NAME unit.openmp${threads} COMMAND tsph_tests --kokkos-threads=${threads})
  set_tests_properties(unit.openmp${threads} PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
endforeach()
