#pragma once
// The tip filter (docs/method.md §9, the odd–even tip mode; scene key [tip_filter]): a low-pass
// filter of the real fields within a few spacings of a crack tip.
//
// For a target real particle I and a field f: f̃_I = Σ_K a_IK f̄_K, with f̄_K the vertex average
// of virtual cell K (the linear-exact value at its centroid, §3) and a_IK the step-2 value
// weights (the FPM value at x_I, linear-exact, crack visibility included). On a line this is the
// 1-2-1 filter (f_{i−1} + 2f_i + f_{i+1})/4: it removes the period-2Δx component exactly and
// keeps linear fields. The update f_I ← f_I + α_I (f̃_I − f_I) with α_I = strength·½(1 + cos πr/R)
// fades to nothing at the filter radius R. Components a boundary prescribes are left alone.
//
// Order (order = 2m, default 2): with D = F − I (F the filter above, so f + Df is the 1-2-1
// filter), f ← f − α(−D)^m f. On a line −D has the symbol sin²(θ/2), so the filter's transfer
// is 1 − α sin^{2m}(θ/2): it still removes the period-2Δx component exactly, and it changes a
// smooth field by O(Δx^{2m}) instead of O(Δx²) (the explicit filters of order 2m of Visbal &
// Gaitonde 2002). D^k is needed at a target's neighbours up to k cell layers away: `level` plans,
// from the step-2 pairs and the cells, where D^k must be computed (a particle's level is the
// highest power needed there), so a pass touches only that halo.
//
// Stress increment (stress_increment): the stress is filtered by its change over the step,
// Δσ = σ − σ_start with σ_start the stress at the step's start: σ ← σ + α(Δ̃σ − Δσ). Filtering σ
// itself every step smooths what is already there again and again (the singular profile at the
// tip diffuses); filtering the change takes out each step's period-2Δx part once.
//
// Gather, not scatter: one pass writes the cell averages, a second reads only those and writes
// each target's own fields, so the result is the same bits on any number of threads.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "tsph/pair_weights.hpp"

namespace tsph {

/// Blend weight of the tip filter at distance r from the tip (0 outside the radius); host, once.
inline double tip_filter_weight(double r, double radius, double strength) {
  if (!(r < radius)) return 0;
  return strength * 0.5 * (1 + std::cos(M_PI * r / radius));
}

template <int Dim, class Scalar, class MemorySpace>
struct TipFilter {
  static constexpr int NS = Dim == 1 ? 1 : 3;
  static constexpr int FIELDS = Dim + NS;         // velocity (Dim), stress (Voigt)
  Kokkos::View<int*, MemorySpace> target;         // real particles within the radius
  Kokkos::View<Scalar*, MemorySpace> alpha;       // their blend weights
  Kokkos::View<int*, MemorySpace> keep;           // bit f set: field f is prescribed, leave it
  Kokkos::View<Scalar**, MemorySpace> cell_mean;  // per virtual cell and field
  int every = 0;                                  // 0: off
  int first_field = 0, last_field = 0;            // the filtered fields [first, last)
  bool stress_increment = false;                  // filter the stress's change over the step
  Kokkos::Array<Kokkos::View<Scalar*, MemorySpace>, NS> start;  // σ at the step's start
  int half_order = 1;                          // m: the filter is f − α(−D)^m f
  Kokkos::View<int*, MemorySpace> halo;        // real particles where some D^k is needed
  Kokkos::View<int*, MemorySpace> level;       // per real particle: the highest k needed
  Kokkos::View<Scalar**, MemorySpace> diff;    // per real particle and field: D^k f
  Kokkos::View<int*, MemorySpace> halo_cells;  // m > 1: cells whose vertices all have a level
  Kokkos::View<int*, MemorySpace> cell_level;  // per halo cell: its vertices' lowest level

  bool enabled() const { return every > 0 && target.extent(0) > 0; }

  /// Plans the filter from the reference positions: `keep_bits(i)` is the mask of the fields of
  /// real particle i that a boundary prescribes (bit d: velocity d; bit Dim + c: stress c).
  template <class KeepBits>
  static TipFilter plan(const std::vector<std::array<double, 2>>& tips, double radius,
                        double strength, int every, bool velocity, bool stress,
                        bool stress_increment, const std::vector<double>& x,
                        const std::vector<double>& y, std::size_t n_cells,
                        const KeepBits& keep_bits) {
    TipFilter f;
    std::vector<int> idx;
    std::vector<Scalar> a;
    for (std::size_t i = 0; i < x.size(); ++i) {
      double best = 0;
      for (std::size_t k = 0; k < tips.size(); ++k) {
        const auto& t = tips[k];
        const double w = tip_filter_weight(std::hypot(x[i] - t[0], y[i] - t[1]), radius, strength);
        best = w > best ? w : best;
      }
      if (best > 0) {
        idx.push_back(int(i));
        a.push_back(Scalar(best));
      }
    }
    f.target = Kokkos::View<int*, MemorySpace>("tsph::tip_filter::target", idx.size());
    f.alpha = Kokkos::View<Scalar*, MemorySpace>("tsph::tip_filter::alpha", idx.size());
    f.keep = Kokkos::View<int*, MemorySpace>("tsph::tip_filter::keep", idx.size());
    auto ht = Kokkos::create_mirror_view(f.target);
    auto ha = Kokkos::create_mirror_view(f.alpha);
    auto hk = Kokkos::create_mirror_view(f.keep);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      ht(k) = idx[k];
      ha(k) = a[k];
      hk(k) = keep_bits(idx[k]);
    }
    Kokkos::deep_copy(f.target, ht);
    Kokkos::deep_copy(f.alpha, ha);
    Kokkos::deep_copy(f.keep, hk);
    f.cell_mean =
        Kokkos::View<Scalar**, MemorySpace>("tsph::tip_filter::cell_mean", n_cells, FIELDS);
    f.every = every;
    f.first_field = velocity ? 0 : Dim;
    f.last_field = stress ? FIELDS : Dim;
    f.stress_increment = stress && stress_increment;
    return f;
  }

  /// Plans the filter's order 2m (m = half_order ≥ 1; m = 1 needs no pairs): the targets need D^m;
  /// a particle that is a vertex of a cell that a particle needing D^k reads (its step-2 virtual
  /// neighbours) needs D^{k−1}. `off`, `nb`: the step-2 pair lists (real targets, virtual
  /// sources); `cells(c, q)`: the vertices of cell c; host views. Exact for these pairs: with
  /// moving particles or a new triangulation the halo would have to be planned again.
  template <class Offsets, class Indices, class HostCells>
  void plan_order(int m, const Offsets& off, const Indices& nb, const HostCells& cells,
                  std::size_t n_real) {
    half_order = m;
    std::vector<int> lv(n_real, 0);
    auto ht = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), target);
    std::vector<int> front;
    for (std::size_t k = 0; k < ht.extent(0); ++k) {
      lv[std::size_t(ht(k))] = m;
      front.push_back(ht(k));
    }
    // The particles needing D^k (the front) read cells of D^{k−1}. Levels are handed out from m
    // down, so a vertex below k − 1 has none yet, and the particles of earlier fronts have
    // already given their vertices a level of k − 1 or more: the next front is the new ones.
    for (int k = m; k > 1; --k) {
      std::vector<int> next;
      for (int i : front)
        for (auto p = off(i); p < off(i + 1); ++p)
          for (int q = 0; q < int(cells.extent(1)); ++q) {
            const int j = cells(nb(p), q);
            if (lv[std::size_t(j)] == 0) {
              lv[std::size_t(j)] = k - 1;
              next.push_back(j);
            }
          }
      front = std::move(next);
    }
    std::vector<int> h;
    for (std::size_t i = 0; i < n_real; ++i)
      if (lv[i] > 0) h.push_back(int(i));
    halo = Kokkos::View<int*, MemorySpace>("tsph::tip_filter::halo", h.size());
    level = Kokkos::View<int*, MemorySpace>("tsph::tip_filter::level", n_real);
    auto hh = Kokkos::create_mirror_view(halo);
    auto hl = Kokkos::create_mirror_view(level);
    for (std::size_t k = 0; k < h.size(); ++k) hh(k) = h[k];
    for (std::size_t i = 0; i < n_real; ++i) hl(i) = lv[i];
    Kokkos::deep_copy(halo, hh);
    Kokkos::deep_copy(level, hl);
    diff = Kokkos::View<Scalar**, MemorySpace>("tsph::tip_filter::diff", n_real, FIELDS);
    // The cells whose mean of D^k (k ≥ 1) can be formed: every vertex has D^1 at least.
    std::vector<int> hc, cl;
    for (std::size_t c = 0; m > 1 && c < cells.extent(0); ++c) {
      int low = m;
      for (int q = 0; q < int(cells.extent(1)); ++q)
        low = std::min(low, lv[std::size_t(cells(c, q))]);
      if (low > 0) {
        hc.push_back(int(c));
        cl.push_back(low);
      }
    }
    halo_cells = Kokkos::View<int*, MemorySpace>("tsph::tip_filter::halo_cells", hc.size());
    cell_level = Kokkos::View<int*, MemorySpace>("tsph::tip_filter::cell_level", cl.size());
    auto hhc = Kokkos::create_mirror_view(halo_cells);
    auto hcl = Kokkos::create_mirror_view(cell_level);
    for (std::size_t k = 0; k < hc.size(); ++k) {
      hhc(k) = hc[k];
      hcl(k) = cl[k];
    }
    Kokkos::deep_copy(halo_cells, hhc);
    Kokkos::deep_copy(cell_level, hcl);
  }

  using Fields = Kokkos::View<Scalar*, MemorySpace>;

  /// Field f at particle j (velocity, then stress), or with `inc` the stress's change since s0.
  KOKKOS_INLINE_FUNCTION static Scalar value(const Kokkos::Array<Fields, Dim>& v,
                                             const Kokkos::Array<Fields, NS>& s,
                                             const Kokkos::Array<Fields, NS>& s0, bool inc, int f,
                                             int j) {
    if (f < Dim) return v[f](j);
    return inc ? s[f - Dim](j) - s0[f - Dim](j) : s[f - Dim](j);
  }

  /// Stress increment: keeps the real stresses `s` at the step's start (all particles: the cell
  /// averages read the neighbours' change too).
  template <class ExecSpace>
  void remember(const ExecSpace& exec,
                const Kokkos::Array<Kokkos::View<Scalar*, MemorySpace>, NS>& s) {
    for (int c = 0; c < NS; ++c) {
      if (start[c].extent(0) != s[c].extent(0))
        start[c] = Kokkos::View<Scalar*, MemorySpace>("tsph::tip_filter::start", s[c].extent(0));
      Kokkos::deep_copy(exec, start[c], s[c]);
    }
  }

  /// One application to the real fields `v`, `s`, with the virtual cells `cells` and the step-2
  /// weights `to_real` (real targets, virtual sources).
  template <class ExecSpace, class Cells>
  void apply(const ExecSpace& exec, const Kokkos::Array<Kokkos::View<Scalar*, MemorySpace>, Dim>& v,
             const Kokkos::Array<Kokkos::View<Scalar*, MemorySpace>, NS>& s, const Cells& cells,
             const PairWeights<Dim, Scalar, MemorySpace>& to_real) const {
    Kokkos::Profiling::pushRegion("tsph::tip_filter");
    constexpr int CORNERS = Dim + 1;
    const auto mean = cell_mean;
    const int f0 = first_field, f1 = last_field;
    const bool inc = stress_increment;
    const auto s0 = start;
    Kokkos::parallel_for(
        "tsph::tip_filter::cell_mean", Kokkos::RangePolicy<ExecSpace>(exec, 0, mean.extent(0)),
        KOKKOS_LAMBDA(const int c) {
          for (int f = f0; f < f1; ++f) {
            Scalar m = 0;
            for (int q = 0; q < CORNERS; ++q) {
              const int j = cells(c, q);
              m += value(v, s, s0, inc, f, j);
            }
            mean(c, f) = m / CORNERS;
          }
        });
    const auto off = to_real.list.offsets;
    const auto nb = to_real.list.indices;
    const auto wa = to_real.a;
    const auto tgt = target;
    const auto al = alpha;
    const auto kp = keep;
    // D^k f for k = 1 … m on the halo (in place: a particle's D^k reads its own D^{k−1} and the
    // cell means of D^{k−1}, computed before), then f − α(−D)^m f at the targets. Order 2 (m = 1):
    // the halo is the targets, f + α D f.
    const auto h = halo;
    const auto lv = level;
    const auto d = diff;
    const auto hc = halo_cells;
    const auto cl = cell_level;
    const int m = half_order;
    for (int k = 1; k <= m; ++k) {
      if (k > 1)  // the cell means of D^{k−1}, in the halo cells whose vertices all have it
        Kokkos::parallel_for(
            "tsph::tip_filter::cell_mean_diff",
            Kokkos::RangePolicy<ExecSpace>(exec, 0, hc.extent(0)), KOKKOS_LAMBDA(const int r) {
              if (cl(r) < k - 1) return;
              const int c = hc(r);
              for (int f = f0; f < f1; ++f) {
                Scalar sum = 0;
                for (int q = 0; q < CORNERS; ++q) sum += d(cells(c, q), f);
                mean(c, f) = sum / CORNERS;
              }
            });
      Kokkos::parallel_for(
          "tsph::tip_filter::diff", Kokkos::RangePolicy<ExecSpace>(exec, 0, h.extent(0)),
          KOKKOS_LAMBDA(const int q) {
            const int i = h(q);
            if (lv(i) < k) return;
            for (int f = f0; f < f1; ++f) {
              Scalar low = 0;
              for (std::int64_t p = off(i); p < off(i + 1); ++p) low += wa(p) * mean(nb(p), f);
              d(i, f) = low - (k == 1 ? value(v, s, s0, inc, f, i) : d(i, f));
            }
          });
    }
    const Scalar sign = m % 2 ? Scalar(1) : Scalar(-1);  // −(−1)^m
    Kokkos::parallel_for(
        "tsph::tip_filter::blend", Kokkos::RangePolicy<ExecSpace>(exec, 0, tgt.extent(0)),
        KOKKOS_LAMBDA(const int k) {
          const int i = tgt(k);
          for (int f = f0; f < f1; ++f) {
            if (kp(k) & (1 << f)) continue;
            const Scalar now = value(v, s, s0, false, f, i) + sign * al(k) * d(i, f);
            if (f < Dim)
              v[f](i) = now;
            else
              s[f - Dim](i) = now;
          }
        });
    Kokkos::Profiling::popRegion();
  }
};

}  // namespace tsph
