// A polygon body with holes (particles.shape = "polygon"): particles along every loop at about
// the spacing, a square lattice inside kept at least half a spacing from the loops, and the
// virtual cells from CGAL's constrained Delaunay triangulation with the loops as constraints,
// restricted to the body, so that no cell spans a hole or a notch (docs/scenes.md).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "steps.hpp"

namespace tsph::detail {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_2;
using Polygon = CGAL::Polygon_2<K>;

// Points of a loop closer together than this fraction of the spacing would make slivers of cells.
constexpr double CLEARANCE = 0.5;

[[noreturn]] void refuse(const Scene& scene, const std::string& key, const std::string& what) {
  throw SceneError(scene.file, scene.line_of(key), key, what);
}

std::string point_text(const Point& p) {
  return "(" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ")";
}

/// The loops as CGAL polygons: the outline, then each hole (a circle as its particles' polygon).
std::vector<Polygon> loops_of(const Scene& scene) {
  const ParticleLayout& L = scene.particles;
  const double h = scene.spacing();
  std::vector<Polygon> loops;
  Polygon outer;
  for (const auto& q : L.outline) outer.push_back(Point(q[0], q[1]));
  loops.push_back(outer);
  for (const auto& hole : L.holes) {
    Polygon p;
    if (hole.polygon.empty()) {
      const auto [cx, cy, r] = hole.circle;
      const int m = std::max(8, int(std::lround(2 * M_PI * r / h)));
      for (int j = 0; j < m; ++j)
        p.push_back(
            Point(cx + r * std::cos(2 * M_PI * j / m), cy + r * std::sin(2 * M_PI * j / m)));
    } else {
      for (const auto& q : hole.polygon) p.push_back(Point(q[0], q[1]));
    }
    loops.push_back(p);
  }
  return loops;
}

/// Refuses an outline or a hole that crosses itself, a hole outside the outline, and two loops
/// that cross or touch.
void check_loops(const Scene& scene, const std::vector<Polygon>& loops) {
  for (std::size_t k = 0; k < loops.size(); ++k) {
    const std::string key =
        k == 0 ? "particles.outline_m" : "particles.holes[" + std::to_string(k - 1) + "]";
    if (!loops[k].is_simple())
      refuse(scene, key, "crosses itself (or repeats a corner): a loop of the body must be simple");
    if (k == 0) continue;
    for (auto v = loops[k].vertices_begin(); v != loops[k].vertices_end(); ++v)
      if (loops[0].bounded_side(*v) != CGAL::ON_BOUNDED_SIDE)
        refuse(scene, key, "reaches " + point_text(*v) + ", which is not inside the outline");
  }
  for (std::size_t a = 0; a < loops.size(); ++a)
    for (std::size_t b = a + 1; b < loops.size(); ++b) {
      const std::string key = "particles.holes[" + std::to_string(b - 1) + "]";
      const std::string other = a == 0 ? "the outline" : "hole " + std::to_string(a - 1);
      for (auto ea = loops[a].edges_begin(); ea != loops[a].edges_end(); ++ea)
        for (auto eb = loops[b].edges_begin(); eb != loops[b].edges_end(); ++eb)
          if (CGAL::do_intersect(*ea, *eb)) refuse(scene, key, "touches or crosses " + other);
      if (a > 0 && (loops[a].bounded_side(loops[b][0]) != CGAL::ON_UNBOUNDED_SIDE ||
                    loops[b].bounded_side(loops[a][0]) != CGAL::ON_UNBOUNDED_SIDE))
        refuse(scene, key, "lies inside " + other + " or has it inside: holes must lie apart");
    }
}

/// The loop's pieces binned on the lattice's cells (side = the spacing), each in every cell its
/// bounding box grown by `reach` meets: a point's pieces within `reach` are all in its own cell's
/// bin, so the clearance test costs a few pieces per point, not the whole perimeter.
class SegmentBins {
 public:
  SegmentBins(const std::vector<double>& x, const std::vector<double>& y,
              const std::vector<std::array<int, 2>>& edges, const ParticleLayout& L, double reach)
      : x0_(L.origin[0] - reach),
        y0_(L.origin[1] - reach),
        side_(L.spacing(0)),
        nx_(L.count[0] + 2),
        ny_(L.count[1] + 2),
        bins_(std::size_t(nx_) * ny_) {
    for (const auto& e : edges) {
      const K::Segment_2 seg(Point(x[e[0]], y[e[0]]), Point(x[e[1]], y[e[1]]));
      const int i0 = cell(std::min(x[e[0]], x[e[1]]) - reach, x0_, nx_);
      const int i1 = cell(std::max(x[e[0]], x[e[1]]) + reach, x0_, nx_);
      const int j0 = cell(std::min(y[e[0]], y[e[1]]) - reach, y0_, ny_);
      const int j1 = cell(std::max(y[e[0]], y[e[1]]) + reach, y0_, ny_);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) bins_[std::size_t(j) * nx_ + i].push_back(seg);
    }
  }
  const std::vector<K::Segment_2>& near(const Point& p) const {
    return bins_[std::size_t(cell(p.y(), y0_, ny_)) * nx_ + cell(p.x(), x0_, nx_)];
  }

 private:
  int cell(double v, double v0, int n) const {
    return std::clamp(int(std::floor((v - v0) / side_)), 0, n - 1);
  }
  double x0_, y0_, side_;
  int nx_, ny_;
  std::vector<std::vector<K::Segment_2>> bins_;
};

}  // namespace

void polygon_layout(const Scene& scene, InitialState& s) {
  const ParticleLayout& L = scene.particles;
  const double h = scene.spacing();
  if (!scene.cracks.empty())
    refuse(scene, "crack",
           "is not supported on shape = \"polygon\" (a rectangle or a disk takes cracks); a notch "
           "can be written as part of the outline");
  const std::vector<Polygon> loops = loops_of(scene);
  check_loops(scene, loops);
  s.x.clear();
  s.y.clear();
  std::vector<std::array<int, 2>> edges;  // the loops, between consecutive particles

  // 1. Particles along each loop: every corner, and each edge cut into pieces of about h.
  for (std::size_t k = 0; k < loops.size(); ++k) {
    const bool circle = k > 0 && L.holes[k - 1].polygon.empty();
    const int first = int(s.x.size());
    for (auto e = loops[k].edges_begin(); e != loops[k].edges_end(); ++e) {
      const double len = std::sqrt(CGAL::to_double(e->squared_length()));
      const int m = circle ? 1 : std::max(1, int(std::lround(len / h)));
      for (int j = 0; j < m; ++j) {
        const double t = double(j) / m;
        s.x.push_back(e->source().x() + t * (e->target().x() - e->source().x()));
        s.y.push_back(e->source().y() + t * (e->target().y() - e->source().y()));
      }
    }
    const int last = int(s.x.size());
    for (int i = first; i < last; ++i) edges.push_back({i, i + 1 < last ? i + 1 : first});
  }
  // The shortest gap between two loop particles bounds how close the lattice may come.
  double gap = h;
  for (const auto& e : edges)
    gap = std::min(gap, std::hypot(s.x[e[1]] - s.x[e[0]], s.y[e[1]] - s.y[e[0]]));
  if (gap < CLEARANCE * h)
    refuse(scene, "particles.outline_m",
           "has an edge of " + std::to_string(gap) + " m, shorter than half the spacing " +
               std::to_string(h) + " m: its particles would be closer than the lattice allows");

  // 2. The lattice inside: strictly inside the outline, outside every hole, and at least
  // CLEARANCE · h from every loop (so no cell is a sliver). Jittered as the rectangle's interior.
  std::mt19937_64 rng(L.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const SegmentBins bins(s.x, s.y, edges, L, CLEARANCE * h);
  const auto in_body = [&](const Point& p, double clearance) {
    const double d2 = clearance * clearance * h * h;
    for (const auto& seg : bins.near(p))
      if (CGAL::to_double(CGAL::squared_distance(p, seg)) < d2) return false;
    if (loops[0].bounded_side(p) != CGAL::ON_BOUNDED_SIDE) return false;
    for (std::size_t k = 1; k < loops.size(); ++k)
      if (loops[k].bounded_side(p) != CGAL::ON_UNBOUNDED_SIDE) return false;
    return true;
  };
  for (int j = 0; j < L.count[1]; ++j)
    for (int i = 0; i < L.count[0]; ++i) {
      const double ox = u(rng), oy = u(rng);  // drawn for every lattice point: a fixed stream
      const Point p(L.origin[0] + i * h, L.origin[1] + j * h);
      if (!in_body(p, CLEARANCE)) continue;
      // A jitter that would take the point within a quarter spacing of a loop is not applied.
      const Point q(p.x() + L.jitter * h * ox, p.y() + L.jitter * h * oy);
      const Point& kept = L.jitter > 0 && in_body(q, 0.5 * CLEARANCE) ? q : p;
      s.x.push_back(kept.x());
      s.y.push_back(kept.y());
    }

  // 3. The cells: constrained Delaunay with the loops kept as edges, inside the body only.
  try {
    s.mesh = outline_mesh(s.x, s.y, edges);
  } catch (const std::runtime_error& e) {
    refuse(scene, "particles", std::string("cannot be triangulated: ") + e.what());
  }
}

}  // namespace tsph::detail
