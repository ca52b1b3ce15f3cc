#pragma once
// What a run settles before it builds a solver: that it fits in memory, and its time steps.
#include "tsph/initial_state.hpp"
#include "tsph/scene.hpp"

namespace tsph::detail {

/// Throws SceneError when the scene's layout needs more memory than the machine has (before it
/// allocates: a bad_alloc midway says less).
void refuse_if_too_large(const Scene& scene);

struct TimeSteps {
  double dt = 0;       // s
  long steps = 0;      // the run ends at step `steps`, at or just past time.end_s
  double courant = 0;  // c Δt / Δx_min with the layout's smallest spacing
};
/// The run's time steps; refuses (SceneError) a Courant number above the accepted limit, more
/// than 1e9 steps, or an end before the first step.
TimeSteps plan_time_steps(const Scene& scene, const InitialState& init);

}  // namespace tsph::detail
