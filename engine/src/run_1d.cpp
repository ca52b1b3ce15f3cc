#include "run_impl.hpp"

namespace tsph::detail {

// 1D: the Jaumann term vanishes identically (no spin), so only moving-particles is dispatched.
RunSummary run_1d(const Scene& scene, const RunOptions& options) {
  if (scene.effects.moving_particles)
    return run_typed<1, double, EffectSet<true, false>>(scene, options);
  return run_typed<1, double, EffectSet<false, false>>(scene, options);
}

}  // namespace tsph::detail
