#include "run_impl.hpp"

namespace tsph::detail {

// 1D: the Jaumann term vanishes identically (no spin), so only moving-particles is dispatched.
template <class Scalar>
RunSummary run_1d_typed(const Scene& scene, const RunOptions& options) {
  if (scene.effects.moving_particles)
    return run_typed<1, Scalar, EffectSet<true, false>>(scene, options);
  return run_typed<1, Scalar, EffectSet<false, false>>(scene, options);
}

RunSummary run_1d(const Scene& scene, const RunOptions& options) {
  return scene.precision == Precision::Float ? run_1d_typed<float>(scene, options)
                                             : run_1d_typed<double>(scene, options);
}

}  // namespace tsph::detail
