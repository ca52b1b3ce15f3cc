cmake_minimum_required(VERSION 3.20)
project(tsph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(TSPH_BACKEND "OpenMP" CACHE STRING "Kokkos execution space the engine runs on: Serial, OpenMP or Cuda")
set_property(CACHE TSPH_BACKEND PROPERTY STRINGS Serial OpenMP Cuda)
option(TSPH_NATIVE "Compile for the build machine's instruction set (-march=native)" ON)
option(TSPH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TSPH_FP_CONTRACT "Let the host compiler fuse a*b+c into FMAs (faster, but OpenMP and Serial may then differ in the last bits; for benchmarks only)" OFF)
option(TSPH_BUILD_BENCH "Build the Google Benchmark executables" ON)
option(TSPH_BUILD_PYTHON "Build the Python module (python/; needs pybind11; not with Cuda)" ON)
# Position-independent code everywhere: the Python module, a shared object, links the static
# libraries (and Kokkos, which cmake/setup-deps.sh builds with PIC). The Cuda build has no module.
if(NOT TSPH_BACKEND STREQUAL "Cuda")
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TsphDependencies)
include(GNUInstallDirs)

add_library(tsph_options INTERFACE)
add_library(tsph::options ALIAS tsph_options)
target_compile_options(tsph_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
if(TSPH_NATIVE AND NOT TSPH_BACKEND STREQUAL "Cuda")
  target_compile_options(tsph_options INTERFACE -march=native)
endif()
# No contraction of a*b+c into an FMA: GCC contracts by default (-ffp-contract=fast), and where it
# does depends on how each kernel was inlined, which differs between the Serial loop and the
# OpenMP outlined region. With it off, every host backend and thread count computes the same
# bits (tests: ReferenceVsParallel, LoopStrategies). The kernels are latency- and
# bandwidth-bound (README, Benchmarks): the unfused multiply-adds cost little there.
# TSPH_FP_CONTRACT=ON restores GCC's default, to measure what this costs (README, Benchmarks).
# GCC's straight-line (SLP) vectoriser still fuses a multiply with an alternating add/subtract
# into vfmaddsub under -ffp-contract=off (the stress rotations of edge_frame.hpp, in some
# inlinings only; -mno-fma does not stop it with AVX-512 on), so it is switched off too.
if(NOT TSPH_BACKEND STREQUAL "Cuda" AND NOT TSPH_FP_CONTRACT)
  target_compile_options(tsph_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(tsph_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-fno-tree-slp-vectorize>)
  endif()
endif()

# Study-only code (the classic-SPH and collocated baselines, the step matrix): bench/study/, for
# the studies and the tests that check them; the engine does not include it.
add_library(tsph_study INTERFACE)
target_include_directories(tsph_study INTERFACE ${PROJECT_SOURCE_DIR}/bench)
add_subdirectory(kernels)
add_subdirectory(engine)
include(TsphInstall)
if(TSPH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(python)  # after enable_testing: it registers python.module
if(TSPH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
