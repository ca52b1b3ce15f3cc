#pragma once
// The solver's data, and nothing else: the two particle sets, the virtual cells, the per-pair
// weights, the boundary tables, the treatments' plans, time and step. The phases of a step are
// free functions of it (solver/geometry.hpp, solver/weights.hpp, solver/taylor_steps.hpp,
// diagnostics/, solver/checkpoint.hpp); tsph::Solver (solver/solver.hpp) owns one and runs
// them in order.
#include <Kokkos_Core.hpp>

#include <stdexcept>
#include <string>
#include <vector>

#include "tsph/boundary/boundary_conditions.hpp"
#include "tsph/effects.hpp"
#include "tsph/fixed_order_sum.hpp"
#include "tsph/kernels/elasticity.hpp"
#include "tsph/pair_sources.hpp"
#include "tsph/pair_weights.hpp"
#include "tsph/particle_set.hpp"
#include "tsph/position_relaxation.hpp"
#include "tsph/scene.hpp"
#include "tsph/tip_filter.hpp"
#include "tsph/treatments/tip_faces.hpp"

namespace tsph {

/// A stop the run cannot recover from (singular operator, blow-up): what, where, when.
struct RunFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};
/// A RunFailure of the particle arrangement: particles crossed, a cell that cannot be re-made,
/// a correction matrix gone singular. The run adds advice on how the particles move.
struct GeometryFailure : RunFailure {
  /// The scene key to name when this happens before the first step (the layout's own fault).
  explicit GeometryFailure(const std::string& what, std::string key = "particles")
      : RunFailure(what), scene_key(std::move(key)) {}
  std::string scene_key;
};

template <int D, class S, class E, class X>
struct SolverState {
  static constexpr int Dim = D;
  using Scalar = S;
  using Effects = E;
  using ExecSpace = X;
  using Mem = typename ExecSpace::memory_space;
  using Set = ParticleSet<Dim, Scalar, Mem>;
  using Field = Kokkos::View<Scalar*, Mem>;
  static constexpr int NS = voigt_size(Dim);
  static constexpr int CORNERS = Dim + 1;

  Scene scene;
  ExecSpace exec;
  double dt = 0, t = 0, t0 = 0;
  long step = 0;
  mutable SumScratch<ExecSpace> sum_scratch;  // the block sums of the fixed-order reductions

  // The material and the operators' rules.
  Elasticity<Dim, Scalar> law;
  Scalar nu_bar = 0, e_bar = 0;  // the constrained law of a traction edge (method: §5.4)
  Scalar radius = 0;             // the kernel's support R = κ Δx
  ValueRule real_rule = ValueRule::Fpm, virtual_rule = ValueRule::Shepard;
  bool vertex_values = true;  // virtual values as cell-vertex averages (linear-exact)
  LoopStrategy strategy;

  // The particles.
  Set real, virt;
  Kokkos::Array<Field, Dim> disp;
  Kokkos::View<int*, Mem> real_face, real_crack, virtual_face, virtual_crack;

  // The virtual cells.
  Kokkos::View<int* [3], Mem> cells;
  Kokkos::View<int* [3], Mem> facets;  // boundary_facets() of the cells
  Field cell_weight;                   // Mesh::weight (empty: all 1)
  Field area0;                         // the measures of a fresh mesh, the quality reference
  Kokkos::View<int*, Mem> incident_offsets, incident;  // cells of each real particle (CSR)
  bool mesh_fresh = true;
  int retriangulations = 0;

  // The pairs, the boundaries, the treatments.
  PairWeights<Dim, Scalar, Mem> to_virtual, to_real;
  int fpm_fallbacks = 0;
  double worst_conditioning = 1;  // min over the run's weights of det(M)/τ^d, both directions
  BoundaryConditions<Dim, Scalar, Mem> boundary;
  TipFilter<Dim, Scalar, Mem> tip_filter;
  TipFaces<Mem> tip_faces;
  PositionRelaxation<Dim, Scalar, Mem> relax;  // time.position_relaxation

  std::vector<std::string> log;  // events worth a line in the run's log (re-triangulations)
};

/// "(x, y)" of particle i of a host mirror.
template <class HostSet>
std::string position_text(const HostSet& h, int i) {
  std::string s = "(";
  for (int d = 0; d < HostSet::dim; ++d)
    s += (d ? ", " : "") + std::to_string(double(h.position(d)(i)));
  return s + ")";
}

}  // namespace tsph
