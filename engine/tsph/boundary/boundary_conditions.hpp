#pragma once
// Dirichlet conditions on velocity and stress, planned once from the initial state and applied
// inside step 2 (method: §5.2-§5.4):
//   at t^{n+½}  the prescribed components stand for the interpolated values f_I;
//   at t^{n+1}  a traction edge's σ_tt follows the constrained law, then the prescribed
//               components overwrite the updated ones.
// The kinds, each with its own tables: prescribed values per component (any group), traction
// edges along an axis (σ_tt from the constrained law in x, y), and edges that turn with the body
// (turning_edges.hpp, in the edge's own (n, t) frame, with kinds of their own).
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <vector>

#include "tsph/boundary/turning_edges.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/kernels/capture.hpp"
#include "tsph/kernels/voigt.hpp"

namespace tsph {

/// Maps a prescribable Component to the field it sets: velocity axis (>= 0) or stress (Voigt).
template <int Dim>
struct ComponentField {
  static constexpr bool in_dim(int k) {
    return Dim == 2 || k == int(Component::VelocityX) || k == int(Component::StressXX);
  }
  static constexpr bool is_velocity(int k) { return k <= int(Component::VelocityY); }
  static constexpr int index(int k) {
    return k <= int(Component::VelocityY) ? k : k - int(Component::StressXX);
  }
};

/// Prescribed components: per boundary combination a mask and the values at t^{n+½}, t^{n+1}.
template <int Dim, class Scalar, class Mem>
struct PrescribedValues {
  static constexpr int NS = voigt_size(Dim);
  Kokkos::View<int*, Mem> mask;  // bit k: Component k prescribed
  Kokkos::View<Scalar*[COMPONENTS], Mem> half, full;

  /// Sets the prescribed components of (v, s) to the row `values` of combination `combo`.
  template <class Values>
  KOKKOS_INLINE_FUNCTION static void put(const Values& values, int combo, int m, Scalar (&v)[Dim],
                                         Scalar (&s)[NS]) {
    for (int q = 0; q < COMPONENTS; ++q) {
      if (!(m & (1 << q)) || !ComponentField<Dim>::in_dim(q)) continue;
      if (ComponentField<Dim>::is_velocity(q))
        v[ComponentField<Dim>::index(q)] = values(combo, q);
      else
        s[ComponentField<Dim>::index(q)] = values(combo, q);
    }
  }
};

/// Traction edges along an axis: the normal axis per combination (0: x, 1: y; -1: none), and
/// the turning ones (BoundaryCombination::OUTWARD) with their frames.
template <class Scalar, class Mem>
struct TractionEdges {
  Kokkos::View<int*, Mem> axis;
  CurvedEdges<Scalar, Mem> turning;
};

/// What step 2 reads, on the device: views only.
template <int Dim, class Scalar, class Mem>
struct BoundaryApply {
  static constexpr int NS = voigt_size(Dim);
  PrescribedValues<Dim, Scalar, Mem> values;
  TractionEdges<Scalar, Mem> traction;

  /// t^{n+½}: the prescribed values stand for f_I (a turning edge's in its own frame).
  KOKKOS_INLINE_FUNCTION void at_half(int i, int combo, Scalar (&fv)[Dim], Scalar (&fs)[NS]) const {
    if (combo < 0) return;
    PrescribedValues<Dim, Scalar, Mem>::put(values.half, combo, values.mask(combo), fv, fs);
    if constexpr (Dim == 2) {
      if (traction.axis(combo) == BoundaryCombination::OUTWARD)
        traction.turning.half(i, combo, fv, fs);
    }
  }

  /// t^{n+1}: σ_tt of a traction edge by the constrained law (d_nn is not computable there),
  /// then the prescribed components overwrite the updated (v, s).
  KOKKOS_INLINE_FUNCTION void at_full(int i, int combo, const Scalar (&s_old)[NS],
                                      const Scalar (&L)[Dim][Dim], Scalar nu_bar, Scalar e_bar,
                                      Scalar dt, Scalar (&v)[Dim], Scalar (&s)[NS]) const {
    if (combo < 0) return;
    const int m = values.mask(combo);
    if constexpr (Dim == 2) {
      const int axis = traction.axis(combo);
      if (axis == BoundaryCombination::OUTWARD) {
        traction.turning.full(i, combo, s_old, L, nu_bar, e_bar, dt, v, s);
      } else if (axis >= 0) {
        const int nn = axis == 0 ? voigt::XX : voigt::YY;
        const int tt = axis == 0 ? voigt::YY : voigt::XX;
        const int tt_comp = int(Component::StressXX) + tt;
        const int nn_comp = int(Component::StressXX) + nn;
        if (!(m & (1 << tt_comp))) {
          const Scalar snn = (m & (1 << nn_comp)) ? values.full(combo, nn_comp) : s[nn];
          const int t_axis = 1 - axis;
          s[tt] = s_old[tt] + nu_bar * (snn - s_old[nn]) + dt * e_bar * L[t_axis][t_axis];
        }
      }
    }
    PrescribedValues<Dim, Scalar, Mem>::put(values.full, combo, m, v, s);
  }
};

/// The host side: the combinations' time functions, evaluated once per step into the tables.
template <int Dim, class Scalar, class Mem>
class BoundaryConditions {
 public:
  BoundaryConditions() = default;

  /// Tables for the initial state's boundary combinations.
  explicit BoundaryConditions(const InitialState& init) : combos_(init.combinations) {
    const std::size_t ncomb = std::max<std::size_t>(1, combos_.size());
    auto& v = apply_.values;
    v.mask = Kokkos::View<int*, Mem>("tsph::boundary::mask", ncomb);
    apply_.traction.axis = Kokkos::View<int*, Mem>("tsph::boundary::traction_axis", ncomb);
    v.half = Kokkos::View<Scalar* [COMPONENTS], Mem>("tsph::boundary::at_half", ncomb);
    v.full = Kokkos::View<Scalar* [COMPONENTS], Mem>("tsph::boundary::at_full", ncomb);
    half_host_ = Kokkos::create_mirror_view(v.half);
    full_host_ = Kokkos::create_mirror_view(v.full);
    auto hm = Kokkos::create_mirror_view(v.mask);
    auto ht = Kokkos::create_mirror_view(apply_.traction.axis);
    for (std::size_t c = 0; c < combos_.size(); ++c) {
      hm(c) = combos_[c].mask;
      ht(c) = Dim == 2 ? combos_[c].traction_axis : -1;
    }
    Kokkos::deep_copy(v.mask, hm);
    Kokkos::deep_copy(apply_.traction.axis, ht);
    apply_.traction.turning = make_curved_edges<Scalar, Mem>(init, ncomb);
    load_host_ = Kokkos::create_mirror_view(apply_.traction.turning.load);
  }

  const std::vector<BoundaryCombination>& combinations() const { return combos_; }
  const BoundaryApply<Dim, Scalar, Mem>& device() const { return apply_; }
  const Kokkos::View<int*, Mem>& mask() const { return apply_.values.mask; }

  /// Prescribed values at t^{n+½} and t^{n+1} (host-evaluated time functions, tiny tables).
  template <class ExecSpace>
  void update(const ExecSpace& exec, double t_half, double t_full) {
    for (std::size_t c = 0; c < combos_.size(); ++c)
      for (int k = 0; k < COMPONENTS; ++k) {
        const bool on = combos_[c].prescribes(Component(k));
        half_host_(c, k) = on ? Scalar(combos_[c].f[k](t_half)) : Scalar(0);
        full_host_(c, k) = on ? Scalar(combos_[c].f[k](t_full)) : Scalar(0);
      }
    Kokkos::deep_copy(exec, apply_.values.half, half_host_);
    Kokkos::deep_copy(exec, apply_.values.full, full_host_);
    if (apply_.traction.turning.size() == 0) return;
    for (std::size_t c = 0; c < combos_.size(); ++c) {
      if (combos_[c].traction_axis != BoundaryCombination::OUTWARD) {
        for (int k = 0; k < 6; ++k) load_host_(c, k) = Scalar(0);
        continue;
      }
      CurvedEdges<Scalar, Mem>::fill_loads(combos_[c].turning, t_half, t_full, load_host_, c);
    }
    Kokkos::deep_copy(exec, apply_.traction.turning.load, load_host_);
  }

  /// The (n, t) frames of the turning traction edges at tⁿ, t^{n+½}, t^{n+1}, from the boundary
  /// neighbours at xⁿ + τ vⁿ (τ = 0 for all three with fixed particles): the real fields at tⁿ,
  /// before step 2 moves them.
  template <class ExecSpace, class Vectors>
  void update_frames(const ExecSpace& exec, const Vectors& x, const Vectors& v, Scalar half,
                     Scalar full) const {
    if constexpr (Dim == 2) {
      const auto edges = apply_.traction.turning;
      if (edges.size() == 0) return;
      // Copies declared inside the constexpr branch: nvcc's device lambdas may not first-capture
      // a variable from outside it (capture.hpp).
      const auto xs = x, vs = v;
      const Scalar h = half, f = full;
      Kokkos::parallel_for(
          "tsph::boundary::edge_frames", Kokkos::RangePolicy<ExecSpace>(exec, 0, edges.size()),
          KOKKOS_LAMBDA(const int e) {
            const int p = edges.prev(e), q = edges.next(e), i = edges.particle(e);
            const Scalar tau[3] = {Scalar(0), h, f};
            for (int k = 0; k < 3; ++k) {
              const Scalar px = xs[0](p) + tau[k] * vs[0](p), py = xs[1](p) + tau[k] * vs[1](p);
              const Scalar qx = xs[0](q) + tau[k] * vs[0](q), qy = xs[1](q) + tau[k] * vs[1](q);
              Scalar nx, ny;
              edge_normal(px, py, qx, qy, nx, ny);
              edges.frame(e, 2 * k) = nx;
              edges.frame(e, 2 * k + 1) = ny;
              if (edges.corner(e)) {
                const Scalar ix = xs[0](i) + tau[k] * vs[0](i), iy = xs[1](i) + tau[k] * vs[1](i);
                Scalar ax, ay, bx, by;
                edge_normal(px, py, ix, iy, ax, ay);
                edge_normal(ix, iy, qx, qy, bx, by);
                edges.facet(e, 4 * k) = ax;
                edges.facet(e, 4 * k + 1) = ay;
                edges.facet(e, 4 * k + 2) = bx;
                edges.facet(e, 4 * k + 3) = by;
              }
            }
          });
    }
  }

 private:
  std::vector<BoundaryCombination> combos_;
  BoundaryApply<Dim, Scalar, Mem> apply_;
  typename Kokkos::View<Scalar*[COMPONENTS], Mem>::HostMirror half_host_, full_host_;
  typename Kokkos::View<Scalar* [6], Mem>::HostMirror load_host_;
};

}  // namespace tsph
