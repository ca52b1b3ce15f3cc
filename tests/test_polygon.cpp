// Polygon bodies with holes (particles.shape = "polygon", initial_state/polygon.cpp):
//   the particles' volumes add up to the body's area (the outline less the holes, a circle as the
//   polygon of its rim particles) to round-off, whatever the holes;
//   no virtual cell lies in a hole or in a notch (each cell's centroid is inside the body);
//   every loop particle is on the boundary of the cells, every lattice particle inside;
//   what is refused: an outline that crosses itself, a hole outside the outline or across
//   another, a loop edge shorter than half the spacing;
//   the selectors of a polygon's parts: outline_edge, hole, and point_m on any body.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/scene.hpp"
#include "tsph/triangulation.hpp"

namespace {

std::string scene(const std::string& particles) {
  return R"toml(
allow_open_edges = true  # the layout alone: no boundary groups
[material]
model = "plane-stress"
youngs_modulus_Pa = 70e9
poisson_ratio = 0.33
density_kg_m3 = 2700
[particles]
shape = "polygon"
)toml" + particles +
         R"toml(
[kernel]
support_ratio = 1.8
[time]
courant = 0.5
end_s = 1e-4
)toml";
}

double polygon_area(const std::vector<std::array<double, 2>>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto &u = p[i], &v = p[(i + 1) % p.size()];
    a += u[0] * v[1] - v[0] * u[1];
  }
  return 0.5 * std::abs(a);
}

/// Whether (x, y) is strictly inside the polygon p (even-odd rule).
bool inside(const std::vector<std::array<double, 2>>& p, double x, double y) {
  bool in = false;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++)
    if ((p[i][1] > y) != (p[j][1] > y) &&
        x < (p[j][0] - p[i][0]) * (y - p[i][1]) / (p[j][1] - p[i][1]) + p[i][0])
      in = !in;
  return in;
}

/// A V-notched plate with a round and a triangular hole (the particles' keys, before jitter).
const std::string NOTCHED =
    R"(outline_m = [[0, 0], [2, 0], [2, 1], [1.05, 1], [1.0, 0.6], [0.95, 1], [0, 1]]
holes = [{ circle_m = [0.5, 0.5, 0.15] }, { polygon_m = [[1.4, 0.3], [1.7, 0.3], [1.55, 0.6]] }]
spacing_m = 0.02
)";

struct Body {
  std::vector<std::array<double, 2>> outline;
  std::vector<std::vector<std::array<double, 2>>> holes;  // circles as their rim polygons
};

/// The body as the layout sees it: a circular hole is the polygon of its rim particles.
Body body_of(const tsph::Scene& s) {
  Body b{s.particles.outline, {}};
  for (const auto& h : s.particles.holes) {
    if (!h.polygon.empty()) {
      b.holes.push_back(h.polygon);
      continue;
    }
    const auto [cx, cy, r] = h.circle;
    const int m = std::max(8, int(std::lround(2 * M_PI * r / s.spacing())));
    std::vector<std::array<double, 2>> c;
    for (int j = 0; j < m; ++j)
      c.push_back({cx + r * std::cos(2 * M_PI * j / m), cy + r * std::sin(2 * M_PI * j / m)});
    b.holes.push_back(c);
  }
  return b;
}

void check_layout(const std::string& particles, const std::string& what) {
  SCOPED_TRACE(what);
  const tsph::Scene s = tsph::parse_scene(scene(particles), "polygon.toml");
  const tsph::InitialState init = tsph::build_initial_state(s);
  const Body b = body_of(s);
  double area = polygon_area(b.outline), volume = 0;
  for (const auto& h : b.holes) area -= polygon_area(h);
  for (double v : init.volume) volume += v;
  std::printf("[ measured ] %s: %zu particles, %zu cells, volume %.15g, area %.15g\n", what.c_str(),
              init.size(), init.mesh.cells.size(), volume, area);
  EXPECT_NEAR(volume, area, 1e-12 * area);
  for (const auto& c : init.mesh.cells) {
    const double cx = (init.x[c[0]] + init.x[c[1]] + init.x[c[2]]) / 3;
    const double cy = (init.y[c[0]] + init.y[c[1]] + init.y[c[2]]) / 3;
    bool in = inside(b.outline, cx, cy);
    for (const auto& h : b.holes) in = in && !inside(h, cx, cy);
    ASSERT_TRUE(in) << "a cell with its centroid at (" << cx << ", " << cy << ") is off the body";
  }
  // The loop particles are on the boundary of the cells, the others not: the boundary is the
  // loops, nothing across a hole or a notch.
  std::vector<int> prev, next;
  tsph::boundary_neighbours(init.mesh, init.size(), prev, next, "polygon.toml", "particles");
  std::size_t on_loops = 0, boundary = 0;
  for (std::size_t i = 0; i < init.size(); ++i) boundary += next[i] >= 0;
  const auto perimeter_count = [&](const std::vector<std::array<double, 2>>& p, bool circle) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto &u = p[i], &v = p[(i + 1) % p.size()];
      n += circle ? 1
                  : std::size_t(std::max(
                        1L, std::lround(std::hypot(v[0] - u[0], v[1] - u[1]) / s.spacing())));
    }
    return n;
  };
  on_loops += perimeter_count(b.outline, false);
  for (std::size_t k = 0; k < b.holes.size(); ++k)
    on_loops += perimeter_count(b.holes[k], s.particles.holes[k].polygon.empty());
  EXPECT_EQ(boundary, on_loops);
}

TEST(Polygon, VolumesFillTheBodyAndNoCellCrossesAHole) {
  check_layout(R"(outline_m = [[0, 0], [1, 0], [1, 1], [0, 1]]
spacing_m = 0.05)",
               "square");
  check_layout(R"(outline_m = [[0, 0], [1, 0], [1, 1], [0, 1]]
holes = [{ circle_m = [0.5, 0.5, 0.2] }]
spacing_m = 0.025)",
               "plate with a circular hole");
  check_layout(NOTCHED + "jitter = 0.2\nseed = 4", "V-notched plate, a round and a triangular hole, jittered");
  check_layout(R"(outline_m = [[0, 0], [1, 0.3], [0.7, 1.2], [-0.4, 0.8]]
spacing_m = 0.03)",
               "rotated quadrilateral");
}

void expect_refused(const std::string& particles, const std::string& key, const std::string& what) {
  SCOPED_TRACE(key);
  try {
    const tsph::Scene s = tsph::parse_scene(scene(particles), "polygon.toml");
    (void)tsph::build_initial_state(s);
    ADD_FAILURE() << "not refused";
  } catch (const tsph::SceneError& e) {
    EXPECT_EQ(e.key, key) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Polygon, WhatIsRefused) {
  expect_refused("outline_m = [[0, 0], [1, 1], [1, 0], [0, 1]]\nspacing_m = 0.1",
                 "particles.outline_m", "crosses itself");
  expect_refused(
      "outline_m = [[0, 0], [1, 0], [1, 1], [0, 1]]\nholes = [{ circle_m = [1.0, 0.5, 0.2] }]\n"
      "spacing_m = 0.05",
      "particles.holes[0]", "not inside the outline");
  expect_refused(
      "outline_m = [[0, 0], [1, 0], [1, 1], [0, 1]]\n"
      "holes = [{ circle_m = [0.4, 0.5, 0.2] }, { circle_m = [0.6, 0.5, 0.2] }]\n"
      "spacing_m = 0.05",
      "particles.holes[1]", "touches or crosses hole 0");
  expect_refused(
      "outline_m = [[0, 0], [1, 0], [1, 1], [0, 1]]\n"
      "holes = [{ circle_m = [0.5, 0.5, 0.3] }, { circle_m = [0.5, 0.5, 0.1] }]\n"
      "spacing_m = 0.05",
      "particles.holes[1]", "lies inside hole 0");
  expect_refused("outline_m = [[0, 0], [1, 0], [1, 1], [0.99, 1.01], [0, 1]]\nspacing_m = 0.05",
                 "particles.outline_m", "shorter than half the spacing");
}

// placement = "poisson": the same body checks as the lattice; the interior particles at least
// 0.8 spacings apart, about the lattice's count, reproducible by seed and different for another.
TEST(Polygon, PoissonDiskPlacement) {
  const std::string body = NOTCHED;
  check_layout(body + "placement = \"poisson\"\nseed = 4", "V-notched plate, Poisson-disk");
  const auto layout = [&](const std::string& extra) {
    return tsph::build_initial_state(tsph::parse_scene(scene(body + extra), "p.toml"));
  };
  const auto lattice = layout("");
  const auto a = layout("placement = \"poisson\"\nseed = 4\n");
  const auto b = layout("placement = \"poisson\"\nseed = 4\n");
  const auto c = layout("placement = \"poisson\"\nseed = 5\n");
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_NE(a.x, c.x);
  // The interior: the particles off the boundary of the cells.
  std::vector<int> prev, next;
  tsph::boundary_neighbours(a.mesh, a.size(), prev, next, "p.toml", "particles");
  double closest = 1e300;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (next[i] >= 0) continue;
    for (std::size_t j = i + 1; j < a.size(); ++j)
      if (next[j] < 0) closest = std::min(closest, std::hypot(a.x[i] - a.x[j], a.y[i] - a.y[j]));
  }
  std::printf(
      "[ measured ] Poisson-disk: %zu particles (the lattice %zu), the closest two "
      "interior ones %.4g spacings apart\n",
      a.size(), lattice.size(), closest / 0.02);
  EXPECT_GE(closest, 0.8 * 0.02 * (1 - 1e-12));
  EXPECT_NEAR(double(a.size()), double(lattice.size()), 0.2 * double(lattice.size()));
}

/// Writes the particles (and, with `volumes`, twice their volumes) as a points_file CSV.
std::string write_points(const tsph::InitialState& init, const std::string& name, bool volumes) {
  const std::string path = ::testing::TempDir() + name;
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "# a polygon layout, written back\n%s\n",
               volumes ? "y_m, x_m, volume_m2" : "x_m,y_m");
  // In the layout's order (the id, as the snapshots have it): the cells and the sums over them
  // then come in the same order too.
  std::vector<std::size_t> by_id(init.size());
  for (std::size_t i = 0; i < init.size(); ++i) by_id[std::size_t(init.id[i])] = i;
  for (const std::size_t i : by_id)
    if (volumes)
      std::fprintf(f, "%.17g, %.17g, %.17g\n", init.y[i], init.x[i], 2 * init.volume[i]);
    else
      std::fprintf(f, "%.17g,%.17g\n", init.x[i], init.y[i]);
  std::fclose(f);
  return path;
}

// A notched plate's particles written to a file and read back (points_file): the same
// particles, cells and volumes, so the same run; a volume_m2 column replaces the volumes.
TEST(Polygon, ParticleFileRoundTrip) {
  const std::string body = NOTCHED;
  const tsph::Scene s = tsph::parse_scene(scene(body + "jitter = 0.2\nseed = 4\n"), "p.toml");
  const auto a = tsph::build_initial_state(s);
  for (bool volumes : {false, true}) {
    SCOPED_TRACE(volumes ? "with volumes" : "positions only");
    const std::string path = write_points(a, volumes ? "v.csv" : "p.csv", volumes);
    const auto b = tsph::build_initial_state(
        tsph::parse_scene(scene(body + "points_file = \"" + path + "\"\n"), "p.toml"));
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.mesh.cells, b.mesh.cells);
    for (std::size_t i = 0; i < a.size(); ++i)
      ASSERT_EQ(volumes ? 2 * a.volume[i] : a.volume[i], b.volume[i]) << i;
    EXPECT_EQ(a.shortest_spacing, b.shortest_spacing);
  }
  std::printf("[ measured ] notched plate of %zu particles, %zu cells: read back identical\n",
              a.size(), a.mesh.cells.size());
}

TEST(Polygon, ParticleFileRefusals) {
  const std::string body = "outline_m = [[0, 0], [1, 0], [1, 1], [0, 1]]\nspacing_m = 0.25\n";
  const auto refused = [&](const std::string& csv, int line, const std::string& what) {
    SCOPED_TRACE(csv);
    const std::string path = ::testing::TempDir() + "bad.csv";
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(csv.c_str(), f);
    std::fclose(f);
    try {
      (void)tsph::build_initial_state(
          tsph::parse_scene(scene(body + "points_file = \"" + path + "\"\n"), "p.toml"));
      ADD_FAILURE() << "not refused";
    } catch (const tsph::SceneError& e) {
      EXPECT_EQ(e.key, "particles.points_file") << e.what();
      EXPECT_EQ(e.file, path) << e.what();
      EXPECT_EQ(e.line, line) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  const std::string square = "0,0\n1,0\n1,1\n0,1\n";
  refused("x,y\n" + square, 1, "the columns are x_m, y_m and optionally volume_m2");
  refused("x_m,y_m\n0,0\n1,0\n1,1,2\n0,1\n", 4, "has 3 values, the header 2");
  refused("x_m,y_m\n0,0\n1,0\n1,one\n0,1\n", 4, "\"one\" is not a finite number");
  refused("x_m,y_m\n" + square + "1.5,0.5\n", 6, "lies outside the body");
  refused("x_m,y_m\n0,0\n1,0\n0,1\n0.5,0.5\n", 0, "no particle at the corner (1.000000, 1.000000)");
  refused("x_m,y_m\n" + square + "0.5,0.5\n0.5,0.5\n", 7, "at the place of the particle on line 6");
  refused("x_m,y_m,volume_m2\n0,0,1\n1,0,1\n1,1,0\n0,1,1\n", 4, "volume_m2 that is not > 0");
}

TEST(Polygon, SelectorsFollowItsEdgesAndHoles) {
  const std::string layout = R"(outline_m = [[0, 0], [1, 0], [1, 1], [0, 1]]
holes = [{ circle_m = [0.3, 0.5, 0.2] }, { polygon_m = [[0.65, 0.3], [0.85, 0.3], [0.75, 0.6]] }]
spacing_m = 0.05)";
  const std::string groups = R"toml(
[[boundary]]
name = "edge"
where = { outline_edge = 1 }
velocity_x = 0.0
[[boundary]]
name = "round"
where = { hole = 0 }
velocity_x = 0.0
[[boundary]]
name = "triangle"
where = { hole = 1 }
velocity_x = 0.0
[[boundary]]
name = "point"
where = { point_m = [0.0, 0.5] }
velocity_y = 0.0
)toml";
  const tsph::Scene s = tsph::parse_scene(scene(layout) + groups, "polygon.toml");
  const tsph::InitialState init = tsph::build_initial_state(s);
  ASSERT_EQ(init.group_sizes.size(), 4u);
  EXPECT_EQ(init.group_sizes[0], 21u);  // x = 1, corners included
  EXPECT_EQ(init.group_sizes[1], 25u);  // round(2π 0.2 / 0.05) rim particles
  // The triangle's edges: 0.2, √(0.1² + 0.3²) twice: 4 + 6 + 6 pieces, one particle each.
  EXPECT_EQ(init.group_sizes[2], 16u);
  EXPECT_EQ(init.group_sizes[3], 1u);
  for (std::size_t i = 0; i < init.size(); ++i)
    if (init.combination[i] >= 0 && init.x[i] < 0.01) {
      EXPECT_DOUBLE_EQ(init.y[i], 0.5);  // the point's one particle
    }

  const auto refused = [&](const std::string& body, const std::string& where,
                           const std::string& what) {
    SCOPED_TRACE(where);
    try {
      (void)tsph::parse_scene(
          scene(body) + "[[boundary]]\nname = \"g\"\nwhere = " + where + "\nvelocity_x = 0.0\n",
          "polygon.toml");
      ADD_FAILURE() << "not refused";
    } catch (const tsph::SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused(layout, "{ outline_edge = 4 }", "must be an edge of the outline, 0 to 3");
  refused(layout, "{ hole = 2 }", "must be a hole's index, 0 to 1");
  refused("outline_m = [[0, 0], [1, 0], [1, 1]]\nspacing_m = 0.1", "{ hole = 0 }",
          "particles.holes has none");
}

}  // namespace
