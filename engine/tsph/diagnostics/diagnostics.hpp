#pragma once
// What the run reads off the solver's state between steps: energies and the boundaries' power
// (fixed-order sums, the same bits on any thread count), the fields at chosen particles, and the
// guards' worst particles. Reductions only; nothing here changes the state.
#include <Kokkos_Core.hpp>

#include <array>
#include <climits>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "tsph/fixed_order_sum.hpp"
#include "tsph/kernels/capture.hpp"
#include "tsph/solver/state.hpp"
#include "tsph/solver/weights.hpp"

namespace tsph {

/// Kinetic and strain energy of real particle i (per unit area or section).
template <int Dim, class Scalar, class Law, class Vectors, class Stresses, class Field>
KOKKOS_INLINE_FUNCTION void particle_energy(int i, const Vectors& v, const Stresses& s,
                                            const Field& m, const Field& vol, const Law& law,
                                            double& kinetic, double& strain) {
  Scalar v2 = 0, si[voigt_size(Dim)];
  for (int d = 0; d < Dim; ++d) v2 += v[d](i) * v[d](i);
  for (int c = 0; c < voigt_size(Dim); ++c) si[c] = s[c](i);
  kinetic = 0.5 * double(m(i) * v2);
  strain = double(vol(i) * law.energy_density(si));
}

/// Kinetic and strain energy of the real particles (docs/method.md §1), per unit area/section.
template <class State>
std::pair<double, double> energy(const State& st) {
  using Scalar = typename State::Scalar;
  const auto v = st.real.velocities();
  const auto s = st.real.stresses();
  const auto m = st.real.mass();
  const auto vol = st.real.volume();
  const auto law = st.law;
  const auto sum = fixed_order_sum<2>(
      "tsph::diagnostics::energy", st.exec, st.real.size(),
      KOKKOS_LAMBDA(const int i, double* acc) {
        double kinetic, strain;
        particle_energy<State::Dim, Scalar>(i, v, s, m, vol, law, kinetic, strain);
        acc[0] += kinetic;
        acc[1] += strain;
      },
      st.sum_scratch);
  return {sum[0], sum[1]};
}

/// Linear momentum Σ m v and, in 2D, the angular momentum Σ m (x v_y − y v_x) about the origin
/// of the coordinates, per unit thickness (2D) or section (1D): {p_x, p_y, L} (0 where the
/// dimension has none).
template <class State>
std::array<double, 3> momentum(const State& st) {
  const auto x = st.real.positions();
  const auto v = st.real.velocities();
  const auto m = st.real.mass();
  const auto sum = fixed_order_sum<3>(
      "tsph::diagnostics::momentum", st.exec, st.real.size(),
      KOKKOS_LAMBDA(const int i, double* acc) {
        captures(x, v);
        const double mi = double(m(i)), vx = double(v[0](i));
        acc[0] += mi * vx;
        if constexpr (State::Dim == 2) {
          const double vy = double(v[1](i));
          acc[1] += mi * vy;
          acc[2] += mi * (double(x[0](i)) * vy - double(x[1](i)) * vx);
        }
      },
      st.sum_scratch);
  return {sum[0], sum[1], sum[2]};
}

/// Power of the tractions on the body, ∮ (σ n)·v dA per unit thickness (2D) or section (1D):
/// summed over the boundary facets of the cells (the outline and the crack faces), with the
/// real particles' σ and v at the facet's ends (trapezoid rule: exact for linear fields on a
/// straight edge). Its time integral is the work done by the boundaries, which the run's
/// runaway guard bounds the energy with.
/// At a particle of a turning edge the traction is taken along the normal its stress was set in
/// (the edge frame at t^{n+1}, times the facet's length), so that a free edge does no work to
/// round-off: with the facet's own normal, an edge that waves with an odd-even mode of the
/// positions tilts its facets against that frame, and σ_tt times the tilt reads as work (on a
/// cantilever with particles moved by their own velocities it grew exponentially with the mode
/// and hid the energy the mode made from the guard).
template <class State>
double boundary_power(const State& st) {
  const auto v = st.real.velocities();
  const auto s = st.real.stresses();
  const auto x = st.real.positions();
  const auto f = st.facets;
  const auto edges = st.boundary.device().traction.turning;
  const bool turning = edges.slot.extent(0) > 0;
  return fixed_order_sum<1>(
      "tsph::diagnostics::boundary_power", st.exec, f.extent(0),
      KOKKOS_LAMBDA(const int k, double* acc) {
        double& p = acc[0];
        captures(v, s, x, f, edges, turning);
        if constexpr (State::Dim == 1) {
          const int a = f(k, 0), o = f(k, 1);
          const double n = x[0](a) > x[0](o) ? 1.0 : -1.0;
          p += n * double(s[0](a)) * double(v[0](a));
        } else {
          const int a = f(k, 0), b = f(k, 1), c = f(k, 2);
          // n |ab|: ab turned by −90°, flipped if it points at the cell's third corner.
          double nx = double(x[1](b) - x[1](a)), ny = -double(x[0](b) - x[0](a));
          if (nx * double(x[0](c) - x[0](a)) + ny * double(x[1](c) - x[1](a)) > 0) {
            nx = -nx;
            ny = -ny;
          }
          double pk = 0;
          for (int e = 0; e < 2; ++e) {
            const int i = e == 0 ? a : b;
            double mx = nx, my = ny;
            const int slot = turning ? edges.slot(i) : -1;
            if (slot >= 0) {
              const double fx = double(edges.frame(slot, 4)), fy = double(edges.frame(slot, 5));
              if (fx * fx + fy * fy > 0.25) {  // set (frames are zero before the first step)
                const double len = Kokkos::Experimental::sqrt(nx * nx + ny * ny);
                mx = fx * len;
                my = fy * len;
              }
            }
            const double sxx = double(s[0](i)), syy = double(s[1](i)), sxy = double(s[2](i));
            pk += (sxx * mx + sxy * my) * double(v[0](i)) + (sxy * mx + syy * my) * double(v[1](i));
          }
          p += 0.5 * pk;
        }
      },
      st.sum_scratch)[0];
}

/// The real particles on a boundary facet (host), 1 or 0 per particle.
template <class State>
std::vector<char> on_boundary(const State& st) {
  constexpr int Dim = State::Dim;
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), st.facets);
  std::vector<char> on(st.real.size(), 0);
  for (std::size_t f = 0; f < hf.extent(0); ++f)
    for (int k = 0; k < Dim; ++k) on[std::size_t(hf(f, k))] = 1;
  return on;
}

/// Fields of selected real particles (probes, stress-intensity fits), gathered on the device:
/// row k of the result = velocity (Dim), stress (Voigt), displacement (Dim) of particle idx(k).
template <class State>
Kokkos::View<double**, Kokkos::HostSpace> gather(
    const State& st, const Kokkos::View<int*, typename State::Mem>& idx) {
  using Mem = typename State::Mem;
  using ExecSpace = typename State::ExecSpace;
  constexpr int Dim = State::Dim, NS = State::NS, GATHERED = 2 * Dim + NS;
  // LayoutRight on every device, so the host copy has the host's layout (CUDA defaults to Left).
  Kokkos::View<double**, Kokkos::LayoutRight, Mem> out("tsph::gather", idx.extent(0), GATHERED);
  const auto v = st.real.velocities();
  const auto s = st.real.stresses();
  const auto u = st.disp;
  Kokkos::parallel_for(
      "tsph::diagnostics::gather", Kokkos::RangePolicy<ExecSpace>(st.exec, 0, idx.extent(0)),
      KOKKOS_LAMBDA(const int k) {
        const int i = idx(k);
        for (int d = 0; d < Dim; ++d) out(k, d) = double(v[d](i));
        for (int c = 0; c < NS; ++c) out(k, Dim + c) = double(s[c](i));
        for (int d = 0; d < Dim; ++d) out(k, Dim + NS + d) = double(u[d](i));
      });
  return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
}

/// The real particle with the largest energy (kinetic + strain), and that energy.
template <class State>
std::pair<int, double> most_energetic(const State& st) {
  using Scalar = typename State::Scalar;
  using ExecSpace = typename State::ExecSpace;
  const auto v = st.real.velocities();
  const auto s = st.real.stresses();
  const auto m = st.real.mass();
  const auto vol = st.real.volume();
  const auto law = st.law;
  using Loc = Kokkos::MaxLoc<double, int>;
  typename Loc::value_type best;
  Kokkos::parallel_reduce(
      "tsph::guard::most_energetic", Kokkos::RangePolicy<ExecSpace>(st.exec, 0, st.real.size()),
      KOKKOS_LAMBDA(const int i, typename Loc::value_type& b) {
        double kinetic, strain;
        particle_energy<State::Dim, Scalar>(i, v, s, m, vol, law, kinetic, strain);
        const double e = kinetic + strain;
        if (e > b.val || (e == b.val && i < b.loc)) {
          b.val = e;
          b.loc = i;
        }
      },
      Loc(best));
  return {best.loc, best.val};
}

/// The real particle with the largest small-strain component |ε| = |De⁻¹σ| (engineering shear
/// halved; the first of equals) and that strain, for the "needs moving-particles" warning and
/// the strain guard (engine/src/run/strain_guard.hpp).
template <class State>
std::pair<int, double> most_strained(const State& st) {
  using Scalar = typename State::Scalar;
  using ExecSpace = typename State::ExecSpace;
  constexpr int NS = State::NS;
  const auto s = st.real.stresses();
  const auto law = st.law;
  using Loc = Kokkos::MaxLoc<double, int>;
  typename Loc::value_type best;
  Kokkos::parallel_reduce(
      "tsph::diagnostics::max_strain", Kokkos::RangePolicy<ExecSpace>(st.exec, 0, st.real.size()),
      KOKKOS_LAMBDA(const int i, typename Loc::value_type& b) {
        captures(law, s);
        Scalar e[NS];
        if constexpr (State::Dim == 1) {
          e[0] = law.s11 * s[0](i);
        } else {
          e[0] = law.s11 * s[0](i) + law.s12 * s[1](i);
          e[1] = law.s12 * s[0](i) + law.s11 * s[1](i);
          e[2] = Scalar(0.5) * law.s33 * s[2](i);
        }
        for (int c = 0; c < NS; ++c) {
          const double a = e[c] < 0 ? -double(e[c]) : double(e[c]);
          if (a > b.val || (a == b.val && i < b.loc)) {
            b.val = a;
            b.loc = i;
          }
        }
      },
      Loc(best));
  return {best.loc, best.val};
}

template <class State, class Pairs>
double max_rotation_with(const State& st, const Pairs& pairs, bool axis_traction_only) {
  using Scalar = typename State::Scalar;
  using ExecSpace = typename State::ExecSpace;
  constexpr int Dim = State::Dim;
  const auto u = st.disp;
  const auto cells = st.cells;
  const auto bg = st.to_real.big_g;
  const auto grp = st.real.group();
  const auto traction = st.boundary.device().traction.axis;
  double worst = 0;
  Kokkos::parallel_reduce(
      "tsph::diagnostics::max_rotation", Kokkos::RangePolicy<ExecSpace>(st.exec, 0, st.real.size()),
      KOKKOS_LAMBDA(const int i, double& m) {
        if (axis_traction_only) {
          const int c = grp(i);
          const int axis = c >= 0 ? traction(c) : -1;
          if (axis != 0 && axis != 1) return;
        }
        Scalar dux_dy = 0, duy_dx = 0;
        pairs.for_each(i, [&](int k, Scalar, const Scalar(&g)[Dim]) {
          const Scalar ux = (u[0](cells(k, 0)) + u[0](cells(k, 1)) + u[0](cells(k, 2))) / 3;
          const Scalar uy = (u[1](cells(k, 0)) + u[1](cells(k, 1)) + u[1](cells(k, 2))) / 3;
          dux_dy += g[1] * ux;
          duy_dx += g[0] * uy;
        });
        dux_dy -= u[0](i) * bg[1](i);
        duy_dx -= u[1](i) * bg[0](i);
        double a = 0.5 * double(duy_dx - dux_dy);
        a = a < 0 ? -a : a;
        m = a > m ? a : m;
      },
      Kokkos::Max<double>(worst));
  return worst;
}

/// Largest rigid rotation angle |½(∂u_y/∂x − ∂u_x/∂y)| of the accumulated displacement
/// (2D; 0 in 1D), for the "needs jaumann" warning; with axis_traction_only, over the particles
/// of axis-aligned traction edges only (their frame does not turn: the "use outward" warning).
/// Virtual displacements are cell-vertex averages; the gradient uses the step-2 weights.
template <class State>
double max_rotation(const State& st, bool axis_traction_only = false) {
  if constexpr (State::Dim == 1) {
    return 0;
  } else {
    return max_rotation_with(st, st.to_real.cached(), axis_traction_only);
  }
}

/// First real particle with a non-finite velocity, stress or position: throws RunFailure.
template <class State>
void check_finite(const State& st) {
  using ExecSpace = typename State::ExecSpace;
  constexpr int Dim = State::Dim, NS = State::NS;
  const auto v = st.real.velocities();
  const auto s = st.real.stresses();
  const auto x = st.real.positions();
  int bad = INT_MAX;
  Kokkos::parallel_reduce(
      "tsph::guard::finite", Kokkos::RangePolicy<ExecSpace>(st.exec, 0, st.real.size()),
      KOKKOS_LAMBDA(const int i, int& first) {
        bool ok = true;
        for (int d = 0; d < Dim; ++d)
          ok = ok && Kokkos::Experimental::isfinite(v[d](i)) &&
               Kokkos::Experimental::isfinite(x[d](i));
        for (int c = 0; c < NS; ++c) ok = ok && Kokkos::Experimental::isfinite(s[c](i));
        if (!ok && i < first) first = i;
      },
      Kokkos::Min<int>(bad));
  if (bad == INT_MAX) return;
  auto h = st.real.to_host();
  std::string what;
  const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < Dim && what.empty(); ++d)
    if (!std::isfinite(double(h.velocity(d)(bad)))) what = std::string("velocity_") + axis[d];
  for (int c = 0; c < NS && what.empty(); ++c)
    if (!std::isfinite(double(h.stress(c)(bad)))) what = "stress component " + std::to_string(c);
  if (what.empty()) what = "position";
  throw RunFailure("blow-up at step " + std::to_string(st.step) + " (t = " + std::to_string(st.t) +
                   " s): " + what + " of real particle " + std::to_string(bad) + " at " +
                   position_text(h, bad) + " is not finite");
}

}  // namespace tsph
