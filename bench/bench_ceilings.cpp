// The machine's own ceilings, measured by the same suite (Kokkos on tsph::DefaultExecSpace,
// threads from --kokkos-threads=N), for the "fraction of the bounding ceiling" of bench_step:
//
// Triad   STREAM triad a[i] = b[i] + s c[i] in double, 24 bytes counted per element (two loads,
//         one store). On a write-allocate cache the store first reads the line of a[], so the
//         bus moves 32 B per element: GB_per_s_with_write_allocate = 4/3 × GB_per_s. Sizes:
//         2^14 elements (3 × 128 KiB: cache resident, the gathered-neighbour regime) and 2^25
//         (3 × 256 MiB, far beyond any cache: the DRAM ceiling).
// Fma     double-precision FMA throughput: every work item runs LANES independent chains
//         acc[k] = acc[k] · m + c (m, c runtime values, so nothing folds), LANES = 64 doubles =
//         8 AVX-512 registers (or 16 AVX2 ones) of independent FMAs per loop trip, enough to
//         cover the FMA latency (4 cycles) × 2 pipes. GCC vectorises the fixed-size inner loop:
//         objdump -d of bench_ceilings shows the loop as vfmadd…pd on zmm registers (see
//         the README (Benchmarks) for the check). 2 flops counted per FMA.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>

#include "tsph/backend.hpp"

namespace {

using Exec = tsph::DefaultExecSpace;
using Mem = Exec::memory_space;

template <class F>
double timed(F&& f) {
  Kokkos::fence();
  const auto t0 = std::chrono::steady_clock::now();
  f();
  Kokkos::fence();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_Triad(benchmark::State& state) {
  const std::int64_t n = state.range(0);
  // Kokkos initialises the views in parallel: the pages are first touched by the threads
  // that use them.
  Kokkos::View<double*, Mem> a("a", n), b("b", n), c("c", n);
  Kokkos::deep_copy(b, 1.0);
  Kokkos::deep_copy(c, 2.0);
  const double s = 3.0;
  auto triad = [&] {
    Kokkos::parallel_for(
        "bench::triad", Kokkos::RangePolicy<Exec, Kokkos::IndexType<std::int64_t>>(0, n),
        KOKKOS_LAMBDA(const std::int64_t i) { a(i) = b(i) + s * c(i); });
  };
  triad();  // warm
  // Small arrays: many triads per timed iteration so the launch (~µs) does not dominate.
  const int reps = n < (1 << 20) ? 200 : 1;
  double elapsed = 0;
  for (auto _ : state) {
    const double dt = timed([&] {
      for (int r = 0; r < reps; ++r) triad();
    });
    state.SetIterationTime(dt);
    elapsed += dt;
  }
  const double bytes = 24.0 * double(n) * reps * double(state.iterations());
  state.counters["threads"] = double(Exec().concurrency());
  state.counters["bytes"] = 24.0 * double(n);
  state.counters["GB_per_s"] = bytes / elapsed * 1e-9;
  state.counters["GB_per_s_with_write_allocate"] = bytes / elapsed * 1e-9 * 32.0 / 24.0;
}

constexpr int LANES = 64;

// A free function so objdump shows it by name (tsph_fma_chains) and the loop is easy to find.
KOKKOS_INLINE_FUNCTION double tsph_fma_chains(double seed, double m, double c, int trips) {
  double acc[LANES];
  for (int k = 0; k < LANES; ++k) acc[k] = seed + k;
  for (int t = 0; t < trips; ++t)
    for (int k = 0; k < LANES; ++k) acc[k] = acc[k] * m + c;
  double sum = 0;
  for (int k = 0; k < LANES; ++k) sum += acc[k];
  return sum;
}

void BM_Fma(benchmark::State& state) {
  const int items = int(state.range(0));  // work items (many per thread: balance)
  const int trips = 20000;
  Kokkos::View<double*, Mem> out("out", items);
  // m slightly below 1 and c small: the chains converge, nothing overflows or denormalises.
  volatile double mv = 0.999999, cv = 1e-6;
  const double m = mv, c = cv;
  auto kernel = [&] {
    Kokkos::parallel_for(
        "bench::fma", Kokkos::RangePolicy<Exec>(0, items),
        KOKKOS_LAMBDA(const int i) { out(i) = tsph_fma_chains(double(i), m, c, trips); });
  };
  kernel();
  double elapsed = 0;
  for (auto _ : state) {
    const double dt = timed(kernel);
    state.SetIterationTime(dt);
    elapsed += dt;
  }
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  benchmark::DoNotOptimize(h(0));
  const double flops = 2.0 * LANES * double(trips) * items * double(state.iterations());
  state.counters["threads"] = double(Exec().concurrency());
  state.counters["GFLOP_per_s"] = flops / elapsed * 1e-9;
}

}  // namespace

BENCHMARK(BM_Triad)->Arg(1 << 14)->Arg(1 << 25)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK(BM_Fma)->Arg(64)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
