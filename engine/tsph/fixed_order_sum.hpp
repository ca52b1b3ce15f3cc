#pragma once
// Global sums whose bits do not depend on the thread count or the backend: Kokkos'
// parallel_reduce joins per-thread partial sums in an order that follows the partition, so
// energy.csv differed in its last bits between 1 and 2 threads (the fields did not). Here the
// range is cut into blocks of a fixed size, each block is summed in index order by one thread,
// and the block sums are added in block order on the host.
#include <Kokkos_Core.hpp>

#include <array>

namespace tsph {

/// Σ_i f(i, acc) over i in [0, n): f adds its terms to acc[0..K). The result is the same bits
/// on every thread count (and Serial, OpenMP or a GPU).
template <int K, class ExecSpace, class F>
std::array<double, K> fixed_order_sum(const char* name, const ExecSpace& exec, std::size_t n,
                                      const F& f) {
  constexpr std::size_t BLOCK = 512;
  const std::size_t blocks = (n + BLOCK - 1) / BLOCK;
  Kokkos::View<double**, Kokkos::LayoutRight, typename ExecSpace::memory_space> partial(
      Kokkos::view_alloc(Kokkos::WithoutInitializing, "tsph::fixed_order_sum"), blocks, K);
  Kokkos::parallel_for(
      name, Kokkos::RangePolicy<ExecSpace>(exec, 0, blocks), KOKKOS_LAMBDA(const std::size_t b) {
        double acc[K];
        for (int k = 0; k < K; ++k) acc[k] = 0;
        const std::size_t end = (b + 1) * BLOCK < n ? (b + 1) * BLOCK : n;
        for (std::size_t i = b * BLOCK; i < end; ++i) f(int(i), acc);
        for (int k = 0; k < K; ++k) partial(b, k) = acc[k];
      });
  const auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), partial);
  std::array<double, K> sum{};
  for (std::size_t b = 0; b < blocks; ++b)
    for (int k = 0; k < K; ++k) sum[k] += h(b, k);
  return sum;
}

}  // namespace tsph
