// Formulas in scene files (tsph/formula.hpp, docs/scenes.md "Formulas"):
//   the Formula itself: values, copies that own their variables, equality by text;
//   a standing wave sin(ax) cos(by) written as one product formula runs, on fixed particles
//   (where the scheme is linear), to the sum of the two single-sine scenes it equals,
//   ½ sin(ax + by) + ½ sin(ax − by), to round-off;
//   a boundary value written as a formula runs bit for bit as the built-in form it spells;
//   a boundary formula that turns non-finite during a run ends it "failed", naming the key.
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

TEST(Formula, EvaluatesItsVariables) {
  const tsph::Formula f("2*x + 3*y^2 - sin(pi*x) + e", {"x", "y"}, {"f.toml", 3, "k", "shown"});
  EXPECT_DOUBLE_EQ(f(0.25, 2.0, 99.0), 0.5 + 12.0 - std::sin(M_PI * 0.25) + M_E);
  const tsph::Formula step("(t >= 1) * (t < 2) * 5", {"t"}, {});
  EXPECT_EQ(step(0, 0, 0.5), 0.0);
  EXPECT_EQ(step(0, 0, 1.0), 5.0);
  EXPECT_EQ(step(0, 0, 2.0), 0.0);
}

TEST(Formula, CopiesOwnTheirVariables) {
  const tsph::Formula a("x*x", {"x"}, {});
  tsph::Formula b = a;  // compiled again: b's variable is b's own
  EXPECT_EQ(b(3, 0, 0), 9.0);
  EXPECT_EQ(a(2, 0, 0), 4.0);
  EXPECT_EQ(b(5, 0, 0), 25.0);
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(a == tsph::Formula("x^2", {"x"}, {}));  // equal values, other text
  tsph::Formula c;
  c = a;
  EXPECT_EQ(c(7, 0, 0), 49.0);
}

TEST(Formula, ErrorsSayWhereAndWhat) {
  try {
    tsph::Formula("sin(x", {"x"}, {});
    FAIL() << "an unclosed parenthesis compiled";
  } catch (const tsph::FormulaError& e) {
    EXPECT_NE(std::string(e.what()).find("Missing parenthesis"), std::string::npos) << e.what();
  }
  try {
    tsph::Formula("3*q", {"x"}, {});
    FAIL() << "an unknown name compiled";
  } catch (const tsph::FormulaError& e) {
    EXPECT_EQ(e.token, "q");
    EXPECT_EQ(e.position, 2);
  }
  const tsph::Formula root("sqrt(t - 1)", {"t"},
                           {"plate.toml", 12, "boundary[1].stress_xx.formula", "sqrt(t - 1)"});
  try {
    (void)root(0, 0, 0.5);
    FAIL() << "a nan was returned";
  } catch (const tsph::SceneError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("plate.toml:12: 'boundary[1].stress_xx.formula'"), std::string::npos) << m;
    EXPECT_NE(m.find("is nan at t = 0.5"), std::string::npos) << m;
  }
}

std::string plate(const std::string& initial, const std::string& load) {
  return R"(
[material]
model = "plane-strain"
youngs_modulus_Pa = 80e6
poisson_ratio = 0.3
density_kg_m3 = 2000
[particles]
shape = "rectangle"
origin_m = [0.0, 0.0]
size_m = [1.0, 0.5]
count = [21, 11]
jitter = 0.1
seed = 3
[kernel]
support_ratio = 1.8
[time]
courant = 0.5
end_s = 1e-3
[initial]
)" + initial +
         R"(
[[boundary]]
name = "left"
where = { x_m = 0.0 }
velocity_x = 0.0
velocity_y = 0.0
[[boundary]]
name = "right"
where = { x_m = 1.0 }
traction_normal = [1, 0]
stress_xx = )" +
         load + R"(
stress_xy = 0.0
[[boundary]]
name = "bottom"
where = { y_m = 0.0 }
traction_normal = [0, -1]
stress_yy = 0.0
stress_xy = 0.0
[[boundary]]
name = "top"
where = { y_m = 0.5 }
traction_normal = [0, 1]
stress_yy = 0.0
stress_xy = 0.0
)";
}

using FixedSolver =
    tsph::Solver<2, double, tsph::EffectSet<tsph::effect::none>, Kokkos::DefaultExecutionSpace>;

/// Every real-particle field after `steps` steps: vx, vy, then the stresses.
std::vector<std::vector<double>> run_fields(const std::string& text, int steps, double dt = 0) {
  const auto scene = tsph::parse_scene(text, "formula.toml");
  const auto init = tsph::build_initial_state(scene);
  FixedSolver solver(scene, init, dt > 0 ? dt : tsph::scene_dt(scene, init));
  for (int n = 0; n < steps; ++n) solver.step();
  const auto h = solver.real().to_host();
  std::vector<std::vector<double>> f;
  for (int d = 0; d < 2; ++d) f.emplace_back(h.velocity(d).data(), h.velocity(d).data() + h.size());
  for (int c = 0; c < 3; ++c) f.emplace_back(h.stress(c).data(), h.stress(c).data() + h.size());
  return f;
}

constexpr double A = 2 * M_PI, B = 3 * M_PI;  // sin(2πx) cos(3πy): a standing wave of the plate

TEST(Formula, StandingWaveProductIsTheSumOfItsSines) {
  const int steps = 60;
  const auto scene = tsph::parse_scene(plate("", "0.0"), "formula.toml");
  const double dt = tsph::scene_dt(scene, tsph::build_initial_state(scene));
  const auto product = run_fields(
      plate("velocity_y = { formula = \"1e-3 * sin(2*pi*x) * cos(3*pi*y)\" }", "0.0"), steps, dt);
  char sum_wave[256], difference_wave[256];
  std::snprintf(sum_wave, sizeof sum_wave,
                "velocity_y = { sine = 5e-4, wavenumber_rad_m = [%.17g, %.17g] }", A, B);
  std::snprintf(difference_wave, sizeof difference_wave,
                "velocity_y = { sine = 5e-4, wavenumber_rad_m = [%.17g, %.17g] }", A, -B);
  const auto plus = run_fields(plate(sum_wave, "0.0"), steps, dt);
  const auto minus = run_fields(plate(difference_wave, "0.0"), steps, dt);
  const char* names[] = {"velocity_x", "velocity_y", "stress_xx", "stress_yy", "stress_xy"};
  for (std::size_t f = 0; f < product.size(); ++f) {
    double scale = 0, worst = 0;
    for (std::size_t i = 0; i < product[f].size(); ++i) {
      scale = std::max(scale, std::abs(product[f][i]));
      worst = std::max(worst, std::abs(product[f][i] - (plus[f][i] + minus[f][i])));
    }
    std::printf("[ measured ] %s: |product - (sum of sines)| = %.2e of %.3e\n", names[f], worst,
                scale);
    EXPECT_GT(scale, 0) << names[f] << ": the wave did not reach it";
    EXPECT_LT(worst, 1e-12 * scale) << names[f];
  }
}

TEST(Formula, BoundaryFormulaRunsAsTheFormItSpells) {
  const int steps = 40;
  const auto built_in = run_fields(plate("", "{ step = -1e5, from_s = 0.0, to_s = 2e-4 }"), steps);
  const auto formula = run_fields(plate("", "{ formula = \"-1e5 * (t < 2e-4)\" }"), steps);
  for (std::size_t f = 0; f < built_in.size(); ++f)
    EXPECT_EQ(built_in[f], formula[f]) << "field " << f;
}

TEST(Formula, NonFiniteBoundaryValueEndsTheRunNamingTheKey) {
  auto scene =
      tsph::parse_scene(plate("", "{ formula = \"-1e5 * sqrt(1e-4 - t)\" }"), "formula.toml");
  tsph::RunOptions opt;
  opt.write_files = false;
  const auto sum = tsph::run_scene(scene, opt);
  EXPECT_EQ(sum.status, "failed");
  EXPECT_NE(sum.message.find("formula.toml:30: 'boundary[1].stress_xx.formula'"), std::string::npos)
      << sum.message;
  EXPECT_NE(sum.message.find("is nan at t = "), std::string::npos) << sum.message;
}

}  // namespace
