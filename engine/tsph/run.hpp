#pragma once
// Running a scene end to end: initial state, the solver instantiation the scene's dimension and
// effects call for, probes, energy, snapshots, analytic errors, summary.json.
#include <csignal>
#include <functional>
#include <string>
#include <vector>

#include "tsph/checkpoint.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/output.hpp"
#include "tsph/run_record.hpp"
#include "tsph/scene.hpp"

namespace tsph {

struct RunOptions {
  std::string out_dir = "out";
  bool write_files = true;
  /// Validate everything a run validates before its first step (the initial state, the time
  /// step, the treatments' regions, ...), then return: nothing is written, no step is taken.
  bool validate_only = false;
  /// Called once every check has passed, before the first file is written (the command line
  /// locks and prepares the output folder here, so a refused scene leaves it untouched).
  std::function<void()> before_writing;
  /// Set to non-zero (by a signal handler): the run finishes its step, writes a checkpoint and
  /// its outputs, and returns with status "interrupted".
  const volatile std::sig_atomic_t* interrupt = nullptr;
  int guard_every = 0;         // steps between blow-up checks (0: the scene's output.guard_every)
  // The energy gain (E − E(0) − W) / (E(0) + W⁺) at which the guard stops the run (docs/method.md
  // §11); a study that follows a growing mode further raises it.
  double energy_gain_stop = 0.25;
  long checkpoint_every = 0;   // steps between checkpoints (0: none)
  std::string scene_text;      // stored in checkpoints, so a resume needs no scene file
  std::vector<std::string> overrides;
  const Checkpoint* resume = nullptr;  // continue from this checkpoint
  /// Filled at the end of the run (also a failed or interrupted one) with its series and last
  /// snapshot, whether or not it writes files.
  RunRecord* record = nullptr;
};

/// Runs the scene; on a blow-up or a singular operator writes what it had and the failure into
/// the summary (status "failed") and returns it. Throws SceneError for an invalid set-up.
RunSummary run_scene(const Scene& scene, const RunOptions& options);

/// Reads a run directory's checkpoint and the scene stored in it; with `options`, continues the
/// run (options.out_dir = dir). `options.overrides` may hold "time.end_s=…" only (a longer or
/// shorter run from the same state); any other is refused with a SceneError, as is an end
/// before the checkpoint's step. options.checkpoint_every = 0 keeps the stored cadence.
/// Throws std::runtime_error (a damaged or unfitting checkpoint) / SceneError.
RunSummary resume_run(const std::string& dir, RunOptions options);

/// The overrides a resume accepts: "time.end_s=…" (spaces allowed around the key).
bool resume_accepts(const std::string& override_text);

/// Time step of a scene: dt_s, or courant · Δx_min / c with Δx_min the initial state's
/// shortest spacing.
double scene_dt(const Scene& scene, const InitialState& init);

}  // namespace tsph
