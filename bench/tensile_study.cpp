// Driver of the stability suite's tensile-instability and spinning-disk studies
// (bench/studies/tensile.py, docs/results/stability/tensile.md):
//
//   tsph_tensile_study tensile SOURCE_DIR OUT.csv [--scale K]
//     cases/stability/tensile_{bar,plate}.toml, tension and compression (σ0 → −σ0), each with the
//     two-set engine (tsph::Solver), the collocated TSPH and the classic SPH baselines
//     (bench/study/baselines.hpp), the same initial state plus the same random velocity
//     (1 % of |σ0|/(ρc), seed 11); rows: case, sign, scheme, t, min_distance (/Δx),
//     stress_noise (rms |σ − σ0|/|σ0|), kinetic (J), kinetic_ratio (/ initial). --scale K runs
//     K times the scene's end time.
//   tsph_tensile_study disk SOURCE_DIR OUT.csv [--every N] [--set key=value ...]
//                      [--zero-edge | --radial-edge [--constrained] | --no-free-edge]
//                      [--no-jaumann]
//     cases/stability/spinning_disk.toml with the two-set engine, as the scene is written (its
//     traction-free "outward" edge), or with the scene's boundary groups replaced: --zero-edge
//     σ = 0 on the outer ring by boundary groups (baseline::add_zero_stress_edge); --radial-edge
//     the outer ring made traction-free by baseline::RadialFreeEdge after every step
//     (--constrained: with the §5.4 σ_tt correction); --no-free-edge: no group at all;
//     --no-jaumann: moving particles without the Jaumann rate (whatever the scene's effects). Rows
//     of DiskSample plus the relative drifts of angular momentum and total energy; a second file
//     OUT_profile.csv with the time-mean polar stresses against the steady solution, over the
//     samples from 5 % of the run on while max |σ| ≤ 2.5 σ_ref has held (the stable part of a run
//     that goes unstable). Exit status 3 when the run fails (blow-up, degenerate cell); the files
//     are still written.
#include <Kokkos_Core.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "study/baselines.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/solver.hpp"

namespace {

using namespace tsph;
using namespace tsph::baseline;

template <int Dim>
void tensile_case(const std::string& src, const std::string& name, double scale,
                  std::ofstream& out) {
  const std::string file = src + "/cases/stability/tensile_" + name + ".toml";
  for (int sign : {+1, -1}) {
    std::vector<std::string> ov;
    const Scene base = load_scene(file);
    const double s0 = base.initial[int(Component::StressXX)].value;
    ov.push_back("initial.stress_xx=" + std::to_string(sign * s0));
    if (Dim == 2) ov.push_back("initial.stress_yy=" + std::to_string(sign * s0));
    const Scene scene = load_scene(file, ov);
    InitialState init = build_initial_state(scene);
    const double rho_c = scene.material.density * scene.material.wave_speed();
    perturb_velocity(init, 0.01 * std::abs(s0) / rho_c, 11);
    const double dt = scene_dt(scene, init);
    const long steps = long(std::lround(scale * scene.time.end / dt));
    std::array<double, voigt_size(Dim)> sigma0{};
    sigma0[0] = sign * s0;
    if constexpr (Dim == 2) sigma0[1] = sign * s0;
    for (Scheme sc : {Scheme::TwoSet, Scheme::Collocated, Scheme::Classic}) {
      const TensileRun run = run_tensile<Dim>(scene, init, sc, dt, steps, 1, sigma0);
      const double k0 = run.samples.front().kinetic;
      double min_d = 1e300, max_noise = 0, max_k = 0;
      for (const auto& s : run.samples) {
        out << name << ',' << (sign > 0 ? "tension" : "compression") << ',' << scheme_name(sc)
            << ',' << s.t << ',' << s.min_distance << ',' << s.stress_noise << ',' << s.kinetic
            << ',' << s.kinetic / k0 << '\n';
        min_d = std::min(min_d, s.min_distance);
        max_noise = std::max(max_noise, s.stress_noise);
        max_k = std::max(max_k, s.kinetic / k0);
      }
      std::printf(
          "%-6s %-11s %-10s steps %4ld/%4ld  min distance %.4f  max noise %.4g  max KE/KE0 "
          "%.4g  final noise %.4g  %s\n",
          name.c_str(), sign > 0 ? "tension" : "compression", scheme_name(sc), run.steps, steps,
          min_d, max_noise, max_k, run.samples.back().stress_noise,
          run.failed ? ("FAILED: " + run.message).c_str() : "");
    }
  }
}

/// Radius of the particle with the largest stress norm.
double worst_radius(const HostState<2>& h, double cx, double cy) {
  double best = -1, r = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double n = std::hypot(std::hypot(h.s[0][i], h.s[1][i]), h.s[2][i]);
    if (n > best) {
      best = n;
      r = std::hypot(h.x[0][i] - cx, h.x[1][i] - cy);
    }
  }
  return r;
}

// GCC 12 reports a -Wfree-nonheap-object false positive on a std::vector<double> destroyed at the
// end of this function once it is a template (the vectors are plain heap vectors).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wfree-nonheap-object"
template <bool Jaumann>
int disk(const std::string& src, const std::string& path, int every,
         const std::vector<std::string>& ov, bool free_edge, bool constrained, bool zero_edge,
         bool no_edge) {
  Scene scene = load_scene(src + "/cases/stability/spinning_disk.toml", ov);
  if (zero_edge || free_edge || no_edge) scene.boundaries.clear();
  scene.allow_open_edges = zero_edge || free_edge || no_edge;  // the variants' own edges, below
  InitialState init = build_initial_state(scene);
  if (zero_edge) {
    add_zero_stress_edge(scene, init, disk_edge(scene, init));
    scene.allow_open_edges = false;  // σ = 0 at every rim particle holds the edge
    init = build_initial_state(scene);
    free_edge = false;
  }
  const double dt = scene_dt(scene, init);
  const long steps = long(std::lround(scene.time.end / dt));
  const double R = 0.5 * scene.particles.size[0];
  const double cx = scene.particles.origin[0] + R, cy = scene.particles.origin[1] + R;
  const double omega = scene.initial[int(Component::VelocityY)].vector[0];
  const CentrifugalDisk exact{R, omega, scene.material.density, scene.material.poisson_ratio,
                              scene.material.model == MaterialModel::PlaneStrain};
  Solver<2, double,
         EffectSet<tsph::effect::moving_particles | (Jaumann ? tsph::effect::jaumann : 0u)>,
         Kokkos::DefaultExecutionSpace>
      solver(scene, init, dt);
  const std::vector<int> edge_particles = disk_edge(scene, init);
  RadialFreeEdge<Kokkos::DefaultExecutionSpace> edge(edge_particles, cx, cy);
  if (constrained) {
    const double nu = scene.material.poisson_ratio;
    edge.nu_bar = scene.material.model == MaterialModel::PlaneStrain ? nu / (1 - nu) : nu;
  }
  std::ofstream out(path);
  out.precision(10);
  out << "t,revolutions,angle,angular_momentum_drift,energy_drift,kinetic,strain,max_rr,max_tt,"
         "centre_rr,disorder,min_distance,worst_r,expansion,residual,inertia_drift,centre_drift,shape_disorder,non_affine\n";
  const auto neighbours = mesh_neighbours(init.mesh, init.size());
  std::vector<double> mean_rr(init.size(), 0), mean_tt(init.size(), 0), mean_r(init.size(), 0);
  int n_mean = 0;
  double l0 = 0, e0 = 0, worst_l = 0, worst_e = 0, worst_rr = 0, worst_dis = 0, first_dis = 0;
  double quarter_dis = 0, last_dis = 0, sum_centre = 0, last_dl = 0, i0 = 0;
  double quarter_res = 0, last_res = 0, last_exp = 0, last_cm = 0, quarter_sh = 0, last_sh = 0;
  double quarter_na = 0, last_na = 0, worst_na = 0;
  long n_centre = 0;
  std::string failure;
  long done = 0;
  for (long n = 0; n <= steps && failure.empty(); ++n) {
    done = n;
    if (n % every == 0 || n == steps) {
      const auto h = host_state_of_set(solver.real());
      const auto [k, e] = solver.energy();
      const DiskSample d =
          disk_sample(h, solver.time(), init.x, init.y, exact, cx, cy, scene.spacing(), k, e);
      if (n == 0) {
        i0 = d.inertia;
        l0 = d.angular_momentum;
        e0 = k + e;
        first_dis = d.disorder;
      }
      const double dl = (d.angular_momentum - l0) / l0, de = (k + e - e0) / e0;
      worst_l = std::max(worst_l, std::abs(dl));
      worst_e = std::max(worst_e, std::abs(de));
      worst_rr = std::max(worst_rr, std::max(d.max_rr, d.max_tt));
      worst_dis = std::max(worst_dis, d.disorder);
      if (4 * n <= steps) quarter_dis = d.disorder;
      last_dis = d.disorder;
      if (4 * n <= steps) quarter_res = d.residual;
      last_res = d.residual;
      last_exp = d.expansion;
      last_cm = d.centre_drift;
      if (4 * n <= steps) quarter_sh = d.shape_disorder;
      last_sh = d.shape_disorder;
      const double na = non_affine_disorder(h, init.x, init.y, neighbours, scene.spacing());
      if (4 * n <= steps) quarter_na = na;
      last_na = na;
      worst_na = std::max(worst_na, na);
      last_dl = dl;
      if (n > 0) {
        sum_centre += d.centre_rr;
        ++n_centre;
      }
      out << d.t << ',' << d.t * omega / (2 * M_PI) << ',' << d.angle << ',' << dl << ',' << de
          << ',' << k << ',' << e << ',' << d.max_rr << ',' << d.max_tt << ',' << d.centre_rr << ','
          << d.disorder << ',' << d.min_distance << ',' << worst_radius(h, cx, cy) << ','
          << d.expansion << ',' << d.residual << ',' << d.inertia / i0 - 1 << ','
          << d.centre_drift << ',' << d.shape_disorder << ',' << na << '\n';
      if (20 * n >= steps && worst_rr <= 2.5) {
        for (std::size_t i = 0; i < h.size(); ++i) {
          double r, srr, stt;
          polar_stress(h, i, cx, cy, r, srr, stt);
          mean_rr[i] += srr;
          mean_tt[i] += stt;
          mean_r[i] += r;
        }
        ++n_mean;
      }
    }
    if (n < steps) {
      try {
        solver.step();
        if (free_edge) edge.apply(solver.real());
      } catch (const std::exception& e) {
        failure = e.what();
      }
    }
  }
  std::ofstream prof(path.substr(0, path.size() - 4) + "_profile.csv");
  prof << "r,sigma_rr_mean,sigma_tt_mean,sigma_rr_exact,sigma_tt_exact\n";
  double e2 = 0, x2 = 0;
  for (std::size_t i = 0; i < init.size() && n_mean > 0; ++i) {
    const double r = mean_r[i] / n_mean, rr = mean_rr[i] / n_mean, tt = mean_tt[i] / n_mean;
    prof << r << ',' << rr << ',' << tt << ',' << exact.sigma_rr(r) << ',' << exact.sigma_tt(r)
         << '\n';
    e2 += std::pow(rr - exact.sigma_rr(r), 2) + std::pow(tt - exact.sigma_tt(r), 2);
    x2 += std::pow(exact.sigma_rr(r), 2) + std::pow(exact.sigma_tt(r), 2);
  }
  std::printf(
      "disk: %zu particles, %ld of %ld steps (%.4f revolutions), dt %.4g s, "
      "retriangulations %d%s%s\n",
      init.size(), done, steps, done * dt * omega / (2 * M_PI), dt, solver.retriangulations(),
      failure.empty() ? "" : ", FAILED: ", failure.c_str());
  std::printf(
      "disk: max |ΔL/L0| %.3e (final %+.3e)  max |ΔE/E0| %.3e  max |σ|/σ_ref %.3f  mean centre "
      "σ_rr/σ_ref %.3f  disorder first %.3e quarter %.3e last %.3e max %.3e  mean-stress L2 "
      "error (stable part) %.3f %%\n"
      "disk: expansion at the end %.3e (of the radius)  residual disorder quarter %.3e last %.3e"
      "  centre-of-mass drift at the end %.3e Δx  shape disorder quarter %.3e last %.3e\n"
      "disk: non-affine disorder (D²_min) quarter %.3e last %.3e max %.3e Δx\n",
      worst_l, last_dl, worst_e, worst_rr, n_centre > 0 ? sum_centre / n_centre : NAN, first_dis,
      quarter_dis, last_dis, worst_dis, n_mean > 0 ? 100 * std::sqrt(e2 / x2) : NAN, last_exp,
      quarter_res, last_res, last_cm, quarter_sh, last_sh, quarter_na, last_na, worst_na);
  return failure.empty() ? 0 : 3;
}
#pragma GCC diagnostic pop

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  if (argc < 4) {
    std::cerr << "usage: tsph_tensile_study tensile|disk SOURCE_DIR OUT.csv [options]\n";
    return 2;
  }
  const std::string mode = argv[1], src = argv[2], path = argv[3];
  double scale = 1;
  int every = 50;
  std::vector<std::string> ov;
  bool free_edge = false, constrained = false, zero_edge = false, no_edge = false, jaumann = true;
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-jaumann") {
      jaumann = false;
      continue;
    }
    if (a == "--zero-edge" || a == "--radial-edge" || a == "--no-free-edge" ||
        a == "--constrained") {
      zero_edge = zero_edge || a == "--zero-edge";
      free_edge = free_edge || a == "--radial-edge";
      no_edge = no_edge || a == "--no-free-edge";
      constrained = constrained || a == "--constrained";
      continue;
    }
    if (i + 1 >= argc) break;
    ++i;
    if (a == "--scale")
      scale = std::atof(argv[i]);
    else if (a == "--every")
      every = std::atoi(argv[i]);
    else if (a == "--set")
      ov.push_back(argv[i]);
  }
  try {
    if (mode == "disk")
      return (jaumann ? disk<true> : disk<false>)(src, path, every, ov, free_edge, constrained,
                                                   zero_edge, no_edge);
    std::ofstream out(path);
    out.precision(10);
    out << "case,sign,scheme,t,min_distance,stress_noise,kinetic,kinetic_ratio\n";
    tensile_case<1>(src, "bar", scale, out);
    tensile_case<2>(src, "plate", scale, out);
  } catch (const std::exception& e) {
    std::cerr << "tsph_tensile_study: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
