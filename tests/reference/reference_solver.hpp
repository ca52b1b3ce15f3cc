#pragma once
// Serial reference implementation of method.md, for tests only: plain loops, brute-force
// neighbours, Eigen for the small matrices, double precision, no Kokkos and no engine kernels.
// It shares nothing with the engine but the Scene struct (engine/tsph/scene.hpp).
#include <array>
#include <vector>

#include "tsph/scene.hpp"

namespace tsph::reference {

/// Real-particle state. 1D uses x[i][0], v[i][0], sigma[i][0] only (the rest stays 0).
struct RefState {
  std::vector<std::array<double, 2>> x, v, u;   // position, velocity, displacement
  std::vector<std::array<double, 3>> sigma;     // Voigt (xx, yy, xy)
  std::vector<double> mass;                      // fixed
  std::vector<double> volume;                    // current (recomputed from the mesh)
  double t = 0;
};

/// Virtual-particle cells: 1D segments {a, b, -1}; 2D triangles {a, b, c} counter-clockwise.
struct RefMesh {
  std::vector<std::array<int, 3>> cells;
};

/// Runs `steps` time steps of size dt from `initial` (real particles at time initial.t).
/// Boundary groups, kernel options, material and effects come from `scene`; a particle's
/// groups are found with the selectors on its initial position.
RefState run_reference(const Scene& scene, const RefState& initial, const RefMesh& mesh,
                       double dt, int steps);

}  // namespace tsph::reference
