#include <array>
#include <cmath>
#include <map>
#include <string>

#include "steps.hpp"

namespace tsph::detail {

std::vector<BoundaryGroup> boundary_groups(const Scene& scene) {
  // Crack faces are traction-free edges (§5.7): one implicit group per crack.
  std::vector<BoundaryGroup> groups_all = scene.boundaries;
  for (std::size_t k = 0; k < scene.cracks.size(); ++k) {
    const auto& c = scene.cracks[k];
    BoundaryGroup g;
    g.name = "crack[" + std::to_string(k) + "].faces";
    const bool horizontal = c.tip[1] == c.mouth[1];
    TimeFunction zero;
    g.prescribed = {{horizontal ? Component::StressYY : Component::StressXX, zero},
                    {Component::StressXY, zero}};
    g.traction = true;
    g.normal = horizontal ? std::array<double, 2>{0, 1} : std::array<double, 2>{1, 0};
    groups_all.push_back(g);
  }
  return groups_all;
}

namespace {
/// The union of the prescriptions of `groups` (indices into `groups_all`), met first at the
/// particle (x, y).
BoundaryCombination combine(const Scene& scene, const std::vector<BoundaryGroup>& groups_all,
                            const std::vector<int>& groups, double x, double y) {
  BoundaryCombination bc;
  bc.groups = groups;
  std::array<int, COMPONENTS> owner{};  // the group that prescribed each component first
  int outward_owner = -1;
  for (int g : groups) {
    const auto& grp = groups_all[g];
    for (const auto& [comp, f] : grp.prescribed) {
      const int k = int(comp);
      if (bc.mask & (1 << k)) {
        if (!(bc.f[k] == f))
          throw SceneError(
              scene.file, scene.line_of("boundary." + grp.name), "boundary." + grp.name,
              std::string("prescribes ") + component_key(comp) + " differently from group \"" +
                  groups_all[owner[k]].name + "\" at the particle (" + std::to_string(x) + ", " +
                  std::to_string(y) + ")");
        continue;
      }
      bc.mask |= 1 << k;
      bc.f[k] = f;
      owner[k] = g;
    }
    if (grp.outward) {
      if (outward_owner >= 0 && !(bc.turning == grp.turning))
        throw SceneError(scene.file, scene.line_of("boundary." + grp.name), "boundary." + grp.name,
                         "prescribes stress_nn, stress_nt or velocity differently from group \"" +
                             groups_all[outward_owner].name + "\" at the particle (" +
                             std::to_string(x) + ", " + std::to_string(y) + ")");
      outward_owner = g;
      bc.turning = grp.turning;
    } else if (grp.traction) {
      const int axis = std::abs(grp.normal[0]) > 0.5 ? 0 : 1;
      bc.traction_axis = bc.traction_axis == -1 || bc.traction_axis == axis ? axis : -2;
    }
  }
  if (outward_owner >= 0) {
    // The (n, t) frame turns, so no x/y stress component can be held with it.
    const int stress_bits = (1 << int(Component::StressXX)) | (1 << int(Component::StressYY)) |
                            (1 << int(Component::StressXY));
    if (bc.traction_axis != -1 || (bc.mask & stress_bits))
      throw SceneError(scene.file, scene.line_of("boundary." + groups_all[outward_owner].name),
                       "boundary." + groups_all[outward_owner].name,
                       "is a traction_normal = \"outward\" edge, and the particle (" +
                           std::to_string(x) + ", " + std::to_string(y) +
                           ") is also in a group prescribing stress_xx, stress_yy or stress_xy "
                           "or an axis traction_normal");
    bc.traction_axis = BoundaryCombination::OUTWARD;
  }
  if (bc.traction_axis == -2) bc.traction_axis = -1;  // corner of two traction edges
  return bc;
}
}  // namespace

// Group membership on the initial positions; a particle's combination is the union (§5.6).
void assign_combinations(const Scene& scene, const std::vector<BoundaryGroup>& groups_all,
                         InitialState& s) {
  const std::size_t n = s.size();
  const double default_tol = 0.25 * scene.spacing();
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
    if (s.crack_of[i] >= 0) groups.push_back(int(scene.boundaries.size()) + s.crack_of[i]);
    if (groups.empty()) continue;
    auto it = index_of.find(groups);
    if (it == index_of.end()) {
      it = index_of.emplace(groups, int(s.combinations.size())).first;
      s.combinations.push_back(combine(scene, groups_all, groups, s.x[i], s.y[i]));
    }
    s.combination[i] = it->second;
    const auto& bc = s.combinations[it->second];
    for (int k = 0; k < COMPONENTS; ++k)
      if (bc.mask & (1 << k)) s.field[k][i] = bc.f[k](0.0);  // §5.1
  }
  for (std::size_t g = 0; g < scene.boundaries.size(); ++g)
    if (s.group_sizes[g] == 0)
      throw SceneError(scene.file, scene.line_of("boundary." + scene.boundaries[g].name),
                       "boundary." + scene.boundaries[g].name,
                       "selects no particle (check 'where' and its tolerance)");
}

void link_outward_edges(const Scene& scene, const std::vector<BoundaryGroup>& groups_all,
                        InitialState& s) {
  const std::size_t n = s.size();
  bool any_outward = false;
  for (const auto& c : s.combinations)
    any_outward = any_outward || c.traction_axis == BoundaryCombination::OUTWARD;
  if (!any_outward) return;
  std::vector<int> prev, next;
  boundary_neighbours(s.mesh, n, prev, next, scene.file, "virtual");
  s.edge_prev.assign(n, -1);
  s.edge_next.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = s.combination[i];
    if (c < 0 || s.combinations[c].traction_axis != BoundaryCombination::OUTWARD) continue;
    if (prev[i] < 0 || next[i] < 0) {
      std::string name;
      for (int g : s.combinations[c].groups)
        if (groups_all[g].outward) name = groups_all[g].name;
      throw SceneError(scene.file, scene.line_of("boundary." + name), "boundary." + name,
                       "is a traction_normal = \"outward\" edge, but its particle " +
                           std::to_string(i) + " at (" + std::to_string(s.x[i]) + ", " +
                           std::to_string(s.y[i]) +
                           ") is not on the boundary of the cells (check 'where' and tol_m)");
    }
    // Where the edge meets a side that is not one (a corner with a clamped side), its normal
    // is this edge's own, from its neighbour on the edge: the union of §5.6, not the
    // bisector of the two sides (that zeroes σ_nn, σ_nt on a diagonal at a clamped corner and
    // drives an odd-even velocity mode along the free edge; tests/test_cantilever.cpp
    // Cantilever.ClampedCornerOfAnOutwardEdgeTakesTheEdgesNormal).
    const auto on_edge = [&](int p) {
      const int cp = s.combination[std::size_t(p)];
      return cp >= 0 &&
             s.combinations[std::size_t(cp)].traction_axis == BoundaryCombination::OUTWARD;
    };
    const bool prev_on = on_edge(prev[i]), next_on = on_edge(next[i]);
    s.edge_prev[i] = prev_on || !next_on ? prev[i] : int(i);
    s.edge_next[i] = next_on || !prev_on ? next[i] : int(i);
  }
}

}  // namespace tsph::detail
