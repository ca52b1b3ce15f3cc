// The disk layout (particles.shape = "disk", scene.hpp) and the spinning disk
// (cases/stability/spinning_disk.toml, docs/results/stability/tensile.md).
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "study/baselines.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"

namespace {

using namespace tsph;
using namespace tsph::baseline;

const std::string DISK = std::string(TSPH_SOURCE_DIR) + "/cases/stability/spinning_disk.toml";

// Rings: 1 + Σ round(2πk) particles, the outer ring exactly on r = R, every cell a positive
// triangle inside the convex outer polygon (so none outside the disk), the cells tiling that
// polygon exactly, every particle in a cell, and no cell past the re-triangulation bounds.
TEST(DiskLayout, RingsTriangulateTheDiskWithoutOutsideCells) {
  for (int rings : {1, 3, 10}) {
    Scene scene = load_scene(
        DISK, {"particles.rings=" + std::to_string(rings), "particles.centre_m=[0.5, -0.25]"});
    scene.boundaries[0].where.a = {0.5, -0.25, 1.0, 0};  // the rim moves with the centre
    ASSERT_EQ(scene.particles.shape, ParticleShape::Disk);
    EXPECT_DOUBLE_EQ(scene.spacing(), 1.0 / rings);
    const InitialState init = build_initial_state(scene);
    std::size_t expected = 1;
    int outer = 0;
    for (int k = 1; k <= rings; ++k) expected += outer = int(std::lround(2 * M_PI * k));
    ASSERT_EQ(init.size(), expected);
    const double cx = 0.5, cy = -0.25, R = 1.0;
    std::size_t on_edge = 0;
    for (std::size_t i = 0; i < init.size(); ++i) {
      const double r = std::hypot(init.x[i] - cx, init.y[i] - cy);
      EXPECT_LE(r, R * (1 + 1e-12));
      if (std::abs(r - R) < 1e-12) ++on_edge;
    }
    EXPECT_EQ(on_edge, std::size_t(outer));
    EXPECT_EQ(disk_edge(scene, init).size(), std::size_t(outer));
    const auto measures = cell_measures(init.mesh, init.x, init.y);
    double area = 0, worst_aspect = 0;
    for (std::size_t c = 0; c < init.mesh.cells.size(); ++c) {
      const auto& v = init.mesh.cells[c];
      EXPECT_GT(measures[c], 0) << "cell " << c << " is inverted or degenerate";
      area += measures[c];
      const double gx = (init.x[v[0]] + init.x[v[1]] + init.x[v[2]]) / 3 - cx;
      const double gy = (init.y[v[0]] + init.y[v[1]] + init.y[v[2]]) / 3 - cy;
      EXPECT_LT(std::hypot(gx, gy), R) << "cell " << c << " outside the disk";
      double lmax = 0;
      for (int q = 0; q < 3; ++q) {
        const int a = v[q], b = v[(q + 1) % 3];
        lmax =
            std::max(lmax, std::pow(init.x[a] - init.x[b], 2) + std::pow(init.y[a] - init.y[b], 2));
      }
      worst_aspect = std::max(worst_aspect, lmax / (2 * measures[c]));
    }
    const double polygon = 0.5 * outer * R * R * std::sin(2 * M_PI / outer);
    EXPECT_NEAR(area, polygon, 1e-12 * polygon) << "the cells do not tile the outer polygon";
    EXPECT_EQ(init.mesh.dropped, 0u);
    // The Solver re-triangulates above aspect 10; measured worst: 1.15 (1 ring), 2.03 (3, 10).
    std::cout << "[ measured ] rings " << rings << ": " << init.size() << " particles, "
              << init.mesh.cells.size() << " cells, worst aspect " << worst_aspect
              << ", min spacing " << init.shortest_spacing << "\n";
    EXPECT_LT(worst_aspect, scene.virtuals.max_aspect);
    for (double v : init.volume) EXPECT_GT(v, 0);
  }
}

TEST(DiskLayout, JitterMovesInteriorParticlesOnly) {
  // Particle i of both layouts is the same particle only in the layout's own order.
  const Scene scene = load_scene(
      DISK, {"particles.jitter=0.2", "particles.rings=4", "particles.order=\"layout\""});
  const Scene plain = load_scene(DISK, {"particles.rings=4", "particles.order=\"layout\""});
  const InitialState a = build_initial_state(scene), b = build_initial_state(plain);
  ASSERT_EQ(a.size(), b.size());
  double moved_inside = 0, moved_edge = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = std::hypot(a.x[i] - b.x[i], a.y[i] - b.y[i]);
    const bool edge = std::hypot(b.x[i], b.y[i]) > 1 - 1e-9;
    (edge ? moved_edge : moved_inside) = std::max(edge ? moved_edge : moved_inside, d);
  }
  EXPECT_EQ(moved_edge, 0.0);
  EXPECT_GT(moved_inside, 0.0);
  EXPECT_LE(moved_inside, 0.2 * std::sqrt(2.0) * 0.25 + 1e-15);
}

TEST(DiskLayout, DiskKeysAreRejectedElsewhere) {
  const std::string text = R"(
[material]
model = "plane-stress"
youngs_modulus_Pa = 1e6
density_kg_m3 = 1
[particles]
shape = "rectangle"
size_m = [1.0, 1.0]
count = [3, 3]
rings = 4
[kernel]
support_ratio = 2.4
[time]
courant = 0.5
end_s = 1.0
)";
  EXPECT_THROW(parse_scene(text, "rect.toml"), SceneError);
}

// non_affine_disorder (baselines.hpp): 0 for any affine map of the layout (rotation, shear,
// stretch, translation), and the size of a particle-scale perturbation when one is added.
TEST(DiskLayout, NonAffineDisorderSeesOnlyParticleScaleIrregularity) {
  const Scene scene = load_scene(DISK, {"particles.rings=4", "particles.jitter=0.2"});
  const InitialState init = build_initial_state(scene);
  const auto nb = mesh_neighbours(init.mesh, init.size());
  const double dx = scene.spacing(), c = std::cos(0.7), s = std::sin(0.7);
  HostState<2> h;
  h.x[0].resize(init.size());
  h.x[1].resize(init.size());
  h.m.assign(init.size(), 1.0);
  for (std::size_t i = 0; i < init.size(); ++i) {
    const double a = 1.01 * init.x[i] + 0.02 * init.y[i], b = 0.99 * init.y[i];
    h.x[0][i] = c * a - s * b + 0.3;
    h.x[1][i] = s * a + c * b - 0.1;
  }
  EXPECT_LT(non_affine_disorder(h, init.x, init.y, nb, dx), 1e-12);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t i = 0; i < init.size(); ++i)
    for (int d = 0; d < 2; ++d) h.x[std::size_t(d)][i] += 1e-3 * dx * u(rng);
  const double na = non_affine_disorder(h, init.x, init.y, nb, dx);
  std::cout << "[ measured ] random ±1e-3 Δx on an affine map: non-affine disorder " << na
            << " Δx\n";
  EXPECT_GT(na, 3e-4);
  EXPECT_LT(na, 3e-3);
}

// ---- the spinning disk ------------------------------------------------------------------------

struct DiskRun {
  std::vector<DiskSample> samples;
  std::vector<double> non_affine;  // non_affine_disorder at each sample, / Δx
  double l0 = 0, e0 = 0, dt = 0, sigma_ref = 0;
  double max_l_drift = 0, max_e_drift = 0, max_stress = 0, mean_centre = 0;
  std::string failure;
};

/// The outer ring: the scene's traction-free "outward" edge, no group at all, or σ = 0 held by
/// one boundary group per particle (add_zero_stress_edge).
enum class Edge { Scene, None, Zero };

/// Runs the disk scene (overrides `ov`) for `steps`, sampling every `every` steps.
DiskRun spin(const std::vector<std::string>& ov, Edge edge, long steps, int every) {
  Scene scene = load_scene(DISK, ov);
  if (edge != Edge::Scene) scene.boundaries.clear();
  scene.allow_open_edges = edge != Edge::Scene;  // None: on purpose; Zero: until its groups exist
  InitialState init = build_initial_state(scene);
  if (edge == Edge::Zero) {
    add_zero_stress_edge(scene, init, disk_edge(scene, init));
    scene.allow_open_edges = false;  // σ = 0 at every rim particle holds the edge
    init = build_initial_state(scene);
  }
  DiskRun run;
  run.dt = scene_dt(scene, init);
  const double omega = scene.initial[int(Component::VelocityY)].vector[0];
  const CentrifugalDisk exact{1.0, omega, scene.material.density, scene.material.poisson_ratio,
                              false};
  run.sigma_ref = exact.sigma_ref();
  Solver<2, double, EffectSet<tsph::effect::moving_particles | tsph::effect::jaumann>,
         Kokkos::DefaultExecutionSpace>
      solver(scene, init, run.dt);
  const auto neighbours = mesh_neighbours(init.mesh, init.size());
  try {
    for (long n = 0; n <= steps; ++n) {
      if (n % every == 0) {
        const auto [k, e] = solver.energy();
        const auto h = host_state_of_set(solver.real());
        const DiskSample d =
            disk_sample(h, solver.time(), init.x, init.y, exact, 0, 0, scene.spacing(), k, e);
        run.non_affine.push_back(
            non_affine_disorder(h, init.x, init.y, neighbours, scene.spacing()));
        if (n == 0) {
          run.l0 = d.angular_momentum;
          run.e0 = k + e;
        }
        run.max_l_drift = std::max(run.max_l_drift, std::abs(d.angular_momentum / run.l0 - 1));
        run.max_e_drift = std::max(run.max_e_drift, std::abs((k + e) / run.e0 - 1));
        run.max_stress = std::max({run.max_stress, d.max_rr, d.max_tt});
        if (n > 0) run.mean_centre += d.centre_rr;
        run.samples.push_back(d);
      }
      if (n < steps) solver.step();
    }
  } catch (const std::exception& e) {
    run.failure = e.what();
  }
  run.mean_centre /= std::max<std::size_t>(1, run.samples.size() - 1);
  const char* edges[] = {"outward traction-free edge", "no groups", "zero-stress edge"};
  std::cout << "[ measured ] " << scene.particles.rings << " rings, κ "
            << scene.kernel.support_ratio << ", " << edges[int(edge)] << ", " << steps << " steps (t = " << double(steps) * run.dt << " s): max |ΔL/L0| "
            << run.max_l_drift << ", max |ΔE/E0| " << run.max_e_drift << ", max |σ|/σ_ref "
            << run.max_stress << ", mean centre σ_rr/σ_ref " << run.mean_centre << ", disorder "
            << run.samples.back().disorder << " (at a quarter of the run "
            << run.samples[run.samples.size() / 4].disorder << "), residual disorder "
            << run.samples.back().residual << ", non-affine disorder " << run.non_affine.back()
            << " (at a quarter " << run.non_affine[run.non_affine.size() / 4] << "), expansion "
            << run.samples.back().expansion
            << (run.failure.empty() ? "" : ", " + run.failure) << "\n";
  return run;
}

// What the engine does with no boundary group (docs/method.md §5: every condition is a Dirichlet
// prescription; an edge without one is not free): the corrected gradient of a uniform stress is
// zero, so nothing pulls the particles inward; they fly on their tangents and the disk takes the
// uniform isotropic strain of free flight, ε = (Ωt)²/2, so σ = E ε/(1 − ν) everywhere (plane
// stress). Measured (rings 5, the scene's step2_geometry = "midpoint"): 33.2674 σ_ref against
// 33.2686 after 30 steps, 133.055 against 133.074 after 60 (0.04 % and 0.01 %; with the step-2
// geometry at tⁿ: 32.16 and 130.8, 3.3 % and 1.7 %); energy is not conserved either (+3.2 % in
// 60 steps).
TEST(SpinningDisk, WithoutBoundaryGroupsTheEdgeIsNotFree) {
  const DiskRun run = spin({"particles.rings=5"}, Edge::None, 60, 30);
  ASSERT_TRUE(run.failure.empty()) << run.failure;
  const double E = 210e9, nu = 0.3, omega = 10;
  for (std::size_t k = 1; k < run.samples.size(); ++k) {
    const double t = run.samples[k].t;
    const double free_flight = E * 0.5 * std::pow(omega * t, 2) / (1 - nu) / run.sigma_ref;
    std::cout << "[ measured ] t = " << t << " s: centre σ_rr/σ_ref " << run.samples[k].centre_rr
              << ", free flight " << free_flight << "\n";
    EXPECT_NEAR(run.samples[k].centre_rr / free_flight, 1.0, 0.05);
  }
}

// A stress-free edge the Solver can impose itself (σ = 0 on the outer ring, with §5.2): over the
// first 1050 steps (0.03 s, 4.8 % of a revolution, about 50 breathing periods R/c_d) the disk
// conserves angular momentum and energy and its stress oscillates about the steady centrifugal
// solution. Measured (rings 5, κ = 1.8 and midpoint step-2 geometry of the scene, samples every
// 50 steps): max |ΔL/L0| 1.1e-5 (bound 1e-4), max |ΔE/E0| 2.9e-5 (1e-3), max |σ|/σ_ref 1.82
// (2.5), mean centre σ_rr/σ_ref 1.20 (steady: 1; the mean of 21 samples of a breathing
// oscillation). With the geometry at tⁿ: 3.0e-5, 3.0e-5, 1.77, 1.16.
TEST(SpinningDisk, ZeroStressEdgeHoldsTheDiskOverTheFirstBreathingPeriods) {
  const DiskRun run = spin({"particles.rings=5"}, Edge::Zero, 1050, 50);
  ASSERT_TRUE(run.failure.empty()) << run.failure;
  EXPECT_LT(run.max_l_drift, 1e-4);
  EXPECT_LT(run.max_e_drift, 1e-3);
  EXPECT_LT(run.max_stress, 2.5);
  EXPECT_NEAR(run.mean_centre, 1.0, 0.3);
}

// The curved traction edge (traction_normal = "outward") on a disk at rest under a uniform
// pressure p with σ_nn = −p prescribed: equilibrium in every (n, t) frame round the ring
// (σ_nn = −p, σ_nt = 0, σ_tt = −p), so nothing may move; with the edge traction-free instead the
// edge must start moving (the check can fail). Fixed particles, jittered interior.
TEST(OutwardEdge, PressurizedDiskStaysAtRestAndFreeEdgeDoesNot) {
  for (double load : {-1e6, 0.0}) {
    Scene scene = load_scene(DISK, {"particles.rings=6", "particles.jitter=0.2",
                                    "initial.velocity_x=0.0", "initial.velocity_y=0.0",
                                    "initial.stress_xx=-1e6", "initial.stress_yy=-1e6",
                                    "effects=[]"});
    ASSERT_EQ(scene.boundaries.size(), 1u);
    ASSERT_TRUE(scene.boundaries[0].outward);
    scene.boundaries[0].turning.stress_nn.value = load;
    const InitialState init = build_initial_state(scene);
    const double dt = scene_dt(scene, init);
    Solver<2, double, EffectSet<tsph::effect::none>, Kokkos::DefaultExecutionSpace> solver(
        scene, init, dt);
    for (int n = 0; n < 20; ++n) solver.step();
    const auto h = host_state_of_set(solver.real());
    double vmax = 0, dsmax = 0;
    for (std::size_t i = 0; i < h.size(); ++i) {
      vmax = std::max({vmax, std::abs(h.v[0][i]), std::abs(h.v[1][i])});
      dsmax = std::max({dsmax, std::abs(h.s[0][i] + 1e6), std::abs(h.s[1][i] + 1e6),
                        std::abs(h.s[2][i])});
    }
    // The velocity one unbalanced step of a 1e6 Pa jump over Δx gives: Δt·1e6/(ρΔx).
    const double vscale = dt * 1e6 / (scene.material.density * scene.spacing());
    std::cout << "[ measured ] σ_nn = " << load << " Pa on the rim, 20 steps: max |v| " << vmax
              << " (scale " << vscale << "), max |Δσ| " << dsmax << " Pa\n";
    if (load != 0) {
      EXPECT_LT(vmax, 1e-9 * vscale);
      EXPECT_LT(dsmax, 1e-9 * 1e6);
    } else {
      EXPECT_GT(vmax, 0.1 * vscale);
    }
  }
}

// A traction-free turning edge does no work: σ is set with σ_nn = σ_nt = 0 in the edge's frame,
// and the boundary power takes the traction along that frame's normal (diagnostics.hpp). Two
// bodies with moving particles: the spinning disk (a curved rim; with the facets' own normals
// ∫|P| dt was already only 3e-13 E(0) there) and the cantilever with its particles moved by
// their own velocities, whose odd-even mode of the positions waves the free edges (with the
// facets' own normals its boundary work grew exponentially with that mode, to 1.4e-2 E(0) by
// step 800, and hid the energy the mode made from the guard). The clamp (v = 0) does no work
// either, so W stays at round-off.
TEST(OutwardEdge, FreeTurningEdgesDoNoWork) {
  const std::string cantilever = std::string(TSPH_SOURCE_DIR) + "/cases/stability/cantilever.toml";
  struct Case {
    std::string file;
    std::vector<std::string> ov;
    int steps;
  };
  for (const Case& c : {Case{DISK, {"particles.rings=5"}, 600},
                        Case{cantilever, {"time.advection=\"trapezoid\""}, 800}}) {
    const Scene scene = load_scene(c.file, c.ov);
    const InitialState init = build_initial_state(scene);
    Solver<2, double, EffectSet<tsph::effect::moving_particles | tsph::effect::jaumann>,
           Kokkos::DefaultExecutionSpace>
        solver(scene, init, scene_dt(scene, init));
    const auto [k0, e0] = solver.energy();
    double w = 0, w_abs = 0, p = solver.boundary_power(), t = solver.time();
    for (int n = 0; n < c.steps; ++n) {
      solver.step();
      const double q = solver.boundary_power();
      w += 0.5 * (solver.time() - t) * (p + q);
      w_abs += 0.5 * (solver.time() - t) * (std::abs(p) + std::abs(q));
      p = q;
      t = solver.time();
    }
    std::cout << "[ measured ] " << scene.title << ", " << c.steps << " steps: W / E(0) "
              << w / (k0 + e0) << ", ∫|P| dt / E(0) " << w_abs / (k0 + e0) << "\n";
    EXPECT_LT(w_abs, 1e-10 * (k0 + e0)) << scene.title;
  }
}

// A particle of an "outward" edge must lie on the boundary of the cells; on the disk every rim
// particle gets its two ring neighbours, the body on the left going from prev to next.
TEST(OutwardEdge, RimNeighboursAndInteriorParticlesRejected) {
  const Scene scene = load_scene(DISK, {"particles.rings=10"});
  Scene inner = scene;
  inner.boundaries[0].where.a[2] = 0.5;  // ring 5 of 10: interior
  try {
    build_initial_state(inner);
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("not on the boundary of the cells"), std::string::npos)
        << e.what();
  }
  const InitialState init = build_initial_state(scene);
  int on_edge = 0;
  for (std::size_t i = 0; i < init.size(); ++i) {
    if (init.edge_prev[i] < 0) continue;
    ++on_edge;
    const int p = init.edge_prev[i], q = init.edge_next[i];
    const double cross =
        (init.x[q] - init.x[p]) * (0 - init.y[p]) - (init.y[q] - init.y[p]) * (0 - init.x[p]);
    EXPECT_GT(cross, 0) << "particle " << i << ": the centre is not on the left of prev → next";
    EXPECT_NEAR(std::hypot(init.x[p], init.y[p]), 1.0, 1e-12);
    EXPECT_NEAR(std::hypot(init.x[q], init.y[q]), 1.0, 1e-12);
  }
  EXPECT_EQ(on_edge, int(disk_edge(scene, init).size()));
}

// One revolution with the scene's traction-free curved edge and step2_geometry = "midpoint",
/// The scene (overrides `ov`) for its one revolution, sampled every `every` steps, with the
/// conservation and stress parts of the specification checked.
DiskRun one_revolution(const std::vector<std::string>& ov, int every) {
  const Scene scene = load_scene(DISK, ov);
  const InitialState init = build_initial_state(scene);
  const long steps = long(std::lround(scene.time.end / scene_dt(scene, init)));
  DiskRun run = spin(ov, Edge::Scene, steps, every);
  if (!run.failure.empty()) return run;
  EXPECT_LT(run.max_l_drift, 1e-4);
  EXPECT_LT(run.max_e_drift, 1e-3);
  EXPECT_LT(run.max_stress, 2.5);
  EXPECT_NEAR(run.mean_centre, 1.0, 0.3);
  return run;
}

// rings 10 (κ = 1.8, C = 0.8): the conservation and stress parts of the specification.
// Measured: max |ΔL/L0| 4.7e-5, max |ΔE/E0| 8.9e-5 (≈ 2|ΔL/L0|: the moment of inertia holds to
// 7e-6), max |σ|/σ_ref 2.01, mean centre σ_rr/σ_ref 1.03 (before the triangulation's diagonal
// rule took nearly cocircular quads, which may flip the 6 quads of the disk that are cocircular
// only to round-off: 8.5e-5, 1.7e-4, 2.01, 1.03). The disorder part is not met by either
// advection alone (OneRevolutionFullSpecificationWithPositionRelaxation meets it with the
// position relaxation). Without "midpoint" the disk drifts outward by πΩΔt of its radius per
// revolution and |ΔE/E0| is 9.5e-4; with the old σ = 0 edge |ΔL/L0| was 4.1e-4.
//
// Both advections (scene.hpp time.advection): the scene's "trapezoid" and "field", which moves
// the particles with the velocity field step 2's gradients differentiate. The trapezoid's drift
// is the integral of the difference between the two velocities (the part
// of each particle's own velocity that the virtual particles do not carry;
// docs/results/stability/disk_rings.md): with "field" the non-affine disorder after one revolution
// is 8.3e-6 Δx against 2.0e-4 (24 times less); it still grows (3.3e-6 at a quarter revolution,
// 5.0e-6 at a half), so "no growth" is not met by it either.
TEST(SpinningDisk, OneRevolutionConservesAndStaysBounded) {
  double non_affine[2];
  for (const bool field : {false, true}) {
    std::vector<std::string> ov{"particles.rings=10"};  // the scene's midpoint geometry
    if (field) ov.push_back("time.advection=\"field\"");
    ASSERT_EQ(load_scene(DISK, ov).time.field_advection, field);
    const DiskRun run = one_revolution(ov, 400);
    ASSERT_TRUE(run.failure.empty()) << run.failure;
    EXPECT_LT(std::abs(run.samples.back().expansion), 1e-4);
    non_affine[field] = run.non_affine.back();
  }
  std::cout << "[ measured ] non-affine disorder after one revolution: trapezoid " << non_affine[0]
            << " Δx, field " << non_affine[1] << " Δx (" << non_affine[0] / non_affine[1]
            << " times less)\n";
  EXPECT_LT(non_affine[1], 0.1 * non_affine[0]);
}

// The disorder that grows without the position relaxation is a discretisation error: over the same
// time (1/16 revolution, the scene's C = 0.8) the non-affine displacement in metres falls under
// refinement faster than Δx, and it grows about linearly in time, not exponentially. Measured:
// rings 4: 7.25e-6 m, rings 8: 1.38e-6 m (order 2.39); the last sample over the one at a quarter
// of the run: 4.51 and 4.22 (4 is linear). Rings 5 / 10 / 20
// and the Courant and Mach dependence: `./tsph study disk-drift`,
// docs/results/stability/disk_drift.md.
TEST(SpinningDisk, NonAffineDriftShrinksUnderRefinement) {
  double drift_m[2], growth[2];
  for (int k = 0; k < 2; ++k) {
    const int rings = 4 << k;
    const std::vector<std::string> ov{"particles.rings=" + std::to_string(rings),
                                      "time.end_s=0.039269908169872414"};  // 1/16 revolution
    const Scene scene = load_scene(DISK, ov);
    const InitialState init = build_initial_state(scene);
    const long steps = long(std::lround(scene.time.end / scene_dt(scene, init)));
    const DiskRun run = spin(ov, Edge::Scene, steps, int(steps / 16));
    ASSERT_TRUE(run.failure.empty()) << run.failure;
    const std::size_t n = run.non_affine.size();
    drift_m[k] = run.non_affine.back() * scene.spacing();
    growth[k] = run.non_affine.back() / run.non_affine[(n - 1) / 4];
  }
  std::cout << "[ measured ] non-affine drift at 1/16 revolution: rings 4 " << drift_m[0]
            << " m, rings 8 " << drift_m[1] << " m (order " << std::log2(drift_m[0] / drift_m[1])
            << "); last / quarter-run sample " << growth[0] << ", " << growth[1] << "\n";
  EXPECT_GT(drift_m[0] / drift_m[1], 3.0);  // order > 1.58 in metres: falls faster than Δx
  for (double g : growth) {
    EXPECT_GT(g, 3.0);  // it does grow (the "no growth" criterion is not met) ...
    EXPECT_LT(g, 6.0);  // ... about linearly in time, not exponentially
  }
}

/// The largest of `values` over the samples [n·from, n·to] (n = the last sample's index).
double largest(const std::vector<double>& values, double from, double to) {
  const double n = double(values.size() - 1);
  double m = 0;
  for (std::size_t k = 0; k < values.size(); ++k)
    if (k >= from * n && k <= to * n) m = std::max(m, values[k]);
  return m;
}

// The full specification over one revolution, at rings 10: L to 1e-4, E to 1e-3, σ within
// 2.5 σ_steady (one_revolution), and no growth of particle disorder. Disorder is the arrangement's
// irregularity, in two measures: the non-affine displacement (non_affine_disorder, D²_min over each
// particle's cell neighbours: rigid motion and smooth deformation count 0) and what is left of
// the positions after the best rigid motion and uniform scale (DiskSample::shape_disorder, which
// also holds the breathing's non-uniform part, so it oscillates). "No growth": the largest value
// over the last quarter revolution is not above the largest over the second quarter (10 % for the
// sampling of an oscillating quantity). The disorder once measured as the distance from the best
// rigid rotation about the centre (DiskSample::disorder) is not one of them: nearly all of it is a
// translation of the whole disk, its centre of mass moving by 2.8e-3 Δx in a revolution (the
// discrete internal forces do not sum exactly to zero: an error of linear momentum, which the
// specification does not bound; printed here).
//
// With the scene as it is (time.advection = "trapezoid", no relaxation) both measures grow, the
// non-affine one from 4.1e-5 to 2.0e-4 Δx (OneRevolutionConservesAndStaysBounded); with
// time.advection = "field" alone from 3.3e-6 to 8.3e-6 (last quarter / second quarter 1.67, and
// 1.63 for the shape). Adding time.position_relaxation = 0.01 (engine/tsph/position_relaxation.hpp)
// meets it. Measured (sampled every 200 steps): non-affine 1.45e-7 Δx at a quarter revolution,
// 1.15e-7 at the end (ratio 0.87), shape 1.3e-6 → 1.5e-6 (ratio 0.95); |ΔL/L0| 4.7e-5, |ΔE/E0|
// 9.2e-5, max σ/σ_steady 2.01, as without it.
TEST(SpinningDisk, OneRevolutionFullSpecificationWithPositionRelaxation) {
  const DiskRun run = one_revolution(
      {"particles.rings=10", "time.advection=\"field\"", "time.position_relaxation=0.01"}, 200);
  ASSERT_TRUE(run.failure.empty()) << run.failure;
  std::vector<double> shape;
  for (const auto& d : run.samples) shape.push_back(d.shape_disorder);
  const double na_early = largest(run.non_affine, 0.25, 0.5), na_late = largest(run.non_affine, 0.75, 1);
  const double sh_early = largest(shape, 0.25, 0.5), sh_late = largest(shape, 0.75, 1);
  std::cout << "[ measured ] with time.position_relaxation = 0.01: non-affine disorder, largest over "
               "the second quarter "
            << na_early << " Δx, over the last " << na_late << " (ratio " << na_late / na_early
            << "); shape disorder " << sh_early << " → " << sh_late << " (ratio "
            << sh_late / sh_early << "); centre of mass moved by "
            << run.samples.back().centre_drift << " Δx\n";
  EXPECT_LT(na_late, 1.1 * na_early);
  EXPECT_LT(sh_late, 1.1 * sh_early);
}

}  // namespace
