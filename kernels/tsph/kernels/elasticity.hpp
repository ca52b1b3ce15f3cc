#pragma once
// Linear hypoelastic law with the Jaumann rate (docs/method.md §1): ∂σ/∂t = De:d − S, S = σω − ωσ.
// Stress and rate of deformation in Voigt order: σ = (σ11, σ22, σ12), d = (d11, d22, 2 d12).
#include <Kokkos_Core.hpp>

#include "tsph/kernels/voigt.hpp"

namespace tsph {

template <int Dim, class Scalar>
struct Elasticity {
  static_assert(Dim == 1 || Dim == 2, "Elasticity: 1D and 2D only");
  static constexpr int NS = voigt_size(Dim);
  // 1D: c11 = E. 2D: [[c11, c12, 0], [c12, c11, 0], [0, 0, c33]] (plane stress or strain).
  Scalar c11 = 0, c12 = 0, c33 = 0;
  // Compliance De⁻¹ entries (for the strain energy): [[s11, s12, 0], [s12, s11, 0], [0, 0, s33]].
  Scalar s11 = 0, s12 = 0, s33 = 0;

  static Elasticity bar(Scalar E) {
    Elasticity e;
    e.c11 = E;
    e.s11 = 1 / E;
    return e;
  }
  static Elasticity plane_stress(Scalar E, Scalar nu) {
    Elasticity e;
    const Scalar f = E / (1 - nu * nu);
    e.c11 = f;
    e.c12 = f * nu;
    e.c33 = f * (1 - nu) / 2;
    e.invert();
    return e;
  }
  static Elasticity plane_strain(Scalar E, Scalar nu) {
    Elasticity e;
    const Scalar f = E / ((1 + nu) * (1 - 2 * nu));
    e.c11 = f * (1 - nu);
    e.c12 = f * nu;
    e.c33 = f * (1 - 2 * nu) / 2;
    e.invert();
    return e;
  }

  /// De : d (d in Voigt order with engineering shear 2 d12).
  KOKKOS_INLINE_FUNCTION void stress_rate(const Scalar (&d)[NS], Scalar (&out)[NS]) const {
    if constexpr (Dim == 1) {
      out[0] = c11 * d[0];
    } else {
      out[0] = c11 * d[0] + c12 * d[1];
      out[1] = c12 * d[0] + c11 * d[1];
      out[2] = c33 * d[2];
    }
  }

  /// ½ σ·De⁻¹σ per unit volume.
  KOKKOS_INLINE_FUNCTION Scalar energy_density(const Scalar (&s)[NS]) const {
    if constexpr (Dim == 1) {
      return Scalar(0.5) * s11 * s[0] * s[0];
    } else {
      return Scalar(0.5) *
             (s11 * (s[0] * s[0] + s[1] * s[1]) + 2 * s12 * s[0] * s[1] + s33 * s[2] * s[2]);
    }
  }

 private:
  void invert() {
    const Scalar det = c11 * c11 - c12 * c12;
    s11 = c11 / det;
    s12 = -c12 / det;
    s33 = 1 / c33;
  }
};

/// Jaumann term S = σω − ωσ in 2D, Voigt order; w = ω12 = ½(∂v1/∂x2 − ∂v2/∂x1) (docs/method.md §1).
template <class Scalar>
KOKKOS_INLINE_FUNCTION void jaumann_term(const Scalar (&s)[3], Scalar w, Scalar (&S)[3]) {
  S[voigt::XX] = -2 * s[voigt::XY] * w;
  S[voigt::YY] = 2 * s[voigt::XY] * w;
  S[voigt::XY] = w * (s[voigt::XX] - s[voigt::YY]);
}

}  // namespace tsph
