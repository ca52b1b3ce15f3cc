#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>

#include "steps.hpp"

namespace tsph::detail {

// [tip_faces]: every tip must be a real particle (the solver takes the nearest one).
void check_tip_faces(const Scene& scene, const InitialState& s) {
  for (const auto& tip : scene.tip_faces.tips) {
    const double best = nearest_particle(s, tip).second;
    if (!(best <= 0.5 * scene.spacing()))
      throw SceneError(scene.file, scene.line_of("tip_faces.tip_m"), "tip_faces.tip_m",
                       "no real particle within half a spacing of the tip (" +
                           std::to_string(tip[0]) + ", " + std::to_string(tip[1]) +
                           "); the nearest is " + std::to_string(best) + " m away");
  }
}

// Moving particles re-triangulate a cell past virtual.max_aspect; a layout whose own cells are
// past it would re-triangulate into the same cells at the first step and stop there.
void check_cell_aspect(const Scene& scene, const InitialState& s) {
  if (!(scene.effects.moving_particles && s.dim == 2)) return;
  double worst = 0;
  for (const auto& c : s.mesh.cells) {
    const double e1x = s.x[c[1]] - s.x[c[0]], e1y = s.y[c[1]] - s.y[c[0]];
    const double e2x = s.x[c[2]] - s.x[c[0]], e2y = s.y[c[2]] - s.y[c[0]];
    const double twice_area = std::abs(e1x * e2y - e2x * e1y);
    const double l3x = e2x - e1x, l3y = e2y - e1y;
    const double lmax =
        std::max({e1x * e1x + e1y * e1y, e2x * e2x + e2y * e2y, l3x * l3x + l3y * l3y});
    if (twice_area > 0) worst = std::max(worst, lmax / twice_area);
  }
  if (worst > scene.virtuals.max_aspect)
    throw SceneError(scene.file, scene.line_of("virtual.max_aspect"), "virtual.max_aspect",
                     "is " + std::to_string(scene.virtuals.max_aspect) +
                         ", but the layout's own virtual cells reach an aspect ratio (longest "
                         "edge / its altitude) of " +
                         std::to_string(worst) +
                         ": with moving particles every step would re-triangulate them. Make "
                         "the spacing more even (particles.count), or raise max_aspect");
}

// [tip_filter]: a filter whose disk holds no real particle filters nothing.
void check_tip_filter(const Scene& scene, const InitialState& s) {
  const double radius = scene.tip_filter_radius();
  for (const auto& tip :
       scene.tip_filter.enabled ? scene.tip_filter.tips : std::vector<std::array<double, 2>>{}) {
    const double best = nearest_particle(s, tip).second;
    if (!(best <= radius))
      throw SceneError(scene.file, scene.line_of("tip_filter.tip_m"), "tip_filter.tip_m",
                       "the filter's disk of radius " + std::to_string(radius) + " m around (" +
                           std::to_string(tip[0]) + ", " + std::to_string(tip[1]) +
                           ") holds no real particle (the nearest is " + std::to_string(best) +
                           " m away): it would filter nothing");
  }
}

// A probe reads the nearest real particle: one farther than the longest cell edge is off the
// body.
void check_probes_on_body(const Scene& scene, const InitialState& s) {
  double longest = 0;
  for (const auto& c : s.mesh.cells)
    for (int q = 0; q <= s.dim - 1 + (s.dim == 2); ++q) {
      const int a = c[q], b = c[(q + 1) % (s.dim + 1)];
      longest = std::max(longest, std::hypot(s.x[a] - s.x[b], s.y[a] - s.y[b]));
    }
  for (std::size_t k = 0; k < scene.probes.size(); ++k) {
    const auto& p = scene.probes[k];
    const double d = nearest_particle(s, p.at).second;
    if (d > longest)
      throw SceneError(scene.file, scene.line_of("probe[" + std::to_string(k) + "].at_m"),
                       "probe[" + std::to_string(k) + "].at_m",
                       "probe \"" + p.name + "\" is " + std::to_string(d) +
                           " m from the nearest real particle, farther than the longest cell "
                           "edge (" +
                           std::to_string(longest) + " m): it is off the body");
  }
}

/// Open edges (scene.hpp allow_open_edges). 1D: both ends of the line need velocity_x or
/// stress_xx. 2D: every real particle on the boundary of the cells must be held across each of
/// its boundary edges (v_n or σ_nn prescribed) and along it (v_t or σ_nt): by an "outward"
/// traction edge, by both velocities, by all three stresses, or, on an axis-aligned edge, by one
/// of each pair. An "outward" edge holds its own facets; at a corner where it meets another
/// side, that side's facet must be held too. Crack tips are exempt (the faces end there, §5.7).
/// Throws SceneError naming the first particle that is not, its edge's normal and what is missing.
void check_edges_held(const Scene& scene, const InitialState& s) {
  const auto bit = [](Component c) { return 1 << int(c); };
  const auto mask_of = [&](int p) {
    const int c = s.combination[std::size_t(p)];
    return c >= 0 ? s.combinations[std::size_t(c)].mask : 0;
  };
  const auto facets = boundary_facets(s.mesh);  // 1D: (end, other end, -1); 2D: (a, b, c), a → b
  if (s.dim == 1) {                             // the two ends of the line: v or σ
    for (const auto& f : facets)
      if (const int p = f[0];
          !(mask_of(p) & (bit(Component::VelocityX) | bit(Component::StressXX))))
        throw SceneError(
            scene.file, scene.line_of("boundary"), "boundary",
            "the end particle " + std::to_string(p) +
                " at x = " + std::to_string(s.x[std::size_t(p)]) +
                " has neither velocity_x nor stress_xx prescribed. Every condition "
                "is a Dirichlet prescription (docs/method.md §5): an end without one is "
                "not free (it absorbs the waves that reach it). For a free end add "
                "a group with stress_xx = 0; set allow_open_edges = true to run it "
                "as it is");
    return;
  }
  std::set<int> tips;
  for (const auto& c : scene.cracks) tips.insert(nearest_particle(s, c.tip).first);
  const auto outward = [&](int p) {
    const int c = s.combination[std::size_t(p)];
    return c >= 0 && s.combinations[std::size_t(c)].traction_axis == BoundaryCombination::OUTWARD;
  };
  for (const auto& f : facets) {
    const int a = f[0], b = f[1];
    const double ex = s.x[b] - s.x[a], ey = s.y[b] - s.y[a], len = std::hypot(ex, ey);
    const double nx = ey / len, ny = -ex / len;  // outward: the cells are counter-clockwise
    for (const int p : {a, b}) {
      if (tips.count(p)) continue;
      const int m = mask_of(p);
      bool vx = m & bit(Component::VelocityX), vy = m & bit(Component::VelocityY);
      bool sxx = m & bit(Component::StressXX), syy = m & bit(Component::StressYY);
      bool sxy = m & bit(Component::StressXY);
      if (outward(p)) {
        // Along the edge (both ends on it, or the facet within 45° of p's own normal: the edge
        // going on into a clamp's corner) the frame holds the facet. Across a corner, p is held
        // by its other groups and by the components its frame fixes alone (σ_xx, σ_xy on an
        // edge of normal ±x).
        if (outward(a == p ? b : a)) continue;
        const auto q = std::size_t(p);
        const auto pa = std::size_t(s.edge_prev[q]), pb = std::size_t(s.edge_next[q]);
        const double fx = s.x[pb] - s.x[pa], fy = s.y[pb] - s.y[pa], fl = std::hypot(fx, fy);
        const double ox = fy / fl, oy = -fx / fl;
        if (ox * nx + oy * ny > InitialState::CORNER_COS) continue;
        const double tol = 1e-9;
        sxx = sxx || oy * oy < tol;
        syy = syy || ox * ox < tol;
        sxy = sxy || std::abs(ox * oy) < tol;
      }
      if ((vx && vy) || (sxx && syy && sxy)) continue;
      std::string missing;
      const double axis_tol = 1e-6;
      if (std::abs(ny) < axis_tol) {  // normal ±x
        if (!vx && !sxx)
          missing = "neither velocity_x nor stress_xx (across the edge)";
        else if (!vy && !sxy)
          missing = "neither velocity_y nor stress_xy (along the edge)";
      } else if (std::abs(nx) < axis_tol) {  // normal ±y
        if (!vy && !syy)
          missing = "neither velocity_y nor stress_yy (across the edge)";
        else if (!vx && !sxy)
          missing = "neither velocity_x nor stress_xy (along the edge)";
      } else {
        missing =
            "an inclined edge held neither by traction_normal = \"outward\" nor by both "
            "velocities nor by all three stresses";
      }
      if (missing.empty()) continue;
      char where[160];
      std::snprintf(where, sizeof where,
                    "real particle %d at (%g, %g), on an edge of outward "
                    "normal (%.3g, %.3g), has ",
                    p, s.x[std::size_t(p)], s.y[std::size_t(p)], nx + 0.0, ny + 0.0);
      throw SceneError(
          scene.file, 0, "boundary",
          std::string(where) + missing +
              " prescribed. Every condition is a Dirichlet prescription (docs/method.md §5): an "
              "edge "
              "without one is not free, and such edges are unstable. For a free edge add a group "
              "with traction_normal (and stress_nn = stress_nt = 0, or the axis stresses = 0); "
              "set allow_open_edges = true to run it as it is");
    }
  }
}

/// A traction edge given an axis normal (traction_normal = [1, 0], ...) must lie across that
/// axis: the outward normals of its boundary facets (cell edges of one cell, both ends in the
/// group) must be, on average, closer to that axis than to the other one. An edge given the
/// wrong axis has its σ_nn and σ_nt taken from the wrong stress components.
void check_traction_normals(const Scene& scene, const InitialState& s) {
  if (s.dim != 2) return;
  std::map<std::pair<int, int>, std::pair<int, int>> edges;  // (a < b) → (count, third vertex)
  for (const auto& c : s.mesh.cells)
    for (int q = 0; q < 3; ++q) {
      const int a = c[q], b = c[(q + 1) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      ++e.first;
      e.second = c[(q + 2) % 3];
    }
  auto in_group = [&](int i, int g) {
    const int c = s.combination[std::size_t(i)];
    if (c < 0) return false;
    const auto& gs = s.combinations[std::size_t(c)].groups;
    return std::find(gs.begin(), gs.end(), g) != gs.end();
  };
  for (std::size_t g = 0; g < scene.boundaries.size(); ++g) {
    const BoundaryGroup& grp = scene.boundaries[g];
    if (!grp.traction || grp.outward) continue;
    const int axis = std::abs(grp.normal[0]) > 0.5 ? 0 : 1;
    double along = 0, across = 0;
    for (const auto& [ab, e] : edges) {
      if (e.first != 1 || !in_group(ab.first, int(g)) || !in_group(ab.second, int(g))) continue;
      const double dx = s.x[ab.second] - s.x[ab.first], dy = s.y[ab.second] - s.y[ab.first];
      const double len = std::hypot(dx, dy);
      if (!(len > 0)) continue;
      const double n[2] = {dy / len, -dx / len};  // unit normal of the facet (either side)
      along += std::abs(n[axis]);
      across += std::abs(n[1 - axis]);
    }
    if (across > along) {
      const std::string key = "boundary." + grp.name + ".traction_normal";
      throw SceneError(scene.file, scene.line_of(key), key,
                       std::string("takes σ_nn and σ_nt on the ") + (axis == 0 ? "x" : "y") +
                           " axis, but the group's boundary faces the " + (axis == 0 ? "y" : "x") +
                           " axis (its facets' normals are closer to " +
                           (axis == 0 ? "[0, ±1]" : "[±1, 0]") + "): give " +
                           (axis == 0 ? "[0, 1] or [0, -1]" : "[1, 0] or [-1, 0]") +
                           ", or \"outward\"");
    }
  }
}

}  // namespace tsph::detail
