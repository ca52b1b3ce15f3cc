#pragma once
// The treatments a scene may add to the method, each planned once and applied after step 2:
// the crack-tip filter ([tip_filter], tip_filter.hpp) and position relaxation
// (time.position_relaxation, position_relaxation.hpp). Nothing runs without them.
#include <stdexcept>
#include <string>

#include "tsph/solver/state.hpp"

namespace tsph {

/// The scene's tip filter: targets, weights and the components it must leave alone, from the
/// reference positions and the boundary prescriptions.
template <class State>
void plan_tip_filter(State& st, const Scene& scene, const InitialState& init) {
  constexpr int Dim = State::Dim;
  const TipFilterOptions& o = scene.tip_filter;
  if (!o.enabled || Dim != 2) return;
  const auto& combos = st.boundary.combinations();
  const auto keep_bits = [&](int i) {
    const int c = init.combination[std::size_t(i)];
    int bits = 0;
    if (c < 0) return bits;
    for (int q = 0; q < COMPONENTS; ++q) {
      if (!ComponentField<Dim>::in_dim(q) || !(combos[std::size_t(c)].mask & (1 << q))) continue;
      const int f = ComponentField<Dim>::index(q);
      bits |= 1 << (ComponentField<Dim>::is_velocity(q) ? f : Dim + f);
    }
    return bits;
  };
  using Filter = decltype(st.tip_filter);
  st.tip_filter =
      Filter::plan(o.tips, scene.tip_filter_radius(), o.strength, o.every, o.velocity, o.stress,
                   o.stress_increment, init.x, init.y, st.virt.size(), keep_bits);
  if (o.order > 2 && State::Effects::moving_particles)
    throw std::invalid_argument(
        "tip_filter.order = " + std::to_string(o.order) +
        ": orders above 2 need fixed particles (the halo of D's powers is planned once from "
        "the pairs and cells); drop the moving-particles effect or use order = 2");
  const auto off =
      Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), st.to_real.list.offsets);
  const auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), st.to_real.list.indices);
  const auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), st.cells);
  st.tip_filter.plan_order(o.order / 2, off, nb, hc, st.real.size());
}

/// One application of the tip filter every tip_filter.every steps; nothing without one.
template <class State>
void filter_tip(State& st) {
  using Scalar = typename State::Scalar;
  using Mem = typename State::Mem;
  if (!st.tip_filter.enabled() || (st.step + 1) % st.tip_filter.every != 0) return;
  if (st.tip_filter.cell_mean.extent(0) != st.virt.size())  // re-triangulated
    st.tip_filter.cell_mean = Kokkos::View<Scalar**, Mem>("tsph::tip_filter::cell_mean",
                                                          st.virt.size(), State::Dim + State::NS);
  st.tip_filter.apply(st.exec, st.real.velocities(), st.real.stresses(), st.cells, st.to_real);
}

/// time.position_relaxation = α > 0 (moving particles): one sweep that removes the fraction α
/// of the real particles' non-affine displacement.
template <class State>
void relax_positions(State& st) {
  if (!st.relax.enabled()) return;
  st.relax.apply(st.exec, st.real.positions(), st.disp, st.cells, st.incident_offsets, st.incident,
                 st.real.group(), st.boundary.mask());
}

}  // namespace tsph
