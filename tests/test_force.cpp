// Force loads, force_n_per_m = [F_x, F_y] (scene.hpp TurningFrame): the force per metre of
// thickness spread over the group's length L along the boundary, i.e. the traction t = F/L held
// as σ·n = t in each particle's turning frame (boundary/turning_edges.hpp).
//   On a straight edge that is not along an axis (a rotated strip of fixed particles, the edge
//   clamped at its ends), a force equals the σ_nn = F·n/H, σ_nt = F·t/H that a user would write
//   by hand with H the edge's length: L is the edge's length, and the force is resolved on the
//   particles' own normals.
//   On a hole's rim (a closed loop) L is the length of the polygon through the rim particles,
//   within 1 % of the circle's 2πa; and a point, which has no length, is refused.
// The device loop against the serial reference is checked in test_solver.cpp (ReferenceVsParallel
// *Force*), corners of an edge included.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/solver.hpp"

namespace {

constexpr double PI = 3.14159265358979323846;
constexpr double ANGLE = 30 * PI / 180;  // the strip's rotation
constexpr double LENGTH = 0.4, HEIGHT = 0.1;

std::string number(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

/// A point of the strip's own frame (along, across), rotated by ANGLE, as a TOML pair.
std::string corner(double a, double b) {
  const double c = std::cos(ANGLE), s = std::sin(ANGLE);
  return "[" + number(c * a - s * b) + ", " + number(s * a + c * b) + "]";
}

/// The rotated strip, clamped on edges 0, 2 and 3, its end (edge 1, from corner 1 to corner 2)
/// loaded by `load` (the keys of one boundary group).
tsph::Scene strip(const std::string& load) {
  std::string text = R"(
[material]
model = "plane-strain"
youngs_modulus_Pa = 2e6
poisson_ratio = 0.3
density_kg_m3 = 1000
[particles]
shape = "polygon"
outline_m = [)" + corner(0, 0) +
                     ", " + corner(LENGTH, 0) + ", " + corner(LENGTH, HEIGHT) + ", " +
                     corner(0, HEIGHT) + R"(]
spacing_m = 0.02
jitter = 0.2
[kernel]
support_ratio = 1.8
[time]
courant = 0.5
end_s = 1.0
)";
  for (int k : {0, 2, 3})
    text += "[[boundary]]\nname = \"clamp" + std::to_string(k) +
            "\"\nwhere = { outline_edge = " + std::to_string(k) +
            " }\nvelocity_x = 0.0\nvelocity_y = 0.0\n";
  text += "[[boundary]]\nname = \"end\"\nwhere = { outline_edge = 1 }\n" + load;
  return tsph::parse_scene(text, "strip.toml");
}

template <class Exec>
using FixedSolver = tsph::Solver<2, double, tsph::EffectSet<tsph::effect::none>, Exec>;

/// Every real particle's stresses and velocities after `steps` steps.
std::vector<std::vector<double>> fields_after(const tsph::Scene& scene, int steps) {
  const auto init = tsph::build_initial_state(scene);
  FixedSolver<Kokkos::DefaultExecutionSpace> solver(scene, init, tsph::scene_dt(scene, init));
  for (int n = 0; n < steps; ++n) solver.step();
  const auto h = solver.real().to_host();
  std::vector<std::vector<double>> f(5, std::vector<double>(h.size()));
  for (std::size_t i = 0; i < h.size(); ++i) {
    for (int k = 0; k < 3; ++k) f[std::size_t(k)][i] = h.stress(k)(i);
    for (int d = 0; d < 2; ++d) f[std::size_t(3 + d)][i] = h.velocity(d)(i);
  }
  return f;
}

TEST(Force, EqualsTheStressItSpreadsToOnAnInclinedEdge) {
  // F in the end's (n, t) frame: a pull of 300 N/m and a shear of −120 N/m, the pull ramped.
  const double fn = 300, ft = -120;
  const double nx = std::cos(ANGLE), ny = std::sin(ANGLE);  // edge 1's outward normal
  const double fx = fn * nx - ft * ny, fy = fn * ny + ft * nx;
  const auto ramp = [](double f) {
    return "{ table = [[0.0, 0.0], [2e-3, " + number(f) + "], [1.0, " + number(f) + "]] }";
  };
  const auto by_force = strip("force_n_per_m = [" + ramp(fx) + ", " + ramp(fy) + "]\n");
  const auto by_stress = strip("traction_normal = \"outward\"\nstress_nn = " + ramp(fn / HEIGHT) +
                               "\nstress_nt = " + ramp(ft / HEIGHT) + "\n");
  const auto init = tsph::build_initial_state(by_force);
  double per_length = 0;
  for (const auto& c : init.combinations)
    if (c.turning.force) per_length = c.turning.per_length;
  EXPECT_NEAR(1 / per_length, HEIGHT, 1e-14) << "L is the loaded edge's length";
  const auto a = fields_after(by_force, 80), b = fields_after(by_stress, 80);
  double scale = 0, diff = 0;
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < a[k].size(); ++i) {
      scale = std::max(scale, std::abs(b[k][i]));
      diff = std::max(diff, std::abs(a[k][i] - b[k][i]));
    }
  double vscale = 0, vdiff = 0;
  for (std::size_t k = 3; k < 5; ++k)
    for (std::size_t i = 0; i < a[k].size(); ++i) {
      vscale = std::max(vscale, std::abs(b[k][i]));
      vdiff = std::max(vdiff, std::abs(a[k][i] - b[k][i]));
    }
  std::cout << "[ measured ] force on an edge at 30°, 80 fixed steps: stresses agree to " << diff
            << " Pa of " << scale << " Pa, velocities to " << vdiff << " of " << vscale << " m/s\n";
  EXPECT_GT(scale, 0.5 * fn / HEIGHT);
  EXPECT_LT(diff, 1e-12 * scale);
  EXPECT_LT(vdiff, 1e-12 * vscale);
}

/// A plate with a hole, clamped on its four sides, the group "pin" (at `where`) loaded.
tsph::Scene plate_with_hole(const std::string& where) {
  std::string clamps;
  for (const char* side : {"x_m = 0.0", "x_m = 0.2", "y_m = 0.0", "y_m = 0.2"})
    clamps += std::string("[[boundary]]\nname = \"") + side + "\"\nwhere = { " + side +
              " }\nvelocity_x = 0.0\nvelocity_y = 0.0\n";
  return tsph::parse_scene(R"(
[material]
model = "plane-stress"
youngs_modulus_Pa = 70e9
poisson_ratio = 0.33
density_kg_m3 = 2700
[particles]
shape = "polygon"
outline_m = [[0.0, 0.0], [0.2, 0.0], [0.2, 0.2], [0.0, 0.2]]
holes = [{ circle_m = [0.1, 0.1, 0.03] }]
spacing_m = 0.005
[kernel]
support_ratio = 1.8
[time]
courant = 0.5
end_s = 1e-4
)" + clamps + R"([[boundary]]
name = "pin"
where = )" + where + R"(
force_n_per_m = [1e4, 0.0]
)",
                           "hole.toml");
}

TEST(Force, OnAHoleIsSpreadOverItsRim) {
  const auto scene = plate_with_hole("{ hole = 0 }");
  const auto init = tsph::build_initial_state(scene);
  double per_length = 0, polygon = 0;
  int rim = 0;
  for (std::size_t i = 0; i < init.size(); ++i) {
    const int c = init.combination[i];
    if (c < 0 || !init.combinations[std::size_t(c)].turning.force) continue;
    per_length = init.combinations[std::size_t(c)].turning.per_length;
    const auto j = std::size_t(init.edge_next[i]);
    polygon += std::hypot(init.x[j] - init.x[i], init.y[j] - init.y[i]);
    ++rim;
  }
  const double circle = 2 * PI * 0.03;
  std::cout << "[ measured ] force on a hole of " << rim << " rim particles: L = " << 1 / per_length
            << " m, the rim polygon " << polygon << " m, 2πa = " << circle << " m\n";
  EXPECT_GT(rim, 30);
  EXPECT_NEAR(1 / per_length, polygon, 1e-14);
  EXPECT_NEAR(1 / per_length, circle, 1e-2 * circle);
}

TEST(Force, AtAPointIsRefused) {
  try {
    (void)tsph::build_initial_state(plate_with_hole("{ point_m = [0.13, 0.1] }"));
    FAIL() << "a force at a point was accepted";
  } catch (const tsph::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("force_n_per_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a force needs an edge"), std::string::npos) << e.what();
  }
}

}  // namespace
