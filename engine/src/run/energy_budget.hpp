#pragma once
// The energy budget: kinetic and strain energy every output.energy_every steps with the work the
// boundaries did (energy.csv), and the runaway-energy guard that reads them (docs/method.md §7).
#include <algorithm>
#include <cmath>

#include "observer.hpp"
#include "series.hpp"
#include "tsph/solver/state.hpp"
#include "tsph/stability.hpp"

namespace tsph::detail {

/// Runaway bound: the total energy may reach ENERGY_FACTOR × (initial energy + the work the
/// boundaries did, counted unsigned), where the boundaries' work is known.
constexpr double ENERGY_FACTOR = 10;
/// Where it is not (a prescribed particle off the outline), the bound of a body moving
/// VELOCITY_FACTOR times the scene's velocity scale everywhere.
constexpr double VELOCITY_FACTOR = 100;

// A stable run has E(t) = E(0) + W(t) up to the scheme's error, so E ≤ E(0) + W⁺ with the
// unsigned work W⁺ = ∫ |P| dt; the guard allows ENERGY_FACTOR times that, and an unstable mode,
// growing exponentially, crosses it within a few dozen steps. W is the work of the tractions on
// the outline and the crack faces (P = boundary_power(), trapezoid rule, every step): a particle
// with prescribed values inside the body (a driven inclusion) does work that W misses, and there
// the bound falls back to VELOCITY_FACTOR² × the kinetic energy of the whole body moving at the
// scene's velocity scale (its largest initial or prescribed velocity, or stress / (ρc)).
template <class Solver>
class EnergyBudget : public Observer<Solver> {
 public:
  EnergyBudget(const RunContext& run, const Solver& s)
      : run_(run), series_{"energy", {"t", "kinetic", "strain", "total", "boundary_work"}, {}} {
    const auto on = s.on_boundary();
    const auto& init = run.init;
    for (std::size_t i = 0; i < init.size(); ++i) {
      const int c = init.combination[i];
      interior_prescribed_ += c >= 0 && init.combinations[c].mask != 0 && !on[i];
    }
    if (interior_prescribed_ > 0) velocity_bound_ = velocity_scale_bound();
  }

  void start(const Solver& s) override {
    if (interior_prescribed_ > 0)
      run_.warnings.push_back(std::to_string(interior_prescribed_) +
                              " particles with prescribed values lie inside the body, off its "
                              "outline: the work they do is not counted, and the runaway-energy "
                              "guard uses the coarser velocity-scale bound");
    work_.p = s.boundary_power();
    work_.t = s.time();
    const auto [k0, e0] = s.energy();
    work_.e0 = k0 + e0;
    take(s);
  }
  void advance(const Solver& s) override {
    const double p = s.boundary_power(), dt = s.time() - work_.t;
    work_.w += 0.5 * dt * (work_.p + p);
    work_.w_abs += 0.5 * dt * (std::abs(work_.p) + std::abs(p));
    work_.p = p;
    work_.t = s.time();
  }
  void check(const Solver& s) override {
    const auto [k, e] = s.energy();
    const double bound =
        interior_prescribed_ > 0 ? velocity_bound_ : ENERGY_FACTOR * (work_.e0 + work_.w_abs);
    if (!(k + e > bound)) return;
    const auto [i, ei] = s.most_energetic();
    const std::string why = interior_prescribed_ > 0
                                ? "the velocity-scale bound " + std::to_string(bound)
                                : "the bound " + std::to_string(bound) + " = " +
                                      std::to_string(int(ENERGY_FACTOR)) + " × (initial energy " +
                                      std::to_string(work_.e0) + " + work done by the boundaries " +
                                      std::to_string(work_.w_abs) + ")";
    throw RunFailure("runaway energy at step " + std::to_string(s.step_count()) +
                     " (t = " + std::to_string(s.time()) + " s): total energy " +
                     std::to_string(k + e) + " exceeds " + why + "; largest at real particle " +
                     std::to_string(i) + " at (" + std::to_string(run_.init.x[i]) + ", " +
                     std::to_string(run_.init.y[i]) + ") initially, with energy " +
                     std::to_string(ei) + ". " + runaway_advice(run_.scene, run_.courant));
  }
  void sample(const Solver& s) override {
    const long every = run_.scene.output.energy_every;
    if (every > 0 && s.step_count() % every == 0) take(s);
  }
  void write(const std::filesystem::path& dir) const override { series_.write(dir); }
  void save(Checkpoint& c) const override {
    series_.save(c);
    c.reals["run.boundary_work"] = {work_.w, work_.w_abs, work_.p, work_.t, work_.e0};
  }
  void restore(const Checkpoint& c) override {
    series_.restore(c);
    const auto& w = c.real("run.boundary_work");
    if (w.size() != 5)
      throw CheckpointError("the checkpoint does not fit this scene: run.boundary_work");
    work_ = {w[0], w[1], w[2], w[3], w[4]};
  }

 private:
  void take(const Solver& s) {
    const auto [k, e] = s.energy();
    series_.add({s.time(), k, e, k + e, work_.w});
  }
  double velocity_scale_bound() const {
    const auto& scene = run_.scene;
    const auto& init = run_.init;
    const double rho_c = scene.material.density * scene.material.wave_speed();
    double vs = 0;
    for (int k = 0; k < COMPONENTS; ++k) {
      const double to_v = k <= int(Component::VelocityY) ? 1.0 : 1.0 / rho_c;
      for (double f : init.field[k]) vs = std::max(vs, std::abs(f) * to_v);
      for (const auto& c : init.combinations)
        if (c.prescribes(Component(k)))
          for (int j = 0; j <= 1000; ++j)
            vs = std::max(vs, std::abs(c.f[k](scene.time.end * j / 1000)) * to_v);
    }
    double volume = 0;
    for (double v : init.volume) volume += v;
    return VELOCITY_FACTOR * VELOCITY_FACTOR * 0.5 * scene.material.density * volume * vs * vs;
  }

  const RunContext& run_;
  Series series_;
  std::size_t interior_prescribed_ = 0;
  double velocity_bound_ = 0;
  struct Work {
    double w = 0, w_abs = 0, p = 0, t = 0, e0 = 0;  // W, W⁺, the last P and its time, E(0)
  } work_;
};

}  // namespace tsph::detail
