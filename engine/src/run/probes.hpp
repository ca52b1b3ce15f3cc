#pragma once
// Probes: the nearest real particle to each point the scene names, sampled every
// output.probe_every steps (probes.csv); the shock bar's error reads them.
#include <Kokkos_Core.hpp>

#include <limits>

#include "observer.hpp"
#include "series.hpp"
#include "tsph/analytic.hpp"

namespace tsph::detail {

template <class Solver>
class Probes : public Observer<Solver> {
  static constexpr int Dim = Solver::State::Dim;

 public:
  explicit Probes(const RunContext& run) : run_(run), series_{"probes", {"t"}, {}} {
    const char* axis[2] = {"x", "y"};
    const char* voigt[3] = {"xx", "yy", "xy"};
    const auto& init = run.init;
    for (const auto& p : run.scene.probes) {
      int best = 0;
      double bd = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < init.size(); ++i) {
        const double dx = init.x[i] - p.at[0], dy = init.y[i] - (Dim == 2 ? p.at[1] : 0.0);
        if (dx * dx + dy * dy < bd) {
          bd = dx * dx + dy * dy;
          best = int(i);
        }
      }
      index_.push_back(best);
      auto& c = series_.columns;
      for (int d = 0; d < Dim; ++d) c.push_back(p.name + ".velocity_" + axis[d]);
      for (int k = 0; k < Solver::NS; ++k) c.push_back(p.name + ".stress_" + voigt[k]);
      for (int d = 0; d < Dim; ++d) c.push_back(p.name + ".displacement_" + axis[d]);
    }
    view_ = device_indices<typename Solver::Mem>("tsph::probes", index_);
  }

  void start(const Solver& s) override { take(s); }
  void sample(const Solver& s) override {
    const long every = run_.scene.output.probe_every;
    if (every > 0 && s.step_count() % every == 0) take(s);
  }
  void finish(const Solver& s, RunSummary& sum) override {
    if (sum.status == "ok" && run_.scene.reference.kind == AnalyticReference::Kind::ShockBar)
      shock_bar_errors(s, sum);
  }
  void write(const std::filesystem::path& dir) const override {
    if (!series_.rows.empty()) series_.write(dir);
  }
  void record(RunRecord& r) const override {
    if (!series_.rows.empty()) series_.record(r);
  }
  void save(Checkpoint& c) const override { series_.save(c); }
  void restore(const Checkpoint& c) override { series_.restore(c); }

 private:
  void take(const Solver& s) {
    if (index_.empty()) return;
    std::vector<double> row{s.time()};
    const auto g = s.gather(view_);
    for (std::size_t k = 0; k < g.extent(0); ++k)
      for (std::size_t f = 0; f < g.extent(1); ++f) row.push_back(g(k, f));
    series_.add(std::move(row));
  }
  /// The probe's σ_xx against the exact bar, over the run and away from the jumps.
  void shock_bar_errors(const Solver& s, RunSummary& sum) const {
    const auto& scene = run_.scene;
    const auto& ref = scene.reference;
    std::size_t p = 0;
    while (p < scene.probes.size() && scene.probes[p].name != ref.probe) ++p;
    const double L = scene.particles.size[0], x0 = scene.particles.origin[0];
    ShockBar bar{L, scene.material.wave_speed(), ref.velocity, ref.duration,
                 scene.material.density};
    const double xp = run_.init.x[index_[p]] - x0;
    const auto t = series_.values("t"), num = series_.values(ref.probe + ".stress_xx");
    std::vector<double> ex;
    for (double tr : t) ex.push_back(bar.stress(xp, tr));
    sum.errors.emplace_back("stress_at_" + ref.probe, relative_l2_percent(num, ex));
    sum.errors.emplace_back(
        "stress_at_" + ref.probe + "_masked",
        masked_relative_l2_percent(t, num, ex, bar.jump_times(xp, s.time()), 1.01 * run_.dt));
  }

  const RunContext& run_;
  std::vector<int> index_;
  Kokkos::View<int*, typename Solver::Mem> view_;
  Series series_;
};

}  // namespace tsph::detail
