#pragma once
// Corrected SPH interpolation and gradient (paper eqs. 19-20, docs/method.md §3, docs/numerics.md).
//
// For a target I and its neighbours J (of the other particle set), with w_J = W_IJ Ω_J,
// g_J = ∇_I W_IJ Ω_J and r_J = x_J − x_I, every operator the scheme needs is linear in the
// neighbour values, so it is written as per-pair weights computed once per geometry:
//   value     f_I  = Σ a_J f_J,       a_J = α w_J − β·g_J
//   gradient ∇f_I  = Σ g̃_J f_J − f_I G, g̃_J = M⁻¹ g_J, G = Σ g̃_J, M = Σ g_J ⊗ r_J
// α, β select the value rule: FPM (linear-exact), Shepard (paper), or plain SPH (no correction).
#include <Kokkos_Core.hpp>

namespace tsph {

enum class ValueRule { Fpm, Shepard, Plain };

/// The one-pass sums over a target's neighbours.
template <int Dim, class Scalar>
struct Moments {
  Scalar sw = 0;            // Σ w
  Scalar swr[Dim] = {};     // Σ w r
  Scalar sg[Dim] = {};      // Σ g
  Scalar m[Dim][Dim] = {};  // M_ab = Σ g_a r_b
  int count = 0;

  KOKKOS_INLINE_FUNCTION void add(Scalar w, const Scalar (&g)[Dim], const Scalar (&r)[Dim]) {
    sw += w;
    for (int a = 0; a < Dim; ++a) {
      swr[a] += w * r[a];
      sg[a] += g[a];
      for (int b = 0; b < Dim; ++b) m[a][b] += g[a] * r[b];
    }
    ++count;
  }
};

/// What a target needs to turn (w_J, g_J) into (a_J, g̃_J).
template <int Dim, class Scalar>
struct TargetCorrection {
  Scalar minv[Dim][Dim] = {};  // M⁻¹ (identity without correction)
  Scalar alpha = 0;
  Scalar beta[Dim] = {};
  Scalar big_g[Dim] = {};     // G = M⁻¹ Σ g
  bool singular = false;      // M singular or badly conditioned: the run must stop
  Scalar conditioning = 1;    // det(M)/τ^d (τ = tr(M)/d): 1 when isotropic, → 0 when singular
  bool fpm_fallback = false;  // FPM asked for but ill-conditioned: Shepard used

  KOKKOS_INLINE_FUNCTION Scalar value_weight(Scalar w, const Scalar (&g)[Dim]) const {
    Scalar a = alpha * w;
    for (int d = 0; d < Dim; ++d) a -= beta[d] * g[d];
    return a;
  }
  KOKKOS_INLINE_FUNCTION void gradient_weight(const Scalar (&g)[Dim], Scalar (&gt)[Dim]) const {
    for (int a = 0; a < Dim; ++a) {
      gt[a] = 0;
      for (int b = 0; b < Dim; ++b) gt[a] += minv[a][b] * g[b];
    }
  }
};

/// The least det(M)/τ^d a correction matrix may have (τ = tr(M)/d; 1 when M is isotropic; 0.01
/// is an eigenvalue ratio of about 1/400 in 2D). Chosen from `./tsph study envelope --count 800`
/// run with this floor at 1e-10 (docs/method.md §3.6): of the runs whose least value was below
/// 0.01, 94 % blew up, most within 100 steps (the corrected gradient's weights grow as M⁻¹ and
/// outrun any time step), and the rest lost over 94 % of their energy.
inline constexpr double CONDITIONING_FLOOR = 0.01;

/// d×d inverse with the singularity test of docs/numerics.md: τ = tr(M)/d, singular when
/// τ ≤ 0 or det(M) < CONDITIONING_FLOOR τ^d. `conditioning` = det(M)/τ^d (0 when τ ≤ 0).
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION bool invert_correction(const Scalar (&m)[Dim][Dim], Scalar (&inv)[Dim][Dim],
                                              Scalar& conditioning) {
  Scalar tau = 0;
  for (int d = 0; d < Dim; ++d) tau += m[d][d];
  tau /= Dim;
  conditioning = 0;
  if (!(tau > 0)) return false;
  if constexpr (Dim == 1) {
    conditioning = 1;
    inv[0][0] = 1 / m[0][0];
    return true;
  } else if constexpr (Dim == 2) {
    const Scalar det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    conditioning = det / (tau * tau);
    if (!(conditioning >= Scalar(CONDITIONING_FLOOR))) return false;
    const Scalar id = 1 / det;
    inv[0][0] = m[1][1] * id;
    inv[0][1] = -m[0][1] * id;
    inv[1][0] = -m[1][0] * id;
    inv[1][1] = m[0][0] * id;
    return true;
  } else {
    const Scalar c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    const Scalar c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    const Scalar c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    const Scalar det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    conditioning = det / (tau * tau * tau);
    if (!(conditioning >= Scalar(CONDITIONING_FLOOR))) return false;
    const Scalar id = 1 / det;
    inv[0][0] = c00 * id;
    inv[1][0] = c01 * id;
    inv[2][0] = c02 * id;
    inv[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * id;
    inv[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * id;
    inv[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * id;
    inv[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * id;
    inv[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * id;
    inv[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * id;
    return true;
  }
}

/// Turns a target's moments into its correction (docs/numerics.md).
template <int Dim, class Scalar>
KOKKOS_INLINE_FUNCTION TargetCorrection<Dim, Scalar> make_correction(const Moments<Dim, Scalar>& mo,
                                                                     ValueRule rule) {
  TargetCorrection<Dim, Scalar> c;
  if (rule == ValueRule::Plain) {
    for (int a = 0; a < Dim; ++a) {
      for (int b = 0; b < Dim; ++b) c.minv[a][b] = a == b ? 1 : 0;
      c.big_g[a] = mo.sg[a];
    }
    c.alpha = 1;
    return c;
  }
  if (!invert_correction<Dim, Scalar>(mo.m, c.minv, c.conditioning)) {
    c.singular = true;
    return c;
  }
  for (int a = 0; a < Dim; ++a) {
    c.big_g[a] = 0;
    for (int b = 0; b < Dim; ++b) c.big_g[a] += c.minv[a][b] * mo.sg[b];
  }
  c.alpha = mo.sw > 0 ? 1 / mo.sw : 0;  // Shepard
  if (rule == ValueRule::Fpm) {
    // Schur complement of the FPM system: s = Σw − (Σwr)ᵀ M⁻¹ Σg; q = M⁻ᵀ Σwr.
    Scalar q[Dim], s = mo.sw;
    for (int b = 0; b < Dim; ++b) {
      q[b] = 0;
      for (int a = 0; a < Dim; ++a) q[b] += mo.swr[a] * c.minv[a][b];
    }
    for (int b = 0; b < Dim; ++b) s -= q[b] * mo.sg[b];
    if (s > Scalar(1e-3) * mo.sw) {
      c.alpha = 1 / s;
      for (int b = 0; b < Dim; ++b) c.beta[b] = q[b] / s;
    } else {
      c.fpm_fallback = true;
    }
  }
  return c;
}

}  // namespace tsph
