#pragma once
// Cell-list neighbour search between two particle sets (targets and sources).
//
// build: bin the sources into a uniform grid of cells of side >= radius
//        (count -> exclusive scan -> fill, each a Kokkos kernel), then sort every cell's
//        sources by index, so the binned order is fixed whatever the thread count;
// query: every target visits the 3^Dim cells around its own and keeps the sources with
//        |x_t - x_s|^2 <= radius^2, producing a CSR list (offsets + indices) in a fixed order
//        (cells in lexicographic order, sources by index within a cell).
// Memory: O(sources + cells + pairs); the grid is coarsened when the bounding box would need
// more than max(64, 2 * sources) cells, so a sparse cloud cannot blow it up.
#include <Kokkos_Core.hpp>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace tsph {

/// Compressed neighbour list: the neighbours of target t are indices(offsets(t) .. offsets(t+1)).
template <class MemorySpace>
struct NeighbourList {
  Kokkos::View<std::int64_t*, MemorySpace> offsets;  // targets + 1 entries
  Kokkos::View<int*, MemorySpace> indices;           // sources, one entry per pair
  std::size_t targets() const { return offsets.extent(0) ? offsets.extent(0) - 1 : 0; }
  std::size_t pairs() const { return indices.extent(0); }
};

/// Device-copyable walker over the cells of a CellList around a point: visits the sources
/// within the radius in a fixed order (cells lexicographic, sources by index within a cell),
/// the order of the CSR lists that CellList::query writes.
template <int Dim, class Scalar, class MemorySpace>
struct CellWalker {
  using memory_space = MemorySpace;
  using positions_type = Kokkos::Array<Kokkos::View<Scalar*, memory_space>, Dim>;
  positions_type src;
  Kokkos::View<int*, memory_space> start, sorted;
  Kokkos::Array<Scalar, Dim> lo;
  Kokkos::Array<int, Dim> nc;
  Scalar inv_cell, r2;

  KOKKOS_INLINE_FUNCTION int axis_cell(Scalar x, int d) const {
    const Scalar q = (x - lo[d]) * inv_cell;
    if (!(q >= Scalar(0))) return 0;  // also catches NaN
    const int c = q >= Scalar(nc[d]) ? nc[d] - 1 : int(q);
    return c;
  }

  /// Calls f(source index) for every source within the radius of target t, in fixed order.
  template <class Targets, class F>
  KOKKOS_INLINE_FUNCTION void for_each(const Targets& tgt, int t, F&& f) const {
    if (start.extent(0) == 0) return;
    Scalar xt[Dim];
    int c0[Dim], c1[Dim];
    for (int d = 0; d < Dim; ++d) {
      xt[d] = tgt[d](t);
      // Cells are clamped, so a target outside the grid still sees the boundary cells; the
      // distance test below decides. Points beyond one cell of the grid cannot have neighbours.
      const Scalar q = (xt[d] - lo[d]) * inv_cell;
      if (!(q >= Scalar(-2) && q <= Scalar(nc[d] + 1))) return;  // also catches NaN
      const int fq = int(Kokkos::Experimental::floor(q));
      const int lo_c = fq - 1, hi_c = fq + 1;
      c0[d] = lo_c < 0 ? 0 : lo_c;
      c1[d] = hi_c > nc[d] - 1 ? nc[d] - 1 : hi_c;
      if (c0[d] > c1[d]) return;
    }
    int c[Dim];
    for (int d = 0; d < Dim; ++d) c[d] = c0[d];
    while (true) {
      int cell = 0;
      for (int d = Dim - 1; d >= 0; --d) cell = cell * nc[d] + c[d];
      for (int k = start(cell); k < start(cell + 1); ++k) {
        const int s = sorted(k);
        Scalar r2s = 0;
        for (int d = 0; d < Dim; ++d) {
          const Scalar dx = src[d](s) - xt[d];
          r2s += dx * dx;
        }
        if (r2s <= r2) f(s);
      }
      int d = 0;
      while (d < Dim && ++c[d] > c1[d]) {
        c[d] = c0[d];
        ++d;
      }
      if (d == Dim) break;
    }
  }
};

template <int Dim, class Scalar, class ExecSpace>
class CellList {
 public:
  using memory_space = typename ExecSpace::memory_space;
  using positions_type = Kokkos::Array<Kokkos::View<Scalar*, memory_space>, Dim>;
  using neighbour_list_type = NeighbourList<memory_space>;

  CellList() = default;

  /// Bins `sources` (n points) into cells of side >= radius.
  void build(const ExecSpace& exec, const positions_type& sources, std::size_t n, Scalar radius) {
    Kokkos::Profiling::pushRegion("tsph::cell_list::build");
    if (!(radius > Scalar(0)) || !std::isfinite(double(radius)))
      throw std::invalid_argument("CellList::build: the search radius must be positive and finite");
    sources_ = sources;
    n_sources_ = n;
    radius_ = radius;
    compute_grid(exec, n);
    bin(exec, n);
    Kokkos::Profiling::popRegion();
  }

  /// Neighbours of every target among the binned sources, within the build radius.
  neighbour_list_type query(const ExecSpace& exec, const positions_type& targets,
                            std::size_t n_targets) const {
    Kokkos::Profiling::pushRegion("tsph::cell_list::query");
    neighbour_list_type list;
    list.offsets = Kokkos::View<std::int64_t*, memory_space>("tsph::neighbours::offsets",
                                                             n_targets + 1);
    const Visitor v = visitor();
    auto offsets = list.offsets;
    const auto tgt = targets;
    Kokkos::parallel_for(
        "tsph::cell_list::count_pairs", Kokkos::RangePolicy<ExecSpace>(exec, 0, n_targets),
        KOKKOS_LAMBDA(const int t) {
          std::int64_t c = 0;
          v.for_each(tgt, t, [&](int) { ++c; });
          offsets(t + 1) = c;
        });
    std::int64_t total = 0;
    Kokkos::parallel_scan(
        "tsph::cell_list::scan_pairs", Kokkos::RangePolicy<ExecSpace>(exec, 0, n_targets + 1),
        KOKKOS_LAMBDA(const int i, std::int64_t& acc, const bool final) {
          const std::int64_t c = offsets(i);
          acc += c;
          if (final) offsets(i) = acc;
        },
        total);
    list.indices = Kokkos::View<int*, memory_space>(
        Kokkos::view_alloc("tsph::neighbours::indices", Kokkos::WithoutInitializing), total);
    auto indices = list.indices;
    Kokkos::parallel_for(
        "tsph::cell_list::fill_pairs", Kokkos::RangePolicy<ExecSpace>(exec, 0, n_targets),
        KOKKOS_LAMBDA(const int t) {
          std::int64_t k = offsets(t);
          v.for_each(tgt, t, [&](int s) { indices(k++) = s; });
        });
    exec.fence();
    Kokkos::Profiling::popRegion();
    return list;
  }

  std::size_t cells() const { return n_cells_; }
  Kokkos::Array<int, Dim> cells_per_axis() const { return nc_; }
  Scalar cell_size() const { return cell_; }
  /// Sources in binned (cell, index) order; cell c holds sorted(cell_start(c) .. cell_start(c+1)).
  Kokkos::View<int*, memory_space> sorted_sources() const { return sorted_; }
  Kokkos::View<int*, memory_space> cell_start() const { return start_; }

  /// Device-copyable walker over the cells around a point (no `this` captured in kernels).
  using Visitor = CellWalker<Dim, Scalar, memory_space>;

  Visitor visitor() const {
    return Visitor{sources_, start_, sorted_, lo_, nc_, Scalar(1) / cell_, radius_ * radius_};
  }

  // Public only because nvcc's device lambdas may not sit in private member functions.
  void compute_grid(const ExecSpace& exec, std::size_t n) {
    for (int d = 0; d < Dim; ++d) {
      lo_[d] = 0;
      nc_[d] = 1;
    }
    cell_ = radius_;
    if (n == 0) {
      n_cells_ = 1;
      return;
    }
    Scalar lo[Dim], hi[Dim];
    for (int d = 0; d < Dim; ++d) {
      auto x = sources_[d];
      Scalar mn, mx;
      Kokkos::parallel_reduce(
          "tsph::cell_list::bounds", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
          KOKKOS_LAMBDA(const int i, Scalar& a, Scalar& b) {
            a = x(i) < a ? x(i) : a;
            b = x(i) > b ? x(i) : b;
          },
          Kokkos::Min<Scalar>(mn), Kokkos::Max<Scalar>(mx));
      if (!std::isfinite(double(mn)) || !std::isfinite(double(mx)))
        throw std::invalid_argument("CellList::build: a source position is not finite");
      lo[d] = mn;
      hi[d] = mx;
    }
    const double max_cells = std::max<double>(64.0, 2.0 * double(n));
    double cell = double(radius_);
    for (int iter = 0; iter < 64; ++iter) {
      double total = 1;
      for (int d = 0; d < Dim; ++d) total *= std::floor((double(hi[d]) - double(lo[d])) / cell) + 1;
      if (total <= max_cells) break;
      cell *= 1.5;
    }
    cell_ = Scalar(cell);
    n_cells_ = 1;
    for (int d = 0; d < Dim; ++d) {
      lo_[d] = lo[d];
      nc_[d] = int(std::floor((double(hi[d]) - double(lo[d])) / cell)) + 1;
      n_cells_ *= std::size_t(nc_[d]);
    }
  }

  void bin(const ExecSpace& exec, std::size_t n) {
    start_ = Kokkos::View<int*, memory_space>("tsph::cell_list::cell_start", n_cells_ + 1);
    sorted_ = Kokkos::View<int*, memory_space>(
        Kokkos::view_alloc("tsph::cell_list::sorted", Kokkos::WithoutInitializing), n);
    Kokkos::View<int*, memory_space> cell_of(
        Kokkos::view_alloc("tsph::cell_list::cell_of", Kokkos::WithoutInitializing), n);
    Kokkos::View<int*, memory_space> fill("tsph::cell_list::fill", n_cells_);
    const Visitor v = visitor();
    auto start = start_;
    auto sorted = sorted_;
    Kokkos::parallel_for(
        "tsph::cell_list::count", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
        KOKKOS_LAMBDA(const int i) {
          int cell = 0;
          for (int d = Dim - 1; d >= 0; --d) cell = cell * v.nc[d] + v.axis_cell(v.src[d](i), d);
          cell_of(i) = cell;
          Kokkos::atomic_increment(&start(cell + 1));
        });
    int total = 0;
    Kokkos::parallel_scan(
        "tsph::cell_list::scan", Kokkos::RangePolicy<ExecSpace>(exec, 0, n_cells_ + 1),
        KOKKOS_LAMBDA(const int c, int& acc, const bool final) {
          acc += start(c);
          if (final) start(c) = acc;
        },
        total);
    Kokkos::parallel_for(
        "tsph::cell_list::fill", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
        KOKKOS_LAMBDA(const int i) {
          const int c = cell_of(i);
          sorted(start(c) + Kokkos::atomic_fetch_add(&fill(c), 1)) = i;
        });
    // The atomic fill order depends on the threads: sort every cell by index (insertion sort,
    // cells hold a handful of sources) so the binned order is fixed.
    Kokkos::parallel_for(
        "tsph::cell_list::sort_cells", Kokkos::RangePolicy<ExecSpace>(exec, 0, n_cells_),
        KOKKOS_LAMBDA(const int c) {
          for (int k = start(c) + 1; k < start(c + 1); ++k) {
            const int key = sorted(k);
            int j = k - 1;
            while (j >= start(c) && sorted(j) > key) {
              sorted(j + 1) = sorted(j);
              --j;
            }
            sorted(j + 1) = key;
          }
        });
    exec.fence();
  }

  positions_type sources_;
  std::size_t n_sources_ = 0;
  Scalar radius_ = 1;
  Scalar cell_ = 1;
  Kokkos::Array<Scalar, Dim> lo_;
  Kokkos::Array<int, Dim> nc_;
  std::size_t n_cells_ = 0;
  Kokkos::View<int*, memory_space> start_, sorted_;
};

/// One-shot search: neighbours of every target among `sources` within `radius`.
template <int Dim, class Scalar, class ExecSpace>
NeighbourList<typename ExecSpace::memory_space> find_neighbours(
    const ExecSpace& exec,
    const Kokkos::Array<Kokkos::View<Scalar*, typename ExecSpace::memory_space>, Dim>& targets,
    std::size_t n_targets,
    const Kokkos::Array<Kokkos::View<Scalar*, typename ExecSpace::memory_space>, Dim>& sources,
    std::size_t n_sources, Scalar radius) {
  CellList<Dim, Scalar, ExecSpace> cells;
  cells.build(exec, sources, n_sources, radius);
  return cells.query(exec, targets, n_targets);
}

}  // namespace tsph
