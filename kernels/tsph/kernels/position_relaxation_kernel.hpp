#pragma once
// Position relaxation (time.position_relaxation = α, scene.hpp; not in docs/method.md; the loops
// are in engine/tsph/position_relaxation.hpp): each step, after step 2 has moved the real
// particles, remove the fraction α of their non-affine displacement. For particle i with the
// neighbours j of its cells (an edge shared by two cells counts twice), reference vectors D_ij =
// X_j − X_i (X = x − u, the initial layout) and current ones d_ij = x_j − x_i, the best affine map
// F_i = (Σ d Dᵀ)(Σ D Dᵀ)⁻¹ (least squares, as in D²_min of Falk & Langer 1998). Then
//   x_i ← x_i + α · mean_j [ d_ij − ½ (F_i + F_j) D_ij ],
// one damped Jacobi sweep of the least-squares problem "x_j − x_i = F̄_ij D_ij on every cell
// edge", the gradient of Φ = Σ_i Σ_j |d_ij − F_i D_ij|² (with F_i at its optimum). A field
// that is affine, or quadratic on a point-symmetric neighbourhood, gives zero shift: for
// u = ½ X·H·X the residuals of i and j on their shared edge are equal and cancel. So the
// sweep changes a smooth motion at higher order and removes the particle-scale irregularity
// that the stress never sees (docs/results/stability/disk_rings.md).
#include <Kokkos_Core.hpp>

namespace tsph {

/// F = B A⁻¹ for the Dim × Dim sums A = Σ D Dᵀ, B = Σ d Dᵀ. Returns false (F untouched) where
/// A is singular to within 1e-12 of its scale (the neighbours do not span the space).
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION bool affine_fit(const Scalar (&A)[Dim][Dim], const Scalar (&B)[Dim][Dim],
                                       Scalar (&F)[Dim][Dim]) {
  if constexpr (Dim == 1) {
    if (!(A[0][0] > 0)) return false;
    F[0][0] = B[0][0] / A[0][0];
  } else {
    const Scalar det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    const Scalar scale = A[0][0] + A[1][1];
    if (!(det > Scalar(1e-12) * scale * scale)) return false;
    const Scalar Ai[2][2] = {{A[1][1] / det, -A[0][1] / det}, {-A[1][0] / det, A[0][0] / det}};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) F[a][b] = B[a][0] * Ai[0][b] + B[a][1] * Ai[1][b];
  }
  return true;
}

/// One cell edge's term of the sweep at i: d − ½(F_i + F_j) D for d = x_j − x_i, D = X_j − X_i,
/// half of the residual r_ij = d − F_i D and minus half of r_ji = −d + F_j D. A particle whose
/// fit failed (ok false) contributes no residual.
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION void edge_residual(const Scalar (&d)[Dim], const Scalar (&D)[Dim],
                                          const Scalar (&Fi)[Dim][Dim], bool ok_i,
                                          const Scalar (&Fj)[Dim][Dim], bool ok_j,
                                          Scalar (&out)[Dim]) {
  const Scalar wi = ok_i ? Scalar(0.5) : Scalar(0), wj = ok_j ? Scalar(0.5) : Scalar(0);
  for (int p = 0; p < Dim; ++p) {
    Scalar fd = 0;
    for (int r = 0; r < Dim; ++r) fd += (wi * Fi[p][r] + wj * Fj[p][r]) * D[r];
    out[p] = (wi + wj) * d[p] - fd;
  }
}

}  // namespace tsph
