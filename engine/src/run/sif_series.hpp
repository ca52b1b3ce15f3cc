#pragma once
// The stress intensity at a crack tip (docs/method.md §9), sampled every sif.every steps
// (sif.csv), and its error against Freund's solution.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <memory>

#include "observer.hpp"
#include "series.hpp"
#include "tsph/analytic.hpp"
#include "tsph/sif.hpp"

namespace tsph::detail {

template <class Solver>
class SifSeries : public Observer<Solver> {
 public:
  explicit SifSeries(const RunContext& run)
      : run_(run),
        sampler_(run.scene, run.init),
        view_(device_indices<typename Solver::Mem>("tsph::sif", sampler_.particles())),
        series_{"sif",
                {"t", "t_over_tc", "K", "K_normalised", "fit_residual", "opening_velocity", "K_J",
                 "K_J_normalised", "tip_alt_stress", "tip_alt_opening",
                 "near_tip_stress_normalised", "tip_alt_stress_kj"},
                {}} {}

  void start(const Solver& s) override {
    filter_warning();
    take(s);
  }
  void sample(const Solver& s) override {
    if (s.step_count() % run_.scene.sif.every == 0) take(s);
  }
  void finish(const Solver&, RunSummary& sum) override {
    if (sum.status == "ok" && run_.scene.reference.kind == AnalyticReference::Kind::Freund)
      for (const char* k : {"K", "K_J"}) freund_errors(k, sum);
    if (series_.rows.empty()) return;
    const auto& last = series_.rows.back();
    for (const char* c : {"tip_alt_stress", "tip_alt_opening", "tip_alt_stress_kj"})
      sum.extra.emplace_back(std::string(c) + "_final", last[series_.column(c)]);
    sum.extra.emplace_back("sif_fit_points", double(sampler_.fit_points()));
    sum.extra.emplace_back("j_integral_cells", double(sampler_.j_cells()));
  }
  void write(const std::filesystem::path& dir) const override { series_.write(dir); }
  void record(RunRecord& r) const override { series_.record(r); }
  void save(Checkpoint& c) const override {
    series_.save(c);
    c.reals["sif.state"] = sampler_.state();
  }
  void restore(const Checkpoint& c) override {
    series_.restore(c);
    if (c.reals.count("sif.state")) sampler_.restore(c.real("sif.state"));
  }

 private:
  void take(const Solver& s) {
    const auto g = s.gather(view_);
    std::vector<double> rows(g.data(), g.data() + g.size());
    // gather() returns LayoutRight rows on the host: particle k, field f at k * stride + f.
    const SifSample x = sampler_.evaluate(rows, int(g.extent(1)), s.time());
    series_.add({s.time(), s.time() / sampler_.t_c(), x.k, x.k_normalised, x.fit_residual,
                 x.opening_velocity, x.k_j, x.k_j_normalised, x.tip_alt_stress, x.tip_alt_opening,
                 x.near_tip_stress, x.tip_alt_stress_kj});
  }
  /// Normalised K (`k` = "K": the stress fit, "K_J": the J integral) against multiplier ×
  /// Freund on the scene's t/t_c window.
  void freund_errors(const std::string& k, RunSummary& sum) const {
    const auto& ref = run_.scene.reference;
    const std::size_t tc_col = series_.column("t_over_tc"),
                      k_col = series_.column(k + "_normalised");
    std::vector<double> num, ex;
    double max_rel = 0, before = 0;
    for (const auto& row : series_.rows) {
      const double tc = row[tc_col], kn = row[k_col];
      if (tc < 0.95) before = std::max(before, std::abs(kn));
      if (tc < ref.window_tc[0] || tc > ref.window_tc[1]) continue;
      const double k_ex = ref.multiplier * freund_normalised(tc, run_.scene.material.poisson_ratio);
      num.push_back(kn);
      ex.push_back(k_ex);
      max_rel = std::max(max_rel, std::abs(kn - k_ex) / std::abs(k_ex));
    }
    sum.errors.emplace_back(k + "_normalised", relative_l2_percent(num, ex));
    sum.extra.emplace_back(k + "_max_relative_error_percent", 100 * max_rel);
    sum.extra.emplace_back(k + "_before_0.95tc_max_abs", before);
  }
  // A tip filter on the stress that reaches into the stress fit's window smooths what the fit
  // reads (docs/results/stability/tip_mode.md: Model F at 0.1 m: the stress-fit K 13.5 % from
  // Freund with it, 6.41 % without).
  void filter_warning() const {
    const auto& scene = run_.scene;
    if (!(scene.tip_filter.enabled && scene.tip_filter.stress)) return;
    const double radius = scene.tip_filter_radius();
    for (const auto& t : scene.tip_filter.tips) {
      const double d = std::hypot(t[0] - scene.sif.tip[0], t[1] - scene.sif.tip[1]);
      if (radius > scene.sif.window[0] - d) {
        run_.warnings.push_back("tip_filter: the stress filter's radius (" +
                                std::to_string(radius) +
                                " m) reaches into the stress fit's window (sif.window_m from " +
                                std::to_string(scene.sif.window[0]) +
                                " m): the stress-fit K reads filtered stress; K_J does not");
        return;
      }
    }
  }

  const RunContext& run_;
  SifSampler sampler_;
  Kokkos::View<int*, typename Solver::Mem> view_;
  Series series_;
};

}  // namespace tsph::detail
