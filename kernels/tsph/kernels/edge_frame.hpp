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

/// Tangential stretching rate d_tt = t·L·t (= t·d·t) from L_ab = ∂v_a/∂x_b.
template <class Scalar>
KOKKOS_INLINE_FUNCTION Scalar tangential_rate(Scalar nx, Scalar ny, const Scalar (&L)[2][2]) {
  return ny * ny * L[0][0] + nx * nx * L[1][1] - nx * ny * (L[0][1] + L[1][0]);
}

}  // namespace tsph
