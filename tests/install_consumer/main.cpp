// Runs a small scene, given as text, through an installed tsph for a few steps, writing nothing;
// prints the step count (ctest install.find_package expects "steps 20").
#include <Kokkos_Core.hpp>

#include <cstdlib>
#include <iostream>

#include "tsph/run.hpp"
#include "tsph/scene.hpp"

int main(int argc, char** argv) {
  const char* scene_text = R"(
title = "consumer bar"
effects = []
[material]
model = "bar"
youngs_modulus_Pa = 80e6
density_kg_m3 = 2000
[particles]
shape = "line"
origin_m = [0.0]
size_m = [1.0]
count = [21]
[kernel]
support_ratio = 1.2
[time]
courant = 1.0
end_s = 5e-3
[[boundary]]
name = "left"
where = { x_m = 0.0 }
velocity_x = 10.0
[[boundary]]
name = "right"
where = { x_m = 1.0 }
stress_xx = 0.0
)";
  ::setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard kokkos(argc, argv);
  const tsph::Scene scene = tsph::parse_scene(scene_text, "<consumer>");
  tsph::RunOptions options;
  options.write_files = false;
  const tsph::RunSummary s = tsph::run_scene(scene, options);
  std::cout << "status " << s.status << "\nsteps " << s.steps << "\n";
  return s.status == "ok" ? 0 : 1;
}
