#pragma once
// Running a scene end to end: initial state, the solver instantiation the scene's dimension and
// effects call for, probes, energy, snapshots, analytic errors, summary.json.
#include <string>

#include <vector>

#include "tsph/checkpoint.hpp"
#include "tsph/output.hpp"
#include "tsph/scene.hpp"

namespace tsph {

struct RunOptions {
  std::string out_dir = "out";
  bool write_files = true;
  int guard_every = 0;         // steps between blow-up checks (0: the scene's output.guard_every)
  long checkpoint_every = 0;   // steps between checkpoints (0: none)
  std::string scene_text;      // stored in checkpoints, so a resume needs no scene file
  std::vector<std::string> overrides;
  const Checkpoint* resume = nullptr;  // continue from this checkpoint
};

/// Runs the scene; on a blow-up or a singular operator writes what it had and the failure into
/// the summary (status "failed") and returns it. Throws SceneError for an invalid set-up.
RunSummary run_scene(const Scene& scene, const RunOptions& options);

/// Reads a run directory's checkpoint and the scene stored in it; with `options`, continues the
/// run (options.out_dir = dir). Throws std::runtime_error / SceneError.
RunSummary resume_run(const std::string& dir, RunOptions options);

/// Time step of a scene: dt_s, or courant · Δx_min / c with Δx_min the initial state's.
double scene_dt(const Scene& scene, double min_spacing);

}  // namespace tsph
