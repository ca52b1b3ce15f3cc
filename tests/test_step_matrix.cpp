// Linear stability by eigenvalues (bench/study/step_matrix.hpp,
// docs/results/stability/step_matrix.md): with fixed particles one step is y = A x, and A's
// eigenvalues are the scheme's amplification factors on a layout, boundaries included. The figures
// in the comments come from
// `./tsph study step-matrix` (numpy) and are recomputed here with Eigen.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <iostream>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "csv_table.hpp"
#include "study/step_matrix.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"

namespace {

namespace fs = std::filesystem;
using tsph::StepMatrix;

std::string stability_case(const std::string& name) {
  return std::string(TSPH_SOURCE_DIR) + "/cases/stability/" + name + ".toml";
}

tsph::Scene load(const std::string& name, std::vector<std::string> sets) {
  sets.push_back("effects=[]");
  return tsph::load_scene(stability_case(name), sets);
}

Eigen::MatrixXd to_eigen(const StepMatrix& m) {
  Eigen::MatrixXd a(m.size, m.size);
  for (std::size_t i = 0; i < m.size; ++i)
    for (std::size_t j = 0; j < m.size; ++j) a(Eigen::Index(i), Eigen::Index(j)) = m(i, j);
  return a;
}

/// The eigenvalue of largest modulus.
std::complex<double> top_eigenvalue(const Eigen::MatrixXd& a) {
  const Eigen::VectorXcd lam = Eigen::EigenSolver<Eigen::MatrixXd>(a, false).eigenvalues();
  Eigen::Index k = 0;
  for (Eigen::Index i = 1; i < lam.size(); ++i)
    if (std::abs(lam(i)) > std::abs(lam(k))) k = i;
  return lam(k);
}

/// Orthonormal bases of the even and odd states under the mirror y → y_min + y_max − y of a
/// rectangle's layout (S v_y = −v_y, S σ_xy = −σ_xy, the other fields kept): {x ± S x}/√2 over
/// particle pairs, x/1 for particles on the mirror line.
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> mirror_bases(const StepMatrix& m) {
  const std::size_t N = m.particles;
  double y0 = 1e300, y1 = -1e300, dx = 1e300;
  for (std::size_t i = 0; i < N; ++i) {
    y0 = std::min(y0, m.x[2 * i + 1]);
    y1 = std::max(y1, m.x[2 * i + 1]);
  }
  for (std::size_t i = 1; i < N; ++i)
    dx = std::min(dx, std::hypot(m.x[2 * i] - m.x[0], m.x[2 * i + 1] - m.x[1]));
  std::map<std::pair<long, long>, std::size_t> where;
  const auto key = [&](double x, double y) {
    return std::make_pair(std::lround(x / (1e-3 * dx)), std::lround(y / (1e-3 * dx)));
  };
  for (std::size_t i = 0; i < N; ++i) where[key(m.x[2 * i], m.x[2 * i + 1])] = i;
  std::vector<Eigen::VectorXd> even, odd;
  const int sign[5] = {1, -1, 1, 1, -1};
  for (std::size_t i = 0; i < N; ++i) {
    const auto it = where.find(key(m.x[2 * i], y0 + y1 - m.x[2 * i + 1]));
    if (it == where.end()) throw std::runtime_error("mirror_bases: the layout is not symmetric");
    const std::size_t j = it->second;
    if (j < i) continue;
    for (int f = 0; f < 5; ++f) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(Eigen::Index(m.size));
      const Eigen::Index a = Eigen::Index(f * N + i), b = Eigen::Index(f * N + j);
      if (j == i) {  // on the mirror line: the field is even (sign +1) or odd (−1) itself
        e(a) = 1;
        (sign[f] > 0 ? even : odd).push_back(e);
        continue;
      }
      e(a) = e(b) = 1 / std::sqrt(2.0);  // x + S x for sign +1
      Eigen::VectorXd o = e;
      o(b) = -o(b);
      (sign[f] > 0 ? even : odd).push_back(e);
      (sign[f] > 0 ? odd : even).push_back(o);
    }
  }
  const auto stack = [&](const std::vector<Eigen::VectorXd>& v) {
    Eigen::MatrixXd q(Eigen::Index(m.size), Eigen::Index(v.size()));
    for (std::size_t k = 0; k < v.size(); ++k) q.col(Eigen::Index(k)) = v[k];
    return q;
  };
  return {stack(even), stack(odd)};
}

double growth_per_s(std::complex<double> lam, double dt) {
  return std::log(std::abs(lam)) / dt;
}

}  // namespace

TEST(StepMatrix, TwoTaylorStepsAreExactlyQuadraticInTheTimeStep) {
  // A(Δt) = A₀ + Δt A₁ + Δt² A₂: step 1 adds Δt/2 times the rates at tⁿ, step 2 Δt times the
  // rates of that half-step state, and the boundary prescriptions A₀ act on the result. A₀, A₁,
  // A₂ from three time steps predict a fourth to round-off (any per-step operation not of this
  // form, a filter or a rescaling, breaks it), and A₀ is a projection: prescribing twice is
  // prescribing once. Cantilever layout, 41 × 5, κ = 1.8: its clamp and outward free edges.
  const tsph::Scene scene = load("cantilever", {"particles.count=[41,5]"});
  const StepMatrix own = tsph::step_matrix<2>(scene);  // at the scene's Δt
  const double dt = own.dt;
  const double steps[4] = {dt, dt / 2, dt / 3, dt / 4};
  std::vector<Eigen::MatrixXd> a = {to_eigen(own)};
  for (int k = 1; k < 4; ++k) a.push_back(to_eigen(tsph::step_matrix<2>(scene, steps[k])));
  Eigen::Matrix3d v;
  for (int k = 0; k < 3; ++k) v.row(k) << 1, steps[k], steps[k] * steps[k];
  const Eigen::Matrix3d w = v.inverse();
  Eigen::MatrixXd c[3];
  for (int p = 0; p < 3; ++p) c[p] = w(p, 0) * a[0] + w(p, 1) * a[1] + w(p, 2) * a[2];
  const Eigen::MatrixXd predicted = c[0] + steps[3] * c[1] + steps[3] * steps[3] * c[2];
  const auto largest = [](const Eigen::MatrixXd& m) {
    double r = 0;
    for (Eigen::Index i = 0; i < m.size(); ++i) r = std::max(r, std::abs(m.data()[i]));
    return r;
  };
  const Eigen::MatrixXd step_part = a[3] - c[0];
  const double error = largest(a[3] - predicted), scale = largest(step_part);
  const double idempotence = largest(c[0] * c[0] - c[0]);
  std::cout << "[ measured ] A(Δt/4) from A(Δt), A(Δt/2), A(Δt/3): largest error " << error
            << " against largest |A − A₀| " << scale << "; |A₀² − A₀| = " << idempotence << "\n";
  EXPECT_GT(scale, 1e-3);
  EXPECT_LT(error, 1e-11 * scale);
  EXPECT_LT(idempotence, 1e-10);
}

TEST(StepMatrix, BreathingDiskGrowsOnlyBelowItsSmallCourantLimit) {
  // The disk of stability.md's small-Courant table (rings 5, its outward rim, fixed particles,
  // κ = 1.8): no mode grows at the scene's C = 0.8 (|λ| − 1 ≤ 1e-9; the rigid motions have
  // |λ| = 1), and at C = 0.1, where the run is stopped by the guard, the top mode grows as
  // e^{γt} with γ = 39.8 /s (0.314 s: e^{12.5}).
  const auto at = [](double courant) {
    return tsph::step_matrix<2>(
        load("spinning_disk", {"particles.rings=5", "time.courant=" + std::to_string(courant)}));
  };
  const StepMatrix stable = at(0.8), small = at(0.1);
  const auto lam_stable = top_eigenvalue(to_eigen(stable));
  const auto lam_small = top_eigenvalue(to_eigen(small));
  std::cout << "[ measured ] disk rings 5, κ 1.8: C 0.8 |λ| − 1 = " << std::abs(lam_stable) - 1
            << "; C 0.1 γ = " << growth_per_s(lam_small, small.dt) << " /s\n";
  EXPECT_LE(std::abs(lam_stable), 1 + 1e-9);
  EXPECT_GT(growth_per_s(lam_small, small.dt), 10.0);
}

TEST(StepMatrix, CantileverLongRunGrowsAtTheTopOddModesRate) {
  // The case's long run (fixed particles, 81 × 9, κ = 1.8, C = 0.8) is stopped by the runaway
  // guard at 35.5 s (Cantilever.LongRunGrowsAModeAtKappa18AndTheGuardStopsIt). The bending
  // motion is odd under the mirror across the beam, so it excites only odd modes; the top odd
  // eigenvalue predicts the growth, γ = 0.2347 /s (numpy), and the run's energy where the mode
  // dominates (2 E(0) < E < 9 E(0)) grows as e^{2γt} with γ = 0.2358 /s. At 41 × 5 no odd mode
  // grows, and the same run completes 60 s (step_matrix.md).
  const tsph::Scene scene = load("cantilever", {});
  const StepMatrix m = tsph::step_matrix<2>(scene);
  const Eigen::MatrixXd a = to_eigen(m);
  const auto [even, odd] = mirror_bases(m);
  ASSERT_EQ(even.cols() + odd.cols(), Eigen::Index(m.size));
  // A commutes with the mirror: it maps each class into itself.
  const Eigen::MatrixXd cross = even.transpose() * a * odd;
  double leak = 0;
  for (Eigen::Index i = 0; i < cross.size(); ++i) leak = std::max(leak, std::abs(cross.data()[i]));
  EXPECT_LT(leak, 1e-12);
  const Eigen::MatrixXd a_odd = odd.transpose() * a * odd;
  const double predicted = growth_per_s(top_eigenvalue(a_odd), m.dt);

  tsph::RunOptions o;
  // Followed to 10 E(0), past the default stop at a 25 % gain: the fit needs the mode to dominate.
  o.energy_gain_stop = 9;
  o.out_dir = (fs::path(TSPH_BINARY_DIR) / "step_matrix_out" / "long").string();
  fs::remove_all(o.out_dir);
  const tsph::RunSummary r = tsph::run_scene(
      load("cantilever", {"time.end_s=40.0", "output.probe_every=1000", "output.energy_every=100"}),
      o);
  ASSERT_EQ(r.status, "failed") << "the mode did not grow to the guard's bound in 40 s";
  const auto e = tsph::testing::read_csv(fs::path(o.out_dir) / "energy.csv");
  const double e0 = e["total"].front();
  double st = 0, sl = 0, stt = 0, stl = 0;
  int k = 0;
  for (std::size_t i = 0; i < e["t"].size(); ++i) {
    const double ei = e["total"][i];
    if (!(ei > 2 * e0 && ei < 9 * e0)) continue;
    const double t = e["t"][i], l = std::log(ei - e0);
    st += t, sl += l, stt += t * t, stl += t * l, ++k;
  }
  ASSERT_GT(k, 10);
  const double measured = 0.5 * (k * stl - st * sl) / (k * stt - st * st);
  std::cout << "[ measured ] cantilever 81 × 9: top odd mode γ = " << predicted << " /s predicted, "
            << measured << " /s in the run (stopped at " << r.simulated_time_s << " s)\n";
  EXPECT_GT(predicted, 0.0);
  EXPECT_NEAR(measured, predicted, 0.05 * predicted);
}

namespace {

/// The Mode-I half model at 0.25 m (41 × 9: the tip on the lattice) with `sets`.
tsph::Scene coarse_crack(std::vector<std::string> sets) {
  sets.push_back("particles.count=[41, 9]");
  return load("crack_half_10tc", sets);
}

}  // namespace

// The tip filter of order 16 (tip_filter.order; docs/results/stability/tip_mode.md, "Filters of
// higher order") reaches D^8, and 1 − α(−D)^8 amplifies any mode with −D beyond 2^{1/8} (a
// checkerboard's triangle means are ±1/3, not 0; at the edges the FPM values extrapolate). Measured
// (printed by this test; not from the step-matrix study): the untreated half model's top |λ| − 1
// is 1.803e-5 per step; the case's treatment (tip faces, both fields, the stress by its change, R =
// 8Δx) 1.791e-5: nothing new grows. The same filter on the stress itself: 7.44e-3 per step, an edge
// mode amplified by the filter every step; the parser refuses it (unit_tip_mode
// TipMode.HighOrderFilterFiltersTheStressOnlyByItsChange), so it is built here past the parser.
TEST(StepMatrix, HighOrderTipFilterAddsNoGrowingModeOnTheIncrement) {
  const std::vector<std::string> treatment = {
      "tip_faces.ahead=[1.0, 0.0]", "tip_filter.radius_spacings=8", "tip_filter.fields=\"both\"",
      "tip_filter.stress_increment=true", "tip_filter.order=16"};
  const double untreated =
      std::abs(top_eigenvalue(to_eigen(tsph::step_matrix<2>(coarse_crack({}))))) - 1;
  const double treated =
      std::abs(top_eigenvalue(to_eigen(tsph::step_matrix<2>(coarse_crack(treatment))))) - 1;
  tsph::Scene on_stress = coarse_crack(treatment);
  on_stress.tip_filter.stress_increment = false;
  on_stress.tip_faces.enabled = false;
  const double amplified = std::abs(top_eigenvalue(to_eigen(tsph::step_matrix<2>(on_stress)))) - 1;
  std::printf(
      "half model 41 x 9, top |lambda| - 1 per step: untreated %.4g, order-16 filter on "
      "the stress's change %.4g, on the stress itself %.4g\n",
      untreated, treated, amplified);
  EXPECT_LT(treated, untreated + 1e-6) << "the treatment adds a growing mode";
  EXPECT_GT(amplified, 100 * untreated) << "the filter on the stress itself no longer amplifies";
}
