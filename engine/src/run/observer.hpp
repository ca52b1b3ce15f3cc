#pragma once
// What the run loop owns besides time: a list of observers, each one output or guard with its
// own checkpoint keys (docs/architecture.md, "How to add an output").
#include <Kokkos_Core.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "tsph/checkpoint.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/output.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"

namespace tsph::detail {

/// What every observer may read about the run; fixed before the first step.
struct RunContext {
  const Scene& scene;
  const InitialState& init;
  const RunOptions& options;
  std::filesystem::path out;
  double dt = 0;
  long steps = 0;                      // the run ends at this step
  double courant = 0;                  // c Δt / Δx_min of this run
  std::vector<std::string>& warnings;  // the summary's, in the order they arose
};

/// One output or guard of a run. The loop calls, per step: advance (every observer), then on a
/// guard step check, then sample; before the first step start (a fresh run) or restore (a
/// resumed one); after the last finish. Save and restore keep what a resumed run needs to
/// continue bit for bit; write puts the files out (at checkpoints and at the end).
template <class Solver>
class Observer {
 public:
  virtual ~Observer() = default;
  /// A fresh run at its first step: the first samples and the warnings the set-up gives.
  virtual void start(const Solver&) {}
  /// Every step, before the guards: what needs every step (the boundaries' work).
  virtual void advance(const Solver&) {}
  /// On guard steps: throws RunFailure (step, particle, quantity) when the run has blown up.
  virtual void check(const Solver&) {}
  /// Every step, after the guards: the samples due at this step.
  virtual void sample(const Solver&) {}
  /// After the loop; `sum.status` says how it ended.
  virtual void finish(const Solver&, RunSummary&) {}
  virtual void write(const std::filesystem::path&) const {}
  virtual void save(Checkpoint&) const {}
  virtual void restore(const Checkpoint&) {}
  /// At the end, when RunOptions::record is set: adds what write puts in files.
  virtual void record(RunRecord&) const {}
};

/// The real particles `index` on the device (the particles a series gathers).
template <class Mem>
Kokkos::View<int*, Mem> device_indices(const std::string& label, const std::vector<int>& index) {
  Kokkos::View<int*, Mem> v(label, index.size());
  auto h = Kokkos::create_mirror_view(v);
  for (std::size_t k = 0; k < index.size(); ++k) h(k) = index[k];
  Kokkos::deep_copy(v, h);
  return v;
}

/// `x` in 4 significant digits (%g), for messages.
inline std::string short_number(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}

}  // namespace tsph::detail
