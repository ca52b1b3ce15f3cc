// What a scene formula costs against the built-in form it replaces (docs/performance.md,
// "Scene formulas"): one evaluation of a boundary value (a function of t) and of an initial field
// (a function of x, y), built-in sine against the same sine as a muparser formula, and a product
// of sines that only a formula can write. Host only: formulas never run in a kernel (the shared
// main initialises Kokkos all the same, so that every bench_* takes the same flags).
#include <benchmark/benchmark.h>

#include <cmath>

#include "tsph/scene.hpp"

namespace {

tsph::TimeFunction time_sine() {
  tsph::TimeFunction f;
  f.kind = tsph::TimeFunction::Kind::Sine;
  f.value = 2.0;
  f.frequency = 50.0;
  f.phase = 0.5;
  f.offset = -1.0;
  return f;
}

tsph::TimeFunction time_formula(const char* text) {
  tsph::TimeFunction f;
  f.kind = tsph::TimeFunction::Kind::Formula;
  f.formula = tsph::Formula(text, {"t"}, {});
  return f;
}

tsph::SpaceFunction space_sine() {
  tsph::SpaceFunction f;
  f.kind = tsph::SpaceFunction::Kind::Sine;
  f.value = 1e-3;
  f.vector = {2 * M_PI, 3 * M_PI};
  return f;
}

tsph::SpaceFunction space_formula(const char* text) {
  tsph::SpaceFunction f;
  f.kind = tsph::SpaceFunction::Kind::Formula;
  f.formula = tsph::Formula(text, {"x", "y"}, {});
  return f;
}

template <class F>
void run_time(benchmark::State& state, const F& f) {
  double t = 0, sum = 0;
  for (auto _ : state) {
    sum += f(t);
    t += 1e-6;
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}

template <class F>
void run_space(benchmark::State& state, const F& f) {
  double x = 0, sum = 0;
  for (auto _ : state) {
    sum += f(x, 0.5 * x);
    x += 1e-4;
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}

void BM_TimeBuiltinSine(benchmark::State& s) {
  run_time(s, time_sine());
}
void BM_TimeFormulaSine(benchmark::State& s) {
  run_time(s, time_formula("-1 + 2*sin(2*pi*50*t + 0.5)"));
}
void BM_TimeFormulaStep(benchmark::State& s) {
  run_time(s, time_formula("-1e5 * (t < 2e-4)"));
}
void BM_SpaceBuiltinSine(benchmark::State& s) {
  run_space(s, space_sine());
}
void BM_SpaceFormulaSine(benchmark::State& s) {
  run_space(s, space_formula("1e-3*sin(2*pi*x + 3*pi*y)"));
}
void BM_SpaceFormulaProduct(benchmark::State& s) {
  run_space(s, space_formula("1e-3*sin(2*pi*x)*cos(3*pi*y)"));
}

BENCHMARK(BM_TimeBuiltinSine);
BENCHMARK(BM_TimeFormulaSine);
BENCHMARK(BM_TimeFormulaStep);
BENCHMARK(BM_SpaceBuiltinSine);
BENCHMARK(BM_SpaceFormulaSine);
BENCHMARK(BM_SpaceFormulaProduct);

}  // namespace
