# Finds tsph's dependencies. Kokkos comes from the project's own cache prefix (cmake/setup-deps.sh)
# unless Kokkos_ROOT or CMAKE_PREFIX_PATH already point elsewhere.
if(NOT DEFINED Kokkos_ROOT AND NOT DEFINED ENV{Kokkos_ROOT})
  if(DEFINED ENV{TSPH_CACHE})
    set(_tsph_cache "$ENV{TSPH_CACHE}")
  else()
    set(_tsph_cache "$ENV{HOME}/.cache/tsph")
  endif()
  if(TSPH_BACKEND STREQUAL "Cuda")
    set(Kokkos_ROOT "${_tsph_cache}/kokkos-3.4.1-cuda")
  else()
    set(Kokkos_ROOT "${_tsph_cache}/kokkos-3.4.1-serial-openmp")
  endif()
endif()
if(TSPH_BACKEND STREQUAL "Cuda" AND CMAKE_CXX_COMPILER MATCHES "nvcc_wrapper")
  message(FATAL_ERROR "TSPH_BACKEND=Cuda: leave CMAKE_CXX_COMPILER as the host compiler (g++); "
                      "Kokkos sends only the Kokkos code to its nvcc_wrapper (see below)")
endif()
# With TSPH_BACKEND=Cuda (cmake/setup-cuda.sh, preset `cuda`) CMAKE_CXX_COMPILER stays the host
# compiler. A CUDA-enabled Kokkos install then sets RULE_LAUNCH_COMPILE/LINK globally to its
# bin/kokkos_launch_compiler, which sends a compile or link command to Kokkos' nvcc_wrapper only
# when it carries -DKOKKOS_DEPENDENCE (from linking Kokkos::kokkos) and runs every other command
# unchanged. So the Kokkos targets (engine, CLI, Kokkos tests, benchmarks) are built by nvcc, and
# tsph_host and the host-only tests, which do not link Kokkos, by g++: nvcc never sees CGAL or
# toml++. Serial and OpenMP builds are unaffected (their Kokkos has no launcher).
find_package(Kokkos 3.4 REQUIRED CONFIG)
if(NOT Kokkos_ENABLE_SERIAL)
  message(FATAL_ERROR "tsph needs Kokkos with the Serial backend (the deterministic baseline)")
endif()
if(TSPH_BACKEND STREQUAL "OpenMP" AND NOT Kokkos_ENABLE_OPENMP)
  message(FATAL_ERROR "TSPH_BACKEND=OpenMP but Kokkos at ${Kokkos_DIR} has no OpenMP backend")
endif()
if(TSPH_BACKEND STREQUAL "Cuda" AND NOT Kokkos_ENABLE_CUDA)
  message(FATAL_ERROR "TSPH_BACKEND=Cuda but Kokkos at ${Kokkos_DIR} has no Cuda backend "
                      "(run cmake/setup-cuda.sh)")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL 5 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # the checkpoints' CRC-32
find_package(muparser 2.3 REQUIRED CONFIG)  # scene formulas
if(TSPH_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(TSPH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
