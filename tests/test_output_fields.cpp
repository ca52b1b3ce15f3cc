// What a run writes beside the fields (docs/run_folder.md):
//   particle ids: the layout index of a particle, whatever particles.order puts in memory, so a
//   run in another order gives the same fields at the same id (to round-off);
//   energy.csv's momenta: Σ m v and Σ m (x v_y − y v_x) as the columns say, on a free spinning
//   disk, where the linear momentum stays 0 and the angular momentum is kept;
//   the default snapshot cadence: about 100 frames per run.
// (VTK's reader checks the snapshot arrays themselves: output.vtk_readback_run_2d.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "csv_table.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/solver.hpp"

namespace {

namespace fs = std::filesystem;

const std::string PLATE = R"toml(
effects = ["moving-particles", "jaumann"]
[material]
model = "plane-strain"
youngs_modulus_Pa = 80e6
poisson_ratio = 0.3
density_kg_m3 = 2000
[particles]
shape = "rectangle"
origin_m = [0.0, 0.0]
size_m = [1.0, 0.4]
count = [26, 11]
[kernel]
support_ratio = 1.8
[time]
courant = 0.5
end_s = 1e-3
[initial]
velocity_y = { formula = "1e-2 * sin(pi*x) * (1 + y)" }
[[boundary]]
name = "clamp"
where = { x_m = 0.0 }
velocity_x = 0.0
velocity_y = 0.0
[[boundary]]
name = "bottom"
where = { box_m = [0.01, 0.0, 1.0, 0.0], tol_m = 1e-3 }
traction_normal = "outward"
[[boundary]]
name = "top"
where = { box_m = [0.01, 0.4, 1.0, 0.4], tol_m = 1e-3 }
traction_normal = "outward"
[[boundary]]
name = "end"
where = { x_m = 1.0 }
traction_normal = "outward"
)toml";

template <class Exec>
using MovingSolver =
    tsph::Solver<2, double, tsph::EffectSet<tsph::effect::moving_particles | tsph::effect::jaumann>,
                 Exec>;

TEST(ParticleIds, FollowTheParticleWhateverTheOrder) {  // shuffled is for benchmarks only
  const auto layout = tsph::parse_scene(PLATE, "plate.toml", {"particles.order=\"layout\""});
  const auto shuffled = tsph::parse_scene(PLATE, "plate.toml", {"particles.order=\"morton\""});
  const auto a = tsph::build_initial_state(layout), b = tsph::build_initial_state(shuffled);
  ASSERT_EQ(a.size(), b.size());
  std::vector<long> sorted = b.id;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < sorted.size(); ++k) ASSERT_EQ(sorted[k], long(k));
  std::size_t moved = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.id[i], long(i));  // the layout order is the id order
    const std::size_t j = std::size_t(b.id[i]);
    EXPECT_EQ(b.x[i], a.x[j]);
    EXPECT_EQ(b.y[i], a.y[j]);
    moved += j != i;
  }
  EXPECT_GT(moved, a.size() / 2) << "the Morton order left the particles in place";

  // The same run in both orders: the same fields at the same id, up to the sums' order.
  const double dt = tsph::scene_dt(layout, a);
  MovingSolver<Kokkos::DefaultExecutionSpace> sa(layout, a, dt), sb(shuffled, b, dt);
  for (int n = 0; n < 40; ++n) {
    sa.step();
    sb.step();
  }
  const auto ha = sa.real().to_host(), hb = sb.real().to_host();
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < hb.size(); ++i) {
    const std::size_t j = std::size_t(b.id[i]);
    for (int c = 0; c < 3; ++c) {
      scale = std::max(scale, std::abs(ha.stress(c)(j)));
      worst = std::max(worst, std::abs(hb.stress(c)(i) - ha.stress(c)(j)));
    }
  }
  std::printf("[ measured ] stress by id, Morton vs layout order: %.2e of %.3e Pa\n", worst, scale);
  EXPECT_GT(scale, 0);
  EXPECT_LT(worst, 1e-10 * scale);
}

// Measured on the disk below: |p − p(0)| ≤ 9.12e-6 M Ω R and |L/L0 − 1| ≤ 6.20e-7 in 0.02 s.
constexpr double P_DRIFT_BOUND = 1e-4, L_DRIFT_BOUND = 1e-5;

fs::path out_dir(const std::string& name) {
  return fs::path(TSPH_BINARY_DIR) / "output_fields_out" / name;
}

TEST(EnergyCsv, MomentaOfAFreeSpinningDisk) {
  // cases/stability/spinning_disk.toml for 0.02 s (a thirtieth of a revolution): v = Ω (−y, x),
  // Ω = 10 rad/s, a traction-free rim.
  const auto scene =
      tsph::load_scene(std::string(TSPH_SOURCE_DIR) + "/cases/stability/spinning_disk.toml",
                       {"time.end_s=0.02", "output.energy_every=10", "output.progress=false"});
  const auto init = tsph::build_initial_state(scene);
  const double omega = 10;
  double l0 = 0, mass = 0;
  for (std::size_t i = 0; i < init.size(); ++i) {
    l0 += init.mass[i] * omega * (init.x[i] * init.x[i] + init.y[i] * init.y[i]);
    mass += init.mass[i];
  }
  tsph::RunOptions o;
  o.out_dir = out_dir("spinning_disk").string();
  fs::remove_all(o.out_dir);
  const auto sum = tsph::run_scene(scene, o);
  ASSERT_EQ(sum.status, "ok") << sum.message;
  const auto e = tsph::testing::read_csv(fs::path(o.out_dir) / "energy.csv");
  const auto &px = e["momentum_x"], &py = e["momentum_y"], &l = e["angular_momentum"];
  ASSERT_GT(e.rows, 10u);
  // The columns are Σ m v and Σ m (x v_y − y v_x): at t = 0, Ω M (−ȳ, x̄) and Σ m Ω r².
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < init.size(); ++i) {
    mx += init.mass[i] * init.x[i];
    my += init.mass[i] * init.y[i];
  }
  const double p_scale = mass * omega * 1.0;  // M Ω R
  EXPECT_NEAR(px[0], -omega * my, 1e-12 * p_scale);
  EXPECT_NEAR(py[0], omega * mx, 1e-12 * p_scale);
  EXPECT_NEAR(l[0], l0, 1e-12 * l0);
  double p_drift = 0, l_drift = 0;
  for (std::size_t k = 0; k < e.rows; ++k) {
    p_drift = std::max({p_drift, std::abs(px[k] - px[0]), std::abs(py[k] - py[0])});
    l_drift = std::max(l_drift, std::abs(l[k] / l0 - 1));
  }
  std::printf(
      "[ measured ] spinning disk, %zu rows: |p(0)| = %.2e, |p - p(0)| <= %.2e M Omega R, "
      "|L/L0 - 1| <= %.2e\n",
      e.rows, std::hypot(px[0], py[0]) / p_scale, p_drift / p_scale, l_drift);
  // The corrected gradient is not antisymmetric, so momentum is kept to the scheme's accuracy,
  // not to round-off: bounds of about 10 × the measured figures.
  EXPECT_LT(p_drift, P_DRIFT_BOUND * p_scale);
  EXPECT_LT(l_drift, L_DRIFT_BOUND);

  // The case sets output.snapshot_every = 0: the first and the last step only.
  std::size_t frames = 0;
  for (const auto& f : fs::directory_iterator(fs::path(o.out_dir) / "snapshots"))
    frames += f.path().filename().string().rfind("real_", 0) == 0;
  EXPECT_EQ(frames, 2u);
  EXPECT_TRUE(fs::is_regular_file(fs::path(o.out_dir) / "virtual.pvd"));
}

TEST(Snapshots, AboutAHundredFramesByDefault) {
  EXPECT_EQ(tsph::snapshots_every(tsph::OutputOptions{}, 50), 1);
  EXPECT_EQ(tsph::snapshots_every(tsph::OutputOptions{}, 100), 1);
  EXPECT_EQ(tsph::snapshots_every(tsph::OutputOptions{}, 101), 2);
  EXPECT_EQ(tsph::snapshots_every(tsph::OutputOptions{}, 12345), 124);
  tsph::OutputOptions given;
  given.snapshot_every = 0;
  EXPECT_EQ(tsph::snapshots_every(given, 12345), 0);

  const auto scene = tsph::parse_scene(PLATE, "plate.toml", {"time.end_s=0.1", "effects=[]"});
  tsph::RunOptions o;
  o.out_dir = out_dir("default_cadence").string();
  fs::remove_all(o.out_dir);
  const auto sum = tsph::run_scene(scene, o);
  ASSERT_EQ(sum.status, "ok") << sum.message;
  std::size_t frames = 0;
  for (const auto& f : fs::directory_iterator(fs::path(o.out_dir) / "snapshots"))
    frames += f.path().filename().string().rfind("real_", 0) == 0;
  const long every = tsph::snapshots_every(scene.output, sum.steps);
  std::printf("[ measured ] %ld steps, a snapshot every %ld: %zu frames\n", sum.steps, every,
              frames);
  EXPECT_GT(sum.steps, 1000);
  EXPECT_GE(frames, 91u);  // ⌈steps/100⌉ apart: 91 to 101 frames from 1000 steps on, and the last
  EXPECT_LE(frames, 102u);
}

}  // namespace
