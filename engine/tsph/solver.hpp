#pragma once
// The UL-TSPH time loop on Kokkos (method.md §4-§6, docs/numerics.md): real and virtual
// particle sets, per-pair weights, both Taylor steps, prescribed values, moving particles.
// Templated on dimension, scalar type, the scene's effects and the execution space; one
// instantiation per run, chosen once at the start (engine/src/run.cpp).
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "tsph/capture.hpp"
#include "tsph/checkpoint.hpp"
#include "tsph/corrected_operators.hpp"
#include "tsph/curved_edges.hpp"
#include "tsph/elasticity.hpp"
#include "tsph/fixed_order_sum.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/pair_sources.hpp"
#include "tsph/pair_weights.hpp"
#include "tsph/particle_set.hpp"
#include "tsph/position_relaxation.hpp"
#include "tsph/scene.hpp"
#include "tsph/taylor_step.hpp"
#include "tsph/tip_filter.hpp"

namespace tsph {

/// The scene's effects as compile-time flags (the user's "simulate only what a scene needs").
template <bool MovingParticles, bool Jaumann>
struct EffectSet {
  static constexpr bool moving_particles = MovingParticles;
  static constexpr bool jaumann = Jaumann;
};

/// A stop the run cannot recover from (singular operator, blow-up): what, where, when.
struct RunFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};
/// A RunFailure of the particle arrangement: particles crossed, a cell that cannot be re-made,
/// a correction matrix gone singular. The run adds advice on how the particles move.
struct GeometryFailure : RunFailure {
  /// The scene key to name when this happens before the first step (the layout's own fault).
  explicit GeometryFailure(const std::string& what, std::string key = "particles")
      : RunFailure(what), scene_key(std::move(key)) {}
  std::string scene_key;
};

/// Maps a prescribable Component to the field it sets: velocity axis (>= 0) or stress (Voigt).
template <int Dim>
struct ComponentField {
  static constexpr bool in_dim(int k) {
    return Dim == 2 || k == int(Component::VelocityX) || k == int(Component::StressXX);
  }
  static constexpr bool is_velocity(int k) { return k <= int(Component::VelocityY); }
  static constexpr int index(int k) {
    return k <= int(Component::VelocityY) ? k : k - int(Component::StressXX);
  }
};

template <int Dim, class Scalar, class Effects, class ExecSpace>
class Solver {
 public:
  using Mem = typename ExecSpace::memory_space;
  using Set = ParticleSet<Dim, Scalar, Mem>;
  using Field = Kokkos::View<Scalar*, Mem>;
  static constexpr int NS = voigt_size(Dim);
  static constexpr int CORNERS = Dim + 1;

  /// `strategy`: how the step kernels get their pairs (pair_sources.hpp); the default is the
  /// fastest measured (README, Benchmarks), the others are there for bench_step.
  Solver(const Scene& scene, const InitialState& init, double dt, ExecSpace exec = ExecSpace(),
         LoopStrategy strategy = LoopStrategy())
      : scene_(scene), exec_(exec), dt_(dt), strategy_(strategy) {
    if (strategy.pairs != PairStrategy::Cached && (!scene.cracks.empty() || scene.tip_filter.enabled))
      throw std::invalid_argument(std::string("Solver: pairs = ") + to_string(strategy.pairs) +
                                  " does not support cracks or a tip filter (they read the "
                                  "stored weights); use pairs = cached");
    if (strategy.pairs == PairStrategy::CellWalk && strategy.policy == LoopPolicy::Team)
      throw std::invalid_argument("Solver: the team policy splits a target's pair range over "
                                  "vector lanes; pairs = cell-walk has no pair range");
    const auto& m = scene.material;
    law_ = m.model == MaterialModel::Bar1D
               ? Elasticity<Dim, Scalar>::bar(Scalar(m.youngs_modulus))
               : m.model == MaterialModel::PlaneStress
                     ? Elasticity<Dim, Scalar>::plane_stress(Scalar(m.youngs_modulus),
                                                             Scalar(m.poisson_ratio))
                     : Elasticity<Dim, Scalar>::plane_strain(Scalar(m.youngs_modulus),
                                                             Scalar(m.poisson_ratio));
    const double nu = m.poisson_ratio, E = m.youngs_modulus;
    if (m.model == MaterialModel::PlaneStrain) {
      nu_bar_ = Scalar(nu / (1 - nu));
      e_bar_ = Scalar(E / (1 - nu * nu));
    } else {
      nu_bar_ = Scalar(nu);
      e_bar_ = Scalar(E);
    }
    radius_ = Scalar(scene.kernel.support_ratio * scene.min_spacing());
    if (!scene.kernel.correction) {
      real_rule_ = virtual_rule_ = ValueRule::Plain;
    } else if (scene.kernel.fi == FiChoice::Paper) {
      real_rule_ = virtual_rule_ = ValueRule::Shepard;
    } else {
      real_rule_ = ValueRule::Fpm;
      virtual_rule_ = ValueRule::Shepard;  // not used for values: cell-vertex averages instead
    }
    vertex_values_ = scene.kernel.correction && scene.kernel.fi == FiChoice::LinearExact;
    resolve_tip_faces(scene, init);
    upload(init);
    update_geometry();
    update_weights();
    plan_tip_filter(scene, init);
    relax_.alpha = Scalar(scene.time.position_relaxation);
  }

  // ---- state ------------------------------------------------------------------------------
  const Set& real() const { return real_; }
  const Set& virtuals() const { return virt_; }
  Kokkos::Array<Field, Dim> displacement() const { return disp_; }
  double time() const { return t_; }
  long step_count() const { return step_; }
  double dt() const { return dt_; }
  std::size_t real_count() const { return real_.size(); }
  std::size_t virtual_count() const { return virt_.size(); }
  std::size_t pair_count() const { return to_virtual_.list.pairs() + to_real_.list.pairs(); }
  LoopStrategy strategy() const { return strategy_; }
  int fpm_fallbacks() const { return fpm_fallbacks_; }
  const std::vector<std::string>& log() const { return log_; }
  Kokkos::View<int*, Mem> face() const { return real_face_; }
  int retriangulations() const { return retriangulations_; }
  /// [tip_faces]: the cells whose vertex average takes a tip's traction as 0 (empty without).
  const std::vector<int>& tip_face_cells() const { return tip_face_cells_; }

  /// One time step tⁿ → tⁿ⁺¹.
  void step() {
    Kokkos::Profiling::pushRegion("tsph::step");
    // Times as products, not running sums, so a switch at k·Δt lands on step k (§5.8).
    const double t_half = t0_ + (double(step_) + 0.5) * dt_, t_full = t0_ + double(step_ + 1) * dt_;
    if (tip_filter_.enabled() && tip_filter_.stress_increment)
      tip_filter_.remember(exec_, real_.stresses());
    update_prescribed(t_half, t_full);
    update_edge_frames();
    step1();
    step2();
    filter_tip();
    if constexpr (Effects::moving_particles) {
      relax_positions();
      update_geometry();
      update_weights();
    }
    t_ = t_full;
    ++step_;
    Kokkos::Profiling::popRegion();
  }

  /// The state a resumed run needs, bit for bit: real fields (as doubles, exact for float too),
  /// displacement, virtual-cell connectivity and reference measures, time and step.
  void save(Checkpoint& c) const {
    auto column = [](const Field& f) {
      auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f);
      return std::vector<double>(h.data(), h.data() + h.extent(0));
    };
    const char* axis[3] = {"x", "y", "z"};
    for (int d = 0; d < Dim; ++d) {
      c.reals[std::string("real.position_") + axis[d]] = column(real_.position(d));
      c.reals[std::string("real.velocity_") + axis[d]] = column(real_.velocity(d));
      c.reals[std::string("real.displacement_") + axis[d]] = column(disp_[d]);
    }
    for (int k = 0; k < NS; ++k) c.reals["real.stress_" + std::to_string(k)] = column(real_.stress(k));
    c.reals["virtual.initial_measure"] = column(area0_);
    auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), cells_);
    std::vector<std::int64_t> cells(hc.extent(0) * 3);
    for (std::size_t i = 0; i < hc.extent(0); ++i)
      for (int k = 0; k < 3; ++k) cells[3 * i + k] = hc(i, k);
    c.integers["virtual.cells"] = cells;
    if (cell_weight_.extent(0) > 0) c.reals["virtual.weight"] = column(cell_weight_);
    c.integers["solver.step"] = {step_};
    c.integers["solver.retriangulations"] = {retriangulations_};
    c.reals["solver.time"] = {t_};
  }

  /// Continues from a saved state (same scene, same initial state).
  /// Every index and count is range-checked first: a checkpoint that does not fit this scene
  /// throws std::runtime_error naming what does not fit.
  void restore(const Checkpoint& c) {
    auto refuse = [](const std::string& what) {
      throw CheckpointError("the checkpoint does not fit this scene: " + what);
    };
    auto fill = [&](const Field& f, const std::string& key) {
      const auto& v = c.real(key);
      if (v.size() != f.extent(0))
        refuse(key + " has " + std::to_string(v.size()) + " values, the scene " +
               std::to_string(f.extent(0)));
      auto h = Kokkos::create_mirror_view(f);
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i])) refuse(key + "[" + std::to_string(i) + "] is not finite");
        h(i) = Scalar(v[i]);
      }
      Kokkos::deep_copy(f, h);
    };
    const auto& cells = c.integer("virtual.cells");
    if (cells.size() % 3 != 0) refuse("virtual.cells is not a list of index triples");
    Mesh mesh;
    mesh.dim = Dim;
    const auto n = std::int64_t(real_.size());
    for (std::size_t i = 0; i + 2 < cells.size(); i += 3) {
      for (int k = 0; k < CORNERS; ++k) {
        const std::int64_t a = cells[i + std::size_t(k)];
        if (a < 0 || a >= n)
          refuse("virtual cell " + std::to_string(i / 3) + " names real particle " +
                 std::to_string(a) + ", outside [0, " + std::to_string(n) + ")");
        for (int l = 0; l < k; ++l)
          if (cells[i + std::size_t(l)] == a)
            refuse("virtual cell " + std::to_string(i / 3) + " repeats a vertex");
      }
      mesh.cells.push_back({int(cells[i]), int(cells[i + 1]), int(cells[i + 2])});
    }
    if (c.reals.count("virtual.weight")) {
      mesh.weight = c.real("virtual.weight");
      if (mesh.weight.size() != mesh.cells.size())
        refuse("virtual.weight has " + std::to_string(mesh.weight.size()) + " values for " +
               std::to_string(mesh.cells.size()) + " cells");
    }
    const std::int64_t step = c.integer("solver.step").at(0);
    const double t = c.real("solver.time").at(0);
    if (step < 0) refuse("solver.step is negative");
    if (!(t == t0_ + double(step) * dt_))
      refuse("solver.time " + std::to_string(t) + " s is not step " + std::to_string(step) +
             " × dt " + std::to_string(dt_) + " s (a checkpoint of another time step)");
    if (c.integer("solver.retriangulations").at(0) < 0)
      refuse("solver.retriangulations is negative");
    set_mesh(mesh);
    const char* axis[3] = {"x", "y", "z"};
    for (int d = 0; d < Dim; ++d) {
      fill(real_.position(d), std::string("real.position_") + axis[d]);
      fill(real_.velocity(d), std::string("real.velocity_") + axis[d]);
      fill(disp_[d], std::string("real.displacement_") + axis[d]);
    }
    for (int k = 0; k < NS; ++k) fill(real_.stress(k), "real.stress_" + std::to_string(k));
    fill(area0_, "virtual.initial_measure");
    mesh_fresh_ = false;
    step_ = long(step);
    retriangulations_ = int(c.integer("solver.retriangulations").at(0));
    t_ = t;
    update_geometry();  // recomputes the volumes from the restored positions, as the run did
    update_weights();
  }

  /// Kinetic and strain energy of the real particles (method.md §1), per unit area/section.
  std::pair<double, double> energy() const {
    const auto v = real_.velocities();
    const auto s = real_.stresses();
    const auto m = real_.mass();
    const auto vol = real_.volume();
    const auto law = law_;
    const auto sum = fixed_order_sum<2>(
        "tsph::diagnostics::energy", exec_, real_.size(),
        KOKKOS_LAMBDA(const int i, double* acc) {
          Scalar v2 = 0;
          for (int d = 0; d < Dim; ++d) v2 += v[d](i) * v[d](i);
          Scalar si[NS];
          for (int c = 0; c < NS; ++c) si[c] = s[c](i);
          acc[0] += 0.5 * double(m(i) * v2);
          acc[1] += double(vol(i) * law.energy_density(si));
        },
        sum_scratch_);
    return {sum[0], sum[1]};
  }

  /// Power of the tractions on the body, ∮ (σ n)·v dA per unit thickness (2D) or section (1D):
  /// summed over the boundary facets of the cells (the outline and the crack faces), with the
  /// real particles' σ and v at the facet's ends (trapezoid rule: exact for linear fields on a
  /// straight edge). Its time integral is the work done by the boundaries, which the run's
  /// runaway guard bounds the energy with.
  double boundary_power() const {
    const auto v = real_.velocities();
    const auto s = real_.stresses();
    const auto x = real_.positions();
    const auto f = facets_;
    return fixed_order_sum<1>(
        "tsph::diagnostics::boundary_power", exec_, f.extent(0),
        KOKKOS_LAMBDA(const int k, double* acc) {
          double& p = acc[0];
          captures(v, s, x, f);
          if constexpr (Dim == 1) {
            const int a = f(k, 0), o = f(k, 1);
            const double n = x[0](a) > x[0](o) ? 1.0 : -1.0;
            p += n * double(s[0](a)) * double(v[0](a));
          } else {
            const int a = f(k, 0), b = f(k, 1), c = f(k, 2);
            // n |ab|: ab turned by −90°, flipped if it points at the cell's third corner.
            double nx = double(x[1](b) - x[1](a)), ny = -double(x[0](b) - x[0](a));
            if (nx * double(x[0](c) - x[0](a)) + ny * double(x[1](c) - x[1](a)) > 0) {
              nx = -nx;
              ny = -ny;
            }
            double pk = 0;
            for (int e = 0; e < 2; ++e) {
              const int i = e == 0 ? a : b;
              const double sxx = double(s[0](i)), syy = double(s[1](i)), sxy = double(s[2](i));
              pk += (sxx * nx + sxy * ny) * double(v[0](i)) + (sxy * nx + syy * ny) * double(v[1](i));
            }
            p += 0.5 * pk;
          }
        },
        sum_scratch_)[0];
  }

  /// The real particles on a boundary facet (host), 1 or 0 per particle.
  std::vector<char> on_boundary() const {
    auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), facets_);
    std::vector<char> on(real_.size(), 0);
    for (std::size_t f = 0; f < hf.extent(0); ++f)
      for (int k = 0; k < Dim; ++k) on[std::size_t(hf(f, k))] = 1;
    return on;
  }

  /// Fields of selected real particles (probes, stress-intensity fits), gathered on the device:
  /// row k of the result = velocity (Dim), stress (Voigt), displacement (Dim) of particle idx(k).
  static constexpr int GATHERED = 2 * Dim + NS;
  Kokkos::View<double**, Kokkos::HostSpace> gather(const Kokkos::View<int*, Mem>& idx) const {
    // LayoutRight on every device, so the host copy has the host's layout (CUDA defaults to Left).
    Kokkos::View<double**, Kokkos::LayoutRight, Mem> out("tsph::gather", idx.extent(0), GATHERED);
    const auto v = real_.velocities();
    const auto s = real_.stresses();
    const auto u = disp_;
    Kokkos::parallel_for(
        "tsph::diagnostics::gather", Kokkos::RangePolicy<ExecSpace>(exec_, 0, idx.extent(0)),
        KOKKOS_LAMBDA(const int k) {
          const int i = idx(k);
          for (int d = 0; d < Dim; ++d) out(k, d) = double(v[d](i));
          for (int c = 0; c < NS; ++c) out(k, Dim + c) = double(s[c](i));
          for (int d = 0; d < Dim; ++d) out(k, Dim + NS + d) = double(u[d](i));
        });
    return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  }

  /// The real particle with the largest energy (kinetic + strain), and that energy.
  std::pair<int, double> most_energetic() const {
    const auto v = real_.velocities();
    const auto s = real_.stresses();
    const auto m = real_.mass();
    const auto vol = real_.volume();
    const auto law = law_;
    using Loc = Kokkos::MaxLoc<double, int>;
    typename Loc::value_type best;
    Kokkos::parallel_reduce(
        "tsph::guard::most_energetic", Kokkos::RangePolicy<ExecSpace>(exec_, 0, real_.size()),
        KOKKOS_LAMBDA(const int i, typename Loc::value_type& b) {
          Scalar v2 = 0, si[NS];
          for (int d = 0; d < Dim; ++d) v2 += v[d](i) * v[d](i);
          for (int c = 0; c < NS; ++c) si[c] = s[c](i);
          const double e = 0.5 * double(m(i) * v2) + double(vol(i) * law.energy_density(si));
          if (e > b.val || (e == b.val && i < b.loc)) {
            b.val = e;
            b.loc = i;
          }
        },
        Loc(best));
    return {best.loc, best.val};
  }

  /// The real particle with the largest small-strain component |ε| = |De⁻¹σ| (engineering shear
  /// halved; the first of equals) and that strain, for the "needs moving-particles" warning and
  /// the strain guard (run_impl.hpp).
  std::pair<int, double> most_strained() const {
    const auto s = real_.stresses();
    const auto law = law_;
    using Loc = Kokkos::MaxLoc<double, int>;
    typename Loc::value_type best;
    Kokkos::parallel_reduce(
        "tsph::diagnostics::max_strain", Kokkos::RangePolicy<ExecSpace>(exec_, 0, real_.size()),
        KOKKOS_LAMBDA(const int i, typename Loc::value_type& b) {
          captures(law, s);
          Scalar e[NS];
          if constexpr (Dim == 1) {
            e[0] = law.s11 * s[0](i);
          } else {
            e[0] = law.s11 * s[0](i) + law.s12 * s[1](i);
            e[1] = law.s12 * s[0](i) + law.s11 * s[1](i);
            e[2] = Scalar(0.5) * law.s33 * s[2](i);
          }
          for (int c = 0; c < NS; ++c) {
            const double a = e[c] < 0 ? -double(e[c]) : double(e[c]);
            if (a > b.val || (a == b.val && i < b.loc)) {
              b.val = a;
              b.loc = i;
            }
          }
        },
        Loc(best));
    return {best.loc, best.val};
  }

  /// Largest rigid rotation angle |½(∂u_y/∂x − ∂u_x/∂y)| of the accumulated displacement
  /// (2D; 0 in 1D), for the "needs jaumann" warning; with axis_traction_only, over the particles
  /// of axis-aligned traction edges only (their frame does not turn: the "use outward" warning).
  /// Virtual displacements are cell-vertex averages; the gradient uses the step-2 weights.
  double max_rotation(bool axis_traction_only = false) const {
    if constexpr (Dim == 1) {
      return 0;
    } else {
      switch (strategy_.pairs) {
        case PairStrategy::Cached:
          return max_rotation_with(to_real_.cached(), axis_traction_only);
        case PairStrategy::Recomputed:
          return max_rotation_with(to_real_.recomputed(), axis_traction_only);
        case PairStrategy::CellWalk:
          return max_rotation_with(to_real_.cell_walk(), axis_traction_only);
      }
      return 0;
    }
  }

  template <class Pairs>
  double max_rotation_with(const Pairs& pairs, bool axis_traction_only) const {
    const auto u = disp_;
    const auto cells = cells_;
    const auto bg = to_real_.big_g;
    const auto grp = real_.group();
    const auto traction = traction_;
    double worst = 0;
    Kokkos::parallel_reduce(
        "tsph::diagnostics::max_rotation", Kokkos::RangePolicy<ExecSpace>(exec_, 0, real_.size()),
        KOKKOS_LAMBDA(const int i, double& m) {
          if (axis_traction_only) {
            const int c = grp(i);
            const int axis = c >= 0 ? traction(c) : -1;
            if (axis != 0 && axis != 1) return;
          }
          Scalar dux_dy = 0, duy_dx = 0;
          pairs.for_each(i, [&](int k, Scalar, const Scalar(&g)[Dim]) {
            const Scalar ux = (u[0](cells(k, 0)) + u[0](cells(k, 1)) + u[0](cells(k, 2))) / 3;
            const Scalar uy = (u[1](cells(k, 0)) + u[1](cells(k, 1)) + u[1](cells(k, 2))) / 3;
            dux_dy += g[1] * ux;
            duy_dx += g[0] * uy;
          });
          dux_dy -= u[0](i) * bg[1](i);
          duy_dx -= u[1](i) * bg[0](i);
          double a = 0.5 * double(duy_dx - dux_dy);
          a = a < 0 ? -a : a;
          m = a > m ? a : m;
        },
        Kokkos::Max<double>(worst));
    return worst;
  }

  /// First real particle with a non-finite velocity, stress or position: throws RunFailure.
  void check_finite() const {
    const auto v = real_.velocities();
    const auto s = real_.stresses();
    const auto x = real_.positions();
    int bad = INT_MAX;
    Kokkos::parallel_reduce(
        "tsph::guard::finite", Kokkos::RangePolicy<ExecSpace>(exec_, 0, real_.size()),
        KOKKOS_LAMBDA(const int i, int& first) {
          bool ok = true;
          for (int d = 0; d < Dim; ++d) ok = ok && Kokkos::Experimental::isfinite(v[d](i)) &&
                                             Kokkos::Experimental::isfinite(x[d](i));
          for (int c = 0; c < NS; ++c) ok = ok && Kokkos::Experimental::isfinite(s[c](i));
          if (!ok && i < first) first = i;
        },
        Kokkos::Min<int>(bad));
    if (bad == INT_MAX) return;
    auto h = real_.to_host();
    std::string what;
    const char* axis[3] = {"x", "y", "z"};
    for (int d = 0; d < Dim && what.empty(); ++d)
      if (!std::isfinite(double(h.velocity(d)(bad)))) what = std::string("velocity_") + axis[d];
    for (int c = 0; c < NS && what.empty(); ++c)
      if (!std::isfinite(double(h.stress(c)(bad)))) what = "stress component " + std::to_string(c);
    if (what.empty()) what = "position";
    throw RunFailure("blow-up at step " + std::to_string(step_) + " (t = " + std::to_string(t_) +
                     " s): " + what + " of real particle " + std::to_string(bad) + " at " +
                     position_text(h, bad) + " is not finite");
  }

  // ---- the phases of a step, public so benchmarks can time them one by one (and because a
  // CUDA lambda's enclosing function must be public) --------------------------------------
  /// "real particles i at (x, y), j at (…), k at (…)": the vertices of virtual cell c, now.
  std::string cell_text(int c) const {
    auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), cells_);
    const auto h = real_.to_host();
    std::string s = "real particles ";
    for (int q = 0; q < CORNERS; ++q)
      s += (q ? ", " : "") + std::to_string(hc(c, q)) + " at " + position_text(h, hc(c, q));
    return s;
  }

  static std::string position_text(const typename Set::host_mirror_type& h, int i) {
    std::string s = "(";
    for (int d = 0; d < Dim; ++d) s += (d ? ", " : "") + std::to_string(double(h.position(d)(i)));
    return s + ")";
  }

  void upload(const InitialState& init) {
    const std::size_t n = init.size();
    real_ = Set("real", n);
    auto h = real_.to_host();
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
    real_.copy_from(h);
    for (int d = 0; d < Dim; ++d) disp_[d] = Field("tsph::real::displacement", n);
    real_face_ = Kokkos::View<int*, Mem>("tsph::real::face", n);
    real_crack_ = Kokkos::View<int*, Mem>("tsph::real::crack", n);
    auto hf = Kokkos::create_mirror_view(real_face_);
    auto hk = Kokkos::create_mirror_view(real_crack_);
    for (std::size_t i = 0; i < n; ++i) {
      hf(i) = init.face.empty() ? 0 : init.face[i];
      hk(i) = init.crack_of.empty() ? -1 : init.crack_of[i];
    }
    Kokkos::deep_copy(real_face_, hf);
    Kokkos::deep_copy(real_crack_, hk);

    set_mesh(init.mesh);

    // Prescription tables: per combination, a mask, a traction axis and two rows of values.
    combos_ = init.combinations;
    const std::size_t ncomb = std::max<std::size_t>(1, combos_.size());
    mask_ = Kokkos::View<int*, Mem>("tsph::boundary::mask", ncomb);
    traction_ = Kokkos::View<int*, Mem>("tsph::boundary::traction_axis", ncomb);
    at_half_ = Kokkos::View<Scalar* [COMPONENTS], Mem>("tsph::boundary::at_half", ncomb);
    at_full_ = Kokkos::View<Scalar* [COMPONENTS], Mem>("tsph::boundary::at_full", ncomb);
    at_half_host_ = Kokkos::create_mirror_view(at_half_);
    at_full_host_ = Kokkos::create_mirror_view(at_full_);
    auto hm = Kokkos::create_mirror_view(mask_);
    auto ht = Kokkos::create_mirror_view(traction_);
    for (std::size_t c = 0; c < combos_.size(); ++c) {
      hm(c) = combos_[c].mask;
      ht(c) = Dim == 2 ? combos_[c].traction_axis : -1;
    }
    Kokkos::deep_copy(mask_, hm);
    Kokkos::deep_copy(traction_, ht);
    edges_ = make_curved_edges<Scalar, Mem>(init, ncomb);
    edge_load_host_ = Kokkos::create_mirror_view(edges_.load);
  }

  /// Installs virtual cells: connectivity, incident lists, initial measures (quality bounds).
  void set_mesh(const Mesh& mesh) {
    const std::size_t n = real_.size(), nc = mesh.cells.size();
    if (virt_.size() != nc) virt_ = Set("virtual", nc);
    cells_ = Kokkos::View<int* [3], Mem>("tsph::virtual::cells", nc);
    auto hc = Kokkos::create_mirror_view(cells_);
    for (std::size_t c = 0; c < nc; ++c)
      for (int k = 0; k < 3; ++k) hc(c, k) = mesh.cells[c][k];
    Kokkos::deep_copy(cells_, hc);
    cell_weight_ = Field("tsph::virtual::weight", mesh.weight.empty() ? 0 : nc);
    if (!mesh.weight.empty()) {
      auto hw = Kokkos::create_mirror_view(cell_weight_);
      for (std::size_t c = 0; c < nc; ++c) hw(c) = Scalar(mesh.weight[c]);
      Kokkos::deep_copy(cell_weight_, hw);
    }
    // Incident cells of every real particle (CSR), for the volumes: gather, not scatter.
    std::vector<int> count(n + 1, 0);
    for (std::size_t c = 0; c < nc; ++c)
      for (int k = 0; k < CORNERS; ++k) ++count[mesh.cells[c][k] + 1];
    for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
    incident_offsets_ = Kokkos::View<int*, Mem>("tsph::real::incident_offsets", n + 1);
    incident_ = Kokkos::View<int*, Mem>("tsph::real::incident", count[n]);
    auto ho = Kokkos::create_mirror_view(incident_offsets_);
    auto hi = Kokkos::create_mirror_view(incident_);
    std::vector<int> fill(count.begin(), count.end() - 1);
    for (std::size_t i = 0; i <= n; ++i) ho(i) = count[i];
    for (std::size_t c = 0; c < nc; ++c)
      for (int k = 0; k < CORNERS; ++k) hi(fill[mesh.cells[c][k]]++) = int(c);
    Kokkos::deep_copy(incident_offsets_, ho);
    Kokkos::deep_copy(incident_, hi);
    area0_ = Field("tsph::virtual::initial_measure", nc);
    mesh_fresh_ = true;
    plan_tip_faces(mesh);
    const auto facets = boundary_facets(mesh);
    facets_ = Kokkos::View<int* [3], Mem>("tsph::virtual::boundary_facets", facets.size());
    auto hf = Kokkos::create_mirror_view(facets_);
    for (std::size_t f = 0; f < facets.size(); ++f)
      for (int k = 0; k < 3; ++k) hf(f, k) = facets[f][k];
    Kokkos::deep_copy(facets_, hf);
  }

  /// Prescribed values at t^{n+½} and t^{n+1} (host-evaluated time functions, tiny tables).
  void update_prescribed(double t_half, double t_full) {
    for (std::size_t c = 0; c < combos_.size(); ++c)
      for (int k = 0; k < COMPONENTS; ++k) {
        const bool on = combos_[c].prescribes(Component(k));
        at_half_host_(c, k) = on ? Scalar(combos_[c].f[k](t_half)) : Scalar(0);
        at_full_host_(c, k) = on ? Scalar(combos_[c].f[k](t_full)) : Scalar(0);
      }
    Kokkos::deep_copy(exec_, at_half_, at_half_host_);
    Kokkos::deep_copy(exec_, at_full_, at_full_host_);
    if (edges_.size() == 0) return;
    for (std::size_t c = 0; c < combos_.size(); ++c) {
      const bool on = combos_[c].traction_axis == BoundaryCombination::OUTWARD;
      edge_load_host_(c, 0) = on ? Scalar(combos_[c].stress_nn(t_half)) : Scalar(0);
      edge_load_host_(c, 1) = on ? Scalar(combos_[c].stress_nt(t_half)) : Scalar(0);
      edge_load_host_(c, 2) = on ? Scalar(combos_[c].stress_nn(t_full)) : Scalar(0);
      edge_load_host_(c, 3) = on ? Scalar(combos_[c].stress_nt(t_full)) : Scalar(0);
    }
    Kokkos::deep_copy(exec_, edges_.load, edge_load_host_);
  }

  /// The (n, t) frames of the "outward" traction edges at tⁿ, t^{n+½}, t^{n+1} (CurvedEdges),
  /// from the boundary neighbours at xⁿ + τ vⁿ: the real fields at tⁿ, before step 2 moves them.
  void update_edge_frames() {
    if constexpr (Dim == 2) {
      if (edges_.size() == 0) return;
      const auto x = real_.positions();
      const auto v = real_.velocities();
      const auto edges = edges_;
      const Scalar half = Effects::moving_particles ? Scalar(0.5 * dt_) : Scalar(0);
      const Scalar full = Effects::moving_particles ? Scalar(dt_) : Scalar(0);
      Kokkos::parallel_for(
          "tsph::boundary::edge_frames", Kokkos::RangePolicy<ExecSpace>(exec_, 0, edges.size()),
          KOKKOS_LAMBDA(const int e) {
            const int p = edges.prev(e), q = edges.next(e);
            const Scalar tau[3] = {Scalar(0), half, full};
            for (int k = 0; k < 3; ++k) {
              Scalar nx, ny;
              edge_normal(x[0](p) + tau[k] * v[0](p), x[1](p) + tau[k] * v[1](p),
                          x[0](q) + tau[k] * v[0](q), x[1](q) + tau[k] * v[1](q), nx, ny);
              edges.frame(e, 2 * k) = nx;
              edges.frame(e, 2 * k + 1) = ny;
            }
          });
    }
  }

  /// Virtual positions (cell centroids) and volumes (cell measures); real volumes (method.md §6).
  /// With moving particles, a cell that inverts or degrades past the scene's quality bounds
  /// triggers a CGAL re-triangulation (2D); an inverted segment (1D) means particles crossed.
  void update_geometry() {
    Kokkos::Profiling::pushRegion("tsph::geometry");
    const int bad = cell_geometry();
    if (bad != INT_MAX) {
      if (Dim == 1 || mesh_fresh_) {
        Kokkos::Profiling::popRegion();
        throw GeometryFailure("at step " + std::to_string(step_) + " (t = " + std::to_string(t_) +
                              " s): virtual cell " + std::to_string(bad) + " of " + cell_text(bad) +
                              " is inverted or degenerate: real particles crossed");
      }
      retriangulate(bad);
      if (const int still = cell_geometry(); still != INT_MAX) {
        Kokkos::Profiling::popRegion();
        throw GeometryFailure(
            "at step " + std::to_string(step_) + " (t = " + std::to_string(t_) +
            " s): a degenerate cell remains after re-triangulation, virtual cell " +
            std::to_string(still) + " of " + cell_text(still) +
            ": real particles crossed or coincide");
      }
    }
    mesh_fresh_ = false;
    const auto vvol = virt_.volume();
    const auto rvol = real_.volume();
    const auto io = incident_offsets_;
    const auto inc = incident_;
    Kokkos::parallel_for(
        "tsph::geometry::real_volume", Kokkos::RangePolicy<ExecSpace>(exec_, 0, real_.size()),
        KOKKOS_LAMBDA(const int i) {
          Scalar v = 0;
          for (int k = io(i); k < io(i + 1); ++k) v += vvol(inc(k));
          rvol(i) = v / CORNERS;
        });
    exec_.fence();
    Kokkos::Profiling::popRegion();
  }

  /// Centroids and measures of the cells; returns the first cell that is inverted or past the
  /// quality bounds (INT_MAX: none). A fresh mesh records its measures as the reference.
  int cell_geometry() {
    const auto x = real_.positions();
    const auto vx = virt_.positions();
    const auto vvol = virt_.volume();
    const auto cells = cells_;
    const auto area0 = area0_;
    const auto weight = cell_weight_;
    const bool weighted = cell_weight_.extent(0) > 0;
    const bool fresh = mesh_fresh_;
    // The quality bounds trigger re-triangulation of cells that moving particles deformed; the
    // initial layout's own cells are measured against nothing (fixed particles never move;
    // build_initial_state refuses a moving-particle layout already past virtual.max_aspect).
    const bool initial = fresh && step_ == 0;
    const Scalar min_ratio = Scalar(scene_.virtuals.min_area_ratio);
    const Scalar max_aspect = Scalar(scene_.virtuals.max_aspect);
    int first = INT_MAX;
    Kokkos::parallel_reduce(
        "tsph::geometry::virtual", Kokkos::RangePolicy<ExecSpace>(exec_, 0, virt_.size()),
        KOKKOS_LAMBDA(const int c, int& worst) {
          captures(x, vx, cells, area0, weight, weighted, fresh, initial, min_ratio, max_aspect);
          Scalar measure;
          bool degraded = false;
          if constexpr (Dim == 1) {
            const int a = cells(c, 0), b = cells(c, 1);
            vx[0](c) = Scalar(0.5) * (x[0](a) + x[0](b));
            measure = x[0](b) - x[0](a);
            if (measure < 0) measure = -measure;
            if (fresh) area0(c) = measure;
            degraded = !(measure > 0);
          } else {
            const int a = cells(c, 0), b = cells(c, 1), d = cells(c, 2);
            for (int k = 0; k < Dim; ++k) vx[k](c) = (x[k](a) + x[k](b) + x[k](d)) / 3;
            const Scalar e1x = x[0](b) - x[0](a), e1y = x[1](b) - x[1](a);
            const Scalar e2x = x[0](d) - x[0](a), e2y = x[1](d) - x[1](a);
            measure = Scalar(0.5) * (e1x * e2y - e2x * e1y);
            if (fresh) area0(c) = measure;
            const Scalar l1 = e1x * e1x + e1y * e1y, l2 = e2x * e2x + e2y * e2y;
            const Scalar e3x = e2x - e1x, e3y = e2y - e1y, l3 = e3x * e3x + e3y * e3y;
            const Scalar lmax = l1 > l2 ? (l1 > l3 ? l1 : l3) : (l2 > l3 ? l2 : l3);
            // aspect = longest edge / its altitude = lmax² / (2 A)
            degraded =
                !(measure > 0) ||
                (!initial && (measure < min_ratio * area0(c) || lmax > max_aspect * 2 * measure));
          }
          vvol(c) = weighted ? measure * weight(c) : measure;
          if (degraded && c < worst) worst = c;
        },
        Kokkos::Min<int>(first));
    return first;
  }

  /// New Delaunay cells from the current real positions (CGAL, host), with the scene's rules.
  void retriangulate(int trigger) {
    if (!scene_.cracks.empty())
      throw RunFailure("at step " + std::to_string(step_) + ": virtual cell " +
                       std::to_string(trigger) +
                       " degraded; re-triangulating a cracked body is not supported yet");
    auto h = real_.to_host();
    std::vector<double> x(h.size()), y(h.size());
    for (std::size_t i = 0; i < h.size(); ++i) {
      x[i] = double(h.position(0)(i));
      y[i] = double(h.position(Dim - 1)(i));
    }
    // The body's outline, as the previous cells have it, stays the outline: a concave one is
    // not filled up to the convex hull (triangulation.hpp, outline_mesh).
    auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), facets_);
    std::vector<std::array<int, 2>> outline(hf.extent(0));
    for (std::size_t k = 0; k < hf.extent(0); ++k) outline[k] = {hf(k, 0), hf(k, 1)};
    Mesh mesh;
    try {
      mesh = outline_mesh(x, y, outline);
    } catch (const std::runtime_error& e) {
      throw GeometryFailure("at step " + std::to_string(step_) + " (t = " + std::to_string(t_) +
                            " s): virtual cell " + std::to_string(trigger) + " of " +
                            cell_text(trigger) +
                            " degraded, and re-triangulating fails: " + e.what());
    }
    log_.push_back("step " + std::to_string(step_) + " (t = " + std::to_string(t_) +
                   " s): cell " + std::to_string(trigger) +
                   " inverted or degraded; re-triangulated: " + std::to_string(mesh.cells.size()) +
                   " cells, " + std::to_string(mesh.dropped) + " dropped");
    set_mesh(mesh);
    ++retriangulations_;
  }

  void update_weights() {
    if constexpr (Dim == 2) {
      if (!scene_.cracks.empty()) {
        // Visibility criterion (§5.7): the same cracks, seen from either set.
        CrackVisibility<Scalar, Mem> to_v, to_r;
        to_v.n = to_r.n = int(scene_.cracks.size());
        for (int c = 0; c < to_v.n; ++c) {
          const auto& k = scene_.cracks[c];
          to_v.crack[c] = to_r.crack[c] = CrackSegment<Scalar>{
              Scalar(k.mouth[0]), Scalar(k.mouth[1]), Scalar(k.tip[0]), Scalar(k.tip[1])};
        }
        if (virtual_face_.extent(0) != virt_.size()) {
          virtual_face_ = Kokkos::View<int*, Mem>("tsph::virtual::face", virt_.size());
          virtual_crack_ = Kokkos::View<int*, Mem>("tsph::virtual::crack", virt_.size());
          Kokkos::deep_copy(virtual_crack_, -1);
        }
        to_v.tgt_face = to_r.src_face = virtual_face_;
        to_v.tgt_crack = to_r.src_crack = virtual_crack_;
        to_v.src_face = to_r.tgt_face = real_face_;
        to_v.src_crack = to_r.tgt_crack = real_crack_;
        weights_with(to_v, to_r);
        return;
      }
    }
    weights_with(AllVisible(), AllVisible());
  }

  template <class VisV, class VisR>
  void weights_with(const VisV& vis_v, const VisR& vis_r) {
    report(compute_pair_weights<Dim, Scalar>(exec_, virt_.positions(), virt_.size(),
                                             real_.positions(), real_.volume(), real_.size(),
                                             radius_, virtual_rule_, to_virtual_, vis_v,
                                             strategy_.pairs),
           virt_, "virtual");
    const auto r = compute_pair_weights<Dim, Scalar>(exec_, real_.positions(), real_.size(),
                                                     virt_.positions(), virt_.volume(),
                                                     virt_.size(), radius_, real_rule_, to_real_,
                                                     vis_r, strategy_.pairs);
    report(r, real_, "real");
    fpm_fallbacks_ = r.fpm_fallbacks;
  }

  void report(const WeightReport& r, const Set& set, const char* which) const {
    if (r.singular_target < 0) return;
    auto h = set.to_host();
    throw GeometryFailure(
        std::string("at step ") + std::to_string(step_) + ": the correction matrix of " + which +
            " particle " + std::to_string(r.singular_target) + " at " +
            position_text(h, r.singular_target) + " is singular or badly conditioned (" +
            std::to_string(r.singular_neighbours) +
            " neighbours): raise kernel.support_ratio or check the particle layout",
        "kernel.support_ratio");
  }

  /// Runs add(sums, source, a, g̃) over every pair of every target, then finish(target, sums),
  /// with the strategy's pair source and loop policy (pair_sources.hpp).
  template <class Add, class Finish>
  void for_targets(const char* name, const PairWeights<Dim, Scalar, Mem>& w, std::size_t n,
                   const Add& add, const Finish& finish) const {
    switch (strategy_.pairs) {
      case PairStrategy::Cached: return for_targets_with(name, w.cached(), n, add, finish);
      case PairStrategy::Recomputed: return for_targets_with(name, w.recomputed(), n, add, finish);
      case PairStrategy::CellWalk: return for_targets_with(name, w.cell_walk(), n, add, finish);
    }
  }

  template <class Pairs, class Add, class Finish>
  void for_targets_with(const char* name, const Pairs& pairs, std::size_t n, const Add& add,
                        const Finish& finish) const {
    using Sums = PairSums<Dim, Scalar>;
    if constexpr (Pairs::has_range) {
      if (strategy_.policy == LoopPolicy::Team) {
        using Policy = Kokkos::TeamPolicy<ExecSpace>;
        const int lanes = std::min(32, Policy::vector_length_max());
        Kokkos::parallel_for(
            name, Policy(exec_, int(n), 1, lanes),
            KOKKOS_LAMBDA(const typename Policy::member_type& m) {
              const int t = m.league_rank();
              const auto T = pairs.target(t);
              Sums s;
              Kokkos::parallel_reduce(
                  Kokkos::ThreadVectorRange(m, pairs.begin(t), pairs.end(t)),
                  [&](const std::int64_t p, Sums& acc) {
                    pairs.pair(T, p, [&](int j, Scalar a, const Scalar(&g)[Dim]) { add(acc, j, a, g); });
                  },
                  s);
              Kokkos::single(Kokkos::PerThread(m), [&]() { finish(t, s); });
            });
        return;
      }
    }
    Kokkos::parallel_for(
        name, Kokkos::RangePolicy<ExecSpace>(exec_, 0, n), KOKKOS_LAMBDA(const int t) {
          Sums s;
          pairs.for_each(t, [&](int j, Scalar a, const Scalar(&g)[Dim]) { add(s, j, a, g); });
          finish(t, s);
        });
  }

  /// The scene's tip filter ([tip_filter], method.md §9): targets, weights and the components
  /// it must leave alone, from the reference positions and the boundary prescriptions.
  void plan_tip_filter(const Scene& scene, const InitialState& init) {
    const TipFilterOptions& o = scene.tip_filter;
    if (!o.enabled || Dim != 2) return;
    const auto keep_bits = [&](int i) {
      const int c = init.combination[std::size_t(i)];
      int bits = 0;
      if (c < 0) return bits;
      for (int q = 0; q < COMPONENTS; ++q) {
        if (!ComponentField<Dim>::in_dim(q) || !(combos_[std::size_t(c)].mask & (1 << q))) continue;
        const int f = ComponentField<Dim>::index(q);
        bits |= 1 << (ComponentField<Dim>::is_velocity(q) ? f : Dim + f);
      }
      return bits;
    };
    tip_filter_ = TipFilter<Dim, Scalar, Mem>::plan(
        o.tips, o.ahead, 0.25 * scene.min_spacing(),
        scene.tip_filter_radius(), o.strength, o.every, o.velocity,
        o.stress, o.stress_increment, init.x, init.y, virt_.size(), keep_bits);
    if (o.order > 2 && Effects::moving_particles)
      throw std::invalid_argument(
          "tip_filter.order = " + std::to_string(o.order) +
          ": orders above 2 need fixed particles (the halo of D's powers is planned once from "
          "the pairs and cells); drop the moving-particles effect or use order = 2");
    const auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), to_real_.list.offsets);
    const auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), to_real_.list.indices);
    const auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), cells_);
    tip_filter_.plan_order(o.order / 2, off, nb, hc, real_.size());
  }

  /// [tip_faces]: each tip's real particle (the nearest to tip_m, within half a spacing) and the
  /// stress components that are its traction on the crack line; the initial positions, which
  /// decide "behind the tip" for every mesh the run uses (so a resumed run plans the same).
  void resolve_tip_faces(const Scene& scene, const InitialState& init) {
    const auto& o = scene.tip_faces;
    if (!o.enabled || Dim != 2) return;
    tip_faces_x0_ = init.x;
    tip_faces_y0_ = init.y;
    for (std::size_t t = 0; t < o.tips.size(); ++t) {
      const auto [best, distance] = nearest_particle(init, o.tips[t]);
      if (!(distance <= 0.5 * scene.min_spacing()))
        throw std::invalid_argument(
            "tip_faces.tip_m = [" + std::to_string(o.tips[t][0]) + ", " +
            std::to_string(o.tips[t][1]) + "]: no real particle within half a spacing of it (" +
            "the nearest is " + std::to_string(distance) + " m away)");
      tip_faces_particle_.push_back(best);
      tip_faces_ahead_.push_back(o.ahead[t]);
      // n ⟂ the crack line: σ_nn and σ_nt are the traction the faces carry (zero).
      tip_faces_zero_.push_back(o.ahead[t][0] != 0 ? (1 << voigt::YY) | (1 << voigt::XY)
                                                   : (1 << voigt::XX) | (1 << voigt::XY));
    }
  }

  /// The cells that see a tip as part of the faces: the tip is a vertex and the centroid (at the
  /// initial positions) lies behind it. Per cell: the tip's vertex slot (-1: none) and the mask
  /// of the stress components taken as 0 there.
  void plan_tip_faces(const Mesh& mesh) {
    const std::size_t nc = tip_faces_particle_.empty() ? 0 : mesh.cells.size();
    tip_slot_ = Kokkos::View<int*, Mem>("tsph::tip_faces::slot", nc);
    tip_zero_ = Kokkos::View<int*, Mem>("tsph::tip_faces::zero", nc);
    tip_face_cells_.clear();
    if (nc == 0) return;
    auto hs = Kokkos::create_mirror_view(tip_slot_);
    auto hz = Kokkos::create_mirror_view(tip_zero_);
    for (std::size_t c = 0; c < nc; ++c) {
      hs(c) = -1;
      hz(c) = 0;
      const auto& v = mesh.cells[c];
      const double cx = (tip_faces_x0_[v[0]] + tip_faces_x0_[v[1]] + tip_faces_x0_[v[2]]) / 3;
      const double cy = (tip_faces_y0_[v[0]] + tip_faces_y0_[v[1]] + tip_faces_y0_[v[2]]) / 3;
      for (std::size_t t = 0; t < tip_faces_particle_.size(); ++t) {
        const int p = tip_faces_particle_[t];
        const double along = (cx - tip_faces_x0_[p]) * tip_faces_ahead_[t][0] +
                             (cy - tip_faces_y0_[p]) * tip_faces_ahead_[t][1];
        for (int q = 0; q < CORNERS; ++q) {
          if (v[q] != p || !(along < 0)) continue;
          if (hs(c) >= 0)
            throw std::invalid_argument("tip_faces: two crack tips are vertices of cell " +
                                        std::to_string(c));
          hs(c) = q;
          hz(c) = tip_faces_zero_[t];
          tip_face_cells_.push_back(int(c));
        }
      }
    }
    Kokkos::deep_copy(tip_slot_, hs);
    Kokkos::deep_copy(tip_zero_, hz);
  }

  /// One application of the tip filter every tip_filter.every steps; nothing without one.
  void filter_tip() {
    if (!tip_filter_.enabled() || (step_ + 1) % tip_filter_.every != 0) return;
    if (tip_filter_.cell_mean.extent(0) != virt_.size())  // re-triangulated
      tip_filter_.cell_mean = Kokkos::View<Scalar**, Mem>("tsph::tip_filter::cell_mean",
                                                          virt_.size(), Dim + NS);
    tip_filter_.apply(exec_, real_.velocities(), real_.stresses(), cells_, to_real_);
  }

  /// time.position_relaxation = α > 0 (moving particles): one sweep that removes the fraction α
  /// of the real particles' non-affine displacement (engine/tsph/position_relaxation.hpp).
  void relax_positions() {
    if (!relax_.enabled()) return;
    relax_.apply(exec_, real_.positions(), disp_, cells_, incident_offsets_, incident_,
                 real_.group(), mask_);
  }

  /// Step 1: real at tⁿ → virtual at t^{n+½} (method.md §4).
  void step1() {
    const auto rv = real_.velocities();
    const auto rs = real_.stresses();
    const auto rm = real_.mass();
    const auto rvol = real_.volume();
    const auto vv = virt_.velocities();
    const auto vs = virt_.stresses();
    const auto bg = to_virtual_.big_g;
    const auto cells = cells_;
    const auto law = law_;
    const bool vertex_values = vertex_values_;
    const bool tip_faces = tip_slot_.extent(0) > 0;
    const auto tip_slot = tip_slot_;
    const auto tip_zero = tip_zero_;
    const Scalar tau = Scalar(0.5 * dt_);
    using Sums = PairSums<Dim, Scalar>;
    const auto add = KOKKOS_LAMBDA(Sums & s, const int j, const Scalar a, const Scalar(&g)[Dim]) {
      for (int d = 0; d < Dim; ++d) {
        const Scalar f = rv[d](j);
        s.fv[d] += a * f;
        for (int b = 0; b < Dim; ++b) s.gv[d][b] += g[b] * f;
      }
      for (int c = 0; c < NS; ++c) {
        const Scalar f = rs[c](j);
        s.fs[c] += a * f;
        for (int b = 0; b < Dim; ++b) s.gs[c][b] += g[b] * f;
      }
      s.frho += a * rm(j) / rvol(j);
    };
    const auto finish = KOKKOS_LAMBDA(const int k, Sums sums) {
          auto& fv = sums.fv;
          auto& fs = sums.fs;
          auto& frho = sums.frho;
          auto& gv = sums.gv;
          auto& gs = sums.gs;
          if (vertex_values) {  // linear-exact value at a cell centroid: the vertex average
            for (int d = 0; d < Dim; ++d) fv[d] = 0;
            for (int c = 0; c < NS; ++c) fs[c] = 0;
            frho = 0;
            // [tip_faces]: behind a crack tip the cell sees the tip's traction as the faces'
            // (zero), not its singular value.
            const int ts = tip_faces ? tip_slot(k) : -1;
            const int tz = ts >= 0 ? tip_zero(k) : 0;
            for (int q = 0; q < CORNERS; ++q) {
              const int j = cells(k, q);
              for (int d = 0; d < Dim; ++d) fv[d] += rv[d](j) / CORNERS;
              for (int c = 0; c < NS; ++c)
                if (q != ts || !((tz >> c) & 1)) fs[c] += rs[c](j) / CORNERS;
              frho += rm(j) / rvol(j) / CORNERS;
            }
          }
          Scalar L[Dim][Dim], gsd[NS][Dim], div[Dim];
          for (int a = 0; a < Dim; ++a)
            for (int b = 0; b < Dim; ++b) L[a][b] = gv[a][b] - fv[a] * bg[b](k);
          for (int c = 0; c < NS; ++c)
            for (int b = 0; b < Dim; ++b) gsd[c][b] = gs[c][b] - fs[c] * bg[b](k);
          stress_divergence<Dim, Scalar>(gsd, div);
          Scalar v[Dim], s[NS];
          for (int d = 0; d < Dim; ++d) v[d] = fv[d];
          for (int c = 0; c < NS; ++c) s[c] = fs[c];
          taylor_update<Dim, Scalar, Effects::jaumann>(law, L, div, 1 / frho, fs, tau, v, s);
          for (int d = 0; d < Dim; ++d) vv[d](k) = v[d];
          for (int c = 0; c < NS; ++c) vs[c](k) = s[c];
        };
    for_targets("tsph::taylor::step1", to_virtual_, virt_.size(), add, finish);
  }

  /// Step 2: virtual at t^{n+½} → real at tⁿ⁺¹, prescribed values, positions (method.md §4-§6).
  void step2() {
    const auto rx = real_.positions();
    const auto rv = real_.velocities();
    const auto rs = real_.stresses();
    const auto rm = real_.mass();
    const auto rvol = real_.volume();
    const auto grp = real_.group();
    const auto vv = virt_.velocities();
    const auto vs = virt_.stresses();
    const auto bg = to_real_.big_g;
    const auto mask = mask_;
    const auto traction = traction_;
    const auto edges = edges_;
    const bool midpoint = scene_.time.midpoint_geometry;
    const bool field = scene_.time.field_advection;
    const auto half = at_half_;
    const auto full = at_full_;
    const auto disp = disp_;
    const auto law = law_;
    const Scalar nu_bar = nu_bar_, e_bar = e_bar_;
    const Scalar dt = Scalar(dt_);
    using Sums = PairSums<Dim, Scalar>;
    const auto add = KOKKOS_LAMBDA(Sums & s, const int k, const Scalar a, const Scalar(&g)[Dim]) {
      for (int d = 0; d < Dim; ++d) {
        const Scalar f = vv[d](k);
        s.fv[d] += a * f;
        for (int b = 0; b < Dim; ++b) s.gv[d][b] += g[b] * f;
      }
      for (int c = 0; c < NS; ++c) {
        const Scalar f = vs[c](k);
        s.fs[c] += a * f;
        for (int b = 0; b < Dim; ++b) s.gs[c][b] += g[b] * f;
      }
    };
    const auto finish = KOKKOS_LAMBDA(const int i, Sums sums) {
          captures(traction, nu_bar, e_bar, full, rx, edges, midpoint, dt, field);
          auto& fv = sums.fv;
          auto& fs = sums.fs;
          auto& gv = sums.gv;
          auto& gs = sums.gs;
          const int combo = grp(i);
          const int m = combo >= 0 ? mask(combo) : 0;
          // §5.2: prescribed values at t^{n+½} stand for f_I.
          for (int q = 0; q < COMPONENTS; ++q) {
            if (!(m & (1 << q)) || !ComponentField<Dim>::in_dim(q)) continue;
            if (ComponentField<Dim>::is_velocity(q))
              fv[ComponentField<Dim>::index(q)] = half(combo, q);
            else
              fs[ComponentField<Dim>::index(q)] = half(combo, q);
          }
          if constexpr (Dim == 2)
            if (combo >= 0 && traction(combo) == BoundaryCombination::OUTWARD)
              edges.at_half(i, combo, fs);
          Scalar L[Dim][Dim], gsd[NS][Dim], div[Dim];
          for (int a = 0; a < Dim; ++a)
            for (int b = 0; b < Dim; ++b) L[a][b] = gv[a][b] - fv[a] * bg[b](i);
          for (int c = 0; c < NS; ++c)
            for (int b = 0; b < Dim; ++b) gsd[c][b] = gs[c][b] - fs[c] * bg[b](i);
          if constexpr (Effects::moving_particles)
            if (midpoint) to_midpoint_geometry<Dim, Scalar>(L, gsd, dt);
          stress_divergence<Dim, Scalar>(gsd, div);
          Scalar v_old[Dim], s_old[NS], v[Dim], s[NS];
          for (int d = 0; d < Dim; ++d) v[d] = v_old[d] = rv[d](i);
          for (int c = 0; c < NS; ++c) s[c] = s_old[c] = rs[c](i);
          taylor_update<Dim, Scalar, Effects::jaumann>(law, L, div, rvol(i) / rm(i), fs, dt, v, s);
          if constexpr (Dim == 2) {
            // §5.4 traction edge: σ_tt by the constrained law, since d_nn is not computable.
            const int axis = combo >= 0 ? traction(combo) : -1;
            if (axis == BoundaryCombination::OUTWARD) {
              edges.at_full(i, combo, s_old, L, nu_bar, e_bar, dt, s);
            } else if (axis >= 0) {
              const int nn = axis == 0 ? voigt::XX : voigt::YY;
              const int tt = axis == 0 ? voigt::YY : voigt::XX;
              const int tt_comp = int(Component::StressXX) + tt;
              const int nn_comp = int(Component::StressXX) + nn;
              if (!(m & (1 << tt_comp))) {
                const Scalar snn = (m & (1 << nn_comp)) ? full(combo, nn_comp) : s[nn];
                const int t_axis = 1 - axis;
                s[tt] = s_old[tt] + nu_bar * (snn - s_old[nn]) + dt * e_bar * L[t_axis][t_axis];
              }
            }
          }
          // §5.3: overwrite the prescribed components at t^{n+1}.
          for (int q = 0; q < COMPONENTS; ++q) {
            if (!(m & (1 << q)) || !ComponentField<Dim>::in_dim(q)) continue;
            if (ComponentField<Dim>::is_velocity(q))
              v[ComponentField<Dim>::index(q)] = full(combo, q);
            else
              s[ComponentField<Dim>::index(q)] = full(combo, q);
          }
          for (int d = 0; d < Dim; ++d) rv[d](i) = v[d];
          for (int c = 0; c < NS; ++c) rs[c](i) = s[c];
          // §6: u and (moving particles) x advance by Δt ½(vⁿ + vⁿ⁺¹), or with
          // time.advection = "field" by Δt f_I (the virtual velocities' value here at t^{n+½},
          // prescribed components included); fused here, since step 2 reads no real positions.
          for (int d = 0; d < Dim; ++d) {
            const Scalar dx = field ? dt * fv[d] : dt * Scalar(0.5) * (v_old[d] + v[d]);
            disp[d](i) += dx;
            if constexpr (Effects::moving_particles) rx[d](i) += dx;
          }
        };
    for_targets("tsph::taylor::step2", to_real_, real_.size(), add, finish);
  }

 private:
  Scene scene_;
  ExecSpace exec_;
  double dt_ = 0, t_ = 0, t0_ = 0;
  mutable SumScratch<ExecSpace> sum_scratch_;  // the block sums of energy() and boundary_power()
  long step_ = 0;
  Elasticity<Dim, Scalar> law_;
  Scalar nu_bar_ = 0, e_bar_ = 0, radius_ = 0;
  ValueRule real_rule_ = ValueRule::Fpm, virtual_rule_ = ValueRule::Shepard;
  bool vertex_values_ = true;
  int fpm_fallbacks_ = 0;
  std::vector<std::string> log_;
  int retriangulations_ = 0;
  LoopStrategy strategy_;
  bool mesh_fresh_ = true;
  Field area0_;

  Set real_, virt_;
  Kokkos::Array<Field, Dim> disp_;
  Kokkos::View<int* [3], Mem> cells_;
  Kokkos::View<int* [3], Mem> facets_;  // boundary_facets() of the cells
  Field cell_weight_;  // Mesh::weight (empty: all 1)
  Kokkos::View<int*, Mem> incident_offsets_, incident_;
  Kokkos::View<int*, Mem> real_face_, real_crack_, virtual_face_, virtual_crack_;
  PairWeights<Dim, Scalar, Mem> to_virtual_, to_real_;
  TipFilter<Dim, Scalar, Mem> tip_filter_;
  PositionRelaxation<Dim, Scalar, Mem> relax_;  // time.position_relaxation
  std::vector<int> tip_faces_particle_, tip_faces_zero_, tip_face_cells_;
  std::vector<std::array<double, 2>> tip_faces_ahead_;
  std::vector<double> tip_faces_x0_, tip_faces_y0_;
  Kokkos::View<int*, Mem> tip_slot_, tip_zero_;  // per cell ([tip_faces]; empty without)
  std::vector<BoundaryCombination> combos_;
  Kokkos::View<int*, Mem> mask_, traction_;
  Kokkos::View<Scalar* [COMPONENTS], Mem> at_half_, at_full_;
  typename Kokkos::View<Scalar* [COMPONENTS], Mem>::HostMirror at_half_host_, at_full_host_;
  CurvedEdges<Scalar, Mem> edges_;
  typename Kokkos::View<Scalar* [4], Mem>::HostMirror edge_load_host_;
};

}  // namespace tsph
