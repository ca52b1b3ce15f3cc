#pragma once
// Where a step kernel gets its pairs and their weights (a_J, g̃_J of corrected_operators.hpp).
// One kernel body, three ways to feed it — the loop-strategy knobs that bench_step measures
// (README, Benchmarks; the default is the fastest measured there):
//   Cached      a_J and g̃_J stored per pair once per geometry (compute_pair_weights) and
//               streamed every step: (1 + d) scalars + a 4-byte index per pair;
//   Recomputed  the CSR neighbour indices kept, W and ∇W recomputed from the positions every
//               step and corrected with the target's stored M⁻¹, α, β: a 4-byte index and a
//               position gather per pair, about 40 more flops;
//   CellWalk    no pair list at all: every step walks the source cell list (3^d cells, about
//               2.9 candidates per kept pair in 2D) and recomputes as Recomputed.
// All three visit a target's pairs in the same order (the CSR order is the cell-walk order) with
// the same arithmetic (pair_kernel, TargetCorrection), so they give the same sums.
// And two loop policies over the targets: RangePolicy (one target per iteration, pairs in a
// plain loop) or TeamPolicy with vector lanes over a target's pairs (ThreadVectorRange; one lane
// on the host backends, a warp on CUDA).
#include <Kokkos_Core.hpp>

#include <cstdint>

#include "tsph/cell_list.hpp"
#include "tsph/kernels/corrected_operators.hpp"
#include "tsph/kernels/cubic_spline.hpp"
#include "tsph/kernels/voigt.hpp"

namespace tsph {

enum class PairStrategy { Cached, Recomputed, CellWalk };
enum class LoopPolicy { Range, Team };

/// How the Solver runs its step kernels (Solver constructor; bench_step).
struct LoopStrategy {
  PairStrategy pairs = PairStrategy::Cached;
  LoopPolicy policy = LoopPolicy::Range;
};

inline const char* to_string(PairStrategy p) {
  return p == PairStrategy::Cached ? "cached" : p == PairStrategy::Recomputed ? "recomputed" : "cell-walk";
}
inline const char* to_string(LoopPolicy p) { return p == LoopPolicy::Range ? "range" : "team"; }

/// w = W(|r|) Ω and g = ∇_I W Ω of one pair, r = x_J − x_I: the arithmetic every strategy shares.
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
  static constexpr bool has_range = true;
  Kokkos::View<std::int64_t*, Mem> off;
  Kokkos::View<int*, Mem> idx;
  Kokkos::View<Scalar*, Mem> a;
  Kokkos::Array<Kokkos::View<Scalar*, Mem>, Dim> g;

  struct Target {};
  KOKKOS_INLINE_FUNCTION Target target(int) const { return {}; }
  KOKKOS_INLINE_FUNCTION std::int64_t begin(int t) const { return off(t); }
  KOKKOS_INLINE_FUNCTION std::int64_t end(int t) const { return off(t + 1); }
  template <class F>
  KOKKOS_INLINE_FUNCTION void pair(const Target&, std::int64_t p, F&& f) const {
    Scalar gp[Dim];
    for (int b = 0; b < Dim; ++b) gp[b] = g[b](p);
    f(idx(p), a(p), gp);
  }
  template <class F>
  KOKKOS_INLINE_FUNCTION void for_each(int t, F&& f) const {
    for (std::int64_t p = off(t); p < off(t + 1); ++p) pair(Target{}, p, f);
  }
};

/// What Recomputed and CellWalk share: positions, source volumes, the kernel, per-target
/// corrections, and the weights of one pair from its source index.
template <int Dim, class Scalar, class Mem>
struct RecomputeFrom {
  Kokkos::Array<Kokkos::View<Scalar*, Mem>, Dim> tgt, src;
  Kokkos::View<Scalar*, Mem> vol;
  Kokkos::View<TargetCorrection<Dim, Scalar>*, Mem> corr;
  CubicSpline<Dim, Scalar> kernel;

  struct Target {
    Scalar x[Dim];
    TargetCorrection<Dim, Scalar> c;
  };
  KOKKOS_INLINE_FUNCTION Target target(int t) const {
    Target T;
    for (int d = 0; d < Dim; ++d) T.x[d] = tgt[d](t);
    T.c = corr(t);
    return T;
  }
  template <class F>
  KOKKOS_INLINE_FUNCTION void source(const Target& T, int s, F&& f) const {
    Scalar r[Dim], w, g[Dim], gt[Dim];
    for (int d = 0; d < Dim; ++d) r[d] = src[d](s) - T.x[d];
    pair_kernel<Dim, Scalar>(kernel, r, vol(s), w, g);
    const Scalar a = T.c.value_weight(w, g);
    T.c.gradient_weight(g, gt);
    f(s, a, gt);
  }
};

/// CSR indices, weights recomputed.
template <int Dim, class Scalar, class Mem>
struct RecomputedPairs : RecomputeFrom<Dim, Scalar, Mem> {
  using Base = RecomputeFrom<Dim, Scalar, Mem>;
  using Target = typename Base::Target;
  static constexpr bool has_range = true;
  Kokkos::View<std::int64_t*, Mem> off;
  Kokkos::View<int*, Mem> idx;

  KOKKOS_INLINE_FUNCTION std::int64_t begin(int t) const { return off(t); }
  KOKKOS_INLINE_FUNCTION std::int64_t end(int t) const { return off(t + 1); }
  template <class F>
  KOKKOS_INLINE_FUNCTION void pair(const Target& T, std::int64_t p, F&& f) const {
    this->source(T, idx(p), f);
  }
  template <class F>
  KOKKOS_INLINE_FUNCTION void for_each(int t, F&& f) const {
    const Target T = this->target(t);
    for (std::int64_t p = off(t); p < off(t + 1); ++p) this->source(T, idx(p), f);
  }
};

/// No pair list: the source cell list walked every time, weights recomputed.
template <int Dim, class Scalar, class Mem>
struct CellWalkPairs : RecomputeFrom<Dim, Scalar, Mem> {
  using Base = RecomputeFrom<Dim, Scalar, Mem>;
  using Target = typename Base::Target;
  static constexpr bool has_range = false;  // the pairs of a target are not an index range
  CellWalker<Dim, Scalar, Mem> walk;

  template <class F>
  KOKKOS_INLINE_FUNCTION void for_each(int t, F&& f) const {
    const Target T = this->target(t);
    walk.for_each(this->tgt, t, [&](int s) { this->source(T, s, f); });
  }
};

}  // namespace tsph
