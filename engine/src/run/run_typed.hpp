#pragma once
// The templated body of run_scene, instantiated once per dimension and effect set
// (run_effects.cpp.in): the set-up, then the time loop over the solver and its observers.
#include <Kokkos_Core.hpp>

#include <chrono>
#include <iostream>
#include <memory>
#include <sstream>

#include "bar_errors.hpp"
#include "energy_budget.hpp"
#include "observer.hpp"
#include "probes.hpp"
#include "setup.hpp"
#include "sif_series.hpp"
#include "snapshots.hpp"
#include "strain_guard.hpp"
#include "tsph/backend.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/solver.hpp"

namespace tsph::detail {

/// The observers a scene asks for, in the order they sample and check.
template <class S>
std::vector<std::unique_ptr<Observer<S>>> observers_for(const RunContext& run, const S& solver) {
  std::vector<std::unique_ptr<Observer<S>>> list;
  list.push_back(std::make_unique<Probes<S>>(run));
  list.push_back(std::make_unique<EnergyBudget<S>>(run, solver));
  list.push_back(std::make_unique<StrainGuard<S>>(run));
  if constexpr (S::State::Dim == 2)
    if (run.scene.sif.enabled) list.push_back(std::make_unique<SifSeries<S>>(run));
  list.push_back(std::make_unique<Snapshots<S>>(run));
  if (run.scene.reference.kind == AnalyticReference::Kind::VibratingBar)
    list.push_back(std::make_unique<VibratingBarErrors<S>>(run));
  return list;
}

/// A checkpoint holds everything a resumed run needs to continue bit for bit: the scene as run,
/// the solver's state and every observer's.
template <class S>
Checkpoint checkpoint_of(const RunContext& run, const S& solver,
                         const std::vector<std::unique_ptr<Observer<S>>>& observers) {
  Checkpoint c;
  c.text["scene.file"] = run.scene.file;
  c.text["scene.text"] = run.options.scene_text;
  std::string ov;
  for (const auto& o : run.options.overrides) ov += o + "\n";
  c.text["scene.overrides"] = ov;
  c.text["run.precision"] = sizeof(typename S::State::Scalar) == 4 ? "float" : "double";
  solver.save(c);
  for (const auto& o : observers) o->save(c);
  c.integers["run.checkpoint_every"] = {run.options.checkpoint_every};
  std::string w;
  for (const auto& x : run.warnings) w += x + "\n";
  c.text["run.warnings"] = w;
  return c;
}

/// What a failed moving-particle run with its own advection is told to try.
inline std::string failure_advice(const Scene& scene, bool moving_geometry_failure) {
  if (!moving_geometry_failure || scene.time.field_advection) return "";
  return "; the particles move with their own velocities (time.advection = \"trapezoid\"), "
         "which can carry an odd-even mode the stress does not see (near a clamped edge, "
         "say): time.advection = \"field\" moves them with the velocity field the stress "
         "sees (docs/scenes.md)";
}

/// The run's own figures in summary.json: steps, time, lengths and counts.
template <class S>
void add_run_figures(RunSummary& sum, const RunContext& run, const S& solver) {
  sum.steps = solver.step_count();
  sum.simulated_time_s = solver.time();
  sum.extra.emplace_back("courant", run.courant);
  sum.extra.emplace_back("min_spacing_m", run.init.shortest_spacing);
  sum.extra.emplace_back("support_radius_m", run.scene.support_radius());
  sum.extra.emplace_back("neighbour_pairs", double(solver.pair_count()));
  sum.extra.emplace_back("fpm_fallbacks", double(solver.fpm_fallbacks()));
  sum.extra.emplace_back("correction_conditioning_min", solver.worst_conditioning());
  sum.extra.emplace_back("dropped_cells", double(run.init.mesh.dropped));
  sum.extra.emplace_back("retriangulations", double(solver.retriangulations()));
}

template <int Dim, class Scalar, class Effects>
RunSummary run_typed(const Scene& scene, const RunOptions& opt) {
  using Exec = DefaultExecSpace;
  using S = Solver<Dim, Scalar, Effects, Exec>;
  RunSummary sum;
  sum.scene = scene.file;
  sum.backend = std::string("Kokkos::") + Exec::name();
  sum.threads = Exec::concurrency();
  const auto t_start = std::chrono::steady_clock::now();

  refuse_if_too_large(scene);
  const InitialState init = build_initial_state(scene);
  const TimeSteps time = plan_time_steps(scene, init);
  sum.dt_s = time.dt;
  if (init.mesh.dropped)
    std::cerr << "tsph: " << init.mesh.dropped << " virtual cells dropped by the scene's rules\n";
  const RunContext run{scene,   init,       opt,          opt.out_dir,
                       time.dt, time.steps, time.courant, sum.warnings};

  // A layout that fails before the first step (a singular correction matrix, a degenerate
  // cell) is the scene's fault: a scene error, as check reports it.
  S solver = [&]() {
    try {
      return S(scene, init, time.dt);
    } catch (const GeometryFailure& f) {
      throw SceneError(scene.file, scene.line_of(f.scene_key), f.scene_key, f.what());
    }
  }();
  sum.real_particles = solver.real_count();
  sum.virtual_particles = solver.virtual_count();
  const auto observers = observers_for(run, solver);
  // Everything a run refuses is refused by now; a resume's checkpoint is checked against the
  // scene before anything is written.
  if (opt.resume) solver.restore(*opt.resume);
  if (opt.resume && solver.step_count() > time.steps)
    throw SceneError(scene.file, scene.line_of("time.end_s"), "time.end_s",
                     "ends the run at step " + std::to_string(time.steps) +
                         ", before the checkpoint's step " + std::to_string(solver.step_count()));
  const long start_step = solver.step_count();
  if (opt.validate_only) return sum;
  if (opt.before_writing) opt.before_writing();
  if (opt.write_files) std::filesystem::create_directories(run.out / "snapshots");

  // A checkpoint writes the series so far too, so a killed run leaves its outputs up to it.
  const auto write_outputs = [&]() {
    for (const auto& o : observers) o->write(run.out);
  };
  const auto checkpoint = [&]() {
    const Checkpoint c = checkpoint_of(run, solver, observers);
    write_outputs();
    write_checkpoint(checkpoint_path(run.out.string()), c);
  };
  if (opt.resume) {
    for (const auto& o : observers) o->restore(*opt.resume);
    std::istringstream ws(opt.resume->string("run.warnings"));
    for (std::string line; std::getline(ws, line);) sum.warnings.push_back(line);
    std::cerr << "tsph: resumed at step " << solver.step_count() << " (t = " << solver.time()
              << " s)\n";
  } else {
    for (const auto& o : observers) o->start(solver);
  }

  const auto& out = scene.output;
  const int guard_every = opt.guard_every > 0 ? opt.guard_every : out.guard_every;
  ProgressLine progress(time.steps, out.progress);
  const auto total_energy = [&] {
    const auto e = solver.energy();
    return e.first + e.second;
  };
  try {
    while (solver.step_count() < time.steps) {
      solver.step();
      const long k = solver.step_count();
      for (const auto& o : observers) o->advance(solver);
      if ((guard_every > 0 && k % guard_every == 0) || k == time.steps) {
        solver.check_finite();
        for (const auto& o : observers) o->check(solver);
      }
      for (const auto& o : observers) o->sample(solver);
      if (opt.write_files && opt.checkpoint_every > 0 && k % opt.checkpoint_every == 0 &&
          k != time.steps)
        checkpoint();
      progress.update(k, solver.time(), total_energy);
      if (opt.interrupt && *opt.interrupt && k < time.steps) {
        if (opt.write_files) checkpoint();
        sum.status = "interrupted";
        sum.message = "interrupted at step " + std::to_string(k) +
                      " (t = " + std::to_string(solver.time()) +
                      " s); the folder resumes from there";
        break;
      }
    }
    progress.finish(total_energy);
  } catch (const RunFailure& f) {
    progress.finish();
    sum.status = "failed";
    sum.message =
        f.what() + failure_advice(scene, Effects::moving_particles && solver.step_count() > 0 &&
                                             dynamic_cast<const GeometryFailure*>(&f));
  } catch (const SceneError& e) {
    // A boundary formula that is not finite at some step's time (tsph/formula.hpp): the run
    // ends there, its outputs so far written, and names the formula's file, line and key.
    progress.finish();
    sum.status = "failed";
    sum.message = "at step " + std::to_string(solver.step_count() + 1) + ": " + e.what();
  }
  add_run_figures(sum, run, solver);
  for (const auto& line : solver.log()) std::cerr << "tsph: " << line << "\n";
  for (const auto& o : observers) o->finish(solver, sum);
  if (opt.record)
    for (const auto& o : observers) o->record(*opt.record);
  Kokkos::fence();
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  // This process's steps over this process's time (a resumed run's earlier steps are not).
  sum.particle_steps_per_s =
      sum.wall_s > 0 ? double(sum.real_particles) * double(sum.steps - start_step) / sum.wall_s : 0;
  if (opt.write_files) {
    write_outputs();
    write_summary_json((run.out / "summary.json").string(), sum);
  }
  return sum;
}

}  // namespace tsph::detail
