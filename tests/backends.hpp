#pragma once
// The Kokkos execution spaces every backend-agnostic test body is instantiated for.
#include <Kokkos_Core.hpp>
#include <gtest/gtest.h>

#include <string>

namespace tsph::testing {

using Backends = ::testing::Types<
#ifdef KOKKOS_ENABLE_OPENMP
    Kokkos::OpenMP,
#endif
    Kokkos::Serial>;

struct BackendName {
  template <class T>
  static std::string GetName(int) {
    return std::string(T::name()) + std::to_string(T::concurrency());
  }
};

}  // namespace tsph::testing
