// Kernel and corrected-operator properties (docs/method.md §2-§3, docs/numerics.md), typed over the
// backends: per-pair weights between a target and a source set (random points, perturbed
// lattices, targets at and near the edge of the source cloud), 1D and 2D, κ = 2.4 and 1.4.
//   - the corrected value (FPM and Shepard) reproduces constants to round-off;
//   - the FPM value reproduces linear fields to round-off;
//   - the corrected gradient, with f_I exact, reproduces the gradient of linear fields;
//   - the plain (uncorrected) gradient does not, so the tests tell the two apart;
//   - the cubic spline integrates to 1, its derivative matches finite differences, it vanishes
//     beyond R; a target with one or no neighbour is reported singular.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "backends.hpp"
#include "tsph/kernels/crack_visibility.hpp"
#include "tsph/kernels/cubic_spline.hpp"
#include "tsph/pair_weights.hpp"

namespace {

template <int Dim>
using Points = std::vector<std::array<double, Dim>>;

/// A point set and the volumes its members carry as sources.
template <int Dim>
struct Cloud {
  Points<Dim> x;
  std::vector<double> volume;
};

/// Lattice of n^Dim points over [0, 1]^Dim with spacing 1/(n−1); interior points jittered by up
/// to `jitter` spacings per axis, boundary points kept on the boundary (a truncated cloud).
template <int Dim>
Cloud<Dim> perturbed_lattice(int n, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  const double dx = 1.0 / (n - 1);
  Cloud<Dim> c;
  const int total = Dim == 1 ? n : n * n;
  for (int k = 0; k < total; ++k) {
    const int i = k % n, j = k / n;
    std::array<double, Dim> p;
    p[0] = i * dx;
    if constexpr (Dim == 2) p[1] = j * dx;
    const bool interior = i > 0 && i < n - 1 && (Dim == 1 || (j > 0 && j < n - 1));
    if (interior)
      for (int d = 0; d < Dim; ++d) p[d] += u(rng) * dx;
    c.x.push_back(p);
    c.volume.push_back(std::pow(dx, Dim));
  }
  return c;
}

/// Targets: `n_random` uniform points in [0, 1]^Dim, plus points on and near the edges and corners
/// of the source cloud (where every neighbourhood is one-sided).
template <int Dim>
Points<Dim> targets_with_edges(int n_random, double dx, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Points<Dim> t;
  for (int k = 0; k < n_random; ++k) {
    std::array<double, Dim> p;
    for (int d = 0; d < Dim; ++d) p[d] = u(rng);
    t.push_back(p);
  }
  const double edge[] = {0.0, 0.2 * dx, 0.5 * dx, 1.0 - 0.3 * dx, 1.0};
  if constexpr (Dim == 1) {
    for (double e : edge) t.push_back({e});
  } else {
    for (double e : edge) {
      t.push_back({e, 0.43});
      t.push_back({0.61, e});
      for (double f : edge) t.push_back({e, f});
    }
  }
  return t;
}

/// Per-pair weights copied back to the host.
template <int Dim>
struct HostWeights {
  std::vector<std::int64_t> off;
  std::vector<int> idx;
  std::vector<double> a;
  std::array<std::vector<double>, Dim> g, big_g;
  tsph::WeightReport report;
};

template <int Dim, class Exec>
HostWeights<Dim> weights(const Points<Dim>& tgt, const Cloud<Dim>& src, double radius,
                         tsph::ValueRule rule) {
  using Mem = typename Exec::memory_space;
  using V = Kokkos::View<double*, Mem>;
  auto upload = [](const Points<Dim>& p) {
    Kokkos::Array<V, Dim> out;
    for (int d = 0; d < Dim; ++d) {
      out[d] = V("tsph::test::points", p.size());
      auto h = Kokkos::create_mirror_view(out[d]);
      for (std::size_t i = 0; i < p.size(); ++i) h(i) = p[i][d];
      Kokkos::deep_copy(out[d], h);
    }
    return out;
  };
  const auto t = upload(tgt), s = upload(src.x);
  V vol("tsph::test::volume", src.x.size());
  {
    auto h = Kokkos::create_mirror_view(vol);
    for (std::size_t i = 0; i < src.x.size(); ++i) h(i) = src.volume[i];
    Kokkos::deep_copy(vol, h);
  }
  tsph::PairWeights<Dim, double, Mem> w;
  HostWeights<Dim> out;
  out.report = tsph::compute_pair_weights<Dim, double>(Exec(), t, tgt.size(), s, vol, src.x.size(),
                                                       radius, rule, w);
  auto copy = [](auto view, auto& vec) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), view);
    vec.assign(h.data(), h.data() + h.extent(0));
  };
  copy(w.list.offsets, out.off);
  copy(w.list.indices, out.idx);
  copy(w.a, out.a);
  for (int d = 0; d < Dim; ++d) {
    copy(w.g[d], out.g[d]);
    copy(w.big_g[d], out.big_g[d]);
  }
  return out;
}

/// A linear field f(x) = c0 + c·x.
template <int Dim>
struct Linear {
  double c0;
  std::array<double, Dim> c;
  double operator()(const std::array<double, Dim>& x) const {
    double f = c0;
    for (int d = 0; d < Dim; ++d) f += c[d] * x[d];
    return f;
  }
};

template <int Dim>
Linear<Dim> some_linear() {
  if constexpr (Dim == 1)
    return {0.7, {-1.9}};
  else
    return {0.7, {-1.9, 3.1}};
}

/// Largest relative errors over the targets of the value Σ a_J f_J and of the gradient
/// Σ g̃_J f_J − f_I G (f_I exact), against the exact f and ∇f = c.
struct Errors {
  double value = 0, gradient = 0;
  std::size_t worst_gradient_target = 0;
};

template <int Dim>
Errors errors(const HostWeights<Dim>& w, const Points<Dim>& tgt, const Cloud<Dim>& src,
              const Linear<Dim>& f) {
  double fscale = 0, cnorm = 0;
  for (const auto& p : src.x) fscale = std::max(fscale, std::abs(f(p)));
  for (int d = 0; d < Dim; ++d) cnorm += f.c[d] * f.c[d];
  cnorm = std::sqrt(cnorm);
  Errors e;
  for (std::size_t t = 0; t < tgt.size(); ++t) {
    double value = 0, grad[Dim] = {};
    for (std::int64_t p = w.off[t]; p < w.off[t + 1]; ++p) {
      const double fj = f(src.x[w.idx[p]]);
      value += w.a[p] * fj;
      for (int d = 0; d < Dim; ++d) grad[d] += w.g[d][p] * fj;
    }
    const double fi = f(tgt[t]);
    double gerr = 0;
    for (int d = 0; d < Dim; ++d) {
      const double err = grad[d] - fi * w.big_g[d][t] - f.c[d];
      gerr += err * err;
    }
    gerr = cnorm > 0 ? std::sqrt(gerr) / cnorm : std::sqrt(gerr);
    e.value = std::max(e.value, std::abs(value - fi) / fscale);
    if (gerr > e.gradient) {
      e.gradient = gerr;
      e.worst_gradient_target = t;
    }
  }
  return e;
}

/// The configurations: (name, source cloud, targets, κ).
template <int Dim>
struct Setup {
  const char* name;
  Cloud<Dim> src;
  Points<Dim> tgt;
  double kappa, dx;
};

template <int Dim>
std::vector<Setup<Dim>> setups() {
  std::vector<Setup<Dim>> s;
  const int n = Dim == 1 ? 21 : 11;
  const double dx = 1.0 / (n - 1);
  // A random cloud: every interior point anywhere within ±0.45 of a spacing (far from a lattice).
  s.push_back({"random-2.4", perturbed_lattice<Dim>(n, 0.45, 11),
               targets_with_edges<Dim>(40, dx, 5), 2.4, dx});
  s.push_back({"perturbed-2.4", perturbed_lattice<Dim>(n, 0.2, 3),
               targets_with_edges<Dim>(40, dx, 6), 2.4, dx});
  if constexpr (Dim == 2)
    s.push_back({"perturbed-1.4", perturbed_lattice<Dim>(n, 0.1, 4),
                 targets_with_edges<Dim>(40, dx, 7), 1.4, dx});
  return s;
}

template <class Exec>
class Kernels : public ::testing::Test {};
TYPED_TEST_SUITE(Kernels, tsph::testing::Backends, tsph::testing::BackendName);

template <int Dim, class Exec>
void corrected_value_reproduces_constants() {
  for (const auto& s : setups<Dim>()) {
    for (auto rule : {tsph::ValueRule::Fpm, tsph::ValueRule::Shepard}) {
      const auto w = weights<Dim, Exec>(s.tgt, s.src, s.kappa * s.dx, rule);
      ASSERT_LT(w.report.singular_target, 0) << s.name;
      Linear<Dim> f{2.5, {}};
      const auto e = errors<Dim>(w, s.tgt, s.src, f);
      EXPECT_LT(e.value, 1e-13) << s.name << (rule == tsph::ValueRule::Fpm ? " FPM" : " Shepard");
      // The gradient of a constant: Σ g̃_J f − f G = 0 exactly up to round-off.
      EXPECT_LT(e.gradient, 1e-12) << s.name;
    }
  }
}

template <int Dim, class Exec>
void fpm_value_and_corrected_gradient_reproduce_linear_fields() {
  const Linear<Dim> f = some_linear<Dim>();
  for (const auto& s : setups<Dim>()) {
    const auto w = weights<Dim, Exec>(s.tgt, s.src, s.kappa * s.dx, tsph::ValueRule::Fpm);
    ASSERT_LT(w.report.singular_target, 0) << s.name;
    // A fallback target uses Shepard, which is not linear-exact: none may occur here.
    ASSERT_EQ(w.report.fpm_fallbacks, 0) << s.name;
    const auto e = errors<Dim>(w, s.tgt, s.src, f);
    EXPECT_LT(e.value, 1e-10) << s.name << ": FPM value of a linear field";
    EXPECT_LT(e.gradient, 1e-10) << s.name << ": corrected gradient of a linear field, target "
                                 << e.worst_gradient_target;
    // Shepard values are not linear-exact at the edges, but the corrected gradient with f_I
    // exact is, whatever the value rule.
    const auto ws = weights<Dim, Exec>(s.tgt, s.src, s.kappa * s.dx, tsph::ValueRule::Shepard);
    const auto es = errors<Dim>(ws, s.tgt, s.src, f);
    EXPECT_LT(es.gradient, 1e-10) << s.name << ": Shepard-rule gradient";
    EXPECT_GT(es.value, 1e-3) << s.name
                              << ": Shepard value at the edges should not be linear-exact";
  }
}

template <int Dim, class Exec>
void plain_gradient_does_not_reproduce_linear_fields() {
  const Linear<Dim> f = some_linear<Dim>();
  for (const auto& s : setups<Dim>()) {
    const auto w = weights<Dim, Exec>(s.tgt, s.src, s.kappa * s.dx, tsph::ValueRule::Plain);
    const auto e = errors<Dim>(w, s.tgt, s.src, f);
    // At an edge the uncorrected gradient sees half a kernel: an O(1) error.
    EXPECT_GT(e.gradient, 0.1) << s.name << ": plain SPH gradient";
    EXPECT_GT(e.value, 1e-3) << s.name << ": plain SPH value";
  }
}

TYPED_TEST(Kernels, CorrectedValueReproducesConstants1D) {
  corrected_value_reproduces_constants<1, TypeParam>();
}
TYPED_TEST(Kernels, CorrectedValueReproducesConstants2D) {
  corrected_value_reproduces_constants<2, TypeParam>();
}
TYPED_TEST(Kernels, LinearFieldsExact1D) {
  fpm_value_and_corrected_gradient_reproduce_linear_fields<1, TypeParam>();
}
TYPED_TEST(Kernels, LinearFieldsExact2D) {
  fpm_value_and_corrected_gradient_reproduce_linear_fields<2, TypeParam>();
}
TYPED_TEST(Kernels, PlainGradientIsNotLinearExact1D) {
  plain_gradient_does_not_reproduce_linear_fields<1, TypeParam>();
}
TYPED_TEST(Kernels, PlainGradientIsNotLinearExact2D) {
  plain_gradient_does_not_reproduce_linear_fields<2, TypeParam>();
}

TYPED_TEST(Kernels, SingularCorrectionIsReported) {
  // 2D: one neighbour gives a rank-1 M, none gives M = 0. Target 0 is regular (a full
  // neighbourhood), so the reported index must be the first bad one, not just "some".
  {
    Cloud<2> src = perturbed_lattice<2>(5, 0.0, 1);  // spacing 0.25
    src.x.push_back({5.0, 5.0});                     // a lone source far away
    src.volume.push_back(0.0625);
    const Points<2> tgt = {{0.5, 0.5}, {5.1, 5.0}, {9.0, 9.0}};  // full, one neighbour, none
    const auto w = weights<2, TypeParam>(tgt, src, 0.6, tsph::ValueRule::Fpm);
    EXPECT_EQ(w.report.singular_target, 1);
    EXPECT_EQ(w.report.singular_neighbours, 1);
    const auto w0 = weights<2, TypeParam>({tgt[0], tgt[2]}, src, 0.6, tsph::ValueRule::Shepard);
    EXPECT_EQ(w0.report.singular_target, 1);
    EXPECT_EQ(w0.report.singular_neighbours, 0);
    // Without correction nothing is inverted, so nothing is reported.
    const auto wp = weights<2, TypeParam>(tgt, src, 0.6, tsph::ValueRule::Plain);
    EXPECT_LT(wp.report.singular_target, 0);
  }
  // 1D: no neighbour, or one neighbour at the target itself (g = 0): M = 0.
  {
    Cloud<1> src = perturbed_lattice<1>(5, 0.0, 1);
    src.x.push_back({5.0});
    src.volume.push_back(0.25);
    const Points<1> tgt = {{0.4}, {9.0}};
    EXPECT_EQ((weights<1, TypeParam>(tgt, src, 0.6, tsph::ValueRule::Fpm).report.singular_target),
              1);
    const Points<1> same = {{0.4}, {5.0}};
    const auto w = weights<1, TypeParam>(same, src, 0.6, tsph::ValueRule::Fpm);
    EXPECT_EQ(w.report.singular_target, 1);
    EXPECT_EQ(w.report.singular_neighbours, 1);
  }
}

// ---- the cubic spline ---------------------------------------------------------------------

TEST(CubicSpline, IntegratesToOne1D) {
  for (double R : {0.3, 1.0, 2.4}) {
    const tsph::CubicSpline<1, double> W(R);
    // Composite Simpson over [−R, R]; the spline is piecewise cubic with breaks at 0, ±R/2, so
    // an even number of panels per piece integrates it exactly.
    const int n = 4000;
    const double h = 2 * R / n;
    double sum = 0;
    for (int i = 0; i <= n; ++i) {
      const double x = -R + i * h;
      const double c = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      sum += c * W.value(std::abs(x));
    }
    EXPECT_NEAR(sum * h / 3, 1.0, 1e-12) << "R = " << R;
  }
}

TEST(CubicSpline, IntegratesToOne2D) {
  for (double R : {0.3, 1.0, 2.4}) {
    const tsph::CubicSpline<2, double> W(R);
    // Radial: ∫ 2πr W(r) dr, Simpson again (the integrand is a polynomial on each piece).
    const int n = 4000;
    const double h = R / n;
    double radial = 0;
    for (int i = 0; i <= n; ++i) {
      const double r = i * h;
      const double c = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      radial += c * 2 * M_PI * r * W.value(r);
    }
    EXPECT_NEAR(radial * h / 3, 1.0, 1e-12) << "R = " << R;
    // Cartesian midpoint sum: independent of the radial form (and of a wrong 2D constant).
    const int m = 800;
    const double a = 2 * R / m;
    double cart = 0;
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        const double x = -R + (i + 0.5) * a, y = -R + (j + 0.5) * a;
        cart += W.value(std::sqrt(x * x + y * y));
      }
    EXPECT_NEAR(cart * a * a, 1.0, 1e-5) << "R = " << R;
  }
}

TEST(CubicSpline, DerivativeMatchesFiniteDifferences) {
  const double R = 1.2, h = R / 2;
  const tsph::CubicSpline<2, double> W(R);
  const double eps = 1e-6;
  for (double q = 0.05; q < 2.0; q += 0.0731) {
    const double r = q * h;
    const double fd = (W.value(r + eps) - W.value(r - eps)) / (2 * eps);  // dW/dr
    const double an = W.dvalue_dxi(r) / h;
    EXPECT_NEAR(an, fd, 1e-7 * std::abs(W.value(0)) / h) << "q = " << q;
  }
  // ∇_I W(|x_J − x_I|) against central differences in x_I, off the axes.
  const double xi[2] = {0.1, -0.2};
  for (const auto& xj :
       std::vector<std::array<double, 2>>{{0.5, 0.1}, {-0.6, 0.3}, {0.2, 0.9}, {0.12, -0.15}}) {
    double dx[2] = {xj[0] - xi[0], xj[1] - xi[1]};
    const double r = std::hypot(dx[0], dx[1]);
    double grad[2];
    W.gradient(dx, r, grad);
    for (int d = 0; d < 2; ++d) {
      double p[2] = {xi[0], xi[1]}, m[2] = {xi[0], xi[1]};
      p[d] += eps;
      m[d] -= eps;
      const double fd = (W.value(std::hypot(xj[0] - p[0], xj[1] - p[1])) -
                         W.value(std::hypot(xj[0] - m[0], xj[1] - m[1]))) /
                        (2 * eps);
      EXPECT_NEAR(grad[d], fd, 1e-7 * W.value(0) / h) << "axis " << d << " r = " << r;
    }
    EXPECT_GT(std::abs(grad[0]) + std::abs(grad[1]), 0) << "r = " << r;
  }
  // At r = 0 the gradient is defined as zero.
  double zero[2] = {0, 0}, g0[2] = {1, 1};
  W.gradient(zero, 0.0, g0);
  EXPECT_EQ(g0[0], 0.0);
  EXPECT_EQ(g0[1], 0.0);
}

TEST(CubicSpline, ZeroBeyondSupport) {
  const double R = 0.37;
  const tsph::CubicSpline<1, double> W1(R);
  const tsph::CubicSpline<2, double> W2(R);
  for (double r : {R, R * (1 + 1e-12), 1.5 * R, 10 * R}) {
    EXPECT_EQ(W1.value(r), 0.0) << r;
    EXPECT_EQ(W2.value(r), 0.0) << r;
    EXPECT_EQ(W1.dvalue_dxi(r), 0.0) << r;
    EXPECT_EQ(W2.dvalue_dxi(r), 0.0) << r;
  }
  EXPECT_GT(W1.value(0.999 * R), 0.0);
  EXPECT_GT(W2.value(0.999 * R), 0.0);
  EXPECT_LT(W2.dvalue_dxi(0.999 * R), 0.0);
}

}  // namespace

// ---- the crack visibility criterion (docs/method.md §5.7)
// ------------------------------------------

// A crack from the mouth A = (0, 2) to the tip B = (5, 2). Pairs that meet the crack's line at
// the tip or the mouth are decided by the geometry, not by the round-off of the crossing: the
// coordinates below are sums and thirds that are not exact in binary (a lattice's centroids).
template <class Scalar>
void check_visibility() {
  tsph::CrackSegment<Scalar> c{0, 2, 5, 2};
  const Scalar dx = Scalar(0.1), third = dx / 3;
  // Straight through the crack behind the tip, and past it ahead of the tip.
  EXPECT_TRUE(c.blocks(Scalar(2.5), Scalar(2) + dx, 0, Scalar(2.5), Scalar(2) - third, 0));
  EXPECT_FALSE(c.blocks(Scalar(5.2), Scalar(2) + dx, 0, Scalar(5.2), Scalar(2) - third, 0));
  // Same side: never blocked.
  EXPECT_FALSE(c.blocks(Scalar(2.5), Scalar(2) + dx, 0, Scalar(2.6), Scalar(2) + third, 0));
  // Through the tip itself, from many inexact positions: at the tip = not through the crack.
  for (int k = 1; k <= 30; ++k) {
    const Scalar a = Scalar(k) * dx / 7, b = Scalar(31 - k) * third / 5;
    // I above, J below, on the line through the tip with slope a / b.
    const Scalar xi = Scalar(5) - b * Scalar(0.5), yi = Scalar(2) + a * Scalar(0.5);
    const Scalar xj = Scalar(5) + b * Scalar(0.5), yj = Scalar(2) - a * Scalar(0.5);
    EXPECT_FALSE(c.blocks(xi, yi, 0, xj, yj, 0)) << "through the tip, k = " << k;
    // The same pair shifted a particle spacing behind the tip goes through the crack.
    EXPECT_TRUE(c.blocks(xi - dx, yi, 0, xj - dx, yj, 0)) << "behind the tip, k = " << k;
    // Through the mouth: through the crack.
    EXPECT_TRUE(c.blocks(xi - 5, yi, 0, xj - 5, yj, 0)) << "through the mouth, k = " << k;
  }
  // Face copies: an upper face particle and a particle below the crack are on opposite sides.
  EXPECT_TRUE(c.blocks(Scalar(2.5), Scalar(2), +1, Scalar(2.5) + third, Scalar(2) - third, 0));
  EXPECT_FALSE(c.blocks(Scalar(2.5), Scalar(2), -1, Scalar(2.5) + third, Scalar(2) - third, 0));
}

TEST(CrackVisibility, DoubleDecidesEndsByGeometry) { check_visibility<double>(); }
TEST(CrackVisibility, FloatDecidesEndsByGeometry) { check_visibility<float>(); }
