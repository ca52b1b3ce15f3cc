#include "tsph/initial_state.hpp"

#include <cmath>
#include <map>

namespace tsph {

std::vector<double> cell_measures(const Mesh& mesh, const std::vector<double>& x,
                                  const std::vector<double>& y) {
  std::vector<double> m(mesh.cells.size());
  for (std::size_t c = 0; c < mesh.cells.size(); ++c) {
    const auto& v = mesh.cells[c];
    if (mesh.dim == 1) {
      m[c] = std::abs(x[v[1]] - x[v[0]]);
    } else {
      m[c] = 0.5 * ((x[v[1]] - x[v[0]]) * (y[v[2]] - y[v[0]]) -
                    (x[v[2]] - x[v[0]]) * (y[v[1]] - y[v[0]]));
    }
  }
  return m;
}

std::vector<double> real_volumes(const Mesh& mesh, const std::vector<double>& measures,
                                 std::size_t n_real) {
  std::vector<double> vol(n_real, 0.0);
  const int corners = mesh.dim + 1;
  for (std::size_t c = 0; c < mesh.cells.size(); ++c)
    for (int k = 0; k < corners; ++k) vol[mesh.cells[c][k]] += measures[c] / corners;
  return vol;
}

InitialState build_initial_state(const Scene& scene) {
  InitialState s;
  s.dim = scene.dim();
  generate_layout(scene.particles, s.x, s.y);
  const std::size_t n = s.x.size();
  s.mesh = s.dim == 1 ? segment_mesh(s.x) : delaunay_mesh(s.x, s.y, scene.virtuals);
  if (s.mesh.cells.empty())
    throw SceneError(scene.file, 0, "particles", "the layout gives no virtual-particle cells");
  s.volume = real_volumes(s.mesh, cell_measures(s.mesh, s.x, s.y), n);
  s.mass.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(s.volume[i] > 0))
      throw SceneError(scene.file, 0, "virtual",
                       "real particle " + std::to_string(i) + " at (" + std::to_string(s.x[i]) +
                           ", " + std::to_string(s.y[i]) + ") belongs to no virtual cell");
    s.mass[i] = scene.material.density * s.volume[i];
  }
  for (int c = 0; c < COMPONENTS; ++c) {
    s.field[c].resize(n);
    for (std::size_t i = 0; i < n; ++i) s.field[c][i] = scene.initial[c](s.x[i], s.y[i]);
  }

  // Group membership on the initial positions; a particle's combination is the union (§5.6).
  const double default_tol = 0.25 * scene.min_spacing();
  s.group_sizes.assign(scene.boundaries.size(), 0);
  s.combination.assign(n, -1);
  std::map<std::vector<int>, int> index_of;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<int> groups;
    for (std::size_t g = 0; g < scene.boundaries.size(); ++g) {
      const auto& sel = scene.boundaries[g].where;
      if (sel.contains(s.x[i], s.y[i], sel.tol >= 0 ? sel.tol : default_tol)) {
        groups.push_back(int(g));
        ++s.group_sizes[g];
      }
    }
    if (groups.empty()) continue;
    auto it = index_of.find(groups);
    if (it == index_of.end()) {
      BoundaryCombination bc;
      bc.groups = groups;
      for (int g : groups) {
        const auto& grp = scene.boundaries[g];
        for (const auto& [comp, f] : grp.prescribed) {
          const int k = int(comp);
          if (bc.mask & (1 << k)) {
            if (!(bc.f[k] == f))
              throw SceneError(scene.file, 0, "boundary." + grp.name,
                               std::string("prescribes ") + component_key(comp) +
                                   " differently from another group at the particle (" +
                                   std::to_string(s.x[i]) + ", " + std::to_string(s.y[i]) + ")");
            continue;
          }
          bc.mask |= 1 << k;
          bc.f[k] = f;
        }
        if (grp.traction) {
          const int axis = std::abs(grp.normal[0]) > 0.5 ? 0 : 1;
          bc.traction_axis = bc.traction_axis == -1 || bc.traction_axis == axis ? axis : -2;
        }
      }
      if (bc.traction_axis == -2) bc.traction_axis = -1;  // corner of two traction edges
      it = index_of.emplace(groups, int(s.combinations.size())).first;
      s.combinations.push_back(bc);
    }
    s.combination[i] = it->second;
    const auto& bc = s.combinations[it->second];
    for (int k = 0; k < COMPONENTS; ++k)
      if (bc.mask & (1 << k)) s.field[k][i] = bc.f[k](0.0);  // §5.1
  }
  for (std::size_t g = 0; g < scene.boundaries.size(); ++g)
    if (s.group_sizes[g] == 0)
      throw SceneError(scene.file, 0, "boundary." + scene.boundaries[g].name,
                       "selects no particle (check 'where' and its tolerance)");
  return s;
}

}  // namespace tsph
