#pragma once
// The stable Courant number of the scheme, and the check a run makes before it starts.
// Host-only.
#include "tsph/scene.hpp"

namespace tsph {

/// Largest stable Courant number C = c Δt / Δx_min for support ratio κ, as measured by the
/// stability map (`./tsph study stability`, docs/stability/stability.md): 1D the shock bar with
/// fixed ends, 2D a plane wave on triangle centroids; linear between the measured κ, the first
/// value below them, 0 beyond the largest κ with a stable C (1D 3.0, 2D 2.4).
double stable_courant(int dim, double kappa);

/// Throws SceneError (key time.courant or time.dt_s) when the scene's Courant number `courant`
/// exceeds stable_courant(...) and the scene does not say allow_unstable = true.
void check_courant(const Scene& scene, double courant);

}  // namespace tsph
