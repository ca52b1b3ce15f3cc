#pragma once
// Edges whose (n, t) frame turns with the body (scene.hpp TurningFrame; docs/method.md
// §5.2-§5.4 in a rotated frame), the device side: the edge particles, their boundary neighbours,
// the frames of the current step, and per boundary combination its kind and its prescribed
// values. The kinds: a traction edge (traction_normal = "outward": σ_nn, σ_nt), a wall
// (velocity = { normal = v }: v·n, σ_nt) and a force load (force_n_per_m: the traction vector
// F/L, resolved in each particle's frame). BoundaryConditions (boundary_conditions.hpp) fills the
// frames before step 1 and the loads with the other prescribed values (fill_loads), and step 2
// calls half() and full() for a particle of such an edge.
#include <Kokkos_Core.hpp>

#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/kernels/edge_frame.hpp"

namespace tsph {

template <class Scalar, class Mem>
struct CurvedEdges {
  Kokkos::View<int*, Mem> particle, prev, next;  // per edge slot
  Kokkos::View<int*, Mem> slot;                  // per real particle (-1: none); empty: no edge
  // Per edge slot: the outward normal at tⁿ (0, 1), t^{n+½} (2, 3) and t^{n+1} (4, 5), from the
  // neighbours' positions xⁿ + τ vⁿ (τ = 0, Δt/2, Δt; τ = 0 for all three with fixed particles).
  Kokkos::View<Scalar* [6], Mem> frame;
  // Per edge slot: 1 at a corner of the edge (its two facets turn by more than 45°, both on the
  // edge), where a traction edge prescribes (σ_nn, σ_nt) on each facet and so the whole stress
  // (corner_stress); 0 elsewhere. The facets' outward normals, prev → particle (0, 1) and
  // particle → next (2, 3) at tⁿ, then the same at t^{n+½} (4-7) and t^{n+1} (8-11); corners only.
  Kokkos::View<int*, Mem> corner;
  Kokkos::View<Scalar* [12], Mem> facet;
  // Per boundary combination: σ_nn, σ_nt at t^{n+½} (0, 1) and t^{n+1} (2, 3); a wall's v·n at
  // t^{n+½} (4) and t^{n+1} (5); a force load's traction vector (t_x, t_y) in place of σ_nn, σ_nt.
  Kokkos::View<Scalar* [6], Mem> load;
  static constexpr int TRACTION = 0, WALL = 1, FORCE = 2;
  Kokkos::View<int*, Mem> kind;  // per boundary combination

  std::size_t size() const { return particle.extent(0); }

  /// The kind of a combination's turning frame, for `kind`.
  static int kind_of(const TurningFrame& f) { return f.wall ? WALL : f.force ? FORCE : TRACTION; }
  /// Row `c` of the host table `load` (a mirror of `load`) for a combination's turning frame
  /// at t^{n+½} and t^{n+1}.
  template <class HostLoad>
  static void fill_loads(const TurningFrame& f, double t_half, double t_full, const HostLoad& load,
                         std::size_t c) {
    if (f.force) {
      load(c, 0) = Scalar(f.force_n_per_m[0](t_half) * f.per_length);
      load(c, 1) = Scalar(f.force_n_per_m[1](t_half) * f.per_length);
      load(c, 2) = Scalar(f.force_n_per_m[0](t_full) * f.per_length);
      load(c, 3) = Scalar(f.force_n_per_m[1](t_full) * f.per_length);
      load(c, 4) = load(c, 5) = Scalar(0);
      return;
    }
    load(c, 0) = Scalar(f.stress_nn(t_half));
    load(c, 1) = Scalar(f.stress_nt(t_half));
    load(c, 2) = Scalar(f.stress_nn(t_full));
    load(c, 3) = Scalar(f.stress_nt(t_full));
    load(c, 4) = f.wall ? Scalar(f.velocity_n(t_half)) : Scalar(0);
    load(c, 5) = f.wall ? Scalar(f.velocity_n(t_full)) : Scalar(0);
  }

  /// t^{n+½} for a particle of a turning edge of combination `combo`.
  KOKKOS_INLINE_FUNCTION void half(int i, int combo, Scalar (&fv)[2], Scalar (&fs)[3]) const {
    if (kind(combo) == WALL)
      wall_half(i, combo, fv, fs);
    else
      at_half(i, combo, fs);
  }
  /// t^{n+1} for a particle of a turning edge of combination `combo`.
  KOKKOS_INLINE_FUNCTION void full(int i, int combo, const Scalar (&s_old)[3],
                                   const Scalar (&L)[2][2], Scalar nu_bar, Scalar e_bar, Scalar dt,
                                   Scalar (&v)[2], Scalar (&s)[3]) const {
    if (kind(combo) == WALL)
      wall_full(i, combo, v, s);
    else
      at_full(i, combo, s_old, L, nu_bar, e_bar, dt, s);
  }

  /// §5.2 in the edge frame: f_I keeps its σ_tt, σ_nn and σ_nt take the values at t^{n+½}; at a
  /// corner both facets' do (the whole stress).
  KOKKOS_INLINE_FUNCTION void at_half(int i, int combo, Scalar (&fs)[3]) const {
    const int e = slot(i);
    if (corner(e)) {
      corner_stress(facet(e, 4), facet(e, 5), facet(e, 6), facet(e, 7),
                    facet_loads(combo, 0, e, 4).v, fs);
      return;
    }
    const Scalar nx = frame(e, 2), ny = frame(e, 3);
    Scalar snn, snt, stt;
    stress_to_frame(nx, ny, fs, snn, snt, stt);
    frame_load(combo, 0, nx, ny, snn, snt);
    stress_from_frame(nx, ny, snn, snt, stt, fs);
  }

  /// σ_nn, σ_nt on a facet of normal n from row `combo`'s load at `at` (0: t^{n+½}, 2: t^{n+1}):
  /// the prescribed pair, or a force load's traction vector resolved on n.
  KOKKOS_INLINE_FUNCTION void frame_load(int combo, int at, Scalar nx, Scalar ny, Scalar& snn,
                                         Scalar& snt) const {
    if (kind(combo) == FORCE) {
      traction_to_frame(nx, ny, load(combo, at), load(combo, at + 1), snn, snt);
    } else {
      snn = load(combo, at);
      snt = load(combo, at + 1);
    }
  }
  /// Both facets' (σ_nn, σ_nt) at a corner, the facets' normals from column `col` of `facet`.
  struct FacetLoads {
    Scalar v[2][2];
  };
  KOKKOS_INLINE_FUNCTION FacetLoads facet_loads(int combo, int at, int e, int col) const {
    FacetLoads f;
    frame_load(combo, at, facet(e, col), facet(e, col + 1), f.v[0][0], f.v[0][1]);
    frame_load(combo, at, facet(e, col + 2), facet(e, col + 3), f.v[1][0], f.v[1][1]);
    return f;
  }

  /// A wall at t^{n+½}: f_I keeps its σ_nn, σ_tt and v·t; σ_nt and v·n take the values there.
  KOKKOS_INLINE_FUNCTION void wall_half(int i, int combo, Scalar (&fv)[2], Scalar (&fs)[3]) const {
    const int e = slot(i);
    const Scalar nx = frame(e, 2), ny = frame(e, 3);
    Scalar snn, snt, stt;
    stress_to_frame(nx, ny, fs, snn, snt, stt);
    stress_from_frame(nx, ny, snn, load(combo, 1), stt, fs);
    set_normal(nx, ny, load(combo, 4), fv);
  }

  /// A wall at t^{n+1}, in the frame at t^{n+1}: σ_nt and v·n prescribed; σ_nn, σ_tt and v·t
  /// are the step's own (the velocity is held across the edge, so d_nn is not needed).
  KOKKOS_INLINE_FUNCTION void wall_full(int i, int combo, Scalar (&v)[2], Scalar (&s)[3]) const {
    const int e = slot(i);
    const Scalar nx = frame(e, 4), ny = frame(e, 5);
    Scalar snn, snt, stt;
    stress_to_frame(nx, ny, s, snn, snt, stt);
    stress_from_frame(nx, ny, snn, load(combo, 3), stt, s);
    set_normal(nx, ny, load(combo, 5), v);
  }

  /// v ← v + (v_n − v·n) n: the normal component prescribed, the tangential one kept.
  KOKKOS_INLINE_FUNCTION static void set_normal(Scalar nx, Scalar ny, Scalar vn, Scalar (&v)[2]) {
    const Scalar dv = vn - (v[0] * nx + v[1] * ny);
    v[0] += dv * nx;
    v[1] += dv * ny;
  }

  /// §5.4 and §5.3 in the edge frame: σ_tt^{n+1} = σ_tt^n + ν̄(σ_nn^{n+1} − σ_nn^n) + Δt Ē d_tt
  /// (σⁿ resolved in the frame at tⁿ, d_tt in the frame at t^{n+½}), then σ_nn, σ_nt
  /// prescribed at t^{n+1}, and σ^{n+1} assembled in the frame at t^{n+1}.
  KOKKOS_INLINE_FUNCTION void at_full(int i, int combo, const Scalar (&s_old)[3],
                                      const Scalar (&L)[2][2], Scalar nu_bar, Scalar e_bar,
                                      Scalar dt, Scalar (&s)[3]) const {
    const int e = slot(i);
    if (corner(e)) {  // all three components prescribed: no constrained law
      corner_stress(facet(e, 8), facet(e, 9), facet(e, 10), facet(e, 11),
                    facet_loads(combo, 2, e, 8).v, s);
      return;
    }
    Scalar snn_old, snt_old, stt_old;
    stress_to_frame(frame(e, 0), frame(e, 1), s_old, snn_old, snt_old, stt_old);
    Scalar snn, snt;
    frame_load(combo, 2, frame(e, 4), frame(e, 5), snn, snt);
    const Scalar stt = stt_old + nu_bar * (snn - snn_old) +
                       dt * e_bar * tangential_rate(frame(e, 2), frame(e, 3), L);
    stress_from_frame(frame(e, 4), frame(e, 5), snn, snt, stt, s);
  }
};

/// The edge particles of an initial state (InitialState::edge_prev / edge_next), on the device.
template <class Scalar, class Mem>
CurvedEdges<Scalar, Mem> make_curved_edges(const InitialState& init, std::size_t combinations) {
  CurvedEdges<Scalar, Mem> c;
  std::vector<int> ids;
  for (std::size_t i = 0; i < init.edge_prev.size(); ++i)
    if (init.edge_prev[i] >= 0) ids.push_back(int(i));
  const std::size_t m = ids.size();
  c.particle = Kokkos::View<int*, Mem>("tsph::edge::particle", m);
  c.prev = Kokkos::View<int*, Mem>("tsph::edge::prev", m);
  c.next = Kokkos::View<int*, Mem>("tsph::edge::next", m);
  c.slot = Kokkos::View<int*, Mem>("tsph::edge::slot", m > 0 ? init.size() : 0);
  c.frame = Kokkos::View<Scalar* [6], Mem>("tsph::edge::frame", m);
  c.corner = Kokkos::View<int*, Mem>("tsph::edge::corner", m);
  c.facet = Kokkos::View<Scalar* [12], Mem>("tsph::edge::facet", m);
  c.load = Kokkos::View<Scalar* [6], Mem>("tsph::edge::load", combinations);
  c.kind = Kokkos::View<int*, Mem>("tsph::edge::kind", combinations);
  auto hk = Kokkos::create_mirror_view(c.kind);
  for (std::size_t k = 0; k < init.combinations.size(); ++k)
    hk(k) = CurvedEdges<Scalar, Mem>::kind_of(init.combinations[k].turning);
  Kokkos::deep_copy(c.kind, hk);
  auto hp = Kokkos::create_mirror_view(c.particle);
  auto hv = Kokkos::create_mirror_view(c.prev);
  auto hn = Kokkos::create_mirror_view(c.next);
  auto hs = Kokkos::create_mirror_view(c.slot);
  auto hc = Kokkos::create_mirror_view(c.corner);
  Kokkos::deep_copy(hs, -1);
  for (std::size_t e = 0; e < m; ++e) {
    const int i = ids[e], p = init.edge_prev[i], q = init.edge_next[i];
    hp(e) = i;
    hv(e) = p;
    hn(e) = q;
    hs(i) = int(e);
    hc(e) = 0;
    if (p != i && q != i) {  // both neighbours on the edge: how far its facets turn at i
      double ax, ay, bx, by;
      edge_normal(init.x[p], init.y[p], init.x[i], init.y[i], ax, ay);
      edge_normal(init.x[i], init.y[i], init.x[q], init.y[q], bx, by);
      hc(e) = ax * bx + ay * by < InitialState::CORNER_COS ? 1 : 0;
    }
  }
  Kokkos::deep_copy(c.corner, hc);
  Kokkos::deep_copy(c.particle, hp);
  Kokkos::deep_copy(c.prev, hv);
  Kokkos::deep_copy(c.next, hn);
  Kokkos::deep_copy(c.slot, hs);
  return c;
}

}  // namespace tsph
