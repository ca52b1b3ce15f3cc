#include "run_impl.hpp"

namespace tsph::detail {

template <class Scalar>
RunSummary run_2d_typed(const Scene& scene, const RunOptions& options) {
  const bool m = scene.effects.moving_particles, j = scene.effects.jaumann;
  if (m && j) return run_typed<2, Scalar, EffectSet<true, true>>(scene, options);
  if (m) return run_typed<2, Scalar, EffectSet<true, false>>(scene, options);
  if (j) return run_typed<2, Scalar, EffectSet<false, true>>(scene, options);
  return run_typed<2, Scalar, EffectSet<false, false>>(scene, options);
}

RunSummary run_2d(const Scene& scene, const RunOptions& options) {
  return scene.precision == Precision::Float ? run_2d_typed<float>(scene, options)
                                             : run_2d_typed<double>(scene, options);
}

}  // namespace tsph::detail
