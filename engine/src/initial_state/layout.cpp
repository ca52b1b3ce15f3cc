// The layout's helpers: cell measures and volumes, the disk layout, boundary neighbours, the
// nearest particle, the memory estimate and the reordering of the particles in memory.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include "tsph/initial_state.hpp"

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
    m[c] *= mesh.weight_of(c);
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

void disk_layout(const ParticleLayout& L, std::vector<double>& x, std::vector<double>& y) {
  x.clear();
  y.clear();
  const int n = L.rings;
  const double radius = 0.5 * L.size[0], dr = radius / n;
  const double cx = L.origin[0] + radius, cy = L.origin[1] + radius;
  std::mt19937_64 rng(L.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto add = [&](double px, double py, bool jitter) {
    const double ox = u(rng), oy = u(rng);  // drawn for every particle: the stream is fixed
    if (jitter && L.jitter > 0) {
      px += L.jitter * dr * ox;
      py += L.jitter * dr * oy;
    }
    x.push_back(px);
    y.push_back(py);
  };
  add(cx, cy, true);
  for (int k = 1; k <= n; ++k) {
    const int m = int(std::lround(2 * M_PI * k));
    for (int j = 0; j < m; ++j) {
      const double a = 2 * M_PI * j / m;
      // The outer ring stays on the circle r = R (the body's edge).
      add(cx + k * dr * std::cos(a), cy + k * dr * std::sin(a), k < n);
    }
  }
}

void boundary_neighbours(const Mesh& mesh, std::size_t n, std::vector<int>& prev,
                         std::vector<int>& next, const std::string& file, const std::string& key) {
  prev.assign(n, -1);
  next.assign(n, -1);
  std::vector<std::pair<int, int>> edges;
  for (const auto& c : mesh.cells)
    for (int q = 0; q < 3; ++q) edges.push_back({c[q], c[(q + 1) % 3]});
  std::sort(edges.begin(), edges.end());
  // Two half-weight cells (cocircular = "both") hold an outline edge the same way round.
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& [a, b] : edges) {
    if (std::binary_search(edges.begin(), edges.end(), std::make_pair(b, a))) continue;
    if (next[a] >= 0 || prev[b] >= 0)
      throw SceneError(file, 0, key,
                       "the boundary of the cells pinches at particle " +
                           std::to_string(next[a] >= 0 ? a : b) +
                           " (two boundary edges leave it): its outward normal is undefined");
    next[a] = b;
    prev[b] = a;
  }
}

std::pair<int, double> nearest_particle(const InitialState& init, std::array<double, 2> point) {
  std::pair<int, double> best{-1, std::numeric_limits<double>::infinity()};
  for (std::size_t i = 0; i < init.size(); ++i) {
    const double d =
        std::hypot(init.x[i] - point[0], (init.y.empty() ? 0.0 : init.y[i]) - point[1]);
    if (d < best.second) best = {int(i), d};
  }
  return best;
}

double layout_particle_count(const Scene& scene) {
  const auto& p = scene.particles;
  if (p.shape == ParticleShape::Disk) return 1 + M_PI * p.rings * (p.rings + 1);
  if (p.shape == ParticleShape::Polygon) {  // the lattice's box: an upper bound
    return double(p.count[0]) * double(p.count[1]);
  }
  return p.shape == ParticleShape::Line ? double(p.count[0])
                                        : double(p.count[0]) * double(p.count[1]);
}

double estimated_run_bytes(const Scene& scene) {
  const double k = scene.kernel.support_ratio;
  const double per_particle = scene.dim() == 1 ? 1000.0 : 1800.0 + 260.0 * k * k;
  return per_particle * layout_particle_count(scene);
}

double available_memory_bytes() {
  double bytes = double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
  std::ifstream cg("/sys/fs/cgroup/memory.max");  // "max" when unlimited
  double limit = 0;
  if (cg >> limit && limit > 0) bytes = std::min(bytes, limit);
  return bytes;
}

const char* to_string(ParticleOrder o) {
  switch (o) {
    case ParticleOrder::Layout:
      return "layout";
    case ParticleOrder::Cells:
      return "cells";
    case ParticleOrder::Morton:
      return "morton";
    case ParticleOrder::Shuffled:
      return "shuffled";
  }
  return "?";
}

namespace {
std::uint64_t spread_bits(std::uint32_t v) {  // bit k of v -> bit 2k
  std::uint64_t x = v;
  x = (x | (x << 16)) & 0x0000FFFF0000FFFFull;
  x = (x | (x << 8)) & 0x00FF00FF00FF00FFull;
  x = (x | (x << 4)) & 0x0F0F0F0F0F0F0F0Full;
  x = (x | (x << 2)) & 0x3333333333333333ull;
  x = (x | (x << 1)) & 0x5555555555555555ull;
  return x;
}
}  // namespace

std::vector<int> reorder_particles(InitialState& s, ParticleOrder order, double cell,
                                   unsigned seed) {
  const std::size_t n = s.size();
  if (!(cell > 0) || !std::isfinite(cell))
    throw std::invalid_argument("reorder_particles: the cell size must be positive and finite");
  std::vector<int> by_new(n);  // by_new[new] = old
  std::iota(by_new.begin(), by_new.end(), 0);
  if (order == ParticleOrder::Shuffled) {
    std::mt19937_64 rng(seed);
    std::shuffle(by_new.begin(), by_new.end(), rng);
  } else if (order != ParticleOrder::Layout && n > 0) {
    const double x0 = *std::min_element(s.x.begin(), s.x.end());
    const double y0 = *std::min_element(s.y.begin(), s.y.end());
    const double x1 = *std::max_element(s.x.begin(), s.x.end());
    const auto ncx = std::uint64_t(std::floor((x1 - x0) / cell)) + 1;
    std::vector<std::uint64_t> key(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto cx = std::uint32_t(std::floor((s.x[i] - x0) / cell));
      const auto cy = std::uint32_t(std::floor((s.y[i] - y0) / cell));
      key[i] = order == ParticleOrder::Cells ? std::uint64_t(cy) * ncx + cx
                                             : spread_bits(cx) | (spread_bits(cy) << 1);
    }
    std::stable_sort(by_new.begin(), by_new.end(), [&](int a, int b) { return key[a] < key[b]; });
  }
  std::vector<int> new_of(n);
  for (std::size_t k = 0; k < n; ++k) new_of[by_new[k]] = int(k);
  auto permute = [&](auto& v) {
    if (v.size() != n) return;  // absent (empty) arrays stay so
    auto old = v;
    for (std::size_t k = 0; k < n; ++k) v[k] = old[by_new[k]];
  };
  permute(s.x);
  permute(s.y);
  for (auto& f : s.field) permute(f);
  permute(s.volume);
  permute(s.mass);
  permute(s.combination);
  permute(s.face);
  permute(s.crack_of);
  permute(s.id);
  permute(s.edge_prev);  // neighbours along the boundary ("outward" edges): indices too
  permute(s.edge_next);
  for (auto* e : {&s.edge_prev, &s.edge_next})
    for (int& j : *e)
      if (j >= 0) j = new_of[j];
  for (auto& c : s.mesh.cells) {
    for (int q = 0; q < s.dim + 1; ++q) c[q] = new_of[c[q]];
    if (s.dim == 1 && c[1] < c[0]) std::swap(c[0], c[1]);  // 1D segments: measure is |x_b − x_a|
  }
  sort_cells(s.mesh);
  return new_of;
}

}  // namespace tsph
