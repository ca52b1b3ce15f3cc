#include <cmath>
#include <string>

#include "steps.hpp"

namespace tsph::detail {

void split_cracks(const Scene& scene, InitialState& s) {
  const std::size_t n0 = s.x.size();
  const double default_tol = 0.25 * scene.spacing();
  // Particles on a crack line behind the tip are split into an upper and a lower copy. They
  // are snapped exactly onto the line first (a lattice row may sit 1e-16 off it), so the
  // crack, a barrier for the triangulation, has them as vertices of cells on both sides.
  std::vector<int> copy_of(n0, -1);
  // A crack runs from the body's outline (its mouth) into the body (§5.7); then its split.
  for (std::size_t k = 0; k < scene.cracks.size(); ++k) {
    const auto& c = scene.cracks[k];
    const double tol = c.tol >= 0 ? c.tol : default_tol;
    const auto& L = scene.particles;
    const double x0 = L.origin[0], y0 = L.origin[1], x1 = x0 + L.size[0], y1 = y0 + L.size[1];
    const auto on_outline = [&](std::array<double, 2> p) {
      if (L.shape == ParticleShape::Disk)
        return std::abs(std::hypot(p[0] - 0.5 * (x0 + x1), p[1] - 0.5 * (y0 + y1)) -
                        0.5 * L.size[0]) <= tol;
      const bool in_x = p[0] >= x0 - tol && p[0] <= x1 + tol;
      const bool in_y = p[1] >= y0 - tol && p[1] <= y1 + tol;
      return (in_y && (std::abs(p[0] - x0) <= tol || std::abs(p[0] - x1) <= tol)) ||
             (in_x && (std::abs(p[1] - y0) <= tol || std::abs(p[1] - y1) <= tol));
    };
    const auto inside = [&](std::array<double, 2> p) {
      if (L.shape == ParticleShape::Disk)
        return std::hypot(p[0] - 0.5 * (x0 + x1), p[1] - 0.5 * (y0 + y1)) < 0.5 * L.size[0] - tol;
      return p[0] > x0 + tol && p[0] < x1 - tol && p[1] > y0 + tol && p[1] < y1 - tol;
    };
    const std::string key = "crack[" + std::to_string(k) + "]";
    if (!on_outline(c.mouth))
      throw SceneError(scene.file, scene.line_of(key + ".mouth_m"), key + ".mouth_m",
                       "(" + std::to_string(c.mouth[0]) + ", " + std::to_string(c.mouth[1]) +
                           ") is not on the body's outline (within tol_m): a crack runs "
                           "from the outline to its tip inside the body");
    if (!inside(c.tip))
      throw SceneError(scene.file, scene.line_of(key + ".tip_m"), key + ".tip_m",
                       "(" + std::to_string(c.tip[0]) + ", " + std::to_string(c.tip[1]) +
                           ") is not inside the body (farther than tol_m from its outline)");
    const double ex = c.tip[0] - c.mouth[0], ey = c.tip[1] - c.mouth[1];
    const double len = std::hypot(ex, ey);
    for (std::size_t i = 0; i < n0; ++i) {
      const double px = s.x[i] - c.mouth[0], py = s.y[i] - c.mouth[1];
      const double along = (px * ex + py * ey) / len, across = (ex * py - ey * px) / len;
      if (std::abs(across) > tol || along < -tol || along > len + tol) continue;
      if (ey == 0) s.y[i] = c.mouth[1];  // axis-aligned cracks (the parser's rule)
      if (ex == 0) s.x[i] = c.mouth[0];
      if (along >= len - tol || s.crack_of[i] >= 0) continue;  // the tip is not split
      s.face[i] = +1;
      s.crack_of[i] = int(k);
    }
  }
  VirtualOptions opts = scene.virtuals;
  for (const auto& c : scene.cracks)
    opts.barriers.push_back({c.mouth[0], c.mouth[1], c.tip[0], c.tip[1]});
  s.mesh = delaunay_mesh(s.x, s.y, opts);
  for (std::size_t i = 0; i < n0; ++i) {
    if (s.crack_of[i] < 0) continue;
    copy_of[i] = int(s.x.size());
    s.x.push_back(s.x[i]);
    s.y.push_back(s.y[i]);
    s.face.push_back(-1);
    s.crack_of.push_back(s.crack_of[i]);
    ++s.split_particles;
  }
  for (auto& cell : s.mesh.cells) {
    const double cx = (s.x[cell[0]] + s.x[cell[1]] + s.x[cell[2]]) / 3;
    const double cy = (s.y[cell[0]] + s.y[cell[1]] + s.y[cell[2]]) / 3;
    for (int q = 0; q < 3; ++q) {
      const int i = cell[q];
      if (copy_of[i] < 0) continue;
      const auto& c = scene.cracks[s.crack_of[i]];
      const double ex = c.tip[0] - c.mouth[0], ey = c.tip[1] - c.mouth[1];
      if (ex * (cy - c.mouth[1]) - ey * (cx - c.mouth[0]) < 0) cell[q] = copy_of[i];
    }
  }
}

}  // namespace tsph::detail
