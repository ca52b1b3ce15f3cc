#pragma once
// The energy budget: kinetic and strain energy every output.energy_every steps with the work the
// boundaries did (energy.csv), and the runaway-energy guard that reads them (docs/method.md §7).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "observer.hpp"
#include "series.hpp"
#include "tsph/solver/state.hpp"
#include "tsph/stability.hpp"

namespace tsph::detail {

/// Energy gain: E − (E(0) + W), the energy the run has that it was neither given at the start
/// nor by its boundaries, over E(0) + W⁺ (W⁺ = ∫|P| dt, the unsigned work). A stable scheme
/// dissipates, so the gain stays ≤ 0 up to the error of the discrete energy (at most +4.4 %,
/// transiently, over the scenes of cases/ and tests/scenes: bench/energy_budget.py over the
/// folders bench/same_outputs.sh writes).
/// Above GAIN_WARN the run is warned, once.
/// The same budget holds on every interval: E(t) − W(t) never rises above its value at an
/// earlier guard step. The energy created since the lowest E − W so far, over the same scale,
/// stops the run above RunOptions::energy_gain_stop (25 %). It is the gain when that lowest
/// point is the start, and it also sees a mode that regrows after the motion has decayed (at
/// most 9.5 % on the scenes above: the discrete energy dips while a wave front is being driven).
constexpr double GAIN_WARN = 0.10;
/// Where the boundaries' work is not known (a prescribed particle off the outline), the bound
/// of a body moving VELOCITY_FACTOR times the scene's velocity scale everywhere.
constexpr double VELOCITY_FACTOR = 100;

// W is the work of the tractions on the outline and the crack faces (P = boundary_power(),
// trapezoid rule, every step). An unstable mode, growing exponentially, crosses the stop within
// a few dozen steps of showing, and long before the geometry breaks. A particle with prescribed
// values inside the body (a driven inclusion) does work that W misses; there the guard falls back
// to VELOCITY_FACTOR² × the kinetic energy of the whole body moving at the scene's velocity scale
// (its largest initial or prescribed velocity, or stress / (ρc)).
template <class Solver>
class EnergyBudget : public Observer<Solver> {
 public:
  EnergyBudget(const RunContext& run, const Solver& s)
      : run_(run), series_{"energy", columns(run.scene.dim()), {}} {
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
    low_ = {work_.e0, s.time(), s.step_count()};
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
    const double total = k + e;
    if (interior_prescribed_ > 0) {
      if (total > velocity_bound_ || !std::isfinite(total))
        stop(s, total, "the velocity-scale bound " + std::to_string(velocity_bound_));
      return;
    }
    const double scale = work_.e0 + work_.w_abs, budget = total - work_.w;
    if (!(budget >= low_.e_minus_w)) {  // a new lowest point (NaN: stopped below)
      if (std::isfinite(budget)) low_ = {budget, s.time(), s.step_count()};
    }
    const double created = budget - low_.e_minus_w, gain_stop = run_.options.energy_gain_stop;
    if (!(created <= gain_stop * scale)) {
      const std::string since =
          low_.step == 0 ? "the initial energy " + std::to_string(work_.e0) +
                               " plus the work done by the boundaries " + std::to_string(work_.w)
                         : "its energy at step " + std::to_string(low_.step) +
                               " (t = " + std::to_string(low_.t) +
                               " s) plus the work done by the boundaries since";
      stop(s, total,
           since + " by " + percent(scale > 0 ? created / scale : HUGE_VAL) +
               " of E(0) + ∫|P| dt = " + std::to_string(scale) + " (the guard stops at " +
               percent(gain_stop) + ")");
    }
    const double excess = total - work_.e0 - work_.w;
    if (gain_warned_ || excess <= GAIN_WARN * scale) return;
    const double gain = scale > 0 ? excess / scale : HUGE_VAL;
    const std::string what = "the initial energy " + std::to_string(work_.e0) +
                             " plus the work done by the boundaries " + std::to_string(work_.w) +
                             " by " + percent(gain) +
                             " of E(0) + ∫|P| dt = " + std::to_string(scale);
    gain_warned_ = true;
    const auto i = s.most_energetic().first;
    run_.warnings.push_back(
        "energy gain at step " + std::to_string(s.step_count()) +
        " (t = " + std::to_string(s.time()) + " s): total energy " + std::to_string(total) +
        " exceeds " + what + ", largest at real particle " + std::to_string(i) + " at " +
        initial_position(i) + " initially; the run stops if the energy it creates reaches " +
        percent(gain_stop) + ". " + runaway_advice(run_.scene, run_.courant));
  }
  void sample(const Solver& s) override {
    const long every = run_.scene.output.energy_every;
    if (every > 0 && s.step_count() % every == 0) take(s);
  }
  void write(const std::filesystem::path& dir) const override { series_.write(dir); }
  void record(RunRecord& r) const override { series_.record(r); }
  void save(Checkpoint& c) const override {
    series_.save(c);
    c.reals["run.boundary_work"] = {work_.w, work_.w_abs, work_.p, work_.t, work_.e0};
    c.reals["run.energy_low"] = {low_.e_minus_w, low_.t, double(low_.step),
                                 gain_warned_ ? 1.0 : 0.0};
  }
  void restore(const Checkpoint& c) override {
    series_.restore(c);
    const auto& w = c.real("run.boundary_work");
    if (w.size() != 5)
      throw CheckpointError("the checkpoint does not fit this scene: run.boundary_work");
    work_ = {w[0], w[1], w[2], w[3], w[4]};
    const auto& low = c.real("run.energy_low");
    if (low.size() != 4)
      throw CheckpointError("the checkpoint does not fit this scene: run.energy_low");
    low_ = {low[0], low[1], long(low[2])};
    gain_warned_ = low[3] != 0;
  }

 private:
  [[noreturn]] void stop(const Solver& s, double total, const std::string& bound) const {
    const auto [i, ei] = s.most_energetic();
    throw RunFailure("runaway energy at step " + std::to_string(s.step_count()) +
                     " (t = " + std::to_string(s.time()) + " s): total energy " +
                     std::to_string(total) + " exceeds " + bound + "; largest at real particle " +
                     std::to_string(i) + " at " + initial_position(i) + " initially, with energy " +
                     std::to_string(ei) + ". " + runaway_advice(run_.scene, run_.courant));
  }
  std::string initial_position(std::size_t i) const {
    return "(" + std::to_string(run_.init.x[i]) + ", " + std::to_string(run_.init.y[i]) + ")";
  }
  static std::string percent(double f) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g %%", 100 * f);
    return b;
  }
  void take(const Solver& s) {
    const auto [k, e] = s.energy();
    const auto p = s.momentum();
    if (run_.scene.dim() == 1)
      series_.add({s.time(), k, e, k + e, work_.w, p[0]});
    else
      series_.add({s.time(), k, e, k + e, work_.w, p[0], p[1], p[2]});
  }
  /// energy.csv's columns (docs/run_folder.md): the momenta after the energies.
  static std::vector<std::string> columns(int dim) {
    std::vector<std::string> c{"t", "kinetic", "strain", "total", "boundary_work", "momentum_x"};
    if (dim == 2) c.insert(c.end(), {"momentum_y", "angular_momentum"});
    return c;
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
  bool gain_warned_ = false;  // the 10 % warning given (kept with the low in checkpoints)
  struct Low {
    double e_minus_w = 0, t = 0;  // the lowest E − W at a guard step so far, and when
    long step = 0;
  } low_;
  struct Work {
    double w = 0, w_abs = 0, p = 0, t = 0, e0 = 0;  // W, W⁺, the last P and its time, E(0)
  } work_;
};

}  // namespace tsph::detail
