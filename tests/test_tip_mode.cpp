// The odd–even crack-tip mode of docs/method.md §9: its measurement (tsph::SifSampler's
// tip_alt_stress / tip_alt_opening, engine/tsph/sif.hpp) and the tip filter ([tip_filter],
// engine/tsph/tip_filter.hpp), on the Mode-I half model to 10 t_c
// (cases/stability/crack_half_10tc.toml).
//
// The metric. A plain odd–even ratio (|Σ(−1)^j f_j| / Σ|f_j| over the 4 ligament particles
// ahead of the tip) is not zero on a smooth singular profile: 1/√r sampled at r = Δx..4Δx alone
// gives 0.132. tip_alt_stress fits σ_yy within 4Δx of the tip (faces excluded) by the Williams
// terms n = 1, 3, 5, 6 plus A (−1)^column and reports |A| / σ_near, σ_near = K/√(2πΔx) the
// singular term at r = Δx; tip_alt_opening does the same for the face opening velocity at the
// first six face positions (√r, r^{3/2}, r^{5/2} plus A (−1)^j), relative to the smooth RMS.
//
// What the mode is (measured on snapshots, untreated run): a column-to-column pattern of σ_yy in
// the columns just behind and above the tip (x = a − Δx low, a − 2Δx and a high), which reaches
// 12 rows up by 10 t_c, and the face particle next to the tip running away upwards (u_y 0.21 m
// at 10 t_c against 0.02–0.04 m for its neighbours). A σ_yy(x) that does not vary in y exerts no
// force, so the pattern, once deposited, stays; it grows with the near-tip load (σ_near/σ0 =
// 8.2 at 3 t_c, 20.5 at 10 t_c), and A/σ_near is 0.09 at 3 t_c, 0.118 at 10 t_c.
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/sif.hpp"
#include "tsph/solver.hpp"

namespace {

using Exec = Kokkos::DefaultExecutionSpace;
using Effects = tsph::EffectSet<tsph::effect::none>;

std::string scene_path(const std::string& name) {
  return std::string(TSPH_SOURCE_DIR) + "/cases/stability/" + name + ".toml";
}

/// Fields on the sampler's particles from functions of the position relative to the tip:
/// σ_yy(x, y) and the face velocity v_y(x) (everything else zero).
template <class Stress, class Velocity>
std::vector<double> synthetic_rows(const tsph::SifSampler& sif, const tsph::InitialState& init,
                                   const Stress& syy, const Velocity& vy) {
  constexpr int STRIDE = 7;
  std::vector<double> rows(sif.particles().size() * STRIDE, 0.0);
  for (std::size_t k = 0; k < sif.particles().size(); ++k) {
    const int i = sif.particles()[k];
    rows[k * STRIDE + 1] = vy(init.x[i], init.y[i]);
    rows[k * STRIDE + 3] = syy(init.x[i], init.y[i]);
  }
  return rows;
}

struct SmoothField {
  double a[4] = {1e9, 0.3e9, -0.05e9, 0.02e9};  // Williams terms 1, 3, 5, 6 (Pa at r = Δx)
  double dx = 0.05, tip = 5.0;
  double stress(double x, double y) const {
    const double r = std::hypot(x - tip, y) / dx, th = std::atan2(y, x - tip);
    if (r == 0) return 3 * a[0];  // the tip: any finite value (the fit leaves it out)
    const int n[4] = {1, 3, 5, 6};
    double s = 0;
    for (int t = 0; t < 4; ++t) s += a[t] * tsph::williams_normal_stress(n[t], r, th);
    return s;
  }
  double velocity(double x, double y) const {  // opening: body above, v_y = +opening/2
    if (std::abs(y) > 1e-9 || x >= tip) return 0.0;
    const double r = (tip - x) / dx;
    return 3.0 * std::sqrt(r) - 0.2 * r * std::sqrt(r) + 0.01 * r * r * std::sqrt(r);
  }
};

TEST(TipMode, MetricIsZeroOnSmoothSingularFields) {
  const auto scene = tsph::load_scene(scene_path("crack_half_10tc"));
  const auto init = tsph::build_initial_state(scene);
  tsph::SifSampler sif(scene, init);
  const SmoothField f;
  const auto rows = synthetic_rows(
      sif, init, [&](double x, double y) { return f.stress(x, y); },
      [&](double x, double y) { return f.velocity(x, y); });
  const auto s = sif.evaluate(rows, 7);
  // Measured: 0 and 1.1e-15 (round-off).
  std::printf("smooth field: tip_alt_stress %.3g, tip_alt_opening %.3g\n", s.tip_alt_stress,
              s.tip_alt_opening);
  EXPECT_LT(s.tip_alt_stress, 1e-9);
  EXPECT_LT(s.tip_alt_opening, 1e-9);
  EXPECT_NEAR(s.near_tip_stress, f.a[0] / scene.sif.sigma0, 1e-9);
}

TEST(TipMode, MetricRecoversAnAddedAlternation) {
  const auto scene = tsph::load_scene(scene_path("crack_half_10tc"));
  const auto init = tsph::build_initial_state(scene);
  tsph::SifSampler sif(scene, init);
  const SmoothField f;
  auto parity = [&](double x) { return std::lround((x - f.tip) / f.dx) % 2 ? -1.0 : 1.0; };
  const double amp = 0.05 * f.a[0];  // 5 % of the near-tip stress
  const auto rows = synthetic_rows(
      sif, init, [&](double x, double y) { return f.stress(x, y) + amp * parity(x); },
      [&](double x, double y) {
        return f.velocity(x, y) + (y == 0 && x < f.tip ? 0.5 * parity(x) : 0.0);
      });
  const auto s = sif.evaluate(rows, 7);
  std::printf("added alternation 0.05: tip_alt_stress %.6f, tip_alt_opening %.6f\n",
              s.tip_alt_stress, s.tip_alt_opening);
  EXPECT_NEAR(s.tip_alt_stress, 0.05, 1e-9);
  EXPECT_GT(s.tip_alt_opening, 0.05);

  // A smooth term the fit does not hold (Williams n = 7, 5 % of the leading term at r = 4Δx):
  // the metric stays small. Measured: 0.0002.
  const auto rows7 = synthetic_rows(
      sif, init,
      [&](double x, double y) {
        const double r = std::hypot(x - f.tip, y) / f.dx, th = std::atan2(y, x - f.tip);
        const double scale = 0.05 * f.a[0] * tsph::williams_normal_stress(1, 4, 0) /
                             tsph::williams_normal_stress(7, 4, 0);
        return f.stress(x, y) + (r > 0 ? scale * tsph::williams_normal_stress(7, r, th) : 0.0);
      },
      [&](double x, double y) { return f.velocity(x, y); });
  const auto s7 = sif.evaluate(rows7, 7);
  std::printf("unmodelled smooth term: tip_alt_stress %.4f\n", s7.tip_alt_stress);
  EXPECT_LT(s7.tip_alt_stress, 0.01);
}

/// The half model to 10 t_c with the scene's overrides, sampled every step (as a run does).
struct CrackRun {
  std::vector<double> tc, k, k_j, alt_stress, alt_opening, alt_stress_kj;
  double at(const std::vector<double>& f, double t) const {
    std::size_t best = 0;
    for (std::size_t i = 0; i < tc.size(); ++i)
      if (std::abs(tc[i] - t) < std::abs(tc[best] - t)) best = i;
    return f[best];
  }
};

CrackRun run_crack(const std::vector<std::string>& overrides) {
  const auto scene = tsph::load_scene(scene_path("crack_half_10tc"), overrides);
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  tsph::Solver<2, double, Effects, Exec> solver(scene, init, dt);
  tsph::SifSampler sif(scene, init);
  Kokkos::View<int*, Exec::memory_space> idx("sif", sif.particles().size());
  {
    auto h = Kokkos::create_mirror_view(idx);
    for (std::size_t k = 0; k < h.extent(0); ++k) h(k) = sif.particles()[k];
    Kokkos::deep_copy(idx, h);
  }
  CrackRun r;
  const long steps = std::lround(scene.time.end / dt);
  for (long n = 1; n <= steps; ++n) {
    solver.step();
    const auto g = solver.gather(idx);
    const auto x = sif.evaluate(std::vector<double>(g.data(), g.data() + g.size()),
                                int(g.extent(1)), solver.time());
    r.tc.push_back(solver.time() / sif.t_c());
    r.k.push_back(x.k_normalised);
    r.k_j.push_back(x.k_j_normalised);
    r.alt_stress.push_back(x.tip_alt_stress);
    r.alt_opening.push_back(x.tip_alt_opening);
    r.alt_stress_kj.push_back(x.tip_alt_stress_kj);
  }
  return r;
}

/// Largest |a/b − 1| over t/t_c in [1.5, 3].
double max_change(const CrackRun& a, const CrackRun& b, const std::vector<double> CrackRun::*f) {
  double worst = 0;
  for (std::size_t i = 0; i < a.tc.size(); ++i)
    if (a.tc[i] >= 1.5 && a.tc[i] <= 3.0)
      worst = std::max(worst, std::abs((a.*f)[i] / (b.*f)[i] - 1));
  return worst;
}

/// Relative L2 error (%) against 2 × Freund (the half model) over t/t_c in [1.5, 3].
double freund_error(const CrackRun& a, const std::vector<double> CrackRun::*f) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.tc.size(); ++i)
    if (a.tc[i] >= 1.5 && a.tc[i] <= 3.0) {
      const double ex = 2 * tsph::freund_normalised(a.tc[i], 0.3);
      num += ((a.*f)[i] - ex) * ((a.*f)[i] - ex);
      den += ex * ex;
    }
  return 100 * std::sqrt(num / den);
}

const std::vector<std::string> FILTER = {"tip_filter.radius_spacings=3"};

TEST(TipMode, VelocityFilterTenCrackTimes) {
  // Untreated and with the tip filter (velocity, R = 3Δx, strength 1, every step).
  // Measured: alternating σ_yy at 10 t_c 0.1181 → 0.0966 (max after 1.5 t_c 0.1189 → 0.0974);
  // alternating opening velocity 0.904 → 0.642; K (stress fit) on [1.5, 3] t_c moves by at most
  // 0.92 %, K_J by 0.33 %; error vs 2 × Freund: K 1.553 → 1.642 %, K_J 0.215 → 0.158 %.
  // The tip-mode target (alternating σ_yy below 0.05 at 10 t_c with K within 1 %) is NOT met
  // by this filter: see HighOrderFilterMeetsTheTargetAtTheScenesSpacing.
  const CrackRun base = run_crack({}), filt = run_crack(FILTER);
  const double dk = max_change(filt, base, &CrackRun::k);
  const double dkj = max_change(filt, base, &CrackRun::k_j);
  std::printf(
      "tip mode, untreated / filtered: alt stress at 10 t_c %.4f / %.4f, alt opening %.3f "
      "/ %.3f; K change %.2f %%, K_J change %.2f %%; Freund error K %.3f / %.3f %%, K_J "
      "%.3f / %.3f %%\n",
      base.at(base.alt_stress, 10), filt.at(filt.alt_stress, 10), base.at(base.alt_opening, 10),
      filt.at(filt.alt_opening, 10), 100 * dk, 100 * dkj, freund_error(base, &CrackRun::k),
      freund_error(filt, &CrackRun::k), freund_error(base, &CrackRun::k_j),
      freund_error(filt, &CrackRun::k_j));
  EXPECT_GT(base.at(base.alt_stress, 10), 0.08) << "the untreated mode (0.118) is not measured";
  EXPECT_LT(dk, 0.01);
  EXPECT_LT(dkj, 0.01);
  EXPECT_LT(filt.at(filt.alt_stress, 10), 0.9 * base.at(base.alt_stress, 10));
  EXPECT_LT(filt.at(filt.alt_opening, 10), 0.8 * base.at(base.alt_opening, 10));
  EXPECT_LE(freund_error(filt, &CrackRun::k_j), freund_error(base, &CrackRun::k_j));
}

const std::vector<std::string> TIP_FACES = {"tip_faces.ahead=[1.0, 0.0]"};  // tip from [sif]

TEST(TipMode, TipFacesStopTheModeGrowing) {
  // [tip_faces]: the cells behind the tip take its σ_yy, σ_xy as the faces' (zero) in step 1.
  // Measured: alternating σ_yy 0.0562 at 3 t_c, 0.0560 at 10 t_c (untreated 0.0922 → 0.1181),
  // at most 0.0579 after 3 t_c: it no longer grows. Part of that is the near-tip fit's singular
  // term, which the rule makes 22-27 % larger than K_J gives (untreated: 1.13 → 0.92 of it);
  // over K_J's singular stress (tip_alt_stress_kj) the mode is 0.0716 → 0.0686 against the
  // untreated 0.1043 → 0.1084: a third lower, and flat in both. K_J is closer to 2 × Freund
  // (0.215 → 0.114 %); the stress-fit K moves by 2.33 % on [1.5, 3] t_c (1.553 → 1.652 % from
  // Freund), more than the target's 1 % at this spacing (0.79 % at 0.025 m, 0.57 % at 0.0125 m:
  // `./tsph study tip_mode`, docs/results/stability/tip_mode.md).
  const CrackRun base = run_crack({}), faces = run_crack(TIP_FACES);
  double late_max = 0;
  for (std::size_t i = 0; i < faces.tc.size(); ++i)
    if (faces.tc[i] >= 3) late_max = std::max(late_max, faces.alt_stress[i]);
  const double dk = max_change(faces, base, &CrackRun::k);
  std::printf(
      "tip faces: alt stress at 3 / 10 t_c %.4f / %.4f (max after 3 t_c %.4f; untreated %.4f / "
      "%.4f); over K_J %.4f / %.4f (untreated %.4f / %.4f); K change %.2f %%; Freund error K "
      "%.3f %%, K_J %.3f %% (untreated %.3f %%)\n",
      faces.at(faces.alt_stress, 3), faces.at(faces.alt_stress, 10), late_max,
      base.at(base.alt_stress, 3), base.at(base.alt_stress, 10),
      faces.at(faces.alt_stress_kj, 3), faces.at(faces.alt_stress_kj, 10),
      base.at(base.alt_stress_kj, 3), base.at(base.alt_stress_kj, 10), 100 * dk,
      freund_error(faces, &CrackRun::k), freund_error(faces, &CrackRun::k_j),
      freund_error(base, &CrackRun::k_j));
  EXPECT_LT(faces.at(faces.alt_stress, 10), 0.6 * base.at(base.alt_stress, 10));
  EXPECT_LT(late_max, 1.05 * faces.at(faces.alt_stress, 3)) << "the mode grows after 3 t_c";
  EXPECT_LT(faces.at(faces.alt_stress_kj, 10), 0.75 * base.at(base.alt_stress_kj, 10));
  EXPECT_LT(freund_error(faces, &CrackRun::k_j), 0.6 * freund_error(base, &CrackRun::k_j));
  EXPECT_LT(dk, 0.03);
}

// [tip_faces] with the tip filter on both fields, the stress filtered by its change over each
// step (stress_increment): what the filter takes from the stress is taken once, where filtering
// the stress itself every step flattens the singular profile (K 35 % off, "velocity + stress"
// in docs/results/stability/tip_mode.md).
const std::vector<std::string> FACES_INCREMENT = {
    "tip_faces.ahead=[1.0, 0.0]", "tip_filter.radius_spacings=3", "tip_filter.fields=\"both\"",
    "tip_filter.stress_increment=true"};

TEST(TipMode, StressIncrementFilterHoldsTheModeBelowFivePercent) {
  // Measured: alternating σ_yy 0.0289 / 0.0409 at 3 / 10 t_c, over K_J 0.0269 / 0.0377 (both
  // below the target's 0.05; untreated 0.1181 and 0.1084 at 10 t_c); K_J 0.068 % from 2 × Freund
  // (untreated 0.215 %). The cost: the stress-fit K moves by 3.25 % on [1.5, 3] t_c (the target
  // allows 1 %; it halves with the spacing, docs/results/stability/tip_mode.md), 2.98 % from
  // Freund.
  const CrackRun base = run_crack({}), inc = run_crack(FACES_INCREMENT);
  const double dk = max_change(inc, base, &CrackRun::k);
  std::printf(
      "tip faces + stress-increment filter: alt stress at 3 / 10 t_c %.4f / %.4f, over K_J %.4f "
      "/ %.4f; K change %.2f %%; Freund error K %.3f %%, K_J %.3f %% (untreated %.3f %%)\n",
      inc.at(inc.alt_stress, 3), inc.at(inc.alt_stress, 10), inc.at(inc.alt_stress_kj, 3),
      inc.at(inc.alt_stress_kj, 10), 100 * dk, freund_error(inc, &CrackRun::k),
      freund_error(inc, &CrackRun::k_j), freund_error(base, &CrackRun::k_j));
  EXPECT_LT(inc.at(inc.alt_stress, 10), 0.05);
  EXPECT_LT(inc.at(inc.alt_stress_kj, 10), 0.05);
  EXPECT_LT(freund_error(inc, &CrackRun::k_j), 0.5 * freund_error(base, &CrackRun::k_j));
  EXPECT_LT(dk, 0.05) << "the singular profile is being filtered, not only its change";
}

// Issue 6's target, met under refinement: [tip_faces] + the stress-increment filter at an eighth
// of the scene's spacing, 0.00625 m (1601 × 321 particles; ctest unit_tip_mode_fine, label
// "long", about 6 min on 2 cores). ΔK on [1.5, 3] t_c falls about as Δx (3.25 / 2.35 / 1.04 %
// at 0.05 / 0.025 / 0.0125 m) while the mode stays below 0.05. Measured at 0.00625 m: alternating
// σ_yy 0.0430 / 0.0301 at 3 / 10 t_c, over K_J 0.0403 / 0.0359; K change 0.41 %, K_J 0.11 %;
// error vs 2 × Freund K 1.065 %, K_J 0.012 %.
TEST(TipMode, TargetMetAtAnEighthOfTheSpacing) {
  const std::string count = "particles.count=[1601, 321]";
  const CrackRun base = run_crack({count});
  std::vector<std::string> sets = FACES_INCREMENT;
  sets.push_back(count);
  const CrackRun inc = run_crack(sets);
  const double dk = max_change(inc, base, &CrackRun::k);
  std::printf("0.00625 m, tip faces + stress-increment filter: alt stress at 3 / 10 t_c %.4f / %.4f, "
              "over K_J %.4f / %.4f (untreated %.4f / %.4f at 10 t_c); K change %.2f %%, K_J "
              "change %.2f %%; Freund error K %.3f %%, K_J %.3f %%\n",
              inc.at(inc.alt_stress, 3), inc.at(inc.alt_stress, 10), inc.at(inc.alt_stress_kj, 3),
              inc.at(inc.alt_stress_kj, 10), base.at(base.alt_stress, 10),
              base.at(base.alt_stress_kj, 10), 100 * dk,
              100 * max_change(inc, base, &CrackRun::k_j), freund_error(inc, &CrackRun::k),
              freund_error(inc, &CrackRun::k_j));
  EXPECT_GT(base.at(base.alt_stress_kj, 10), 0.08) << "the untreated mode is not measured";
  EXPECT_LT(inc.at(inc.alt_stress, 10), 0.05);
  EXPECT_LT(inc.at(inc.alt_stress_kj, 10), 0.05);
  EXPECT_LT(dk, 0.01);
}

TEST(TipMode, TipFacesKeysAreChecked) {
  const std::string half = scene_path("crack_half_10tc");
  EXPECT_FALSE(tsph::load_scene(half).tip_faces.enabled) << "off unless the scene asks";
  const auto s = tsph::load_scene(half, TIP_FACES);
  ASSERT_TRUE(s.tip_faces.enabled);
  ASSERT_EQ(s.tip_faces.tips.size(), 1u);  // from [sif]
  EXPECT_DOUBLE_EQ(s.tip_faces.tips[0][0], 5.0);
  EXPECT_DOUBLE_EQ(s.tip_faces.ahead[0][0], 1.0);
  const std::string model_f = scene_path("crack_model_f_10tc");
  const auto f = tsph::load_scene(model_f, {"tip_faces={}"});  // tips from the [[crack]] tables
  ASSERT_EQ(f.tip_faces.tips.size(), 1u);
  EXPECT_DOUBLE_EQ(f.tip_faces.tips[0][0], 5.0);
  EXPECT_DOUBLE_EQ(f.tip_faces.ahead[0][0], 1.0);  // mouth (0, 0) → tip (5, 0)
  EXPECT_EQ(f.tip_faces.ahead[0][1], 0.0);
  try {
    tsph::load_scene(model_f, {"tip_faces.ahead=[1.0, 0.0]"});
    ADD_FAILURE() << "ahead beside [[crack]] tables was accepted";
  } catch (const tsph::SceneError& e) {
    EXPECT_EQ(e.key, "tip_faces.ahead") << e.what();
  }
  for (const auto& [bad, key] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"tip_faces.ahead=[1.0, 1.0]"}, "tip_faces.ahead"},
           {{"tip_faces.ahead=[0.5, 0.0]"}, "tip_faces.ahead"},
           {{"tip_faces.colour=1"}, "tip_faces.colour"},
           {{"tip_faces.ahead=[1.0, 0.0]", "kernel.fi=\"paper\""}, "tip_faces.tip_m"},
           {{"tip_faces.ahead=[1.0, 0.0]", "kernel.correction=false"}, "tip_faces.tip_m"}}) {
    try {
      tsph::load_scene(half, bad);
      ADD_FAILURE() << bad.front() << " was accepted";
    } catch (const tsph::SceneError& e) {
      EXPECT_EQ(e.key, key) << bad.front() << ": " << e.what();
    }
  }
}

// The order-2 filter above at the scene's 0.05 m: the mode 0.0409 (met) but K moved 3.25 %. The
// 1-2-1 filter changes a smooth field by O(Δx²) and the singular profile near the tip is far
// from flat; the filter of order 16 (tip_filter.order: f − α(−D)^8 f) still removes the
// period-2Δx component exactly and changes a smooth field by O(Δx^16), so a wider one (R = 8Δx)
// can hold the mode down while moving K less.
std::vector<std::string> high_order(const std::string& count = "") {
  std::vector<std::string> sets = {"tip_faces.ahead=[1.0, 0.0]", "tip_filter.radius_spacings=8",
                                   "tip_filter.fields=\"both\"", "tip_filter.stress_increment=true",
                                   "tip_filter.order=16"};
  if (!count.empty()) sets.push_back(count);
  return sets;
}

void expect_target_met(const std::string& label, const CrackRun& base, const CrackRun& run) {
  const double dk = max_change(run, base, &CrackRun::k), dkj = max_change(run, base, &CrackRun::k_j);
  std::printf("%s: alt stress at 3 / 10 t_c %.4f / %.4f, over K_J %.4f / %.4f (untreated %.4f / "
              "%.4f at 10 t_c); K change %.2f %%, K_J change %.2f %%; Freund error K %.3f %%, "
              "K_J %.3f %% (untreated %.3f %%, %.3f %%)\n",
              label.c_str(), run.at(run.alt_stress, 3), run.at(run.alt_stress, 10),
              run.at(run.alt_stress_kj, 3), run.at(run.alt_stress_kj, 10),
              base.at(base.alt_stress, 10), base.at(base.alt_stress_kj, 10), 100 * dk, 100 * dkj,
              freund_error(run, &CrackRun::k), freund_error(run, &CrackRun::k_j),
              freund_error(base, &CrackRun::k), freund_error(base, &CrackRun::k_j));
  EXPECT_GT(base.at(base.alt_stress_kj, 10), 0.08) << label << ": the untreated mode is not measured";
  EXPECT_LT(run.at(run.alt_stress, 10), 0.05) << label;
  EXPECT_LT(run.at(run.alt_stress_kj, 10), 0.05) << label;
  EXPECT_LT(dk, 0.01) << label;
  EXPECT_LT(dkj, 0.01) << label;
}

// Issue 6's target at the scene's spacing. Measured: alternating σ_yy 0.0151 / 0.0302 at 3 / 10
// t_c, over K_J 0.0350 at 10 t_c (untreated 0.1181, 0.1084); K change 0.45 %, K_J 0.23 %. The
// filter's radius (0.4 m) reaches into the stress fit's window (from 0.2 m): K/K_untreated runs
// from +0.39 % to −0.45 % over [1.5, 3] t_c, a rise from the tip's treatment and a fall from
// the window's own filtering (docs/results/stability/tip_mode.md, "Filters of higher order").
TEST(TipMode, HighOrderFilterMeetsTheTargetAtTheScenesSpacing) {
  const CrackRun base = run_crack({}), run = run_crack(high_order());
  expect_target_met("0.05 m, tip faces + order-16 stress-increment filter R = 8 dx", base, run);
  const CrackRun second = run_crack(FACES_INCREMENT);  // order 2, R = 3Δx
  EXPECT_LT(max_change(run, base, &CrackRun::k), 0.25 * max_change(second, base, &CrackRun::k))
      << "the order-16 filter moves K as much as the 1-2-1 filter";
}

// Under refinement (the radius in spacings; the fit window in metres, so the filter stays out of
// it from 0.025 m on). Measured at 0.025 m: 0.0335 and 0.0388 at 10 t_c, K change 0.91 %.
TEST(TipMode, HighOrderFilterMeetsTheTargetAtHalfTheSpacing) {
  const std::string count = "particles.count=[401, 81]";
  expect_target_met("0.025 m, order 16, R = 8 dx", run_crack({count}), run_crack(high_order(count)));
}

// At a quarter of the spacing (label "long", with unit_tip_mode_fine). Measured at 0.0125 m:
// 0.0317 and 0.0391, K change 0.41 %.
TEST(TipMode, HighOrderFilterMeetsTheTargetAtAQuarterOfTheSpacing) {
  const std::string count = "particles.count=[801, 161]";
  expect_target_met("0.0125 m, order 16, R = 8 dx", run_crack({count}), run_crack(high_order(count)));
}

void expect_same_bits_on_every_backend(const std::vector<std::string>& sets) {
  // Gather, not scatter: Serial and OpenMP (any thread count) agree bit for bit.
  const auto scene = tsph::load_scene(scene_path("crack_half_10tc"), sets);
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  auto fields = [](const auto& solver) {
    auto h = solver.real().to_host();
    std::vector<double> out;
    for (int d = 0; d < 2; ++d)
      for (std::size_t i = 0; i < h.size(); ++i) out.push_back(h.velocity(d)(i));
    for (int c = 0; c < 3; ++c)
      for (std::size_t i = 0; i < h.size(); ++i) out.push_back(h.stress(c)(i));
    return out;
  };
  tsph::Solver<2, double, Effects, Kokkos::Serial> serial(scene, init, dt);
  for (int n = 0; n < 60; ++n) serial.step();
  const auto ser = fields(serial);
  // The filter changed something: compare with an unfiltered Serial run.
  const auto plain_scene = tsph::load_scene(scene_path("crack_half_10tc"));
  tsph::Solver<2, double, Effects, Kokkos::Serial> plain(plain_scene, init, dt);
  for (int n = 0; n < 60; ++n) plain.step();
  EXPECT_NE(0, std::memcmp(fields(plain).data(), ser.data(), ser.size() * sizeof(double)));
#ifdef KOKKOS_ENABLE_OPENMP
  tsph::Solver<2, double, Effects, Kokkos::OpenMP> omp(scene, init, dt);
  for (int n = 0; n < 60; ++n) omp.step();
  const auto par = fields(omp);
  ASSERT_EQ(par.size(), ser.size());
  EXPECT_EQ(0, std::memcmp(par.data(), ser.data(), ser.size() * sizeof(double)))
      << "OpenMP (" << Kokkos::OpenMP::concurrency() << " threads) differs from Serial";
#endif
}

TEST(TipMode, FilteredRunIsTheSameBitsOnEveryBackend) {
  expect_same_bits_on_every_backend(
      {"tip_filter.radius_spacings=3", "tip_filter.fields=\"both\""});
}

TEST(TipMode, StressIncrementFilterIsTheSameBitsOnEveryBackend) {
  expect_same_bits_on_every_backend(
      {"tip_filter.radius_spacings=3", "tip_filter.fields=\"both\"",
       "tip_filter.stress_increment=true"});
}

TEST(TipMode, HighOrderFilterIsTheSameBitsOnEveryBackend) { expect_same_bits_on_every_backend(high_order()); }

TEST(TipMode, HighOrderFilterFiltersTheStressOnlyByItsChange) {
  // On the stress itself the order-16 filter amplifies an edge mode (unit_step_matrix
  // StepMatrix.HighOrderTipFilterAddsNoGrowingModeOnTheIncrement): refused.
  EXPECT_EQ(tsph::load_scene(scene_path("crack_half_10tc"), high_order()).tip_filter.order, 16);
  try {
    tsph::load_scene(scene_path("crack_half_10tc"),
                     {"tip_filter.fields=\"both\"", "tip_filter.order=4"});
    ADD_FAILURE() << "order 4 on the stress itself was accepted";
  } catch (const tsph::SceneError& e) {
    EXPECT_EQ(e.key, "tip_filter.order") << e.what();
  }
}

TEST(TipMode, HighOrderFilterNeedsFixedParticles) {
  const auto scene = tsph::load_scene(scene_path("crack_half_10tc"), high_order());
  EXPECT_EQ(scene.tip_filter.order, 16);
  const auto init = tsph::build_initial_state(scene);
  const double dt = tsph::scene_dt(scene, init);
  try {
    tsph::Solver<2, double, tsph::EffectSet<tsph::effect::moving_particles>, Exec> moving(scene,
                                                                                          init, dt);
    ADD_FAILURE() << "order 16 with moving particles was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tip_filter.order = 16"), std::string::npos) << e.what();
  }
}

TEST(TipMode, SceneKeysAreChecked) {
  const std::string path = scene_path("crack_half_10tc");
  const auto s = tsph::load_scene(path, {"tip_filter.every=2"});
  ASSERT_TRUE(s.tip_filter.enabled);
  EXPECT_EQ(s.tip_filter.every, 2);
  EXPECT_DOUBLE_EQ(s.tip_filter.radius_spacings, 3);
  ASSERT_EQ(s.tip_filter.tips.size(), 1u);  // from [sif] (the half model has no [[crack]])
  EXPECT_DOUBLE_EQ(s.tip_filter.tips[0][0], 5.0);
  EXPECT_TRUE(s.tip_filter.velocity);
  EXPECT_FALSE(s.tip_filter.stress);
  EXPECT_FALSE(tsph::load_scene(path).tip_filter.enabled) << "off unless the scene asks";
  for (const auto& [bad, key] : std::vector<std::pair<std::string, std::string>>{
           {"tip_filter.radius_spacings=0", "tip_filter.radius_spacings"},
           {"tip_filter.every=0", "tip_filter.every"},
           {"tip_filter.strength=1.5", "tip_filter.strength"},
           {"tip_filter.order=3", "tip_filter.order"},
           {"tip_filter.order=0", "tip_filter.order"},
           {"tip_filter.order=18", "tip_filter.order"},
           {"tip_filter.order=2.5", "tip_filter.order"},
           {"tip_filter.fields=\"pressure\"", "tip_filter.fields"},
           {"tip_filter.colour=1", "tip_filter.colour"}}) {
    try {
      tsph::load_scene(path, {bad});
      ADD_FAILURE() << bad << " was accepted";
    } catch (const tsph::SceneError& e) {
      EXPECT_EQ(e.key, key) << bad << ": " << e.what();
    }
  }
  EXPECT_FALSE(s.tip_filter.stress_increment);
  EXPECT_TRUE(
      tsph::load_scene(path, {"tip_filter.fields=\"stress\"", "tip_filter.stress_increment=true"})
          .tip_filter.stress_increment);
  // The stress's change needs the stress filtered, and every step's change.
  for (const auto& bad : std::vector<std::vector<std::string>>{
           {"tip_filter.stress_increment=true"},
           {"tip_filter.fields=\"both\"", "tip_filter.stress_increment=true", "tip_filter.every=2"},
           {"tip_filter.fields=\"both\"", "tip_filter.stress_increment=1"}}) {
    try {
      tsph::load_scene(path, bad);
      ADD_FAILURE() << bad.back() << " was accepted";
    } catch (const tsph::SceneError& e) {
      EXPECT_EQ(e.key, "tip_filter.stress_increment") << bad.back() << ": " << e.what();
    }
  }
}

}  // namespace
