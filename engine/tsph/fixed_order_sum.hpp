#pragma once
// Global sums whose bits do not depend on the thread count or the backend: Kokkos'
// parallel_reduce joins per-thread partial sums in an order that follows the partition, so
// energy.csv differed in its last bits between 1 and 2 threads (the fields did not). Here the
// range is cut into blocks of a fixed size, each block is summed in index order by one thread,
// and the block sums are added in block order on the host.
#include <Kokkos_Core.hpp>

#include <array>

namespace tsph {

template <class ExecSpace>
using SumScratch = Kokkos::View<double**, Kokkos::LayoutRight, typename ExecSpace::memory_space>;

/// Σ_i f(i, acc) over i in [0, n): f adds its terms to acc[0..K). The result is the same bits
/// on every thread count (and Serial, OpenMP or a GPU). `scratch` holds the block sums between
/// calls (grown when too small), so a sum taken every step allocates nothing.
template <int K, class ExecSpace, class F>
std::array<double, K> fixed_order_sum(const char* name, const ExecSpace& exec, std::size_t n,
                                      const F& f, SumScratch<ExecSpace>& scratch) {
  constexpr std::size_t BLOCK = 512;
  const std::size_t blocks = (n + BLOCK - 1) / BLOCK;
  if (scratch.extent(0) < blocks || scratch.extent(1) < std::size_t(K))
    scratch = SumScratch<ExecSpace>(
        Kokkos::view_alloc(Kokkos::WithoutInitializing, "tsph::fixed_order_sum"), blocks, K);
  const auto partial = scratch;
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

/// The same with a scratch of its own (allocated per call).
template <int K, class ExecSpace, class F>
std::array<double, K> fixed_order_sum(const char* name, const ExecSpace& exec, std::size_t n,
                                      const F& f) {
  SumScratch<ExecSpace> scratch;
  return fixed_order_sum<K>(name, exec, n, f, scratch);
}

}  // namespace tsph
