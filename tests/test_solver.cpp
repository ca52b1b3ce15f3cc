// The parallel engine against the serial reference (tests/reference), and OpenMP against Serial
// bit for bit: random perturbed 1D and 2D particle sets with boundary groups, 50 steps, every
// effect combination.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <string>
#include <tuple>

#include "backends.hpp"
#include "reference/reference_solver.hpp"
#include "space_functions.hpp"
#include "tsph/fixed_order_sum.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/solver.hpp"

namespace {

using tsph::Component;
using tsph::Scene;
using tsph::TimeFunction;

TimeFunction constant(double v) {
  TimeFunction f;
  f.value = v;
  return f;
}

tsph::SpaceFunction sine(double a, double kx, double ky, double phase) {
  tsph::SpaceFunction f;
  f.kind = tsph::SpaceFunction::Kind::Sine;
  f.value = a;
  f.vector = {kx, ky};
  f.phase = phase;
  return f;
}

tsph::BoundaryGroup group(const std::string& name, tsph::Selector::Kind kind, double c) {
  tsph::BoundaryGroup g;
  g.name = name;
  g.where.kind = kind;
  g.where.a = {c, 0, 0, 0};
  return g;
}

Scene bar_scene(tsph::FiChoice fi) {
  Scene s;
  s.material = {tsph::MaterialModel::Bar1D, 1e4, 0, 10};
  s.particles.shape = tsph::ParticleShape::Line;
  s.particles.size = {2.0, 0};
  s.particles.count = {41, 1};
  s.particles.jitter = 0.2;
  s.particles.seed = 7;
  s.kernel = {2.4, fi, true};
  s.time.dt = 0.5 * 0.05 / std::sqrt(1e4 / 10);
  s.initial[int(Component::VelocityX)] = sine(0.01, 2.0, 0, 0.3);
  s.initial[int(Component::StressXX)] = sine(5.0, 1.3, 0, 0.1);
  auto left = group("left", tsph::Selector::Kind::LineX, 0.0);
  TimeFunction step;
  step.kind = TimeFunction::Kind::Step;
  step.value = 0.02;
  step.from = 0;
  step.to = 20 * s.time.dt;
  left.prescribed.push_back({Component::VelocityX, step});
  auto right = group("right", tsph::Selector::Kind::LineX, 2.0);
  TimeFunction sig;
  sig.kind = TimeFunction::Kind::Sine;
  sig.value = 3.0;
  sig.frequency = 4.0;
  right.prescribed.push_back({Component::StressXX, sig});
  s.boundaries = {left, right};
  return s;
}

Scene plate_scene(tsph::FiChoice fi) {
  Scene s;
  s.material = {tsph::MaterialModel::PlaneStrain, 1e4, 0.3, 10};
  s.particles.shape = tsph::ParticleShape::Rectangle;
  s.particles.size = {0.8, 0.6};
  s.particles.count = {9, 7};
  s.particles.jitter = 0.2;
  s.particles.seed = 3;
  s.kernel = {2.4, fi, true};
  s.time.dt = 0.4 * 0.1 / s.material.wave_speed();
  s.initial[int(Component::VelocityX)] = sine(0.02, 3.0, 1.0, 0.2);
  s.initial[int(Component::VelocityY)] = sine(-0.015, 1.0, 4.0, 0.5);
  s.initial[int(Component::StressXX)] = sine(4.0, 2.0, 1.5, 0.0);
  s.initial[int(Component::StressXY)] = sine(2.0, -1.0, 2.5, 0.4);
  auto bottom = group("bottom", tsph::Selector::Kind::LineY, 0.0);
  bottom.prescribed = {{Component::VelocityX, constant(0)}, {Component::VelocityY, constant(0)}};
  auto left = group("left", tsph::Selector::Kind::LineX, 0.0);
  left.prescribed = {{Component::VelocityX, constant(0)}, {Component::StressXY, constant(0)}};
  auto top = group("top", tsph::Selector::Kind::LineY, 0.6);
  TimeFunction ramp;
  ramp.kind = TimeFunction::Kind::Table;
  ramp.table = {{0.0, 0.0}, {30 * s.time.dt, 6.0}};
  top.prescribed = {{Component::StressYY, ramp}, {Component::StressXY, constant(0)}};
  top.traction = true;
  top.normal = {0, 1};
  auto right = group("right", tsph::Selector::Kind::LineX, 0.8);
  right.prescribed = {{Component::StressXX, constant(0)}, {Component::StressXY, constant(0)}};
  right.traction = true;
  right.normal = {1, 0};
  s.boundaries = {bottom, left, top, right};
  return s;
}

/// A jittered disk (rings) spinning at 2 rad/s with a perturbed stress, its outer ring a
/// traction_normal = "outward" edge loaded with a ramped σ_nn and a constant σ_nt: every part of
/// the turning (n, t) frame (§5.2 at t^{n+½}, the constrained σ_tt, §5.3 at t^{n+1}) is exercised.
Scene disk_scene() {
  Scene s;
  s.material = {tsph::MaterialModel::PlaneStrain, 1e4, 0.3, 10};
  s.particles.shape = tsph::ParticleShape::Disk;
  s.particles.rings = 4;
  s.particles.origin = {-1, -1};
  s.particles.size = {2, 2};
  s.particles.count = {9, 9};
  s.particles.jitter = 0.2;
  s.particles.seed = 5;
  s.kernel = {2.0, tsph::FiChoice::LinearExact, true};
  s.time.dt = 0.4 * 0.25 / s.material.wave_speed();
  tsph::SpaceFunction vx, vy;
  vx.kind = vy.kind = tsph::SpaceFunction::Kind::Linear;
  vx.vector = {0, -2.0};
  vy.vector = {2.0, 0};
  s.initial[int(Component::VelocityX)] = vx;
  s.initial[int(Component::VelocityY)] = vy;
  s.initial[int(Component::StressXX)] = sine(3.0, 2.0, 1.0, 0.3);
  s.initial[int(Component::StressXY)] = sine(1.5, -1.0, 2.0, 0.1);
  tsph::BoundaryGroup rim;
  rim.name = "rim";
  rim.where.kind = tsph::Selector::Kind::Circle;
  rim.where.a = {0, 0, 1, 0};
  rim.traction = rim.outward = true;
  rim.turning.stress_nn.kind = TimeFunction::Kind::Table;
  rim.turning.stress_nn.table = {{0.0, 0.0}, {30 * s.time.dt, -4.0}};
  rim.turning.stress_nt = constant(0.5);
  s.boundaries = {rim};
  return s;
}

tsph::reference::RefState to_reference(const tsph::InitialState& init) {
  tsph::reference::RefState r;
  const std::size_t n = init.size();
  r.x.resize(n);
  r.v.resize(n);
  r.u.assign(n, {0, 0});
  r.sigma.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.x[i] = {init.x[i], init.y[i]};
    r.v[i] = {init.field[int(Component::VelocityX)][i], init.field[int(Component::VelocityY)][i]};
    r.sigma[i] = {init.field[int(Component::StressXX)][i], init.field[int(Component::StressYY)][i],
                  init.field[int(Component::StressXY)][i]};
  }
  r.mass = init.mass;
  r.volume = init.volume;
  return r;
}

/// Every real-particle field of the engine, in a fixed order, as doubles.
template <class Solver>
std::vector<std::vector<double>> engine_fields(const Solver& s) {
  constexpr int Dim = Solver::Set::dim, NS = Solver::NS;
  auto h = s.real().to_host();
  std::vector<std::vector<double>> f;
  auto column = [&](auto view) {
    auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), view);
    std::vector<double> c(hv.extent(0));
    for (std::size_t i = 0; i < c.size(); ++i) c[i] = hv(i);
    f.push_back(c);
  };
  for (int d = 0; d < Dim; ++d) column(h.position(d));
  for (int d = 0; d < Dim; ++d) column(h.velocity(d));
  for (int c = 0; c < NS; ++c) column(h.stress(c));
  for (int d = 0; d < Dim; ++d) column(s.displacement()[d]);
  column(h.volume());
  return f;
}

std::vector<std::vector<double>> reference_fields(const tsph::reference::RefState& r, int dim) {
  const int ns = dim == 1 ? 1 : 3;
  std::vector<std::vector<double>> f;
  auto column = [&](auto get) {
    std::vector<double> c;
    for (std::size_t i = 0; i < r.x.size(); ++i) c.push_back(get(i));
    f.push_back(c);
  };
  for (int d = 0; d < dim; ++d) column([&](std::size_t i) { return r.x[i][d]; });
  for (int d = 0; d < dim; ++d) column([&](std::size_t i) { return r.v[i][d]; });
  for (int c = 0; c < ns; ++c) column([&](std::size_t i) { return r.sigma[i][c]; });
  for (int d = 0; d < dim; ++d) column([&](std::size_t i) { return r.u[i][d]; });
  column([&](std::size_t i) { return r.volume[i]; });
  return f;
}

const char* FIELD_NAMES_1D[] = {"x", "v", "sigma", "u", "volume"};
const char* FIELD_NAMES_2D[] = {"x", "y", "vx", "vy", "sxx", "syy", "sxy", "ux", "uy", "volume"};

template <int Dim, class Effects>
void compare_with_reference(const Scene& base) {
  Scene scene = base;
  scene.effects.moving_particles = Effects::moving_particles;
  scene.effects.jaumann = Effects::jaumann;
  // The layout's order, as the reference numbers its particles: its brute-force sums then run
  // in nearly the engine's order. Other orders are the same run to round-off (ParticleOrders).
  scene.particles.order = tsph::ParticleOrder::Layout;
  const int steps = 50;
  const auto init = tsph::build_initial_state(scene);
  tsph::reference::RefMesh mesh;
  mesh.cells = init.mesh.cells;
  mesh.weight = init.mesh.weight;
  const auto ref = reference_fields(
      tsph::reference::run_reference(scene, to_reference(init), mesh, scene.time.dt, steps), Dim);

  tsph::Solver<Dim, double, Effects, Kokkos::Serial> serial(scene, init, scene.time.dt);
  for (int n = 0; n < steps; ++n) serial.step();
  const auto ser = engine_fields(serial);
  ASSERT_EQ(ser.size(), ref.size());
  const char** names = Dim == 1 ? FIELD_NAMES_1D : FIELD_NAMES_2D;
  for (std::size_t f = 0; f < ref.size(); ++f) {
    double scale = 0;
    for (double v : ref[f]) scale = std::max(scale, std::abs(v));
    ASSERT_GT(scale, 0) << names[f] << " never changes: the comparison would be empty";
    for (std::size_t i = 0; i < ref[f].size(); ++i)
      ASSERT_NEAR(ser[f][i], ref[f][i], 1e-12 * scale) << names[f] << " of particle " << i;
  }

#ifdef KOKKOS_ENABLE_OPENMP
  tsph::Solver<Dim, double, Effects, Kokkos::OpenMP> omp(scene, init, scene.time.dt);
  for (int n = 0; n < steps; ++n) omp.step();
  const auto par = engine_fields(omp);
  for (std::size_t f = 0; f < ser.size(); ++f)
    ASSERT_EQ(0, std::memcmp(par[f].data(), ser[f].data(), ser[f].size() * sizeof(double)))
        << names[f] << ": OpenMP (" << Kokkos::OpenMP::concurrency()
        << " threads) differs from Serial";
#endif
#ifdef KOKKOS_ENABLE_CUDA
  // On a GPU (the cuda preset): the same reference bound. Not bit for bit with Serial: the device
  // compiler contracts multiply-adds into FMAs where the host compiler may not.
  tsph::Solver<Dim, double, Effects, Kokkos::Cuda> gpu(scene, init, scene.time.dt);
  for (int n = 0; n < steps; ++n) gpu.step();
  const auto dev = engine_fields(gpu);
  for (std::size_t f = 0; f < ref.size(); ++f) {
    double scale = 0;
    for (double v : ref[f]) scale = std::max(scale, std::abs(v));
    for (std::size_t i = 0; i < ref[f].size(); ++i)
      ASSERT_NEAR(dev[f][i], ref[f][i], 1e-12 * scale) << names[f] << " of particle " << i << " (Cuda)";
  }
#endif
}

template <bool M, bool J>
using E =
    tsph::EffectSet<(M ? tsph::effect::moving_particles : 0u) | (J ? tsph::effect::jaumann : 0u)>;

TEST(ReferenceVsParallel, Bar1DFixed) { compare_with_reference<1, E<false, false>>(bar_scene(tsph::FiChoice::LinearExact)); }
TEST(ReferenceVsParallel, Bar1DMoving) { compare_with_reference<1, E<true, false>>(bar_scene(tsph::FiChoice::LinearExact)); }
TEST(ReferenceVsParallel, Bar1DPaperFi) { compare_with_reference<1, E<true, false>>(bar_scene(tsph::FiChoice::Paper)); }
TEST(ReferenceVsParallel, Plate2DFixed) { compare_with_reference<2, E<false, false>>(plate_scene(tsph::FiChoice::LinearExact)); }
/// The disk with a wall for its rim (velocity = { normal = v }): v·n ramped in, σ_nt = 0.5.
Scene wall_disk() {
  Scene s = disk_scene();
  auto& t = s.boundaries[0].turning;
  t.stress_nn = TimeFunction{};
  t.wall = true;
  t.velocity_n.kind = TimeFunction::Kind::Table;
  t.velocity_n.table = {{0.0, 0.0}, {30 * s.time.dt, 0.3}};
  return s;
}

TEST(ReferenceVsParallel, DiskOutwardEdgeFixed) { compare_with_reference<2, E<false, false>>(disk_scene()); }
TEST(ReferenceVsParallel, DiskOutwardEdgeMovingJaumann) { compare_with_reference<2, E<true, true>>(disk_scene()); }
Scene midpoint(Scene s) {
  s.time.midpoint_geometry = true;
  return s;
}
TEST(ReferenceVsParallel, DiskOutwardEdgeMovingJaumannMidpoint) { compare_with_reference<2, E<true, true>>(midpoint(disk_scene())); }
TEST(ReferenceVsParallel, Bar1DMovingMidpoint) { compare_with_reference<1, E<true, false>>(midpoint(bar_scene(tsph::FiChoice::LinearExact))); }
/// time.advection = "field" (scene.hpp): the particles move with step 2's interpolated velocity.
Scene field_advection(Scene s) {
  s.time.field_advection = true;
  return s;
}
TEST(ReferenceVsParallel, DiskOutwardEdgeMovingJaumannMidpointFieldAdvection) { compare_with_reference<2, E<true, true>>(field_advection(midpoint(disk_scene()))); }
TEST(ReferenceVsParallel, Plate2DMovingFieldAdvection) { compare_with_reference<2, E<true, false>>(field_advection(plate_scene(tsph::FiChoice::LinearExact))); }
TEST(ReferenceVsParallel, Bar1DMovingFieldAdvection) { compare_with_reference<1, E<true, false>>(field_advection(bar_scene(tsph::FiChoice::LinearExact))); }
/// time.position_relaxation (scene.hpp): one sweep after each step's kinematics, at α = 0.5 so
/// that its part of the motion is far above the comparison's tolerance
/// (PositionRelaxation.ChangesTheRunFarAboveTheComparisonsTolerance).
Scene relaxed(Scene s) {
  s.time.position_relaxation = 0.5;
  return s;
}
TEST(ReferenceVsParallel, Plate2DMovingJaumannRelaxed) { compare_with_reference<2, E<true, true>>(relaxed(plate_scene(tsph::FiChoice::LinearExact))); }
TEST(ReferenceVsParallel, DiskOutwardEdgeMovingJaumannMidpointFieldAdvectionRelaxed) { compare_with_reference<2, E<true, true>>(relaxed(field_advection(midpoint(disk_scene())))); }

TEST(ReferenceVsParallel, DiskWallFixed) { compare_with_reference<2, E<false, false>>(wall_disk()); }
TEST(ReferenceVsParallel, DiskWallMovingJaumann) { compare_with_reference<2, E<true, true>>(wall_disk()); }
TEST(ReferenceVsParallel, DiskWallMovingJaumannMidpointFieldAdvection) {
  compare_with_reference<2, E<true, true>>(field_advection(midpoint(wall_disk())));
}
TEST(ReferenceVsParallel, Bar1DMovingRelaxed) { compare_with_reference<1, E<true, false>>(relaxed(bar_scene(tsph::FiChoice::LinearExact))); }

/// The relaxed runs above differ from the unrelaxed ones by far more than the 1e-12 of the
/// comparison, so those comparisons do check the sweep.
TEST(PositionRelaxation, ChangesTheRunFarAboveTheComparisonsTolerance) {
  auto moved = [](const Scene& scene) {
    const auto init = tsph::build_initial_state(scene);
    tsph::Solver<2, double, E<true, true>, Kokkos::Serial> s(scene, init, scene.time.dt);
    for (int n = 0; n < 50; ++n) s.step();
    return engine_fields(s);
  };
  for (const Scene& base : {plate_scene(tsph::FiChoice::LinearExact), field_advection(midpoint(disk_scene()))}) {
    Scene plain = base;
    plain.effects.moving_particles = plain.effects.jaumann = true;
    plain.particles.order = tsph::ParticleOrder::Layout;
    const auto a = moved(plain), b = moved(relaxed(plain));
    double scale = 0, diff = 0;
    for (int f = 0; f < 2; ++f)
      for (std::size_t i = 0; i < a[f].size(); ++i) {
        scale = std::max(scale, std::abs(a[f][i]));
        diff = std::max(diff, std::abs(a[f][i] - b[f][i]));
      }
    std::cout << "[ measured ] position relaxation α = 0.5 over 50 steps: positions moved by "
              << diff / scale << " of their scale\n";
    EXPECT_GT(diff, 1e-8 * scale);
  }
}

/// The particles of outward edges that are corners of their edge: both neighbours on it, its
/// facets turning by more than 45°.
int edge_corners(const tsph::InitialState& init) {
  int corners = 0;
  for (std::size_t i = 0; i < init.size() && init.edge_prev.size() == init.size(); ++i) {
    const int p = init.edge_prev[i], q = init.edge_next[i];
    if (p < 0 || p == int(i) || q == int(i)) continue;
    const double ax = init.x[i] - init.x[p], ay = init.y[i] - init.y[p];
    const double bx = init.x[q] - init.x[i], by = init.y[q] - init.y[i];
    corners += ax * bx + ay * by < std::sqrt(0.5) * std::hypot(ax, ay) * std::hypot(bx, by);
  }
  return corners;
}

/// The jittered plate clamped on its left side, its other three sides traction_normal = "outward"
/// edges with a ramped σ_nn: at the clamp's two corners the edge's normal is its own, from its
/// neighbour on the edge (initial_state/combinations.cpp); the far corners are corners of the
/// edge, where both facets carry the ramp and so the whole stress (turning_edges.hpp). The
/// reference finds the corners on its own; with the engine's rule removed both comparisons fail
/// (checked: at the particle next to a clamped corner).
Scene clamped_plate_outward() {
  Scene s = plate_scene(tsph::FiChoice::LinearExact);
  auto left = group("left", tsph::Selector::Kind::LineX, 0.0);
  left.prescribed = {{Component::VelocityX, constant(0)}, {Component::VelocityY, constant(0)}};
  s.boundaries = {left};
  TimeFunction ramp;
  ramp.kind = TimeFunction::Kind::Table;
  ramp.table = {{0.0, 0.0}, {30 * s.time.dt, -3.0}};
  for (auto [name, kind, c] : {std::tuple{"bottom", tsph::Selector::Kind::LineY, 0.0},
                               std::tuple{"top", tsph::Selector::Kind::LineY, 0.6},
                               std::tuple{"right", tsph::Selector::Kind::LineX, 0.8}}) {
    auto g = group(name, kind, c);
    g.traction = g.outward = true;
    g.turning.stress_nn = ramp;
    s.boundaries.push_back(g);
  }
  const auto init = tsph::build_initial_state(s);
  int one_sided = 0;
  for (std::size_t i = 0; i < init.size(); ++i)
    one_sided += init.edge_prev.size() == init.size() &&
                 (init.edge_prev[i] == int(i) || init.edge_next[i] == int(i));
  EXPECT_EQ(one_sided, 2) << "the clamp's two corners";
  EXPECT_EQ(edge_corners(init), 2) << "the far corners";
  return s;
}
/// The plate clamped on its left side, its right side loaded by a force_n_per_m (a ramped pull,
/// a constant shear), bottom and top free "outward" edges that stop short of the right corners
/// (a force's group shares no particle with another outward group). The right corners are
/// corners of the edge, where the force is resolved on both facets. The reference finds the
/// group's length on its own.
Scene clamped_plate_force() {
  Scene s = plate_scene(tsph::FiChoice::LinearExact);
  auto left = group("left", tsph::Selector::Kind::LineX, 0.0);
  left.prescribed = {{Component::VelocityX, constant(0)}, {Component::VelocityY, constant(0)}};
  s.boundaries = {left};
  for (auto [name, y] : {std::pair{"bottom", 0.0}, std::pair{"top", 0.6}}) {
    tsph::BoundaryGroup g;
    g.name = name;
    g.where.kind = tsph::Selector::Kind::Box;
    g.where.a = {0.0, y, 0.75, y};
    g.traction = g.outward = true;
    s.boundaries.push_back(g);
  }
  auto right = group("right", tsph::Selector::Kind::LineX, 0.8);
  right.traction = right.outward = true;
  right.turning.force = true;
  right.turning.force_n_per_m[0].kind = TimeFunction::Kind::Table;
  right.turning.force_n_per_m[0].table = {{0.0, 0.0}, {30 * s.time.dt, 2.0}};
  right.turning.force_n_per_m[1] = constant(-1.2);
  s.boundaries.push_back(right);
  const auto init = tsph::build_initial_state(s);
  EXPECT_EQ(edge_corners(init), 2) << "the loaded side's corners";
  return s;
}
/// The spinning disk's rim loaded by a force_n_per_m instead of σ_nn, σ_nt: a traction fixed in
/// x, y while the frames turn with the moving particles.
Scene disk_force() {
  Scene s = disk_scene();
  auto& t = s.boundaries[0].turning;
  t.stress_nn = t.stress_nt = TimeFunction{};
  t.force = true;
  t.force_n_per_m[0].kind = TimeFunction::Kind::Table;
  t.force_n_per_m[0].table = {{0.0, 0.0}, {30 * s.time.dt, 8.0}};
  t.force_n_per_m[1] = constant(-3.0);
  return s;
}
TEST(ReferenceVsParallel, ClampedPlateForceFixed) { compare_with_reference<2, E<false, false>>(clamped_plate_force()); }
TEST(ReferenceVsParallel, ClampedPlateForceMovingJaumann) { compare_with_reference<2, E<true, true>>(clamped_plate_force()); }
TEST(ReferenceVsParallel, DiskForceFixed) { compare_with_reference<2, E<false, false>>(disk_force()); }
TEST(ReferenceVsParallel, DiskForceMovingJaumann) { compare_with_reference<2, E<true, true>>(disk_force()); }
TEST(ReferenceVsParallel, ClampedPlateOutwardEdgesFixed) { compare_with_reference<2, E<false, false>>(clamped_plate_outward()); }
TEST(ReferenceVsParallel, ClampedPlateOutwardEdgesMovingJaumann) { compare_with_reference<2, E<true, true>>(clamped_plate_outward()); }
TEST(ReferenceVsParallel, Plate2DJaumann) { compare_with_reference<2, E<false, true>>(plate_scene(tsph::FiChoice::LinearExact)); }
TEST(ReferenceVsParallel, Plate2DMoving) { compare_with_reference<2, E<true, false>>(plate_scene(tsph::FiChoice::LinearExact)); }
TEST(ReferenceVsParallel, Plate2DMovingJaumann) { compare_with_reference<2, E<true, true>>(plate_scene(tsph::FiChoice::LinearExact)); }
TEST(ReferenceVsParallel, Plate2DMovingJaumannPaperFi) { compare_with_reference<2, E<true, true>>(plate_scene(tsph::FiChoice::Paper)); }
/// The plate on a square lattice (no jitter) with cocircular = "both": both diagonals of every
/// square at half weight (Mesh::weight), so the weighted volumes reach every kernel.
Scene lattice_both(Scene s) {
  s.particles.jitter = 0;
  s.virtuals.cocircular = tsph::Cocircular::Both;
  const auto init = tsph::build_initial_state(s);
  EXPECT_EQ(init.mesh.weight.size(), init.mesh.cells.size());
  EXPECT_EQ(init.mesh.cells.size(), 4u * 8 * 6) << "four half-weight triangles per square";
  return s;
}
TEST(ReferenceVsParallel, Plate2DLatticeBothDiagonals) { compare_with_reference<2, E<false, false>>(lattice_both(plate_scene(tsph::FiChoice::LinearExact))); }
TEST(ReferenceVsParallel, Plate2DLatticeBothDiagonalsMovingJaumann) { compare_with_reference<2, E<true, true>>(lattice_both(plate_scene(tsph::FiChoice::LinearExact))); }

/// [tip_faces] (scene.hpp): a small half-model crack, the cells behind the tip leave the tip's
/// σ_yy and σ_xy out of their vertex average. The reference implements the rule on its own
/// (reference_solver.cpp); with the rule removed from it, both comparisons fail (checked: at the
/// velocities of the particles by the tip).
Scene crack_tip_faces() {
  return tsph::load_scene(std::string(TSPH_SOURCE_DIR) + "/tests/scenes/crack_tip_faces.toml");
}
TEST(ReferenceVsParallel, CrackTipFacesFixed) { compare_with_reference<2, E<false, false>>(crack_tip_faces()); }
TEST(ReferenceVsParallel, CrackTipFacesMovingJaumann) { compare_with_reference<2, E<true, true>>(crack_tip_faces()); }

// The plan: exactly the cells that have the tip particle as a vertex and their centroid behind
// it (x < a), whatever the particle order; none without the table; and the rule changes the run.
TEST(TipFaces, PlansTheCellsBehindTheTip) {
  Scene scene = crack_tip_faces();
  for (auto order : {tsph::ParticleOrder::Layout, tsph::ParticleOrder::Morton}) {
    scene.particles.order = order;
    const auto init = tsph::build_initial_state(scene);
    using State = tsph::SolverState<2, double, E<false, false>, Kokkos::Serial>;
    const auto st = tsph::make_state<State>(scene, init, scene.time.dt);
    int tip = -1;
    for (std::size_t i = 0; i < init.size(); ++i)
      if (std::abs(init.x[i] - 0.5) < 1e-9 && std::abs(init.y[i]) < 1e-9) tip = int(i);
    ASSERT_GE(tip, 0);
    std::vector<int> expected;
    for (std::size_t c = 0; c < init.mesh.cells.size(); ++c) {
      const auto& v = init.mesh.cells[c];
      const double cx = (init.x[v[0]] + init.x[v[1]] + init.x[v[2]]) / 3;
      if ((v[0] == tip || v[1] == tip || v[2] == tip) && cx < 0.5) expected.push_back(int(c));
    }
    EXPECT_FALSE(expected.empty());
    EXPECT_EQ(st.tip_faces.face_cells, expected);
  }
  Scene plain = crack_tip_faces();
  plain.tip_faces = {};
  const auto init = tsph::build_initial_state(plain);
  tsph::Solver<2, double, E<false, false>, Kokkos::Serial> a(plain, init, plain.time.dt);
  tsph::Solver<2, double, E<false, false>, Kokkos::Serial> b(crack_tip_faces(), init, plain.time.dt);
  EXPECT_TRUE((tsph::make_state<tsph::SolverState<2, double, E<false, false>, Kokkos::Serial>>(
                   plain, init, plain.time.dt)
                   .tip_faces.face_cells.empty()));
  for (int n = 0; n < 30; ++n) {
    a.step();
    b.step();
  }
  const auto fa = engine_fields(a), fb = engine_fields(b);
  EXPECT_NE(fa[5], fb[5]) << "σ_yy: the rule must change the run";
}

// A tip that is not a real particle: the layout check (build_initial_state, a SceneError for the
// key) and, for a scene built in code past it, the solver.
TEST(TipFaces, ATipWithoutAParticleIsRefused) {
  Scene scene = crack_tip_faces();
  const auto init = tsph::build_initial_state(scene);
  scene.tip_faces.tips = {{0.525, 0.025}};  // a lattice cell's centre: 0.035 m from any particle
  try {
    tsph::build_initial_state(scene);
    ADD_FAILURE() << "no SceneError";
  } catch (const tsph::SceneError& e) {
    EXPECT_EQ(e.key, "tip_faces.tip_m") << e.what();
  }
  using S = tsph::Solver<2, double, E<false, false>, Kokkos::Serial>;
  try {
    S solver(scene, init, scene.time.dt);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tip_faces.tip_m"), std::string::npos) << e.what();
  }
}

// ---- loop strategies and particle orders (pair_sources.hpp, bench_step's knobs) --------------

/// Runs `steps` steps with a strategy on an execution space; the real fields as doubles.
template <int Dim, class Effects, class Exec>
std::vector<std::vector<double>> run_with(const Scene& scene, const tsph::InitialState& init,
                                          tsph::LoopStrategy strategy, int steps) {
  using S = tsph::Solver<Dim, double, Effects, Exec>;
  S solver(tsph::make_state<typename S::State>(scene, init, scene.time.dt, Exec(), strategy));
  for (int n = 0; n < steps; ++n) solver.step();
  (void)solver.max_rotation();  // the diagnostic walks the pairs too: must run for every strategy
  return engine_fields(solver);
}

const tsph::LoopStrategy STRATEGIES[] = {{tsph::LoopPolicy::Range}, {tsph::LoopPolicy::Team}};

// Every strategy computes the same sums in the same pair order with the same arithmetic, so it
// must agree with the default (and hence with the serial reference above) to round-off, and
// OpenMP must equal Serial bit for bit under every strategy.
template <int Dim, class Effects>
void compare_strategies(const Scene& base) {
  Scene scene = base;
  scene.effects.moving_particles = Effects::moving_particles;
  scene.effects.jaumann = Effects::jaumann;
  const int steps = 50;
  const auto init = tsph::build_initial_state(scene);
  const auto ref = run_with<Dim, Effects, Kokkos::Serial>(scene, init, {}, steps);
  const char** names = Dim == 1 ? FIELD_NAMES_1D : FIELD_NAMES_2D;
  for (const auto& st : STRATEGIES) {
    const std::string what = tsph::to_string(st.policy);
    const auto ser = run_with<Dim, Effects, Kokkos::Serial>(scene, init, st, steps);
    bool identical = true;
    for (std::size_t f = 0; f < ref.size(); ++f) {
      double scale = 0;
      for (double v : ref[f]) scale = std::max(scale, std::abs(v));
      for (std::size_t i = 0; i < ref[f].size(); ++i) {
        ASSERT_NEAR(ser[f][i], ref[f][i], 1e-12 * scale) << what << ": " << names[f] << " of particle " << i;
        identical = identical && ser[f][i] == ref[f][i];
      }
    }
    std::cout << "[ measured ] " << Dim << "D " << what << ": "
              << (identical ? "bit-identical to" : "within 1e-12 of") << " range\n";
#ifdef KOKKOS_ENABLE_OPENMP
    const auto par = run_with<Dim, Effects, Kokkos::OpenMP>(scene, init, st, steps);
    for (std::size_t f = 0; f < ser.size(); ++f)
      ASSERT_EQ(0, std::memcmp(par[f].data(), ser[f].data(), ser[f].size() * sizeof(double)))
          << what << ": " << names[f] << ": OpenMP (" << Kokkos::OpenMP::concurrency()
          << " threads) differs from Serial";
#endif
  }
}

TEST(LoopStrategies, Bar1DFixed) { compare_strategies<1, E<false, false>>(bar_scene(tsph::FiChoice::LinearExact)); }
TEST(LoopStrategies, Bar1DMovingPaperFi) { compare_strategies<1, E<true, false>>(bar_scene(tsph::FiChoice::Paper)); }
TEST(LoopStrategies, Plate2DFixed) { compare_strategies<2, E<false, false>>(plate_scene(tsph::FiChoice::LinearExact)); }
TEST(LoopStrategies, Plate2DMovingJaumann) { compare_strategies<2, E<true, true>>(plate_scene(tsph::FiChoice::LinearExact)); }

TEST(LoopStrategies, DiskOutwardEdgeMovingJaumannMidpoint) { compare_strategies<2, E<true, true>>(midpoint(disk_scene())); }

// A run in another particle order is the same run renumbered (to round-off: the neighbour sums
// run in another order); the orders really differ from the layout's.
template <int Dim>
void compare_orders(const Scene& base) {
  using Fx = E<true, true>;
  const int steps = 50;
  Scene scene = base;
  scene.particles.order = tsph::ParticleOrder::Layout;
  const auto init = tsph::build_initial_state(scene);
  const auto ref = run_with<Dim, Fx, Kokkos::Serial>(scene, init, {}, steps);
  const char** names = Dim == 1 ? FIELD_NAMES_1D : FIELD_NAMES_2D;
  for (auto order : {tsph::ParticleOrder::Cells, tsph::ParticleOrder::Morton,
                     tsph::ParticleOrder::Shuffled}) {
    auto moved = init;
    const auto new_of = tsph::reorder_particles(moved, order, 2.4 * scene.spacing(), 5);
    std::size_t displaced = 0;
    for (std::size_t i = 0; i < new_of.size(); ++i) displaced += new_of[i] != int(i);
    // A line's layout is already in cell and Z order; a shuffle, and every order of a plate, moves.
    if (Dim == 2 || order == tsph::ParticleOrder::Shuffled)
      EXPECT_GT(displaced, 0u) << tsph::to_string(order) << " leaves every particle in place";
    else
      EXPECT_EQ(displaced, 0u) << tsph::to_string(order) << " reorders a line's particles";
    const auto got = run_with<Dim, Fx, Kokkos::Serial>(scene, moved, {}, steps);
    for (std::size_t f = 0; f < ref.size(); ++f) {
      double scale = 0;
      for (double v : ref[f]) scale = std::max(scale, std::abs(v));
      for (std::size_t i = 0; i < ref[f].size(); ++i)
        ASSERT_NEAR(got[f][new_of[i]], ref[f][i], 1e-11 * scale)
            << tsph::to_string(order) << ": " << names[f] << " of particle " << i;
    }
  }
}

TEST(ParticleOrders, Bar1DIsTheSameRunRenumbered) { compare_orders<1>(bar_scene(tsph::FiChoice::LinearExact)); }
TEST(ParticleOrders, Plate2DIsTheSameRunRenumbered) { compare_orders<2>(plate_scene(tsph::FiChoice::LinearExact)); }
TEST(ParticleOrders, DiskOutwardEdgeIsTheSameRunRenumbered) { compare_orders<2>(midpoint(disk_scene())); }
TEST(ParticleOrders, Plate2DLatticeBothDiagonalsIsTheSameRunRenumbered) { compare_orders<2>(lattice_both(plate_scene(tsph::FiChoice::LinearExact))); }

using tsph::testing::linear;

// Solver::boundary_power() = ∮ (σ n)·v dA over the cells' boundary facets. For a uniform σ and
// a linear v it equals ∫ σ:∇v dV exactly (divergence theorem; the trapezoid rule is exact for a
// linear v on a straight edge), whatever the particles inside: a jittered plate, both diagonals,
// the outline's orientation and the normals' signs are all checked by one number.
TEST(BoundaryPower, PlateUniformStressLinearVelocityIsExact) {
  Scene s = plate_scene(tsph::FiChoice::LinearExact);
  s.boundaries.clear();
  s.allow_open_edges = true;  // no run: one evaluation of the boundary power
  const double a = 0.3, b = -0.7, d = 1.1, sxx = 5, syy = -2, sxy = 3;
  s.initial[int(Component::VelocityX)] = linear(0.4, a, d);
  s.initial[int(Component::VelocityY)] = linear(-0.2, 0.5, b);
  s.initial[int(Component::StressXX)] = linear(sxx, 0, 0);
  s.initial[int(Component::StressYY)] = linear(syy, 0, 0);
  s.initial[int(Component::StressXY)] = linear(sxy, 0, 0);
  const auto init = tsph::build_initial_state(s);
  tsph::Solver<2, double, E<false, false>, Kokkos::Serial> solver(s, init, s.time.dt);
  // σ:∇v = σxx ∂x vx + σxy (∂y vx + ∂x vy) + σyy ∂y vy, over the 0.8 × 0.6 plate.
  const double exact = (sxx * a + sxy * (d + 0.5) + syy * b) * 0.8 * 0.6;
  EXPECT_NEAR(solver.boundary_power(), exact, 1e-12 * std::abs(exact));
  const auto on = solver.on_boundary();
  EXPECT_EQ(std::count(on.begin(), on.end(), 1), 2 * (9 + 7) - 4);  // the outline's particles
}

TEST(BoundaryPower, BarUniformStressLinearVelocityIsExact) {
  Scene s = bar_scene(tsph::FiChoice::LinearExact);
  s.boundaries.clear();
  s.allow_open_edges = true;  // no run: one evaluation of the boundary power
  s.initial[int(Component::VelocityX)] = linear(0.1, 0.25, 0);
  s.initial[int(Component::StressXX)] = linear(-4, 0, 0);
  const auto init = tsph::build_initial_state(s);
  tsph::Solver<1, double, E<false, false>, Kokkos::Serial> solver(s, init, s.time.dt);
  EXPECT_NEAR(solver.boundary_power(), -4 * 0.25 * 2.0, 1e-13);  // σ (v(2) − v(0))
  const auto on = solver.on_boundary();
  EXPECT_EQ(std::count(on.begin(), on.end(), 1), 2);
}

// Global sums in a fixed order (engine/tsph/fixed_order_sum.hpp): the same bits on Serial and on
// OpenMP with this suite's thread count (it runs on 1 and 2 threads), for terms spanning 40
// orders of magnitude, where any other order of the additions changes the last bits; and the
// block-then-host order it promises, reproduced on the host.
template <class Exec>
std::array<double, 2> sum_and_squares(const Exec& exec,
                                      const Kokkos::View<double*, Kokkos::HostSpace>& x) {
  const auto d = Kokkos::create_mirror_view_and_copy(typename Exec::memory_space(), x);
  return tsph::fixed_order_sum<2>(
      "test", exec, x.extent(0), KOKKOS_LAMBDA(const int i, double* acc) {
        acc[0] += d(i);
        acc[1] += d(i) * d(i);
      });
}

TEST(FixedOrderSum, SameBitsOnEveryBackendAndThreadCount) {
  const std::size_t n = 100003;  // not a multiple of the block
  Kokkos::View<double*, Kokkos::HostSpace> x("x", n);
  std::uint64_t r = 12345;
  for (std::size_t i = 0; i < n; ++i) {
    r = r * 6364136223846793005ull + 1442695040888963407ull;
    const double u = double(r >> 11) / 9007199254740992.0;  // [0, 1)
    x(i) = (u - 0.5) * std::pow(10.0, double(int(r % 41)) - 20);
  }
  const auto serial = sum_and_squares(Kokkos::Serial(), x);
  std::array<double, 2> host{};
  for (std::size_t b = 0; b * 512 < n; ++b) {
    double block[2] = {0, 0};
    for (std::size_t i = b * 512; i < std::min(n, (b + 1) * 512); ++i) {
      block[0] += x(i);
      block[1] += x(i) * x(i);
    }
    host[0] += block[0];
    host[1] += block[1];
  }
  EXPECT_EQ(serial[0], host[0]);
  EXPECT_EQ(serial[1], host[1]);
#ifdef KOKKOS_ENABLE_OPENMP
  const auto omp = sum_and_squares(Kokkos::OpenMP(), x);
  EXPECT_EQ(omp[0], serial[0]) << Kokkos::OpenMP::concurrency() << " threads";
  EXPECT_EQ(omp[1], serial[1]) << Kokkos::OpenMP::concurrency() << " threads";
#endif
  // The plain index-order sum differs in its last bits here, so the test can see an order change.
  double plain = 0;
  for (std::size_t i = 0; i < n; ++i) plain += x(i);
  EXPECT_NE(plain, serial[0]);
}

}  // namespace
