#pragma once
// The per-pair weights of both directions (real → virtual for step 1, virtual → real for
// step 2), with the cracks' visibility criterion (method: §5.7), and the one loop every step
// kernel runs: add(sums, source, a, g̃) over each target's pairs, then finish(target, sums).
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cstdio>
#include <string>

#include "tsph/kernels/crack_visibility.hpp"
#include "tsph/solver/state.hpp"

namespace tsph {

template <class State, class Pairs, class Add, class Finish>
void for_targets_with(const State& s, const char* name, const Pairs& pairs, std::size_t n,
                      const Add& add, const Finish& finish) {
  using Scalar = typename State::Scalar;
  using ExecSpace = typename State::ExecSpace;
  constexpr int Dim = State::Dim;
  using Sums = PairSums<Dim, Scalar>;
  if (s.strategy.policy == LoopPolicy::Team) {
    using Policy = Kokkos::TeamPolicy<ExecSpace>;
    const int lanes = std::min(32, Policy::vector_length_max());
    Kokkos::parallel_for(
        name, Policy(s.exec, int(n), 1, lanes),
        KOKKOS_LAMBDA(const typename Policy::member_type& m) {
          const int t = m.league_rank();
          Sums sums;
          Kokkos::parallel_reduce(
              Kokkos::ThreadVectorRange(m, pairs.begin(t), pairs.end(t)),
              [&](const std::int64_t p, Sums& acc) {
                pairs.pair(p, [&](int j, Scalar a, const Scalar(&g)[Dim]) { add(acc, j, a, g); });
              },
              sums);
          Kokkos::single(Kokkos::PerThread(m), [&]() { finish(t, sums); });
        });
    return;
  }
  Kokkos::parallel_for(
      name, Kokkos::RangePolicy<ExecSpace>(s.exec, 0, n), KOKKOS_LAMBDA(const int t) {
        Sums sums;
        pairs.for_each(t, [&](int j, Scalar a, const Scalar(&g)[Dim]) { add(sums, j, a, g); });
        finish(t, sums);
      });
}

/// Runs add over every pair of every target of `w`, then finish per target, with the state's
/// loop policy.
template <class State, class Weights, class Add, class Finish>
void for_targets(const State& s, const char* name, const Weights& w, std::size_t n, const Add& add,
                 const Finish& finish) {
  for_targets_with(s, name, w.cached(), n, add, finish);
}

inline std::string weights_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

template <class State, class Set>
void check_weights(const State& s, const WeightReport& r, const Set& set, const char* which) {
  if (r.singular_target < 0) return;
  auto h = set.to_host();
  throw GeometryFailure(
      std::string("at step ") + std::to_string(s.step) + ": the correction matrix of " + which +
          " particle " + std::to_string(r.singular_target) + " at " +
          position_text(h, r.singular_target) + " is singular or badly conditioned (" +
          std::to_string(r.singular_neighbours) + " neighbours; the least det(M)/τ^d is " +
          weights_number(r.worst_conditioning) + ", below " + weights_number(CONDITIONING_FLOOR) +
          "): raise kernel.support_ratio or check the particle layout",
      "kernel.support_ratio");
}

template <class State, class VisV, class VisR>
void weights_with(State& s, const VisV& vis_v, const VisR& vis_r) {
  constexpr int Dim = State::Dim;
  using Scalar = typename State::Scalar;
  const auto rv = compute_pair_weights<Dim, Scalar>(
      s.exec, s.virt.positions(), s.virt.size(), s.real.positions(), s.real.volume(), s.real.size(),
      s.radius, s.virtual_rule, s.to_virtual, vis_v);
  check_weights(s, rv, s.virt, "virtual");
  const auto r = compute_pair_weights<Dim, Scalar>(
      s.exec, s.real.positions(), s.real.size(), s.virt.positions(), s.virt.volume(), s.virt.size(),
      s.radius, s.real_rule, s.to_real, vis_r);
  check_weights(s, r, s.real, "real");
  s.fpm_fallbacks = r.fpm_fallbacks;
  s.worst_conditioning =
      std::min({s.worst_conditioning, rv.worst_conditioning, r.worst_conditioning});
}

/// Both directions' weights from the current positions and volumes.
template <class State>
void update_weights(State& s) {
  using Scalar = typename State::Scalar;
  using Mem = typename State::Mem;
  if constexpr (State::Dim == 2) {
    if (!s.scene.cracks.empty()) {
      // Visibility criterion: the same cracks, seen from either set.
      CrackVisibility<Scalar, Mem> to_v, to_r;
      to_v.n = to_r.n = int(s.scene.cracks.size());
      for (int c = 0; c < to_v.n; ++c) {
        const auto& k = s.scene.cracks[c];
        to_v.crack[c] = to_r.crack[c] = CrackSegment<Scalar>{Scalar(k.mouth[0]), Scalar(k.mouth[1]),
                                                             Scalar(k.tip[0]), Scalar(k.tip[1])};
      }
      if (s.virtual_face.extent(0) != s.virt.size()) {
        s.virtual_face = Kokkos::View<int*, Mem>("tsph::virtual::face", s.virt.size());
        s.virtual_crack = Kokkos::View<int*, Mem>("tsph::virtual::crack", s.virt.size());
        Kokkos::deep_copy(s.virtual_crack, -1);
      }
      to_v.tgt_face = to_r.src_face = s.virtual_face;
      to_v.tgt_crack = to_r.src_crack = s.virtual_crack;
      to_v.src_face = to_r.tgt_face = s.real_face;
      to_v.src_crack = to_r.tgt_crack = s.real_crack;
      weights_with(s, to_v, to_r);
      return;
    }
  }
  weights_with(s, AllVisible(), AllVisible());
}

}  // namespace tsph
