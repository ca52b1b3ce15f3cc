add_library(tsph_bench_main STATIC bench_main.cpp)
target_link_libraries(tsph_bench_main PUBLIC tsph::engine benchmark::benchmark)

add_executable(bench_neighbours bench_neighbours.cpp)
target_link_libraries(bench_neighbours PRIVATE tsph_bench_main)
target_include_directories(bench_neighbours PRIVATE ${PROJECT_SOURCE_DIR}/tests)

if(TSPH_BUILD_TESTS)
  # Keep the benchmarks building and running: one small size as a test.
  add_test(NAME bench.neighbours.smoke
           COMMAND bench_neighbours --benchmark_filter=/1000$ --benchmark_min_time=0.01)
endif()
