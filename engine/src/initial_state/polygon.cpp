// A polygon body with holes (particles.shape = "polygon"): particles along every loop at about
// the spacing, a square lattice inside kept at least half a spacing from the loops, and the
// virtual cells from CGAL's constrained Delaunay triangulation with the loops as constraints,
// restricted to the body, so that no cell spans a hole or a notch (docs/scenes.md).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>

#include <algorithm>
#include <cmath>
#include <numeric>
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
// placement = "poisson": the least distance between two interior particles, in spacings; a
// Poisson-disk sampling at this distance has about the lattice's count of particles.
constexpr double POISSON_DISTANCE = 0.8;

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

/// The lattice inside (step 2 of a placed layout), jittered as the rectangle's interior.
template <class InBody>
void lattice_fill(const ParticleLayout& L, double h, const InBody& in_body, InitialState& s) {
  std::mt19937_64 rng(L.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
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
}

template <class InBody>
void poisson_fill(const ParticleLayout& L, double h, const InBody& in_body, InitialState& s) {
  // Bridson's sampling: from each active point, up to 30 tries in the ring [r, 2r] around it;
  // a try is kept when it is in the body, CLEARANCE·h from the loops and r from every kept
  // point (a grid of cells of side r/√2 holds at most one). Seeded by the lattice's points in
  // the body, one per 8 × 8 lattice cells, so that every part of the body is reached.
  const double r = POISSON_DISTANCE * h, side = r / std::sqrt(2.0);
  const double x0 = L.origin[0] - h, y0 = L.origin[1] - h;
  const auto nx = std::size_t(std::ceil((L.size[0] + 2 * h) / side)) + 1;
  const auto ny = std::size_t(std::ceil((L.size[1] + 2 * h) / side)) + 1;
  std::vector<int> grid(nx * ny, -1);
  std::vector<double> px, py;
  std::vector<std::size_t> active;
  const auto cell = [&](double x, double y) {
    return std::pair(std::size_t((x - x0) / side), std::size_t((y - y0) / side));
  };
  const auto fits = [&](const Point& p) {
    if (p.x() <= x0 || p.y() <= y0) return false;
    const auto [ci, cj] = cell(p.x(), p.y());
    if (ci >= nx || cj >= ny) return false;
    for (std::size_t j = cj > 2 ? cj - 2 : 0; j <= std::min(ny - 1, cj + 2); ++j)
      for (std::size_t i = ci > 2 ? ci - 2 : 0; i <= std::min(nx - 1, ci + 2); ++i) {
        const int k = grid[j * nx + i];
        if (k >= 0 && std::hypot(px[std::size_t(k)] - p.x(), py[std::size_t(k)] - p.y()) < r)
          return false;
      }
    return in_body(p);
  };
  const auto keep = [&](const Point& p) {
    const auto [ci, cj] = cell(p.x(), p.y());
    grid[cj * nx + ci] = int(px.size());
    active.push_back(px.size());
    px.push_back(p.x());
    py.push_back(p.y());
  };
  std::mt19937_64 rng(L.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto grow = [&]() {
    while (!active.empty()) {
      const std::size_t a = std::size_t(u(rng) * double(active.size())) % active.size();
      const double ax = px[active[a]], ay = py[active[a]];
      bool found = false;
      for (int t = 0; t < 30 && !found; ++t) {
        const double angle = 2 * M_PI * u(rng), rho = r * std::sqrt(1 + 3 * u(rng));
        const Point q(ax + rho * std::cos(angle), ay + rho * std::sin(angle));
        if (fits(q)) {
          keep(q);
          found = true;
        }
      }
      if (!found) {
        active[a] = active.back();
        active.pop_back();
      }
    }
  };
  for (int j = 0; j < L.count[1]; j += 8)
    for (int i = 0; i < L.count[0]; i += 8) {
      const Point p(L.origin[0] + i * h, L.origin[1] + j * h);
      if (fits(p)) {
        keep(p);
        grow();
      }
    }
  s.x.insert(s.x.end(), px.begin(), px.end());
  s.y.insert(s.y.end(), py.begin(), py.end());
}

/// particles.points_file: the file's particles as they are. Those within 1e-6 spacings of a loop
/// are its particles, in their order along it, and its constrained edges run between
/// consecutive ones; every corner of a polygon loop must be one of them, and every other
/// particle must lie inside the body.
void file_layout(const Scene& scene, const std::vector<Polygon>& loops, InitialState& s) {
  const ParticleLayout& L = scene.particles;
  const PointsFile pf = read_points_file(scene);
  const std::string path = points_file_path(scene), key = "particles.points_file";
  const auto fail = [&](std::size_t i, const std::string& what) {
    throw SceneError(
        path, pf.line[i], key,
        "the particle (" + std::to_string(pf.x[i]) + ", " + std::to_string(pf.y[i]) + ") " + what);
  };
  const double h = scene.spacing(), tol = 1e-6 * h;
  std::vector<std::vector<std::pair<double, int>>> on(loops.size());  // (place along, particle)
  for (std::size_t i = 0; i < pf.x.size(); ++i) {
    const Point p(pf.x[i], pf.y[i]);
    int loop = -1;
    double along = 0;
    for (std::size_t k = 0; k < loops.size() && loop < 0; ++k) {
      if (k > 0 && L.holes[k - 1].polygon.empty()) {  // a circle: the angle
        const auto [cx, cy, r] = L.holes[k - 1].circle;
        if (std::abs(std::hypot(p.x() - cx, p.y() - cy) - r) < tol) {
          loop = int(k);
          along = std::atan2(p.y() - cy, p.x() - cx);
          if (along < 0) along += 2 * M_PI;  // from angle 0, as the lattice's rim
        }
        continue;
      }
      const auto n = std::size_t(loops[k].size());
      for (std::size_t j = 0; j < n && loop < 0; ++j) {
        const auto seg = loops[k].edge(std::ptrdiff_t(j));
        if (CGAL::to_double(CGAL::squared_distance(p, seg)) >= tol * tol) continue;
        const double ex = seg.target().x() - seg.source().x(),
                     ey = seg.target().y() - seg.source().y();
        const double t = ((p.x() - seg.source().x()) * ex + (p.y() - seg.source().y()) * ey) /
                         (ex * ex + ey * ey);
        loop = int(k);
        along = t * std::sqrt(ex * ex + ey * ey) > std::sqrt(ex * ex + ey * ey) - tol
                    ? double((j + 1) % n)  // the next corner
                    : double(j) + std::max(0.0, t);
      }
    }
    if (loop >= 0) {
      on[std::size_t(loop)].emplace_back(along, int(i));
      continue;
    }
    bool inside = loops[0].bounded_side(p) == CGAL::ON_BOUNDED_SIDE;
    for (std::size_t k = 1; k < loops.size() && inside; ++k)
      inside = loops[k].bounded_side(p) == CGAL::ON_UNBOUNDED_SIDE;
    if (!inside)
      fail(i,
           "lies outside the body (outline_m less its holes), and on none of its loops to "
           "1e-6 spacings");
  }
  std::vector<std::size_t> order(pf.x.size());  // two particles at one place: no cells there
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::pair(pf.x[a], pf.y[a]) < std::pair(pf.x[b], pf.y[b]);
  });
  for (std::size_t j = 1; j < order.size(); ++j)
    if (pf.x[order[j]] == pf.x[order[j - 1]] && pf.y[order[j]] == pf.y[order[j - 1]])
      fail(std::max(order[j], order[j - 1]),
           "is at the place of the particle on line " +
               std::to_string(pf.line[std::min(order[j], order[j - 1])]));
  s.x = pf.x;
  s.y = pf.y;
  s.volume = pf.volume;
  std::vector<std::array<int, 2>> edges;
  for (std::size_t k = 0; k < loops.size(); ++k) {
    const std::string name = k == 0 ? "outline_m" : "holes[" + std::to_string(k - 1) + "]";
    auto& v = on[k];
    std::sort(v.begin(), v.end());
    if (v.size() < 3)
      throw SceneError(path, 0, key,
                       "has " + std::to_string(v.size()) + " particles on particles." + name +
                           "; a loop needs at least 3");
    const bool circle = k > 0 && L.holes[k - 1].polygon.empty();
    for (std::size_t j = 0; !circle && j < std::size_t(loops[k].size()); ++j) {
      const Point c = loops[k].vertex(std::ptrdiff_t(j));
      bool found = false;
      for (const auto& [along, i] : v)
        found = found || std::hypot(pf.x[i] - c.x(), pf.y[i] - c.y()) < tol;
      if (!found)
        throw SceneError(path, 0, key,
                         "has no particle at the corner " + point_text(c) + " of particles." +
                             name + " (every corner of the body needs one)");
    }
    for (std::size_t j = 0; j < v.size(); ++j) {
      const int a = v[j].second, b = v[(j + 1) % v.size()].second;
      if (std::hypot(pf.x[a] - pf.x[b], pf.y[a] - pf.y[b]) < tol)
        fail(std::size_t(b),
             "is at the place of the particle on line " + std::to_string(pf.line[std::size_t(a)]));
      edges.push_back({a, b});
    }
  }
  try {
    s.mesh = outline_mesh(s.x, s.y, edges);
  } catch (const std::runtime_error& e) {
    throw SceneError(path, 0, key, std::string("cannot be triangulated: ") + e.what());
  }
}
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
  if (!L.points_file.empty()) {
    file_layout(scene, loops, s);
    return;
  }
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
  if (L.poisson) {
    poisson_fill(
        L, h, [&](const Point& p) { return in_body(p, CLEARANCE); }, s);
  } else {
    lattice_fill(L, h, in_body, s);
  }

  // 3. The cells: constrained Delaunay with the loops kept as edges, inside the body only.
  try {
    s.mesh = outline_mesh(s.x, s.y, edges);
  } catch (const std::runtime_error& e) {
    refuse(scene, "particles", std::string("cannot be triangulated: ") + e.what());
  }
}

}  // namespace tsph::detail
