#pragma once
// Two baselines for the stability suite (docs/results/stability/tensile.md), run from the same
// scene and initial state as tsph::Solver so the three schemes can be compared side by side:
//
// - ClassicSph: single-set SPH, the symmetric momentum equation
//     dv_I/dt = Σ_J m_J (σ_I/ρ_I² + σ_J/ρ_J²)·∇_I W_IJ
//   with the uncorrected cubic spline (kernels/tsph/kernels/cubic_spline.hpp, R = κΔx as in the
//   engine), L_I = Σ_J (m_J/ρ_J)(v_J − v_I) ⊗ ∇_I W_IJ, dσ/dt = De:d − S (Jaumann if the scene
//   asks), dρ/dt = −ρ tr L. Tensile-unstable (Swegle et al. 1995) when σ W'' > 0 at the neighbour
//   distance: with κ = 2.4 (h = 1.2Δx) W'' > 0 at r = Δx, so in tension. Time integration:
//   leapfrog, kick–drift–kick: v^{n+½} = vⁿ + ½Δt aⁿ; x^{n+1} = xⁿ + Δt v^{n+½};
//   σ^{n+1}, ρ^{n+1} from L(v^{n+½}) on the neighbour list at xⁿ; a^{n+1} at x^{n+1};
//   v^{n+1} = v^{n+½} + ½Δt a^{n+1}. Leapfrog, not the two-stage Taylor update, because the
//   two-stage (midpoint) update of a purely central operator amplifies every mode
//   (|G|² = 1 + (CŠ)⁴/4), which would mix an integrator instability into the comparison.
// - CollocatedTsph: the Taylor two-step update of docs/method.md §4 with the virtual set equal to
// the
//   real set: step 1 real → real at t^{n+½}, step 2 (half-step fields) → real at t^{n+1}, both
//   with the corrected gradient (kernels/tsph/kernels/corrected_operators.hpp) and f_I = the
//   particle's own value (exactly linear-exact: the target is a source). Volumes follow dΩ/dt = Ω
//   tr d (there are no cells), masses fixed, ρ = m/Ω; positions as the engine (docs/method.md §6).
//
// Both take the prescribed components (velocity and stress) of the initial state's boundary
// combinations, overwriting them after each stage; traction edges (§5.4) and cracks are not
// supported (the tensile scenes have neither). `host_state` gathers any of the three schemes
// into the same host struct, and `tensile_sample` computes the suite's diagnostics from it.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "tsph/cell_list.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/kernels/corrected_operators.hpp"
#include "tsph/kernels/cubic_spline.hpp"
#include "tsph/kernels/elasticity.hpp"
#include "tsph/kernels/taylor_step.hpp"
#include "tsph/kernels/voigt.hpp"
#include "tsph/pair_weights.hpp"
#include "tsph/scene.hpp"
#include "tsph/solver.hpp"

namespace tsph::baseline {

template <int Dim, class Scalar>
Elasticity<Dim, Scalar> elasticity_of(const Material& m) {
  if (m.model == MaterialModel::Bar1D)
    return Elasticity<Dim, Scalar>::bar(Scalar(m.youngs_modulus));
  if (m.model == MaterialModel::PlaneStress)
    return Elasticity<Dim, Scalar>::plane_stress(Scalar(m.youngs_modulus), Scalar(m.poisson_ratio));
  return Elasticity<Dim, Scalar>::plane_strain(Scalar(m.youngs_modulus), Scalar(m.poisson_ratio));
}

/// The prescribed components of an initial state's boundary combinations, on the device:
/// per combination a mask and the values at the time of the last `at`.
template <int Dim, class Scalar, class ExecSpace>
class Prescriptions {
 public:
  using Mem = typename ExecSpace::memory_space;
  static constexpr int NS = voigt_size(Dim);

  Prescriptions() = default;
  explicit Prescriptions(const InitialState& init) : combos_(init.combinations) {
    for (const auto& c : combos_)
      if (c.traction_axis >= 0)
        throw std::invalid_argument("tsph::baseline: traction edges are not supported");
    const std::size_t n = init.size(), nc = std::max<std::size_t>(1, combos_.size());
    combo_ = Kokkos::View<int*, Mem>("tsph::baseline::combo", n);
    mask_ = Kokkos::View<int*, Mem>("tsph::baseline::mask", nc);
    values_ = Kokkos::View<Scalar* [COMPONENTS], Mem>("tsph::baseline::values", nc);
    host_values_ = Kokkos::create_mirror_view(values_);
    auto hc = Kokkos::create_mirror_view(combo_);
    auto hm = Kokkos::create_mirror_view(mask_);
    for (std::size_t i = 0; i < n; ++i) hc(i) = init.combination[i];
    for (std::size_t c = 0; c < combos_.size(); ++c) hm(c) = combos_[c].mask;
    Kokkos::deep_copy(combo_, hc);
    Kokkos::deep_copy(mask_, hm);
  }

  /// Evaluates the time functions at t (host) and uploads them.
  void at(const ExecSpace& exec, double t) {
    for (std::size_t c = 0; c < combos_.size(); ++c)
      for (int k = 0; k < COMPONENTS; ++k)
        host_values_(c, k) = combos_[c].prescribes(Component(k)) ? Scalar(combos_[c].f[k](t)) : 0;
    Kokkos::deep_copy(exec, values_, host_values_);
  }

  /// Overwrites the prescribed velocity (and, with `stress`, stress) components.
  void impose(const ExecSpace& exec, const Kokkos::Array<Kokkos::View<Scalar*, Mem>, Dim>& v,
              const Kokkos::Array<Kokkos::View<Scalar*, Mem>, NS>& s, bool velocity,
              bool stress) const {
    if (combos_.empty()) return;
    const auto combo = combo_;
    const auto mask = mask_;
    const auto val = values_;
    Kokkos::parallel_for(
        "tsph::baseline::impose", Kokkos::RangePolicy<ExecSpace>(exec, 0, combo.extent(0)),
        KOKKOS_LAMBDA(const int i) {
          const int c = combo(i);
          if (c < 0) return;
          const int m = mask(c);
          for (int q = 0; q < COMPONENTS; ++q) {
            if (!(m & (1 << q))) continue;
            const bool is_v = q <= int(Component::VelocityY);
            const int f = is_v ? q : q - int(Component::StressXX);
            if (Dim == 1 && f > 0) continue;
            if (is_v && velocity) v[f](i) = val(c, q);
            if (!is_v && stress) s[f](i) = val(c, q);
          }
        });
  }

 private:
  std::vector<BoundaryCombination> combos_;
  Kokkos::View<int*, Mem> combo_, mask_;
  Kokkos::View<Scalar* [COMPONENTS], Mem> values_;
  typename Kokkos::View<Scalar* [COMPONENTS], Mem>::HostMirror host_values_;
};

/// The fields a baseline carries, with the initial state's values.
template <int Dim, class Scalar, class Mem>
struct Fields {
  static constexpr int NS = voigt_size(Dim);
  using View = Kokkos::View<Scalar*, Mem>;
  Kokkos::Array<View, Dim> x, v;
  Kokkos::Array<View, NS> s;
  View m, rho, vol;

  explicit Fields(const InitialState& init, const std::string& name) {
    const std::size_t n = init.size();
    for (int d = 0; d < Dim; ++d) {
      x[d] = View(name + "::x", n);
      v[d] = View(name + "::v", n);
    }
    for (int c = 0; c < NS; ++c) s[c] = View(name + "::s", n);
    m = View(name + "::m", n);
    rho = View(name + "::rho", n);
    vol = View(name + "::vol", n);
    std::array<typename View::HostMirror, Dim> hx, hv;
    std::array<typename View::HostMirror, NS> hs;
    for (int d = 0; d < Dim; ++d) {
      hx[d] = Kokkos::create_mirror_view(x[d]);
      hv[d] = Kokkos::create_mirror_view(v[d]);
    }
    for (int c = 0; c < NS; ++c) hs[c] = Kokkos::create_mirror_view(s[c]);
    auto hm = Kokkos::create_mirror_view(m), hr = Kokkos::create_mirror_view(rho);
    auto ho = Kokkos::create_mirror_view(vol);
    const int stress0 = int(Component::StressXX);
    const int voigt_component[3] = {stress0, stress0 + 1, stress0 + 2};
    for (std::size_t i = 0; i < n; ++i) {
      hx[0](i) = Scalar(init.x[i]);
      if constexpr (Dim == 2) hx[1](i) = Scalar(init.y[i]);
      for (int d = 0; d < Dim; ++d) hv[d](i) = Scalar(init.field[d][i]);
      for (int c = 0; c < NS; ++c) hs[c](i) = Scalar(init.field[voigt_component[c]][i]);
      hm(i) = Scalar(init.mass[i]);
      ho(i) = Scalar(init.volume[i]);
      hr(i) = Scalar(init.mass[i] / init.volume[i]);
    }
    for (int d = 0; d < Dim; ++d) {
      Kokkos::deep_copy(x[d], hx[d]);
      Kokkos::deep_copy(v[d], hv[d]);
    }
    for (int c = 0; c < NS; ++c) Kokkos::deep_copy(s[c], hs[c]);
    Kokkos::deep_copy(m, hm);
    Kokkos::deep_copy(rho, hr);
    Kokkos::deep_copy(vol, ho);
  }
};

// ---- classic SPH ------------------------------------------------------------------------------

template <int Dim, class Scalar, bool Jaumann, class ExecSpace>
class ClassicSph {
 public:
  using Mem = typename ExecSpace::memory_space;
  using View = Kokkos::View<Scalar*, Mem>;
  static constexpr int NS = voigt_size(Dim);

  ClassicSph(const Scene& scene, const InitialState& init, double dt, ExecSpace exec = ExecSpace())
      : exec_(exec), dt_(dt), f_(init, "tsph::classic"), bc_(init) {
    law_ = elasticity_of<Dim, Scalar>(scene.material);
    radius_ = Scalar(scene.support_radius());
    for (int d = 0; d < Dim; ++d) acc_[d] = View("tsph::classic::a", init.size());
    bc_.at(exec_, 0.0);
    bc_.impose(exec_, f_.v, f_.s, true, true);
    neighbours();
    acceleration();
  }

  void step() {
    const double t_half = (double(step_) + 0.5) * dt_, t_full = double(step_ + 1) * dt_;
    const Scalar half = Scalar(0.5 * dt_), dt = Scalar(dt_);
    kick(half);
    bc_.at(exec_, t_half);
    bc_.impose(exec_, f_.v, f_.s, true, false);
    // Stress and density from the half-step velocity, on the neighbour list at xⁿ.
    stress_update(dt);
    const auto x = f_.x;
    const auto v = f_.v;
    Kokkos::parallel_for(
        "tsph::classic::drift", Kokkos::RangePolicy<ExecSpace>(exec_, 0, size()),
        KOKKOS_LAMBDA(const int i) {
          for (int d = 0; d < Dim; ++d) x[d](i) += dt * v[d](i);
        });
    bc_.at(exec_, t_full);
    bc_.impose(exec_, f_.v, f_.s, false, true);
    neighbours();
    acceleration();
    kick(half);
    bc_.impose(exec_, f_.v, f_.s, true, false);
    exec_.fence();
    t_ = t_full;
    ++step_;
  }

  double time() const { return t_; }
  std::size_t size() const { return f_.m.extent(0); }
  const Fields<Dim, Scalar, Mem>& fields() const { return f_; }

  // Public only because nvcc's device lambdas may not sit in private member functions.
  void neighbours() {
    list_ = find_neighbours<Dim, Scalar>(exec_, f_.x, size(), f_.x, size(), radius_);
  }

  void kick(Scalar tau) {
    const auto v = f_.v;
    const auto a = acc_;
    Kokkos::parallel_for(
        "tsph::classic::kick", Kokkos::RangePolicy<ExecSpace>(exec_, 0, size()),
        KOKKOS_LAMBDA(const int i) {
          for (int d = 0; d < Dim; ++d) v[d](i) += tau * a[d](i);
        });
  }

  /// a_I = Σ_J m_J (σ_I/ρ_I² + σ_J/ρ_J²)·∇_I W_IJ.
  void acceleration() {
    const auto x = f_.x;
    const auto s = f_.s;
    const auto m = f_.m;
    const auto rho = f_.rho;
    const auto a = acc_;
    const auto off = list_.offsets;
    const auto idx = list_.indices;
    const CubicSpline<Dim, Scalar> kernel(radius_);
    Kokkos::parallel_for(
        "tsph::classic::acceleration", Kokkos::RangePolicy<ExecSpace>(exec_, 0, size()),
        KOKKOS_LAMBDA(const int i) {
          Scalar acc[Dim] = {};
          const Scalar ri2 = 1 / (rho(i) * rho(i));
          for (std::int64_t p = off(i); p < off(i + 1); ++p) {
            const int j = idx(p);
            if (j == i) continue;
            Scalar dx[Dim], r2 = 0;
            for (int d = 0; d < Dim; ++d) {
              dx[d] = x[d](j) - x[d](i);
              r2 += dx[d] * dx[d];
            }
            Scalar g[Dim];
            kernel.gradient(dx, Kokkos::Experimental::sqrt(r2), g);
            const Scalar rj2 = 1 / (rho(j) * rho(j));
            for (int aa = 0; aa < Dim; ++aa)
              for (int b = 0; b < Dim; ++b) {
                const int c = voigt_index<Dim>(aa, b);
                acc[aa] += m(j) * (s[c](i) * ri2 + s[c](j) * rj2) * g[b];
              }
          }
          for (int d = 0; d < Dim; ++d) a[d](i) = acc[d];
        });
  }

  /// σ += Δt (De:d − S), ρ −= Δt ρ tr L, with L from the (half-step) velocities.
  void stress_update(Scalar dt) {
    const auto x = f_.x;
    const auto v = f_.v;
    const auto s = f_.s;
    const auto m = f_.m;
    const auto rho = f_.rho;
    const auto off = list_.offsets;
    const auto idx = list_.indices;
    const auto law = law_;
    const CubicSpline<Dim, Scalar> kernel(radius_);
    Kokkos::parallel_for(
        "tsph::classic::stress", Kokkos::RangePolicy<ExecSpace>(exec_, 0, size()),
        KOKKOS_LAMBDA(const int i) {
          Scalar L[Dim][Dim] = {};
          for (std::int64_t p = off(i); p < off(i + 1); ++p) {
            const int j = idx(p);
            if (j == i) continue;
            Scalar dx[Dim], r2 = 0;
            for (int d = 0; d < Dim; ++d) {
              dx[d] = x[d](j) - x[d](i);
              r2 += dx[d] * dx[d];
            }
            Scalar g[Dim];
            kernel.gradient(dx, Kokkos::Experimental::sqrt(r2), g);
            const Scalar w = m(j) / rho(j);
            for (int aa = 0; aa < Dim; ++aa)
              for (int b = 0; b < Dim; ++b) L[aa][b] += w * (v[aa](j) - v[aa](i)) * g[b];
          }
          Scalar si[NS], unused_v[Dim] = {}, zero[Dim] = {};
          for (int c = 0; c < NS; ++c) si[c] = s[c](i);
          Scalar out[NS];
          for (int c = 0; c < NS; ++c) out[c] = si[c];
          taylor_update<Dim, Scalar, Jaumann>(law, L, zero, Scalar(1), si, dt, unused_v, out);
          for (int c = 0; c < NS; ++c) s[c](i) = out[c];
          Scalar tr = 0;
          for (int d = 0; d < Dim; ++d) tr += L[d][d];
          rho(i) -= dt * rho(i) * tr;
        });
  }

  ExecSpace exec_;
  double dt_, t_ = 0;
  long step_ = 0;
  Fields<Dim, Scalar, Mem> f_;
  Prescriptions<Dim, Scalar, ExecSpace> bc_;
  Elasticity<Dim, Scalar> law_;
  Scalar radius_ = 0;
  Kokkos::Array<View, Dim> acc_;
  NeighbourList<Mem> list_;
};

// ---- collocated TSPH --------------------------------------------------------------------------

template <int Dim, class Scalar, bool MovingParticles, bool Jaumann, class ExecSpace>
class CollocatedTsph {
 public:
  using Mem = typename ExecSpace::memory_space;
  using View = Kokkos::View<Scalar*, Mem>;
  static constexpr int NS = voigt_size(Dim);

  CollocatedTsph(const Scene& scene, const InitialState& init, double dt,
                 ExecSpace exec = ExecSpace())
      : exec_(exec), dt_(dt), f_(init, "tsph::collocated"), bc_(init) {
    law_ = elasticity_of<Dim, Scalar>(scene.material);
    radius_ = Scalar(scene.support_radius());
    for (int d = 0; d < Dim; ++d) hv_[d] = View("tsph::collocated::v_half", init.size());
    for (int c = 0; c < NS; ++c) hs_[c] = View("tsph::collocated::s_half", init.size());
    bc_.at(exec_, 0.0);
    bc_.impose(exec_, f_.v, f_.s, true, true);
    weights();
  }

  void step() {
    const double t_half = (double(step_) + 0.5) * dt_, t_full = double(step_ + 1) * dt_;
    // Step 1: real at tⁿ → the same particles at t^{n+½}.
    update(f_.v, f_.s, f_.v, f_.s, hv_, hs_, Scalar(0.5 * dt_), false);
    bc_.at(exec_, t_half);
    bc_.impose(exec_, hv_, hs_, true, true);
    // Step 2: half-step fields → real at t^{n+1}; volumes and positions.
    Kokkos::Array<View, Dim> v_old;
    for (int d = 0; d < Dim; ++d) {
      v_old[d] = View("tsph::collocated::v_old", size());
      Kokkos::deep_copy(exec_, v_old[d], f_.v[d]);
    }
    update(hv_, hs_, f_.v, f_.s, f_.v, f_.s, Scalar(dt_), true);
    bc_.at(exec_, t_full);
    bc_.impose(exec_, f_.v, f_.s, true, true);
    if constexpr (MovingParticles) {
      const auto x = f_.x;
      const auto v = f_.v;
      const Scalar dt = Scalar(dt_);
      Kokkos::parallel_for(
          "tsph::collocated::move", Kokkos::RangePolicy<ExecSpace>(exec_, 0, size()),
          KOKKOS_LAMBDA(const int i) {
            for (int d = 0; d < Dim; ++d) x[d](i) += dt * Scalar(0.5) * (v_old[d](i) + v[d](i));
          });
      weights();
    }
    exec_.fence();
    t_ = t_full;
    ++step_;
  }

  double time() const { return t_; }
  std::size_t size() const { return f_.m.extent(0); }
  const Fields<Dim, Scalar, Mem>& fields() const { return f_; }

  // Public only because nvcc's device lambdas may not sit in private member functions.
  void weights() {
    const WeightReport r = compute_pair_weights<Dim, Scalar>(
        exec_, f_.x, size(), f_.x, f_.vol, size(), radius_, ValueRule::Shepard, w_);
    if (r.singular_target >= 0)
      throw std::runtime_error(
          "tsph::baseline::CollocatedTsph: singular correction matrix at "
          "particle " +
          std::to_string(r.singular_target));
  }

  /// One Taylor step of docs/method.md §4 over the collocated neighbours: gradients of (gv, gs)
  /// with f_I = their own value at I, then out = base + τ(...), S from gs (the mid-step stress).
  /// With `volumes`, Ω ← Ω(1 + τ tr d) and ρ = m/Ω.
  void update(const Kokkos::Array<View, Dim>& gv, const Kokkos::Array<View, NS>& gs,
              const Kokkos::Array<View, Dim>& bv, const Kokkos::Array<View, NS>& bs,
              const Kokkos::Array<View, Dim>& ov, const Kokkos::Array<View, NS>& os, Scalar tau,
              bool volumes) {
    const auto off = w_.list.offsets;
    const auto idx = w_.list.indices;
    const auto wg = w_.g;
    const auto bg = w_.big_g;
    const auto rho = f_.rho;
    const auto m = f_.m;
    const auto vol = f_.vol;
    const auto law = law_;
    Kokkos::parallel_for(
        "tsph::collocated::taylor", Kokkos::RangePolicy<ExecSpace>(exec_, 0, size()),
        KOKKOS_LAMBDA(const int i) {
          Scalar gvs[Dim][Dim] = {}, gss[NS][Dim] = {};
          for (std::int64_t p = off(i); p < off(i + 1); ++p) {
            const int j = idx(p);
            for (int b = 0; b < Dim; ++b) {
              const Scalar g = wg[b](p);
              for (int d = 0; d < Dim; ++d) gvs[d][b] += g * gv[d](j);
              for (int c = 0; c < NS; ++c) gss[c][b] += g * gs[c](j);
            }
          }
          Scalar L[Dim][Dim], gsd[NS][Dim], div[Dim], s_mid[NS], v[Dim], s[NS];
          for (int c = 0; c < NS; ++c) s_mid[c] = gs[c](i);
          for (int a = 0; a < Dim; ++a)
            for (int b = 0; b < Dim; ++b) L[a][b] = gvs[a][b] - gv[a](i) * bg[b](i);
          for (int c = 0; c < NS; ++c)
            for (int b = 0; b < Dim; ++b) gsd[c][b] = gss[c][b] - s_mid[c] * bg[b](i);
          stress_divergence<Dim, Scalar>(gsd, div);
          for (int d = 0; d < Dim; ++d) v[d] = bv[d](i);
          for (int c = 0; c < NS; ++c) s[c] = bs[c](i);
          taylor_update<Dim, Scalar, Jaumann>(law, L, div, 1 / rho(i), s_mid, tau, v, s);
          for (int d = 0; d < Dim; ++d) ov[d](i) = v[d];
          for (int c = 0; c < NS; ++c) os[c](i) = s[c];
          if (volumes && MovingParticles) {
            Scalar tr = 0;
            for (int d = 0; d < Dim; ++d) tr += L[d][d];
            vol(i) *= 1 + tau * tr;
            rho(i) = m(i) / vol(i);
          }
        });
  }

  ExecSpace exec_;
  double dt_, t_ = 0;
  long step_ = 0;
  Fields<Dim, Scalar, Mem> f_;
  Prescriptions<Dim, Scalar, ExecSpace> bc_;
  Elasticity<Dim, Scalar> law_;
  Scalar radius_ = 0;
  Kokkos::Array<View, Dim> hv_;
  Kokkos::Array<View, NS> hs_;
  PairWeights<Dim, Scalar, Mem> w_;
};

// ---- common diagnostics -----------------------------------------------------------------------

/// The real particles of any scheme, on the host, in double.
template <int Dim>
struct HostState {
  static constexpr int NS = voigt_size(Dim);
  std::array<std::vector<double>, Dim> x, v;
  std::array<std::vector<double>, NS> s;
  std::vector<double> m;
  std::size_t size() const { return m.size(); }
};

template <int Dim, class View>
void copy_column(const View& f, std::vector<double>& out) {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f);
  out.resize(h.extent(0));
  for (std::size_t i = 0; i < h.extent(0); ++i) out[i] = double(h(i));
}

/// From a baseline's fields.
template <int Dim, class Scalar, class Mem>
HostState<Dim> host_state(const Fields<Dim, Scalar, Mem>& f) {
  HostState<Dim> h;
  for (int d = 0; d < Dim; ++d) {
    copy_column<Dim>(f.x[d], h.x[d]);
    copy_column<Dim>(f.v[d], h.v[d]);
  }
  for (int c = 0; c < HostState<Dim>::NS; ++c) copy_column<Dim>(f.s[c], h.s[c]);
  copy_column<Dim>(f.m, h.m);
  return h;
}

/// From the two-set engine's real particles (a ParticleSet).
template <class Set>
HostState<Set::dim> host_state_of_set(const Set& real) {
  constexpr int Dim = Set::dim;
  HostState<Dim> h;
  for (int d = 0; d < Dim; ++d) {
    copy_column<Dim>(real.position(d), h.x[d]);
    copy_column<Dim>(real.velocity(d), h.v[d]);
  }
  for (int c = 0; c < HostState<Dim>::NS; ++c) copy_column<Dim>(real.stress(c), h.s[c]);
  copy_column<Dim>(real.mass(), h.m);
  return h;
}

/// The smallest distance between two particles (cell-free O(N²): the suite's sets are small).
template <int Dim>
double min_pair_distance(const HostState<Dim>& h) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h.size(); ++i)
    for (std::size_t j = i + 1; j < h.size(); ++j) {
      double r2 = 0;
      for (int d = 0; d < Dim; ++d) r2 += (h.x[d][i] - h.x[d][j]) * (h.x[d][i] - h.x[d][j]);
      best = std::min(best, r2);
    }
  return std::sqrt(best);
}

struct TensileSample {
  double t = 0;
  double min_distance = 0;  // smallest pair distance / Δx
  double stress_noise = 0;  // rms over particles of |σ − σ0| / |σ0| (Voigt components)
  double kinetic = 0;       // Σ ½ m v², J (per m² in 1D, per m in 2D)
  bool finite = true;
};

/// The suite's diagnostics of a state against the exact uniform stress `sigma0` (Voigt).
template <int Dim>
TensileSample tensile_sample(const HostState<Dim>& h, double t, double dx,
                             const std::array<double, voigt_size(Dim)>& sigma0) {
  constexpr int NS = voigt_size(Dim);
  TensileSample out;
  out.t = t;
  out.min_distance = min_pair_distance(h) / dx;
  double s0 = 0, e2 = 0;
  for (int c = 0; c < NS; ++c) s0 += sigma0[c] * sigma0[c];
  for (std::size_t i = 0; i < h.size(); ++i) {
    double v2 = 0;
    for (int d = 0; d < Dim; ++d) v2 += h.v[d][i] * h.v[d][i];
    out.kinetic += 0.5 * h.m[i] * v2;
    for (int c = 0; c < NS; ++c) e2 += (h.s[c][i] - sigma0[c]) * (h.s[c][i] - sigma0[c]);
  }
  out.stress_noise = std::sqrt(e2 / double(h.size()) / s0);
  out.finite = std::isfinite(out.kinetic) && std::isfinite(out.stress_noise) &&
               std::isfinite(out.min_distance);
  return out;
}

/// Adds a uniform random velocity in [−amplitude, amplitude] per component to the particles
/// without prescriptions (the seed of the tensile suite; the same for every scheme).
inline void perturb_velocity(InitialState& init, double amplitude, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < init.size(); ++i)
    for (int d = 0; d < init.dim; ++d) {
      const double r = u(rng);
      if (init.combination[i] < 0) init.field[d][i] += amplitude * r;
    }
}

/// The three schemes of the suite.
enum class Scheme { TwoSet, Collocated, Classic };
inline const char* scheme_name(Scheme s) {
  return s == Scheme::TwoSet ? "two-set" : s == Scheme::Collocated ? "collocated" : "classic";
}

/// A run of the suite: samples every `every` steps (and at 0); stops early, with `failed` and
/// `message`, at a non-finite state or an exception (blow-up, inverted cell, singular matrix).
struct TensileRun {
  std::vector<TensileSample> samples;
  bool failed = false;
  std::string message;
  long steps = 0;
};

template <int Dim, bool Jaumann, class ExecSpace>
TensileRun run_tensile_typed(const Scene& scene, const InitialState& init, Scheme scheme, double dt,
                             long steps, int every,
                             const std::array<double, voigt_size(Dim)>& sigma0) {
  TensileRun run;
  const double dx = scene.spacing();
  auto drive = [&](auto& solver, auto state) {
    try {
      for (long n = 0; n <= steps; ++n) {
        if (n % every == 0 || n == steps) {
          const TensileSample s = tensile_sample<Dim>(state(), double(n) * dt, dx, sigma0);
          run.samples.push_back(s);
          if (!s.finite) {
            run.failed = true;
            run.message = "non-finite state at step " + std::to_string(n);
            return;
          }
        }
        run.steps = n;
        if (n < steps) solver.step();
      }
    } catch (const std::exception& e) {
      run.failed = true;
      run.message = e.what();
    }
  };
  if (scheme == Scheme::TwoSet) {
    Solver<Dim, double,
           EffectSet<tsph::effect::moving_particles | (Jaumann ? tsph::effect::jaumann : 0u)>,
           ExecSpace>
        solver(scene, init, dt);
    drive(solver, [&]() { return host_state_of_set(solver.real()); });
  } else if (scheme == Scheme::Collocated) {
    CollocatedTsph<Dim, double, true, Jaumann, ExecSpace> solver(scene, init, dt);
    drive(solver, [&]() { return host_state(solver.fields()); });
  } else {
    ClassicSph<Dim, double, Jaumann, ExecSpace> solver(scene, init, dt);
    drive(solver, [&]() { return host_state(solver.fields()); });
  }
  return run;
}

/// Dispatches the scene's jaumann effect (moving particles are required: the suite is about
/// particle motion). sigma0: the exact uniform stress, Voigt order.
template <int Dim, class ExecSpace = Kokkos::DefaultExecutionSpace>
TensileRun run_tensile(const Scene& scene, const InitialState& init, Scheme scheme, double dt,
                       long steps, int every, const std::array<double, voigt_size(Dim)>& sigma0) {
  if (!scene.effects.moving_particles)
    throw std::invalid_argument("tsph::baseline::run_tensile: the scene needs moving-particles");
  if (scene.effects.jaumann)
    return run_tensile_typed<Dim, true, ExecSpace>(scene, init, scheme, dt, steps, every, sigma0);
  return run_tensile_typed<Dim, false, ExecSpace>(scene, init, scheme, dt, steps, every, sigma0);
}

// ---- spinning-disk diagnostics (tests/test_disk.cpp, bench/tensile_study.cpp) -----------------

/// Steady centrifugal stress of a free disk spinning at Ω (Timoshenko & Goodier §32): plane
/// stress σ_rr = (3+ν)/8 ρΩ²(R² − r²), σ_θθ = ρΩ²/8 [(3+ν)R² − (1+3ν)r²]; plane strain (the
/// long cylinder, ε_zz = 0) is the same with ν → ν/(1−ν).
struct CentrifugalDisk {
  double radius = 1, omega = 1, density = 1, nu = 0;
  bool plane_strain = false;
  double nu_eff() const { return plane_strain ? nu / (1 - nu) : nu; }
  double sigma_rr(double r) const {
    return (3 + nu_eff()) / 8 * density * omega * omega * (radius * radius - r * r);
  }
  double sigma_tt(double r) const {
    const double n = nu_eff();
    return density * omega * omega / 8 * ((3 + n) * radius * radius - (1 + 3 * n) * r * r);
  }
  /// The largest steady stress, σ_rr = σ_θθ at the centre.
  double sigma_ref() const { return sigma_rr(0); }
};

/// Polar stress components of particle i about (cx, cy), at its current position.
inline void polar_stress(const HostState<2>& h, std::size_t i, double cx, double cy, double& r,
                         double& srr, double& stt) {
  const double x = h.x[0][i] - cx, y = h.x[1][i] - cy;
  r = std::hypot(x, y);
  const double c = r > 0 ? x / r : 1, s = r > 0 ? y / r : 0;
  const double sxx = h.s[voigt::XX][i], syy = h.s[voigt::YY][i], sxy = h.s[voigt::XY][i];
  srr = c * c * sxx + s * s * syy + 2 * c * s * sxy;
  stt = s * s * sxx + c * c * syy - 2 * c * s * sxy;
}

struct DiskSample {
  double t = 0;
  double angle = 0;             // best-fit rigid rotation from the initial layout, rad (wrapped)
  double angular_momentum = 0;  // Σ m (x v_y − y v_x) about the centre, per m
  double kinetic = 0, strain = 0;
  double max_rr = 0, max_tt = 0;  // largest |σ_rr|, |σ_θθ| over particles, / σ_ref
  double centre_rr = 0;           // σ_rr of the particle nearest the centre / σ_ref
  double disorder = 0;            // rms |x − R(angle) x0| over particles / Δx
  double expansion = 0;           // best-fit uniform scale of R(angle) x0 onto x, minus 1
  double residual = 0;            // rms |x − (1 + expansion) R(angle) x0| / Δx: disorder
                                  // left after the rotation and a uniform expansion
  double inertia = 0;             // Σ m |x − c|², per m (angular_momentum / inertia: mean Ω)
  double centre_drift = 0;        // |centre of mass − c| / Δx (c: the disk's centre)
  double shape_disorder = 0;      // rms of what is left after the best-fit rigid motion
                                  // (translation of the centre of mass and rotation about it)
                                  // and a uniform scale, / Δx: the non-rigid disorder
  double min_distance = 0;        // smallest pair distance / Δx
};

/// A sample of a disk run; x0, y0: the initial positions; energies from the solver.
inline DiskSample disk_sample(const HostState<2>& h, double t, const std::vector<double>& x0,
                              const std::vector<double>& y0, const CentrifugalDisk& exact,
                              double cx, double cy, double dx, double kinetic, double strain) {
  DiskSample d;
  d.t = t;
  d.kinetic = kinetic;
  d.strain = strain;
  double dot = 0, cross = 0;
  std::size_t centre = 0;
  double rmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double x = h.x[0][i] - cx, y = h.x[1][i] - cy;
    const double a = x0[i] - cx, b = y0[i] - cy;
    d.angular_momentum += h.m[i] * (x * h.v[1][i] - y * h.v[0][i]);
    dot += h.m[i] * (a * x + b * y);
    cross += h.m[i] * (a * y - b * x);
    double r, srr, stt;
    polar_stress(h, i, cx, cy, r, srr, stt);
    d.max_rr = std::max(d.max_rr, std::abs(srr) / exact.sigma_ref());
    d.max_tt = std::max(d.max_tt, std::abs(stt) / exact.sigma_ref());
    if (r < rmin) {
      rmin = r;
      centre = i;
    }
  }
  d.angle = std::atan2(cross, dot);
  const double c = std::cos(d.angle), s = std::sin(d.angle);
  double e2 = 0, along = 0, norm0 = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double a = x0[i] - cx, b = y0[i] - cy;
    const double ex = h.x[0][i] - cx - (c * a - s * b), ey = h.x[1][i] - cy - (s * a + c * b);
    e2 += ex * ex + ey * ey;
    along += ex * (c * a - s * b) + ey * (s * a + c * b);
    norm0 += a * a + b * b;
    d.inertia += h.m[i] * (std::pow(h.x[0][i] - cx, 2) + std::pow(h.x[1][i] - cy, 2));
  }
  d.disorder = std::sqrt(e2 / double(h.size())) / dx;
  d.expansion = norm0 > 0 ? along / norm0 : 0;
  // |e − k r0|² summed = Σ|e|² − 2k Σ e·r0 + k² Σ|r0|², k = expansion: Σ|e|² − k Σ e·r0
  d.residual = std::sqrt(std::max(0.0, e2 - d.expansion * along) / double(h.size())) / dx;
  double mass = 0, mx = 0, my = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    mass += h.m[i];
    mx += h.m[i] * (h.x[0][i] - cx);
    my += h.m[i] * (h.x[1][i] - cy);
  }
  d.centre_drift = std::hypot(mx, my) / mass / dx;
  double m0x = 0, m0y = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    m0x += h.m[i] * (x0[i] - cx);
    m0y += h.m[i] * (y0[i] - cy);
  }
  m0x /= mass;
  m0y /= mass;
  mx /= mass;
  my /= mass;
  double dot2 = 0, cross2 = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double a = x0[i] - cx - m0x, b = y0[i] - cy - m0y;
    const double x = h.x[0][i] - cx - mx, y = h.x[1][i] - cy - my;
    dot2 += h.m[i] * (a * x + b * y);
    cross2 += h.m[i] * (a * y - b * x);
  }
  const double ang = std::atan2(cross2, dot2), c2 = std::cos(ang), s2 = std::sin(ang);
  double f2 = 0, al2 = 0, n02 = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double a = x0[i] - cx - m0x, b = y0[i] - cy - m0y;
    const double rx = c2 * a - s2 * b, ry = s2 * a + c2 * b;
    const double ex = h.x[0][i] - cx - mx - rx, ey = h.x[1][i] - cy - my - ry;
    f2 += ex * ex + ey * ey;
    al2 += ex * rx + ey * ry;
    n02 += rx * rx + ry * ry;
  }
  const double k2 = n02 > 0 ? al2 / n02 : 0;
  d.shape_disorder = std::sqrt(std::max(0.0, f2 - k2 * al2) / double(h.size())) / dx;
  double r, srr, stt;
  polar_stress(h, centre, cx, cy, r, srr, stt);
  d.centre_rr = srr / exact.sigma_ref();
  d.min_distance = min_pair_distance(h) / dx;
  return d;
}

/// The particles sharing a cell edge with each particle in `mesh` (its first ring), sorted.
inline std::vector<std::vector<int>> mesh_neighbours(const Mesh& mesh, std::size_t n) {
  std::vector<std::vector<int>> nb(n);
  for (const auto& c : mesh.cells)
    for (int q = 0; q < mesh.dim + 1; ++q)
      for (int r = 0; r < mesh.dim + 1; ++r)
        if (q != r) nb[std::size_t(c[q])].push_back(c[r]);
  for (auto& v : nb) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return nb;
}

/// Particle disorder as non-affine displacement (D²_min of Falk & Langer 1998): for each particle
/// i, the best local affine map F_i of its initial neighbour vectors X_j − X_i onto the current
/// ones x_j − x_i (least squares), and D²_i = mean over j of |x_j − x_i − F_i (X_j − X_i)|².
/// Returns sqrt(mean over particles of D²_i) / Δx. Any rigid motion and any smooth deformation
/// (to first order: the breathing of a disk, a uniform strain) gives 0; what is left is the
/// particle-scale irregularity of the arrangement. `nb`: mesh_neighbours of the initial cells.
inline double non_affine_disorder(const HostState<2>& h, const std::vector<double>& x0,
                                  const std::vector<double>& y0,
                                  const std::vector<std::vector<int>>& nb, double dx) {
  double sum = 0;
  std::size_t counted = 0;
  // The initial (D) and current (d) vector from particle i to particle j.
  const auto vectors = [&](std::size_t i, std::size_t j, double(&D)[2], double(&d)[2]) {
    D[0] = x0[j] - x0[i];
    D[1] = y0[j] - y0[i];
    d[0] = h.x[0][j] - h.x[0][i];
    d[1] = h.x[1][j] - h.x[1][i];
  };
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (nb[i].size() < 3) continue;
    double A[2][2] = {{0, 0}, {0, 0}}, B[2][2] = {{0, 0}, {0, 0}};  // Σ D Dᵀ, Σ d Dᵀ
    for (int j : nb[i]) {
      double D[2], d[2];
      vectors(i, std::size_t(j), D, d);
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          A[a][b] += D[a] * D[b];
          B[a][b] += d[a] * D[b];
        }
    }
    const double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    if (!(std::abs(det) > 0)) continue;
    const double Ai[2][2] = {{A[1][1] / det, -A[0][1] / det}, {-A[1][0] / det, A[0][0] / det}};
    double F[2][2];
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) F[a][b] = B[a][0] * Ai[0][b] + B[a][1] * Ai[1][b];
    double d2 = 0;
    for (int j : nb[i]) {
      double D[2], d[2];
      vectors(i, std::size_t(j), D, d);
      for (int a = 0; a < 2; ++a) d2 += std::pow(d[a] - F[a][0] * D[0] - F[a][1] * D[1], 2);
    }
    sum += d2 / double(nb[i].size());
    ++counted;
  }
  return counted > 0 ? std::sqrt(sum / double(counted)) / dx : 0.0;
}

/// A traction-free curved edge imposed from outside tsph::Solver, after each step: on the
/// selected real particles σ ← σ_tt t⊗t (σ_nn = σ_nt = 0, σ_tt = t·σ·t kept), n the current
/// radial direction about (cx, cy). The Solver's traction edges are axis-aligned only
/// (docs/method.md §5.4 asks for rotated (n, t) frames on inclined edges; not implemented there),
/// and without any group a free edge is not free: a uniform isotropic stress has no divergence, so
/// a disk whose particles drift outward builds up tension everywhere with no restoring force. This
/// is §5.3 (overwrite at t^{n+1}) only: step 2's one-sided gradients at the edge do not see σ_nn =
/// 0 at t^{n+½} (§5.2), which the Solver would need to do internally.
template <class ExecSpace>
struct RadialFreeEdge {
  using Mem = typename ExecSpace::memory_space;
  Kokkos::View<int*, Mem> edge;
  double cx = 0, cy = 0;

  RadialFreeEdge(const std::vector<int>& particles, double centre_x, double centre_y)
      : edge("tsph::baseline::free_edge", particles.size()), cx(centre_x), cy(centre_y) {
    auto h = Kokkos::create_mirror_view(edge);
    for (std::size_t k = 0; k < particles.size(); ++k) h(k) = particles[k];
    Kokkos::deep_copy(edge, h);
  }

  /// nu_bar > 0: σ_tt by the constrained law of §5.4 recovered after the fact: the step's
  /// unconstrained increments Δσ_tt, Δσ_nn (from σⁿ with σ_nn = 0) give
  /// σ_tt ← σ_tt − ν̄ σ_nn (plane stress ν̄ = ν, plane strain ν/(1−ν)); 0: σ_tt kept.
  double nu_bar = 0;

  template <class Set>
  void apply(const Set& real, const ExecSpace& exec = ExecSpace()) const {
    using Scalar = typename Set::scalar_type;
    const Scalar nb = Scalar(nu_bar);
    const auto x = real.positions();
    const auto s = real.stresses();
    const auto idx = edge;
    const Scalar ox = Scalar(cx), oy = Scalar(cy);
    // int(voigt::..): Kokkos::Array::operator[] binds a reference, which would ODR-use the host
    // constant in device code.
    Kokkos::parallel_for(
        "tsph::baseline::free_edge", Kokkos::RangePolicy<ExecSpace>(exec, 0, idx.extent(0)),
        KOKKOS_LAMBDA(const int k) {
          const int i = idx(k);
          const Scalar px = x[0](i) - ox, py = x[1](i) - oy;
          const Scalar r = Kokkos::Experimental::sqrt(px * px + py * py);
          const Scalar tx = -py / r, ty = px / r;  // tangent (n turned +90°)
          const Scalar sxx = s[int(voigt::XX)](i), syy = s[int(voigt::YY)](i),
                       sxy = s[int(voigt::XY)](i);
          const Scalar snn = ty * ty * sxx + tx * tx * syy - 2 * tx * ty * sxy;
          const Scalar stt = tx * tx * sxx + ty * ty * syy + 2 * tx * ty * sxy - nb * snn;
          s[int(voigt::XX)](i) = stt * tx * tx;
          s[int(voigt::YY)](i) = stt * ty * ty;
          s[int(voigt::XY)](i) = stt * tx * ty;
        });
    exec.fence();
  }
};

/// The particles of a disk layout's outer ring (r ≥ R − Δx/2 in the initial state).
inline std::vector<int> disk_edge(const Scene& scene, const InitialState& init) {
  const double R = 0.5 * scene.particles.size[0];
  const double cx = scene.particles.origin[0] + R, cy = scene.particles.origin[1] + R;
  std::vector<int> edge;
  for (std::size_t i = 0; i < init.size(); ++i)
    if (std::hypot(init.x[i] - cx, init.y[i] - cy) > R - 0.5 * scene.spacing())
      edge.push_back(int(i));
  return edge;
}

/// A stress-free edge the Solver can impose itself (docs/method.md §5.2-§5.3 included): one
/// boundary group per particle of `edge` (a point selector, a degenerate segment with a tolerance
/// of a tenth of the spacing), prescribing σ_xx = σ_yy = σ_xy = 0. The zero tensor is the same in
/// every frame, so the prescription holds however far the body turns; it also sets the edge's
/// hoop stress σ_tt to zero, where a traction-free edge would leave it free (a local error in
/// the outer ring, measured in tests/test_disk.cpp).
inline void add_zero_stress_edge(Scene& scene, const InitialState& init,
                                 const std::vector<int>& edge) {
  TimeFunction zero;
  for (int i : edge) {
    BoundaryGroup g;
    g.name = "edge." + std::to_string(i);
    g.where.kind = Selector::Kind::Segment;
    g.where.a = {init.x[i], init.y[i], init.x[i], init.y[i]};
    g.where.tol = 0.1 * scene.spacing();
    g.prescribed = {
        {Component::StressXX, zero}, {Component::StressYY, zero}, {Component::StressXY, zero}};
    scene.boundaries.push_back(g);
  }
}

}  // namespace tsph::baseline
