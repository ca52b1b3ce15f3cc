#include "setup.hpp"

#include <cmath>
#include <string>

#include "observer.hpp"
#include "tsph/run.hpp"
#include "tsph/stability.hpp"

namespace tsph::detail {

void refuse_if_too_large(const Scene& scene) {
  const double need = estimated_run_bytes(scene), have = available_memory_bytes();
  if (!(need > have)) return;
  const char* key =
      scene.particles.shape == ParticleShape::Disk ? "particles.rings" : "particles.count";
  throw SceneError(scene.file, scene.line_of(key), key,
                   "asks for " + short_number(layout_particle_count(scene)) +
                       " real particles, which need about " + short_number(need / 1e9) +
                       " GB (the measured " + short_number(need / layout_particle_count(scene)) +
                       " bytes per particle), more than the " + short_number(have / 1e9) +
                       " GB this machine has");
}

TimeSteps plan_time_steps(const Scene& scene, const InitialState& init) {
  TimeSteps t;
  t.dt = scene_dt(scene, init);
  t.courant = scene.material.wave_speed() * t.dt / init.shortest_spacing;
  check_courant(scene, t.courant);
  const double ratio = scene.time.end / t.dt;
  if (!(ratio <= 1e9))  // also NaN: the parser's estimate uses the nominal spacing
    throw SceneError(scene.file, 0, "time.end_s",
                     "needs " + std::to_string(ratio) + " steps of dt = " + std::to_string(t.dt) +
                         " s (the layout's smallest spacing is " +
                         std::to_string(init.shortest_spacing) + " m); at most 1e9 are allowed");
  t.steps = std::abs(ratio - std::round(ratio)) < 1e-9 * ratio ? long(std::round(ratio))
                                                               : long(std::ceil(ratio));
  if (t.steps < 1 || ratio < 1 - 1e-9)
    throw SceneError(scene.file, scene.line_of("time.end_s"), "time.end_s",
                     "is " + short_number(scene.time.end) + " s, shorter than one time step (" +
                         short_number(t.dt) + " s): the run would go " +
                         short_number(t.dt / scene.time.end) + " times past it");
  return t;
}

}  // namespace tsph::detail
