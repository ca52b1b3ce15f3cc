// Stability suite, part 1 (cases/stability/*.toml): long runs, uneven particles, the strong
// shock with moving particles, and the Mode-I crack tip over 10 t_c. Each test asserts on a
// measured quantity; where the method has a known failure mode a second test shows that the
// failure happens and is detected. The figures in the comments were measured with this engine
// (double precision, Kokkos::OpenMP; the runs are deterministic, and gather-only kernels make
// them independent of the thread count) and are reproduced by `./tsph study stability`
// (docs/results/stability/stability.md).
//
// "Energy put in" E_in: the largest total energy (kinetic + strain, docs/method.md §1) up to the
// end of the loading (the end of a velocity pulse plus the step that straddles it; t = 0 for an
// initial value problem). Stable = the total energy never exceeds E_in afterwards by more than a
// stated tolerance; for a constant traction load (the crack) the bound is the work it has done.
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "csv_table.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/sif.hpp"
#include "tsph/solver.hpp"

namespace {

namespace fs = std::filesystem;
using Exec = Kokkos::DefaultExecutionSpace;

std::string scene_path(const std::string& name) {
  return std::string(TSPH_SOURCE_DIR) + "/cases/stability/" + name + ".toml";
}

using tsph::testing::read_csv;
using tsph::testing::Table;

tsph::RunSummary run(const tsph::Scene& scene, const std::string& dir) {
  tsph::RunOptions o;
  o.out_dir = (fs::path(TSPH_BINARY_DIR) / "stability_out" / dir).string();
  fs::remove_all(o.out_dir);
  return tsph::run_scene(scene, o);
}

fs::path out_dir(const std::string& dir) {
  return fs::path(TSPH_BINARY_DIR) / "stability_out" / dir;
}

/// E_in (the largest total energy up to t_load) and the largest total energy after it.
struct EnergyGrowth {
  double e_in = 0, max_after = 0, end = 0;
  double ratio() const { return max_after / e_in; }
};

EnergyGrowth energy_growth(const Table& e, double t_load) {
  EnergyGrowth g;
  const auto& t = e["t"];
  const auto& tot = e["total"];
  for (std::size_t k = 0; k < t.size(); ++k)
    (t[k] <= t_load ? g.e_in : g.max_after) =
        std::max(t[k] <= t_load ? g.e_in : g.max_after, tot[k]);
  g.end = tot.back();
  return g;
}

// ---- Long runs: the vibrating bar for 100 periods -------------------------------------------

/// Modal energies of a fixed-fixed bar: mode n has v ∝ sin(nπx/L), σ ∝ cos(nπx/L); with the
/// particle volumes as quadrature weights the energy of mode n is ¼ρL a_n² + ¼L b_n²/E.
struct Modes {
  double first = 0;   // energy in mode 1, the one the initial condition excites
  double others = 0;  // the sum over modes 2 … N−1
  double total = 0;   // kinetic + strain (solver.energy())
};

template <class S>
Modes modal_energies(const S& solver, const tsph::Scene& scene) {
  const double L = scene.particles.size[0], rho = scene.material.density;
  const double E = scene.material.youngs_modulus;
  auto h = solver.real().to_host();
  const std::size_t n = h.size();
  Modes m;
  for (std::size_t mode = 1; mode < n; ++mode) {
    double a = 0, b = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double x = h.position(0)(i) / L, w = h.volume()(i);
      a += 2 / L * w * h.velocity(0)(i) * std::sin(mode * M_PI * x);
      b += 2 / L * w * h.stress(0)(i) * std::cos(mode * M_PI * x);
    }
    const double e = 0.25 * rho * L * a * a + 0.25 * L * b * b / E;
    (mode == 1 ? m.first : m.others) += e;
  }
  const auto [k, s] = solver.energy();
  m.total = k + s;
  return m;
}

struct LongRun {
  double e0 = 0, min_ratio = 1e300, max_ratio = 0;  // total energy / E(0) over the run
  double max_others = 0;                            // largest higher-mode energy / E(0)
  std::vector<double> others;                       // higher-mode energy / E(0) per 10 periods
};

LongRun vibrating_bar(double kappa, double courant, int periods) {
  const auto scene = tsph::load_scene(
      scene_path("vibrating_bar_long"),
      {"kernel.support_ratio=" + std::to_string(kappa), "time.courant=" + std::to_string(courant),
       "time.end_s=" + std::to_string(periods * std::sqrt(2.0))});
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  tsph::Solver<1, double, tsph::EffectSet<tsph::effect::none>, Exec> solver(scene, init, dt);
  const long steps = std::lround(scene.time.end / dt);
  const long per_period = std::lround(std::sqrt(2.0) / dt);
  LongRun r;
  r.e0 = modal_energies(solver, scene).total;
  for (long k = 1; k <= steps; ++k) {
    solver.step();
    if (k % 10 == 0 || k == steps) {
      const auto [kin, str] = solver.energy();
      r.min_ratio = std::min(r.min_ratio, (kin + str) / r.e0);
      r.max_ratio = std::max(r.max_ratio, (kin + str) / r.e0);
    }
    if (k % (10 * per_period) == 0 || k == steps) {
      const Modes m = modal_energies(solver, scene);
      r.others.push_back(m.others / r.e0);
      r.max_others = std::max(r.max_others, m.others / r.e0);
    }
  }
  return r;
}

TEST(LongRun, VibratingBarCompact100Periods) {
  // κ = 1.2, C = 0.9, N = 51, 11112 steps. Measured: E/E(0) decays monotonically to 0.99336
  // (Lax–Wendroff dissipation of the first mode, 0.66 % in 100 periods) and never exceeds 1
  // (max 1.0 exactly, the initial sample); energy outside the first mode ≤ 1.2e-29 E(0), i.e.
  // round-off: no mode grows. Bounds: E ≤ (1 + 1e-9) E(0) (no growth at all), E ≥ 0.99 E(0)
  // (1.5 × the measured loss), higher modes ≤ 1e-20 E(0).
  const LongRun r = vibrating_bar(1.2, 0.9, 100);
  EXPECT_LE(r.max_ratio, 1 + 1e-9);
  EXPECT_GE(r.min_ratio, 0.99);
  EXPECT_LT(r.min_ratio, 0.999) << "no dissipation at C = 0.9: the run did not happen?";
  EXPECT_LE(r.max_others, 1e-20);
}

TEST(LongRun, VibratingBarWideSupport100Periods) {
  // κ = 2.4 (the general 2D support), C = 0.9, N = 51. Measured: the total energy *grows*,
  // linearly in time, by 2.25e-5 E(0) per period: E/E(0) max 1.00225 after 100 periods (1.0091
  // after 400). The growth is in the first mode (energy outside it stays ≈ 1.6e-7 E(0) and does
  // not grow between 100 and 400 periods); the interior scheme is stable up to C = 1.392
  // (docs/method.md §7), so it comes from the fixed ends. Bound: E ≤ 1.0035 E(0) (1.5 × the
  // measured growth), higher modes ≤ 1e-6 E(0) (6 × measured).
  const LongRun r = vibrating_bar(2.4, 0.9, 100);
  EXPECT_LE(r.max_ratio, 1.0035);
  EXPECT_GE(r.min_ratio, 0.999);
  EXPECT_LE(r.max_others, 1e-6);
}

TEST(LongRun, WideSupportInsideVonNeumannLimitIsCaught) {
  // Failure shown: with fixed ends, κ = 2.4 is not stable up to its 1D von Neumann limit 1.392
  // (docs/method.md §7, an infinite lattice). Measured, N = 51: at C = 1.0 the energy outside the
  // first mode grows exponentially (2.5e-8 E(0) at 100 periods, 1.4e-6 at 200, 4.2e-3 at 400, mode
  // 7, about 4e-4 per step; `./tsph study stability`, long_run_energy.csv); at C = 1.2 the energy
  // guard (energy created beyond 25 % of E(0); the fixed ends do no work) stops the run at step
  // 1110 (the earlier tenfold bound: 1300). Asserted:
  // C = 1.2 fails (status "failed", guard message) within 100 periods (8334 steps).
  // allow_unstable: the engine refuses C above its measured limit (1.02 at κ = 2.4).
  const auto scene = tsph::load_scene(
      scene_path("vibrating_bar_long"),
      {"kernel.support_ratio=2.4", "time.courant=1.2", "allow_unstable=true"});
  const auto s = run(scene, "vibrating_bar_k2.4_c1.2");
  std::printf("[ measured ] vibrating bar κ = 2.4, C = 1.2: %s at step %ld\n", s.status.c_str(),
              s.steps);
  EXPECT_EQ(s.status, "failed");
  EXPECT_NE(s.message.find("runaway energy"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("above the measured stable limit"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("lower time.courant"), std::string::npos) << s.message;
  EXPECT_LT(s.steps, 8334);
}

TEST(SmallCourant, BreathingDiskRunsAwayWhenTheTimeStepIsSmall) {
  // Failure shown: a growing mode at a small Courant number. The disk of the rotation case (rings
  // 5, κ = 1.8, its traction-free rim) at rest in space, breathing (v = 10 s⁻¹ · x, σ = 0), fixed
  // particles, over 0.314 s (about 1700 radial transits): stable at C = 0.8 (the measured limit
  // for κ = 1.8 in 2D is 0.9725), but at C = 0.1 a mode next to r = 0.4 m grows until the
  // energy guard stops the run: the energy created since the lowest E − W (step 31500) reaches
  // 25 % of E(0) at step 38970, t = 0.1389 s (the earlier tenfold bound: step 50080). With moving
  // particles, C = 0.2 runs away too
  // (docs/results/stability/stability.md, small Courant numbers). The guard then advises raising C.
  const std::vector<std::string> common{
      "particles.rings=5", "effects=[]", "time.end_s=0.31416",
      "initial.velocity_x={ linear = [0.0, 10.0, 0.0] }",
      "initial.velocity_y={ linear = [0.0, 0.0, 10.0] }"};
  auto with = [&](const std::string& courant) {
    auto ov = common;
    ov.push_back("time.courant=" + courant);
    return tsph::load_scene(scene_path("spinning_disk"), ov);
  };
  const auto ok = run(with("0.8"), "disk_breathing_c0.8");
  std::printf("[ measured ] breathing disk C = 0.8: %s, %ld steps\n", ok.status.c_str(), ok.steps);
  EXPECT_EQ(ok.status, "ok") << ok.message;
  const auto bad = run(with("0.1"), "disk_breathing_c0.1");
  std::printf("[ measured ] breathing disk C = 0.1: %s at step %ld: %s\n", bad.status.c_str(),
              bad.steps, bad.message.c_str());
  EXPECT_EQ(bad.status, "failed");
  EXPECT_NE(bad.message.find("runaway energy"), std::string::npos) << bad.message;
  EXPECT_NE(bad.message.find("well below the measured stable limit"), std::string::npos)
      << bad.message;
  EXPECT_NE(bad.message.find("Raise time.courant"), std::string::npos) << bad.message;
}

// ---- Uneven particles -----------------------------------------------------------------------

TEST(UnevenParticles, GradedShockBar) {
  // The paper's non-uniform bar (docs/method.md §9): x = L[ξ + (0.3/2π) sin 2πξ], C = 1 on the
  // smallest spacing (Δt = 3.5e-5 s, 572 steps). Measured: status ok; E_in = 98224 J/m², largest
  // energy afterwards 0.99696 E_in; at x = 0.44 m the plateau mean over [t_a + 0.5, t_a + 2] ms
  // is −4 MPa × (1 − 0.41 %) (docs/method.md: within 2 %), the largest |σ| over 0–20 ms is 21.65 %
  // above 4 MPa (docs/method.md: about 21 %; 16.6 % during the first pass). Bounds: energy ≤ E_in
  // (+1e-9: a uniform C = 1 run keeps exactly E_in); plateau mean within 2 % (docs/method.md's
  // figure); overshoot ≤ 25 % and ≥ 10 % (a smeared, over-dissipated front or a comparison at
  // the wrong probe scores lower; growing oscillations higher; grading = 0 scores 2e-14 %).
  const auto scene = tsph::load_scene(scene_path("shock_bar_graded"));
  const auto s = run(scene, "shock_bar_graded");
  ASSERT_EQ(s.status, "ok") << s.message;
  const auto g =
      energy_growth(read_csv(out_dir("shock_bar_graded") / "energy.csv"), 2.5e-3 + s.dt_s);
  EXPECT_LE(g.ratio(), 1.0 + 1e-9);
  EXPECT_GT(g.e_in, 0.95e5);  // the pulse puts in 1e5 J/m² (docs/method.md §9); measured 98224
  const auto p = read_csv(out_dir("shock_bar_graded") / "probes.csv");
  const double s0 = 4e6, ta = 0.44 / 200.0;
  double sum = 0, peak = 0;
  int n = 0;
  for (std::size_t k = 0; k < p["t"].size(); ++k) {
    const double t = p["t"][k], sx = p["x044.stress_xx"][k];
    peak = std::max(peak, std::abs(sx));
    if (t > ta + 0.5e-3 && t < ta + 2.0e-3) sum += sx, ++n;
  }
  ASSERT_GT(n, 20);
  EXPECT_NEAR(sum / n / -s0, 1.0, 0.02);
  EXPECT_LE(peak / s0 - 1, 0.25);
  EXPECT_GE(peak / s0 - 1, 0.10);
}

struct PlaneWave {
  tsph::RunSummary summary;
  EnergyGrowth energy;
  double overshoot = 0;  // largest |σ_xx| at the probe / ρ c_d v0 − 1
};

PlaneWave plane_wave(const std::vector<std::string>& overrides, const std::string& dir) {
  const auto scene = tsph::load_scene(scene_path("plane_wave"), overrides);
  PlaneWave r;
  r.summary = run(scene, dir);
  if (r.summary.status != "ok") return r;
  r.energy = energy_growth(read_csv(out_dir(dir) / "energy.csv"), 1e-3 + 1.5 * r.summary.dt_s);
  const auto p = read_csv(out_dir(dir) / "probes.csv");
  const double s0 = scene.material.density * scene.material.wave_speed() * 1.0;
  for (double sx : p["mid.stress_xx"]) r.overshoot = std::max(r.overshoot, std::abs(sx) / s0 - 1);
  return r;
}

TEST(UnevenParticles, JitteredPlate) {
  // The 2D plane wave on particles jittered by 10 % and 20 % of the spacing (seed 1), κ = 2.4,
  // C = 0.8 on the smallest triangle edge. Measured (jitter 0 / 0.1 / 0.2): largest energy after
  // the pulse 1.00064 / 0.99843 / 0.99389 E_in; overshoot of σ_xx at the probe over the plateau
  // ρ c_d v0 = 438 kPa 20.4 / 18.2 / 16.1 % (the regular lattice's own Gibbs overshoot is the
  // largest: jitter does not make the oscillation worse). Bounds: energy ≤ 1.01 E_in (the
  // regular lattice's 0.064 % excess is the discrete energy not being exactly the scheme's
  // invariant), overshoot ≤ 25 %.
  for (const char* j : {"0.1", "0.2"}) {
    const auto r = plane_wave({std::string("particles.jitter=") + j}, std::string("plate_j") + j);
    ASSERT_EQ(r.summary.status, "ok") << "jitter " << j << ": " << r.summary.message;
    EXPECT_LE(r.energy.ratio(), 1.01) << "jitter " << j;
    EXPECT_LE(r.overshoot, 0.25) << "jitter " << j;
    EXPECT_GT(r.overshoot, 0.05) << "jitter " << j << ": no front reached the probe?";
  }
}

/// The first warning of `s` that starts with `prefix` ("" when none).
std::string warning(const tsph::RunSummary& s, const std::string& prefix) {
  for (const auto& w : s.warnings)
    if (w.rfind(prefix, 0) == 0) return w;
  return "";
}

TEST(UnevenParticles, JitteredPlateUnstableLayoutIsCaught) {
  // Failure shown: the same plate with seed 2 (jitter 0.1) is unstable at any Courant number
  // tried, growing exponentially next to the driven left edge. Before the energy guards this
  // 45.6 ms run ended "ok" with 3.6 E_in, and only a 0.2 s run tripped the tenfold bound (step
  // 670). Measured now: the gain (E − E(0) − W) / (E(0) + W⁺) passes 10 % at step 500 (12.8 %,
  // warned); at step 510 the energy created since the lowest E − W (step 320) is 29.5 % of
  // E(0) + W⁺ and the run stops, naming real particle 65 at (0, 0.2). When the instability is
  // cured, this test fails and should become a stability test.
  const auto s =
      run(tsph::load_scene(scene_path("plane_wave"), {"particles.jitter=0.1", "particles.seed=2"}),
          "plate_j0.1_seed2");
  EXPECT_EQ(s.status, "failed");
  EXPECT_NE(s.message.find("runaway energy"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("(the guard stops at 25 %)"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("plus the work done by the boundaries since by"), std::string::npos)
      << s.message;
  EXPECT_NE(s.message.find("largest at real particle"), std::string::npos) << s.message;
  EXPECT_NE(
      warning(s, "energy gain at step").find("the run stops if the energy it creates reaches 25 %"),
      std::string::npos);
}

TEST(EnergyGain, NearlyIncompressiblePlaneWaveIsStopped) {
  // The plane wave (plane_wave.toml, κ = 2.4) at C = 0.8, below the limit 0.8313 measured at
  // ν = 0.25, with ν = 0.45, 0.49 and 0.4999999: each gains energy it was not given,
  // exponentially. Before the energy-gain guard ν = 0.45 ended "ok" 84 % above E(0) + W and
  // ν = 0.4999999 gained 44 % in 0.1 ms, also "ok". Measured now: warned at step 720 / 750 / 1130
  // (10.5 / 10.3 / 10.2 %), stopped at step 780 / 850 / 1220 (created since the lowest E − W:
  // 27.4 / 27.2 / 25.3 % of E(0) + W⁺). The scene as
  // it is (ν = 0.25) gains at most 2.8 % (the discrete energy against the work, while the front
  // is in the strip) and completes with no warning.
  for (const char* nu : {"0.45", "0.49", "0.4999999"}) {
    const auto s =
        run(tsph::load_scene(scene_path("plane_wave"),
                             {std::string("material.poisson_ratio=") + nu, "time.courant=0.8"}),
            std::string("plane_wave_nu") + nu);
    std::printf("[ measured ] plane wave ν = %s: %s at step %ld\n", nu, s.status.c_str(), s.steps);
    EXPECT_EQ(s.status, "failed") << nu;
    EXPECT_NE(s.message.find("runaway energy"), std::string::npos) << s.message;
    EXPECT_FALSE(warning(s, "energy gain at step").empty()) << nu;
  }
  const auto ok = run(tsph::load_scene(scene_path("plane_wave")), "plane_wave_nu0.25");
  EXPECT_EQ(ok.status, "ok") << ok.message;
  EXPECT_TRUE(warning(ok, "energy gain").empty()) << warning(ok, "energy gain");
}

TEST(UnevenParticles, CompactStencilOnJitterIsRefused) {
  // κ = 1.2 reaches only nearest neighbours on a regular lattice; on a 10 % jittered one some
  // correction matrices are nearly singular, and the scheme was violently unstable (runaway
  // guard at step 10, total energy 9.4e27 J/m against the bound 6.6e14). Such a matrix is now
  // refused before the first step: det(M)/τ² below the floor (corrected_operators.hpp).
  const tsph::Scene scene = tsph::load_scene(scene_path("plane_wave"),
                                             {"particles.jitter=0.1", "kernel.support_ratio=1.2"});
  std::string m;
  try {
    run(scene, "plate_j0.1_k1.2");
  } catch (const tsph::SceneError& e) {
    m = e.what();
  }
  EXPECT_NE(m.find("badly conditioned"), std::string::npos) << m;
  EXPECT_NE(m.find("det(M)"), std::string::npos) << m;
  EXPECT_NE(m.find("kernel.support_ratio"), std::string::npos) << m;
  // A support that reaches farther on the same particles runs.
  const auto ok =
      plane_wave({"particles.jitter=0.1", "kernel.support_ratio=1.8"}, "plate_j0.1_k1.8");
  EXPECT_EQ(ok.summary.status, "ok") << ok.summary.message;
}

// ---- Strong shock: 5 % strain with moving particles -----------------------------------------

TEST(StrongShock, MovingParticlesNoCrossingNoNaN) {
  // v0 = 0.05 c, moving particles, C = 0.9 on the initial spacing, 889 steps (4 passes).
  // Every step: positions finite and strictly increasing. Measured: smallest spacing 0.88285 Δx
  // (the plateau's exact 0.95 Δx, less the Lax–Wendroff overshoot at the front, about 2.3 ×
  // the plateau strain), largest 1.03165 Δx (the tensile undershoot behind it); largest energy
  // after the pulse 0.99949 E_in. Bounds: smallest spacing in (0.8, 0.96) Δx (far from a
  // crossing at 0, and the compression must have happened), largest < 1.1 Δx, energy ≤ E_in.
  // The same bounds hold with time.advection = "field" (the particles moved by the velocity
  // field step 2 differentiates; scene.hpp). Measured with "field": smallest spacing 0.88243 Δx,
  // largest 1.00883 Δx (the positions no longer follow the tensile undershoot the virtual
  // velocities do not carry), energy after the pulse 0.99951 E_in.
  for (const char* advection : {"trapezoid", "field"}) {
    const auto scene = tsph::load_scene(scene_path("shock_bar_strong"),
                                        {std::string("time.advection=\"") + advection + "\""});
    const auto init = tsph::build_initial_state(scene);
    const double dt = tsph::scene_dt(scene, init);
    tsph::Solver<1, double, tsph::EffectSet<tsph::effect::moving_particles>, Exec> solver(scene,
                                                                                          init, dt);
    const long steps = std::lround(scene.time.end / dt);
    const double dx = scene.spacing();
    double min_gap = 1e300, max_gap = 0, e_in = 0, max_after = 0;
    bool finite = true;
    for (long k = 1; k <= steps; ++k) {
      solver.step();
      auto h = solver.real().to_host();
      for (std::size_t i = 0; i < h.size(); ++i) {
        finite = finite && std::isfinite(h.position(0)(i)) && std::isfinite(h.velocity(0)(i)) &&
                 std::isfinite(h.stress(0)(i));
        if (i > 0) {
          const double gap = (h.position(0)(i) - h.position(0)(i - 1)) / dx;
          min_gap = std::min(min_gap, gap);
          max_gap = std::max(max_gap, gap);
        }
      }
      const auto [kin, str] = solver.energy();
      (solver.time() <= 2.5e-3 + dt ? e_in : max_after) =
          std::max(solver.time() <= 2.5e-3 + dt ? e_in : max_after, kin + str);
    }
    EXPECT_TRUE(finite) << advection;
    EXPECT_GT(min_gap, 0.8) << advection;
    EXPECT_LT(min_gap, 0.96) << advection << ": the 5 % compression never happened?";
    EXPECT_LT(max_gap, 1.1) << advection;
    EXPECT_LE(max_after, e_in) << advection;
    std::printf("strong shock (%s): spacing %.5f .. %.5f dx, energy after pulse %.5f E_in\n",
                advection, min_gap, max_gap, max_after / e_in);
  }
}

TEST(StrongShock, CourantOneOnInitialSpacingIsCaught) {
  // Failure shown (docs/method.md §6): C = 1 on the initial spacing is ≈ 1.05 on the compressed
  // one. Measured: the runaway-energy guard stops the run at step 70 (t = 3.5 ms; 2.2e6 J/m²
  // against 10 × (E(0) + 9.86e4 of boundary work)), status "failed"; with the earlier
  // velocity-scale bound it ran on to step 74, where a virtual particle had no neighbours left (the
  // unstable front had torn the layout apart).
  const auto scene = tsph::load_scene(scene_path("shock_bar_strong"), {"time.courant=1.0"});
  const auto s = run(scene, "shock_bar_strong_c1");
  EXPECT_EQ(s.status, "failed");
  EXPECT_LT(s.steps, 800);
}

// ---- Crack tip: Model H to 10 t_c -----------------------------------------------------------

TEST(CrackTip, HalfModelTenCrackTimes) {
  // cases/stability/crack_half_10tc.toml: 201 × 41, κ = 1.4, C = 0.9, 445 steps to 10 t_c.
  // Energy bound: with a constant traction σ0 on the top edge, the energy in the body can only
  // come from its work W(t) = σ0 ∫ u_y dx along the top (trapezoid over its particles); a
  // dissipative stable scheme keeps E ≤ W. Tip mode (docs/method.md §9.4, tsph::SifSampler):
  // the alternating (column-to-column) amplitude of σ_yy within 4Δx of the tip over the near-tip
  // singular stress, and of the face opening velocity over its smooth part.
  // Measured (every 5 steps from 1.5 t_c): E/W at most 1.00118 (the discrete energy exceeds the
  // work by 0.12 %: the constrained traction update of docs/method.md §5.4 is not exactly
  // energy-consistent); tip mode (stress) 0.074 at 2 t_c, 0.118 at 10 t_c, max 0.1188 (it grows
  // with the load, slowly); tip mode (opening) 0.67 at 2 t_c, 0.90 at 10 t_c, max 0.9196.
  // Bounds: finite, E ≤ 1.01 W (8 × the measured excess), stress mode ≤ 0.18 and opening mode
  // ≤ 1.4 (1.5 × the measured maxima: the alternating parts stay bounded, they do not run away).
  const auto scene = tsph::load_scene(scene_path("crack_half_10tc"));
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  tsph::Solver<2, double, tsph::EffectSet<tsph::effect::none>, Exec> solver(scene, init, dt);
  tsph::SifSampler sif(scene, init);
  Kokkos::View<int*, Exec::memory_space> idx("sif", sif.particles().size());
  {
    auto h = Kokkos::create_mirror_view(idx);
    for (std::size_t k = 0; k < h.extent(0); ++k) h(k) = sif.particles()[k];
    Kokkos::deep_copy(idx, h);
  }
  const double y_top = scene.particles.origin[1] + scene.particles.size[1];
  std::vector<std::pair<int, double>> top;  // particle, trapezoid weight (m)
  {
    std::vector<std::pair<double, int>> xs;
    for (std::size_t i = 0; i < init.size(); ++i)
      if (std::abs(init.y[i] - y_top) < 1e-9) xs.emplace_back(init.x[i], int(i));
    std::sort(xs.begin(), xs.end());
    for (std::size_t k = 0; k < xs.size(); ++k) {
      const double left = k > 0 ? xs[k].first - xs[k - 1].first : 0;
      const double right = k + 1 < xs.size() ? xs[k + 1].first - xs[k].first : 0;
      top.emplace_back(xs[k].second, 0.5 * (left + right));
    }
  }
  ASSERT_EQ(top.size(), 201u);
  const long steps = std::lround(scene.time.end / dt);
  double max_e_over_w = 0, max_mode_stress = 0, max_mode_opening = 0, mode_stress_end = 0;
  double mode_opening_end = 0;
  bool finite = true;
  // The same work from the engine's general measure (Solver::boundary_power over every boundary
  // facet: the loaded top, the free faces, the symmetry line, the sides), trapezoid in time.
  double w_engine = 0, p_last = solver.boundary_power(), max_w_mismatch = 0;
  for (long k = 1; k <= steps; ++k) {
    solver.step();
    const double p = solver.boundary_power();
    w_engine += 0.5 * dt * (p_last + p);
    p_last = p;
    if (k % 5 && k != steps) continue;
    auto u = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), solver.displacement()[1]);
    double w = 0;
    for (const auto& [i, len] : top) w += scene.sif.sigma0 * u(i) * len;
    if (solver.time() / sif.t_c() >= 1.5)
      max_w_mismatch = std::max(max_w_mismatch, std::abs(w_engine - w) / w);
    const auto [kin, str] = solver.energy();
    finite = finite && std::isfinite(kin + str);
    const double tc = solver.time() / sif.t_c();
    if (tc >= 1.5) max_e_over_w = std::max(max_e_over_w, (kin + str) / w);
    const auto g = solver.gather(idx);
    const auto x =
        sif.evaluate(std::vector<double>(g.data(), g.data() + g.size()), int(g.extent(1)));
    if (tc >= 1.5) {
      max_mode_stress = std::max(max_mode_stress, x.tip_alt_stress);
      max_mode_opening = std::max(max_mode_opening, x.tip_alt_opening);
    }
    mode_stress_end = x.tip_alt_stress;
    mode_opening_end = x.tip_alt_opening;
  }
  std::printf(
      "crack 10 t_c: max E/W %.5f, tip mode stress max %.4f end %.4f, opening max %.4f "
      "end %.4f; boundary work against σ0 ∫u_y: max relative difference %.3g\n",
      max_e_over_w, max_mode_stress, mode_stress_end, max_mode_opening, mode_opening_end,
      max_w_mismatch);
  EXPECT_TRUE(finite);
  EXPECT_LT(max_w_mismatch, 1e-10);  // an identity: u advances by the trapezoid of v
  EXPECT_LE(max_e_over_w, 1.01);
  EXPECT_GT(max_e_over_w, 0.5) << "the load did no work?";
  EXPECT_LE(max_mode_stress, 0.18);
  EXPECT_LE(max_mode_opening, 1.4);
}

// ---- Open edges: refused, and what they do when allowed ---------------------------------------

/// The plane-wave strip (plane_wave.toml) without its top and bottom rollers: edges with no
/// condition at all.
tsph::Scene open_strip(const std::vector<std::string>& overrides) {
  tsph::Scene s = tsph::load_scene(scene_path("plane_wave"), overrides);
  auto& b = s.boundaries;
  b.erase(std::remove_if(b.begin(), b.end(),
                         [](const auto& g) { return g.name == "top" || g.name == "bottom"; }),
          b.end());
  return s;
}

std::string refusal(const tsph::Scene& scene) {
  try {
    tsph::build_initial_state(scene);
  } catch (const tsph::SceneError& e) {
    EXPECT_EQ(e.key, "boundary");
    return e.what();
  }
  return "";
}

TEST(OpenEdges, RefusedNamingTheParticleAndWhatIsMissing) {
  // Every condition is a Dirichlet prescription (docs/method.md §5): an edge without one is not
  // free. build_initial_state refuses it unless the scene says allow_open_edges = true.
  const std::string m = refusal(open_strip({}));
  EXPECT_NE(m.find("neither velocity_y nor stress_yy (across the edge)"), std::string::npos) << m;
  EXPECT_NE(m.find("allow_open_edges"), std::string::npos) << m;
  // Held across but not along: the top and bottom with σ_yy = 0 only.
  tsph::Scene half = tsph::load_scene(scene_path("plane_wave"));
  for (auto& g : half.boundaries)
    if (g.name == "top" || g.name == "bottom")
      g.prescribed = {{tsph::Component::StressYY, tsph::TimeFunction{}}};
  const std::string along = refusal(half);
  EXPECT_NE(along.find("neither velocity_x nor stress_xy (along the edge)"), std::string::npos)
      << along;
  // A curved edge with no group: only "outward", both velocities or all stresses hold it.
  tsph::Scene disk = tsph::load_scene(scene_path("spinning_disk"));
  disk.boundaries.clear();
  const std::string inclined = refusal(disk);
  EXPECT_NE(inclined.find("inclined edge"), std::string::npos) << inclined;
  // 1D: the end of a bar.
  tsph::Scene bar = tsph::load_scene(scene_path("shock_bar_strong"));
  bar.boundaries.pop_back();
  const std::string end = refusal(bar);
  EXPECT_NE(end.find("neither velocity_x nor stress_xx"), std::string::npos) << end;
  // Allowed, each builds; every case of cases/stability and the crack models (their tips, where
  // the faces end, are exempt) build as they are.
  for (tsph::Scene* s : {&disk, &bar}) {
    s->allow_open_edges = true;
    EXPECT_NO_THROW(tsph::build_initial_state(*s));
  }
  for (const char* name : {"plane_wave", "spinning_disk", "tensile_plate", "tensile_bar",
                           "crack_half_10tc", "crack_model_f_10tc", "shock_bar_graded",
                           "vibrating_bar_long"})
    EXPECT_NO_THROW(tsph::build_initial_state(tsph::load_scene(scene_path(name)))) << name;
}

TEST(Corners, FreeOutwardEdgeMeetingARollerRunsAsTheAxisEdges) {
  // A free "outward" edge shares its corners with rollers (tests/scenes/
  // plate_outward_roller_corners.toml): the corner takes the roller's v_n and the edge's frame,
  // which fixes the roller's σ_nt = 0 as well. With fixed particles the frames are the axes, so
  // the run must be the axis-edge twin's (plate_axis_roller_corners.toml, the corners the union of
  // the groups) to round-off (measured: equal); with moving particles and Jaumann it must stay
  // bounded and near the twin. Before, the corner had to be left to one of the two groups: with it
  // left to the free edge, nothing held it across the roller's side, and the plate gained
  // 4.0e3 E(0) (fixed) and 186 E(0) (moving) in 110 steps (measured; now refused).
  const auto path = [](const char* name) {
    return std::string(TSPH_SOURCE_DIR) + "/tests/scenes/" + name + ".toml";
  };
  for (const bool moving : {false, true}) {
    const std::vector<std::string> set =
        moving ? std::vector<std::string>{"effects=[\"moving-particles\", \"jaumann\"]",
                                          "time.end_s=0.037"}
               : std::vector<std::string>{};
    const std::string tag = moving ? "_moving" : "_fixed";
    const auto r =
        run(tsph::load_scene(path("plate_outward_roller_corners"), set), "outward" + tag);
    ASSERT_EQ(r.status, "ok") << r.message;
    const auto a = run(tsph::load_scene(path("plate_axis_roller_corners"), set), "axis" + tag);
    ASSERT_EQ(a.status, "ok") << a.message;
    const Table e = read_csv(out_dir("outward" + tag) / "energy.csv");
    const Table ea = read_csv(out_dir("axis" + tag) / "energy.csv");
    ASSERT_EQ(e.rows, ea.rows);
    const double e0 = e["total"][0];
    double diff = 0, top = 0;
    for (std::size_t k = 0; k < e.rows; ++k) {
      diff = std::max(diff, std::abs(e["total"][k] - ea["total"][k]) / e0);
      top = std::max(top, e["total"][k] / e0);
    }
    std::cout << "[ measured ] " << (moving ? "moving" : "fixed")
              << " plate, outward edges meeting rollers: E/E(0) at most " << top << ", at the end "
              << e["total"][e.rows - 1] / e0 << "; |E − E_axis| at most " << diff << " E(0)\n";
    EXPECT_LE(top, 1 + 1e-9);
    // Moving: the frames turn with the edges, the axis twin's do not (measured 1.4e-5).
    EXPECT_LT(diff, moving ? 1e-4 : 1e-12);
  }
}

TEST(OpenEdges, StripWithOpenEdgesIsStoppedByTheStrainGuard) {
  // Failure shown, and caught: the strip with open top and bottom, allowed. The unstable mode
  // grows at the edges next to the driven one, so the boundaries' unsigned work grows with it and
  // the runaway-energy bound (10 × (E(0) + ∫|P| dt)) has not tripped when the strain guard
  // (engine/src/run/strain_guard.hpp, 100 %) stops it (the message says "runaway strain", not
  // "runaway energy").
  for (const char* kappa : {"2.4", "1.4"}) {
    tsph::Scene s = open_strip({std::string("kernel.support_ratio=") + kappa});
    s.allow_open_edges = true;
    const auto r = run(s, std::string("open_strip_k") + kappa);
    std::cout << "[ measured ] open strip, κ " << kappa << ": " << r.status << " after "
              << r.steps << " steps: " << r.message.substr(0, 120) << "\n";
    EXPECT_EQ(r.status, "failed") << kappa;
    EXPECT_NE(r.message.find("runaway strain"), std::string::npos) << r.message;
  }
  // The same strip held (the scene): completes, as UnevenParticles and the stability map show.
  const auto held = run(tsph::load_scene(scene_path("plane_wave")), "held_strip");
  EXPECT_EQ(held.status, "ok") << held.message;
}

TEST(OpenEdges, BarWithAnOpenEndAbsorbsTheWave) {
  // 1D: the shock bar (cases/shock_bar.toml: κ = 1.2, C = 1, fixed particles) to 0.1 s, ten
  // round trips, its right end open (allowed) against σ_xx = 0 there (free). The open end is
  // not free: the wave leaves the bar.
  double end_energy[2];
  for (const bool open : {true, false}) {
    tsph::Scene s = tsph::load_scene(std::string(TSPH_SOURCE_DIR) + "/cases/shock_bar.toml",
                                     {"time.end_s=0.1"});
    tsph::BoundaryGroup& right = s.boundaries.back();
    ASSERT_EQ(right.name, "right");
    if (open) {
      s.boundaries.pop_back();
      s.allow_open_edges = true;
    } else {
      right.prescribed = {{tsph::Component::StressXX, tsph::TimeFunction{}}};
    }
    const std::string dir = open ? "open_bar" : "free_bar";
    const auto r = run(s, dir);
    ASSERT_EQ(r.status, "ok") << r.message;
    end_energy[open] = read_csv(out_dir(dir) / "energy.csv")["total"].back();
  }
  std::cout << "[ measured ] energy at 0.1 s: open end " << end_energy[1] << " J, free end "
            << end_energy[0] << " J\n";
  EXPECT_LT(end_energy[1], 1e-6 * end_energy[0]);
  EXPECT_GT(end_energy[0], 0.5 * 1e5);  // the free end keeps about what the pulse put in
}

}  // namespace
