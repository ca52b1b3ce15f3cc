#include "tsph/triangulation.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <list>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>

namespace tsph {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_2<K, Tds>;
using Point = K::Point_2;

/// Proper crossing of the open segments ab and cd (exact predicates): an edge that only touches
/// a barrier, ends on it or runs along it does not cross it (particles on a crack line are
/// vertices of cells on both sides).
bool segments_cross(const Point& a, const Point& b, const Point& c, const Point& d) {
  const auto o1 = CGAL::orientation(a, b, c), o2 = CGAL::orientation(a, b, d);
  const auto o3 = CGAL::orientation(c, d, a), o4 = CGAL::orientation(c, d, b);
  return o1 != CGAL::COLLINEAR && o2 != CGAL::COLLINEAR && o1 != o2 && o3 != CGAL::COLLINEAR &&
         o4 != CGAL::COLLINEAR && o3 != o4;
}
}  // namespace

Mesh segment_mesh(const std::vector<double>& x) {
  Mesh m;
  m.dim = 1;
  std::vector<int> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return x[a] < x[b]; });
  for (std::size_t k = 1; k < order.size(); ++k) m.cells.push_back({order[k - 1], order[k], -1});
  return m;
}

std::vector<std::array<int, 3>> boundary_facets(const Mesh& mesh) {
  std::vector<std::array<int, 3>> out;
  if (mesh.dim == 1) {
    std::map<int, std::pair<int, int>> seen;  // particle -> (cells it ends, the other end)
    for (const auto& c : mesh.cells)
      for (int k = 0; k < 2; ++k) {
        auto& e = seen[c[k]];
        ++e.first;
        e.second = c[1 - k];
      }
    for (const auto& [a, e] : seen)
      if (e.first == 1) out.push_back({a, e.second, -1});
    return out;
  }
  // Directed edge a→b (counter-clockwise in its cell) -> the first cell's (a, b, c). A facet is
  // on the boundary when no cell holds it the other way round (two half-weight cells of a
  // cocircular quad may hold the same outline edge in the same direction: one facet).
  std::map<std::pair<int, int>, std::array<int, 3>> held;
  for (const auto& c : mesh.cells)
    for (int k = 0; k < 3; ++k) {
      const int a = c[k], b = c[(k + 1) % 3], o = c[(k + 2) % 3];
      held.emplace(std::make_pair(a, b), std::array<int, 3>{a, b, o});
    }
  std::map<std::pair<int, int>, std::array<int, 3>> out_sorted;  // by (low, high), as before
  for (const auto& [key, f] : held)
    if (!held.count({key.second, key.first}))
      out_sorted.emplace(std::make_pair(std::min(key.first, key.second),
                                        std::max(key.first, key.second)),
                         f);
  for (const auto& [key, f] : out_sorted) out.push_back(f);
  return out;
}

/// |incircle determinant| ≤ COCIRCULAR_TOL × (largest squared distance)²: round-off of lattice
/// positions gives 1e-14 of it; a 1 % jitter gives 1e-2.
constexpr double COCIRCULAR_TOL = 1e-9;

Mesh delaunay_mesh(const std::vector<double>& x, const std::vector<double>& y,
                   const VirtualOptions& opts) {
  Mesh m;
  m.dim = 2;
  std::vector<std::pair<Point, int>> pts;
  pts.reserve(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) pts.emplace_back(Point(x[i], y[i]), int(i));
  Delaunay dt(pts.begin(), pts.end());

  // Cocircular quads (square lattices): CGAL's choice depends on insertion order. Flip them to
  // an alternating pattern: the diagonal through the quad's lower-left corner where
  // floor(cx/w) + floor(cy/h) is even (w, h: the quad's bounding-box size), the other one where odd.
  // "Cocircular" within a relative tolerance: lattice positions carry round-off (origin + i·Δx),
  // and an exact test would let one ulp of it, which the compiler's contraction of a·b + c
  // changes, pick the diagonal (it did: Model F had two neighbour pairs more with FMA).
  const auto nearly_cocircular = [](const Point& a, const Point& b, const Point& c,
                                    const Point& d) {
    const double adx = a.x() - d.x(), ady = a.y() - d.y(), bdx = b.x() - d.x(),
                 bdy = b.y() - d.y(), cdx = c.x() - d.x(), cdy = c.y() - d.y();
    const double ad = adx * adx + ady * ady, bd = bdx * bdx + bdy * bdy, cd = cdx * cdx + cdy * cdy;
    const double det = adx * (bdy * cd - bd * cdy) - ady * (bdx * cd - bd * cdx) +
                       ad * (bdx * cdy - bdy * cdx);
    const double scale = std::max({ad, bd, cd});
    return std::abs(det) <= COCIRCULAR_TOL * scale * scale;
  };
  std::vector<std::pair<Delaunay::Vertex_handle, Delaunay::Vertex_handle>> to_flip;
  // Both: the faces of a cocircular quad get weight ½ and the quad's other two triangles are
  // added (½ each). A face is used by one such quad at most (the first met).
  std::set<Delaunay::Face_handle> half_face;
  std::vector<std::array<Delaunay::Vertex_handle, 4>> quads;  // diagonal ab, other corners c, d
  const bool both = opts.cocircular == Cocircular::Both;
  for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
    auto f = e->first;
    const int i = e->second;
    auto g = f->neighbor(i);
    if (dt.is_infinite(f) || dt.is_infinite(g)) continue;
    auto va = f->vertex(f->cw(i)), vb = f->vertex(f->ccw(i));
    auto vc = f->vertex(i), vd = g->vertex(g->index(f));
    const Point pa = va->point(), pb = vb->point(), pc = vc->point(), pd = vd->point();
    if (!nearly_cocircular(pa, pb, pc, pd)) continue;
    if (!segments_cross(pa, pb, pc, pd)) continue;  // a strictly convex quad: the flip is valid
    if (both) {
      if (half_face.count(f) || half_face.count(g)) continue;
      half_face.insert({f, g});
      quads.push_back({va, vb, vc, vd});
      continue;
    }
    const double x0 = std::min({pa.x(), pb.x(), pc.x(), pd.x()});
    const double x1 = std::max({pa.x(), pb.x(), pc.x(), pd.x()});
    const double y0 = std::min({pa.y(), pb.y(), pc.y(), pd.y()});
    const double y1 = std::max({pa.y(), pb.y(), pc.y(), pd.y()});
    const double w = x1 - x0, h = y1 - y0;
    if (!(w > 0 && h > 0)) continue;
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    const long parity = long(std::floor(cx / w)) + long(std::floor(cy / h));
    // Current diagonal a-b is "rising" (lower-left to upper-right) when dx*dy > 0.
    const bool rising = (pb.x() - pa.x()) * (pb.y() - pa.y()) > 0;
    const bool want_rising = (parity % 2 + 2) % 2 == 0;
    if (rising != want_rising) to_flip.emplace_back(va, vb);
  }
  for (auto& [va, vb] : to_flip) {
    Delaunay::Face_handle f;
    int i;
    if (dt.is_edge(va, vb, f, i)) dt.flip(f, i);
  }

  std::vector<Point> bar_a, bar_b;
  for (const auto& b : opts.barriers) {
    bar_a.emplace_back(b[0], b[1]);
    bar_b.emplace_back(b[2], b[3]);
  }
  const double max_edge2 = opts.max_edge * opts.max_edge;
  const auto kept = [&](const Point* p) {
    for (int k = 0; k < 3; ++k) {
      const Point& a = p[k];
      const Point& b = p[(k + 1) % 3];
      if (CGAL::squared_distance(a, b) > max_edge2) return false;
      for (std::size_t q = 0; q < bar_a.size(); ++q)
        if (segments_cross(a, b, bar_a[q], bar_b[q])) return false;
    }
    return true;
  };
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    const Point p[3] = {f->vertex(0)->point(), f->vertex(1)->point(), f->vertex(2)->point()};
    if (!kept(p)) {
      ++m.dropped;
      continue;
    }
    m.cells.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
    if (both) m.weight.push_back(half_face.count(f) ? 0.5 : 1.0);
  }
  // The other diagonal's two triangles (c, d, a) and (c, d, b) of each quad, counter-clockwise.
  for (const auto& q : quads)
    for (int side = 0; side < 2; ++side) {
      Delaunay::Vertex_handle v[3] = {q[2], q[3], q[side]};
      if (CGAL::orientation(v[0]->point(), v[1]->point(), v[2]->point()) == CGAL::CLOCKWISE)
        std::swap(v[0], v[1]);
      const Point p[3] = {v[0]->point(), v[1]->point(), v[2]->point()};
      if (!kept(p)) {
        ++m.dropped;
        continue;
      }
      m.cells.push_back({v[0]->info(), v[1]->info(), v[2]->info()});
      m.weight.push_back(0.5);
    }
  sort_cells(m);
  return m;
}

namespace {
// Constrained Delaunay triangulation with the outline as constraints; faces carry their nesting
// level (0 outside, 1 inside the outline), as in CGAL's polygon-triangulation example.
struct Nesting {
  int level = -1;
};
using CVb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using CFb = CGAL::Constrained_triangulation_face_base_2<
    K, CGAL::Triangulation_face_base_with_info_2<Nesting, K>>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<
    K, CGAL::Triangulation_data_structure_2<CVb, CFb>, CGAL::Exact_predicates_tag>;

void mark_nesting(CDT& cdt, CDT::Face_handle start, int level, std::list<CDT::Edge>& border) {
  if (start->info().level != -1) return;
  std::list<CDT::Face_handle> queue{start};
  while (!queue.empty()) {
    const auto f = queue.front();
    queue.pop_front();
    if (f->info().level != -1) continue;
    f->info().level = level;
    for (int i = 0; i < 3; ++i) {
      const auto n = f->neighbor(i);
      if (n->info().level != -1) continue;
      if (cdt.is_constrained(CDT::Edge(f, i)))
        border.emplace_back(f, i);
      else
        queue.push_back(n);
    }
  }
}
}  // namespace

Mesh outline_mesh(const std::vector<double>& x, const std::vector<double>& y,
                  const std::vector<std::array<int, 2>>& outline) {
  CDT cdt;
  std::vector<CDT::Vertex_handle> v(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    v[i] = cdt.insert(Point(x[i], y[i]));
    v[i]->info() = int(i);
  }
  if (cdt.number_of_vertices() != x.size())
    throw std::runtime_error("two real particles coincide");
  for (const auto& e : outline) cdt.insert_constraint(v[std::size_t(e[0])], v[std::size_t(e[1])]);
  if (cdt.number_of_vertices() != x.size())
    throw std::runtime_error("the body's outline crosses itself");
  std::list<CDT::Edge> border;
  mark_nesting(cdt, cdt.infinite_face(), 0, border);
  while (!border.empty()) {
    const CDT::Edge e = border.front();
    border.pop_front();
    const auto n = e.first->neighbor(e.second);
    if (n->info().level == -1) mark_nesting(cdt, n, e.first->info().level + 1, border);
  }
  Mesh m;
  m.dim = 2;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (f->info().level % 2 != 1) {
      ++m.dropped;
      continue;
    }
    m.cells.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  }
  sort_cells(m);
  return m;
}

void sort_cells(Mesh& m) {
  // rotate so the smallest index comes first (keeps the orientation), then sort
  if (m.dim == 2)
    for (auto& c : m.cells) std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
  std::vector<std::size_t> order(m.cells.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return m.cells[a] < m.cells[b]; });
  std::vector<std::array<int, 3>> cells(order.size());
  std::vector<double> weight(m.weight.empty() ? 0 : order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    cells[k] = m.cells[order[k]];
    if (!weight.empty()) weight[k] = m.weight[order[k]];
  }
  m.cells = std::move(cells);
  m.weight = std::move(weight);
}

void generate_layout(const ParticleLayout& L, std::vector<double>& x, std::vector<double>& y) {
  x.clear();
  y.clear();
  const int nx = L.count[0], ny = L.dim() == 2 ? L.count[1] : 1;
  std::mt19937_64 rng(L.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double dx = L.spacing(0), dy = L.dim() == 2 ? L.spacing(1) : 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double xi = double(i) / (nx - 1);
      double px = L.origin[0] + L.size[0] * (xi + L.grading / (2 * M_PI) * std::sin(2 * M_PI * xi));
      double py = L.dim() == 2 ? L.origin[1] + j * dy : 0.0;
      // Jitter interior particles only, so the boundary lines stay straight.
      const bool interior_x = i > 0 && i < nx - 1;
      const bool interior_y = L.dim() == 1 || (j > 0 && j < ny - 1);
      if (L.jitter > 0) {
        const double ox = u(rng), oy = u(rng);
        if (interior_x && interior_y) {
          px += L.jitter * dx * ox;
          if (L.dim() == 2) py += L.jitter * dy * oy;
        }
      }
      x.push_back(px);
      y.push_back(py);
    }
}

}  // namespace tsph
