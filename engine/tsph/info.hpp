#pragma once
#include <string>

namespace tsph {
/// Engine version, Kokkos version, enabled backends and the thread count a run would use.
/// Kokkos must be initialised.
std::string build_info();
}  // namespace tsph
