#pragma once
// Snapshots of the real particles every output.snapshot_every steps and at the end
// (snapshots/real_<step>.vtp), indexed by snapshots.pvd for ParaView.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <array>
#include <set>
#include <sstream>

#include "observer.hpp"

namespace tsph::detail {

/// A snapshot name as Snapshots writes it: snapshots/real_<digits>.vtp.
inline bool is_snapshot_name(const std::string& f) {
  const std::string head = "snapshots/real_", tail = ".vtp";
  if (f.size() <= head.size() + tail.size() || f.compare(0, head.size(), head) != 0 ||
      f.compare(f.size() - tail.size(), tail.size(), tail) != 0)
    return false;
  return std::all_of(f.begin() + long(head.size()), f.end() - long(tail.size()),
                     [](char ch) { return ch >= '0' && ch <= '9'; });
}

/// The real particles' fields as the VTP writer takes them.
template <class Solver>
Snapshot snapshot_of(const Solver& s, const Scene& scene) {
  constexpr int Dim = Solver::State::Dim, NS = Solver::NS;
  const char* voigt[3] = {"xx", "yy", "xy"};
  auto h = s.real().to_host();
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
  auto disp = s.displacement();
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
  for (int c = 0; c < NS; ++c) snap.scalars.emplace_back(std::string("stress_") + voigt[c], st[c]);
  if constexpr (Dim == 2) {
    if (scene.material.model == MaterialModel::PlaneStrain) {
      std::vector<double> szz(snap.n);
      for (std::size_t i = 0; i < snap.n; ++i)
        szz[i] = scene.material.poisson_ratio * (st[0][i] + st[1][i]);
      snap.scalars.emplace_back("stress_zz", szz);
    }
  }
  snap.scalars.emplace_back("volume", vol);
  snap.scalars.emplace_back("boundary_combination", group);
  return snap;
}

template <class Solver>
class Snapshots : public Observer<Solver> {
 public:
  explicit Snapshots(const RunContext& run) : run_(run) {}

  void start(const Solver& s) override { take(s); }
  void sample(const Solver& s) override {
    const long every = run_.scene.output.snapshot_every;
    if (every > 0 && s.step_count() % every == 0) take(s);
  }
  /// The last state of a completed run, unless its last step wrote it already.
  void finish(const Solver& s, RunSummary& sum) override {
    const long every = run_.scene.output.snapshot_every;
    if (sum.status == "ok" && !(every > 0 && run_.steps % every == 0)) take(s);
  }
  void save(Checkpoint& c) const override {
    std::vector<double> times;
    std::string files;
    for (const auto& [t, f] : pvd_) {
      times.push_back(t);
      files += f + "\n";
    }
    c.reals["pvd.times"] = times;
    c.text["pvd.files"] = files;
  }
  void restore(const Checkpoint& c) override {
    const auto& times = c.real("pvd.times");
    std::istringstream files(c.string("pvd.files"));
    std::string f;
    for (std::size_t k = 0; k < times.size() && std::getline(files, f); ++k) {
      if (!is_snapshot_name(f) || !std::isfinite(times[k]))
        throw CheckpointError("the checkpoint does not fit this scene: pvd entry " +
                              std::to_string(k) + " is not a snapshot of this run");
      pvd_.emplace_back(times[k], f);
    }
    // Snapshots written after the checkpoint (the killed run's, or a finished run's last one,
    // which a longer run does not write) are not part of the resumed run.
    if (run_.options.write_files) remove_unlisted();
  }

 private:
  void take(const Solver& s) {
    if (!run_.options.write_files) return;
    char name[64];
    std::snprintf(name, sizeof name, "snapshots/real_%06ld.vtp", s.step_count());
    write_vtp((run_.out / name).string(), snapshot_of(s, run_.scene));
    pvd_.emplace_back(s.time(), name);
    PvdIndex index;
    for (const auto& [t, f] : pvd_) index.add(t, f);
    index.write((run_.out / "snapshots.pvd").string());
  }
  /// Removes the snapshots/*.vtp files that the index does not list.
  void remove_unlisted() const {
    std::set<std::string> keep;
    for (const auto& [t, f] : pvd_) keep.insert(std::filesystem::path(f).filename().string());
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(run_.out / "snapshots", ec))
      if (e.path().extension() == ".vtp" && !keep.count(e.path().filename().string()))
        std::filesystem::remove(e.path(), ec);
  }

  const RunContext& run_;
  std::vector<std::pair<double, std::string>> pvd_;  // the snapshots written so far
};

}  // namespace tsph::detail
