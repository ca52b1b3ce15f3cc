// run_scene: the one table that turns a run-time scene into a template instantiation.
#include <sys/stat.h>

#include <cmath>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <utility>

#include "run_effects.hpp"
#include "tsph/run.hpp"

namespace tsph {

namespace detail {
template <int Dim, unsigned F>
bool run_if(unsigned flags, const Scene& scene, const RunOptions& options, RunSummary& r) {
  if constexpr (dispatched_flags<Dim>(F) != F) {
    return false;  // not instantiated: the flag has no effect in this dimension
  } else {
    if (flags != F) return false;
    r = run_effects<Dim, F>(scene, options);
    return true;
  }
}

/// The instantiation whose flags are the scene's (1D: without the Jaumann flag).
template <int Dim, unsigned... F>
RunSummary run_dim(const Scene& scene, const RunOptions& options,
                   std::integer_sequence<unsigned, F...>) {
  const unsigned flags = dispatched_flags<Dim>(scene.effects.flags());
  RunSummary r;
  if (!(run_if<Dim, F>(flags, scene, options, r) || ...))
    throw std::logic_error("run_scene: no instantiation for these effects");
  return r;
}
}  // namespace detail

double scene_dt(const Scene& scene, const InitialState& init) {
  if (scene.time.dt > 0) return scene.time.dt;
  return scene.time.courant * init.shortest_spacing / scene.material.wave_speed();
}

RunSummary run_scene(const Scene& scene, const RunOptions& options) {
  constexpr auto all = std::make_integer_sequence<unsigned, effect::all + 1>();
  return scene.dim() == 1 ? detail::run_dim<1>(scene, options, all)
                          : detail::run_dim<2>(scene, options, all);
}

namespace {
std::string override_key(const std::string& o) {
  const auto eq = o.find('=');
  std::string k = o.substr(0, eq);
  const auto b = k.find_first_not_of(" \t"), e = k.find_last_not_of(" \t");
  return b == std::string::npos ? "" : k.substr(b, e - b + 1);
}
/// True when `path` is a regular file whose bytes differ from `text` (a scene edited since the
/// run started). Only regular files are read: a FIFO or a pipe is not read a second time.
bool scene_file_changed(const std::string& path, const std::string& text) {
  struct stat st {};
  if (path.empty() || ::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  try {
    return read_scene_text(path) != text;
  } catch (const SceneError&) {
    return false;
  }
}
}  // namespace

bool resume_accepts(const std::string& o) {
  return o.find('=') != std::string::npos && override_key(o) == "time.end_s";
}

RunSummary resume_run(const std::string& dir, RunOptions options) {
  for (const auto& o : options.overrides)
    if (!resume_accepts(o))
      throw SceneError("--set", 0, override_key(o),
                       "a resume continues the scene stored in the checkpoint; only time.end_s "
                       "may be set (to extend or shorten the run)");
  const Checkpoint c = read_checkpoint(checkpoint_path(dir));
  // The stored overrides, then the new end (replacing a stored one), so a later resume of this
  // run keeps it.
  std::vector<std::string> overrides;
  std::istringstream ov(c.string("scene.overrides"));
  for (std::string line; std::getline(ov, line);)
    if (!line.empty() && !(options.overrides.size() > 0 && resume_accepts(line)))
      overrides.push_back(line);
  overrides.insert(overrides.end(), options.overrides.begin(), options.overrides.end());
  if (scene_file_changed(c.string("scene.file"), c.string("scene.text")))
    std::cerr << "tsph: warning: " << c.string("scene.file")
              << " has changed since the run started; the resume continues the scene stored in "
                 "the checkpoint\n";
  const Scene scene = parse_scene(c.string("scene.text"), c.string("scene.file"), overrides);
  options.out_dir = dir;
  options.scene_text = c.string("scene.text");
  options.overrides = overrides;
  if (options.checkpoint_every == 0 && c.integers.count("run.checkpoint_every"))
    options.checkpoint_every = long(c.integer("run.checkpoint_every").at(0));
  if (options.checkpoint_every < 0)
    throw CheckpointError("the checkpoint does not fit this scene: run.checkpoint_every < 0");
  options.resume = &c;
  return run_scene(scene, options);
}

}  // namespace tsph
