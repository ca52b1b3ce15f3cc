#pragma once
// Where a step kernel gets its pairs and their weights (a_J, g̃_J of corrected_operators.hpp):
// stored per pair once per geometry (compute_pair_weights) and streamed every step, (1 + d)
// scalars and a 4-byte index per pair. Recomputing them from the positions every step (with a
// kept pair list or a walk of the cell list) was measured 4–5× slower and is not kept.
// Two loop policies over the targets: RangePolicy (one target per iteration, pairs in a plain
// loop) or TeamPolicy with vector lanes over a target's pairs (ThreadVectorRange; one lane on
// the host backends, a warp on CUDA).
#include <Kokkos_Core.hpp>

#include <cstdint>

#include "tsph/kernels/corrected_operators.hpp"
#include "tsph/kernels/cubic_spline.hpp"
#include "tsph/kernels/voigt.hpp"

namespace tsph {

enum class LoopPolicy { Range, Team };

/// How the Solver runs its step kernels (make_state; bench_step).
struct LoopStrategy {
  LoopPolicy policy = LoopPolicy::Range;
};

inline const char* to_string(LoopPolicy p) { return p == LoopPolicy::Range ? "range" : "team"; }

/// w = W(|r|) Ω and g = ∇_I W Ω of one pair, r = x_J − x_I: the arithmetic of every weight.
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION void pair_kernel(const CubicSpline<Dim, Scalar>& kernel, const Scalar (&r)[Dim],
                                        Scalar volume, Scalar& w, Scalar (&g)[Dim]) {
  Scalar r2 = 0;
  for (int d = 0; d < Dim; ++d) r2 += r[d] * r[d];
  const Scalar dist = Kokkos::Experimental::sqrt(r2);
  w = kernel.value(dist) * volume;
  kernel.gradient(r, dist, g);
  for (int d = 0; d < Dim; ++d) g[d] *= volume;
}

/// The neighbour sums of one target: Σ a f and Σ g̃ f of velocity and stress, Σ a ρ (step 1).
/// A reduction value type for ThreadVectorRange (+= joins, also volatile for CUDA).
template <int Dim, class Scalar>
struct PairSums {
  static constexpr int NS = voigt_size(Dim);
  Scalar fv[Dim], fs[NS], frho;
  Scalar gv[Dim][Dim], gs[NS][Dim];

  KOKKOS_INLINE_FUNCTION PairSums() {
    for (int d = 0; d < Dim; ++d) fv[d] = 0;
    for (int c = 0; c < NS; ++c) fs[c] = 0;
    frho = 0;
    for (int a = 0; a < Dim; ++a)
      for (int b = 0; b < Dim; ++b) gv[a][b] = 0;
    for (int c = 0; c < NS; ++c)
      for (int b = 0; b < Dim; ++b) gs[c][b] = 0;
  }
  /// to += from, field by field: one body for both joins (Kokkos' CUDA reduction needs the
  /// volatile one).
  template <class To, class From>
  KOKKOS_INLINE_FUNCTION static void accumulate(To& to, const From& from) {
    for (int d = 0; d < Dim; ++d) to.fv[d] += from.fv[d];
    for (int c = 0; c < NS; ++c) to.fs[c] += from.fs[c];
    to.frho += from.frho;
    for (int a = 0; a < Dim; ++a)
      for (int b = 0; b < Dim; ++b) to.gv[a][b] += from.gv[a][b];
    for (int c = 0; c < NS; ++c)
      for (int b = 0; b < Dim; ++b) to.gs[c][b] += from.gs[c][b];
  }
  KOKKOS_INLINE_FUNCTION PairSums& operator+=(const PairSums& o) {
    accumulate(*this, o);
    return *this;
  }
  KOKKOS_INLINE_FUNCTION void operator+=(const volatile PairSums& o) volatile { accumulate(*this, o); }
};

/// Stored weights. f(source, a, g̃) for every pair of target t.
template <int Dim, class Scalar, class Mem>
struct CachedPairs {
  Kokkos::View<std::int64_t*, Mem> off;
  Kokkos::View<int*, Mem> idx;
  Kokkos::View<Scalar*, Mem> a;
  Kokkos::Array<Kokkos::View<Scalar*, Mem>, Dim> g;

  KOKKOS_INLINE_FUNCTION std::int64_t begin(int t) const { return off(t); }
  KOKKOS_INLINE_FUNCTION std::int64_t end(int t) const { return off(t + 1); }
  template <class F>
  KOKKOS_INLINE_FUNCTION void pair(std::int64_t p, F&& f) const {
    Scalar gp[Dim];
    for (int b = 0; b < Dim; ++b) gp[b] = g[b](p);
    f(idx(p), a(p), gp);
  }
  template <class F>
  KOKKOS_INLINE_FUNCTION void for_each(int t, F&& f) const {
    for (std::int64_t p = off(t); p < off(t + 1); ++p) pair(p, f);
  }
};

}  // namespace tsph
