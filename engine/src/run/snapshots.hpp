#pragma once
// Snapshots of the real particles every output.snapshot_every steps (about 100 per run when not
// given) and at the end (snapshots/real_<step>.vtp), with the virtual particles beside them
// (snapshots/virtual_<step>.vtp, virtual.pvd) unless output.virtual_snapshots = false; indexed
// by snapshots.pvd for ParaView.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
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

/// The stress tensor (3 × 3, σ_zz of the plane model), von Mises and pressure of a particle
/// set, from its Voigt components `st` (NS of them: σ_xx in 1D; σ_xx, σ_yy, σ_xy in 2D).
inline void add_stress_fields(Snapshot& snap, const std::vector<std::vector<double>>& st,
                              const Scene& scene) {
  const std::size_t n = snap.n;
  const bool two_d = st.size() == 3;
  const std::vector<double> zero;
  const std::vector<double>& sxx = st[0];
  const std::vector<double>& syy = two_d ? st[1] : zero;
  const std::vector<double>& sxy = two_d ? st[2] : zero;
  std::vector<double> szz;
  if (two_d && scene.material.model == MaterialModel::PlaneStrain) {
    szz.resize(n);
    for (std::size_t i = 0; i < n; ++i) szz[i] = scene.material.poisson_ratio * (sxx[i] + syy[i]);
  }
  const auto at = [](const std::vector<double>& v, std::size_t i) {
    return v.empty() ? 0.0 : v[i];
  };
  std::vector<double> mises(n), pressure(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = sxx[i], b = at(syy, i), c = at(szz, i), t = at(sxy, i);
    mises[i] =
        std::sqrt(0.5 * ((a - b) * (a - b) + (b - c) * (b - c) + (c - a) * (c - a)) + 3 * t * t);
    pressure[i] = -(a + b + c) / 3;
  }
  if (!szz.empty()) snap.scalars.emplace_back("stress_zz", szz);
  snap.scalars.emplace_back("von_mises", mises);
  snap.scalars.emplace_back("pressure", pressure);
  std::array<std::vector<double>, 9> tensor;  // row-major; absent components are 0
  tensor[0] = sxx;
  if (two_d) {
    tensor[1] = tensor[3] = sxy;
    tensor[4] = syy;
  }
  tensor[8] = szz;
  snap.tensors.emplace_back("stress", tensor);
}

/// A particle set's positions, velocities and stress fields (add_stress_fields) as the VTP
/// writer takes them: all of a virtual snapshot, and the first part of a real one.
template <int Dim, int NS, class HostSet>
Snapshot set_snapshot(const HostSet& h, const Scene& scene) {
  const char* voigt[3] = {"xx", "yy", "xy"};
  Snapshot snap;
  snap.dim = Dim;
  snap.n = h.size();
  snap.x.resize(snap.n);
  if (Dim == 2) snap.y.resize(snap.n);
  std::array<std::vector<double>, 3> vel;
  for (int d = 0; d < Dim; ++d) vel[d].resize(snap.n);
  std::vector<std::vector<double>> st(NS, std::vector<double>(snap.n));
  for (std::size_t i = 0; i < snap.n; ++i) {
    snap.x[i] = double(h.position(0)(i));
    if constexpr (Dim == 2) snap.y[i] = double(h.position(1)(i));
    for (int d = 0; d < Dim; ++d) vel[d][i] = double(h.velocity(d)(i));
    for (int c = 0; c < NS; ++c) st[c][i] = double(h.stress(c)(i));
  }
  snap.vectors.emplace_back("velocity", vel);
  for (int c = 0; c < NS; ++c) snap.scalars.emplace_back(std::string("stress_") + voigt[c], st[c]);
  add_stress_fields(snap, st, scene);
  return snap;
}

/// What a real snapshot holds that does not change during a run: the ids, one 0/1 array per
/// boundary group (named after it) and per crack's faces (the implicit traction-free group after
/// the scene's), the legend of boundary_combination, and the crack-face flag.
inline std::vector<std::pair<std::string, std::vector<std::int64_t>>> fixed_fields(
    const RunContext& run) {
  const Scene& scene = run.scene;
  const InitialState& init = run.init;
  const std::size_t n = init.size();
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> out;
  out.emplace_back("id", std::vector<std::int64_t>(init.id.begin(), init.id.end()));
  const std::size_t named = scene.boundaries.size();
  for (std::size_t g = 0; g < named + scene.cracks.size(); ++g) {
    std::vector<std::int64_t> member(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const int c = init.combination[i];
      if (c < 0) continue;
      const auto& groups = init.combinations[std::size_t(c)].groups;
      member[i] = std::find(groups.begin(), groups.end(), int(g)) != groups.end();
    }
    out.emplace_back(g < named ? "group_" + scene.boundaries[g].name
                               : "group_crack" + std::to_string(g - named) + "_faces",
                     member);
  }
  if (init.split_particles > 0)
    out.emplace_back("crack_face", std::vector<std::int64_t>(init.face.begin(), init.face.end()));
  return out;
}

/// The real particles' fields as the VTP writer takes them (docs/run_folder.md lists them);
/// `fixed` from fixed_fields.
template <class Solver>
Snapshot snapshot_of(const Solver& s, const RunContext& run,
                     const std::vector<std::pair<std::string, std::vector<std::int64_t>>>& fixed) {
  constexpr int Dim = Solver::State::Dim;
  auto h = s.real().to_host();
  Snapshot snap = set_snapshot<Dim, Solver::NS>(h, run.scene);
  std::array<std::vector<double>, 3> dis;
  auto disp = s.displacement();
  for (int d = 0; d < Dim; ++d) {
    auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), disp[d]);
    dis[d].resize(snap.n);
    for (std::size_t i = 0; i < snap.n; ++i) dis[d][i] = double(hd(i));
  }
  std::vector<double> vol(snap.n), group(snap.n);
  for (std::size_t i = 0; i < snap.n; ++i) {
    vol[i] = double(h.volume()(i));
    group[i] = h.group()(i);
  }
  snap.vectors.emplace_back("displacement", dis);
  snap.scalars.emplace_back("volume", vol);
  snap.scalars.emplace_back("boundary_combination", group);
  snap.integers = fixed;
  return snap;
}

/// The virtual particles (stress points) as the VTP writer takes them.
template <class Solver>
Snapshot virtual_snapshot_of(const Solver& s, const RunContext& run) {
  return set_snapshot<Solver::State::Dim, Solver::NS>(s.virtuals().to_host(), run.scene);
}

/// The virtual-particle snapshot beside a real one: snapshots/virtual_<digits>.vtp.
inline std::string virtual_name(const std::string& real_name) {
  const std::string head = "snapshots/real_";
  return "snapshots/virtual_" + real_name.substr(head.size());
}

template <class Solver>
class Snapshots : public Observer<Solver> {
 public:
  explicit Snapshots(const RunContext& run) : run_(run), fixed_(fixed_fields(run)) {}

  void start(const Solver& s) override { take(s); }
  void sample(const Solver& s) override {
    const long every = snapshots_every(run_.scene.output, run_.steps);
    if (every > 0 && s.step_count() % every == 0) take(s);
  }
  /// The last state of a completed run, unless its last step wrote it already.
  void finish(const Solver& s, RunSummary& sum) override {
    const long every = snapshots_every(run_.scene.output, run_.steps);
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
  void record(RunRecord& r) const override { r.last_snapshot = last_; }

 private:
  void take(const Solver& s) {
    const bool keep = run_.options.record != nullptr;
    if (!run_.options.write_files && !keep) return;
    Snapshot snap = snapshot_of(s, run_, fixed_);
    if (keep) last_ = snap;
    if (!run_.options.write_files) return;
    char name[64];
    std::snprintf(name, sizeof name, "snapshots/real_%06ld.vtp", s.step_count());
    write_vtp((run_.out / name).string(), snap);
    const bool virtuals = run_.scene.output.virtual_snapshots;
    if (virtuals) write_vtp((run_.out / virtual_name(name)).string(), virtual_snapshot_of(s, run_));
    pvd_.emplace_back(s.time(), name);
    PvdIndex index, virtual_index;
    for (const auto& [t, f] : pvd_) {
      index.add(t, f);
      virtual_index.add(t, virtual_name(f));
    }
    if (virtuals) virtual_index.write((run_.out / "virtual.pvd").string());
    index.write((run_.out / "snapshots.pvd").string());
  }
  /// Removes the snapshots/*.vtp files that the index does not list.
  void remove_unlisted() const {
    std::set<std::string> keep;
    for (const auto& [t, f] : pvd_) {
      keep.insert(std::filesystem::path(f).filename().string());
      keep.insert(std::filesystem::path(virtual_name(f)).filename().string());
    }
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(run_.out / "snapshots", ec))
      if (e.path().extension() == ".vtp" && !keep.count(e.path().filename().string()))
        std::filesystem::remove(e.path(), ec);
  }

  const RunContext& run_;
  const std::vector<std::pair<std::string, std::vector<std::int64_t>>> fixed_;  // fixed_fields
  std::vector<std::pair<double, std::string>> pvd_;  // the snapshots written so far
  Snapshot last_;  // the last one taken, kept only for RunOptions::record
};

}  // namespace tsph::detail
