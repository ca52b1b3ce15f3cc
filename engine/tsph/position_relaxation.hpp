#pragma once
// Position relaxation (scene key time.position_relaxation = α; not part of docs/method.md): after
// step 2 has moved the real particles, one damped Jacobi sweep removes the fraction α of their
// non-affine displacement over the cells (kernels/tsph/kernels/position_relaxation_kernel.hpp has
// the formula). Why: with moving particles the particles are advanced by a velocity value while the
// stress integrates a velocity gradient; the two differ on the velocity's particle-scale rough
// part, so the arrangement drifts by a little each step that no strain records and no force
// resists (docs/results/stability/disk_rings.md). The sweep leaves an affine motion unchanged (and
// a quadratic one on point-symmetric neighbourhoods), conserves the particles' velocities and
// stresses, and moves x and u together, so the initial layout X = x − u stays as it was.
//
// Gather, not scatter: pass 1 writes each particle's fit, pass 2 reads the fits and positions
// and writes each particle's own shift, pass 3 adds it; the same bits on any number of threads.
#include <Kokkos_Core.hpp>

#include "tsph/kernels/position_relaxation_kernel.hpp"
#include "tsph/scene.hpp"

namespace tsph {

/// Calls visit(j, D, d) for each cell neighbour j of real particle i (the other corners of i's
/// cells, in the order of its cells; an edge of two cells twice), with the vectors from i to j,
/// initial (D, from X = x − u) and current (d). A function, not a lambda: nvcc's extended
/// lambdas may not be generic.
template <int Dim, class Scalar, class Fields, class Cells, class Index, class Visit>
KOKKOS_INLINE_FUNCTION void for_cell_neighbours(const int i, const Fields& x, const Fields& u,
                                                const Cells& cells, const Index& io,
                                                const Index& inc, Visit&& visit) {
  for (int k = io(i); k < io(i + 1); ++k)
    for (int q = 0; q < Dim + 1; ++q) {
      const int j = cells(inc(k), q);
      if (j == i) continue;
      Scalar D[Dim], d[Dim];
      for (int c = 0; c < Dim; ++c) {
        d[c] = x[c](j) - x[c](i);
        D[c] = d[c] - (u[c](j) - u[c](i));
      }
      visit(j, D, d);
    }
}

template <int Dim, class Scalar, class Mem>
struct PositionRelaxation {
  using Field = Kokkos::View<Scalar*, Mem>;
  Scalar alpha = 0;                                 // 0: off (no storage, no work)
  Kokkos::View<Scalar * [Dim * Dim + 1], Mem> fit;  // F_i row by row, then 1 (fit) or 0
  Kokkos::View<Scalar* [Dim], Mem> shift;

  bool enabled() const { return alpha > 0; }

  /// One sweep over the n real particles: positions x and displacements u shift together.
  /// cells: the virtual cells' corners; io, inc: each particle's incident cells (CSR); a
  /// particle whose group (grp, -1: none) prescribes velocity component a (bit
  /// Component::VelocityX + a of mask) does not shift along a.
  template <class ExecSpace>
  void apply(const ExecSpace& exec, const Kokkos::Array<Field, Dim>& x,
             const Kokkos::Array<Field, Dim>& u, const Kokkos::View<int* [3], Mem>& cells,
             const Kokkos::View<int*, Mem>& io, const Kokkos::View<int*, Mem>& inc,
             const Kokkos::View<int*, Mem>& grp, const Kokkos::View<int*, Mem>& mask) {
    const int n = int(x[0].extent(0));
    if (int(fit.extent(0)) != n) {
      fit = Kokkos::View<Scalar * [Dim * Dim + 1], Mem>("tsph::relax::fit", n);
      shift = Kokkos::View<Scalar* [Dim], Mem>("tsph::relax::shift", n);
    }
    const auto f = fit;
    const auto s = shift;
    const Scalar a = alpha;
    Kokkos::parallel_for(
        "tsph::relax::fit", Kokkos::RangePolicy<ExecSpace>(exec, 0, n), KOKKOS_LAMBDA(const int i) {
          Scalar A[Dim][Dim] = {}, B[Dim][Dim] = {}, F[Dim][Dim] = {};
          const auto add = [&](int, const Scalar(&D)[Dim], const Scalar(&d)[Dim]) {
            for (int p = 0; p < Dim; ++p)
              for (int r = 0; r < Dim; ++r) {
                A[p][r] += D[p] * D[r];
                B[p][r] += d[p] * D[r];
              }
          };
          for_cell_neighbours<Dim, Scalar>(i, x, u, cells, io, inc, add);
          const bool ok = affine_fit<Dim, Scalar>(A, B, F);
          for (int p = 0; p < Dim; ++p)
            for (int r = 0; r < Dim; ++r) f(i, p * Dim + r) = F[p][r];
          f(i, Dim * Dim) = ok ? Scalar(1) : Scalar(0);
        });
    Kokkos::parallel_for(
        "tsph::relax::shift", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
        KOKKOS_LAMBDA(const int i) {
          Scalar sum[Dim] = {}, Fi[Dim][Dim];
          for (int p = 0; p < Dim; ++p)
            for (int r = 0; r < Dim; ++r) Fi[p][r] = f(i, p * Dim + r);
          const bool ok_i = f(i, Dim * Dim) > 0;
          int count = 0;
          const auto add = [&](int j, const Scalar(&D)[Dim], const Scalar(&d)[Dim]) {
            Scalar Fj[Dim][Dim], r_ij[Dim];
            for (int p = 0; p < Dim; ++p)
              for (int r = 0; r < Dim; ++r) Fj[p][r] = f(j, p * Dim + r);
            edge_residual<Dim, Scalar>(d, D, Fi, ok_i, Fj, f(j, Dim * Dim) > 0, r_ij);
            for (int p = 0; p < Dim; ++p) sum[p] += r_ij[p];
            ++count;
          };
          for_cell_neighbours<Dim, Scalar>(i, x, u, cells, io, inc, add);
          const int combo = grp(i);
          const int m = combo >= 0 ? mask(combo) : 0;
          for (int p = 0; p < Dim; ++p) {
            const bool held = m & (1 << (int(Component::VelocityX) + p));
            s(i, p) = held || count == 0 ? Scalar(0) : a * sum[p] / Scalar(count);
          }
        });
    Kokkos::parallel_for(
        "tsph::relax::apply", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
        KOKKOS_LAMBDA(const int i) {
          for (int p = 0; p < Dim; ++p) {
            x[p](i) += s(i, p);
            u[p](i) += s(i, p);
          }
        });
  }
};

}  // namespace tsph
