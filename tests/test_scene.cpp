// Scene files (engine/src/scene/): valid scenes parse into the expected struct; every
// error class gives a SceneError naming the file, the line and the dotted key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tsph/scene.hpp"
#include "tsph/triangulation.hpp"

namespace {

using namespace tsph;
namespace fs = std::filesystem;

// Every key of a 1D scene, none left at its default.
const std::string BAR_1D = R"(title = "test bar"
effects = ["moving-particles"]
allow_unstable = true

[material]
model = "bar"
youngs_modulus_Pa = 80e6
poisson_ratio = 0.7  # ignored by "bar", so no range check
density_kg_m3 = 2000

[particles]
shape = "line"
origin_m = [-0.5]
size_m = [2.0]
count = [41]
jitter = 0.1
seed = 7
grading = 0.3

[kernel]
support_ratio = 1.2
fi = "paper"
correction = false

[time]
courant = 0.9
end_s = 0.02

[initial]
velocity_x = { sine = 0.1, wavenumber_rad_m = [3.0], phase_rad = 0.5 }
stress_xx = { linear = [1.0, 2.0] }

[[boundary]]
name = "left"
where = { x_m = -0.5, tol_m = 1e-3 }
velocity_x = { step = 10.0, from_s = 0.0, to_s = 2.5e-3 }

[[boundary]]
name = "right"
where = { box_m = [1.4, 1.5] }
velocity_x = 0
stress_xx = { table = [[0.0, 0.0], [1e-3, -4e6]] }

[[probe]]
name = "end"
at_m = [1.5]

[[probe]]
name = "mid"
at_m = [0.5]

[virtual]
max_edge_m = 0.5
min_area_ratio = 1e-2
max_aspect = 20

[output]
probe_every = 2
energy_every = 0
snapshot_every = 10
progress = false

[reference]
kind = "shock-bar"
velocity_m_s = -10
duration_s = 2.5e-3
probe = "end"
)";

const std::string PLATE_2D = R"(title = "plate"
effects = ["moving-particles", "jaumann"]

[material]
model = "plane-strain"
youngs_modulus_Pa = 210e9
poisson_ratio = 0.3
density_kg_m3 = 8000

[particles]
shape = "rectangle"
origin_m = [0.0, -2.0]
size_m = [10.0, 2.0]
count = [101, 21]

[kernel]
support_ratio = 1.4

[time]
dt_s = 1e-6
end_s = 1e-3

[initial]
velocity_y = { sine = 1.0, wavenumber_rad_m = [0.5, 0.25] }
stress_xy = { linear = [1.0, 2.0, 3.0] }
stress_yy = -1.5

[[boundary]]
name = "top"
where = { y_m = 0.0 }
stress_yy = { sine = 5e8, frequency_hz = 100.0, phase_rad = 0.1, offset = 2.0 }
stress_xy = 0
traction_normal = [0, 1]

[[boundary]]
name = "side"
where = { segment_m = [0.0, -2.0, 0.0, 0.0], tol_m = 0.01 }
velocity_x = 0

[[boundary]]
name = "corner"
where = { box_m = [9.0, -2.0, 10.0, -1.0] }
velocity_y = 0.0

[[probe]]
name = "tip"
at_m = [5.0, 0.0]

[virtual]
barriers_m = [[0.0, 0.0, 5.0, 0.0]]
)";

// Only the required keys.
const std::string MINIMAL_1D = R"([material]
model = "bar"
youngs_modulus_Pa = 50
density_kg_m3 = 25

[particles]
shape = "line"
size_m = [1.0]
count = [11]

[kernel]
support_ratio = 1.2

[time]
dt_s = 1e-3
end_s = 0.1
)";

const std::string NAME = "scenes/test.toml";

/// `text` with the first `from` replaced by `to` (a test failure when `from` is absent).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "'" << from << "' is not in the scene text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

/// 1-based line of the first line of `text` containing `marker` (0 when none).
int line_of(const std::string& text, const std::string& marker) {
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n)
    if (line.find(marker) != std::string::npos) return n;
  ADD_FAILURE() << "'" << marker << "' is not in the scene text";
  return 0;
}

/// Parses `text` expecting a SceneError at the line holding `marker`, for the dotted `key`,
/// whose message also contains `expected` when given.
void expect_error(const std::string& text, const std::string& key, const std::string& marker,
                  const std::string& expected = "",
                  const std::vector<std::string>& overrides = {}) {
  SCOPED_TRACE("key " + key + ", line '" + marker + "'");
  const int line = line_of(text, marker);
  try {
    parse_scene(text, NAME, overrides);
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(NAME + ":" + std::to_string(line) + ": '" + key + "': ", 0), 0u) << msg;
    EXPECT_EQ(e.file, NAME);
    EXPECT_EQ(e.line, line);
    EXPECT_EQ(e.key, key);
    if (!expected.empty()) {
      EXPECT_NE(msg.find(expected), std::string::npos) << msg;
    }
  }
}

/// Applying `overrides` to MINIMAL_1D fails with a SceneError for file "--set" and `key`.
void expect_override_error(const std::vector<std::string>& overrides, const std::string& key,
                           const std::string& expected = "") {
  SCOPED_TRACE("override " + overrides.back());
  try {
    parse_scene(MINIMAL_1D, NAME, overrides);
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file, "--set");
    EXPECT_EQ(e.key, key);
    const std::string where = key.empty() ? "--set: " : "--set: '" + key + "': ";
    EXPECT_EQ(msg.rfind(where, 0), 0u) << msg;
    if (!expected.empty()) {
      EXPECT_NE(msg.find(expected), std::string::npos) << msg;
    }
  }
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---- Valid scenes ------------------------------------------------------------------------------

TEST(Scene, Full1D) {
  const Scene s = parse_scene(BAR_1D, NAME);
  EXPECT_EQ(s.file, NAME);
  EXPECT_EQ(s.title, "test bar");
  EXPECT_TRUE(s.effects.moving_particles);
  EXPECT_FALSE(s.effects.jaumann);
  EXPECT_TRUE(s.allow_unstable);

  EXPECT_EQ(s.material.model, MaterialModel::Bar1D);
  EXPECT_EQ(s.material.youngs_modulus, 80e6);
  EXPECT_EQ(s.material.poisson_ratio, 0.7);
  EXPECT_EQ(s.material.density, 2000);
  EXPECT_DOUBLE_EQ(s.material.wave_speed(), 200);

  EXPECT_EQ(s.particles.shape, ParticleShape::Line);
  EXPECT_EQ(s.dim(), 1);
  EXPECT_EQ(s.particles.origin, (std::array<double, 2>{-0.5, 0}));
  EXPECT_EQ(s.particles.size, (std::array<double, 2>{2.0, 0}));
  EXPECT_EQ(s.particles.count, (std::array<int, 2>{41, 1}));
  EXPECT_EQ(s.particles.jitter, 0.1);
  EXPECT_EQ(s.particles.seed, 7u);
  EXPECT_EQ(s.particles.grading, 0.3);
  EXPECT_DOUBLE_EQ(s.spacing(), 0.05);

  EXPECT_EQ(s.kernel.support_ratio, 1.2);
  EXPECT_EQ(s.kernel.fi, FiChoice::Paper);
  EXPECT_FALSE(s.kernel.correction);
  EXPECT_EQ(s.time.courant, 0.9);
  EXPECT_EQ(s.time.dt, 0);
  EXPECT_EQ(s.time.end, 0.02);

  const SpaceFunction& v0 = s.initial[int(Component::VelocityX)];
  EXPECT_EQ(v0.kind, SpaceFunction::Kind::Sine);
  EXPECT_EQ(v0.value, 0.1);
  EXPECT_EQ(v0.vector, (std::array<double, 2>{3.0, 0}));
  EXPECT_EQ(v0.phase, 0.5);
  const SpaceFunction& s0 = s.initial[int(Component::StressXX)];
  EXPECT_EQ(s0.kind, SpaceFunction::Kind::Linear);
  EXPECT_EQ(s0.value, 1.0);
  EXPECT_EQ(s0.vector, (std::array<double, 2>{2.0, 0}));
  EXPECT_EQ(s.initial[int(Component::VelocityY)].kind, SpaceFunction::Kind::Constant);
  EXPECT_EQ(s.initial[int(Component::VelocityY)].value, 0);

  ASSERT_EQ(s.boundaries.size(), 2u);
  const BoundaryGroup& left = s.boundaries[0];
  EXPECT_EQ(left.name, "left");
  EXPECT_EQ(left.where.kind, Selector::Kind::LineX);
  EXPECT_EQ(left.where.a[0], -0.5);
  EXPECT_EQ(left.where.tol, 1e-3);
  ASSERT_EQ(left.prescribed.size(), 1u);
  EXPECT_EQ(left.prescribed[0].first, Component::VelocityX);
  EXPECT_EQ(left.prescribed[0].second.kind, TimeFunction::Kind::Step);
  EXPECT_EQ(left.prescribed[0].second.value, 10.0);
  EXPECT_EQ(left.prescribed[0].second.to, 2.5e-3);
  EXPECT_FALSE(left.traction);
  const BoundaryGroup& right = s.boundaries[1];
  EXPECT_EQ(right.where.kind, Selector::Kind::Box);
  EXPECT_EQ(right.where.a, (std::array<double, 4>{1.4, 0, 1.5, 0}));  // 1D box: y range 0
  EXPECT_LT(right.where.tol, 0);                                      // default tolerance
  ASSERT_EQ(right.prescribed.size(), 2u);
  EXPECT_EQ(right.prescribed[0].first, Component::VelocityX);
  EXPECT_EQ(right.prescribed[1].first, Component::StressXX);
  EXPECT_EQ(right.prescribed[1].second.kind, TimeFunction::Kind::Table);

  ASSERT_EQ(s.probes.size(), 2u);
  EXPECT_EQ(s.probes[0].name, "end");
  EXPECT_EQ(s.probes[0].at, (std::array<double, 2>{1.5, 0}));
  EXPECT_EQ(s.probes[1].name, "mid");

  EXPECT_EQ(s.virtuals.max_edge, 0.5);
  EXPECT_TRUE(s.virtuals.barriers.empty());
  EXPECT_EQ(s.virtuals.min_area_ratio, 1e-2);
  EXPECT_EQ(s.virtuals.max_aspect, 20);

  EXPECT_EQ(s.output.probe_every, 2);
  EXPECT_EQ(s.output.energy_every, 0);
  EXPECT_EQ(s.output.snapshot_every, 10);
  EXPECT_FALSE(s.output.progress);

  EXPECT_EQ(s.reference.kind, AnalyticReference::Kind::ShockBar);
  EXPECT_EQ(s.reference.velocity, -10);
  EXPECT_EQ(s.reference.duration, 2.5e-3);
  EXPECT_EQ(s.reference.probe, "end");
}

TEST(Scene, Full2D) {
  const Scene s = parse_scene(PLATE_2D, NAME);
  EXPECT_TRUE(s.effects.moving_particles);
  EXPECT_TRUE(s.effects.jaumann);
  EXPECT_FALSE(s.allow_unstable);
  EXPECT_EQ(s.material.model, MaterialModel::PlaneStrain);
  EXPECT_EQ(s.material.poisson_ratio, 0.3);
  EXPECT_NEAR(s.material.wave_speed(), 5944.45, 0.01);  // docs/method.md §9, mode-I crack
  EXPECT_EQ(s.dim(), 2);
  EXPECT_EQ(s.particles.origin, (std::array<double, 2>{0.0, -2.0}));
  EXPECT_EQ(s.particles.size, (std::array<double, 2>{10.0, 2.0}));
  EXPECT_EQ(s.particles.count, (std::array<int, 2>{101, 21}));
  EXPECT_DOUBLE_EQ(s.spacing(), 0.1);
  EXPECT_EQ(s.kernel.support_ratio, 1.4);
  EXPECT_EQ(s.time.courant, 0);
  EXPECT_EQ(s.time.dt, 1e-6);

  const SpaceFunction& vy = s.initial[int(Component::VelocityY)];
  EXPECT_EQ(vy.kind, SpaceFunction::Kind::Sine);
  EXPECT_EQ(vy.vector, (std::array<double, 2>{0.5, 0.25}));
  const SpaceFunction& sxy = s.initial[int(Component::StressXY)];
  EXPECT_EQ(sxy.kind, SpaceFunction::Kind::Linear);
  EXPECT_EQ(sxy.vector, (std::array<double, 2>{2.0, 3.0}));
  EXPECT_EQ(s.initial[int(Component::StressYY)].value, -1.5);

  ASSERT_EQ(s.boundaries.size(), 3u);
  const BoundaryGroup& top = s.boundaries[0];
  EXPECT_EQ(top.where.kind, Selector::Kind::LineY);
  EXPECT_EQ(top.where.a[0], 0.0);
  ASSERT_EQ(top.prescribed.size(), 2u);
  EXPECT_EQ(top.prescribed[0].first, Component::StressYY);  // component order, not file order
  EXPECT_EQ(top.prescribed[1].first, Component::StressXY);
  EXPECT_TRUE(top.traction);
  EXPECT_EQ(top.normal, (std::array<double, 2>{0, 1}));
  EXPECT_EQ(s.boundaries[1].where.kind, Selector::Kind::Segment);
  EXPECT_EQ(s.boundaries[1].where.a, (std::array<double, 4>{0.0, -2.0, 0.0, 0.0}));
  EXPECT_EQ(s.boundaries[1].where.tol, 0.01);
  EXPECT_EQ(s.boundaries[2].where.kind, Selector::Kind::Box);
  EXPECT_EQ(s.boundaries[2].where.a, (std::array<double, 4>{9.0, -2.0, 10.0, -1.0}));
  EXPECT_EQ(s.boundaries[2].prescribed[0].first, Component::VelocityY);

  ASSERT_EQ(s.probes.size(), 1u);
  EXPECT_EQ(s.probes[0].at, (std::array<double, 2>{5.0, 0.0}));
  ASSERT_EQ(s.virtuals.barriers.size(), 1u);
  EXPECT_EQ(s.virtuals.barriers[0], (std::array<double, 4>{0.0, 0.0, 5.0, 0.0}));
  EXPECT_EQ(s.reference.kind, AnalyticReference::Kind::None);
}

TEST(Scene, Defaults) {
  const Scene s = parse_scene(MINIMAL_1D, NAME);
  EXPECT_EQ(s.title, "");
  EXPECT_FALSE(s.effects.moving_particles);
  EXPECT_FALSE(s.effects.jaumann);
  EXPECT_FALSE(s.allow_unstable);
  EXPECT_EQ(s.material.poisson_ratio, 0);
  EXPECT_EQ(s.particles.origin, (std::array<double, 2>{0, 0}));
  EXPECT_EQ(s.particles.count, (std::array<int, 2>{11, 1}));
  EXPECT_EQ(s.particles.jitter, 0);
  EXPECT_EQ(s.particles.seed, 1u);
  EXPECT_EQ(s.particles.grading, 0);
  EXPECT_EQ(s.kernel.fi, FiChoice::LinearExact);
  EXPECT_TRUE(s.kernel.correction);
  for (const SpaceFunction& f : s.initial) {
    EXPECT_EQ(f.kind, SpaceFunction::Kind::Constant);
    EXPECT_EQ(f.value, 0);
  }
  EXPECT_TRUE(s.boundaries.empty());
  EXPECT_TRUE(s.probes.empty());
  EXPECT_TRUE(std::isinf(s.virtuals.max_edge));
  EXPECT_EQ(s.virtuals.min_area_ratio, 1e-3);
  EXPECT_EQ(s.virtuals.max_aspect, 10);
  EXPECT_EQ(s.output.probe_every, 1);
  EXPECT_EQ(s.output.energy_every, 1);
  EXPECT_EQ(s.output.snapshot_every, -1);  // not given: about 100 frames (snapshots_every)
  EXPECT_TRUE(s.output.progress);
  EXPECT_TRUE(s.output.virtual_snapshots);
  EXPECT_EQ(s.reference.kind, AnalyticReference::Kind::None);
}

/// The time function of velocity_x in a group appended to MINIMAL_1D.
TimeFunction time_function(const std::string& value) {
  const Scene s = parse_scene(
      MINIMAL_1D + "[[boundary]]\nname = \"g\"\nwhere = { x_m = 0 }\nvelocity_x = " + value + "\n",
      NAME);
  return s.boundaries.at(0).prescribed.at(0).second;
}

TEST(Scene, TimeFunctions) {
  const TimeFunction constant = time_function("-3");  // an integer is a number too
  EXPECT_EQ(constant.kind, TimeFunction::Kind::Constant);
  EXPECT_EQ(constant.value, -3);

  const TimeFunction open_step = time_function("{ step = 2.0 }");
  EXPECT_EQ(open_step.kind, TimeFunction::Kind::Step);
  EXPECT_EQ(open_step.from, 0);
  EXPECT_TRUE(std::isinf(open_step.to));
  EXPECT_EQ(open_step(1e9), 2.0);

  const TimeFunction step = time_function("{ step = 2.0, from_s = 1e-3, to_s = 2e-3 }");
  EXPECT_EQ(step.from, 1e-3);
  EXPECT_EQ(step.to, 2e-3);
  EXPECT_EQ(step(0.5e-3), 0.0);
  EXPECT_EQ(step(1e-3), 2.0);
  EXPECT_EQ(step(2e-3), 0.0);  // half-open

  const TimeFunction table = time_function("{ table = [[0.0, 1.0], [1.0, 3.0], [3, 0]] }");
  EXPECT_EQ(table.kind, TimeFunction::Kind::Table);
  const std::vector<std::pair<double, double>> rows{{0, 1}, {1, 3}, {3, 0}};
  EXPECT_EQ(table.table, rows);
  EXPECT_DOUBLE_EQ(table(0.5), 2.0);
  EXPECT_EQ(table(10), 0.0);

  const TimeFunction sine = time_function("{ sine = 2.0, frequency_hz = 50.0 }");
  EXPECT_EQ(sine.kind, TimeFunction::Kind::Sine);
  EXPECT_EQ(sine.value, 2.0);
  EXPECT_EQ(sine.frequency, 50.0);
  EXPECT_EQ(sine.phase, 0);
  EXPECT_EQ(sine.offset, 0);
  const TimeFunction full_sine =
      time_function("{ sine = 2.0, frequency_hz = 50.0, phase_rad = 0.5, offset = -1 }");
  EXPECT_EQ(full_sine.phase, 0.5);
  EXPECT_EQ(full_sine.offset, -1);
  EXPECT_DOUBLE_EQ(full_sine(0.0), -1 + 2 * std::sin(0.5));

  const TimeFunction formula = time_function("{ formula = \"2*sin(100*pi*t + 0.5) - 1\" }");
  EXPECT_EQ(formula.kind, TimeFunction::Kind::Formula);
  EXPECT_EQ(formula.formula.text(), "2*sin(100*pi*t + 0.5) - 1");
  EXPECT_DOUBLE_EQ(formula(0.0), full_sine(0.0));
  EXPECT_DOUBLE_EQ(formula(1.234e-3), full_sine(1.234e-3));
  EXPECT_TRUE(formula == time_function("{ formula = \"2*sin(100*pi*t + 0.5) - 1\" }"));
  EXPECT_FALSE(formula == full_sine);
}

TEST(Scene, SpaceFunctions) {
  auto initial = [](const std::string& text, const std::string& line) {
    return parse_scene(text + "[initial]\n" + line + "\n", NAME).initial;
  };
  const auto constant = initial(MINIMAL_1D, "stress_xx = 4.5");
  EXPECT_EQ(constant[int(Component::StressXX)].kind, SpaceFunction::Kind::Constant);
  EXPECT_EQ(constant[int(Component::StressXX)].value, 4.5);

  const auto sine = initial(MINIMAL_1D, "velocity_x = { sine = 0.1, wavenumber_rad_m = [3.0] }");
  const SpaceFunction& f = sine[int(Component::VelocityX)];
  EXPECT_EQ(f.kind, SpaceFunction::Kind::Sine);
  EXPECT_EQ(f.phase, 0);
  EXPECT_DOUBLE_EQ(f(0.5, 0), 0.1 * std::sin(1.5));

  const auto linear = initial(MINIMAL_1D, "velocity_x = { linear = [1, -2] }");
  EXPECT_EQ(linear[0].kind, SpaceFunction::Kind::Linear);
  EXPECT_DOUBLE_EQ(linear[0](2.0, 0), -3.0);

  // 2D forms are in Full2D; here the 2D sine with a phase.
  const std::string plate = replaced(PLATE_2D, "[initial]\n",
                                     "[initial]\nvelocity_x = { sine = 1, "
                                     "wavenumber_rad_m = [1, 2], phase_rad = 3 }\n");
  const SpaceFunction g = parse_scene(plate, NAME).initial[int(Component::VelocityX)];
  EXPECT_EQ(g.vector, (std::array<double, 2>{1, 2}));
  EXPECT_EQ(g.phase, 3);

  // quadratic: c0 + cx x + cy y + cxx x² + cxy xy + cyy y² (1D: c0 + cx x + cxx x²).
  const auto q1 = initial(MINIMAL_1D, "stress_xx = { quadratic = [1, -2, 3] }");
  const SpaceFunction& h = q1[int(Component::StressXX)];
  EXPECT_EQ(h.kind, SpaceFunction::Kind::Quadratic);
  EXPECT_DOUBLE_EQ(h(2.0, 0), 1 - 4 + 12);
  const std::string quad = replaced(PLATE_2D, "[initial]\n",
                                    "[initial]\nstress_xx = { quadratic = [1, 2, 3, 4, 5, 6] }\n");
  const SpaceFunction k = parse_scene(quad, NAME).initial[int(Component::StressXX)];
  EXPECT_EQ(k.kind, SpaceFunction::Kind::Quadratic);
  EXPECT_DOUBLE_EQ(k(2.0, -1.0), 1 + 2 * 2 + 3 * -1 + 4 * 4 + 5 * -2 + 6 * 1);

  // formula: x (1D), x and y (2D), with pi and e.
  const auto f1 = initial(MINIMAL_1D, "velocity_x = { formula = \"0.1*sin(3*x)\" }");
  EXPECT_EQ(f1[0].kind, SpaceFunction::Kind::Formula);
  EXPECT_DOUBLE_EQ(f1[0](0.5, 0), f(0.5, 0));
  const std::string wave = replaced(PLATE_2D, "[initial]\n",
                                    "[initial]\nvelocity_x = { formula = "
                                    "\"sin(pi*x)*cos(2*pi*y) + e*x*y\" }\n");
  const SpaceFunction w = parse_scene(wave, NAME).initial[int(Component::VelocityX)];
  EXPECT_DOUBLE_EQ(w(0.25, 0.1), std::sin(M_PI * 0.25) * std::cos(2 * M_PI * 0.1) + M_E * 0.025);
}

TEST(Scene, VibratingBarReference) {
  const Scene s = parse_scene(
      MINIMAL_1D + "[reference]\nkind = \"vibrating-bar\"\namplitude_m_s = 0.1\n", NAME);
  EXPECT_EQ(s.reference.kind, AnalyticReference::Kind::VibratingBar);
  EXPECT_EQ(s.reference.amplitude, 0.1);
}

// ---- Overrides ---------------------------------------------------------------------------------

TEST(SceneOverrides, Good) {
  const Scene s =
      parse_scene(BAR_1D, NAME,
                  {"time.courant=0.5", "kernel.fi=\"linear-exact\"", "particles.count=[51]",
                   "effects=[\"jaumann\"]", " time.end_s = 1.5 ", "initial.velocity_x.sine=0.2",
                   "material.density_kg_m3=1000"});
  EXPECT_EQ(s.time.courant, 0.5);
  EXPECT_EQ(s.time.end, 1.5);
  EXPECT_EQ(s.kernel.fi, FiChoice::LinearExact);
  EXPECT_EQ(s.particles.count[0], 51);
  EXPECT_FALSE(s.effects.moving_particles);
  EXPECT_TRUE(s.effects.jaumann);
  EXPECT_EQ(s.initial[0].value, 0.2);  // inside an inline table, the rest of it kept
  EXPECT_EQ(s.initial[0].vector[0], 3.0);
  EXPECT_EQ(s.material.density, 1000);

  // Tables that the file does not have are created.
  const Scene r = parse_scene(
      MINIMAL_1D, NAME,
      {"reference.kind=\"vibrating-bar\"", "reference.amplitude_m_s=0.2", "output.progress=false"});
  EXPECT_EQ(r.reference.kind, AnalyticReference::Kind::VibratingBar);
  EXPECT_EQ(r.reference.amplitude, 0.2);
  EXPECT_FALSE(r.output.progress);
}

TEST(SceneOverrides, TimeStepChoiceReplacesTheOther) {
  const Scene c = parse_scene(MINIMAL_1D, NAME, {"time.courant=0.5"});  // the file gives dt_s
  EXPECT_EQ(c.time.courant, 0.5);
  EXPECT_EQ(c.time.dt, 0);
  const Scene d = parse_scene(BAR_1D, NAME, {"time.dt_s=1e-5"});  // the file gives courant
  EXPECT_EQ(d.time.dt, 1e-5);
  EXPECT_EQ(d.time.courant, 0);
  expect_override_error({"time.courant=0.5", "time.dt_s=1e-5"}, "time.dt_s", "exactly one");
}

TEST(SceneOverrides, Malformed) {
  expect_override_error({"time.courant"}, "time.courant", "dotted.key=value");
  expect_override_error({"=1"}, "", "dotted key");
  expect_override_error({"time..courant=1"}, "time..courant", "dotted key");
  expect_override_error({"boundary[0].velocity_x=1"}, "boundary[0].velocity_x", "arrays of tables");
  expect_override_error({"time.courant="}, "time.courant", "missing value");
  expect_override_error({"kernel.fi=paper"}, "kernel.fi", "strings need quotes");
  expect_override_error({"time.courant=1\nx = 2"}, "time.courant", "single TOML value");
  expect_override_error({"material.model.x=1"}, "material.model.x", "material.model");
  const std::string with_group = MINIMAL_1D + "[[boundary]]\nname = \"g\"\nwhere = { x_m = 0 }\n";
  try {
    parse_scene(with_group, NAME, {"boundary.name=\"h\""});
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.file, "--set");
    EXPECT_NE(std::string(e.what()).find("arrays of tables cannot be overridden"),
              std::string::npos)
        << e.what();
  }
}

TEST(SceneOverrides, ValidatedLikeTheFile) {
  expect_override_error({"time.courant=-1"}, "time.courant", "must be > 0");
  expect_override_error({"material.poisson_ratio=\"x\""}, "material.poisson_ratio", "number");
  expect_override_error({"time.courrant=1"}, "time.courrant", "unknown key");
  expect_override_error({"particles.count=[51, 3]"}, "particles.count", "1 entry");
  expect_override_error({"particles.count=[1]"}, "particles.count[0]", ">= 2");
  // Tables created by an override belong to "--set" too.
  expect_override_error({"solver.threads=2"}, "solver", "unknown key");
  expect_override_error({"reference.kind=\"shock-bar\""}, "reference.velocity_m_s", "required");
}

// ---- One test per error class ------------------------------------------------------------------

TEST(SceneErrors, UnknownKeys) {
  expect_error(replaced(BAR_1D, "title =", "titel ="), "titel", "titel", "unknown key");
  expect_error(replaced(BAR_1D, "youngs_modulus_Pa = 80e6", "youngs_modulus = 80e6"),
               "material.youngs_modulus", "youngs_modulus =", "youngs_modulus_Pa");
  expect_error(replaced(BAR_1D, "tol_m = 1e-3", "tolerance = 1e-3"), "boundary[0].where.tolerance",
               "tolerance");
  expect_error(replaced(BAR_1D, "to_s = 2.5e-3", "to = 2.5e-3"), "boundary[0].velocity_x.to",
               "to = 2.5e-3");
  // A key of another form of time function is unknown in this one.
  expect_error(replaced(BAR_1D, "to_s = 2.5e-3", "frequency_hz = 2"),
               "boundary[0].velocity_x.frequency_hz", "frequency_hz", "takes step, from_s, to_s");
  expect_error(replaced(BAR_1D, "phase_rad = 0.5", "phase = 0.5"), "initial.velocity_x.phase",
               "phase = 0.5");
  expect_error(replaced(BAR_1D, "at_m = [0.5]", "at_m = [0.5]\nx = 1"), "probe[1].x", "x = 1");
  expect_error(replaced(BAR_1D, "progress = false", "progres = false"), "output.progres",
               "progres");
  expect_error(BAR_1D + "[solver]\nthreads = 2\n", "solver", "[solver]");
  // A key of the other reference kind.
  expect_error(replaced(BAR_1D, "probe = \"end\"", "probe = \"end\"\namplitude_m_s = 1"),
               "reference.amplitude_m_s", "amplitude_m_s", "takes kind, velocity_m_s");
}

TEST(SceneErrors, WrongTypes) {
  expect_error(replaced(BAR_1D, "80e6", "\"80e6\""), "material.youngs_modulus_Pa", "80e6",
               "must be a number, got a string");
  expect_error(replaced(BAR_1D, "count = [41]", "count = [41.0]"), "particles.count[0]",
               "count =", "integer");
  expect_error(replaced(BAR_1D, "correction = false", "correction = 0"), "kernel.correction",
               "correction", "true or false");
  expect_error(replaced(BAR_1D, "fi = \"paper\"", "fi = 1"), "kernel.fi", "fi = 1", "string");
  expect_error(replaced(BAR_1D, "size_m = [2.0]", "size_m = 2.0"), "particles.size_m", "size_m",
               "array");
  expect_error(replaced(BAR_1D, "where = { x_m = -0.5, tol_m = 1e-3 }", "where = -0.5"),
               "boundary[0].where", "where = -0.5", "x_m");
  expect_error(replaced(BAR_1D, "velocity_x = 0", "velocity_x = \"zero\""),
               "boundary[1].velocity_x", "\"zero\"", "a number, { step");
  expect_error(replaced(BAR_1D, "stress_xx = { linear", "stress_xx = [1.0, 2.0]\n#"),
               "initial.stress_xx", "stress_xx = [1.0", "linear");
  expect_error(replaced(MINIMAL_1D,
                        "[material]\nmodel = \"bar\"\nyoungs_modulus_Pa = 50\ndensity_kg_m3 = 25\n",
                        "material = 3\n"),
               "material", "material = 3", "table");
  expect_error(replaced(PLATE_2D, "velocity_x = 0", "velocity_x = { }"), "boundary[1].velocity_x",
               "velocity_x = { }", "got none of step, table, sine");
  expect_error(replaced(BAR_1D, "{ x_m = -0.5,", "{ x_m = -0.5, box_m = [0, 1],"),
               "boundary[0].where", "box_m = [0, 1]", "got more than one: x_m, box_m");
}

TEST(SceneErrors, Formulas) {
  const auto with = [](const std::string& value) {
    return replaced(BAR_1D, "velocity_x = 0", "velocity_x = " + value);
  };
  expect_error(with("{ formula = \"3*(t+1\" }"), "boundary[1].velocity_x.formula", "formula",
               "does not parse: Missing parenthesis");
  expect_error(with("{ formula = \"3*x\" }"), "boundary[1].velocity_x.formula", "formula",
               "Unexpected token \"x\" (after \"3*\"); a boundary value's formula is a "
               "function of t (s) alone");
  expect_error(with("{ formula = 3 }"), "boundary[1].velocity_x.formula", "formula",
               "must be a string");
  expect_error(with("{ formula = \"t\", offset = 1 }"), "boundary[1].velocity_x.offset", "formula",
               "unknown key; 'boundary[1].velocity_x' takes formula");
  expect_error(with("{ formula = \"" + std::string(5000, '1') + "\" }"),
               "boundary[1].velocity_x.formula", "formula",
               "is 5000 characters long; a formula has at most 4096");
  // A message quotes at most 80 bytes of the formula, with control bytes escaped.
  try {
    parse_scene(with("{ formula = \"\\u001b[31m" + std::string(200, 'q') + "\" }"), NAME);
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\x1b'), std::string::npos) << m;
    EXPECT_LT(m.size(), 600u) << m;
  }
}

TEST(SceneErrors, MissingRequiredValues) {
  expect_error(replaced(BAR_1D, "density_kg_m3 = 2000", ""), "material.density_kg_m3", "[material]",
               "required");
  expect_error(replaced(BAR_1D, "[[boundary]]\nname = \"right\"", "[[boundary]]  # unnamed"),
               "boundary[1].name", "# unnamed", "required");
  expect_error(replaced(BAR_1D, "wavenumber_rad_m = [3.0], ", ""),
               "initial.velocity_x.wavenumber_rad_m", "velocity_x = { sine = 0.1", "required");
  expect_error(replaced(BAR_1D, "probe = \"end\"", ""), "reference.probe", "[reference]",
               "required");
  expect_error(replaced(BAR_1D, "end_s = 0.02", ""), "time.end_s", "[time]", "required");
}

TEST(SceneErrors, MissingTable) {
  // A missing table is reported at the start of the document.
  const std::string text = replaced(MINIMAL_1D, "[kernel]\nsupport_ratio = 1.2\n", "");
  try {
    parse_scene(text, NAME);
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key, "kernel");
    EXPECT_EQ(std::string(e.what()).rfind(NAME + ":1: 'kernel': missing", 0), 0u) << e.what();
  }
}

TEST(SceneErrors, YoungsModulusNotPositive) {
  expect_error(replaced(BAR_1D, "80e6", "0"), "material.youngs_modulus_Pa", "youngs",
               "must be > 0, got 0");
  expect_error(replaced(BAR_1D, "80e6", "-1e6"), "material.youngs_modulus_Pa", "youngs");
}

TEST(SceneErrors, DensityNotPositive) {
  expect_error(replaced(BAR_1D, "density_kg_m3 = 2000", "density_kg_m3 = -2000"),
               "material.density_kg_m3", "density", "must be > 0, got -2000");
}

TEST(SceneErrors, PoissonRatioOutOfRange) {
  expect_error(replaced(PLATE_2D, "poisson_ratio = 0.3", "poisson_ratio = 0.5"),
               "material.poisson_ratio", "poisson_ratio",
               "must be in (-1, 0.5) for plane-strain, got 0.5");
  expect_error(replaced(replaced(PLATE_2D, "poisson_ratio = 0.3", "poisson_ratio = -1"),
                        "plane-strain", "plane-stress"),
               "material.poisson_ratio", "poisson_ratio", "for plane-stress, got -1");
}

TEST(SceneErrors, SupportRatioTooSmall) {
  expect_error(replaced(BAR_1D, "support_ratio = 1.2", "support_ratio = 1.04"),
               "kernel.support_ratio", "support_ratio",
               "too small to give a particle enough neighbours");
}

TEST(SceneErrors, CountBelowTwo) {
  expect_error(replaced(PLATE_2D, "count = [101, 21]", "count = [101, 1]"), "particles.count[1]",
               "count", ">= 2 particles per axis, got 1");
}

TEST(SceneErrors, TooManyParticles) {
  expect_error(replaced(PLATE_2D, "count = [101, 21]", "count = [10000, 5001]"), "particles.count",
               "count", "5e7");
  EXPECT_NO_THROW(
      parse_scene(replaced(PLATE_2D, "count = [101, 21]", "count = [10000, 5000]"), NAME));
}

TEST(SceneErrors, SizeNotPositive) {
  expect_error(replaced(PLATE_2D, "size_m = [10.0, 2.0]", "size_m = [10.0, 0.0]"),
               "particles.size_m[1]", "size_m", "must be > 0");
}

TEST(SceneErrors, BothCourantAndTimeStep) {
  expect_error(replaced(BAR_1D, "courant = 0.9", "courant = 0.9\ndt_s = 1e-5"), "time.dt_s", "dt_s",
               "exactly one of time.courant and time.dt_s, got both");
}

TEST(SceneErrors, NeitherCourantNorTimeStep) {
  expect_error(replaced(BAR_1D, "courant = 0.9", ""), "time.courant", "[time]", "got neither");
}

TEST(SceneErrors, TimeStepNotPositive) {
  expect_error(replaced(BAR_1D, "courant = 0.9", "courant = 0"), "time.courant", "courant");
  expect_error(replaced(PLATE_2D, "dt_s = 1e-6", "dt_s = -1e-6"), "time.dt_s", "dt_s");
}

TEST(SceneErrors, EndNotPositive) {
  expect_error(replaced(BAR_1D, "end_s = 0.02", "end_s = 0"), "time.end_s", "end_s",
               "must be > 0, got 0");
}

TEST(SceneErrors, NotFinite) {
  expect_error(replaced(BAR_1D, "80e6", "nan"), "material.youngs_modulus_Pa", "youngs", "finite");
  expect_error(replaced(BAR_1D, "to_s = 2.5e-3", "to_s = inf"), "boundary[0].velocity_x.to_s",
               "to_s", "finite");
  expect_error(replaced(BAR_1D, "at_m = [1.5]", "at_m = [-inf]"), "probe[0].at_m[0]", "-inf",
               "finite");
  expect_error(replaced(BAR_1D, "[1e-3, -4e6]", "[1e-3, nan]"), "boundary[1].stress_xx.table[1][1]",
               "nan", "finite");
}

TEST(SceneErrors, JitterOutOfRange) {
  expect_error(replaced(BAR_1D, "jitter = 0.1", "jitter = 0.45"), "particles.jitter", "jitter",
               "[0, 0.45)");
  expect_error(replaced(BAR_1D, "jitter = 0.1", "jitter = -0.1"), "particles.jitter", "jitter");
}

TEST(SceneErrors, GradingOutOfRange) {
  expect_error(replaced(BAR_1D, "grading = 0.3", "grading = -1.0"), "particles.grading", "grading",
               "(-1, 1)");
}

TEST(SceneErrors, ArrayLengthDoesNotMatchDimension) {
  expect_error(replaced(BAR_1D, "size_m = [2.0]", "size_m = [2.0, 1.0]"), "particles.size_m",
               "size_m", "1 entry (one per axis of a \"line\" scene), got 2");
  expect_error(replaced(PLATE_2D, "origin_m = [0.0, -2.0]", "origin_m = [0.0]"),
               "particles.origin_m", "origin_m", "2 entries");
  expect_error(replaced(PLATE_2D, "count = [101, 21]", "count = [101]"), "particles.count", "count",
               "2 entries");
  expect_error(replaced(BAR_1D, "at_m = [0.5]", "at_m = [0.5, 0.0]"), "probe[1].at_m", "0.5, 0.0",
               "1 entry");
  expect_error(replaced(PLATE_2D, "wavenumber_rad_m = [0.5, 0.25]", "wavenumber_rad_m = [0.5]"),
               "initial.velocity_y.wavenumber_rad_m", "wavenumber", "2 entries");
  expect_error(replaced(BAR_1D, "linear = [1.0, 2.0]", "linear = [1.0, 2.0, 3.0]"),
               "initial.stress_xx.linear", "linear", "[c0, cx]");
  expect_error(replaced(BAR_1D, "linear = [1.0, 2.0]", "quadratic = [1.0, 2.0]"),
               "initial.stress_xx.quadratic", "quadratic", "[c0, cx, cxx]");
  expect_error(replaced(BAR_1D, "linear = [1.0, 2.0]", "linear = [1.0, 2.0], quadratic = [1, 2, 3]"),
               "initial.stress_xx", "linear", "more than one");
  expect_error(replaced(BAR_1D, "box_m = [1.4, 1.5]", "box_m = [1.4, 0, 1.5, 0]"),
               "boundary[1].where.box_m", "box_m", "[x0, x1]");
  expect_error(replaced(PLATE_2D, "[9.0, -2.0, 10.0, -1.0]", "[9.0, 10.0]"),
               "boundary[2].where.box_m", "box_m", "[x0, y0, x1, y1]");
  expect_error(replaced(BAR_1D, "[1e-3, -4e6]", "[1e-3]"), "boundary[1].stress_xx.table[1]",
               "1e-3]", "[t_s, value]");
}

TEST(SceneErrors, ComponentNotInLineScene) {
  expect_error(replaced(BAR_1D, "velocity_x = 0", "velocity_y = 0"), "boundary[1].velocity_y",
               "velocity_y", "only velocity_x and stress_xx");
  expect_error(replaced(BAR_1D, "stress_xx = { table", "stress_yy = { table"),
               "boundary[1].stress_yy", "stress_yy");
  expect_error(replaced(BAR_1D, "stress_xx = { linear", "stress_xy = { linear"),
               "initial.stress_xy", "stress_xy");
  expect_error(replaced(BAR_1D, "{ x_m = -0.5,", "{ y_m = -0.5,"), "boundary[0].where.y_m", "y_m",
               "no y");
}

TEST(SceneErrors, TractionNormalNotAnAxis) {
  expect_error(replaced(PLATE_2D, "traction_normal = [0, 1]", "traction_normal = [0.6, 0.8]"),
               "boundary[0].traction_normal", "traction_normal",
               "\"outward\" for an inclined or curved edge");
  expect_error(replaced(PLATE_2D, "traction_normal = [0, 1]", "traction_normal = [0, 2]"),
               "boundary[0].traction_normal", "traction_normal");
  expect_error(replaced(PLATE_2D, "traction_normal = [0, 1]", "traction_normal = [0]"),
               "boundary[0].traction_normal", "traction_normal", "2 entries");
  expect_error(replaced(BAR_1D, "velocity_x = 0", "traction_normal = [1, 0]"),
               "boundary[1].traction_normal", "traction_normal", "\"rectangle\"");
  const Scene s = parse_scene(
      replaced(PLATE_2D, "traction_normal = [0, 1]", "traction_normal = [-1.0, 0]"), NAME);
  EXPECT_EQ(s.boundaries[0].normal, (std::array<double, 2>{-1, 0}));
}

// A group prescribing σ_nn and σ_nt of an axis edge is a traction edge (docs/method.md §5.4)
// without traction_normal: stress_yy + stress_xy → normal axis y, stress_xx + stress_xy → axis x.
// All three stresses (a corner-like group), σ_xy alone (a roller's half), or the pair that is σ_tt
// and σ_nt of the group's own edge (stress_xx + stress_xy on y_m = c) are not.
TEST(Scene, AxisStressPairIsATractionEdge) {
  const std::string TOP = "stress_yy = { sine = 5e8, frequency_hz = 100.0, phase_rad = 0.1, "
                          "offset = 2.0 }\nstress_xy = 0\ntraction_normal = [0, 1]";
  const auto top = [&](const std::string& stresses) {  // where = { y_m = 0.0 }
    return parse_scene(replaced(PLATE_2D, TOP, stresses), NAME).boundaries[0];
  };
  const auto side = [&](const std::string& stresses) {  // where = { segment_m = [0, -2, 0, 0] }
    return parse_scene(replaced(PLATE_2D, "velocity_x = 0", stresses), NAME).boundaries[1];
  };
  const BoundaryGroup yy = top("stress_yy = 0\nstress_xy = 0");
  EXPECT_TRUE(yy.traction);
  EXPECT_FALSE(yy.outward);
  EXPECT_EQ(yy.normal, (std::array<double, 2>{0, 1}));
  const BoundaryGroup xx = side("stress_xx = 0\nstress_xy = 0");
  EXPECT_TRUE(xx.traction);
  EXPECT_EQ(xx.normal, (std::array<double, 2>{1, 0}));
  EXPECT_FALSE(top("stress_xx = 0\nstress_xy = 0").traction);   // σ_tt, σ_nt of a horizontal edge
  EXPECT_FALSE(side("stress_yy = 0\nstress_xy = 0").traction);  // and of a vertical one
  EXPECT_FALSE(top("stress_xx = 0\nstress_yy = 0\nstress_xy = 0").traction);
  EXPECT_FALSE(top("stress_xy = 0").traction);
  EXPECT_FALSE(top("stress_yy = 0").traction);
  // A stated normal stands.
  EXPECT_EQ(top("stress_yy = 0\nstress_xy = 0\ntraction_normal = [0, -1]").normal,
            (std::array<double, 2>{0, -1}));
}

// traction_normal = "outward": a traction edge whose (n, t) frame turns with the body, its σ_nn
// and σ_nt prescribed in that frame; circle_m selects a ring.
const std::string TOP_AXIS =
    "stress_yy = { sine = 5e8, frequency_hz = 100.0, phase_rad = 0.1, offset = 2.0 }\n"
    "stress_xy = 0\ntraction_normal = [0, 1]";

TEST(SceneOutwardEdge, ParsesWithItsFrameStresses) {
  const Scene s = parse_scene(replaced(PLATE_2D, TOP_AXIS,
                                       "traction_normal = \"outward\"\nstress_nn = -2.0\n"
                                       "stress_nt = { step = 0.5, from_s = 1e-4 }"),
                              NAME);
  const auto& top = s.boundaries[0];
  EXPECT_TRUE(top.traction);
  EXPECT_TRUE(top.outward);
  EXPECT_TRUE(top.prescribed.empty());
  EXPECT_EQ(top.turning.stress_nn(0.0), -2.0);
  EXPECT_EQ(top.turning.stress_nt(0.0), 0.0);
  EXPECT_EQ(top.turning.stress_nt(2e-4), 0.5);
  const Scene free = parse_scene(replaced(PLATE_2D, TOP_AXIS, "traction_normal = \"outward\""), NAME);
  EXPECT_TRUE(free.boundaries[0].outward);
  EXPECT_EQ(free.boundaries[0].turning.stress_nn(1.0), 0.0);  // traction-free by default
  EXPECT_EQ(free.boundaries[0].turning.stress_nt(1.0), 0.0);
  EXPECT_FALSE(s.boundaries[1].outward);
}

TEST(SceneOutwardEdge, Errors) {
  expect_error(replaced(PLATE_2D, TOP_AXIS, "traction_normal = \"inward\""),
               "boundary[0].traction_normal", "traction_normal", "must be \"outward\"");
  expect_error(replaced(PLATE_2D, "stress_xy = 0\ntraction_normal = [0, 1]",
                        "traction_normal = \"outward\""),
               "boundary[0].stress_yy", "stress_yy = { sine", "use stress_nn and stress_nt");
  expect_error(replaced(PLATE_2D, "stress_xy = 0\ntraction_normal = [0, 1]",
                        "stress_xy = 0\ntraction_normal = [0, 1]\nstress_nn = 1.0"),
               "boundary[0].stress_nn", "stress_nn", "an axis normal");
  expect_error(replaced(PLATE_2D, "velocity_x = 0", "velocity_x = 0\nstress_nt = 0"),
               "boundary[1].stress_nt", "stress_nt", "no traction_normal");
  expect_error(replaced(BAR_1D, "velocity_x = 0", "traction_normal = \"outward\""),
               "boundary[1].traction_normal", "traction_normal", "2D");
}

TEST(SceneOutwardEdge, CircleSelector) {
  const Scene s = parse_scene(
      replaced(PLATE_2D, "{ box_m = [9.0, -2.0, 10.0, -1.0] }", "{ circle_m = [5.0, -1.0, 0.5] }"),
      NAME);
  const auto& w = s.boundaries[2].where;
  EXPECT_EQ(w.kind, Selector::Kind::Circle);
  EXPECT_TRUE(w.contains(5.5, -1.0, 1e-9));
  EXPECT_TRUE(w.contains(5.0, -0.5, 1e-9));
  EXPECT_FALSE(w.contains(5.0, -1.0, 0.1));
  EXPECT_FALSE(w.contains(5.62, -1.0, 0.1));
  expect_error(
      replaced(PLATE_2D, "{ box_m = [9.0, -2.0, 10.0, -1.0] }", "{ circle_m = [5.0, -1.0, 0.0] }"),
      "boundary[2].where.circle_m", "circle_m", "r > 0");
  expect_error(replaced(PLATE_2D, "{ box_m = [9.0, -2.0, 10.0, -1.0] }", "{ circle_m = [5.0, -1.0] }"),
               "boundary[2].where.circle_m", "circle_m", "3 entries");
}

TEST(SceneErrors, UnknownEffect) {
  expect_error(replaced(BAR_1D, "[\"moving-particles\"]", "[\"moving-particles\", \"jauman\"]"),
               "effects[1]", "effects", "unknown effect \"jauman\"");
}

TEST(SceneErrors, DuplicateProbeName) {
  expect_error(replaced(BAR_1D, "name = \"mid\"", "name = \"end\"  # again"), "probe[1].name",
               "# again", "duplicate probe name \"end\"");
}

TEST(SceneErrors, DuplicateBoundaryName) {
  expect_error(replaced(BAR_1D, "name = \"right\"", "name = \"left\"  # again"), "boundary[1].name",
               "# again", "duplicate");
}

TEST(SceneErrors, ReferenceProbeUnknown) {
  expect_error(replaced(BAR_1D, "probe = \"end\"", "probe = \"tip\""), "reference.probe", "\"tip\"",
               "names no [[probe]]");
}

TEST(SceneErrors, StepFromNotBeforeTo) {
  expect_error(replaced(BAR_1D, "from_s = 0.0, to_s = 2.5e-3", "from_s = 3e-3, to_s = 2.5e-3"),
               "boundary[0].velocity_x.to_s", "3e-3", "greater than from_s = 0.003");
  expect_error(replaced(BAR_1D, "from_s = 0.0, to_s = 2.5e-3", "from_s = 1, to_s = 1"),
               "boundary[0].velocity_x.to_s", "from_s = 1");
}

TEST(SceneErrors, TableTimesNotIncreasing) {
  expect_error(replaced(BAR_1D, "[1e-3, -4e6]", "[0.0, -4e6]"), "boundary[1].stress_xx.table[1]",
               "{ table", "strictly increasing, got 0 after 0");
  expect_error(replaced(BAR_1D, "table = [[0.0, 0.0], [1e-3, -4e6]]", "table = []"),
               "boundary[1].stress_xx.table", "{ table", "at least one");
}

TEST(SceneErrors, OutputIntervalNegative) {
  expect_error(replaced(BAR_1D, "probe_every = 2", "probe_every = -1"), "output.probe_every",
               "probe_every", ">= 0");
  expect_error(replaced(BAR_1D, "energy_every = 0", "energy_every = -2"), "output.energy_every",
               "energy_every");
  expect_error(replaced(BAR_1D, "snapshot_every = 10", "snapshot_every = -10"),
               "output.snapshot_every", "snapshot_every");
}

TEST(SceneErrors, UnknownNames) {
  expect_error(replaced(BAR_1D, "model = \"bar\"", "model = \"rod\""), "material.model", "rod",
               "\"bar\", \"plane-stress\" or \"plane-strain\"");
  expect_error(replaced(BAR_1D, "shape = \"line\"", "shape = \"segment\""), "particles.shape",
               "segment");
  expect_error(replaced(BAR_1D, "fi = \"paper\"", "fi = \"shepard\""), "kernel.fi", "shepard");
  expect_error(replaced(BAR_1D, "kind = \"shock-bar\"", "kind = \"shock\""), "reference.kind",
               "\"shock\"");
}

TEST(SceneErrors, ModelDoesNotMatchShape) {
  expect_error(replaced(PLATE_2D, "plane-strain", "bar"), "particles.shape", "\"rectangle\"",
               "must be \"line\" for material.model = \"bar\"");
}

TEST(SceneErrors, SelectorValues) {
  expect_error(replaced(BAR_1D, "[1.4, 1.5]", "[1.5, 1.4]"), "boundary[1].where.box_m", "box_m",
               "x0 <= x1");
  expect_error(replaced(BAR_1D, "tol_m = 1e-3", "tol_m = -1e-3"), "boundary[0].where.tol_m",
               "tol_m", ">= 0");
  expect_error(replaced(BAR_1D, "{ box_m = [1.4, 1.5] }", "{ segment_m = [1.4, 0, 1.5, 0] }"),
               "boundary[1].where.segment_m", "segment_m", "box_m");
}

TEST(SceneErrors, VirtualValues) {
  expect_error(replaced(BAR_1D, "max_edge_m = 0.5", "max_edge_m = 0"), "virtual.max_edge_m",
               "max_edge_m");
  expect_error(replaced(BAR_1D, "min_area_ratio = 1e-2", "min_area_ratio = 1.5"),
               "virtual.min_area_ratio", "min_area_ratio", "(0, 1)");
  expect_error(replaced(BAR_1D, "max_aspect = 20", "max_aspect = 0.5"), "virtual.max_aspect",
               "max_aspect");
  expect_error(replaced(PLATE_2D, "[[0.0, 0.0, 5.0, 0.0]]", "[[0.0, 0.0, 5.0]]"),
               "virtual.barriers_m[0]", "barriers_m", "4 entries");
  expect_error(replaced(BAR_1D, "max_aspect = 20", "max_aspect = 20\ncocircular = \"none\""),
               "virtual.cocircular", "cocircular", "\"alternate\" or \"both\"");
  expect_error(replaced(BAR_1D, "max_aspect = 20", "max_aspect = 20\ncocircular = 2"),
               "virtual.cocircular", "cocircular");
  EXPECT_EQ(parse_scene(replaced(BAR_1D, "max_aspect = 20", "max_aspect = 20\ncocircular = \"both\""),
                        NAME)
                .virtuals.cocircular,
            tsph::Cocircular::Both);
}

TEST(SceneErrors, TomlSyntax) {
  const std::string text = replaced(BAR_1D, "density_kg_m3 = 2000", "density_kg_m3 = = 2000");
  const int line = line_of(text, "= = 2000");
  try {
    parse_scene(text, NAME);
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.line, line);
    EXPECT_EQ(std::string(e.what()).rfind(NAME + ":" + std::to_string(line) + ": TOML syntax", 0),
              0u)
        << e.what();
  }
}

// time.position_relaxation (scene.hpp): a fraction in [0, 1], only with moving particles.
TEST(Scene, PositionRelaxation) {
  EXPECT_EQ(parse_scene(BAR_1D, NAME).time.position_relaxation, 0.0);
  EXPECT_EQ(parse_scene(replaced(BAR_1D, "end_s = 0.02", "end_s = 0.02\nposition_relaxation = 0.01"),
                        NAME)
                .time.position_relaxation,
            0.01);
  for (const auto& [bad, says] : std::vector<std::pair<std::string, std::string>>{
           {"1.5", "must be in [0, 1], got 1.5"}, {"-0.1", "must be in [0, 1], got -0.1"},
           {"nan", "must be a finite number, got nan"}, {"inf", "must be a finite number"}})
    expect_error(replaced(BAR_1D, "end_s = 0.02", "end_s = 0.02\nposition_relaxation = " + bad),
                 "time.position_relaxation", "position_relaxation", says);
  expect_error(replaced(replaced(BAR_1D, "effects = [\"moving-particles\"]", "effects = []"),
                        "end_s = 0.02", "end_s = 0.02\nposition_relaxation = 0.01"),
               "time.position_relaxation", "position_relaxation",
               "needs the \"moving-particles\" effect");
}

TEST(SceneErrors, FileNotFound) {
  try {
    load_scene("no/such/scene.toml");
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("no/such/scene.toml: cannot open", 0), 0u) << e.what();
  }
}

// ---- Files -------------------------------------------------------------------------------------

std::vector<fs::path> toml_files(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(SceneFiles, CasesAreValid) {
  const auto files = toml_files(fs::path(TSPH_SOURCE_DIR) / "cases");
  ASSERT_GE(files.size(), 2u);
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    try {
      const Scene s = load_scene(f.string());
      EXPECT_EQ(s.file, f.string());
      EXPECT_FALSE(s.title.empty());
    } catch (const SceneError& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

TEST(SceneFiles, ShockBarIsMethodSection9) {
  const Scene s = load_scene(std::string(TSPH_SOURCE_DIR) + "/cases/shock_bar.toml");
  EXPECT_DOUBLE_EQ(s.material.wave_speed(), 200);
  EXPECT_EQ(s.particles.count[0], 101);
  EXPECT_DOUBLE_EQ(s.time.courant * s.spacing() / s.material.wave_speed(), 5e-5);
  EXPECT_EQ(s.kernel.support_ratio, 1.2);
  ASSERT_EQ(s.boundaries.size(), 2u);
  const TimeFunction& pulse = s.boundaries[0].prescribed.at(0).second;
  EXPECT_EQ(pulse(0.0), 10.0);
  EXPECT_EQ(pulse(2.5e-3), 0.0);
  EXPECT_EQ(s.reference.kind, AnalyticReference::Kind::ShockBar);
  EXPECT_EQ(s.reference.probe, "end");
  EXPECT_FALSE(s.effects.moving_particles);
}

TEST(SceneFiles, VibratingBarIsMethodSection9) {
  const Scene s = load_scene(std::string(TSPH_SOURCE_DIR) + "/cases/vibrating_bar.toml");
  EXPECT_DOUBLE_EQ(s.material.wave_speed(), std::sqrt(2.0));
  EXPECT_EQ(s.particles.count[0], 201);
  EXPECT_NEAR(s.time.end / s.time.dt, 100, 1e-9);
  EXPECT_DOUBLE_EQ(s.initial[0](0.5, 0), 0.1);
  EXPECT_EQ(s.reference.kind, AnalyticReference::Kind::VibratingBar);
  EXPECT_EQ(s.reference.amplitude, 0.1);
  EXPECT_EQ(s.boundaries.size(), 2u);
}

// Each bad scene starts with "# expect: <text>"; its error must name the file, a line and <text>.
TEST(SceneFiles, BadCorpus) {
  const auto files = toml_files(fs::path(TSPH_SOURCE_DIR) / "tests" / "scenes" / "bad");
  ASSERT_GE(files.size(), 25u);
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    const std::string text = read_file(f);
    const std::string prefix = "# expect: ";
    ASSERT_EQ(text.rfind(prefix, 0), 0u) << "first line must be '" << prefix << "<text>'";
    const std::string expected = text.substr(prefix.size(), text.find('\n') - prefix.size());
    ASSERT_FALSE(expected.empty());
    try {
      load_scene(f.string());
      ADD_FAILURE() << "no SceneError";
    } catch (const SceneError& e) {
      const std::string msg = e.what();
      const std::string after_file = msg.substr(std::min(msg.size(), f.string().size()));
      EXPECT_EQ(msg.rfind(f.string(), 0), 0u) << msg;
      EXPECT_TRUE(std::regex_search(after_file, std::regex("^:[1-9][0-9]*: "))) << msg;
      EXPECT_GT(e.line, 0) << msg;
      EXPECT_NE(msg.find(expected), std::string::npos) << msg;
    }
  }
}

}  // namespace

// The square-lattice diagonals (triangulation.cpp) do not depend on the round-off of the
// positions. The FMA-contracted build put the first ligament particle of Model F at
// y = 1.1e-16 instead of 0 (fma(20, 0.1, -2)); CGAL's exact cocircularity test then let that
// decide two diagonals next to the crack tip (two neighbour pairs more, K 6.23 % instead of
// 6.41 %). Here every interior particle of a 12 × 9 lattice is moved by ±1.1e-16 in x and y, at
// random (the outline stays straight): the cells must be the unperturbed lattice's.
TEST(Triangulation, LatticeDiagonalsIgnoreRoundOff) {
  const int nx = 12, ny = 9;
  std::vector<double> x, y;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      x.push_back(-1.3 + i * 0.1);
      y.push_back(-0.4 + j * 0.1);
    }
  const tsph::Mesh ref = tsph::delaunay_mesh(x, y, tsph::VirtualOptions());
  ASSERT_EQ(ref.cells.size(), 2u * (nx - 1) * (ny - 1));
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> px = x, py = y;
    for (int j = 1; j + 1 < ny; ++j)
      for (int i = 1; i + 1 < nx; ++i)
        for (auto* v : {&px, &py}) (*v)[j * nx + i] += 1.1e-16 * (int(rng() % 3) - 1);
    EXPECT_EQ(tsph::delaunay_mesh(px, py, tsph::VirtualOptions()).cells, ref.cells)
        << "trial " << trial;
  }
}

// Re-triangulating a deformed body (Solver::retriangulate): a strip bent into a half ring has a
// concave inner outline. Plain Delaunay fills it up to the convex hull; outline_mesh keeps the
// outline of the strip's own cells as edges and only the cells inside it: the ring's area, as
// many cells as the strip had, every cell counter-clockwise.
TEST(Triangulation, OutlineMeshKeepsAConcaveOutline) {
  const int nx = 31, ny = 4;
  std::vector<double> x, y;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      x.push_back(i * 0.1);
      y.push_back(j * 0.1);
    }
  const tsph::Mesh strip = tsph::delaunay_mesh(x, y, tsph::VirtualOptions());
  std::vector<std::array<int, 2>> outline;
  for (const auto& f : tsph::boundary_facets(strip)) outline.push_back({f[0], f[1]});
  ASSERT_EQ(outline.size(), std::size_t(2 * (nx - 1) + 2 * (ny - 1)));
  // Bend: the strip's x ∈ [0, 3] onto the angle θ = π x / 3, its y onto the radius 1.3 − y (a
  // map that keeps the orientation, as a deformation does).
  std::vector<double> bx(x.size()), by(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double th = M_PI * x[k] / 3.0, r = 1.3 - y[k];
    bx[k] = r * std::cos(th);
    by[k] = r * std::sin(th);
  }
  const auto area = [&](const tsph::Mesh& m, bool& ccw) {
    double a = 0;
    ccw = true;
    for (const auto& c : m.cells) {
      const double twice = (bx[c[1]] - bx[c[0]]) * (by[c[2]] - by[c[0]]) -
                           (bx[c[2]] - bx[c[0]]) * (by[c[1]] - by[c[0]]);
      ccw = ccw && twice > 0;
      a += 0.5 * twice;
    }
    return a;
  };
  // The exact area of the polygon (the outline loop, shoelace): the ring with chords for arcs.
  double polygon = 0;
  for (const auto& e : outline)
    polygon += 0.5 * (bx[e[0]] * by[e[1]] - bx[e[1]] * by[e[0]]);
  bool ccw = false;
  const tsph::Mesh kept = tsph::outline_mesh(bx, by, outline);
  EXPECT_EQ(kept.cells.size(), strip.cells.size());
  EXPECT_NEAR(area(kept, ccw), polygon, 1e-12);
  EXPECT_TRUE(ccw);
  const tsph::Mesh hull = tsph::delaunay_mesh(bx, by, tsph::VirtualOptions());
  std::cout << "[ measured ] bent strip: outline area " << polygon << ", outline_mesh "
            << area(kept, ccw) << " (" << kept.cells.size() << " cells), plain Delaunay "
            << area(hull, ccw) << " (" << hull.cells.size() << " cells)\n";
  EXPECT_GT(area(hull, ccw), polygon + 0.5);  // the hull fills the half disk inside the ring
  // Particles that coincide: refused.
  std::vector<double> cx = bx, cy = by;
  cx[1] = cx[0];
  cy[1] = cy[0];
  EXPECT_THROW(tsph::outline_mesh(cx, cy, outline), std::runtime_error);
}

// cocircular = "both" on a lattice: every square's four triangles (both diagonals) at weight ½,
// counter-clockwise; the weighted areas tile the rectangle once; the outline (boundary_facets)
// is the same as the alternating triangulation's, each edge once.
TEST(Triangulation, CocircularBothKeepsBothDiagonalsAtHalfWeight) {
  const int nx = 7, ny = 5;
  const double h = 0.1;
  std::vector<double> x, y;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      x.push_back(0.3 + i * h);
      y.push_back(-0.2 + j * h);
    }
  tsph::VirtualOptions opts;
  const tsph::Mesh alt = tsph::delaunay_mesh(x, y, opts);
  EXPECT_TRUE(alt.weight.empty());
  opts.cocircular = tsph::Cocircular::Both;
  const tsph::Mesh both = tsph::delaunay_mesh(x, y, opts);
  ASSERT_EQ(both.cells.size(), 4u * (nx - 1) * (ny - 1));
  ASSERT_EQ(both.weight.size(), both.cells.size());
  double total = 0;
  std::set<std::array<int, 3>> distinct;
  for (std::size_t c = 0; c < both.cells.size(); ++c) {
    const auto& v = both.cells[c];
    const double twice = (x[v[1]] - x[v[0]]) * (y[v[2]] - y[v[0]]) -
                         (x[v[2]] - x[v[0]]) * (y[v[1]] - y[v[0]]);
    EXPECT_NEAR(twice, h * h, 1e-14) << "cell " << c << " not counter-clockwise, or not half a square";
    EXPECT_EQ(both.weight[c], 0.5) << "cell " << c;
    EXPECT_EQ(v[0], *std::min_element(v.begin(), v.end())) << "cell " << c << " not rotated";
    total += both.weight_of(c) * 0.5 * twice;
    distinct.insert(v);
  }
  EXPECT_EQ(distinct.size(), both.cells.size()) << "a triangle is listed twice";
  EXPECT_TRUE(std::is_sorted(both.cells.begin(), both.cells.end()));
  EXPECT_NEAR(total, (nx - 1) * (ny - 1) * h * h, 1e-13);
  const auto outline = tsph::boundary_facets(both);
  EXPECT_EQ(outline.size(), std::size_t(2 * (nx - 1) + 2 * (ny - 1)));
  auto edges = [](const std::vector<std::array<int, 3>>& f) {
    std::set<std::pair<int, int>> e;
    for (const auto& t : f) e.insert({std::min(t[0], t[1]), std::max(t[0], t[1])});
    return e;
  };
  EXPECT_EQ(edges(outline), edges(tsph::boundary_facets(alt)));
  EXPECT_EQ(edges(outline).size(), outline.size());
}
