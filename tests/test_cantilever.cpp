// The cantilever (cases/stability/cantilever.toml): a clamped plane-stress beam, L = 2 m,
// h = 0.2 m, vibrating in its first bending mode. A hard case beyond the paper's examples: free
// edges that turn with the body, a clamped edge and its corners, compression on one face. The
// reference is the first mode of a Timoshenko beam, computed here; the figures in the comments
// were measured with this engine (`./tsph study cantilever`, docs/results/stability/cantilever.md).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <tuple>
#include <vector>

#include "csv_table.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"

namespace {

namespace fs = std::filesystem;
using tsph::testing::read_csv;
using tsph::testing::Table;

std::string case_path() {
  return std::string(TSPH_SOURCE_DIR) + "/cases/stability/cantilever.toml";
}
std::string test_scene(const std::string& name) {
  return std::string(TSPH_SOURCE_DIR) + "/tests/scenes/" + name + ".toml";
}

fs::path out_dir(const std::string& dir) {
  return fs::path(TSPH_BINARY_DIR) / "cantilever_out" / dir;
}

tsph::RunSummary run(const tsph::Scene& scene, const std::string& dir) {
  tsph::RunOptions o;
  o.out_dir = out_dir(dir).string();
  fs::remove_all(o.out_dir);
  return tsph::run_scene(scene, o);
}

/// The first bending period of a cantilever Timoshenko beam (clamped at 0: w = ψ = 0; free at L:
/// ψ' = 0, w' − ψ = 0), per unit thickness: A = h, I = h³/12, G = E/(2(1+ν)), Cowper's shear
/// coefficient of a rectangle 10(1+ν)/(12+11ν). Free vibration at ω:
///   w'' = ψ' − ρω² w/(k G),   ψ'' = −(ρ I ω² ψ + k G A (w' − ψ))/(E I).
/// Shooting from x = 0 with the two solutions (w', ψ')(0) = (1, 0) and (0, 1) (RK4, 4000 steps);
/// ω is the root of the 2 × 2 determinant of the conditions at L, bisected below Euler-Bernoulli's.
double timoshenko_period(double E, double nu, double rho, double h, double L) {
  const double G = E / (2 * (1 + nu)), A = h, I = h * h * h / 12;
  const double k = 10 * (1 + nu) / (12 + 11 * nu);
  const auto det = [&](double w) {
    using State = std::array<double, 4>;  // w, w', ψ, ψ'
    const auto f = [&](const State& y) {
      return State{y[1], y[3] - rho * w * w * y[0] / (k * G), y[3],
                   -(rho * I * w * w * y[2] + k * G * A * (y[1] - y[2])) / (E * I)};
    };
    double c[2][2];
    for (int s = 0; s < 2; ++s) {
      State y{0, s == 0 ? 1.0 : 0.0, 0, s == 1 ? 1.0 : 0.0};
      const int n = 4000;
      const double dx = L / n;
      for (int i = 0; i < n; ++i) {
        State k1 = f(y), y2, y3, y4;
        for (int q = 0; q < 4; ++q) y2[q] = y[q] + 0.5 * dx * k1[q];
        State k2 = f(y2);
        for (int q = 0; q < 4; ++q) y3[q] = y[q] + 0.5 * dx * k2[q];
        State k3 = f(y3);
        for (int q = 0; q < 4; ++q) y4[q] = y[q] + dx * k3[q];
        State k4 = f(y4);
        for (int q = 0; q < 4; ++q) y[q] += dx / 6 * (k1[q] + 2 * k2[q] + 2 * k3[q] + k4[q]);
      }
      c[0][s] = y[3];
      c[1][s] = y[1] - y[2];
    }
    return c[0][0] * c[1][1] - c[0][1] * c[1][0];
  };
  const double w_eb =
      1.875104068711961 * 1.875104068711961 * std::sqrt(E * I / (rho * A)) / (L * L);
  double lo = 0.8 * w_eb, hi = w_eb;
  EXPECT_LT(det(lo) * det(hi), 0) << "no root below Euler-Bernoulli's ω";
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    (det(lo) * det(mid) <= 0 ? hi : lo) = mid;
  }
  return 2 * M_PI / (0.5 * (lo + hi));
}

/// The period of the tip's vertical displacement: the ω that minimises the least-squares residual
/// of u(t) ≈ a sin ωt + b cos ωt + c + d t (a scan, then golden-section refinement).
double fitted_period(const Table& p, double w_lo, double w_hi) {
  const auto& t = p["t"];
  const auto& u = p["tip.displacement_y"];
  const auto residual = [&](double w) {
    Eigen::MatrixXd A(t.size(), 4);
    Eigen::VectorXd b(t.size());
    for (std::size_t k = 0; k < t.size(); ++k) {
      A.row(Eigen::Index(k)) << std::sin(w * t[k]), std::cos(w * t[k]), 1.0, t[k];
      b(Eigen::Index(k)) = u[k];
    }
    const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
    return (A * c - b).squaredNorm();
  };
  double best = w_lo, best_r = residual(w_lo);
  const int scan = 400;
  for (int i = 1; i <= scan; ++i) {
    const double w = w_lo + (w_hi - w_lo) * i / scan;
    const double r = residual(w);
    if (r < best_r) best = w, best_r = r;
  }
  double a = best - (w_hi - w_lo) / scan, b = best + (w_hi - w_lo) / scan;
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  for (int it = 0; it < 60; ++it) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    const double rc = residual(c), rd = residual(d);
    if (rc < rd)
      b = d;
    else
      a = c;
  }
  return 2 * M_PI / (0.5 * (a + b));
}

double relative_energy_change(const Table& e) {
  return e["total"].back() / e["total"].front() - 1;
}

double max_relative_energy(const Table& e) {
  double m = 0;
  for (double v : e["total"]) m = std::max(m, v);
  return m / e["total"].front();
}

const double T_TIMOSHENKO = timoshenko_period(1e7, 0.3, 1000, 0.2, 2.0);

}  // namespace

TEST(Cantilever, TimoshenkoReference) {
  // Shear and rotary inertia lengthen Euler-Bernoulli's period 2π L² / (β₁² √(EI/(ρA))) =
  // 1.2381 s by a little under 1 % at L/h = 10 (measured 1.24776 s; bench/studies/cantilever.py
  // finds the same in numpy, docs/results/stability/cantilever.md). (The shooting loses digits
  // as L/h grows: its two solutions share a boundary layer growing like e^(2 L/h).)
  const double h = 0.2, L = 2.0, E = 1e7, rho = 1000, I = h * h * h / 12;
  const double t_eb =
      2 * M_PI / (1.875104068711961 * 1.875104068711961 * std::sqrt(E * I / (rho * h)) / (L * L));
  std::cout << "[ measured ] Timoshenko T1 = " << T_TIMOSHENKO << " s, Euler-Bernoulli " << t_eb
            << " s\n";
  EXPECT_GT(T_TIMOSHENKO / t_eb, 1.005);
  EXPECT_LT(T_TIMOSHENKO / t_eb, 1.012);
}

TEST(Cantilever, FirstModePeriodConvergesToTimoshenko) {
  // Fixed particles (the linear problem), 41 × 5, 81 × 9, 161 × 17 particles, 3 s (2.4 periods):
  // the fitted tip period converges at second order, and its Richardson extrapolation lands on
  // Timoshenko's period. Measured: 1.37689, 1.28022, 1.25571 s (order 1.98), extrapolated
  // 1.24739 s against 1.24776 s (0.03 % short).
  std::vector<double> T;
  for (const char* count : {"[41,5]", "[81,9]", "[161,17]"}) {
    const std::string dir = std::string("period_") + count;
    const auto r = run(tsph::load_scene(case_path(), {"effects=[]", "time.end_s=3.0",
                                                      std::string("particles.count=") + count}),
                       dir);
    ASSERT_EQ(r.status, "ok") << r.message;
    T.push_back(fitted_period(read_csv(out_dir(dir) / "probes.csv"), 3.0, 7.0));
    std::cout << "[ measured ] " << count << ": period " << T.back() << " s\n";
  }
  const double order = std::log2((T[0] - T[1]) / (T[1] - T[2]));
  const double extrapolated = T[2] - (T[1] - T[2]) / (std::pow(2.0, order) - 1);
  std::cout << "[ measured ] order " << order << ", extrapolated " << extrapolated
            << " s, Timoshenko " << T_TIMOSHENKO << " s\n";
  EXPECT_GT(T[0], T[1]);
  EXPECT_GT(T[1], T[2]);
  EXPECT_GT(order, 1.5);
  EXPECT_LT(order, 2.5);
  EXPECT_NEAR(extrapolated / T_TIMOSHENKO, 1.0, 3e-3);
}

TEST(Cantilever, MovingParticlesFourPeriods) {
  // The case as it is (moving particles, Jaumann, field advection, outward free edges), 5 s: no
  // warning, the energy within 5 % (measured −2.25 %, never above E(0)), the period that of the
  // fixed-particle run at the same spacing within 0.5 % (the geometric nonlinearity of a ±0.18 m
  // swing is small; measured 1.28007 against 1.28019 s).
  const auto moving = run(tsph::load_scene(case_path(), {"time.end_s=5.0"}), "moving");
  ASSERT_EQ(moving.status, "ok") << moving.message;
  EXPECT_TRUE(moving.warnings.empty()) << moving.warnings.front();
  const auto fixed = run(tsph::load_scene(case_path(), {"time.end_s=5.0", "effects=[]"}), "fixed");
  ASSERT_EQ(fixed.status, "ok") << fixed.message;
  const Table e = read_csv(out_dir("moving") / "energy.csv");
  const double t_moving = fitted_period(read_csv(out_dir("moving") / "probes.csv"), 3.0, 7.0);
  const double t_fixed = fitted_period(read_csv(out_dir("fixed") / "probes.csv"), 3.0, 7.0);
  std::cout << "[ measured ] moving: energy change " << relative_energy_change(e) << ", max E/E0 "
            << max_relative_energy(e) << ", period " << t_moving << " s (fixed " << t_fixed
            << " s)\n";
  EXPECT_LT(std::abs(relative_energy_change(e)), 0.05);
  EXPECT_LE(max_relative_energy(e), 1.0 + 1e-3);
  EXPECT_NEAR(t_moving / t_fixed, 1.0, 5e-3);
}

TEST(Cantilever, OwnVelocityAdvectionCrossesNearTheClampAndSaysSo) {
  // Failure shown, and caught: with the particles moved by their own velocities (docs/method.md §6,
  // time.advection = "trapezoid") an odd-even velocity mode next to the clamp, which the stress
  // does not see, moves the particles by the clamp until they cross, within half a period
  // (measured: at 0.177 s, next to the clamp's lower corner). The message names the particles and
  // advises the field advection.
  const auto r = run(tsph::load_scene(case_path(), {"time.advection=\"trapezoid\""}), "trapezoid");
  std::cout << "[ measured ] trapezoid advection: " << r.status << " at t = " << r.simulated_time_s
            << " s: " << r.message.substr(0, 160) << "\n";
  EXPECT_EQ(r.status, "failed");
  EXPECT_LT(r.simulated_time_s, 0.5 * T_TIMOSHENKO);
  EXPECT_NE(r.message.find("real particles"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("time.advection = \"field\""), std::string::npos) << r.message;
}

TEST(Cantilever, LongRunGrowsAModeAtKappa18AndTheGuardStopsIt) {
  // Failure shown, and caught: fixed particles, 81 × 9, κ = 1.8, C = 0.8, 40 s (32 periods). The
  // energy falls slowly for 16 periods (−2.6 % at 21 s), then a mode grows and the energy
  // guard stops the run at 28.0 s (25 % of E(0) created since its low; the tenfold bound of
  // before: 35.5 s). Not the clamp's corners and not the free end's (the same with either treated
  // otherwise, docs/results/stability/cantilever.md); C = 0.5 delays it to 47.3 s. With κ = 1.4 the
  // same 40 s complete, never above E(0), but lose 55.8 % of the energy.
  const auto r =
      run(tsph::load_scene(case_path(), {"effects=[]", "time.end_s=40.0", "output.probe_every=1000",
                                         "output.energy_every=2000"}),
          "long_k18");
  std::cout << "[ measured ] κ 1.8, 40 s: " << r.status << " at t = " << r.simulated_time_s
            << " s: " << r.message.substr(0, 120) << "\n";
  EXPECT_EQ(r.status, "failed");
  EXPECT_NE(r.message.find("runaway energy"), std::string::npos) << r.message;
  EXPECT_GT(r.simulated_time_s, 16 * T_TIMOSHENKO);
  const Table before = read_csv(out_dir("long_k18") / "energy.csv");
  double worst_early = 0;  // the largest E/E(0) in the first 16 periods
  for (std::size_t k = 0; k < before["t"].size(); ++k)
    if (before["t"][k] < 16 * T_TIMOSHENKO)
      worst_early = std::max(worst_early, before["total"][k] / before["total"].front());
  EXPECT_LE(worst_early, 1.0 + 1e-3);
  const auto k14 = run(
      tsph::load_scene(case_path(), {"effects=[]", "time.end_s=40.0", "kernel.support_ratio=1.4",
                                     "output.probe_every=1000", "output.energy_every=2000"}),
      "long_k14");
  ASSERT_EQ(k14.status, "ok") << k14.message;
  const Table e = read_csv(out_dir("long_k14") / "energy.csv");
  std::cout << "[ measured ] κ 1.4, 40 s: energy change " << relative_energy_change(e)
            << ", max E/E0 " << max_relative_energy(e) << "\n";
  EXPECT_LE(max_relative_energy(e), 1.0 + 1e-3);
}

TEST(Cantilever, AxisStressPairsAreTractionEdges) {
  // Free edges written as stress_yy = stress_xy = 0 (stress_xx = stress_xy = 0 at the end)
  // without traction_normal are traction edges, σ_tt by the constrained law (docs/method.md §5.4).
  // Fixed particles, 41 × 5, 3 s: the energy within 5 % (measured −3.07 %). Before the rule the
  // same scene gained energy until the runaway guard stopped it at 1.05 s.
  const auto r = run(tsph::load_scene(test_scene("cantilever_axis_pairs")), "axis_pairs");
  ASSERT_EQ(r.status, "ok") << r.message;
  const Table e = read_csv(out_dir("axis_pairs") / "energy.csv");
  std::cout << "[ measured ] axis pairs: energy change " << relative_energy_change(e)
            << ", max E/E0 " << max_relative_energy(e) << "\n";
  EXPECT_LT(std::abs(relative_energy_change(e)), 0.05);
  EXPECT_LE(max_relative_energy(e), 1.0 + 1e-3);
}

TEST(Cantilever, AxisTractionEdgeThatTurnsIsWarned) {
  // The same scene with moving particles: the long edges turn with the beam while their frame
  // stays x/y, so their tractions do work they should not. The run warns once they have turned by
  // more than a degree; the case (outward edges) does not (MovingParticlesFourPeriods).
  const auto r = run(tsph::load_scene(test_scene("cantilever_axis_pairs"),
                                      {"effects=[\"moving-particles\",\"jaumann\"]",
                                       "time.advection=\"field\"", "time.end_s=0.5"}),
                     "axis_pairs_moving");
  ASSERT_EQ(r.status, "ok") << r.message;
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("has turned by") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Cantilever, ClampedCornerOfAnOutwardEdgeTakesTheEdgesNormal) {
  // Outward free edges whose groups reach the clamp's corners: there the normal is the edge's own,
  // from its neighbour on the free edge, not the bisector of the clamped and the free side; the
  // free end's corners (both sides outward) are corners of the edge, traction-free on both facets,
  // so σ = 0 there, as at the axis pairs' corners (the union of both groups).
  const tsph::Scene scene = tsph::load_scene(test_scene("cantilever_outward_corners"));
  const tsph::InitialState init = tsph::build_initial_state(scene);
  int clamp_corners = 0, free_corners = 0;
  for (std::size_t i = 0; i < init.size(); ++i) {
    const bool corner =
        (init.x[i] == 0.0 || init.x[i] == 2.0) && (init.y[i] == 0.0 || init.y[i] == 0.2);
    if (!corner) continue;
    ASSERT_GE(init.edge_prev[i], 0);
    const bool one_sided = init.edge_prev[i] == int(i) || init.edge_next[i] == int(i);
    if (init.x[i] == 0.0)
      clamp_corners += one_sided;
    else
      free_corners += !one_sided;
  }
  EXPECT_EQ(clamp_corners, 2);
  EXPECT_EQ(free_corners, 2);
  // The run, 3 s: with the bisector at the clamped corners the energy fell by 30 %; with the edge's
  // normal, and the free end's corners held on both facets, it changes by −3.07 %, as the axis
  // pairs' run does (the same conditions at every corner: equal to round-off; with the bisector at
  // the free end's corners it was −3.3 %).
  const auto r = run(scene, "outward_corners");
  ASSERT_EQ(r.status, "ok") << r.message;
  const auto axis = run(tsph::load_scene(test_scene("cantilever_axis_pairs")), "axis_pairs_ref");
  ASSERT_EQ(axis.status, "ok") << axis.message;
  const double d = relative_energy_change(read_csv(out_dir("outward_corners") / "energy.csv"));
  const double d_axis = relative_energy_change(read_csv(out_dir("axis_pairs_ref") / "energy.csv"));
  std::cout << "[ measured ] outward edges through the clamp's corners: energy change " << d
            << " (axis pairs " << d_axis << ")\n";
  EXPECT_LT(std::abs(d), 0.05);
  EXPECT_NEAR(d, d_axis, 1e-12);
}

TEST(Cantilever, ResultsDoNotDependOnScaleOrOrientation) {
  // The case (moving particles, Jaumann, field advection, outward edges) at 41 × 5 for 0.5 s,
  // against the same beam scaled by 1e-3 in length and time (tests/scenes/cantilever_micro.toml:
  // a 2 mm beam for 0.5 ms) and turned upright (cantilever_upright.toml: x and y exchanged). No
  // tolerance, frame or ordering in the engine may depend on the size of the units or on which
  // axis a body lies along: the tip's series agree to round-off (measured: 5e-14 of the largest
  // velocity, 1.4e-11 of the largest stress).
  const auto base = run(tsph::load_scene(case_path(), {"particles.count=[41,5]", "time.end_s=0.5",
                                                       "output.probe_every=10"}),
                        "invariance_case");
  const auto micro = run(tsph::load_scene(test_scene("cantilever_micro")), "invariance_micro");
  const auto upright =
      run(tsph::load_scene(test_scene("cantilever_upright")), "invariance_upright");
  ASSERT_EQ(base.status, "ok") << base.message;
  ASSERT_EQ(micro.status, "ok") << micro.message;
  ASSERT_EQ(upright.status, "ok") << upright.message;
  const Table a = read_csv(out_dir("invariance_case") / "probes.csv");
  const Table m = read_csv(out_dir("invariance_micro") / "probes.csv");
  const Table u = read_csv(out_dir("invariance_upright") / "probes.csv");
  ASSERT_EQ(a.rows, m.rows);
  ASSERT_EQ(a.rows, u.rows);
  ASSERT_GT(a.rows, 100u);
  // (field, the upright beam's field, the micro beam's scale of it)
  const std::vector<std::tuple<std::string, std::string, double>> fields = {
      {"velocity_x", "velocity_y", 1.0},         {"velocity_y", "velocity_x", 1.0},
      {"stress_xx", "stress_yy", 1.0},           {"stress_yy", "stress_xx", 1.0},
      {"stress_xy", "stress_xy", 1.0},           {"displacement_x", "displacement_y", 1e-3},
      {"displacement_y", "displacement_x", 1e-3}};
  for (const auto& [f, g, scale] : fields) {
    const auto& x = a["tip." + f];
    double largest = 0, off_micro = 0, off_upright = 0;
    for (std::size_t k = 0; k < a.rows; ++k) {
      largest = std::max(largest, std::abs(x[k]));
      off_micro = std::max(off_micro, std::abs(x[k] - m["tip." + f][k] / scale));
      off_upright = std::max(off_upright, std::abs(x[k] - u["tip." + g][k]));
    }
    std::cout << "[ measured ] tip " << f << ": micro off by " << off_micro / largest
              << ", upright by " << off_upright / largest << " of its largest value\n";
    EXPECT_LT(off_micro, 1e-9 * largest) << f;
    EXPECT_LT(off_upright, 1e-9 * largest) << f;
  }
  for (std::size_t k = 0; k < a.rows; ++k) EXPECT_NEAR(m["t"][k], 1e-3 * a["t"][k], 1e-15);
}
