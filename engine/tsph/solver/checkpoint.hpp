#pragma once
// The solver state a resumed run needs, bit for bit, as checkpoint keys (checkpoint.hpp), and
// back: real fields (as doubles, exact for float too), displacement, virtual-cell connectivity
// and reference measures, time and step. Everything else is rebuilt from the scene.
#include <Kokkos_Core.hpp>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "tsph/checkpoint.hpp"
#include "tsph/solver/geometry.hpp"
#include "tsph/solver/weights.hpp"

namespace tsph {

/// The state a resumed run needs, bit for bit: real fields (as doubles, exact for float too),
/// displacement, virtual-cell connectivity and reference measures, time and step.
template <class State>
void save_state(const State& st, Checkpoint& c) {
  using Field = typename State::Field;
  constexpr int Dim = State::Dim, NS = State::NS;
  auto column = [](const Field& f) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f);
    return std::vector<double>(h.data(), h.data() + h.extent(0));
  };
  const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < Dim; ++d) {
    c.reals[std::string("real.position_") + axis[d]] = column(st.real.position(d));
    c.reals[std::string("real.velocity_") + axis[d]] = column(st.real.velocity(d));
    c.reals[std::string("real.displacement_") + axis[d]] = column(st.disp[d]);
  }
  for (int k = 0; k < NS; ++k)
    c.reals["real.stress_" + std::to_string(k)] = column(st.real.stress(k));
  c.reals["virtual.initial_measure"] = column(st.area0);
  auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), st.cells);
  std::vector<std::int64_t> cells(hc.extent(0) * 3);
  for (std::size_t i = 0; i < hc.extent(0); ++i)
    for (int k = 0; k < 3; ++k) cells[3 * i + k] = hc(i, k);
  c.integers["virtual.cells"] = cells;
  if (st.cell_weight.extent(0) > 0) c.reals["virtual.weight"] = column(st.cell_weight);
  c.integers["solver.step"] = {st.step};
  c.integers["solver.retriangulations"] = {st.retriangulations};
  c.reals["solver.time"] = {st.t};
  c.reals["solver.worst_conditioning"] = {st.worst_conditioning};
}

/// Continues from a saved state (same scene, same initial state).
/// Every index and count is range-checked first: a checkpoint that does not fit this scene
/// throws std::runtime_error naming what does not fit.
template <class State>
void restore_state(State& st, const Checkpoint& c) {
  using Field = typename State::Field;
  using Scalar = typename State::Scalar;
  constexpr int Dim = State::Dim, NS = State::NS, CORNERS = State::CORNERS;
  auto refuse = [](const std::string& what) {
    throw CheckpointError("the checkpoint does not fit this scene: " + what);
  };
  auto fill = [&](const Field& f, const std::string& key) {
    const auto& v = c.real(key);
    if (v.size() != f.extent(0))
      refuse(key + " has " + std::to_string(v.size()) + " values, the scene " +
             std::to_string(f.extent(0)));
    auto h = Kokkos::create_mirror_view(f);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) refuse(key + "[" + std::to_string(i) + "] is not finite");
      h(i) = Scalar(v[i]);
    }
    Kokkos::deep_copy(f, h);
  };
  const auto& cells = c.integer("virtual.cells");
  if (cells.size() % 3 != 0) refuse("virtual.cells is not a list of index triples");
  Mesh mesh;
  mesh.dim = Dim;
  const auto n = std::int64_t(st.real.size());
  for (std::size_t i = 0; i + 2 < cells.size(); i += 3) {
    for (int k = 0; k < CORNERS; ++k) {
      const std::int64_t a = cells[i + std::size_t(k)];
      if (a < 0 || a >= n)
        refuse("virtual cell " + std::to_string(i / 3) + " names real particle " +
               std::to_string(a) + ", outside [0, " + std::to_string(n) + ")");
      for (int l = 0; l < k; ++l)
        if (cells[i + std::size_t(l)] == a)
          refuse("virtual cell " + std::to_string(i / 3) + " repeats a vertex");
    }
    mesh.cells.push_back({int(cells[i]), int(cells[i + 1]), int(cells[i + 2])});
  }
  if (c.reals.count("virtual.weight")) {
    mesh.weight = c.real("virtual.weight");
    if (mesh.weight.size() != mesh.cells.size())
      refuse("virtual.weight has " + std::to_string(mesh.weight.size()) + " values for " +
             std::to_string(mesh.cells.size()) + " cells");
  }
  const std::int64_t step = c.integer("solver.step").at(0);
  const double t = c.real("solver.time").at(0);
  if (step < 0) refuse("solver.step is negative");
  if (!(t == st.t0 + double(step) * st.dt))
    refuse("solver.time " + std::to_string(t) + " s is not step " + std::to_string(step) +
           " × dt " + std::to_string(st.dt) + " s (a checkpoint of another time step)");
  if (c.integer("solver.retriangulations").at(0) < 0) refuse("solver.retriangulations is negative");
  set_mesh(st, mesh);
  const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < Dim; ++d) {
    fill(st.real.position(d), std::string("real.position_") + axis[d]);
    fill(st.real.velocity(d), std::string("real.velocity_") + axis[d]);
    fill(st.disp[d], std::string("real.displacement_") + axis[d]);
  }
  for (int k = 0; k < NS; ++k) fill(st.real.stress(k), "real.stress_" + std::to_string(k));
  fill(st.area0, "virtual.initial_measure");
  st.mesh_fresh = false;
  st.step = long(step);
  st.retriangulations = int(c.integer("solver.retriangulations").at(0));
  st.t = t;
  if (c.reals.count("solver.worst_conditioning"))
    st.worst_conditioning = c.real("solver.worst_conditioning").at(0);
  update_geometry(st);  // recomputes the volumes from the restored positions, as the run did
  update_weights(st);
}

}  // namespace tsph
