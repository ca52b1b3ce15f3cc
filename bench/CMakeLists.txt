add_library(tsph_bench_main STATIC bench_main.cpp)
target_link_libraries(tsph_bench_main PUBLIC tsph::engine benchmark::benchmark)

add_executable(bench_neighbours bench_neighbours.cpp)
target_link_libraries(bench_neighbours PRIVATE tsph_bench_main)
target_include_directories(bench_neighbours PRIVATE ${PROJECT_SOURCE_DIR}/tests)

add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE tsph_bench_main)
# The serial reference (tests/reference) for scale, when the tests are built.
if(TARGET tsph_reference)
  target_link_libraries(bench_step PRIVATE tsph_reference)
  target_compile_definitions(bench_step PRIVATE TSPH_BENCH_REFERENCE=1)
endif()

# Scene formulas against the built-in forms (host code).
add_executable(bench_formula bench_formula.cpp)
target_link_libraries(bench_formula PRIVATE tsph_bench_main)

add_executable(bench_ceilings bench_ceilings.cpp)
target_link_libraries(bench_ceilings PRIVATE tsph_bench_main)
# The FMA ceiling must fuse its multiply-adds: undo the engine's -ffp-contract=off (CMakeLists.txt).
# (A source-file option comes after the target's and its dependencies' on the command line.)
set_source_files_properties(bench_ceilings.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)

if(TSPH_BUILD_TESTS)
  # Keep the benchmarks building and running: one small size as a test.
  add_test(NAME bench.neighbours.smoke
           COMMAND bench_neighbours --benchmark_filter=/1000$ --benchmark_min_time=0.01)
  # Names end in /min_time:…/manual_time where a benchmark sets them, hence "N:1000/".
  add_test(NAME bench.step.smoke
           COMMAND bench_step --benchmark_filter=N:1000/ --benchmark_min_time=0.01)
  add_test(NAME bench.ceilings.smoke
           COMMAND bench_ceilings --benchmark_filter=BM_Triad/16384|BM_Fma --benchmark_min_time=0.01)
  add_test(NAME bench.formula.smoke COMMAND bench_formula --benchmark_min_time=0.01)
  # A filter that matches nothing exits 0 after "Failed to match any benchmarks": make it fail.
  set_tests_properties(bench.neighbours.smoke bench.step.smoke bench.ceilings.smoke
                       bench.formula.smoke PROPERTIES
                       FAIL_REGULAR_EXPRESSION "Failed to match any benchmarks;ERROR OCCURRED")
  # BEGIN acc
  # The accuracy-cost study's smoke subset (bench/studies/accuracy_cost.py --quick, < 1 min): every
  # run must succeed (the unstable one must blow up) and the vibrating bar must converge.
  add_test(NAME study.accuracy_cost.quick
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/studies/accuracy_cost.py --quick
                   --out ${CMAKE_CURRENT_BINARY_DIR}/study_accuracy_cost_quick)
  set_tests_properties(study.accuracy_cost.quick PROPERTIES
                       ENVIRONMENT "TSPH_BUILD=${PROJECT_BINARY_DIR};OMP_PROC_BIND=false"
                       TIMEOUT 300)
  # END acc
  # The plate with a hole (bench/studies/kirsch.py --quick, a few seconds): the case runs 10
  # transits without a blow-up, its rim holds σ_rr = 0, and K is the measured 2.759.
  add_test(NAME study.kirsch_quick
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/studies/kirsch.py --quick
                   --out ${CMAKE_CURRENT_BINARY_DIR}/study_kirsch_quick)
  set_tests_properties(study.kirsch_quick PROPERTIES
                       ENVIRONMENT "TSPH_BUILD=${PROJECT_BINARY_DIR};OMP_PROC_BIND=false"
                       TIMEOUT 600)
endif()

# ---- tensile ----
# Driver of the tensile-instability and spinning-disk studies (bench/studies/tensile.py).
add_executable(tsph_tensile_study tensile_study.cpp)
target_link_libraries(tsph_tensile_study PRIVATE tsph::engine tsph_study)

# ---- step_matrix ----
# The one-step map of a fixed-particle scene as a matrix (bench/studies/step_matrix.py).
add_executable(tsph_step_matrix step_matrix.cpp)
target_link_libraries(tsph_step_matrix PRIVATE tsph::engine tsph_study)
