#pragma once
// The vibrating bar's error: stress and displacement of every real particle against the exact
// standing wave at the end of the run (docs/method.md §9).
#include <Kokkos_Core.hpp>

#include "observer.hpp"
#include "tsph/analytic.hpp"

namespace tsph::detail {

template <class Solver>
class VibratingBarErrors : public Observer<Solver> {
 public:
  explicit VibratingBarErrors(const RunContext& run) : run_(run) {}

  void finish(const Solver& s, RunSummary& sum) override {
    if (sum.status != "ok") return;
    const auto& scene = run_.scene;
    const double L = scene.particles.size[0], x0 = scene.particles.origin[0];
    VibratingBar bar{L, scene.material.wave_speed(), scene.material.youngs_modulus,
                     scene.reference.amplitude};
    auto h = s.real().to_host();
    auto hu = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.displacement()[0]);
    std::vector<double> sn, se, un, ue;
    for (std::size_t i = 0; i < run_.init.size(); ++i) {
      const double xr = run_.init.x[i] - x0;
      sn.push_back(double(h.stress(0)(i)));
      se.push_back(bar.stress(xr, s.time()));
      un.push_back(double(hu(i)));
      ue.push_back(bar.displacement(xr, s.time()));
    }
    sum.errors.emplace_back("stress", relative_l2_percent(sn, se));
    sum.errors.emplace_back("displacement", relative_l2_percent(un, ue));
  }

 private:
  const RunContext& run_;
};

}  // namespace tsph::detail
