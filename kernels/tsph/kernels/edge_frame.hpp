#pragma once
// The (n, t) frame of a curved or inclined traction edge (docs/method.md §5.4, "rotate to the (n,
// t) frame on inclined edges"), 2D: n the outward unit normal, t = n turned +90° = (−n_y, n_x), so
// (n, t) is right-handed. Stress in Voigt order (σ_xx, σ_yy, σ_xy).
#include <Kokkos_Core.hpp>

#include "tsph/kernels/voigt.hpp"

namespace tsph {

/// Outward normal at an edge particle from its boundary neighbours p (before it) and q (after
/// it), the body on the left going from p to q: t = (q − p)/|q − p|, n = (t_y, −t_x). On a
/// uniform polygon inscribed in a circle this is the exact radial direction.
template <class Scalar>
KOKKOS_INLINE_FUNCTION void edge_normal(Scalar px, Scalar py, Scalar qx, Scalar qy, Scalar& nx,
                                        Scalar& ny) {
  const Scalar tx = qx - px, ty = qy - py;
  const Scalar len = Kokkos::Experimental::sqrt(tx * tx + ty * ty);
  nx = ty / len;
  ny = -tx / len;
}

/// σ_nn = n·σ·n, σ_nt = n·σ·t, σ_tt = t·σ·t.
template <class Scalar>
KOKKOS_INLINE_FUNCTION void stress_to_frame(Scalar nx, Scalar ny, const Scalar (&s)[3], Scalar& snn,
                                            Scalar& snt, Scalar& stt) {
  const Scalar sxx = s[voigt::XX], syy = s[voigt::YY], sxy = s[voigt::XY];
  snn = nx * nx * sxx + ny * ny * syy + 2 * nx * ny * sxy;
  snt = nx * ny * (syy - sxx) + (nx * nx - ny * ny) * sxy;
  stt = ny * ny * sxx + nx * nx * syy - 2 * nx * ny * sxy;
}

/// σ = σ_nn n⊗n + σ_nt (n⊗t + t⊗n) + σ_tt t⊗t, in x, y.
template <class Scalar>
KOKKOS_INLINE_FUNCTION void stress_from_frame(Scalar nx, Scalar ny, Scalar snn, Scalar snt,
                                              Scalar stt, Scalar (&s)[3]) {
  s[voigt::XX] = snn * nx * nx - 2 * snt * nx * ny + stt * ny * ny;
  s[voigt::YY] = snn * ny * ny + 2 * snt * nx * ny + stt * nx * nx;
  s[voigt::XY] = (snn - stt) * nx * ny + snt * (nx * nx - ny * ny);
}

/// σ_nn and σ_nt of a traction vector (t_x, t_y) held on a facet of outward normal n: σ·n = t
/// gives σ_nn = t·n and σ_nt = t·(−n_y, n_x).
template <class Scalar>
KOKKOS_INLINE_FUNCTION void traction_to_frame(Scalar nx, Scalar ny, Scalar tx, Scalar ty,
                                              Scalar& snn, Scalar& snt) {
  snn = tx * nx + ty * ny;
  snt = ty * nx - tx * ny;
}

/// The stress at a corner of a traction edge, where its two facets, of outward normals a and b,
/// turn by a finite angle: facet f carries (σ_nn, σ_nt) = load[f], four conditions on the three
/// components, solved in the least-squares sense (exact when they agree: traction-free faces
/// give σ = 0, σ_nn = q and σ_nt = 0 on both give σ = q I, one traction vector t on both gives
/// the σ with σ·a = σ·b = t).
template <class Scalar>
KOKKOS_INLINE_FUNCTION void corner_stress(Scalar ax, Scalar ay, Scalar bx, Scalar by,
                                          const Scalar (&load)[2][2], Scalar (&s)[3]) {
  Scalar m[3][3] = {}, r[3] = {};
  const Scalar n[2][2] = {{ax, ay}, {bx, by}};
  for (int f = 0; f < 2; ++f) {
    const Scalar nx = n[f][0], ny = n[f][1];
    // σ_nn and σ_nt as rows over (σ_xx, σ_yy, σ_xy), as stress_to_frame computes them.
    const Scalar row[2][3] = {{nx * nx, ny * ny, 2 * nx * ny},
                              {-nx * ny, nx * ny, nx * nx - ny * ny}};
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < 3; ++i) {
        r[i] += row[k][i] * load[f][k];
        for (int j = 0; j < 3; ++j) m[i][j] += row[k][i] * row[k][j];
      }
  }
  const Scalar c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
  const Scalar c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
  const Scalar c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
  const Scalar det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
  const Scalar c11 = m[0][0] * m[2][2] - m[0][2] * m[2][0];
  const Scalar c12 = m[0][1] * m[2][0] - m[0][0] * m[2][1];
  const Scalar c22 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
  // m is symmetric: its cofactor matrix too.
  s[voigt::XX] = (c00 * r[0] + c01 * r[1] + c02 * r[2]) / det;
  s[voigt::YY] = (c01 * r[0] + c11 * r[1] + c12 * r[2]) / det;
  s[voigt::XY] = (c02 * r[0] + c12 * r[1] + c22 * r[2]) / det;
}

/// The same (σ_nn, σ_nt) on both facets.
template <class Scalar>
KOKKOS_INLINE_FUNCTION void corner_stress(Scalar ax, Scalar ay, Scalar bx, Scalar by, Scalar snn,
                                          Scalar snt, Scalar (&s)[3]) {
  const Scalar load[2][2] = {{snn, snt}, {snn, snt}};
  corner_stress(ax, ay, bx, by, load, s);
}

/// Tangential stretching rate d_tt = t·L·t (= t·d·t) from L_ab = ∂v_a/∂x_b.
template <class Scalar>
KOKKOS_INLINE_FUNCTION Scalar tangential_rate(Scalar nx, Scalar ny, const Scalar (&L)[2][2]) {
  return ny * ny * L[0][0] + nx * nx * L[1][1] - nx * ny * (L[0][1] + L[1][0]);
}

}  // namespace tsph
