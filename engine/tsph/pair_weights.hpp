#pragma once
// Per-pair operator weights between a target set and a source set (kernels/corrected_operators):
// the neighbour list, a_J and g̃_J per pair, G per target. Computed once for fixed particles,
// every step for moving ones.
#include <Kokkos_Core.hpp>

#include <climits>
#include <cstdint>

#include "tsph/cell_list.hpp"
#include "tsph/kernels/corrected_operators.hpp"
#include "tsph/kernels/crack_visibility.hpp"
#include "tsph/kernels/cubic_spline.hpp"
#include "tsph/pair_sources.hpp"

namespace tsph {

template <int Dim, class Scalar, class MemorySpace>
struct PairWeights {
  NeighbourList<MemorySpace> list;
  Kokkos::View<Scalar*, MemorySpace> a;                   // per pair: value weight
  Kokkos::Array<Kokkos::View<Scalar*, MemorySpace>, Dim> g;  // per pair: corrected gradient weight
  Kokkos::Array<Kokkos::View<Scalar*, MemorySpace>, Dim> big_g;  // per target: G = Σ g̃

  CachedPairs<Dim, Scalar, MemorySpace> cached() const {
    return {list.offsets, list.indices, a, g};
  }
};

/// How a weight computation went: the first target with a singular correction matrix (or -1),
/// and how many targets fell back from FPM to Shepard.
struct WeightReport {
  int singular_target = -1;
  int singular_neighbours = 0;
  int fpm_fallbacks = 0;
  double worst_conditioning = 1;  // min over targets of det(M)/τ^d (corrected_operators.hpp)
  int worst_target = -1;
};

/// Every pair interacts (no cracks).
struct AllVisible {
  template <class Scalar, int Dim>
  KOKKOS_INLINE_FUNCTION bool operator()(int, int, const Scalar (&)[Dim], const Scalar (&)[Dim]) const {
    return true;
  }
};

/// Pairs blocked by cracks (2D): positions of target t and source s, their face flags.
template <class Scalar, class MemorySpace>
struct CrackVisibility {
  static constexpr int MAX_CRACKS = 8;
  int n = 0;
  CrackSegment<Scalar> crack[MAX_CRACKS];
  Kokkos::View<int*, MemorySpace> tgt_face, tgt_crack, src_face, src_crack;
  KOKKOS_INLINE_FUNCTION bool operator()(int t, int s, const Scalar (&xt)[2],
                                         const Scalar (&xs)[2]) const {
    for (int c = 0; c < n; ++c) {
      const int ft = tgt_crack(t) == c ? tgt_face(t) : 0;
      const int fs = src_crack(s) == c ? src_face(s) : 0;
      if (crack[c].blocks(xt[0], xt[1], ft, xs[0], xs[1], fs)) return false;
    }
    return true;
  }
};

template <int Dim, class Scalar, class ExecSpace, class Visibility = AllVisible>
WeightReport compute_pair_weights(
    const ExecSpace& exec,
    const Kokkos::Array<Kokkos::View<Scalar*, typename ExecSpace::memory_space>, Dim>& tgt,
    std::size_t n_targets,
    const Kokkos::Array<Kokkos::View<Scalar*, typename ExecSpace::memory_space>, Dim>& src,
    const Kokkos::View<Scalar*, typename ExecSpace::memory_space>& src_volume,
    std::size_t n_sources, Scalar radius, ValueRule rule,
    PairWeights<Dim, Scalar, typename ExecSpace::memory_space>& out,
    const Visibility& visible = Visibility()) {
  using Mem = typename ExecSpace::memory_space;
  Kokkos::Profiling::pushRegion("tsph::weights");
  CellList<Dim, Scalar, ExecSpace> cell_list;
  cell_list.build(exec, src, n_sources, radius);
  out.list = cell_list.query(exec, tgt, n_targets);
  const std::size_t pairs = out.list.pairs();
  if (out.a.extent(0) != pairs) {
    out.a = Kokkos::View<Scalar*, Mem>(Kokkos::view_alloc("tsph::weights::a", Kokkos::WithoutInitializing), pairs);
    for (int d = 0; d < Dim; ++d)
      out.g[d] = Kokkos::View<Scalar*, Mem>(Kokkos::view_alloc("tsph::weights::g", Kokkos::WithoutInitializing), pairs);
  }
  if (out.big_g[0].extent(0) != n_targets)
    for (int d = 0; d < Dim; ++d) out.big_g[d] = Kokkos::View<Scalar*, Mem>("tsph::weights::G", n_targets);

  const CubicSpline<Dim, Scalar> kernel(radius);
  const auto off = out.list.offsets;
  const auto idx = out.list.indices;
  const auto wa = out.a;
  const auto wg = out.g;
  const auto bg = out.big_g;
  const auto vol = src_volume;
  Kokkos::View<int, Mem> first_singular("tsph::weights::first_singular");
  Kokkos::View<int, Mem> fallbacks("tsph::weights::fallbacks");
  Kokkos::deep_copy(exec, first_singular, INT_MAX);

  using Worst = Kokkos::MinLoc<Scalar, int, Kokkos::HostSpace>;
  typename Worst::value_type worst;
  Kokkos::parallel_reduce(
      "tsph::weights::compute", Kokkos::RangePolicy<ExecSpace>(exec, 0, n_targets),
      KOKKOS_LAMBDA(const int t, typename Worst::value_type& least) {
        // Pass 1: the moments. Pass 2: the weights. (w, g) are cheap to recompute.
        Scalar xt[Dim];
        for (int d = 0; d < Dim; ++d) xt[d] = tgt[d](t);
        // A pair hidden by a crack gets zero weights: it drops out of every sum.
        auto pair_terms = [&](std::int64_t p, Scalar& w, Scalar (&g)[Dim], Scalar (&r)[Dim]) {
          const int s = idx(p);
          Scalar xs[Dim];
          for (int d = 0; d < Dim; ++d) {
            xs[d] = src[d](s);
            r[d] = xs[d] - xt[d];
          }
          if (!visible(t, s, xt, xs)) {
            w = 0;
            for (int d = 0; d < Dim; ++d) g[d] = r[d] = 0;
            return;
          }
          pair_kernel<Dim, Scalar>(kernel, r, vol(s), w, g);
        };
        Moments<Dim, Scalar> mo;
        for (std::int64_t p = off(t); p < off(t + 1); ++p) {
          Scalar w, g[Dim], r[Dim];
          pair_terms(p, w, g, r);
          mo.add(w, g, r);
        }
        const TargetCorrection<Dim, Scalar> c = make_correction<Dim, Scalar>(mo, rule);
        if (c.conditioning < least.val) {
          least.val = c.conditioning;
          least.loc = t;
        }
        if (c.singular) Kokkos::atomic_fetch_min(&first_singular(), t);
        if (c.fpm_fallback) Kokkos::atomic_increment(&fallbacks());
        for (int d = 0; d < Dim; ++d) bg[d](t) = c.big_g[d];
        for (std::int64_t p = off(t); p < off(t + 1); ++p) {
          Scalar w, g[Dim], r[Dim], gt[Dim];
          pair_terms(p, w, g, r);
          wa(p) = c.value_weight(w, g);
          c.gradient_weight(g, gt);
          for (int d = 0; d < Dim; ++d) wg[d](p) = gt[d];
        }
      },
      Worst(worst));
  WeightReport report;
  report.worst_conditioning = n_targets > 0 ? double(worst.val) : 1.0;
  report.worst_target = n_targets > 0 ? worst.loc : -1;
  int first = 0;
  Kokkos::deep_copy(exec, first, first_singular);
  Kokkos::deep_copy(exec, report.fpm_fallbacks, fallbacks);
  exec.fence();
  if (first != INT_MAX) {
    report.singular_target = first;
    auto o = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(),
                                                 Kokkos::subview(off, Kokkos::make_pair(first, first + 2)));
    report.singular_neighbours = int(o(1) - o(0));
  }
  Kokkos::Profiling::popRegion();
  return report;
}

}  // namespace tsph
