#pragma once
// The templated body of run_scene, instantiated in run_1d.cpp and run_2d.cpp.
#include <Kokkos_Core.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>

#include "tsph/analytic.hpp"
#include "tsph/backend.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/output.hpp"
#include "tsph/run.hpp"
#include "tsph/solver.hpp"

namespace tsph::detail {

/// Probe samples: per probe, velocity (Dim), stress (Voigt), displacement (Dim).
template <class Solver>
std::vector<double> sample_probes(const Solver& s, const std::vector<int>& index) {
  constexpr int Dim = Solver::Set::dim, NS = Solver::NS;
  auto h = s.real().to_host();  // small runs only call this often; fine for probes
  std::vector<Kokkos::View<typename Solver::Set::scalar_type*, Kokkos::HostSpace>> u(Dim);
  std::vector<double> out;
  auto disp = s.displacement();
  for (int i : index) {
    for (int d = 0; d < Dim; ++d) out.push_back(double(h.velocity(d)(i)));
    for (int c = 0; c < NS; ++c) out.push_back(double(h.stress(c)(i)));
    for (int d = 0; d < Dim; ++d) {
      typename Solver::Set::scalar_type val;
      Kokkos::deep_copy(val, Kokkos::subview(disp[d], i));
      out.push_back(double(val));
    }
  }
  return out;
}

template <int Dim, class Scalar, class Effects>
RunSummary run_typed(const Scene& scene, const RunOptions& opt) {
  using Exec = DefaultExecSpace;
  using S = Solver<Dim, Scalar, Effects, Exec>;
  constexpr int NS = S::NS;
  const char* axis[2] = {"x", "y"};
  const char* voigt_names[3] = {"xx", "yy", "xy"};

  RunSummary sum;
  sum.scene = scene.file;
  sum.backend = std::string("Kokkos::") + Exec::name();
  sum.threads = Exec::concurrency();
  const auto t_start = std::chrono::steady_clock::now();

  const InitialState init = build_initial_state(scene);
  const double dt = scene_dt(scene);
  const double ratio = scene.time.end / dt;
  const long steps = std::abs(ratio - std::round(ratio)) < 1e-9 * ratio ? long(std::round(ratio))
                                                                        : long(std::ceil(ratio));
  sum.dt_s = dt;
  if (init.mesh.dropped)
    std::cerr << "tsph: " << init.mesh.dropped << " virtual cells dropped by the scene's rules\n";

  // Probes: nearest real particle to each requested point.
  std::vector<int> probe_index;
  std::vector<std::string> columns{"t"};
  for (const auto& p : scene.probes) {
    int best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < init.size(); ++i) {
      const double dx = init.x[i] - p.at[0], dy = init.y[i] - (Dim == 2 ? p.at[1] : 0.0);
      if (dx * dx + dy * dy < bd) {
        bd = dx * dx + dy * dy;
        best = int(i);
      }
    }
    probe_index.push_back(best);
    for (int d = 0; d < Dim; ++d) columns.push_back(p.name + ".velocity_" + axis[d]);
    for (int c = 0; c < NS; ++c) columns.push_back(p.name + ".stress_" + voigt_names[c]);
    for (int d = 0; d < Dim; ++d) columns.push_back(p.name + ".displacement_" + axis[d]);
  }
  CsvSeries probes(columns);
  std::vector<std::vector<double>> probe_rows;  // the same samples, for the analytic errors
  CsvSeries energy({"t", "kinetic", "strain", "total"});
  PvdIndex pvd;
  const std::filesystem::path out(opt.out_dir);
  if (opt.write_files) std::filesystem::create_directories(out / "snapshots");

  S solver(scene, init, dt);
  sum.real_particles = solver.real_count();
  sum.virtual_particles = solver.virtual_count();

  auto snapshot = [&]() {
    if (!opt.write_files) return;
    auto h = solver.real().to_host();
    Snapshot snap;
    snap.dim = Dim;
    snap.n = h.size();
    snap.x.resize(snap.n);
    if (Dim == 2) snap.y.resize(snap.n);
    std::array<std::vector<double>, 3> vel, dis;
    for (int d = 0; d < Dim; ++d) {
      vel[d].resize(snap.n);
      dis[d].resize(snap.n);
    }
    std::vector<std::vector<double>> st(NS, std::vector<double>(snap.n));
    std::vector<double> vol(snap.n), group(snap.n);
    auto disp = solver.displacement();
    for (int d = 0; d < Dim; ++d) {
      auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), disp[d]);
      for (std::size_t i = 0; i < snap.n; ++i) dis[d][i] = double(hd(i));
    }
    for (std::size_t i = 0; i < snap.n; ++i) {
      snap.x[i] = double(h.position(0)(i));
      if constexpr (Dim == 2) snap.y[i] = double(h.position(1)(i));
      for (int d = 0; d < Dim; ++d) vel[d][i] = double(h.velocity(d)(i));
      for (int c = 0; c < NS; ++c) st[c][i] = double(h.stress(c)(i));
      vol[i] = double(h.volume()(i));
      group[i] = h.group()(i);
    }
    snap.vectors.emplace_back("velocity", vel);
    snap.vectors.emplace_back("displacement", dis);
    for (int c = 0; c < NS; ++c) snap.scalars.emplace_back(std::string("stress_") + voigt_names[c], st[c]);
    if (scene.material.model == MaterialModel::PlaneStrain) {
      std::vector<double> szz(snap.n);
      for (std::size_t i = 0; i < snap.n; ++i)
        szz[i] = scene.material.poisson_ratio * (st[0][i] + st[1][i]);
      snap.scalars.emplace_back("stress_zz", szz);
    }
    snap.scalars.emplace_back("volume", vol);
    snap.scalars.emplace_back("boundary_combination", group);
    char name[64];
    std::snprintf(name, sizeof name, "snapshots/real_%06ld.vtp", solver.step_count());
    write_vtp((out / name).string(), snap);
    pvd.add(solver.time(), name);
    pvd.write((out / "snapshots.pvd").string());
  };
  auto sample = [&]() {
    if (!probe_index.empty()) {
      std::vector<double> row{solver.time()};
      auto v = sample_probes(solver, probe_index);
      row.insert(row.end(), v.begin(), v.end());
      probes.add_row(row);
      probe_rows.push_back(std::move(row));
    }
  };
  auto sample_energy = [&]() {
    auto [k, e] = solver.energy();
    energy.add_row({solver.time(), k, e, k + e});
  };

  const auto& o = scene.output;
  ProgressLine progress(steps, o.progress);
  sample();
  sample_energy();
  snapshot();
  try {
    for (long n = 0; n < steps; ++n) {
      solver.step();
      const long k = solver.step_count();
      if (opt.guard_every > 0 && (k % opt.guard_every == 0 || k == steps)) solver.check_finite();
      if (o.probe_every > 0 && k % o.probe_every == 0) sample();
      if (o.energy_every > 0 && k % o.energy_every == 0) sample_energy();
      if (o.snapshot_every > 0 && k % o.snapshot_every == 0 && k != steps) snapshot();
      progress.update(k, solver.time());
    }
    progress.finish();
    snapshot();
  } catch (const RunFailure& f) {
    progress.finish();
    sum.status = "failed";
    sum.message = f.what();
  }
  Kokkos::fence();
  sum.steps = solver.step_count();
  sum.simulated_time_s = solver.time();
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  sum.particle_steps_per_s = sum.wall_s > 0 ? double(sum.real_particles) * sum.steps / sum.wall_s : 0;
  sum.extra.emplace_back("courant", scene.material.wave_speed() * dt / scene.min_spacing());
  sum.extra.emplace_back("support_radius_m", scene.kernel.support_ratio * scene.min_spacing());
  sum.extra.emplace_back("neighbour_pairs", double(solver.pair_count()));
  sum.extra.emplace_back("fpm_fallbacks", double(solver.fpm_fallbacks()));
  sum.extra.emplace_back("dropped_cells", double(init.mesh.dropped));

  // Analytic errors, at the actually simulated times (method.md §9).
  const auto& ref = scene.reference;
  if (sum.status == "ok" && ref.kind == AnalyticReference::Kind::ShockBar) {
    std::size_t p = 0;
    while (p < scene.probes.size() && scene.probes[p].name != ref.probe) ++p;
    const double L = scene.particles.size[0], x0 = scene.particles.origin[0];
    ShockBar bar{L, scene.material.wave_speed(), ref.velocity, ref.duration, scene.material.density};
    const double xp = init.x[probe_index[p]] - x0;
    const std::size_t stride = 2 * Dim + NS, col = 1 + p * stride + Dim;  // stress_xx of probe p
    std::vector<double> t, num, ex;
    for (const auto& row : probe_rows) {
      const double tr = row[0];
      t.push_back(tr);
      num.push_back(row[col]);
      ex.push_back(bar.stress(xp, tr));
    }
    sum.errors.emplace_back("stress_at_" + ref.probe, relative_l2_percent(num, ex));
    sum.errors.emplace_back("stress_at_" + ref.probe + "_masked",
                            masked_relative_l2_percent(t, num, ex, bar.jump_times(xp, solver.time()),
                                                       1.01 * dt));
  }
  if (sum.status == "ok" && ref.kind == AnalyticReference::Kind::VibratingBar) {
    const double L = scene.particles.size[0], x0 = scene.particles.origin[0];
    VibratingBar bar{L, scene.material.wave_speed(), scene.material.youngs_modulus, ref.amplitude};
    auto h = solver.real().to_host();
    auto hu = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), solver.displacement()[0]);
    std::vector<double> sn, se, un, ue;
    for (std::size_t i = 0; i < init.size(); ++i) {
      const double xr = init.x[i] - x0;
      sn.push_back(double(h.stress(0)(i)));
      se.push_back(bar.stress(xr, solver.time()));
      un.push_back(double(hu(i)));
      ue.push_back(bar.displacement(xr, solver.time()));
    }
    sum.errors.emplace_back("stress", relative_l2_percent(sn, se));
    sum.errors.emplace_back("displacement", relative_l2_percent(un, ue));
  }

  if (opt.write_files) {
    if (probes.rows()) probes.write((out / "probes.csv").string());
    energy.write((out / "energy.csv").string());
    write_summary_json((out / "summary.json").string(), sum);
  }
  return sum;
}

}  // namespace tsph::detail
