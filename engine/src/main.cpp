// tsph-engine: the command-line front of the engine (the ./tsph driver calls it).
#include <Kokkos_Core.hpp>

#include <CLI/CLI.hpp>
#include <iostream>

#include "tsph/info.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tsph: Updated-Lagrangian Taylor-SPH for solid elastodynamics"};
  app.require_subcommand(1);
  int threads = -1;
  app.add_option("--threads", threads, "host threads (default: OMP_NUM_THREADS or all cores)");
  auto* info = app.add_subcommand("info", "print versions, backends and the thread count");
  auto* run = app.add_subcommand("run", "run a scene file");
  std::string scene;
  run->add_option("scene", scene, "scene file (TOML)")->required();
  CLI11_PARSE(app, argc, argv);

  Kokkos::InitArguments kargs;
  kargs.num_threads = threads;
  Kokkos::ScopeGuard kokkos(kargs);
  if (*info) {
    std::cout << tsph::build_info();
    return 0;
  }
  if (*run) {
    std::cerr << "tsph run: the solver is not built yet (issue 3)\n";
    return 2;
  }
  return 0;
}
