// Tensile instability (docs/results/stability/tensile.md): a bar and a plate pre-stressed in
// uniform tension or compression (cases/stability/tensile_{bar,plate}.toml), held by v = 0 in edge
// bands, moving particles, 5 % jitter plus a random velocity of 1 % of |σ0|/(ρc). Three schemes
// from the same initial state: the two-set engine (tsph::Solver), the collocated TSPH and the
// classic single-set SPH baselines (bench/study/baselines.hpp).
// Measured figures (this test's sizes: bar 101 particles, 4 L/c, 545 steps; plate 21 × 21,
// 8 L/c_d) are quoted next to each bound; the test prints them ("[ measured ]"), and
// `tsph_tensile_study tensile` prints them for the study sizes.
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <tuple>

#include "study/baselines.hpp"
#include "tsph/run.hpp"

namespace {

using namespace tsph;
using namespace tsph::baseline;

struct Summary {
  double d0 = 0, min_d = 1e300, final_d = 0;  // pair distance / Δx
  double max_noise = 0, final_noise = 0;
  double max_k = 0, final_k = 0;  // kinetic energy / initial
  bool failed = false;
  std::vector<TensileSample> samples;
};

Summary summarise(const TensileRun& run) {
  Summary s;
  s.samples = run.samples;
  s.failed = run.failed;
  const double k0 = run.samples.front().kinetic;
  s.d0 = run.samples.front().min_distance;
  for (const auto& x : run.samples) {
    s.min_d = std::min(s.min_d, x.min_distance);
    s.max_noise = std::max(s.max_noise, x.stress_noise);
    s.max_k = std::max(s.max_k, x.kinetic / k0);
  }
  s.final_d = run.samples.back().min_distance;
  s.final_noise = run.samples.back().stress_noise;
  s.final_k = run.samples.back().kinetic / k0;
  return s;
}

template <int Dim>
Summary run_case(const std::string& name, int sign, Scheme scheme, const std::string& extra) {
  const std::string file =
      std::string(TSPH_SOURCE_DIR) + "/cases/stability/tensile_" + name + ".toml";
  const Scene base = load_scene(file);
  const double s0 = base.initial[int(Component::StressXX)].value;
  std::vector<std::string> ov{"initial.stress_xx=" + std::to_string(sign * s0)};
  if (Dim == 2) {
    ov.push_back("initial.stress_yy=" + std::to_string(sign * s0));
    // Smaller than the scene (31 × 31, 4 L/c_d) for the test budget, run twice as long so that
    // the classic scheme's clumps have time to form.
    ov.push_back("particles.count=[21, 21]");
    ov.push_back("time.end_s=0.218");
  }
  if (!extra.empty()) ov.push_back(extra);
  const Scene scene = load_scene(file, ov);
  InitialState init = build_initial_state(scene);
  perturb_velocity(init, 0.01 * s0 / (scene.material.density * scene.material.wave_speed()), 11);
  const double dt = scene_dt(scene, init);
  const long steps = long(std::lround(scene.time.end / dt));
  std::array<double, voigt_size(Dim)> sigma0{};
  sigma0[0] = sign * s0;
  if constexpr (Dim == 2) sigma0[1] = sign * s0;
  const Summary s = summarise(run_tensile<Dim>(scene, init, scheme, dt, steps, 1, sigma0));
  std::cout << "[ measured ] " << name << (sign > 0 ? " tension " : " compression ")
            << scheme_name(scheme) << (extra.empty() ? "" : " " + extra) << ": d0 " << s.d0 << " min d " << s.min_d << " final d "
            << s.final_d << " max noise " << s.max_noise << " final noise " << s.final_noise
            << " max KE/KE0 " << s.max_k << " final " << s.final_k << (s.failed ? " (failed)" : "")
            << "\n";
  return s;
}

/// Runs are cached: several tests read the same one.
/// `extra`: one more scene override ("" for none).
const Summary& get(const std::string& name, int sign, Scheme scheme, const std::string& extra = "") {
  static std::map<std::tuple<std::string, int, int, std::string>, Summary> cache;
  const auto key = std::make_tuple(name, sign, int(scheme), extra);
  auto it = cache.find(key);
  if (it == cache.end())
    it = cache
             .emplace(key, name == "bar" ? run_case<1>(name, sign, scheme, extra)
                                         : run_case<2>(name, sign, scheme, extra))
             .first;
  return it->second;
}

class Tensile : public ::testing::TestWithParam<std::string> {};

/// Two sets stay regular and quiet: no pair closer than at the start, noise < 1 % σ0, no KE growth.
void expect_regular(const Summary& s) {
  ASSERT_FALSE(s.failed);
  EXPECT_GT(s.min_d, s.d0 - 0.005) << "particles approached each other";
  EXPECT_LT(s.max_noise, 0.01) << "stress noise relative to σ0";
  EXPECT_LT(s.max_k, 1.01) << "kinetic energy grew";
}

// Two sets: regular and quiet in tension. Bar: min d 0.9145 = d0, max noise 0.0039 (the
// random velocity's own stress, ρc·v ≈ 1 % σ0 at most, decaying), KE never above its start
// (max ratio 1.0, final 0.011: Lax–Wendroff only dissipates). Plate: min d 0.9011 (d0 0.9021),
// max noise 0.0024, max KE ratio 1.0, final 0.035.
TEST_P(Tensile, TwoSetsStayRegularInTension) { expect_regular(get(GetParam(), +1, Scheme::TwoSet)); }

// The same with time.advection = "field" (scene.hpp: the particles moved by the velocity field
// step 2 differentiates). Measured: bar min d 0.914418, final 0.914458 (= d0; the trapezoid's
// final 0.914938), max noise 0.0039; plate min d 0.902024, final 0.902075 (d0 0.902065; the
// trapezoid's final 0.903853), max noise 0.0023; KE never above its start.
TEST_P(Tensile, TwoSetsStayRegularInTensionWithFieldAdvection) {
  expect_regular(get(GetParam(), +1, Scheme::TwoSet, "time.advection=\"field\""));
}

// The response does not depend on the sign of the prestress: the corrected gradient of a
// uniform stress vanishes on any layout, so σ0 enters only through the particle motion, which is
// of the order of the perturbation (a few 1e-6 Δx). Measured relative differences, KE / noise /
// distance: bar 1.6e-14 / 5.4e-14 / 0, plate 7.4e-15 / 1.8e-14 / 3.3e-16: round-off. The bounds
// leave four orders of magnitude; a scheme that feels the prestress (classic SPH) differs by O(1).
TEST_P(Tensile, TwoSetsDoNotDependOnTheSignOfThePrestress) {
  const Summary& t = get(GetParam(), +1, Scheme::TwoSet);
  const Summary& c = get(GetParam(), -1, Scheme::TwoSet);
  ASSERT_EQ(t.samples.size(), c.samples.size());
  double dk = 0, kmax = 0, dn = 0, nmax = 0, dd = 0;
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    dk = std::max(dk, std::abs(t.samples[i].kinetic - c.samples[i].kinetic));
    kmax = std::max(kmax, t.samples[i].kinetic);
    dn = std::max(dn, std::abs(t.samples[i].stress_noise - c.samples[i].stress_noise));
    nmax = std::max(nmax, t.samples[i].stress_noise);
    dd = std::max(dd, std::abs(t.samples[i].min_distance - c.samples[i].min_distance));
  }
  std::cout << "[ measured ] " << GetParam() << " two-set tension vs compression: max |ΔKE|/KE "
            << dk / kmax << ", max |Δnoise|/noise " << dn / nmax << ", max |Δd| " << dd << "\n";
  EXPECT_LT(dk / kmax, 1e-10);
  EXPECT_LT(dn / nmax, 1e-10);
  EXPECT_LT(dd, 1e-12);
}

// Classic SPH clumps in tension (Swegle): pairs form, the minimum distance halves and the
// stress noise is of the order of σ0 itself. Bar: min d 0.478, max noise 1.44, KE × 2.0e4;
// plate: min d 0.209, max noise 0.76, KE × 4.3e3.
TEST_P(Tensile, ClassicSphClumpsInTension) {
  const Summary& s = get(GetParam(), +1, Scheme::Classic);
  EXPECT_LT(s.min_d, 0.7) << "no clumping detected";
  EXPECT_GT(s.max_noise, 0.3);
  EXPECT_GT(s.max_k, 100.0);
}

// ...and not in compression, where the same scheme and layout stay regular: the noise there is
// the uncorrected kernel's error on the jittered layout (bar: max 0.118), not a growing mode.
// Bar: min d 0.912 (d0 0.9145), KE × 299 (the jitter's forcing, then flat); plate: min d 0.821,
// max noise 0.203 (tension 0.76: 3.7 times). This pair is what makes the clumping test able to
// fail: the same detector on the same scheme passes when only the sign of σ0 changes.
TEST_P(Tensile, ClassicSphStaysRegularInCompression) {
  const Summary& s = get(GetParam(), -1, Scheme::Classic);
  ASSERT_FALSE(s.failed);
  EXPECT_GT(s.min_d, 0.7);
  EXPECT_LT(s.max_noise, 0.3);
  const Summary& t = get(GetParam(), +1, Scheme::Classic);
  EXPECT_GT(t.max_noise, 3 * s.max_noise) << "tension should be far noisier than compression";
}

// The collocated variant (virtual set = real set) is unstable with either sign: the two-stage
// update of a central operator amplifies every mode (|G|² = 1 + (CŠ)⁴/4), so it grows from the
// perturbation whatever the prestress, while the two-set scheme only dissipates. Bar: blows up
// (singular correction matrix after 473 of 545 steps, KE × 7.9e7); plate: KE × 255 at the end,
// max noise 0.081 (two-set: KE × 0.035, noise 0.0024).
TEST_P(Tensile, CollocatedVariantGrowsWithEitherSign) {
  for (int sign : {+1, -1}) {
    const Summary& s = get(GetParam(), sign, Scheme::Collocated);
    const Summary& two = get(GetParam(), sign, Scheme::TwoSet);
    EXPECT_TRUE(s.failed || s.final_k > 1.5) << "sign " << sign << ": KE/KE0 " << s.final_k;
    EXPECT_LT(two.final_k, 0.5) << "sign " << sign;
    EXPECT_GT(s.max_noise, 2 * two.max_noise);
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, Tensile, ::testing::Values("bar", "plate"),
                         [](const auto& info) { return info.param; });

}  // namespace
