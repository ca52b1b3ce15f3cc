#pragma once
// The virtual cells and what they give: connectivity, centroids (the virtual positions),
// measures (the virtual volumes) and the real volumes (method: §6); with moving particles a
// cell that inverts or degrades past the scene's quality bounds is re-made by a CGAL Delaunay
// triangulation of the current real positions (2D).
#include <Kokkos_Core.hpp>

#include <climits>
#include <string>
#include <vector>

#include "tsph/kernels/capture.hpp"
#include "tsph/solver/state.hpp"
#include "tsph/triangulation.hpp"

namespace tsph {

/// "real particles i at (x, y), j at (…), k at (…)": the vertices of virtual cell c, now.
template <class State>
std::string cell_text(const State& s, int c) {
  auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.cells);
  const auto h = s.real.to_host();
  std::string t = "real particles ";
  for (int q = 0; q < State::CORNERS; ++q)
    t += (q ? ", " : "") + std::to_string(hc(c, q)) + " at " + position_text(h, hc(c, q));
  return t;
}

/// Installs virtual cells: connectivity, incident lists, boundary facets; the next
/// update_geometry records their measures as the quality reference.
template <class State>
void set_mesh(State& s, const Mesh& mesh) {
  using Mem = typename State::Mem;
  using Set = typename State::Set;
  using Field = typename State::Field;
  using Scalar = typename State::Scalar;
  constexpr int CORNERS = State::CORNERS;
  const std::size_t n = s.real.size(), nc = mesh.cells.size();
  if (s.virt.size() != nc) s.virt = Set("virtual", nc);
  s.cells = Kokkos::View<int* [3], Mem>("tsph::virtual::cells", nc);
  auto hc = Kokkos::create_mirror_view(s.cells);
  for (std::size_t c = 0; c < nc; ++c)
    for (int k = 0; k < 3; ++k) hc(c, k) = mesh.cells[c][k];
  Kokkos::deep_copy(s.cells, hc);
  s.cell_weight = Field("tsph::virtual::weight", mesh.weight.empty() ? 0 : nc);
  if (!mesh.weight.empty()) {
    auto hw = Kokkos::create_mirror_view(s.cell_weight);
    for (std::size_t c = 0; c < nc; ++c) hw(c) = Scalar(mesh.weight[c]);
    Kokkos::deep_copy(s.cell_weight, hw);
  }
  // Incident cells of every real particle (CSR), for the volumes: gather, not scatter.
  std::vector<int> count(n + 1, 0);
  for (std::size_t c = 0; c < nc; ++c)
    for (int k = 0; k < CORNERS; ++k) ++count[mesh.cells[c][k] + 1];
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  s.incident_offsets = Kokkos::View<int*, Mem>("tsph::real::incident_offsets", n + 1);
  s.incident = Kokkos::View<int*, Mem>("tsph::real::incident", count[n]);
  auto ho = Kokkos::create_mirror_view(s.incident_offsets);
  auto hi = Kokkos::create_mirror_view(s.incident);
  std::vector<int> fill(count.begin(), count.end() - 1);
  for (std::size_t i = 0; i <= n; ++i) ho(i) = count[i];
  for (std::size_t c = 0; c < nc; ++c)
    for (int k = 0; k < CORNERS; ++k) hi(fill[mesh.cells[c][k]]++) = int(c);
  Kokkos::deep_copy(s.incident_offsets, ho);
  Kokkos::deep_copy(s.incident, hi);
  s.area0 = Field("tsph::virtual::initial_measure", nc);
  s.mesh_fresh = true;
  s.tip_faces.plan(mesh);
  const auto facets = boundary_facets(mesh);
  s.facets = Kokkos::View<int* [3], Mem>("tsph::virtual::boundary_facets", facets.size());
  auto hf = Kokkos::create_mirror_view(s.facets);
  for (std::size_t f = 0; f < facets.size(); ++f)
    for (int k = 0; k < 3; ++k) hf(f, k) = facets[f][k];
  Kokkos::deep_copy(s.facets, hf);
}

/// Centroids and measures of the cells; returns the first cell that is inverted or past the
/// quality bounds (INT_MAX: none). A fresh mesh records its measures as the reference.
template <class State>
int cell_geometry(State& s) {
  using Scalar = typename State::Scalar;
  using ExecSpace = typename State::ExecSpace;
  const auto x = s.real.positions();
  const auto vx = s.virt.positions();
  const auto vvol = s.virt.volume();
  const auto cells = s.cells;
  const auto area0 = s.area0;
  const auto weight = s.cell_weight;
  const bool weighted = s.cell_weight.extent(0) > 0;
  const bool fresh = s.mesh_fresh;
  // The quality bounds trigger re-triangulation of cells that moving particles deformed; the
  // initial layout's own cells are measured against nothing (fixed particles never move;
  // build_initial_state refuses a moving-particle layout already past virtual.max_aspect).
  const bool initial = fresh && s.step == 0;
  const Scalar min_ratio = Scalar(s.scene.virtuals.min_area_ratio);
  const Scalar max_aspect = Scalar(s.scene.virtuals.max_aspect);
  int first = INT_MAX;
  Kokkos::parallel_reduce(
      "tsph::geometry::virtual", Kokkos::RangePolicy<ExecSpace>(s.exec, 0, s.virt.size()),
      KOKKOS_LAMBDA(const int c, int& worst) {
        captures(x, vx, cells, area0, weight, weighted, fresh, initial, min_ratio, max_aspect);
        Scalar measure;
        bool degraded = false;
        if constexpr (State::Dim == 1) {
          const int a = cells(c, 0), b = cells(c, 1);
          vx[0](c) = Scalar(0.5) * (x[0](a) + x[0](b));
          measure = x[0](b) - x[0](a);
          if (measure < 0) measure = -measure;
          if (fresh) area0(c) = measure;
          degraded = !(measure > 0);
        } else {
          const int a = cells(c, 0), b = cells(c, 1), d = cells(c, 2);
          for (int k = 0; k < State::Dim; ++k) vx[k](c) = (x[k](a) + x[k](b) + x[k](d)) / 3;
          const Scalar e1x = x[0](b) - x[0](a), e1y = x[1](b) - x[1](a);
          const Scalar e2x = x[0](d) - x[0](a), e2y = x[1](d) - x[1](a);
          measure = Scalar(0.5) * (e1x * e2y - e2x * e1y);
          if (fresh) area0(c) = measure;
          const Scalar l1 = e1x * e1x + e1y * e1y, l2 = e2x * e2x + e2y * e2y;
          const Scalar e3x = e2x - e1x, e3y = e2y - e1y, l3 = e3x * e3x + e3y * e3y;
          const Scalar lmax = l1 > l2 ? (l1 > l3 ? l1 : l3) : (l2 > l3 ? l2 : l3);
          // aspect = longest edge / its altitude = lmax² / (2 A)
          degraded =
              !(measure > 0) ||
              (!initial && (measure < min_ratio * area0(c) || lmax > max_aspect * 2 * measure));
        }
        vvol(c) = weighted ? measure * weight(c) : measure;
        if (degraded && c < worst) worst = c;
      },
      Kokkos::Min<int>(first));
  return first;
}

/// New Delaunay cells from the current real positions (CGAL, host), with the scene's rules.
template <class State>
void retriangulate(State& s, int trigger) {
  constexpr int Dim = State::Dim;
  if (!s.scene.cracks.empty())
    throw RunFailure("at step " + std::to_string(s.step) + ": virtual cell " +
                     std::to_string(trigger) +
                     " degraded; re-triangulating a cracked body is not supported yet");
  auto h = s.real.to_host();
  std::vector<double> x(h.size()), y(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    x[i] = double(h.position(0)(i));
    y[i] = double(h.position(Dim - 1)(i));
  }
  // The body's outline, as the previous cells have it, stays the outline: a concave one is
  // not filled up to the convex hull (triangulation.hpp, outline_mesh).
  auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.facets);
  std::vector<std::array<int, 2>> outline(hf.extent(0));
  for (std::size_t k = 0; k < hf.extent(0); ++k) outline[k] = {hf(k, 0), hf(k, 1)};
  Mesh mesh;
  try {
    mesh = outline_mesh(x, y, outline);
  } catch (const std::runtime_error& e) {
    throw GeometryFailure("at step " + std::to_string(s.step) + " (t = " + std::to_string(s.t) +
                          " s): virtual cell " + std::to_string(trigger) + " of " +
                          cell_text(s, trigger) +
                          " degraded, and re-triangulating fails: " + e.what());
  }
  s.log.push_back("step " + std::to_string(s.step) + " (t = " + std::to_string(s.t) + " s): cell " +
                  std::to_string(trigger) +
                  " inverted or degraded; re-triangulated: " + std::to_string(mesh.cells.size()) +
                  " cells, " + std::to_string(mesh.dropped) + " dropped");
  set_mesh(s, mesh);
  ++s.retriangulations;
}

/// Virtual positions and volumes from the cells, then the real volumes (a third of the
/// incident cells' measures in 2D, half in 1D). With moving particles a degraded cell
/// triggers re-triangulation (2D); an inverted segment (1D) means particles crossed.
template <class State>
void update_geometry(State& s) {
  using Scalar = typename State::Scalar;
  using ExecSpace = typename State::ExecSpace;
  constexpr int CORNERS = State::CORNERS;
  Kokkos::Profiling::pushRegion("tsph::geometry");
  const int bad = cell_geometry(s);
  if (bad != INT_MAX) {
    if (State::Dim == 1 || s.mesh_fresh) {
      Kokkos::Profiling::popRegion();
      throw GeometryFailure("at step " + std::to_string(s.step) + " (t = " + std::to_string(s.t) +
                            " s): virtual cell " + std::to_string(bad) + " of " +
                            cell_text(s, bad) +
                            " is inverted or degenerate: real particles crossed");
    }
    retriangulate(s, bad);
    if (const int still = cell_geometry(s); still != INT_MAX) {
      Kokkos::Profiling::popRegion();
      throw GeometryFailure("at step " + std::to_string(s.step) + " (t = " + std::to_string(s.t) +
                            " s): a degenerate cell remains after re-triangulation, virtual cell " +
                            std::to_string(still) + " of " + cell_text(s, still) +
                            ": real particles crossed or coincide");
    }
  }
  s.mesh_fresh = false;
  const auto vvol = s.virt.volume();
  const auto rvol = s.real.volume();
  const auto io = s.incident_offsets;
  const auto inc = s.incident;
  Kokkos::parallel_for(
      "tsph::geometry::real_volume", Kokkos::RangePolicy<ExecSpace>(s.exec, 0, s.real.size()),
      KOKKOS_LAMBDA(const int i) {
        Scalar v = 0;
        for (int k = io(i); k < io(i + 1); ++k) v += vvol(inc(k));
        rvol(i) = v / CORNERS;
      });
  s.exec.fence();
  Kokkos::Profiling::popRegion();
}

}  // namespace tsph
