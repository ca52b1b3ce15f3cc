// The time step and each of its phases, timed on in-code scenes (no scene file):
//   2D: plane-strain rectangle 2 m × 1 m, square spacing, κ = 2.4, linear-exact f_I, four
//       boundary groups (left edge clamped, right edge a sine traction, top and bottom traction
//       free), a smooth initial velocity field;
//   1D: a bar of 1 m, left end clamped, right end a sine stress.
// Sizes N = 10^3 .. 10^6 real particles, double and float, fixed particles
// (EffectSet<effect::none>) for the phases and the full step, moving particles
// (EffectSet<effect::moving_particles | effect::jaumann>) for the full step. Execution space:
// tsph::DefaultExecSpace (OpenMP in the openmp preset; threads from --kokkos-threads=N). Names
// carry the parameters:
//   Step<dim>D/<scalar>/<fixed|moving>/<phase>/N:<requested N>
//
// Every iteration is fenced before the clock starts and before it stops (manual time); the
// rates below are computed from that time. Counters (per benchmark, medians over repetitions):
//   particle_steps_per_s  real particles × iterations / time (for a phase: real particles
//                         served per second, so phases compare on one scale)
//   pairs_per_s           neighbour-pair evaluations / time (the pairs the phase walks)
//   GFLOP_per_s, GB_per_s counted flops and bytes (the model below) / time
//   s_per_particle_step   1 / particle_steps_per_s
//
// ---- Flop and byte model (read off engine/tsph/solver/taylor_steps.hpp, kernels/tsph/kernels/)
// --- d = Dim, ns = Voigt size (1D: 1, 2D: 3), S = sizeof(Scalar), nf = d + ns fields per particle
// (velocity + stress). An FMA counts 2 flops, a divide or sqrt 1 (it costs far more cycles:
// see the README, Benchmarks). Bytes are the compulsory traffic with perfect reuse of gathered
// neighbour values (each source value read from memory once per kernel), writes counted once (no
// write-allocate; a write-allocate cache adds one read per written byte).
//
// step1 (targets: virtual, sources: real; taylor_steps.hpp taylor_step1):
//   per pair   loads idx(p) 4 B + a(p), g[0..d)(p) (1+d) S streamed; gathers rv[d], rs[ns],
//              rm, rvol of j (nf+2 values, cached after the first touch).
//              FMAs: per field (nf): fv += a f (1), gv += g f (d)  -> nf(1+d); plus
//              frho += a * (rm/rvol) -> 1 FMA + 1 divide.  2D: 16 FMA + 1 div = 33 flops;
//              1D: 5 FMA + 1 div = 11 flops.
//              NB with linear-exact f_I (vertex_values) fv, fs, frho of this loop are thrown
//              away after it: nf+1 FMAs, the divide and the a(p) stream are dead work.
//   per target offsets 8 B, G d S, cells 4·(d+1) B in; vv, vs nf S out.
//              Epilogue: vertex averages (d+1)·(nf adds + nf divides by CORNERS + rm/rvol
//              and /CORNERS: 2 div + 1 add), L = gv − fv G (d² FMA), gsd (ns·d FMA),
//              divergence (d² adds), taylor_update (1/frho, v: 3d, De:d 2D 7 / 1D 1, rate of
//              deformation 2D 1, s += τ rate ns FMA), Jaumann (2D: +12).
//              2D: 84 flops (+12 Jaumann); 1D: 26 flops.
//   per source rv, rs, rm, rvol (nf+2) S gathered once.
// step2 (targets: real, sources: virtual; Solver::step2):
//   per pair   idx 4 B + (1+d) S streamed; gathers vv[d], vs[ns] of k (nf values).
//              FMAs nf(1+d): 2D 15 FMA = 30 flops; 1D 4 FMA = 8 flops. No divide.
//   per target in: offsets 8 B, group 4 B, G d S, rv/rs nf S, rm, rvol 2 S, disp d S;
//              out: rv/rs nf S, disp d S; moving particles: rx d S in and out.
//              2D: 12 B + 18 S (+4 S moving); 1D: 12 B + 9 S (+2 S moving).
//              Epilogue: L, gsd, divergence as step1, rvol/rm (1 div), taylor_update,
//              prescribed overwrites (tables, boundary only), u += ½Δt(vⁿ+vⁿ⁺¹) (3 per axis,
//              +1 per axis moving). 2D: 51 flops (+12 Jaumann, +2 moving); 1D: 15 flops.
//   per source vv, vs nf S gathered once.
// geometry (Solver::update_geometry = cell_geometry + real volumes):
//   per cell   cells 4·(d+1) B, area0 S in, vx d S, vvol S out; vertex positions gathered.
//              2D: centroid 2×(2 add + 1 div), edges 4, measure 3, edge lengths 11, aspect
//              and area tests 4 -> ~30 flops; 1D: ~5 flops.
//   per real   incident offsets 4 B + incident list (2D: 6 cells, 1D: 2) × 4 B, vvol gathered,
//              rvol S out; adds + 1 div: 2D 7, 1D 3 flops.
// weights (Solver::update_weights = 2 × (cell-list build + query + compute_pair_weights)):
//   per pair   query: the 3^d candidate cells hold 9/π ≈ 2.86 (2D) / 1.5 (1D) sources per kept
//              pair, each a distance test (2D 4, 1D 2 flops), walked twice (count and fill);
//              weights: pair_terms twice (r, r², sqrt, kernel value and gradient, × volume:
//              2D 27, 1D 22 flops), moments (2D 15, 1D 6), a and g̃ (2D 13, 1D 5).
//              2D ≈ 105, 1D ≈ 61 flops per pair. Bytes: idx written once and read twice
//              (12 B), a and g̃ written ((1+d) S), source positions and volume gathered.
//   per target positions d S, offsets 8 B × 3 passes, G d S out; per source 2 × binning
//              (cell id 4 B, sorted 4 B, count atomics) and positions d S.
// check_finite: per real particle reads v, x (2d) and σ (ns) values: (2d+ns) S, no flops.
// prescribed:   host time functions and two tiny deep copies: latency, no per-particle work.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "tsph/backend.hpp"
#include "tsph/initial_state.hpp"
#include "tsph/run.hpp"
#include "tsph/scene.hpp"
#include "tsph/solver.hpp"
#ifdef TSPH_BENCH_REFERENCE
#include "reference/reference_solver.hpp"
#endif

namespace {

using Exec = tsph::DefaultExecSpace;

// ---- the model above as a table ------------------------------------------------------------
struct Model {
  // flops
  double step1_pair, step1_target, step1_jaumann;
  double step2_pair, step2_target, step2_jaumann, step2_moving;
  double geom_cell, geom_real;
  double weights_pair;
  // bytes: fixed part (B) + scalar count (× sizeof(Scalar))
  double step1_pair_b, step1_pair_s, step1_target_b, step1_target_s, step1_source_s;
  double step2_pair_b, step2_pair_s, step2_target_b, step2_target_s, step2_moving_s,
      step2_source_s;
  double geom_cell_b, geom_cell_s, geom_real_b, geom_real_s;
  double weights_pair_b, weights_pair_s, weights_target_b, weights_target_s, weights_source_b,
      weights_source_s;
  double finite_real_s;
};

//                          step1: pair tgt  J   step2: pair tgt  J  mov  geom: cell real  wts
constexpr Model MODEL_1D = {11, 26, 0,          8, 15, 0, 1,          5, 3,            61,
                            // step1 bytes: pair B, S; target B, S; source S
                            4, 2, 16, 2, 4,
                            // step2 bytes: pair B, S; target B, S; moving S; source S
                            4, 2, 12, 9, 2, 2,
                            // geometry: cell B, S; real B, S
                            8, 3, 12, 1,
                            // weights: pair B, S; target B, S; source B, S
                            12, 2, 24, 2, 16, 3,
                            // check_finite S per real
                            3};
constexpr Model MODEL_2D = {33, 84, 12,         30, 51, 12, 2,        30, 7,           105,
                            4, 3, 20, 7, 7,
                            4, 3, 12, 18, 4, 5,
                            12, 6, 28, 1,
                            12, 3, 24, 4, 16, 4,
                            7};

template <int Dim>
constexpr const Model& model() {
  return Dim == 1 ? MODEL_1D : MODEL_2D;
}

// ---- scenes --------------------------------------------------------------------------------
tsph::TimeFunction constant(double v) {
  tsph::TimeFunction f;
  f.kind = tsph::TimeFunction::Kind::Constant;
  f.value = v;
  return f;
}

tsph::TimeFunction sine(double amplitude, double hz) {
  tsph::TimeFunction f;
  f.kind = tsph::TimeFunction::Kind::Sine;
  f.value = amplitude;
  f.frequency = hz;
  return f;
}

tsph::BoundaryGroup line(const std::string& name, bool x_line, double at) {
  tsph::BoundaryGroup g;
  g.name = name;
  g.where.kind = x_line ? tsph::Selector::Kind::LineX : tsph::Selector::Kind::LineY;
  g.where.a = {at, 0, 0, 0};
  return g;
}

tsph::Scene make_scene(int dim, long n) {
  using tsph::Component;
  tsph::Scene s;
  s.title = "bench_step";
  s.material.youngs_modulus = 80e6;
  s.material.density = 2000;
  s.kernel.support_ratio = 2.4;
  s.kernel.fi = tsph::FiChoice::LinearExact;
  s.kernel.correction = true;
  s.output.progress = false;
  tsph::SpaceFunction v0;
  v0.kind = tsph::SpaceFunction::Kind::Sine;
  v0.value = 1e-3;  // m/s: strains ~1e-5, the lattice never degrades
  if (dim == 1) {
    s.material.model = tsph::MaterialModel::Bar1D;
    s.particles.shape = tsph::ParticleShape::Line;
    s.particles.size = {1.0, 0};
    s.particles.count = {int(n), 1};
    v0.vector = {M_PI, 0};
    s.initial[int(Component::VelocityX)] = v0;
    auto left = line("left", true, 0.0);
    left.prescribed = {{Component::VelocityX, constant(0)}};
    auto right = line("right", true, 1.0);
    right.prescribed = {{Component::StressXX, sine(1e3, 100)}};
    s.boundaries = {left, right};
  } else {
    s.material.model = tsph::MaterialModel::PlaneStrain;
    s.material.poisson_ratio = 0.3;
    s.particles.shape = tsph::ParticleShape::Rectangle;
    // 2:1 rectangle with square spacing: ny rows, nx = 2 ny - 1 columns, dx = 1 / (ny - 1).
    const int ny = std::max(3, int(std::lround(std::sqrt(double(n) / 2))));
    const int nx = 2 * ny - 1;
    s.particles.count = {nx, ny};
    s.particles.size = {2.0, 1.0};
    v0.vector = {M_PI / 2, M_PI};
    s.initial[int(Component::VelocityX)] = v0;
    v0.phase = 0.5;
    s.initial[int(Component::VelocityY)] = v0;
    auto left = line("left", true, 0.0);
    left.prescribed = {{Component::VelocityX, constant(0)}, {Component::VelocityY, constant(0)}};
    auto right = line("right", true, 2.0);
    right.prescribed = {{Component::StressXX, sine(1e3, 100)}, {Component::StressXY, constant(0)}};
    right.traction = true;
    right.normal = {1, 0};
    auto bottom = line("bottom", false, 0.0);
    bottom.prescribed = {{Component::StressYY, constant(0)}, {Component::StressXY, constant(0)}};
    bottom.traction = true;
    bottom.normal = {0, -1};
    auto top = line("top", false, 1.0);
    top.prescribed = bottom.prescribed;
    top.traction = true;
    top.normal = {0, 1};
    s.boundaries = {left, right, bottom, top};
  }
  s.time.courant = 0.5;
  return s;
}

// One scene and initial state (the CGAL triangulation of 10^6 points takes seconds) and one
// solver alive at a time, kept while consecutive benchmarks use the same configuration.
struct Prepared {
  int dim = 0;
  long n = 0;
  tsph::ParticleOrder order = tsph::ParticleOrder::Morton;
  tsph::Scene scene;
  tsph::InitialState init;
  double dt = 0;
};
std::unique_ptr<Prepared> g_prepared;

const Prepared& prepared(int dim, long n, tsph::ParticleOrder order) {
  if (!g_prepared || g_prepared->dim != dim || g_prepared->n != n || g_prepared->order != order) {
    g_prepared.reset();
    auto p = std::make_unique<Prepared>();
    p->dim = dim;
    p->n = n;
    p->order = order;
    p->scene = make_scene(dim, n);
    p->scene.particles.order = order;  // build_initial_state applies it
    p->init = tsph::build_initial_state(p->scene);
    p->dt = tsph::scene_dt(p->scene, p->init);
    g_prepared = std::move(p);
  }
  return *g_prepared;
}

struct AnySolver {
  virtual ~AnySolver() = default;
  std::string key;
};
template <class S>
struct SolverBox : AnySolver {
  S solver;
  SolverBox(const tsph::Scene& s, const tsph::InitialState& i, double dt, tsph::LoopStrategy st)
      : solver(tsph::make_state<S>(s, i, dt, {}, st)) {}
};
std::unique_ptr<AnySolver> g_solver;

// One point of the layout/loop-strategy knobs (README, Benchmarks): the default is the
// engine's, {Morton, Range}.
struct Knobs {
  tsph::ParticleOrder order = tsph::ParticleOrder::Morton;
  tsph::LoopStrategy strategy;
  double relaxation = 0;  // time.position_relaxation of the scene (moving particles)
  std::string name() const {
    return std::string(tsph::to_string(order)) + "/" + tsph::to_string(strategy.policy) +
           (relaxation > 0 ? "/relaxed" : "");
  }
};

template <class S>
S& solver_for(const std::string& key, int dim, long n, const Knobs& knobs = Knobs()) {
  if (!g_solver || g_solver->key != key) {
    g_solver.reset();  // free the previous configuration's views first
    static const bool hooked = [] {  // views must go before Kokkos::finalize
      Kokkos::push_finalize_hook([] { g_solver.reset(); });
      return true;
    }();
    (void)hooked;
    const Prepared& p = prepared(dim, n, knobs.order);
    tsph::Scene scene = p.scene;
    scene.time.position_relaxation = knobs.relaxation;
    auto box = std::make_unique<SolverBox<S>>(scene, p.init, p.dt, knobs.strategy);
    box->key = key;
    g_solver = std::move(box);
  }
  return static_cast<SolverBox<S>&>(*g_solver).solver;
}

enum class Phase { Full, Prescribed, Step1, Step2, Geometry, Weights, CheckFinite, Relax };
const char* phase_name(Phase p) {
  switch (p) {
    case Phase::Full: return "full_step";
    case Phase::Prescribed: return "prescribed";
    case Phase::Step1: return "step1";
    case Phase::Step2: return "step2";
    case Phase::Geometry: return "geometry";
    case Phase::Weights: return "weights";
    case Phase::CheckFinite: return "check_finite";
    case Phase::Relax: return "relax";
  }
  return "?";
}

// Counted work of one call of a phase, from the model and the solver's actual sizes.
struct Work {
  double flops = 0, bytes = 0, pairs = 0;
};

template <int Dim, class Scalar, bool Moving>
Work work_of(Phase phase, double n_real, double n_virt, double pairs_total) {
  const Model& m = model<Dim>();
  const double S = sizeof(Scalar);
  // Both lists hold the same (virtual, real) pairs within R: each has half of pair_count().
  const double pv = pairs_total / 2, pr = pairs_total / 2;
  Work s1, s2, g, w, f;
  s1.pairs = pv;
  s1.flops = pv * m.step1_pair + n_virt * (m.step1_target + (Moving ? m.step1_jaumann : 0));
  s1.bytes = pv * (m.step1_pair_b + m.step1_pair_s * S) +
             n_virt * (m.step1_target_b + m.step1_target_s * S) + n_real * m.step1_source_s * S;
  s2.pairs = pr;
  s2.flops = pr * m.step2_pair +
             n_real * (m.step2_target + (Moving ? m.step2_jaumann + m.step2_moving : 0));
  s2.bytes = pr * (m.step2_pair_b + m.step2_pair_s * S) +
             n_real * (m.step2_target_b + (m.step2_target_s + (Moving ? m.step2_moving_s : 0)) * S) +
             n_virt * m.step2_source_s * S;
  g.flops = n_virt * m.geom_cell + n_real * m.geom_real;
  g.bytes = n_virt * (m.geom_cell_b + m.geom_cell_s * S) + n_real * (m.geom_real_b + m.geom_real_s * S);
  w.pairs = pairs_total;
  w.flops = pairs_total * m.weights_pair;
  w.bytes = pairs_total * (m.weights_pair_b + m.weights_pair_s * S) +
            (n_real + n_virt) * (m.weights_target_b + m.weights_target_s * S + m.weights_source_b +
                                 m.weights_source_s * S);
  f.bytes = n_real * m.finite_real_s * S;
  switch (phase) {
    case Phase::Full: {
      Work t;
      t.pairs = s1.pairs + s2.pairs + (Moving ? w.pairs : 0);
      t.flops = s1.flops + s2.flops + (Moving ? g.flops + w.flops : 0);
      t.bytes = s1.bytes + s2.bytes + (Moving ? g.bytes + w.bytes : 0);
      return t;
    }
    case Phase::Step1: return s1;
    case Phase::Step2: return s2;
    case Phase::Geometry: return g;
    case Phase::Weights: return w;
    case Phase::CheckFinite: return f;
    case Phase::Prescribed: return Work{};
    case Phase::Relax: return Work{};  // no flop model: read particle_steps_per_s
  }
  return Work{};
}

template <int Dim, class Scalar, bool Moving, class Space = Exec>
void bench(benchmark::State& state, long n, Phase phase, const Knobs& knobs = Knobs()) {
  using Effects = tsph::EffectSet<(Moving ? tsph::effect::moving_particles : 0u) |
                                  (Moving ? tsph::effect::jaumann : 0u)>;
  using S = tsph::SolverState<Dim, Scalar, Effects, Space>;
  const std::string key = std::to_string(Dim) + (sizeof(Scalar) == 8 ? "d" : "f") +
                          (Moving ? "m" : "x") + std::to_string(n) + knobs.name() + Space::name();
  S& st = solver_for<S>(key, Dim, n, knobs);
  const double n_real = double(st.real.size()), n_virt = double(st.virt.size()),
               pairs = double(st.to_virtual.list.pairs() + st.to_real.list.pairs());
  const Work work = work_of<Dim, Scalar, Moving>(phase, n_real, n_virt, pairs);
  double elapsed = 0;
  long calls = 0;
  double t = st.t;
  for (auto _ : state) {
    Kokkos::fence();
    const auto t0 = std::chrono::steady_clock::now();
    switch (phase) {
      case Phase::Full:
        tsph::advance(st);
        break;
      case Phase::Prescribed:
        st.boundary.update(st.exec, t + 0.5 * st.dt, t + st.dt);
        t += st.dt;
        break;
      case Phase::Step1:
        tsph::taylor_step1(st);
        break;
      case Phase::Step2:
        tsph::taylor_step2(st);
        break;
      case Phase::Geometry:
        tsph::update_geometry(st);
        break;
      case Phase::Weights:
        tsph::update_weights(st);
        break;
      case Phase::CheckFinite:
        tsph::check_finite(st);
        break;
      case Phase::Relax:
        tsph::relax_positions(st);
        break;
    }
    Kokkos::fence();
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(dt);
    elapsed += dt;
    ++calls;
  }
  if (phase == Phase::Full || phase == Phase::Step2) tsph::check_finite(st);  // still sane
  const double c = double(calls);
  state.counters["threads"] = double(Space().concurrency());
  state.counters["real"] = n_real;
  state.counters["virtual"] = n_virt;
  state.counters["pairs"] = work.pairs;
  state.counters["particle_steps_per_s"] = n_real * c / elapsed;
  state.counters["s_per_particle_step"] = elapsed / (n_real * c);
  state.counters["pairs_per_s"] = work.pairs * c / elapsed;
  state.counters["GFLOP_per_s"] = work.flops * c / elapsed * 1e-9;
  state.counters["GB_per_s"] = work.bytes * c / elapsed * 1e-9;
  state.counters["flops_per_particle"] = work.flops / n_real;
  state.counters["bytes_per_particle"] = work.bytes / n_real;
}

template <int Dim, class Scalar, bool Moving>
void add(long n, Phase phase) {
  const std::string name = "Step" + std::to_string(Dim) + "D/" +
                           (sizeof(Scalar) == 8 ? "double" : "float") + "/" +
                           (Moving ? "moving" : "fixed") + "/" + phase_name(phase) +
                           "/N:" + std::to_string(n);
  auto* b = benchmark::RegisterBenchmark(name.c_str(), [n, phase](benchmark::State& st) {
    bench<Dim, Scalar, Moving>(st, n, phase);
  });
  b->UseManualTime()->Unit(n >= 100000 ? benchmark::kMillisecond : benchmark::kMicrosecond);
  // N = 10^6 steps take 0.1-1 s: a short minimum keeps the suite to minutes.
  b->MinTime(n >= 1000000 ? 0.3 : 0.1);
}

template <int Dim, class Scalar>
void add_config(long n) {
  for (Phase p : {Phase::Full, Phase::Prescribed, Phase::Step1, Phase::Step2, Phase::Geometry,
                  Phase::Weights, Phase::CheckFinite})
    add<Dim, Scalar, false>(n, p);
  add<Dim, Scalar, true>(n, Phase::Full);
}

// The position relaxation (time.position_relaxation = 0.01; moving particles), 2D double: its
// sweep alone and the full step with it, against Step2D/double/moving/full_step/N:<n>:
//   Relaxed2D/double/moving/<relax|full_step>/N:<n>
void add_relaxed(long n) {
  for (Phase phase : {Phase::Relax, Phase::Full}) {
    const std::string name =
        std::string("Relaxed2D/double/moving/") + phase_name(phase) + "/N:" + std::to_string(n);
    Knobs k;
    k.relaxation = 0.01;
    auto* b = benchmark::RegisterBenchmark(name.c_str(), [n, phase, k](benchmark::State& st) {
      bench<2, double, true>(st, n, phase, k);
    });
    b->UseManualTime()->Unit(n >= 100000 ? benchmark::kMillisecond : benchmark::kMicrosecond);
    b->MinTime(n >= 1000000 ? 0.3 : 0.1);
  }
}

// The knobs, one at a time from the default (2D, double, fixed particles, full step):
//   Knobs2D/double/fixed/<order>/<policy>/N:<n>
void add_knobs(long n) {
  std::vector<Knobs> points;
  for (auto order : {tsph::ParticleOrder::Morton, tsph::ParticleOrder::Layout,
                     tsph::ParticleOrder::Cells, tsph::ParticleOrder::Shuffled})
    points.push_back({order, {}});
  points.push_back({tsph::ParticleOrder::Morton, {tsph::LoopPolicy::Team}});
  for (const Knobs& k : points) {
    const std::string name = "Knobs2D/double/fixed/" + k.name() + "/N:" + std::to_string(n);
    auto* b = benchmark::RegisterBenchmark(name.c_str(), [n, k](benchmark::State& st) {
      bench<2, double, false>(st, n, Phase::Full, k);
    });
    b->UseManualTime()->Unit(n >= 100000 ? benchmark::kMillisecond : benchmark::kMicrosecond);
    b->MinTime(n >= 1000000 ? 0.3 : 0.1);
  }
}

// For scale: the full step on Kokkos Serial (one core, no threading runtime), and the serial
// reference (tests/reference: plain C++ and Eigen, brute-force neighbours) at small N:
//   SerialStep2D/double/fixed/full_step/N:<n>, Reference2D/double/fixed/full_step/N:<n>
void add_serial(long n) {
  const std::string name = "SerialStep2D/double/fixed/full_step/N:" + std::to_string(n);
  auto* b = benchmark::RegisterBenchmark(name.c_str(), [n](benchmark::State& st) {
    bench<2, double, false, Kokkos::Serial>(st, n, Phase::Full);
  });
  b->UseManualTime()->Unit(n >= 100000 ? benchmark::kMillisecond : benchmark::kMicrosecond);
  b->MinTime(0.1);
}

#ifdef TSPH_BENCH_REFERENCE
// One iteration: run_reference for STEPS steps and for 0 steps (its set-up: brute-force
// neighbours and weights, once per call); the difference is the time of STEPS steps.
void bench_reference(benchmark::State& state, long n) {
  constexpr int STEPS = 5;
  const Prepared& p = prepared(2, n, tsph::ParticleOrder::Morton);
  tsph::reference::RefState r;
  const auto& in = p.init;
  for (std::size_t i = 0; i < in.size(); ++i) {
    r.x.push_back({in.x[i], in.y[i]});
    r.v.push_back({in.field[int(tsph::Component::VelocityX)][i],
                   in.field[int(tsph::Component::VelocityY)][i]});
    r.u.push_back({0, 0});
    r.sigma.push_back({in.field[int(tsph::Component::StressXX)][i],
                       in.field[int(tsph::Component::StressYY)][i],
                       in.field[int(tsph::Component::StressXY)][i]});
  }
  r.mass = in.mass;
  r.volume = in.volume;
  tsph::reference::RefMesh mesh;
  mesh.cells = in.mesh.cells;
  mesh.weight = in.mesh.weight;
  double elapsed = 0;
  long calls = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(tsph::reference::run_reference(p.scene, r, mesh, p.dt, 0));
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(tsph::reference::run_reference(p.scene, r, mesh, p.dt, STEPS));
    const auto t2 = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>((t2 - t1) - (t1 - t0)).count();
    state.SetIterationTime(dt > 0 ? dt : 1e-9);
    elapsed += dt;
    calls += STEPS;
  }
  state.counters["real"] = double(in.size());
  state.counters["particle_steps_per_s"] = double(in.size()) * double(calls) / elapsed;
  state.counters["s_per_particle_step"] = elapsed / (double(in.size()) * double(calls));
}

void add_reference(long n) {
  const std::string name = "Reference2D/double/fixed/full_step/N:" + std::to_string(n);
  auto* b = benchmark::RegisterBenchmark(name.c_str(),
                                         [n](benchmark::State& st) { bench_reference(st, n); });
  b->UseManualTime()->Unit(benchmark::kMillisecond);
  b->MinTime(0.1);
}
#endif

const bool registered = [] {
  for (long n : {1000L, 10000L, 100000L, 1000000L}) {
    add_config<2, double>(n);
    add_config<2, float>(n);
  }
  // TSPH_BENCH_LARGE=1 adds N = 10^7 in 2D (for a GPU: bench/gpu/run.sh; about 6 GB).
  if (const char* large = std::getenv("TSPH_BENCH_LARGE"); large && std::string(large) == "1") {
    add_config<2, double>(10000000L);
    add_config<2, float>(10000000L);
  }
  for (long n : {1000L, 10000L, 100000L, 1000000L}) {
    add_config<1, double>(n);
    add_config<1, float>(n);
  }
  for (long n : {1000L, 10000L, 100000L, 1000000L}) add_knobs(n);
  for (long n : {1000L, 10000L, 100000L, 1000000L}) add_relaxed(n);
  for (long n : {1000L, 10000L, 100000L}) add_serial(n);
#ifdef TSPH_BENCH_REFERENCE
  for (long n : {1000L, 10000L}) add_reference(n);
#endif
  return true;
}();

}  // namespace
