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

# ---- scene ----
# Plain GoogleTest, no Kokkos: the scene parser is host-only. TSPH_SOURCE_DIR finds cases/ and
# the bad-scene corpus tests/scenes/bad/.
add_executable(unit_scene test_scene.cpp)
target_link_libraries(unit_scene PRIVATE tsph::host GTest::gtest_main)
target_compile_definitions(unit_scene PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME unit_scene COMMAND unit_scene)

# Polygon bodies with holes (host only): volumes, cells inside the body, refusals.
add_executable(unit_polygon test_polygon.cpp)
target_link_libraries(unit_polygon PRIVATE tsph::host GTest::gtest_main)
add_test(NAME unit_polygon COMMAND unit_polygon)

# ---- output ----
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

# ---- reference ----
add_library(tsph_reference STATIC reference/reference_solver.cpp)
target_include_directories(tsph_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tsph_reference PUBLIC tsph::host Eigen3::Eigen)
add_executable(unit_reference test_reference_solver.cpp)
target_link_libraries(unit_reference PRIVATE tsph_reference GTest::gtest_main)
add_test(NAME unit_reference COMMAND unit_reference)

# ---- solver ----
tsph_kokkos_test(unit_solver test_solver.cpp)
target_link_libraries(unit_solver PRIVATE tsph_reference)
target_compile_definitions(unit_solver PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ---- solver-tests ----
tsph_kokkos_test(unit_kernels test_kernels.cpp test_position_relaxation.cpp)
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

# A run in a log: no OpenMP warning, no carriage return, nothing but the summary line.
add_test(NAME cli.quiet_log
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_quiet.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/cases)

# VTK's own reader on a real run: the shock-bar output written by unit_cases (101 particles).
add_test(NAME output.vtk_readback_run
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/vtk_readback.py
                 ${CMAKE_CURRENT_BINARY_DIR}/cases_out/shock_bar --expect-points 101
                 --expect-virtual-points 100)
# And on 2D runs: the plane wave (four boundary groups) and a split crack (crack faces):
# every derived array (stress tensor, von Mises, pressure, ids, group and crack-face flags) against
# the stress components and the combinations.
add_test(NAME output.vtk_readback_run_2d
         COMMAND sh -c "/usr/bin/python3 \"$1\" \"$2/plane_wave_driven_inside\" && /usr/bin/python3 \"$1\" \"$2/crack_along_x\""
                 sh ${CMAKE_CURRENT_SOURCE_DIR}/vtk_readback.py ${CMAKE_CURRENT_BINARY_DIR}/cases_out)
set_tests_properties(output.vtk_readback_run output.vtk_readback_run_2d PROPERTIES
                     FIXTURES_REQUIRED cases_output)

# The run folder's contract (docs/run_folder.md): reuse and locks, FIFOs and stdin, signals,
# what a resume accepts, damaged checkpoints, energy.csv's bits on 1 and 2 threads.
add_test(NAME cli.run_folder
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_run_folder.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.run_folder PROPERTIES TIMEOUT 900)

# Checkpoints: SIGKILL a run at a random moment, resume it, compare with an uninterrupted run.
add_test(NAME cli.checkpoint_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_resume.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/cases)
set_tests_properties(cli.checkpoint_resume PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
add_test(NAME cli.checkpoint_weighted_mesh
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_weighted.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/cases)
set_tests_properties(cli.checkpoint_weighted_mesh PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
add_test(NAME cli.checkpoint_tip_faces
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_weighted.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/cases tip_faces)
set_tests_properties(cli.checkpoint_tip_faces PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
add_test(NAME cli.checkpoint_stress_increment
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_weighted.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/cases stress_increment)
set_tests_properties(cli.checkpoint_stress_increment PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
add_test(NAME cli.checkpoint_high_order_filter
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_weighted.sh $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/cases high_order)
set_tests_properties(cli.checkpoint_high_order_filter PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")

# ---- stability ----
# cases/stability/*.toml through run_scene and the Solver, outputs under
# ${CMAKE_CURRENT_BINARY_DIR}/stability_out; one run (shared output directories), on 1 thread:
# the problems are small (51 to 8241 particles), and spinning threads on a loaded CI machine
# cost more than they gain.
add_executable(unit_stability test_main.cpp test_stability.cpp)
target_link_libraries(unit_stability PRIVATE tsph::engine GTest::gtest)
target_compile_definitions(unit_stability PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  TSPH_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_test(NAME unit_stability COMMAND unit_stability --kokkos-threads=1)
set_tests_properties(unit_stability PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
# The stability envelope's fixed-seed subset (bench/studies/envelope.py --subset,
# docs/results/stability/envelope.md): 8 quick random scenes on one thread (a few seconds). It
# checks the guard contract, not that every scene is stable: each accepted scene stays bounded
# or is stopped with a message naming the step, the particle and the quantity (no silent
# energy gain, no crash).
add_test(NAME study.envelope_subset
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/studies/envelope.py --subset
                 --out ${CMAKE_CURRENT_BINARY_DIR}/envelope_subset)
set_tests_properties(study.envelope_subset PROPERTIES LABELS envelope TIMEOUT 300
                     ENVIRONMENT "OMP_PROC_BIND=false;TSPH_ENGINE=$<TARGET_FILE:tsph_cli>")

# ---- crack tip ----
# The odd–even crack-tip mode (docs/method.md §9): the metric on synthetic fields, the tip filter on
# the half model to 10 t_c (runs of 445 steps at 0.05 m, two at 0.025 m), the filter of order 16
# meeting the tip-mode target (alternating σ_yy below 0.05 at 10 t_c, K within 1 %), Serial against OpenMP bit for bit.
add_executable(unit_tip_mode test_main.cpp test_tip_mode.cpp)
target_link_libraries(unit_tip_mode PRIVATE tsph::engine GTest::gtest)
target_compile_definitions(unit_tip_mode PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME unit_tip_mode COMMAND unit_tip_mode --kokkos-threads=2
         --gtest_filter=-TipMode.TargetMetAtAnEighthOfTheSpacing:TipMode.HighOrderFilterMeetsTheTargetAtAQuarterOfTheSpacing)
set_tests_properties(unit_tip_mode PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
# Issue 6's crack-tip target under refinement: the order-2 filter at 0.00625 m (two 514k-particle
# runs to 10 t_c) and the order-16 filter at 0.0125 m, about 7 min on 2 cores (label "long":
# `./tsph test -LE long` leaves it out).
add_test(NAME unit_tip_mode_fine COMMAND unit_tip_mode --kokkos-threads=2
         --gtest_filter=TipMode.TargetMetAtAnEighthOfTheSpacing:TipMode.HighOrderFilterMeetsTheTargetAtAQuarterOfTheSpacing)
set_tests_properties(unit_tip_mode_fine PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false"
                     LABELS long TIMEOUT 2400)

# ---- hostile input ----
# libFuzzer target for the scene parser and validator, built by clang++ whatever compiler the
# main build uses: its two host-only sources are compiled directly and linked with the same
# toml++ library as the engine. Without clang++ and its libFuzzer runtime (Debian: clang,
# libclang-rt-dev; cmake/setup-deps.sh installs them) fuzz.scene is skipped with a message.
# Longer runs: tests/fuzz/run.sh SECONDS (see tests/fuzz/README.md).
set(TSPH_FUZZ_SECONDS 30 CACHE STRING "How long the fuzz.scene ctest fuzzes, seconds")
find_program(TSPH_FUZZ_CXX NAMES clang++ clang++-14 clang++-15 clang++-16
             DOC "clang++ with libFuzzer, for tests/fuzz/fuzz_scene.cpp")
if(TSPH_FUZZ_CXX AND NOT DEFINED TSPH_FUZZ_WORKS)
  set(_probe ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe)
  file(WRITE ${_probe}.cpp
       "#include <cstddef>\n#include <cstdint>\n"
       "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(COMMAND ${TSPH_FUZZ_CXX} -fsanitize=fuzzer,address,undefined ${_probe}.cpp
                          -o ${_probe}
                  RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(TSPH_FUZZ_WORKS ON CACHE INTERNAL "clang++ links -fsanitize=fuzzer")
  else()
    set(TSPH_FUZZ_WORKS OFF CACHE INTERNAL "clang++ links -fsanitize=fuzzer")
  endif()
endif()
if(TSPH_FUZZ_CXX AND TSPH_FUZZ_WORKS)
  file(GLOB _scene_parser ${PROJECT_SOURCE_DIR}/engine/src/scene/*.cpp)
  set(_fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_scene.cpp
                    ${PROJECT_SOURCE_DIR}/engine/src/scene.cpp
                    ${PROJECT_SOURCE_DIR}/engine/src/formula.cpp ${_scene_parser})
  set(_toml tomlplusplus::tomlplusplus)
  get_target_property(_toml_type ${_toml} TYPE)
  if(_toml_type STREQUAL "INTERFACE_LIBRARY")
    set(_toml_link "")  # header-only toml++
  else()
    set(_toml_link $<TARGET_FILE:${_toml}>)
  endif()
  # Its include directories, less the system ones (an explicit -I/usr/include breaks the
  # #include_next chain of the C++ headers).
  get_target_property(_toml_includes ${_toml} INTERFACE_INCLUDE_DIRECTORIES)
  set(_fuzz_includes "")
  foreach(_dir IN LISTS _toml_includes)
    if(NOT _dir IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES AND NOT _dir STREQUAL "/usr/include")
      list(APPEND _fuzz_includes -I${_dir})
    endif()
  endforeach()
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_scene
    COMMAND ${TSPH_FUZZ_CXX} -std=c++17 -O1 -g -fno-omit-frame-pointer
            -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
            "$<TARGET_PROPERTY:${_toml},INTERFACE_COMPILE_OPTIONS>"
            ${_fuzz_includes}
            -I${PROJECT_SOURCE_DIR}/engine -I${PROJECT_SOURCE_DIR}/engine/src ${_fuzz_sources}
            ${_toml_link} $<TARGET_FILE:muparser::muparser> -o ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_scene
    DEPENDS ${_fuzz_sources} ${PROJECT_SOURCE_DIR}/engine/tsph/scene.hpp
            ${PROJECT_SOURCE_DIR}/engine/tsph/formula.hpp
            ${PROJECT_SOURCE_DIR}/engine/tsph/effects.hpp
            ${PROJECT_SOURCE_DIR}/engine/src/scene/reader.hpp
            ${PROJECT_SOURCE_DIR}/engine/src/scene/sections.hpp
    COMMENT "Building the libFuzzer target fuzz_scene with ${TSPH_FUZZ_CXX}"
    COMMAND_EXPAND_LISTS VERBATIM)
  add_custom_target(fuzz_scene ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_scene)
  add_test(NAME fuzz.scene COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh ${TSPH_FUZZ_SECONDS})
  set_tests_properties(fuzz.scene PROPERTIES
    ENVIRONMENT "FUZZ_SCENE=${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_scene;FUZZ_WORK=${CMAKE_CURRENT_BINARY_DIR}/fuzz/work"
    TIMEOUT 600)
  # The checkpoint reader: host-only sources and zlib (the CRC-32).
  set(_fuzz_ckpt_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_checkpoint.cpp
                         ${PROJECT_SOURCE_DIR}/engine/src/checkpoint.cpp
                         ${PROJECT_SOURCE_DIR}/engine/src/output.cpp)
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_checkpoint
    COMMAND ${TSPH_FUZZ_CXX} -std=c++17 -O1 -g -fno-omit-frame-pointer
            -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
            -I${PROJECT_SOURCE_DIR}/engine ${_fuzz_ckpt_sources} -lz
            -o ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_checkpoint
    DEPENDS ${_fuzz_ckpt_sources} ${PROJECT_SOURCE_DIR}/engine/tsph/checkpoint.hpp
    COMMENT "Building the libFuzzer target fuzz_checkpoint with ${TSPH_FUZZ_CXX}"
    COMMAND_EXPAND_LISTS VERBATIM)
  add_custom_target(fuzz_checkpoint ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_checkpoint)
  add_test(NAME fuzz.checkpoint
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_checkpoint.sh ${TSPH_FUZZ_SECONDS})
  set_tests_properties(fuzz.checkpoint PROPERTIES
    ENVIRONMENT "FUZZ_CHECKPOINT=${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_checkpoint;FUZZ_WORK=${CMAKE_CURRENT_BINARY_DIR}/fuzz/work_checkpoint;TSPH_ENGINE=$<TARGET_FILE:tsph_cli>;OMP_PROC_BIND=false"
    TIMEOUT 600)
else()
  foreach(_t scene checkpoint)
    add_test(NAME fuzz.${_t}
             COMMAND sh -c "echo 'fuzz.${_t} skipped: no clang++ that links -fsanitize=fuzzer (install clang and libclang-rt-dev: cmake/setup-deps.sh)'; exit 77")
    set_tests_properties(fuzz.${_t} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()

# ---- tensile ----
# Tensile-instability baselines and the spinning disk (docs/results/stability/tensile.md): one run each
# (the cases are small end-to-end runs, not per-backend unit tests). The disk's revolution is
# 42 000 steps of 347 particles: one thread, since two only wait for each other at that size.
foreach(t tensile disk)
  add_executable(unit_${t} test_main.cpp test_${t}.cpp)
  target_link_libraries(unit_${t} PRIVATE tsph::engine tsph_study GTest::gtest)
  target_compile_definitions(unit_${t} PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
add_test(NAME unit_tensile COMMAND unit_tensile --kokkos-threads=2)
add_test(NAME unit_disk COMMAND unit_disk --kokkos-threads=1)
set_tests_properties(unit_tensile unit_disk PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")

# ---- cantilever ----
# End-to-end suites run once, on 1 thread (as unit_stability), with Eigen and the source and
# build directories: tests/test_NAME.cpp as unit_NAME.
function(tsph_single_run_test name)
  add_executable(unit_${name} test_main.cpp test_${name}.cpp)
  target_include_directories(unit_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(unit_${name} PRIVATE tsph::engine tsph_study GTest::gtest Eigen3::Eigen)
  target_compile_definitions(unit_${name} PRIVATE TSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  TSPH_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  add_test(NAME unit_${name} COMMAND unit_${name} --kokkos-threads=1)
  set_tests_properties(unit_${name} PROPERTIES ENVIRONMENT "OMP_PROC_BIND=false")
endfunction()
# The cantilever (cases/stability/cantilever.toml, docs/results/stability/cantilever.md): end-to-end runs
# of 205 to 2737 particles, against a Timoshenko beam.
tsph_single_run_test(cantilever)
# Linear stability by eigenvalues (bench/study/step_matrix.hpp, docs/results/stability/step_matrix.md):
# dense step matrices of up to 3645 states and their eigenvalues, one long run.
tsph_single_run_test(step_matrix)
# The damping effect against the damped mode of the vibrating bar, and its energy balance in 2D.
tsph_single_run_test(damping)
# The wall boundary kind (velocity = { normal = v }) on a disk: uniform dilatation, a wall at rest.
tsph_single_run_test(wall)
# Force loads (force_n_per_m): against the stresses they spread to on an inclined edge; a hole's
# rim length.
tsph_single_run_test(force)

# ---- docs ----
# docs/scenes.md against the scene parser (tests/scene_keys.py): every key the parser accepts is
# documented there, every documented key and every ```toml example is accepted by `check`.
add_test(NAME docs.scene_keys
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scene_keys.py $<TARGET_FILE:tsph_cli>
                 ${PROJECT_SOURCE_DIR}/docs/scenes.md)
set_tests_properties(docs.scene_keys PROPERTIES LABELS docs TIMEOUT 120
                                                ENVIRONMENT "OMP_PROC_BIND=false")

# ---- output fields ----
# Particle ids across memory orders, energy.csv's momenta on a free spinning disk, the default
# snapshot cadence (tests/test_output_fields.cpp).
tsph_single_run_test(output_fields)

# ---- formulas ----
# Scene formulas (tsph/formula.hpp): the product-of-sines standing wave against the sum of its
# two single-sine scenes, boundary formulas against the built-in forms they spell.
tsph_single_run_test(formula)

# ---- install ----
# `cmake --install` into a fresh prefix, then a small project built against it with
# find_package(tsph) runs a scene (tests/install_consumer).
add_test(NAME install.find_package
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_test)
set_tests_properties(install.find_package PROPERTIES LABELS install TIMEOUT 600
                                                     ENVIRONMENT "OMP_PROC_BIND=false")
