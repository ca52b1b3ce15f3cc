#pragma once
// The two Taylor steps (method: §4), each one pass over its targets' pairs:
//   step 1  real at tⁿ → virtual at t^{n+½}:  τ = Δt/2 from the interpolated real fields;
//   step 2  virtual at t^{n+½} → real at tⁿ⁺¹: τ = Δt from the real particle's own fields,
//           the boundary conditions (boundary/boundary_conditions.hpp) at t^{n+½} and t^{n+1},
//           then u and (moving particles) x advance.
#include <Kokkos_Core.hpp>

#include "tsph/kernels/capture.hpp"
#include "tsph/kernels/corrected_operators.hpp"
#include "tsph/kernels/taylor_step.hpp"
#include "tsph/solver/weights.hpp"

namespace tsph {

/// One pair's share of a target's sums: the source j's velocity and stress, weighted by the
/// corrected kernel a (values) and gradient g̃ (gradients). Both steps gather this way.
template <int Dim, class Scalar, class Velocities, class Stresses>
KOKKOS_INLINE_FUNCTION void add_fields(PairSums<Dim, Scalar>& s, const Velocities& v,
                                       const Stresses& st, int j, Scalar a,
                                       const Scalar (&g)[Dim]) {
  for (int d = 0; d < Dim; ++d) {
    const Scalar f = v[d](j);
    s.fv[d] += a * f;
    for (int b = 0; b < Dim; ++b) s.gv[d][b] += g[b] * f;
  }
  for (int c = 0; c < voigt_size(Dim); ++c) {
    const Scalar f = st[c](j);
    s.fs[c] += a * f;
    for (int b = 0; b < Dim; ++b) s.gs[c][b] += g[b] * f;
  }
}

template <class State>
void taylor_step1(State& st) {
  using Scalar = typename State::Scalar;
  using Effects = typename State::Effects;
  constexpr int Dim = State::Dim, NS = State::NS, CORNERS = State::CORNERS;
  const auto rv = st.real.velocities();
  const auto rs = st.real.stresses();
  const auto rm = st.real.mass();
  const auto rvol = st.real.volume();
  const auto vv = st.virt.velocities();
  const auto vs = st.virt.stresses();
  const auto bg = st.to_virtual.big_g;
  const auto cells = st.cells;
  const auto law = st.law;
  const bool vertex_values = st.vertex_values;
  const bool tip_faces = st.tip_faces.slot.extent(0) > 0;
  const auto tip_slot = st.tip_faces.slot;
  const auto tip_zero = st.tip_faces.zero;
  const Scalar tau = Scalar(0.5 * st.dt);
  const Scalar damping = Scalar(st.scene.effects.damping_per_s);
  using Sums = PairSums<Dim, Scalar>;
  const auto add = KOKKOS_LAMBDA(Sums & s, const int j, const Scalar a, const Scalar(&g)[Dim]) {
    add_fields(s, rv, rs, j, a, g);
    s.frho += a * rm(j) / rvol(j);
  };
  const auto finish = KOKKOS_LAMBDA(const int k, Sums sums) {
    captures(damping);
    auto& fv = sums.fv;
    auto& fs = sums.fs;
    auto& frho = sums.frho;
    auto& gv = sums.gv;
    auto& gs = sums.gs;
    if (vertex_values) {  // linear-exact value at a cell centroid: the vertex average
      for (int d = 0; d < Dim; ++d) fv[d] = 0;
      for (int c = 0; c < NS; ++c) fs[c] = 0;
      frho = 0;
      // [tip_faces]: behind a crack tip the cell sees the tip's traction as the faces'
      // (zero), not its singular value.
      const int ts = tip_faces ? tip_slot(k) : -1;
      const int tz = ts >= 0 ? tip_zero(k) : 0;
      for (int q = 0; q < CORNERS; ++q) {
        const int j = cells(k, q);
        for (int d = 0; d < Dim; ++d) fv[d] += rv[d](j) / CORNERS;
        for (int c = 0; c < NS; ++c)
          if (q != ts || !((tz >> c) & 1)) fs[c] += rs[c](j) / CORNERS;
        frho += rm(j) / rvol(j) / CORNERS;
      }
    }
    Scalar L[Dim][Dim], gsd[NS][Dim], div[Dim];
    for (int a = 0; a < Dim; ++a)
      for (int b = 0; b < Dim; ++b) L[a][b] = gv[a][b] - fv[a] * bg[b](k);
    for (int c = 0; c < NS; ++c)
      for (int b = 0; b < Dim; ++b) gsd[c][b] = gs[c][b] - fs[c] * bg[b](k);
    stress_divergence<Dim, Scalar>(gsd, div);
    Scalar v[Dim], s[NS];
    for (int d = 0; d < Dim; ++d) v[d] = fv[d];
    for (int c = 0; c < NS; ++c) s[c] = fs[c];
    taylor_update<Dim, Scalar, Effects::jaumann>(law, L, div, 1 / frho, fs, tau, v, s);
    if constexpr (Effects::damping) damp_velocity<Dim, Scalar>(damping, fv, tau, v);
    for (int d = 0; d < Dim; ++d) vv[d](k) = v[d];
    for (int c = 0; c < NS; ++c) vs[c](k) = s[c];
  };
  for_targets(st, "tsph::taylor::step1", st.to_virtual, st.virt.size(), add, finish);
}

template <class State>
void taylor_step2(State& st) {
  using Scalar = typename State::Scalar;
  using Effects = typename State::Effects;
  constexpr int Dim = State::Dim, NS = State::NS;
  const auto rx = st.real.positions();
  const auto rv = st.real.velocities();
  const auto rs = st.real.stresses();
  const auto rm = st.real.mass();
  const auto rvol = st.real.volume();
  const auto grp = st.real.group();
  const auto vv = st.virt.velocities();
  const auto vs = st.virt.stresses();
  const auto bg = st.to_real.big_g;
  const auto bc = st.boundary.device();
  const bool midpoint = st.scene.time.midpoint_geometry;
  const bool field = st.scene.time.field_advection;
  const auto disp = st.disp;
  const auto law = st.law;
  const Scalar nu_bar = st.nu_bar, e_bar = st.e_bar;
  const Scalar dt = Scalar(st.dt);
  const Scalar damping = Scalar(st.scene.effects.damping_per_s);
  using Sums = PairSums<Dim, Scalar>;
  const auto add = KOKKOS_LAMBDA(Sums & s, const int k, const Scalar a, const Scalar(&g)[Dim]) {
    add_fields(s, vv, vs, k, a, g);
  };
  const auto finish = KOKKOS_LAMBDA(const int i, Sums sums) {
    captures(rx, midpoint, dt, field, damping);
    auto& fv = sums.fv;
    auto& fs = sums.fs;
    auto& gv = sums.gv;
    auto& gs = sums.gs;
    const int combo = grp(i);
    bc.at_half(i, combo, fv, fs);
    Scalar L[Dim][Dim], gsd[NS][Dim], div[Dim];
    for (int a = 0; a < Dim; ++a)
      for (int b = 0; b < Dim; ++b) L[a][b] = gv[a][b] - fv[a] * bg[b](i);
    for (int c = 0; c < NS; ++c)
      for (int b = 0; b < Dim; ++b) gsd[c][b] = gs[c][b] - fs[c] * bg[b](i);
    if constexpr (Effects::moving_particles)
      if (midpoint) to_midpoint_geometry<Dim, Scalar>(L, gsd, dt);
    stress_divergence<Dim, Scalar>(gsd, div);
    Scalar v_old[Dim], s_old[NS], v[Dim], s[NS];
    for (int d = 0; d < Dim; ++d) v[d] = v_old[d] = rv[d](i);
    for (int c = 0; c < NS; ++c) s[c] = s_old[c] = rs[c](i);
    taylor_update<Dim, Scalar, Effects::jaumann>(law, L, div, rvol(i) / rm(i), fs, dt, v, s);
    if constexpr (Effects::damping) damp_velocity<Dim, Scalar>(damping, fv, dt, v);
    bc.at_full(i, combo, s_old, L, nu_bar, e_bar, dt, v, s);
    for (int d = 0; d < Dim; ++d) rv[d](i) = v[d];
    for (int c = 0; c < NS; ++c) rs[c](i) = s[c];
    // u and (moving particles) x advance by Δt ½(vⁿ + vⁿ⁺¹), or with time.advection = "field"
    // by Δt f_I (the virtual velocities' value here at t^{n+½}, prescribed components
    // included); fused here, since step 2 reads no real positions.
    for (int d = 0; d < Dim; ++d) {
      const Scalar dx = field ? dt * fv[d] : dt * Scalar(0.5) * (v_old[d] + v[d]);
      disp[d](i) += dx;
      if constexpr (Effects::moving_particles) rx[d](i) += dx;
    }
  };
  for_targets(st, "tsph::taylor::step2", st.to_real, st.real.size(), add, finish);
}

}  // namespace tsph
