// End to end: the paper's 1D cases (cases/*.toml, docs/method.md §9) through load_scene and
// run_scene, their output files, and the analytic errors in summary.json.
//
// Figures measured with this engine (double precision, Kokkos::OpenMP), and what bounds them:
//   shock bar, κ = 1.2, C = 1:        masked 1.8e-13 %, unmasked 10.0 %   (docs/method.md: 1e-13
//   / 10.0) vibrating bar, κ = 1.2, N = 201:  σ 2.869e-7 %, u 0.002037 %          (docs/method.md:
//   3e-7 / 0.002) vibrating bar, κ = 2.4, N = 51:   σ 0.0981 %,   u 0.1359 % (docs/method.md: 0.46
//   / 0.63) vibrating bar, float, N = 201:    σ 4.25e-5 %,  u 0.002035 % shock bar, C = 1.02:
//   diverges: stopped by the engine's runaway-energy guard at
//                                     step 90 (status "failed"); before that guard existed it ran
//                                     all 393 steps, status "ok", masked 1.46e11 %
// The runs are deterministic, so the bands below are not noise margins: a factor 1.5 either way
// around the measured figure lets a legitimate change of a second-order detail through (e.g. how
// the end particles fall back from FPM to Shepard) while a change of order, a lost boundary
// condition or a comparison against the wrong time falls outside. The lower bound matters too:
// an error that suddenly drops by orders of magnitude means the comparison became vacuous.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "csv_table.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/sif.hpp"
#include "tsph/stability.hpp"

namespace {

namespace fs = std::filesystem;

std::string case_path(const std::string& name) {
  return std::string(TSPH_SOURCE_DIR) + "/cases/" + name + ".toml";
}

/// Runs the scene into <build>/tests/cases_out/<dir> (emptied first) and returns summary.json,
/// after checking that every output file is there.
nlohmann::json run_case(const tsph::Scene& scene, const std::string& dir) {
  const fs::path out = fs::path(TSPH_BINARY_DIR) / "cases_out" / dir;
  fs::remove_all(out);
  tsph::RunOptions options;
  options.out_dir = out.string();
  const tsph::RunSummary summary = tsph::run_scene(scene, options);
  for (const char* f : {"probes.csv", "energy.csv", "snapshots.pvd", "summary.json"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << (out / f) << " is missing";
  std::size_t vtp = 0;
  if (fs::is_directory(out / "snapshots"))
    for (const auto& e : fs::directory_iterator(out / "snapshots"))
      vtp += e.path().extension() == ".vtp";
  // A failed run keeps what it had: the first snapshot at least; a finished one also the last.
  EXPECT_GE(vtp, summary.status == "ok" ? 2u : 1u)
      << "snapshots missing in " << (out / "snapshots");
  std::ifstream in(out / "summary.json");
  nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("status").get<std::string>(), summary.status);
  EXPECT_EQ(j.at("steps").get<long>(), summary.steps);
  return j;
}

double error(const nlohmann::json& summary, const std::string& key) {
  EXPECT_TRUE(summary.at("errors").contains(key)) << "summary.json has no errors." << key;
  return summary.at("errors").value(key, -1.0);
}

/// energy.csv of a run: columns t, kinetic, strain, total, boundary_work, the momenta.
tsph::testing::Table energy_rows(const std::string& dir, int dim = 1) {
  const auto t =
      tsph::testing::read_csv(fs::path(TSPH_BINARY_DIR) / "cases_out" / dir / "energy.csv");
  std::vector<std::string> names{"t", "kinetic", "strain", "total", "boundary_work", "momentum_x"};
  if (dim == 2) names.insert(names.end(), {"momentum_y", "angular_momentum"});
  EXPECT_EQ(t.names, names);
  EXPECT_GT(t.rows, 1u);
  return t;
}

/// Largest |E(t) − E(0) − W(t)| over the run, relative to the largest E: the energy balance
/// against the work of the boundary tractions (Solver::boundary_power).
double energy_imbalance(const tsph::testing::Table& e) {
  const auto &total = e["total"], &work = e["boundary_work"];
  double worst = 0, scale = 0;
  for (std::size_t k = 0; k < total.size(); ++k) {
    worst = std::max(worst, std::abs(total[k] - total[0] - work[k]));
    scale = std::max(scale, total[k]);
  }
  return worst / scale;
}

/// measured/1.5 ≤ value ≤ 1.5·measured (see the header comment).
void expect_near_measured(double value, double measured, const std::string& what) {
  EXPECT_GE(value, measured / 1.5) << what;
  EXPECT_LE(value, measured * 1.5) << what;
}

TEST(Cases, ShockBarCompactIsExact) {
  const auto scene = tsph::load_scene(case_path("shock_bar"));
  const auto s = run_case(scene, "shock_bar");  // read back by output.vtk_readback_run
  ASSERT_EQ(s.at("status"), "ok") << s.at("message");
  EXPECT_EQ(s.at("steps"), 400);
  EXPECT_EQ(s.at("real_particles"), 101);
  EXPECT_EQ(s.at("virtual_particles"), 100);
  EXPECT_NEAR(s.at("simulated_time_s").get<double>(), 0.02, 1e-12);
  // κ = 1.2, C = 1 is exact on the grid; only the samples at the jumps score (docs/method.md §9).
  EXPECT_LT(error(s, "stress_at_end_masked"), 1e-6);
  const double unmasked = error(s, "stress_at_end");
  EXPECT_GT(unmasked, 9.5);
  EXPECT_LT(unmasked, 10.5);
  // The work of the driven end, W = ∫ (σn)·v dt, against the exact ρ c v0² T = 1e5 J/m² of a
  // pulse v0 = 10 m/s for T = 2.5 ms into ρc = 4e5 kg/(m² s). Measured: W = 98000 (the
  // trapezoid rule in time gives the pulse's switching on and off half a step each), E(T) =
  // 99000, largest |E − E(0) − W| / E 0.51 %.
  const auto e = energy_rows("shock_bar");
  std::cout << "[ measured ] shock bar: W " << e["boundary_work"].back() << ", E " << e["total"].back()
            << ", max |E - E0 - W| / E " << energy_imbalance(e) << "\n";
  EXPECT_NEAR(e["boundary_work"].back() / 1e5, 1.0, 0.03);
  EXPECT_NEAR(e["total"].back() / 1e5, 1.0, 0.015);
  EXPECT_LT(energy_imbalance(e), 0.01);
  // energy.csv's momentum: the pulse's impulse ρ c v0 T = 1e4 kg/(m s) per m² is the bar's
  // momentum once the pulse is in and until it reaches the fixed end (T = 2.5 ms < t < L/c = 5 ms).
  const auto &t = e["t"], &p = e["momentum_x"];
  double worst = 0;
  int rows = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] > 3e-3 && t[k] < 4.5e-3) {
      worst = std::max(worst, std::abs(p[k] / 1e4 - 1));
      ++rows;
    }
  std::cout << "[ measured ] shock bar: |p / (rho c v0 T) - 1| <= " << worst << " on 3-4.5 ms\n";
  EXPECT_GT(rows, 10);
  EXPECT_LT(worst, 1e-3);
}

TEST(Cases, ShockBarAboveCourantOneIsRefused) {
  // docs/method.md §7: for κ < 1.5 the amplification factor exceeds 1 for any C > 1. The engine
  // refuses such a scene before it writes anything, naming the key and the limit.
  const auto scene = tsph::load_scene(case_path("shock_bar"), {"time.courant=1.02"});
  const fs::path out = fs::path(TSPH_BINARY_DIR) / "cases_out" / "shock_bar_refused";
  fs::remove_all(out);
  tsph::RunOptions o;
  o.out_dir = out.string();
  try {
    tsph::run_scene(scene, o);
    FAIL() << "C = 1.02 at κ = 1.2 was not refused";
  } catch (const tsph::SceneError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("time.courant"), std::string::npos) << m;
    EXPECT_NE(m.find("allow_unstable"), std::string::npos) << m;
    EXPECT_NE(m.find("1.02"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(out)) << "a refused run must write nothing";
  // At the limit itself (C = 1) the scene runs: ShockBarCompactIsExact.
}

TEST(Cases, ShockBarAboveCourantOneDivergesWhenAllowed) {
  // With allow_unstable = true the run goes ahead and diverges. Measured: the runaway-energy
  // guard stops it at step 90 of 393 (total energy 1.78e6 J/m² against the bound 1.0e6 = 10 ×
  // (E(0) + the work done by the driven end so far); with the earlier velocity-scale bound,
  // 1e5 × the body's kinetic energy at 10 m/s, at step 140, 2.0e9 J/m²); a run that goes to the
  // end must instead show the divergence in its errors.
  const auto scene =
      tsph::load_scene(case_path("shock_bar"), {"time.courant=1.02", "allow_unstable=true"});
  const auto s = run_case(scene, "shock_bar_c1.02");
  std::cout << "[ measured ] shock bar C = 1.02: " << s.at("status").get<std::string>()
            << " at step " << s.at("steps").get<long>() << "\n";
  if (s.at("status") == "failed") {
    EXPECT_LT(s.at("steps").get<long>(), 393) << "failed, yet ran to the end";
    EXPECT_NE(s.at("message").get<std::string>().find("work done by the boundaries"),
              std::string::npos)
        << s.at("message");
  } else {
    EXPECT_EQ(s.at("status"), "ok");
    EXPECT_GT(error(s, "stress_at_end_masked"), 1e6) << "C = 1.02 should diverge";
    EXPECT_GT(error(s, "stress_at_end"), 1e6);
  }
}

TEST(Cases, CrackHalfModelBothExtractions) {
  // Mode-I crack, half model at 0.05 m, κ = 1.4 (cases/crack_half.toml), against 2 × Freund on
  // [1.5, 3] t_c. Measured: stress fit 1.553 % (max 8.73 %), J integral 0.215 % (max 0.468 %);
  // max |K|/(σ0√H) before 0.95 t_c: 0.0493 (fit) and 0.0139 (J). Bounds: the target's 5 % for the
  // fit; 1 % for J (five times its figure: it must stay the better extraction) and 0.05 before t_c.
  const auto scene = tsph::load_scene(case_path("crack_half"), {"output.snapshot_every=0"});
  const fs::path out = fs::path(TSPH_BINARY_DIR) / "cases_out" / "crack_half";
  tsph::RunOptions o;
  o.out_dir = out.string();
  tsph::run_scene(scene, o);
  std::ifstream in(out / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  ASSERT_TRUE(fs::is_regular_file(out / "sif.csv"));
  ASSERT_EQ(s.at("status"), "ok") << s.at("message");
  EXPECT_LT(error(s, "K_normalised"), 5.0);
  EXPECT_LT(error(s, "K_J_normalised"), 1.0);
  EXPECT_LT(error(s, "K_J_normalised"), error(s, "K_normalised"));
  EXPECT_LT(s.at("extra").at("K_J_before_0.95tc_max_abs").get<double>(), 0.05);
  // Energy balance against the work of the load on the crack face: measured largest
  // |E − E(0) − W| / E 0.25 % (E(3.3 t_c) = 5.61e7 J/m, W = 5.61e7).
  const auto e = energy_rows("crack_half", 2);
  std::cout << "[ measured ] crack half model: W " << e["boundary_work"].back() << ", E " << e["total"].back()
            << ", max |E - E0 - W| / E " << energy_imbalance(e) << "\n";
  EXPECT_GT(e["boundary_work"].back(), 0.9 * e["total"].back());
  EXPECT_LT(energy_imbalance(e), 0.01);
}

TEST(Cases, CrackHalfModelMovingParticlesWithFieldAdvection) {
  // The half model with moving particles and Jaumann. With the particles moved by their own
  // velocities (docs/method.md §6) the mouth's corner particle drifts up the left edge until, at
  // step 107 of 147, its correction matrix has 2 virtual neighbours: the run stops, says so, and
  // advises time.advection = "field". With it the run completes: measured stress fit 1.838 %,
  // J integral 0.583 % from 2 × Freund (fixed particles: 1.553 %, 0.215 %); the faces and the
  // loaded edge turn by more than a degree in their x/y frames, which the run warns of.
  // (Not run_case: the crack writes no probes.csv.)
  const auto run = [](const std::string& dir, const std::vector<std::string>& sets) {
    std::vector<std::string> all = {"output.snapshot_every=0",
                                    "effects=[\"moving-particles\",\"jaumann\"]"};
    all.insert(all.end(), sets.begin(), sets.end());
    const fs::path out = fs::path(TSPH_BINARY_DIR) / "cases_out" / dir;
    fs::remove_all(out);
    tsph::RunOptions o;
    o.out_dir = out.string();
    tsph::run_scene(tsph::load_scene(case_path("crack_half"), all), o);
    std::ifstream in(out / "summary.json");
    return nlohmann::json::parse(in);
  };
  const nlohmann::json own = run("crack_half_moving", {});
  ASSERT_EQ(own.at("status"), "failed");
  const std::string m = own.at("message");
  EXPECT_NE(m.find("correction matrix"), std::string::npos) << m;
  EXPECT_NE(m.find("time.advection = \"field\""), std::string::npos) << m;
  const nlohmann::json field = run("crack_half_moving_field", {"time.advection=\"field\""});
  ASSERT_EQ(field.at("status"), "ok") << field.at("message");
  std::cout << "[ measured ] crack half model, moving particles, field advection: K "
            << error(field, "K_normalised") << " %, K_J " << error(field, "K_J_normalised")
            << " %\n";
  EXPECT_LT(error(field, "K_normalised"), 5.0);
  EXPECT_LT(error(field, "K_J_normalised"), 1.0);
  bool warned = false;
  for (const auto& w : field.at("warnings"))
    warned = warned || w.get<std::string>().find("has turned by") != std::string::npos;
  EXPECT_TRUE(warned) << field.at("warnings");
}

TEST(Cases, CrackAlongYIsTheCrackAlongXTurned) {
  // tests/scenes/crack_along_{x,y}.toml: one problem, turned by 90°. The fields agree to
  // round-off (K_J, the opening velocity); the stress fit's window [0.1, 0.3) m must select the
  // same particles although their positions round differently along x and along y (before the
  // window had a tolerance, 0.3 m was out along y and in along x: K 2.3051 against 2.3745).
  tsph::testing::Table sif[2];
  for (const char* axis : {"x", "y"}) {
    const std::string dir = std::string("crack_along_") + axis;
    const auto scene = tsph::load_scene(std::string(TSPH_SOURCE_DIR) + "/tests/scenes/" + dir +
                                        ".toml");
    const fs::path out = fs::path(TSPH_BINARY_DIR) / "cases_out" / dir;
    fs::remove_all(out);
    tsph::RunOptions o;
    o.out_dir = out.string();
    const auto s = tsph::run_scene(scene, o);
    ASSERT_EQ(s.status, "ok") << s.message;
    sif[axis[0] - 'x'] = tsph::testing::read_csv(out / "sif.csv");
  }
  ASSERT_EQ(sif[0].rows, sif[1].rows);
  ASSERT_GT(sif[0].rows, 50u);
  // Largest difference over the run, relative to the largest |value| of the run.
  const auto differ = [&](const char* column) {
    double d = 0, scale = 0;
    for (std::size_t k = 0; k < sif[0].rows; ++k) {
      d = std::max(d, std::abs(sif[0][column][k] - sif[1][column][k]));
      scale = std::max(scale, std::abs(sif[0][column][k]));
    }
    return d / scale;
  };
  const double worst_k = differ("K"), worst_j = differ("K_J"), worst_open = differ("opening_velocity");
  std::cout << "[ measured ] crack along x against along y: K " << worst_k << ", K_J " << worst_j
            << ", opening velocity " << worst_open << " (largest difference / largest value); at "
            << "the end K/(σ0√H) " << sif[0]["K_normalised"].back() << ", opening velocity "
            << sif[0]["opening_velocity"].back() << " m/s\n";
  EXPECT_GT(sif[0]["opening_velocity"].back(), 0);  // > 0: the faces separate
  EXPECT_LT(worst_k, 1e-9);
  EXPECT_LT(worst_j, 1e-9);
  EXPECT_LT(worst_open, 1e-9);
  EXPECT_GT(sif[0]["K_normalised"].back(), 1.0);  // the crack is loaded and opens
}

TEST(Cases, StressFitWindowIsHalfOpenAtEverySpacing) {
  // sif.window_m = [0.2, 0.6) m: r0 in, r1 out (to within 1e-6 Δx) at the spacings the docs use,
  // so 0.4 / Δx fit points. Before the tolerance the rounding of x alone gave these points (the
  // K series of `./tsph study paper` came out the same with it); along y it did not
  // (CrackAlongYIsTheCrackAlongXTurned).
  for (const char* name : {"crack_half", "crack_model_f"})
    for (const double dx : {0.1, 0.05, 0.025, 0.0125}) {
      const auto base = tsph::load_scene(case_path(name));
      const long nx = std::lround(base.particles.size[0] / dx) + 1;
      const long ny = std::lround(base.particles.size[1] / dx) + 1;
      const auto scene = tsph::load_scene(
          case_path(name), {"particles.count=[" + std::to_string(nx) + "," + std::to_string(ny) + "]"});
      const tsph::SifSampler sif(scene, tsph::build_initial_state(scene));
      EXPECT_EQ(sif.fit_points(), std::size_t(std::lround(0.4 / dx))) << name << " at " << dx;
    }
}

TEST(Cases, GuardIntervalComesFromTheScene) {
  // output.guard_every sets the steps between blow-up checks: the diverging C = 1.02 run (caught
  // at step 90 with the default 10) is caught at a multiple of 50 with guard_every = 50.
  const auto scene = tsph::load_scene(
      case_path("shock_bar"),
      {"time.courant=1.02", "allow_unstable=true", "output.guard_every=50"});
  EXPECT_EQ(scene.output.guard_every, 50);
  EXPECT_EQ(tsph::load_scene(case_path("shock_bar")).output.guard_every, 10);
  const auto s = run_case(scene, "shock_bar_guard50");
  ASSERT_EQ(s.at("status"), "failed");
  EXPECT_EQ(s.at("steps").get<long>() % 50, 0) << s.at("steps");
  EXPECT_THROW(tsph::load_scene(case_path("shock_bar"), {"output.guard_every=-1"}),
               tsph::SceneError);
}

TEST(Cases, GuardFallsBackWhereBoundaryWorkIsIncomplete) {
  // A particle driven inside the body does work that the outline's W(t) does not see: the run
  // says so and the runaway guard keeps the velocity-scale bound instead of 10 (E(0) + W⁺),
  // which this legitimate run would cross: its outline does no work at all, while the particle
  // pulled at 0.1 m/s through the plate's middle raises the energy from E(0) = 8.3e-3 J/m (its
  // own kinetic energy) to 0.196 J/m at 20 ms (23.5 E(0)). Status ok, warning issued.
  std::ifstream in(std::string(TSPH_SOURCE_DIR) + "/cases/stability/plane_wave.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text += R"(
[[boundary]]
name = "driven_inside"
where = { box_m = [0.49, 0.09, 0.51, 0.11] }
velocity_y = 0.1
)";
  // The left edge held still: only the inside particle does work.
  const std::string pulse = "velocity_x = { step = 1.0, from_s = 0.0, to_s = 1.0e-3 }";
  ASSERT_NE(text.find(pulse), std::string::npos);
  text.replace(text.find(pulse), pulse.size(), "velocity_x = 0.0");
  const auto scene = tsph::parse_scene(text, "plane_wave_driven_inside.toml", {"time.end_s=0.02"});
  const auto s = run_case(scene, "plane_wave_driven_inside");
  ASSERT_EQ(s.at("status"), "ok") << s.at("message");
  bool warned = false;
  for (const auto& w : s.at("warnings")) warned = warned || w.get<std::string>().find("inside the body") != std::string::npos;
  EXPECT_TRUE(warned) << s.at("warnings");
  const auto e = energy_rows("plane_wave_driven_inside", 2);
  for (std::size_t k = 0; k < e.rows; ++k)
    EXPECT_NEAR(e["boundary_work"][k], 0.0, 1e-12 * e["total"].back()) << "t = " << e["t"][k];
  EXPECT_GT(e["total"].back(), 10 * e["total"].front()) << "the inside particle did no work?";
  std::cout << "[ measured ] driven inside: E(end) " << e["total"].back() << ", E(0) " << e["total"].front()
            << "\n";
}

TEST(Cases, StableCourantLimits) {
  // The measured limits of docs/results/stability/stability.md at tabulated κ, interpolated
  // between.
  EXPECT_DOUBLE_EQ(tsph::stable_courant(1, 1.2), 1.0);
  EXPECT_DOUBLE_EQ(tsph::stable_courant(1, 2.4), 1.02);
  EXPECT_NEAR(tsph::stable_courant(2, 2.2), 0.5 * (1.0 + 0.8313), 1e-12);
  EXPECT_DOUBLE_EQ(tsph::stable_courant(2, 1.2), 0.9187);
  EXPECT_EQ(tsph::stable_courant(2, 3.0), 0.0);
  const auto s = tsph::load_scene(case_path("shock_bar"),
                                  {"time.courant=1.0", "kernel.support_ratio=2.4"});
  EXPECT_NO_THROW(tsph::check_courant(s, 1.02));
  EXPECT_THROW(tsph::check_courant(s, 1.05), tsph::SceneError);
  const auto wide = tsph::load_scene(case_path("shock_bar"), {"kernel.support_ratio=3.6"});
  EXPECT_THROW(tsph::check_courant(wide, 0.1), tsph::SceneError);
  const auto allowed = tsph::load_scene(case_path("shock_bar"),
                                        {"kernel.support_ratio=3.6", "allow_unstable=true"});
  EXPECT_NO_THROW(tsph::check_courant(allowed, 2.0));
}

TEST(Cases, RunawayAdviceFollowsTheCourantNumber) {
  // The runaway guard's advice (stability.hpp): above the limit lower C; below half of it raise
  // C (a small time step is then the likelier cause); in between say neither is sure.
  const auto s = tsph::load_scene(case_path("shock_bar"), {"kernel.support_ratio=2.4"});
  const std::string above = tsph::runaway_advice(s, 1.1), well_below = tsph::runaway_advice(s, 0.3),
                    near = tsph::runaway_advice(s, 0.8);
  EXPECT_NE(above.find("C = 1.1 is above the measured stable limit 1.02"), std::string::npos)
      << above;
  EXPECT_NE(above.find("lower time.courant"), std::string::npos) << above;
  EXPECT_NE(well_below.find("C = 0.3 is well below"), std::string::npos) << well_below;
  EXPECT_NE(well_below.find("Raise time.courant"), std::string::npos) << well_below;
  EXPECT_NE(near.find("C = 0.8 is below the measured stable limit 1.02"), std::string::npos)
      << near;
  EXPECT_EQ(near.find("Raise time.courant"), std::string::npos) << near;
  const auto wide = tsph::load_scene(case_path("shock_bar"), {"kernel.support_ratio=3.6"});
  EXPECT_NE(tsph::runaway_advice(wide, 0.3).find("No Courant number was measured stable"),
            std::string::npos);
  EXPECT_NE(tsph::runaway_advice(wide, 0.3).find("lower kernel.support_ratio"), std::string::npos);
}

TEST(Cases, VibratingBarCompact) {
  const auto scene = tsph::load_scene(case_path("vibrating_bar"));
  const auto s = run_case(scene, "vibrating_bar");
  ASSERT_EQ(s.at("status"), "ok") << s.at("message");
  EXPECT_EQ(s.at("steps"), 100);
  expect_near_measured(error(s, "stress"), 2.869e-7, "σ error, N = 201, κ = 1.2 (%)");
  expect_near_measured(error(s, "displacement"), 2.037e-3, "u error, N = 201, κ = 1.2 (%)");
  // Fixed ends (v = 0): the boundaries do no work, exactly; the energy stays E(0) (measured
  // largest |E − E(0)| / E 4.7e-9 over the 100 steps).
  const auto e = energy_rows("vibrating_bar");
  std::cout << "[ measured ] vibrating bar: max |E - E0 - W| / E " << energy_imbalance(e) << "\n";
  for (std::size_t k = 0; k < e.rows; ++k) EXPECT_EQ(e["boundary_work"][k], 0.0) << "t = " << e["t"][k];
  EXPECT_LT(energy_imbalance(e), 1e-7);
}

TEST(Cases, VibratingBarWideSupportCoarse) {
  // docs/method.md §9 quotes 0.46 / 0.63 % for κ = 2.4, N = 51 with linear-exact f_I. This engine
  // and the independent serial reference (tests/reference) both give the smaller 0.098 / 0.136 %;
  // the figures here are the engine's, and the discrepancy with docs/method.md is for its owner.
  const auto scene = tsph::load_scene(case_path("vibrating_bar"),
                                      {"particles.count=[51]", "kernel.support_ratio=2.4"});
  const auto s = run_case(scene, "vibrating_bar_51_k2.4");
  ASSERT_EQ(s.at("status"), "ok") << s.at("message");
  expect_near_measured(error(s, "stress"), 0.0981, "σ error, N = 51, κ = 2.4 (%)");
  expect_near_measured(error(s, "displacement"), 0.1359, "u error, N = 51, κ = 2.4 (%)");
}

TEST(Cases, VibratingBarFloat) {
  // Single precision: the σ error of the double run (2.9e-7 %) is far below float round-off, so
  // the float run measures round-off: 4.25e-5 % = 4e-7 relative, about 7 float epsilons. The
  // bound, 1e-3 % = 1e-5 relative (about 170 epsilons over 100 steps), leaves room for
  // reordering and FMA but not for a lost digit-order. The displacement error is still the
  // discretisation's (0.002035 % vs 0.002037 % in double): same band as the double run.
  const auto scene = tsph::load_scene(case_path("vibrating_bar"), {"precision=\"float\""});
  ASSERT_EQ(scene.precision, tsph::Precision::Float);
  const auto s = run_case(scene, "vibrating_bar_float");
  ASSERT_EQ(s.at("status"), "ok") << s.at("message");
  EXPECT_LT(error(s, "stress"), 1e-3);
  EXPECT_GT(error(s, "stress"), 0);
  expect_near_measured(error(s, "displacement"), 2.037e-3, "u error, float (%)");
}

TEST(Cases, TipStressFilterInTheFitWindowIsWarned) {
  // A stress filter whose radius reaches into the stress fit's window: said in the summary. Model F
  // (0.1 m): R = 3Δx = 0.3 m against the window from 0.2 m; the half model (0.05 m): 0.15 m, silent.
  auto warned = [](const std::string& scene, std::vector<std::string> sets) {
    sets.push_back("time.end_s=2e-5");
    const fs::path out = fs::path(TSPH_BINARY_DIR) / "cases_out" / "tip_filter_warning";
    fs::remove_all(out);
    tsph::RunOptions options;
    options.out_dir = out.string();
    const tsph::RunSummary s = tsph::run_scene(tsph::load_scene(case_path(scene), sets), options);
    EXPECT_EQ(s.status, "ok") << s.message;
    for (const auto& w : s.warnings)
      if (w.find("reaches into the stress fit's window") != std::string::npos) return true;
    return false;
  };
  const std::vector<std::string> filter = {"tip_filter.radius_spacings=3",
                                           "tip_filter.fields=\"both\"",
                                           "tip_filter.stress_increment=true"};
  EXPECT_TRUE(warned("stability/crack_model_f_10tc", filter));
  EXPECT_FALSE(warned("stability/crack_half_10tc", filter));
  EXPECT_FALSE(warned("stability/crack_model_f_10tc", {"tip_filter.radius_spacings=3"}))
      << "a velocity filter does not smooth the stress the fit reads";
}

}  // namespace
