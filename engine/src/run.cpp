// run_scene: the one table that turns a run-time scene into a template instantiation.
#include <cmath>
#include <stdexcept>

#include "tsph/run.hpp"

namespace tsph {

namespace detail {
RunSummary run_1d(const Scene& scene, const RunOptions& options);
RunSummary run_2d(const Scene& scene, const RunOptions& options);
}  // namespace detail

double scene_dt(const Scene& scene, double min_spacing) {
  if (scene.time.dt > 0) return scene.time.dt;
  return scene.time.courant * min_spacing / scene.material.wave_speed();
}

RunSummary run_scene(const Scene& scene, const RunOptions& options) {
  return scene.dim() == 1 ? detail::run_1d(scene, options) : detail::run_2d(scene, options);
}

}  // namespace tsph
