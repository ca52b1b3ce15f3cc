// tsph-engine: the command-line front of the engine (the ./tsph driver calls it).
#include <Kokkos_Core.hpp>

#include <CLI/CLI.hpp>
#include <exception>
#include <fstream>
#include <iterator>
#include <iostream>

#include "tsph/info.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tsph: Updated-Lagrangian Taylor-SPH for solid elastodynamics"};
  app.require_subcommand(1);
  int threads = -1;
  app.add_option("--threads", threads, "host threads (default: OMP_NUM_THREADS or all cores)");
  auto* info = app.add_subcommand("info", "print versions, backends and the thread count");
  auto* run = app.add_subcommand("run", "run a scene file");
  std::string scene_path, out_dir = "out", resume_dir;
  std::vector<std::string> overrides;
  long checkpoint_every = 0;
  auto* scene_opt = run->add_option("scene", scene_path, "scene file (TOML)");
  run->add_option("--out", out_dir, "output directory (created)")->capture_default_str();
  run->add_option("--set", overrides, "override a scene key: --set time.courant=0.5");
  run->add_option("--checkpoint-every", checkpoint_every,
                  "write a checkpoint every N steps into the output directory")
      ->check(CLI::NonNegativeNumber);
  auto* resume_opt = run->add_option("--resume", resume_dir,
                                     "continue the run in DIR from its last complete checkpoint");
  scene_opt->excludes(resume_opt);
  run->callback([&]() {
    if (scene_path.empty() && resume_dir.empty())
      throw CLI::RequiredError("a scene file or --resume DIR");
  });
  auto* check = app.add_subcommand("check", "parse and validate a scene file, run nothing");
  check->add_option("scene", scene_path, "scene file (TOML)")->required();
  check->add_option("--set", overrides, "override a scene key");
  CLI11_PARSE(app, argc, argv);

  tsph::Scene scene;
  std::string scene_text;
  const bool resuming = *run && !resume_dir.empty();
  if ((*run && !resuming) || *check) {
    try {
      scene = tsph::load_scene(scene_path, overrides);
      std::ifstream in(scene_path);
      scene_text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    } catch (const tsph::SceneError& e) {
      std::cerr << "tsph: error: " << e.what() << "\n";
      return 2;
    }
    if (*check) {
      std::cout << scene_path << ": ok\n";
      return 0;
    }
  }

  Kokkos::InitArguments kargs;
  kargs.num_threads = threads;
  Kokkos::ScopeGuard kokkos(kargs);
  if (*info) {
    std::cout << tsph::build_info();
    return 0;
  }
  try {
    tsph::RunOptions options;
    options.out_dir = out_dir;
    options.checkpoint_every = checkpoint_every;
    options.scene_text = scene_text;
    options.overrides = overrides;
    if (resuming) out_dir = resume_dir;
    const tsph::RunSummary s =
        resuming ? tsph::resume_run(resume_dir, options) : tsph::run_scene(scene, options);
    for (const auto& w : s.warnings) std::cerr << "tsph: warning: " << w << "\n";
    if (s.status != "ok") {
      std::cerr << "tsph: run failed: " << s.message << "\n"
                << "tsph: outputs up to the last good step are in " << out_dir << "\n";
      return 3;
    }
    std::cerr << "tsph: " << s.steps << " steps, " << s.real_particles << " real / "
              << s.virtual_particles << " virtual particles, " << s.wall_s << " s ("
              << s.particle_steps_per_s << " particle-steps/s) -> " << out_dir << "\n";
    for (const auto& [k, v] : s.errors) std::cerr << "tsph: relative L2 error " << k << " = " << v << " %\n";
  } catch (const tsph::SceneError& e) {
    std::cerr << "tsph: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tsph: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
