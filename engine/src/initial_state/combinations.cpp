#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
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
      // A force is spread over its own group's length: a particle cannot share two groups'.
      if (outward_owner >= 0 && (grp.turning.force || groups_all[outward_owner].turning.force))
        throw SceneError(scene.file, scene.line_of("boundary." + grp.name), "boundary." + grp.name,
                         "shares the particle (" + std::to_string(x) + ", " + std::to_string(y) +
                             ") with the traction_normal = \"outward\" group \"" +
                             groups_all[outward_owner].name +
                             "\", and one of them carries a force_n_per_m, which is spread over "
                             "its own group's length: let the groups meet at no particle");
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
    // The (n, t) frame turns, so no axis traction can be held with it. Stress components of
    // another group (a roller's σ_xy at the corner it shares with the edge) are checked against
    // the frame once its normal is known (link_outward_edges).
    if (bc.traction_axis != -1)
      throw SceneError(scene.file, scene.line_of("boundary." + groups_all[outward_owner].name),
                       "boundary." + groups_all[outward_owner].name,
                       "is a traction_normal = \"outward\" edge, and the particle (" +
                           std::to_string(x) + ", " + std::to_string(y) +
                           ") is also in a group with an axis traction_normal");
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

namespace {
constexpr int STRESS_BITS = (1 << int(Component::StressXX)) | (1 << int(Component::StressYY)) |
                            (1 << int(Component::StressXY));

/// An outward edge particle i also in a group prescribing x/y stresses (a roller's σ_xy at the
/// corner it shares with the edge): each such component must be fixed by the frame's σ_nn, σ_nt
/// alone, with the same value (σ_xy = σ_nt on an edge of normal ±x). One that involves σ_tt
/// would overrule the constrained law; one that differs contradicts the edge: both refused.
void check_frame_implies_stresses(const Scene& scene, const std::vector<BoundaryGroup>& groups_all,
                                  const InitialState& s, std::size_t i) {
  const auto& c = s.combinations[std::size_t(s.combination[i])];
  if (!(c.mask & STRESS_BITS)) return;
  const auto a = std::size_t(s.edge_prev[i]), b = std::size_t(s.edge_next[i]);
  const double ex = s.x[b] - s.x[a], ey = s.y[b] - s.y[a], len = std::hypot(ex, ey);
  const double nx = ey / len, ny = -ex / len;  // outward: the body on the left of a → b
  const auto& f = c.turning;
  // σ = σ_nn n⊗n + σ_nt (n⊗t + t⊗n) + σ_tt t⊗t (kernels/edge_frame.hpp): per component, its
  // coefficients on σ_nn, σ_nt and σ_tt.
  const std::array<std::array<double, 3>, 3> coef{{{nx * nx, -2 * nx * ny, ny * ny},
                                                   {ny * ny, 2 * nx * ny, nx * nx},
                                                   {nx * ny, nx * nx - ny * ny, -nx * ny}}};
  const Component comps[3] = {Component::StressXX, Component::StressYY, Component::StressXY};
  std::string outward_name;
  for (int g : c.groups)
    if (groups_all[std::size_t(g)].outward) outward_name = groups_all[std::size_t(g)].name;
  for (int k = 0; k < 3; ++k) {
    if (!c.prescribes(comps[k])) continue;
    const auto& pk = c.f[std::size_t(int(comps[k]))];
    const double tol = 1e-9;
    const bool constants = pk.kind == TimeFunction::Kind::Constant &&
                           f.stress_nn.kind == TimeFunction::Kind::Constant &&
                           f.stress_nt.kind == TimeFunction::Kind::Constant && !f.wall && !f.force;
    const double implied = coef[k][0] * f.stress_nn.value + coef[k][1] * f.stress_nt.value;
    const double scale = std::max({1.0, std::abs(implied), std::abs(pk.value)});
    std::string why;
    if (std::abs(coef[k][2]) > tol)
      why = "which involves the stress along the edge (σ_tt, set by the constrained law)";
    else if (!constants || std::abs(implied - pk.value) > tol * scale)
      why = "which the edge's own σ_nn, σ_nt already fix, to a different value";
    if (why.empty()) continue;
    char where[200];
    std::snprintf(where, sizeof where,
                  "is a traction_normal = \"outward\" edge of normal (%.3g, %.3g) at the particle "
                  "(%g, %g), which is also in a group prescribing %s, ",
                  nx + 0.0, ny + 0.0, s.x[i], s.y[i], component_key(comps[k]));
    throw SceneError(scene.file, scene.line_of("boundary." + outward_name),
                     "boundary." + outward_name,
                     std::string(where) + why +
                         ". Only a component the edge's σ_nn, σ_nt fix alone, at the same "
                         "constant value (a roller's stress_xy = 0 at the corner of a free edge "
                         "of normal ±x or ±y), may be prescribed with it");
  }
}
}  // namespace

namespace {
/// A force_n_per_m group's traction F/L: L is the length of the boundary pieces (between
/// neighbours along the boundary of the cells) whose two ends are both in the group, so that a
/// particle's share of the force is F times half its two pieces over L, and an edge from corner
/// to corner has L equal to its length.
void spread_forces(const Scene& scene, InitialState& s, const std::vector<int>& next) {
  const std::size_t n = s.size();
  const auto in_group = [&](std::size_t i, int g) {
    const int c = s.combination[i];
    if (c < 0) return false;
    const auto& gs = s.combinations[std::size_t(c)].groups;
    return std::find(gs.begin(), gs.end(), g) != gs.end();
  };
  for (std::size_t g = 0; g < scene.boundaries.size(); ++g) {
    const auto& grp = scene.boundaries[g];
    if (!grp.turning.force) continue;
    double length = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!in_group(i, int(g)) || next[i] < 0 || !in_group(std::size_t(next[i]), int(g))) continue;
      const auto j = std::size_t(next[i]);
      length += std::hypot(s.x[j] - s.x[i], s.y[j] - s.y[i]);
    }
    if (!(length > 0))
      throw SceneError(scene.file, scene.line_of("boundary." + grp.name + ".force_n_per_m"),
                       "boundary." + grp.name + ".force_n_per_m",
                       "is spread over the group's length along the boundary, and the group has "
                       "no two neighbouring particles on it (a force needs an edge, not a point)");
    for (auto& c : s.combinations)
      if (std::find(c.groups.begin(), c.groups.end(), int(g)) != c.groups.end())
        c.turning.per_length = 1 / length;
  }
}
}  // namespace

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
    check_frame_implies_stresses(scene, groups_all, s, i);
  }
  spread_forces(scene, s, next);
  // The stress components an outward edge's frame implies are held by the frame (it turns with
  // the body; an x/y component would not).
  for (auto& c : s.combinations)
    if (c.traction_axis == BoundaryCombination::OUTWARD) c.mask &= ~STRESS_BITS;
}

}  // namespace tsph::detail
