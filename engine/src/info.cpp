#include "tsph/info.hpp"

#include <sstream>

#include "tsph/backend.hpp"

namespace tsph {

std::string build_info() {
  std::ostringstream o;
  o << "tsph " << VERSION << "\n";
  o << "Kokkos " << KOKKOS_VERSION / 10000 << "." << (KOKKOS_VERSION / 100) % 100 << "."
    << KOKKOS_VERSION % 100 << "\n";
  o << "enabled backends:";
#ifdef KOKKOS_ENABLE_SERIAL
  o << " Serial";
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  o << " OpenMP";
#endif
#ifdef KOKKOS_ENABLE_CUDA
  o << " Cuda";
#endif
  o << "\n";
  o << "engine backend: Kokkos::" << DefaultExecSpace::name() << "\n";
  o << "threads: " << DefaultExecSpace::concurrency() << "\n";
  return o.str();
}

}  // namespace tsph
