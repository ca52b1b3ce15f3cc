#pragma once
// The UL-TSPH solver on Kokkos (docs/method.md): constructs its state from the scene and the
// initial state, and advances it one step at a time. Templated on dimension, scalar type, the
// scene's effects and the execution space; one instantiation per run, chosen once at the start
// (engine/src/run_effects.cpp.in). The phases are free functions of the state, in their own
// files; make_state sets a state up and advance takes one step.
#include <Kokkos_Core.hpp>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tsph/diagnostics/diagnostics.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/solver/checkpoint.hpp"
#include "tsph/solver/geometry.hpp"
#include "tsph/solver/state.hpp"
#include "tsph/solver/taylor_steps.hpp"
#include "tsph/solver/weights.hpp"
#include "tsph/treatments/treatments.hpp"

namespace tsph {

/// The real particles of an initial state, uploaded: positions, fields, mass, volume, group.
template <class State>
void upload_particles(State& st, const InitialState& init) {
  using Scalar = typename State::Scalar;
  using Mem = typename State::Mem;
  constexpr int Dim = State::Dim;
  const std::size_t n = init.size();
  st.real = typename State::Set("real", n);
  auto h = st.real.to_host();
  for (std::size_t i = 0; i < n; ++i) {
    h.position(0)(i) = Scalar(init.x[i]);
    if constexpr (Dim == 2) h.position(1)(i) = Scalar(init.y[i]);
    for (int k = 0; k < COMPONENTS; ++k) {
      if (!ComponentField<Dim>::in_dim(k)) continue;
      const int f = ComponentField<Dim>::index(k);
      if (ComponentField<Dim>::is_velocity(k))
        h.velocity(f)(i) = Scalar(init.field[k][i]);
      else
        h.stress(f)(i) = Scalar(init.field[k][i]);
    }
    h.mass()(i) = Scalar(init.mass[i]);
    h.volume()(i) = Scalar(init.volume[i]);
    h.group()(i) = init.combination[i];
  }
  st.real.copy_from(h);
  for (int d = 0; d < Dim; ++d) st.disp[d] = typename State::Field("tsph::real::displacement", n);
  st.real_face = Kokkos::View<int*, Mem>("tsph::real::face", n);
  st.real_crack = Kokkos::View<int*, Mem>("tsph::real::crack", n);
  auto hf = Kokkos::create_mirror_view(st.real_face);
  auto hk = Kokkos::create_mirror_view(st.real_crack);
  for (std::size_t i = 0; i < n; ++i) {
    hf(i) = init.face.empty() ? 0 : init.face[i];
    hk(i) = init.crack_of.empty() ? -1 : init.crack_of[i];
  }
  Kokkos::deep_copy(st.real_face, hf);
  Kokkos::deep_copy(st.real_crack, hk);
}

/// A solver state set up for a scene: material law, support, value rules, particles, cells,
/// prescriptions, geometry, weights and the treatments' plans. `strategy`: the step kernels'
/// loop policy (pair_sources.hpp); the default is the fastest measured on the host
/// (docs/results/benchmarks.md).
template <class State>
State make_state(const Scene& scene, const InitialState& init, double dt,
                 typename State::ExecSpace exec = {}, LoopStrategy strategy = {}) {
  using Scalar = typename State::Scalar;
  constexpr int Dim = State::Dim;
  State s;
  s.scene = scene;
  s.exec = exec;
  s.dt = dt;
  s.strategy = strategy;
  const auto& m = scene.material;
  s.law =
      m.model == MaterialModel::Bar1D ? Elasticity<Dim, Scalar>::bar(Scalar(m.youngs_modulus))
      : m.model == MaterialModel::PlaneStress
          ? Elasticity<Dim, Scalar>::plane_stress(Scalar(m.youngs_modulus), Scalar(m.poisson_ratio))
          : Elasticity<Dim, Scalar>::plane_strain(Scalar(m.youngs_modulus),
                                                  Scalar(m.poisson_ratio));
  const double nu = m.poisson_ratio, E = m.youngs_modulus;
  if (m.model == MaterialModel::PlaneStrain) {
    s.nu_bar = Scalar(nu / (1 - nu));
    s.e_bar = Scalar(E / (1 - nu * nu));
  } else {
    s.nu_bar = Scalar(nu);
    s.e_bar = Scalar(E);
  }
  s.radius = Scalar(scene.support_radius());
  if (!scene.kernel.correction) {
    s.real_rule = s.virtual_rule = ValueRule::Plain;
  } else if (scene.kernel.fi == FiChoice::Paper) {
    s.real_rule = s.virtual_rule = ValueRule::Shepard;
  } else {
    s.real_rule = ValueRule::Fpm;
    s.virtual_rule = ValueRule::Shepard;  // not used for values: cell-vertex averages instead
  }
  s.vertex_values = scene.kernel.correction && scene.kernel.fi == FiChoice::LinearExact;
  s.tip_faces.resolve(scene, init);
  upload_particles(s, init);
  set_mesh(s, init.mesh);
  s.boundary = BoundaryConditions<Dim, Scalar, typename State::Mem>(init);
  update_geometry(s);
  update_weights(s);
  plan_tip_filter(s, scene, init);
  s.relax.alpha = Scalar(scene.time.position_relaxation);
  return s;
}

/// One time step tⁿ → tⁿ⁺¹ (docs/method.md §4): the prescriptions at t^{n+½} and t^{n+1}, the
/// two Taylor steps, the treatments, and with moving particles the new geometry and weights.
template <class State>
void advance(State& s) {
  using Scalar = typename State::Scalar;
  using Effects = typename State::Effects;
  Kokkos::Profiling::pushRegion("tsph::step");
  // Times as products, not running sums, so a switch at k·Δt lands on step k.
  const double t_half = s.t0 + (double(s.step) + 0.5) * s.dt;
  const double t_full = s.t0 + double(s.step + 1) * s.dt;
  if (s.tip_filter.enabled() && s.tip_filter.stress_increment)
    s.tip_filter.remember(s.exec, s.real.stresses());
  s.boundary.update(s.exec, t_half, t_full);
  const Scalar half = Effects::moving_particles ? Scalar(0.5 * s.dt) : Scalar(0);
  const Scalar full = Effects::moving_particles ? Scalar(s.dt) : Scalar(0);
  s.boundary.update_frames(s.exec, s.real.positions(), s.real.velocities(), half, full);
  taylor_step1(s);
  taylor_step2(s);
  filter_tip(s);
  if constexpr (Effects::moving_particles) {
    relax_positions(s);
    update_geometry(s);
    update_weights(s);
  }
  s.t = t_full;
  ++s.step;
  Kokkos::Profiling::popRegion();
}

/// What a run holds: a solver state, advanced one step at a time, and what a run reads of it.
template <int Dim, class Scalar, class Effects, class ExecSpace>
class Solver {
 public:
  using State = SolverState<Dim, Scalar, Effects, ExecSpace>;
  using Mem = typename State::Mem;
  using Set = typename State::Set;
  using Field = typename State::Field;
  static constexpr int NS = State::NS;
  static constexpr int GATHERED = 2 * Dim + NS;

  Solver(const Scene& scene, const InitialState& init, double dt, ExecSpace exec = ExecSpace())
      : s_(make_state<State>(scene, init, dt, exec)) {}
  /// A state set up otherwise (make_state with another loop policy).
  explicit Solver(State state) : s_(std::move(state)) {}

  /// One time step tⁿ → tⁿ⁺¹.
  void step() { advance(s_); }

  // ---- what a run reads --------------------------------------------------------------------
  const Set& real() const { return s_.real; }
  /// The virtual particles (stress points): positions, velocities and stresses of the last step.
  const Set& virtuals() const { return s_.virt; }
  Kokkos::Array<Field, Dim> displacement() const { return s_.disp; }
  double time() const { return s_.t; }
  long step_count() const { return s_.step; }
  std::size_t real_count() const { return s_.real.size(); }
  std::size_t virtual_count() const { return s_.virt.size(); }
  std::size_t pair_count() const { return s_.to_virtual.list.pairs() + s_.to_real.list.pairs(); }
  int fpm_fallbacks() const { return s_.fpm_fallbacks; }
  /// The least det(M)/τ^d of any correction matrix so far (1: isotropic; docs/numerics.md).
  double worst_conditioning() const { return s_.worst_conditioning; }
  const std::vector<std::string>& log() const { return s_.log; }
  int retriangulations() const { return s_.retriangulations; }

  void save(Checkpoint& c) const { save_state(s_, c); }
  /// Continues from a saved state (same scene, same initial state); a checkpoint that does not
  /// fit throws CheckpointError naming what does not fit.
  void restore(const Checkpoint& c) { restore_state(s_, c); }

  /// Kinetic and strain energy of the real particles, per unit area (2D) or section (1D).
  std::pair<double, double> energy() const { return tsph::energy(s_); }
  /// {p_x, p_y, L}: linear and angular momentum (about the origin) of the real particles.
  std::array<double, 3> momentum() const { return tsph::momentum(s_); }
  /// Power of the tractions on the body, ∮ (σ n)·v dA (diagnostics/diagnostics.hpp).
  double boundary_power() const { return tsph::boundary_power(s_); }
  std::vector<char> on_boundary() const { return tsph::on_boundary(s_); }
  /// Row k: velocity (Dim), stress (Voigt), displacement (Dim) of real particle idx(k).
  Kokkos::View<double**, Kokkos::HostSpace> gather(const Kokkos::View<int*, Mem>& idx) const {
    return tsph::gather(s_, idx);
  }
  std::pair<int, double> most_energetic() const { return tsph::most_energetic(s_); }
  std::pair<int, double> most_strained() const { return tsph::most_strained(s_); }
  double max_rotation(bool axis_traction_only = false) const {
    return tsph::max_rotation(s_, axis_traction_only);
  }
  /// Throws RunFailure naming the first real particle with a non-finite field.
  void check_finite() const { tsph::check_finite(s_); }

 private:
  State s_;
};

}  // namespace tsph
