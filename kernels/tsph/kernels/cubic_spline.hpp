#pragma once
// Cubic spline kernel (paper eq. 16, docs/method.md §2), support radius R = 2h.
#include <Kokkos_Core.hpp>

namespace tsph {

template <int Dim, class Scalar>
struct CubicSpline {
  Scalar h = 1, inv_h = 1, norm = 1;  // norm: 1/h, 15/(7πh²), 3/(2πh³)

  CubicSpline() = default;
  /// Kernel with support radius R (h = R/2).
  KOKKOS_INLINE_FUNCTION explicit CubicSpline(Scalar support_radius)
      : h(support_radius / 2), inv_h(2 / support_radius) {
    const Scalar pi = Scalar(3.14159265358979323846);
    if constexpr (Dim == 1) norm = inv_h;
    if constexpr (Dim == 2) norm = Scalar(15) / (7 * pi) * inv_h * inv_h;
    if constexpr (Dim == 3) norm = Scalar(3) / (2 * pi) * inv_h * inv_h * inv_h;
  }

  KOKKOS_INLINE_FUNCTION Scalar value(Scalar r) const {
    const Scalar q = r * inv_h;
    if (q < 1) return norm * (Scalar(2) / 3 - q * q + Scalar(0.5) * q * q * q);
    if (q < 2) {
      const Scalar s = 2 - q;
      return norm * s * s * s / 6;
    }
    return 0;
  }

  /// dW/dξ (ξ = r/h), times the normalisation.
  KOKKOS_INLINE_FUNCTION Scalar dvalue_dxi(Scalar r) const {
    const Scalar q = r * inv_h;
    if (q < 1) return norm * (-2 * q + Scalar(1.5) * q * q);
    if (q < 2) {
      const Scalar s = 2 - q;
      return -norm * s * s / 2;
    }
    return 0;
  }

  /// ∇_I W_IJ = (x_I − x_J)/(r h) · dW/dξ, written into grad; `dx` = x_J − x_I.
  KOKKOS_INLINE_FUNCTION void gradient(const Scalar (&dx)[Dim], Scalar r,
                                       Scalar (&grad)[Dim]) const {
    if (r <= 0) {
      for (int d = 0; d < Dim; ++d) grad[d] = 0;
      return;
    }
    const Scalar f = -dvalue_dxi(r) * inv_h / r;  // minus: x_I − x_J = −dx
    for (int d = 0; d < Dim; ++d) grad[d] = f * dx[d];
  }
};

}  // namespace tsph
