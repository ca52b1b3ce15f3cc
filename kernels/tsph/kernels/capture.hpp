#pragma once
// nvcc's extended (__host__ __device__) lambdas may not capture a variable for the first time
// inside an `if constexpr` branch ("cannot first-capture variable in constexpr-if context").
// A KOKKOS_LAMBDA whose constexpr branches use captured variables names them first with
// `tsph::captures(a, b, ...)`, which odr-uses them (so [=] captures them) and compiles to nothing.
#include <Kokkos_Macros.hpp>

namespace tsph {

template <class... T>
KOKKOS_FORCEINLINE_FUNCTION void captures(const T&...) {}

}  // namespace tsph
