// Validation of the serial reference (tests/reference/reference_solver.cpp) against analytic
// solutions and docs/method.md's reference figures: it must be right before it can judge the
// engine. Scenes are built in code (no TOML parser), meshes with the reference's own helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <tuple>

#include "reference/reference_solver.hpp"

namespace ref = tsph::reference;
using tsph::Component;
using tsph::Scene;
using tsph::TimeFunction;

namespace {

TimeFunction constant(double v) {
  TimeFunction f;
  f.kind = TimeFunction::Kind::Constant;
  f.value = v;
  return f;
}

TimeFunction step(double v, double from, double to) {
  TimeFunction f;
  f.kind = TimeFunction::Kind::Step;
  f.value = v;
  f.from = from;
  f.to = to;
  return f;
}

tsph::BoundaryGroup line_x(const std::string& name, double x) {
  tsph::BoundaryGroup g;
  g.name = name;
  g.where.kind = tsph::Selector::Kind::LineX;
  g.where.a = {x, 0, 0, 0};
  return g;
}

tsph::BoundaryGroup line_y(const std::string& name, double y) {
  tsph::BoundaryGroup g;
  g.name = name;
  g.where.kind = tsph::Selector::Kind::LineY;
  g.where.a = {y, 0, 0, 0};
  return g;
}

Scene bar_scene(double E, double rho, double L, int n, double kappa) {
  Scene s;
  s.material.model = tsph::MaterialModel::Bar1D;
  s.material.youngs_modulus = E;
  s.material.density = rho;
  s.particles.shape = tsph::ParticleShape::Line;
  s.particles.size = {L, 0};
  s.particles.count = {n, 1};
  s.kernel.support_ratio = kappa;
  s.kernel.fi = tsph::FiChoice::LinearExact;
  return s;
}

std::vector<std::array<double, 2>> line_points(int n, double L) {
  std::vector<std::array<double, 2>> x(n);
  for (int i = 0; i < n; ++i) x[i] = {L * i / (n - 1), 0.0};
  return x;
}

// nx × ny lattice on [0, Lx] × [0, Ly]; interior particles jittered by up to ±jitter·spacing.
std::vector<std::array<double, 2>> lattice_points(int nx, int ny, double Lx, double Ly,
                                                  double jitter, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double dx = Lx / (nx - 1), dy = Ly / (ny - 1);
  std::vector<std::array<double, 2>> x(nx * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      double px = i * dx, py = j * dy;
      if (i > 0 && i < nx - 1 && j > 0 && j < ny - 1) {
        px += jitter * dx * u(gen);
        py += jitter * dy * u(gen);
      }
      x[i + nx * j] = {px, py};
    }
  return x;
}

Scene plane_scene(int nx, int ny, double kappa) {
  Scene s;
  s.material.model = tsph::MaterialModel::PlaneStrain;
  s.material.youngs_modulus = 200;
  s.material.poisson_ratio = 0.3;
  s.material.density = 2;
  s.particles.shape = tsph::ParticleShape::Rectangle;
  s.particles.size = {1, 1};
  s.particles.count = {nx, ny};
  s.kernel.support_ratio = kappa;
  s.kernel.fi = tsph::FiChoice::LinearExact;
  return s;
}

// Plane-strain elastic matrix written out independently of the reference.
std::array<double, 3> plane_strain_rate(double E, double nu, double d11, double d22,
                                        double g12) {
  const double c = E / ((1 + nu) * (1 - 2 * nu));
  return {c * ((1 - nu) * d11 + nu * d22), c * (nu * d11 + (1 - nu) * d22),
          c * (1 - 2 * nu) / 2 * g12};
}

double rel_l2_percent(const std::vector<double>& h, const std::vector<double>& ex) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    num += (h[i] - ex[i]) * (h[i] - ex[i]);
    den += ex[i] * ex[i];
  }
  return 100 * std::sqrt(num / den);
}

// ---- vibrating bar (docs/method.md §9) ----
struct BarErrors {
  double sigma, u;
};

BarErrors vibrating_bar(int n, double kappa) {
  const double E = 50, rho = 25, L = 1, v0 = 0.1, dt = 3.53e-3;
  const int steps = 100;
  Scene s = bar_scene(E, rho, L, n, kappa);
  s.initial[int(Component::VelocityX)].kind = tsph::SpaceFunction::Kind::Sine;
  s.initial[int(Component::VelocityX)].value = v0;
  s.initial[int(Component::VelocityX)].vector = {M_PI / L, 0};
  for (auto [name, x] : {std::pair<const char*, double>{"left", 0.0}, {"right", L}}) {
    auto g = line_x(name, x);
    g.prescribed.push_back({Component::VelocityX, constant(0)});
    s.boundaries.push_back(g);
  }
  const auto mesh = ref::line_mesh(n);
  const auto x0 = line_points(n, L);
  const auto init = ref::initial_state(s, x0, mesh);
  const auto out = ref::run_reference(s, init, mesh, dt, steps);
  const double c = std::sqrt(E / rho), t = steps * dt;
  EXPECT_NEAR(out.t, t, 1e-15);
  std::vector<double> sh, se, uh, ue;
  for (int i = 0; i < n; ++i) {
    const double x = x0[i][0];
    sh.push_back(out.sigma[i][0]);
    se.push_back(E * v0 / c * std::sin(M_PI * c * t / L) * std::cos(M_PI * x / L));
    uh.push_back(out.u[i][0]);
    ue.push_back(v0 * L / (M_PI * c) * std::sin(M_PI * c * t / L) * std::sin(M_PI * x / L));
  }
  return {rel_l2_percent(sh, se), rel_l2_percent(uh, ue)};
}

}  // namespace

// ---- kernel ----
TEST(ReferenceKernel, NormalisedAndContinuous) {
  const double h = 0.37;
  // 1D: ∫W dx = 1; 2D: ∫W 2πr dr = 1 (midpoint rule, fine enough for 1e-8).
  const int n = 200000;
  double s1 = 0, s2 = 0;
  for (int k = 0; k < n; ++k) {
    const double r = (k + 0.5) * 2 * h / n, dr = 2 * h / n;
    s1 += 2 * ref::kernel_w(1, r, h) * dr;
    s2 += 2 * M_PI * r * ref::kernel_w(2, r, h) * dr;
  }
  EXPECT_NEAR(s1, 1.0, 1e-8);
  EXPECT_NEAR(s2, 1.0, 1e-8);
  for (double xi : {1.0, 2.0}) {
    const double e = 1e-9;
    EXPECT_NEAR(ref::kernel_w(2, (xi - e) * h, h), ref::kernel_w(2, (xi + e) * h, h), 1e-8);
    EXPECT_NEAR(ref::kernel_dw_dxi(2, (xi - e) * h, h), ref::kernel_dw_dxi(2, (xi + e) * h, h),
                1e-8);
  }
  // dW/dξ is the derivative of W.
  const double r = 0.6 * h, e = 1e-6 * h;
  EXPECT_NEAR(ref::kernel_dw_dxi(1, r, h),
              (ref::kernel_w(1, r + e, h) - ref::kernel_w(1, r - e, h)) / (2 * e) * h, 1e-6);
  EXPECT_EQ(ref::kernel_w(1, 2.0001 * h, h), 0.0);
}

TEST(ReferenceGeometry, VolumesTileTheDomain) {
  const auto x = lattice_points(6, 5, 1.0, 0.8, 0.2, 3);
  const auto mesh = ref::lattice_mesh(6, 5);
  const auto g = ref::cell_geometry(2, mesh, x);
  double sv = 0, sr = 0;
  for (double v : g.virtual_volume) sv += v;
  for (double v : g.real_volume) sr += v;
  EXPECT_NEAR(sv, 0.8, 1e-14);
  EXPECT_NEAR(sr, 0.8, 1e-14);
  EXPECT_EQ(mesh.cells.size(), std::size_t(2 * 5 * 4));
}

// ---- vibrating bar: docs/method.md §9 figures ----
// docs/method.md quotes σ / u errors from independent prototypes with the same choices; the same
// scheme should land on them closely. The band [figure/1.5, figure·1.5] admits the rounding of
// the quoted figures (two significant digits) and small differences in how the prototypes formed
// u, but not a change of scheme: the nearby variants (Shepard f_I, other κ, a one-step-late
// boundary time) move these errors by factors of 3 or more.
TEST(ReferenceVibratingBar, CompactStencilN51) {
  const auto e = vibrating_bar(51, 1.2);
  std::printf(
      "vibrating bar kappa=1.2 N=51: sigma %.3e %%  u %.3e %%  (docs/method.md 0.0014 / 0.059)\n",
      e.sigma, e.u);
  EXPECT_GT(e.sigma, 0.0014 / 1.5);
  EXPECT_LT(e.sigma, 0.0014 * 1.5);
  EXPECT_GT(e.u, 0.059 / 1.5);
  EXPECT_LT(e.u, 0.059 * 1.5);
}

// κ = 2.4 with linear-exact f_I: docs/method.md quotes 0.46 / 0.63 % (N = 51) and 0.09 / 0.18 %
// (N = 101). This reference, written to numerics.md (FPM at real particles, cell-vertex average at
// virtual ones), measures 0.098 / 0.136 % and 0.016 / 0.030 %: about 5× *smaller*. The compact
// figures above match docs/method.md at N = 51, 101 and 201, but in 1D the compact stencil cannot
// tell f_I rules apart (every neighbourhood is symmetric), so they do not settle this case. None of
// the variants tried (FPM or Shepard at virtual particles, Shepard at real ones, uniform end
// volumes, other κ or C) reproduces docs/method.md's κ = 2.4 row either; the 2D patch tests below
// show the operators linear-exact to 1e-14. So this test asserts: at most docs/method.md's figures,
// second order or better under refinement (docs/method.md §10: 2.0–2.5), and our own figures within
// ±20% (a regression guard, not an external validation).
TEST(ReferenceVibratingBar, WideStencilLinearExact) {
  const auto e51 = vibrating_bar(51, 2.4);
  const auto e101 = vibrating_bar(101, 2.4);
  std::printf(
      "vibrating bar kappa=2.4 N=51: sigma %.3e %%  u %.3e %%  (docs/method.md 0.46 / 0.63)\n",
      e51.sigma, e51.u);
  std::printf(
      "vibrating bar kappa=2.4 N=101: sigma %.3e %%  u %.3e %%  (docs/method.md 0.09 / 0.18)\n",
      e101.sigma, e101.u);
  EXPECT_LT(e51.sigma, 0.46);
  EXPECT_LT(e51.u, 0.63);
  EXPECT_LT(e101.sigma, 0.09);
  EXPECT_LT(e101.u, 0.18);
  EXPECT_GT(std::log2(e51.sigma / e101.sigma), 2.0);
  EXPECT_GT(std::log2(e51.u / e101.u), 2.0);
  EXPECT_NEAR(e51.sigma, 0.0981, 0.2 * 0.0981);
  EXPECT_NEAR(e51.u, 0.136, 0.2 * 0.136);
}

// ---- shock bar: the compact C = 1 scheme is exact (docs/method.md §7, §9) ----
TEST(ReferenceShockBar, CompactCourantOneIsExact) {
  const double E = 80e6, rho = 2000, L = 1, v0 = 10, pulse = 2.5e-3, dt = 5e-5;
  const int n = 101, steps = 400;  // 0–20 ms
  Scene s = bar_scene(E, rho, L, n, 1.2);
  auto left = line_x("left", 0);
  left.prescribed.push_back({Component::VelocityX, step(v0, 0, pulse)});
  auto right = line_x("right", L);
  right.prescribed.push_back({Component::VelocityX, constant(0)});
  s.boundaries = {left, right};
  const auto mesh = ref::line_mesh(n);
  auto st = ref::initial_state(s, line_points(n, L), mesh);

  const double c = std::sqrt(E / rho), T = 2 * L / c, sigma0 = rho * c * v0;
  auto chi = [&](double tau) { return (tau >= 0 && tau < pulse) ? 1.0 : 0.0; };
  auto exact = [&](double t) {  // σ(L, t)
    double s = 0;
    for (int k = 0; k * T <= t; ++k) s += chi(t - k * T - L / c) + chi(t - k * T - L / c);
    return -sigma0 * s;
  };
  const double jumps[] = {5e-3, 7.5e-3, 15e-3, 17.5e-3};
  std::vector<double> all_h, all_e, m_h, m_e;
  double max_rel = 0, energy_after_pulse_min = 1e300, energy_after_pulse_max = 0;
  for (int k = 0; k <= steps; ++k) {
    if (k > 0) {
      st.t = (k - 1) * dt;  // products, as inside run_reference
      st = ref::run_reference(s, st, mesh, dt, 1);
    }
    const double t = k * dt, sh = st.sigma[n - 1][0], se = exact(t);
    all_h.push_back(sh);
    all_e.push_back(se);
    bool near_jump = false;
    for (double tj : jumps) near_jump |= std::abs(t - tj) <= 1.01 * dt;
    if (!near_jump) {
      m_h.push_back(sh);
      m_e.push_back(se);
      max_rel = std::max(max_rel, std::abs(sh - se) / (2 * sigma0));
    }
    double en = 0;
    for (int i = 0; i < n; ++i)
      en += 0.5 * st.mass[i] * st.v[i][0] * st.v[i][0] +
            0.5 * st.volume[i] * st.sigma[i][0] * st.sigma[i][0] / E;
    if (t >= pulse + 0.5 * dt) {
      energy_after_pulse_min = std::min(energy_after_pulse_min, en);
      energy_after_pulse_max = std::max(energy_after_pulse_max, en);
    }
  }
  const double masked = rel_l2_percent(m_h, m_e), unmasked = rel_l2_percent(all_h, all_e);
  std::printf(
      "shock bar kappa=1.2 C=1: max rel error away from jumps %.3e, masked L2 %.3e %%, "
      "unmasked %.2f %% (docs/method.md 1e-13 / 10.0); energy after pulse [%.6e, %.6e] J/m2 "
      "(docs/method.md 1e5, see below)\n",
      max_rel, masked, unmasked, energy_after_pulse_min, energy_after_pulse_max);
  EXPECT_LT(max_rel, 1e-6);
  EXPECT_LT(masked, 1e-4);
  EXPECT_NEAR(unmasked, 10.0, 1.0);
  // Energy: the exact input is σ0·v0·2.5 ms = 1e5 J/m². The discrete pulse holds 50 nodes, but
  // its leading node (x = 0 at t = 0, where v = v0 is imposed while σ = 0) carries half the
  // right-going invariant, hence half a node's energy: 1e5·(1 − Δt/(2·2.5 ms)) = 99 000 J/m²,
  // constant to round-off afterwards (C = 1 transports the nodes exactly).
  const double e_expected = 1e5 * (1 - dt / (2 * pulse));
  EXPECT_NEAR(energy_after_pulse_min, e_expected, e_expected * 1e-9);
  EXPECT_NEAR(energy_after_pulse_max, e_expected, e_expected * 1e-9);
}

// ---- 2D patch tests (plane strain, jittered lattice, κ = 2.4) ----
TEST(ReferencePatch2D, UniformStressWithTractionEdgesStaysAtRest) {
  const int nx = 8, ny = 8;
  Scene s = plane_scene(nx, ny, 2.4);
  const std::array<double, 3> sig{3.0, -2.0, 1.0};
  s.initial[int(Component::StressXX)].value = sig[0];
  s.initial[int(Component::StressYY)].value = sig[1];
  s.initial[int(Component::StressXY)].value = sig[2];
  for (auto [name, xv, nrm] :
       {std::tuple<const char*, double, double>{"left", 0.0, -1.0}, {"right", 1.0, 1.0}}) {
    auto g = line_x(name, xv);
    g.prescribed = {{Component::StressXX, constant(sig[0])}, {Component::StressXY, constant(sig[2])}};
    g.traction = true;
    g.normal = {nrm, 0};
    s.boundaries.push_back(g);
  }
  for (auto [name, yv, nrm] :
       {std::tuple<const char*, double, double>{"bottom", 0.0, -1.0}, {"top", 1.0, 1.0}}) {
    auto g = line_y(name, yv);
    g.prescribed = {{Component::StressYY, constant(sig[1])}, {Component::StressXY, constant(sig[2])}};
    g.traction = true;
    g.normal = {0, nrm};
    s.boundaries.push_back(g);
  }
  const auto mesh = ref::lattice_mesh(nx, ny);
  const auto init = ref::initial_state(s, lattice_points(nx, ny, 1, 1, 0.2, 7), mesh);
  const double dx = s.spacing(), dt = 0.5 * dx / s.material.wave_speed();
  const double vscale = dt * 3.0 / (s.material.density * dx);  // velocity one unbalanced step gives
  for (int steps : {1, 5}) {
    const auto out = ref::run_reference(s, init, mesh, dt, steps);
    double vmax = 0, smax = 0;
    for (std::size_t i = 0; i < out.v.size(); ++i) {
      vmax = std::max({vmax, std::abs(out.v[i][0]), std::abs(out.v[i][1])});
      for (int c = 0; c < 3; ++c) smax = std::max(smax, std::abs(out.sigma[i][c] - sig[c]));
    }
    std::printf("uniform stress patch, %d step(s): max|v| %.2e (scale %.2e), max|dsigma| %.2e\n",
                steps, vmax, vscale, smax);
    EXPECT_LT(vmax, 1e-12 * vscale);
    EXPECT_LT(smax, 1e-12 * 3.0);
  }
}

TEST(ReferencePatch2D, LinearVelocityGivesExactStressRate) {
  const int nx = 8, ny = 8;
  Scene s = plane_scene(nx, ny, 2.4);
  const double A[2][2] = {{0.02, 0.05}, {-0.03, 0.01}};
  for (int c = 0; c < 2; ++c) {
    auto& f = s.initial[c];  // VelocityX = 0, VelocityY = 1
    f.kind = tsph::SpaceFunction::Kind::Linear;
    f.value = 0;
    f.vector = {A[c][0], A[c][1]};
  }
  const auto x = lattice_points(nx, ny, 1, 1, 0.2, 11);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (i > 0 && i < nx - 1 && j > 0 && j < ny - 1) continue;
      const auto& p = x[i + nx * j];
      tsph::BoundaryGroup g;
      g.name = "b" + std::to_string(i) + "_" + std::to_string(j);
      g.where.kind = tsph::Selector::Kind::Box;
      g.where.a = {p[0], p[1], p[0], p[1]};
      g.where.tol = 1e-6;
      g.prescribed = {{Component::VelocityX, constant(A[0][0] * p[0] + A[0][1] * p[1])},
                      {Component::VelocityY, constant(A[1][0] * p[0] + A[1][1] * p[1])}};
      s.boundaries.push_back(g);
    }
  const auto mesh = ref::lattice_mesh(nx, ny);
  const auto init = ref::initial_state(s, x, mesh);
  const double dt = 0.5 * s.spacing() / s.material.wave_speed();
  const auto out = ref::run_reference(s, init, mesh, dt, 1);
  const auto rate = plane_strain_rate(s.material.youngs_modulus, s.material.poisson_ratio,
                                      A[0][0], A[1][1], A[0][1] + A[1][0]);
  const double norm = dt * std::sqrt(rate[0] * rate[0] + rate[1] * rate[1] + rate[2] * rate[2]);
  double worst = 0, vworst = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    double e2 = 0;
    for (int c = 0; c < 3; ++c) e2 += std::pow(out.sigma[i][c] - dt * rate[c], 2);
    worst = std::max(worst, std::sqrt(e2) / norm);
    for (int c = 0; c < 2; ++c) vworst = std::max(vworst, std::abs(out.v[i][c] - init.v[i][c]));
  }
  std::printf("linear velocity patch: max relative stress error %.2e, max |dv| %.2e\n", worst,
              vworst);
  EXPECT_LT(worst, 1e-10);
  EXPECT_LT(vworst, 1e-12);
}

// Traction edges (docs/method.md §5.4): under a uniform deformation rate the constrained law
// σ_tt += ν̄ Δσ_nn + Δt Ē d_tt must give exactly the interior rate De:d when σ_nn follows the
// interior rate; a wrong ν̄, Ē or σ_nn^{n+1} breaks it at the edge particles.
TEST(ReferencePatch2D, TractionEdgeConstrainedLawIsConsistent) {
  const int nx = 8, ny = 8;
  Scene s = plane_scene(nx, ny, 2.4);
  const double a = 0.02, b = -0.004;  // v = (a x, b y)
  const double E = s.material.youngs_modulus, nu = s.material.poisson_ratio;
  const auto rate = plane_strain_rate(E, nu, a, b, 0);
  s.initial[int(Component::VelocityX)].kind = tsph::SpaceFunction::Kind::Linear;
  s.initial[int(Component::VelocityX)].vector = {a, 0};
  s.initial[int(Component::VelocityY)].kind = tsph::SpaceFunction::Kind::Linear;
  s.initial[int(Component::VelocityY)].vector = {0, b};
  const auto x = lattice_points(nx, ny, 1, 1, 0.2, 13);
  // Left and right edges: velocity, particle by particle.
  for (int j = 0; j < ny; ++j)
    for (int i : {0, nx - 1}) {
      const auto& p = x[i + nx * j];
      tsph::BoundaryGroup g;
      g.name = "v" + std::to_string(i) + "_" + std::to_string(j);
      g.where.kind = tsph::Selector::Kind::Box;
      g.where.a = {p[0], p[1], p[0], p[1]};
      g.where.tol = 1e-6;
      g.prescribed = {{Component::VelocityX, constant(a * p[0])},
                      {Component::VelocityY, constant(b * p[1])}};
      s.boundaries.push_back(g);
    }
  // Top and bottom: traction edges, σ_yy ramping at the interior rate, σ_xy = 0.
  TimeFunction ramp;
  ramp.kind = TimeFunction::Kind::Table;
  ramp.table = {{0.0, 0.0}, {1.0, rate[1]}};
  for (auto [name, yv, nrm] :
       {std::tuple<const char*, double, double>{"bottom", 0.0, -1.0}, {"top", 1.0, 1.0}}) {
    auto g = line_y(name, yv);
    g.prescribed = {{Component::StressYY, ramp}, {Component::StressXY, constant(0)}};
    g.traction = true;
    g.normal = {0, nrm};
    s.boundaries.push_back(g);
  }
  const auto mesh = ref::lattice_mesh(nx, ny);
  const auto init = ref::initial_state(s, x, mesh);
  const double dt = 0.5 * s.spacing() / s.material.wave_speed();
  const int steps = 3;
  const auto out = ref::run_reference(s, init, mesh, dt, steps);
  const double norm = steps * dt * std::hypot(rate[0], rate[1]);
  double worst = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(out.sigma[i][c] - steps * dt * rate[c]) / norm);
  std::printf("traction-edge patch, %d steps: max relative stress error %.2e\n", steps, worst);
  EXPECT_LT(worst, 1e-10);
}

// ---- Jaumann sign (docs/method.md §1): a counter-clockwise rotation carries the stress with it
// ----
TEST(ReferenceJaumann, RigidRotationCarriesStress) {
  const int nx = 8, ny = 8;
  Scene s = plane_scene(nx, ny, 2.4);
  s.effects.jaumann = true;
  const double dt = 0.5 * s.spacing() / s.material.wave_speed();
  const int steps = 100;
  const double Om = M_PI / 4 / (steps * dt);  // rotate by +45°
  s.initial[int(Component::VelocityX)].kind = tsph::SpaceFunction::Kind::Linear;
  s.initial[int(Component::VelocityX)].vector = {0, -Om};
  s.initial[int(Component::VelocityY)].kind = tsph::SpaceFunction::Kind::Linear;
  s.initial[int(Component::VelocityY)].vector = {Om, 0};
  s.initial[int(Component::StressXX)].value = 1.0;
  const auto mesh = ref::lattice_mesh(nx, ny);
  const auto init = ref::initial_state(s, lattice_points(nx, ny, 1, 1, 0.2, 5), mesh);
  const auto out = ref::run_reference(s, init, mesh, dt, steps);
  // Exact: σa·[[½, ½], [½, ½]]; the scheme is a midpoint rule on the rotation ODE (error ~1e-5).
  for (std::size_t i = 0; i < out.sigma.size(); ++i) {
    EXPECT_NEAR(out.sigma[i][0], 0.5, 1e-3);
    EXPECT_NEAR(out.sigma[i][1], 0.5, 1e-3);
    EXPECT_NEAR(out.sigma[i][2], 0.5, 1e-3);
  }
  std::printf("jaumann rotation +45 deg: sigma = (%.6f, %.6f, %.6f), exact (0.5, 0.5, 0.5)\n",
              out.sigma[0][0], out.sigma[0][1], out.sigma[0][2]);
}

// ---- moving particles + Jaumann: a nonlinear run stays finite and conserves mass ----
TEST(ReferenceMoving2D, MovingJaumannRunConservesMass) {
  const int nx = 10, ny = 10;
  Scene s = plane_scene(nx, ny, 2.4);
  s.effects.moving_particles = true;
  s.effects.jaumann = true;
  const double Om = 0.3;
  s.initial[int(Component::VelocityX)].kind = tsph::SpaceFunction::Kind::Linear;
  s.initial[int(Component::VelocityX)].value = 0.5 * Om;
  s.initial[int(Component::VelocityX)].vector = {0, -Om};
  s.initial[int(Component::VelocityY)].kind = tsph::SpaceFunction::Kind::Linear;
  s.initial[int(Component::VelocityY)].value = -0.5 * Om;
  s.initial[int(Component::VelocityY)].vector = {Om, 0};
  s.initial[int(Component::StressXX)].kind = tsph::SpaceFunction::Kind::Sine;
  s.initial[int(Component::StressXX)].value = 5.0;
  s.initial[int(Component::StressXX)].vector = {M_PI, 0};
  auto top = line_y("top", 1.0);
  top.prescribed = {{Component::StressYY, constant(0)}, {Component::StressXY, constant(0)}};
  top.traction = true;
  top.normal = {0, 1};
  s.boundaries = {top};
  const auto mesh = ref::lattice_mesh(nx, ny);
  const auto x0 = lattice_points(nx, ny, 1, 1, 0.2, 9);
  const auto init = ref::initial_state(s, x0, mesh);
  const double dt = 0.8 * s.spacing() / s.material.wave_speed();
  const auto out = ref::run_reference(s, init, mesh, dt, 20);

  double m0 = 0, m1 = 0, rho_vol = 0, vol = 0, umax = 0, xerr = 0;
  bool finite = true;
  for (std::size_t i = 0; i < x0.size(); ++i) {
    m0 += init.mass[i];
    m1 += out.mass[i];
    rho_vol += out.mass[i] / out.volume[i] * out.volume[i];
    vol += out.volume[i];
    for (int c = 0; c < 2; ++c) {
      finite &= std::isfinite(out.x[i][c]) && std::isfinite(out.v[i][c]);
      umax = std::max(umax, std::abs(out.u[i][c]));
      xerr = std::max(xerr, std::abs(out.x[i][c] - (x0[i][c] + out.u[i][c])));
    }
    for (int c = 0; c < 3; ++c) finite &= std::isfinite(out.sigma[i][c]);
  }
  const auto g = ref::cell_geometry(2, mesh, out.x);
  double cells = 0;
  for (double a : g.virtual_volume) cells += a;
  std::printf("moving+jaumann 20 steps: mass %.17g -> %.17g, sum rho*vol %.17g, volume %.15g "
              "(cells %.15g), max|u| %.3e\n",
              m0, m1, rho_vol, vol, cells, umax);
  EXPECT_TRUE(finite);
  EXPECT_EQ(m0, m1);                        // masses are fixed
  EXPECT_NEAR(rho_vol, m0, 1e-14 * m0);     // ρ = m/Ω
  EXPECT_NEAR(vol, cells, 1e-14 * cells);   // real volumes tile the current cells
  EXPECT_GT(umax, 0.1 * s.spacing());       // the particles did move
  EXPECT_LT(xerr, 1e-14);                   // x = x0 + u
  EXPECT_NE(vol, 1.0);                      // the volume was recomputed
}

// ---- a singular correction matrix stops the run and names the particle ----
TEST(ReferenceErrors, SingularCorrectionMatrixThrows) {
  const int nx = 4, ny = 4;
  Scene s = plane_scene(nx, ny, 0.5);  // each virtual particle sees only its right-angle corner
  const auto mesh = ref::lattice_mesh(nx, ny);
  const auto init = ref::initial_state(s, lattice_points(nx, ny, 1, 1, 0.0, 1), mesh);
  try {
    ref::run_reference(s, init, mesh, 1e-4, 1);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("singular correction matrix"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle 0"), std::string::npos) << msg;
  }
}
