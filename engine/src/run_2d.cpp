#include "run_impl.hpp"

namespace tsph::detail {

RunSummary run_2d(const Scene& scene, const RunOptions& options) {
  const bool m = scene.effects.moving_particles, j = scene.effects.jaumann;
  if (m && j) return run_typed<2, double, EffectSet<true, true>>(scene, options);
  if (m) return run_typed<2, double, EffectSet<true, false>>(scene, options);
  if (j) return run_typed<2, double, EffectSet<false, true>>(scene, options);
  return run_typed<2, double, EffectSet<false, false>>(scene, options);
}

}  // namespace tsph::detail
