// The initial state of a scene, in the order its parts depend on each other: the layout, its
// cells (and cracks), spacing, volumes and masses, fields, boundary combinations, the checks,
// and the order in memory.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "steps.hpp"

namespace tsph {

using namespace detail;

InitialState build_initial_state(const Scene& scene) {
  InitialState s;
  s.dim = scene.dim();
  const bool polygon = scene.particles.shape == ParticleShape::Polygon;
  if (polygon)
    polygon_layout(scene, s);  // its cells too: the loops constrain them
  else if (scene.particles.shape == ParticleShape::Disk)
    disk_layout(scene.particles, s.x, s.y);
  else
    generate_layout(scene.particles, s.x, s.y);
  s.face.assign(s.x.size(), 0);
  s.crack_of.assign(s.x.size(), -1);
  if (s.dim == 1)
    s.mesh = segment_mesh(s.x);
  else if (!polygon)
    split_cracks(scene, s);
  const std::size_t n = s.x.size();
  s.shortest_spacing = scene.spacing();
  if (scene.particles.jitter > 0 || scene.particles.grading != 0 || polygon ||
      scene.particles.shape == ParticleShape::Disk) {  // rings and loops are not a lattice
    for (const auto& cell : s.mesh.cells)
      for (int q = 0; q <= s.dim - 1 + (s.dim == 2); ++q) {
        const int a = cell[q], b = cell[(q + 1) % (s.dim + 1)];
        s.shortest_spacing =
            std::min(s.shortest_spacing, std::hypot(s.x[a] - s.x[b], s.y[a] - s.y[b]));
      }
  }
  if (s.mesh.cells.empty())
    throw SceneError(scene.file, scene.line_of("particles"), "particles",
                     "the layout gives no virtual-particle cells");
  if (s.volume.empty())  // else given with the particles (points_file)
    s.volume = real_volumes(s.mesh, cell_measures(s.mesh, s.x, s.y), n);
  s.mass.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(s.volume[i] > 0))
      throw SceneError(scene.file, scene.line_of("virtual"), "virtual",
                       "real particle " + std::to_string(i) + " at (" + std::to_string(s.x[i]) +
                           ", " + std::to_string(s.y[i]) + ") belongs to no virtual cell");
    s.mass[i] = scene.material.density * s.volume[i];
  }
  for (int c = 0; c < COMPONENTS; ++c) {
    s.field[c].resize(n);
    for (std::size_t i = 0; i < n; ++i) s.field[c][i] = scene.initial[c](s.x[i], s.y[i]);
  }
  const auto groups = boundary_groups(scene);
  assign_combinations(scene, groups, s);
  link_outward_edges(scene, groups, s);
  check_tip_faces(scene, s);
  check_traction_normals(scene, s);
  check_cell_aspect(scene, s);
  check_tip_filter(scene, s);
  s.id.resize(n);
  std::iota(s.id.begin(), s.id.end(), 0L);
  // The order in memory (scene.hpp particles.order): the cell list's cell, R = κ Δx_min.
  if (scene.particles.order != ParticleOrder::Layout)
    reorder_particles(s, scene.particles.order, scene.support_radius(), scene.particles.seed);
  if (!scene.allow_open_edges) check_edges_held(scene, s);  // after the reordering: output indices
  check_probes_on_body(scene, s);
  return s;
}

}  // namespace tsph
