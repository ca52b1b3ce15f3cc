// The wall boundary kind, velocity = { normal = v } (engine/tsph/boundary/turning_edges.hpp):
// v·n prescribed in the (n, t) frame that turns with the boundary, σ_nt = stress_nt (0 here),
// σ_nn, σ_tt and v·t from the step. A disk of fixed particles, every rim particle checked:
//   Uniform dilatation: v = ε̇ (x, y), σ_xx = σ_yy = 2(λ + μ) ε̇ t (plane strain), a linear field
//   the corrected operators reproduce exactly. A wall that moves out at v_n = ε̇ a keeps it to
//   round-off, σ_nn on the rim included (a traction-free rim holds σ_nn = 0 instead).
//   A wall at rest (v_n = 0): every rim particle's v·n is 0 to round-off after every step, with n
//   the outward normal from its boundary neighbours, and the disk no longer dilates uniformly.
// And the default backend gives Kokkos Serial's bits for a wall (OpenMP), as for every other
// boundary kind.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/solver.hpp"

namespace {

constexpr double RATE = 1e-3;       // ε̇, 1/s
constexpr double LAMBDA_MU = 64e6;  // λ + μ = E / (2 (1 + ν)(1 − 2ν)), E = 80 MPa, ν = 0.25

tsph::Scene disk(const std::string& wall_velocity) {
  return tsph::parse_scene(R"(
[material]
model = "plane-strain"
youngs_modulus_Pa = 80e6
poisson_ratio = 0.25
density_kg_m3 = 2000
[particles]
shape = "disk"
centre_m = [0.0, 0.0]
radius_m = 1.0
rings = 8
[kernel]
support_ratio = 1.8
[time]
courant = 0.8
end_s = 0.02
[initial]
velocity_x = { linear = [0.0, 1e-3, 0.0] }
velocity_y = { linear = [0.0, 0.0, 1e-3] }
[[boundary]]
name = "rim"
where = { circle_m = [0.0, 0.0, 1.0] }
velocity = { normal = )" + wall_velocity +
                               R"( }
)",
                           "wall.toml");
}

template <class Exec>
using WallSolver = tsph::Solver<2, double, tsph::EffectSet<tsph::effect::none>, Exec>;

/// The outward normal at rim particle i from its boundary neighbours, as the engine has it.
std::array<double, 2> rim_normal(const tsph::InitialState& init, std::size_t i) {
  const int p = init.edge_prev[i], q = init.edge_next[i];
  const double tx = init.x[q] - init.x[p], ty = init.y[q] - init.y[p];
  const double len = std::sqrt(tx * tx + ty * ty);
  return {ty / len, -tx / len};
}

TEST(Wall, MovingWallKeepsUniformDilatation) {
  const auto scene = disk("1e-3");  // v_n = ε̇ a, a = 1 m
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  WallSolver<Kokkos::DefaultExecutionSpace> solver(scene, init, dt);
  double worst_s = 0, worst_v = 0;
  int rim = 0;
  for (int n = 1; n <= 40; ++n) {
    solver.step();
    const auto h = solver.real().to_host();
    const double s = 2 * LAMBDA_MU * RATE * solver.time();
    for (std::size_t i = 0; i < h.size(); ++i) {
      worst_s = std::max({worst_s, std::abs(h.stress(0)(i) - s), std::abs(h.stress(1)(i) - s),
                          std::abs(h.stress(2)(i))});
      worst_v = std::max({worst_v, std::abs(h.velocity(0)(i) - RATE * init.x[i]),
                          std::abs(h.velocity(1)(i) - RATE * init.y[i])});
      if (n == 1) rim += init.edge_prev[i] >= 0;
    }
  }
  const double s_end = 2 * LAMBDA_MU * RATE * solver.time();
  std::printf(
      "moving wall (%d rim particles): max stress error %.3e of %.4g Pa, velocity %.3e "
      "of %.0e m/s\n",
      rim, worst_s / s_end, s_end, worst_v / RATE, RATE);
  EXPECT_GT(rim, 20);
  EXPECT_LT(worst_s, 1e-9 * s_end);
  EXPECT_LT(worst_v, 1e-9 * RATE);
}

TEST(Wall, WallAtRestHoldsTheNormalVelocity) {
  const auto scene = disk("0.0");
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  WallSolver<Kokkos::DefaultExecutionSpace> solver(scene, init, dt);
  double worst_n = 0, largest_t = 0;
  for (int n = 1; n <= 40; ++n) {
    solver.step();
    const auto h = solver.real().to_host();
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (init.edge_prev[i] < 0) continue;
      const auto nrm = rim_normal(init, i);
      const double vn = h.velocity(0)(i) * nrm[0] + h.velocity(1)(i) * nrm[1];
      const double vt = -h.velocity(0)(i) * nrm[1] + h.velocity(1)(i) * nrm[0];
      worst_n = std::max(worst_n, std::abs(vn));
      largest_t = std::max(largest_t, std::abs(vt));
    }
  }
  const auto h = solver.real().to_host();
  const double s = 2 * LAMBDA_MU * RATE * solver.time();
  double off = 0;  // how far the disk is from the uniform dilatation the wall forbids
  for (std::size_t i = 0; i < h.size(); ++i) off = std::max(off, std::abs(h.stress(0)(i) - s));
  std::printf(
      "wall at rest: max |v·n| on the rim %.3e m/s (|v·t| up to %.3e); stress off the "
      "uniform dilatation by %.3g of %.4g Pa\n",
      worst_n, largest_t, off / s, s);
  EXPECT_LT(worst_n, 1e-15);
  EXPECT_GT(off, 0.1 * s);
}

TEST(Wall, ParallelGivesSerialsBits) {
  // The default backend against Kokkos Serial: the same bits on the host backends (OpenMP; a
  // serial build compares Serial with itself), the reference bound on a GPU, whose compiler
  // fuses a·b + c into FMAs.
  using Par = Kokkos::DefaultExecutionSpace;
  const auto scene = disk("{ sine = 1e-3, frequency_hz = 50.0 }");
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  WallSolver<Kokkos::Serial> serial(scene, init, dt);
  WallSolver<Par> par(scene, init, dt);
  for (int n = 0; n < 30; ++n) {
    serial.step();
    par.step();
  }
  const auto a = serial.real().to_host();
  const auto b = par.real().to_host();
  std::vector<std::pair<const double*, const double*>> fields;
  for (int d = 0; d < 2; ++d) fields.emplace_back(a.velocity(d).data(), b.velocity(d).data());
  for (int k = 0; k < 3; ++k) fields.emplace_back(a.stress(k).data(), b.stress(k).data());
  for (const auto& [x, y] : fields) {
#ifdef KOKKOS_ENABLE_CUDA
    double scale = 0;
    for (std::size_t i = 0; i < a.size(); ++i) scale = std::max(scale, std::abs(x[i]));
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(y[i], x[i], 1e-12 * scale) << i;
#else
    EXPECT_EQ(0, std::memcmp(x, y, a.size() * sizeof(double)));
#endif
  }
}

}  // namespace
