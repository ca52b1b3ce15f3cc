#pragma once
// The Taylor update shared by both steps (docs/method.md §4):
//   v ← v + τ (∇·σ)/ρ,   σ ← σ + τ (De:d − S),   S = σ_mid ω − ω σ_mid (Jaumann only),
// with τ = Δt/2 in step 1 (base values: the interpolated real fields) and τ = Δt in step 2
// (base values: the real particle's own fields at tⁿ).
#include <Kokkos_Core.hpp>

#include "tsph/kernels/elasticity.hpp"
#include "tsph/kernels/voigt.hpp"

namespace tsph {

/// Rate of deformation in Voigt order (d11, d22, 2 d12) from L_ab = ∂v_a/∂x_b.
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION void rate_of_deformation(const Scalar (&L)[Dim][Dim],
                                                Scalar (&d)[voigt_size(Dim)]) {
  if constexpr (Dim == 1) {
    d[0] = L[0][0];
  } else {
    d[voigt::XX] = L[0][0];
    d[voigt::YY] = L[1][1];
    d[voigt::XY] = L[0][1] + L[1][0];
  }
}

/// Divergence (∇·σ)_a = Σ_b ∂σ_ab/∂x_b from the stress gradient gs[c][b] = ∂σ_c/∂x_b (Voigt c).
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION void stress_divergence(const Scalar (&gs)[voigt_size(Dim)][Dim],
                                              Scalar (&div)[Dim]) {
  for (int a = 0; a < Dim; ++a) {
    div[a] = 0;
    for (int b = 0; b < Dim; ++b) div[a] += gs[voigt_index<Dim>(a, b)][b];
  }
}

/// Step 2's gradients pulled from the positions at tⁿ (where its weights were computed) to those
/// at t^{n+½}: ∂f/∂x^{n+½} = ∂f/∂xⁿ · F⁻¹, F = I + ½Δt L (time.step2_geometry = "midpoint",
/// scene.hpp). Applied to the velocity gradient L and the stress gradient gs[c][b] = ∂σ_c/∂x_b.
/// Without it a rigid rotation Ω paired with the lagging geometry reads as a uniform
/// contraction d = −½Ω²Δt I, and a spinning body drifts outward by πΩΔt of its radius per
/// revolution (docs/results/stability/tensile.md).
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION void to_midpoint_geometry(Scalar (&L)[Dim][Dim],
                                                 Scalar (&gs)[voigt_size(Dim)][Dim], Scalar dt) {
  constexpr int NS = voigt_size(Dim);
  Scalar F[Dim][Dim], Fi[Dim][Dim];
  for (int a = 0; a < Dim; ++a)
    for (int b = 0; b < Dim; ++b) F[a][b] = Scalar(a == b) + Scalar(0.5) * dt * L[a][b];
  if constexpr (Dim == 1) {
    Fi[0][0] = 1 / F[0][0];
  } else {
    const Scalar det = F[0][0] * F[1][1] - F[0][1] * F[1][0];
    Fi[0][0] = F[1][1] / det;
    Fi[0][1] = -F[0][1] / det;
    Fi[1][0] = -F[1][0] / det;
    Fi[1][1] = F[0][0] / det;
  }
  auto pull = [&](Scalar(&row)[Dim]) {
    Scalar out[Dim];
    for (int b = 0; b < Dim; ++b) {
      out[b] = 0;
      for (int k = 0; k < Dim; ++k) out[b] += row[k] * Fi[k][b];
    }
    for (int b = 0; b < Dim; ++b) row[b] = out[b];
  };
  for (int a = 0; a < Dim; ++a) pull(L[a]);
  for (int c = 0; c < NS; ++c) pull(gs[c]);
}

/// Mass-proportional viscous damping (effect "damping"): the body force −ρ c v, evaluated at the
/// step's midpoint values v_mid like the other rates, v ← v − τ c v_mid.
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION void damp_velocity(Scalar c, const Scalar (&v_mid)[Dim], Scalar tau,
                                          Scalar (&v)[Dim]) {
  for (int a = 0; a < Dim; ++a) v[a] -= tau * c * v_mid[a];
}

template <int Dim, class Scalar, bool Jaumann>
KOKKOS_INLINE_FUNCTION void taylor_update(const Elasticity<Dim, Scalar>& law,
                                          const Scalar (&L)[Dim][Dim], const Scalar (&div)[Dim],
                                          Scalar inv_rho, const Scalar (&s_mid)[voigt_size(Dim)],
                                          Scalar tau, Scalar (&v)[Dim],
                                          Scalar (&s)[voigt_size(Dim)]) {
  constexpr int NS = voigt_size(Dim);
  for (int a = 0; a < Dim; ++a) v[a] += tau * div[a] * inv_rho;
  Scalar d[NS], rate[NS];
  rate_of_deformation<Dim, Scalar>(L, d);
  law.stress_rate(d, rate);
  if constexpr (Jaumann && Dim == 2) {
    Scalar S[3];
    jaumann_term<Scalar>(s_mid, Scalar(0.5) * (L[0][1] - L[1][0]), S);
    for (int c = 0; c < NS; ++c) rate[c] -= S[c];
  }
  for (int c = 0; c < NS; ++c) s[c] += tau * rate[c];
}

}  // namespace tsph
