// tsph-engine: the command-line front of the engine (the ./tsph driver calls it).
// Exit status: 0 done, 1 an internal or I/O error, 2 refused input (scene, command line, output
// folder, checkpoint), 3 a run that failed (blow-up), 128 + signal for an interrupted run.
#include <Kokkos_Core.hpp>

#include <CLI/CLI.hpp>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <new>

#include "tsph/info.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/run_folder.hpp"
#include "tsph/scene.hpp"

namespace {

volatile std::sig_atomic_t interrupted = 0;

extern "C" void on_signal(int sig) {
  interrupted = sig;
}

/// SIGTERM and SIGINT ask the run to stop after its step; a second one ends the process at once
/// (SA_RESETHAND restores the default action).
void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART | SA_RESETHAND;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}

int refuse(const std::exception& e) {
  std::cerr << "tsph: error: " << e.what() << "\n";
  return 2;
}

/// The out-of-memory message: what failed, what the scene asks for, what the machine has.
int out_of_memory(const std::string& what, const tsph::Scene* scene, const std::string& dir) {
  std::cerr << "tsph: error: out of memory (" << what << "): ";
  if (scene)
    std::cerr << scene->file << " asks for " << tsph::layout_particle_count(*scene)
              << " real particles, about " << tsph::estimated_run_bytes(*scene) / 1e9
              << " GB by the measured bytes per particle, of the ";
  else
    std::cerr << "resuming " << dir << ", of the ";
  std::cerr << tsph::available_memory_bytes() / 1e9
            << " GB this machine has; reduce particles.count (or rings)\n";
  return 1;
}

/// The command line, as parsed.
struct Arguments {
  int threads = -1;
  std::string scene_path, out_dir = "out", resume_dir;
  std::vector<std::string> overrides;
  long checkpoint_every = 0;
  double energy_gain_stop = 0.25;
  bool overwrite = false;
  CLI::App *info = nullptr, *run = nullptr, *check = nullptr;  // the sub-command given
};

/// The sub-commands and their options, bound to `a`.
void add_commands(CLI::App& app, Arguments& a) {
  app.require_subcommand(1);
  app.add_option("--threads", a.threads, "host threads (default: OMP_NUM_THREADS or all cores)")
      ->check(CLI::Range(1, 4096));
  a.info = app.add_subcommand("info", "print versions, backends and the thread count");
  auto* run = a.run = app.add_subcommand("run", "run a scene file");
  auto* scene_opt = run->add_option("scene", a.scene_path, "scene file (TOML)");
  auto* out_opt =
      run->add_option("--out", a.out_dir, "output directory (created; refused if it holds files)")
          ->capture_default_str();
  run->add_option("--set", a.overrides, "override a scene key: --set time.courant=0.5");
  run->add_option("--checkpoint-every", a.checkpoint_every,
                  "write a checkpoint every N steps into the output directory")
      ->check(CLI::Range(0L, 1000000000L));
  run->add_option("--energy-gain-stop", a.energy_gain_stop,
                  "stop when the energy the run creates exceeds this fraction of its initial "
                  "energy plus the boundaries' unsigned work (docs/method.md §11; a study that "
                  "follows a growing mode raises it)")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1e12));
  auto* overwrite_opt =
      run->add_flag("--overwrite", a.overwrite, "clear an output directory that holds files");
  auto* resume_opt = run->add_option("--resume", a.resume_dir,
                                     "continue the run in DIR from its last complete checkpoint "
                                     "(--set time.end_s=T extends or shortens it)");
  scene_opt->excludes(resume_opt);
  overwrite_opt->excludes(resume_opt);
  out_opt->excludes(resume_opt);
  run->callback([&a]() {
    if (a.scene_path.empty() && a.resume_dir.empty())
      throw CLI::RequiredError("a scene file or --resume DIR");
  });
  a.check = app.add_subcommand(
      "check", "validate a scene as a run does up to its first step; write nothing");
  a.check->add_option("scene", a.scene_path, "scene file (TOML)")->required();
  a.check->add_option("--set", a.overrides, "override a scene key");
}

/// What a finished run says on the terminal; the exit status.
int report(const tsph::RunSummary& s, const std::string& dir) {
  for (const auto& w : s.warnings) std::cerr << "tsph: warning: " << w << "\n";
  if (s.status == "interrupted") {
    std::cerr << "tsph: " << (interrupted == SIGINT ? "SIGINT" : "SIGTERM") << ": " << s.message
              << "; continue with: tsph run --resume " << dir << "\n";
    return 128 + int(interrupted);
  }
  if (s.status != "ok") {
    std::cerr << "tsph: run failed: " << s.message << "\n"
              << "tsph: outputs up to the last good step are in " << dir << "\n";
    return 3;
  }
  std::cerr << "tsph: " << s.steps << " steps, " << s.real_particles << " real / "
            << s.virtual_particles << " virtual particles, " << s.wall_s << " s ("
            << s.particle_steps_per_s << " particle-steps/s) -> " << dir << "\n";
  for (const auto& [k, v] : s.errors)
    std::cerr << "tsph: relative L2 error " << k << " = " << v << " %\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"tsph: Updated-Lagrangian Taylor-SPH for solid elastodynamics"};
  Arguments a;
  add_commands(app, a);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a bad command line is refused input, as a bad scene is.
    return app.exit(e) == 0 ? 0 : 2;
  }
  const std::string &scene_path = a.scene_path, &resume_dir = a.resume_dir;
  const auto& overrides = a.overrides;
  auto *info = a.info, *run = a.run, *check = a.check;
  // The scene is read once, and the bytes parsed are the bytes a checkpoint stores.
  tsph::Scene scene;
  std::string scene_text;
  const bool resuming = *run && !resume_dir.empty();
  try {
    if (*check || (*run && !resuming)) {
      scene_text = tsph::read_scene_text(scene_path);
      scene = tsph::parse_scene(scene_text, scene_path, overrides);
    }
    if (resuming)
      for (const auto& o : overrides)
        if (!tsph::resume_accepts(o))
          throw tsph::SceneError("--set", 0, "",
                                 "'" + o +
                                     "': a resume continues the scene stored in the "
                                     "checkpoint; only time.end_s may be set (to extend or shorten "
                                     "the run)");
  } catch (const tsph::SceneError& e) {
    return refuse(e);
  }

  // Unset, OpenMP leaves the threads unbound and Kokkos warns on every run; set it to what unset
  // means. A user's own setting is kept.
  ::setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::InitArguments kargs;
  kargs.num_threads = a.threads;
  Kokkos::ScopeGuard kokkos(kargs);
  if (*info) {
    std::cout << tsph::build_info();
    return 0;
  }
  std::unique_ptr<tsph::RunFolder> folder;
  try {
    tsph::RunOptions options;
    options.out_dir = resuming ? resume_dir : a.out_dir;
    options.checkpoint_every = a.checkpoint_every;
    options.energy_gain_stop = a.energy_gain_stop;
    options.scene_text = scene_text;
    options.overrides = overrides;
    if (*check) {
      options.validate_only = true;
      options.write_files = false;
      tsph::run_scene(scene, options);
      std::cout << scene_path << ": ok\n";
      return 0;
    }
    const auto mode = resuming      ? tsph::RunFolder::Mode::Resume
                      : a.overwrite ? tsph::RunFolder::Mode::Overwrite
                                    : tsph::RunFolder::Mode::Fresh;
    options.before_writing = [&]() {
      folder = std::make_unique<tsph::RunFolder>(options.out_dir, mode);
    };
    options.interrupt = &interrupted;
    install_signal_handlers();
    const tsph::RunSummary s =
        resuming ? tsph::resume_run(resume_dir, options) : tsph::run_scene(scene, options);
    return report(s, options.out_dir);
  } catch (const tsph::SceneError& e) {
    return refuse(e);
  } catch (const tsph::CheckpointError& e) {
    return refuse(e);
  } catch (const std::bad_alloc& e) {
    return out_of_memory(e.what(), resuming ? nullptr : &scene, resume_dir);
  } catch (const std::exception& e) {
    // Kokkos reports a failed View allocation as a runtime_error naming the View and its size.
    const std::string what = e.what();
    if (what.find("failed to allocate") != std::string::npos)
      return out_of_memory(what.substr(0, what.find('\n')), resuming ? nullptr : &scene,
                           resume_dir);
    std::cerr << "tsph: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
