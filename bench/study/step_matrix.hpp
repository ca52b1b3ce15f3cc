#pragma once
// The one-step map of a fixed-particle scene as a dense matrix: linear stability by eigenvalues
// (bench/step_matrix.cpp, bench/studies/step_matrix.py, tests/test_step_matrix.cpp,
// docs/results/stability/step_matrix.md).
//
// Without moving particles (and without the Jaumann rate, whose S term is quadratic in the
// fields) one step tⁿ → tⁿ⁺¹ is affine in the real particles' fields; with every prescribed
// boundary value set to zero it is linear, y = A x, and A's eigenvalues are the scheme's
// amplification factors on that layout, its boundaries included: |λ| > 1 is a mode that grows by
// |λ| every step. Column j of A is one tsph::Solver::step from the unit state e_j.
//
// State order: field by field, [v_x, v_y, σ_xx, σ_yy, σ_xy] (1D: [v_x, σ_xx]), each over the
// real particles in memory order. Stresses are in units of ρc (c the scene's Courant wave
// speed), so that ½ρ(|v|² + |σ/(ρc)|²) is about the energy density and A is balanced; the
// eigenvalues do not depend on the units.
//
// The two Taylor steps make A exactly quadratic in Δt: A(Δt) = A₀ + Δt A₁ + Δt² A₂. A₀ is the
// boundary prescriptions, a projection (prescribed components zeroed, a traction edge's σ_nn and
// σ_nt removed in its frame); A₁ is the semi-discrete operator (on A₀'s range), A₂ the Taylor
// term. Three matrices at three time steps separate them (tests/test_step_matrix.cpp).
#include <Kokkos_Core.hpp>

#include <cstddef>
#include <stdexcept>
#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/solver.hpp"

namespace tsph {

struct StepMatrix {
  int dim = 1;
  std::size_t particles = 0;  // N
  std::size_t size = 0;       // n = (dim + voigt_size(dim)) N
  double dt = 0;              // the step the matrix was made with
  double stress_unit = 1;     // ρc
  std::vector<double> x;      // N × dim positions, particle-major
  std::vector<double> a;      // n × n, row-major: a[i n + j] = ∂(state after)_i / ∂(state)_j
  double operator()(std::size_t i, std::size_t j) const { return a[i * size + j]; }
};

/// The scene with every prescribed boundary value (velocities, stresses, σ_nn, σ_nt and v·n of the
/// outward edges) set to zero: the step map's homogeneous part. The groups and what they
/// prescribe are kept.
inline Scene with_zero_prescriptions(Scene scene) {
  for (auto& b : scene.boundaries) {
    for (auto& prescribed : b.prescribed) prescribed.second = TimeFunction{};
    b.turning.stress_nn = b.turning.stress_nt = b.turning.velocity_n = TimeFunction{};
  }
  return scene;
}

/// The one-step matrix of `scene` at time step `dt` (≤ 0: the scene's own), fixed particles.
/// Refuses scenes the map is not linear for: moving particles or the Jaumann rate.
template <int Dim, class ExecSpace = Kokkos::DefaultExecutionSpace>
StepMatrix step_matrix(const Scene& given, double dt = 0) {
  if (given.effects.moving_particles || given.effects.jaumann)
    throw std::invalid_argument(
        "step_matrix: the step is linear only without moving particles "
        "and the Jaumann rate (set effects = [])");
  const Scene scene = with_zero_prescriptions(given);
  const InitialState init = build_initial_state(scene);
  if (!(dt > 0)) dt = scene_dt(scene, init);
  Solver<Dim, double, EffectSet<tsph::effect::none>, ExecSpace> solver(scene, init, dt);
  const auto& real = solver.real();
  constexpr int NS = voigt_size(Dim);
  constexpr int FIELDS = Dim + NS;
  StepMatrix m;
  m.dim = Dim;
  m.particles = real.size();
  m.size = std::size_t(FIELDS) * m.particles;
  m.dt = dt;
  m.stress_unit = scene.material.density * scene.material.wave_speed();
  const std::size_t N = m.particles, n = m.size;
  m.x.resize(N * Dim);
  for (int d = 0; d < Dim; ++d) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), real.position(d));
    for (std::size_t i = 0; i < N; ++i) m.x[i * Dim + std::size_t(d)] = h(i);
  }
  using Field = typename ParticleSet<Dim, double, typename ExecSpace::memory_space>::field_type;
  Kokkos::Array<Field, FIELDS> field;
  Kokkos::Array<typename Field::HostMirror, FIELDS> host;
  for (int f = 0; f < FIELDS; ++f) {
    field[f] = f < Dim ? real.velocity(f) : real.stress(f - Dim);
    host[f] = Kokkos::create_mirror_view(field[f]);
  }
  const auto unit = [&](int f) { return f < Dim ? 1.0 : m.stress_unit; };
  m.a.assign(n * n, 0.0);
  for (std::size_t j = 0; j < n; ++j) {
    const int fj = int(j / N);
    for (int f = 0; f < FIELDS; ++f) Kokkos::deep_copy(host[f], 0.0);
    host[fj](j % N) = unit(fj);
    for (int f = 0; f < FIELDS; ++f) Kokkos::deep_copy(field[f], host[f]);
    solver.step();
    for (int f = 0; f < FIELDS; ++f) {
      Kokkos::deep_copy(host[f], field[f]);
      for (std::size_t i = 0; i < N; ++i)
        m.a[(std::size_t(f) * N + i) * n + j] = host[f](i) / unit(f);
    }
  }
  return m;
}

}  // namespace tsph
