// run_scene: the one table that turns a run-time scene into a template instantiation.
#include <cmath>
#include <sstream>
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

RunSummary resume_run(const std::string& dir, RunOptions options) {
  const Checkpoint c = read_checkpoint(checkpoint_path(dir));
  std::vector<std::string> overrides;
  std::istringstream ov(c.string("scene.overrides"));
  for (std::string line; std::getline(ov, line);)
    if (!line.empty()) overrides.push_back(line);
  const Scene scene = parse_scene(c.string("scene.text"), c.string("scene.file"), overrides);
  options.out_dir = dir;
  options.scene_text = c.string("scene.text");
  options.overrides = overrides;
  options.resume = &c;
  return run_scene(scene, options);
}

}  // namespace tsph
