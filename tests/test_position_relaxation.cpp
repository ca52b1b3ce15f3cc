// The position relaxation's sweep (engine/tsph/position_relaxation.hpp, scene key
// time.position_relaxation), typed over the backends, on a triangulated lattice and a line:
//   - an affine map of the layout (stretch, shear, rotation, translation) is left as it is;
//   - a quadratic displacement is left as it is wherever the particle and its neighbours have
//     point-symmetric neighbourhoods, and moved at the edge (so the test can tell);
//   - particle-scale noise on an affine map is removed, the fraction α per sweep at first;
//   - a prescribed velocity component holds its coordinate;
//   - x and u shift together (the initial layout x − u stays), and any thread count gives the
//     same bits as Serial.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "backends.hpp"
#include "tsph/position_relaxation.hpp"

namespace {

/// A mesh of real particles for the sweep: positions X (initial) and x (current), cells, each
/// particle's group (-1: none) and the groups' masks.
template <int Dim>
struct Layout {
  std::vector<std::array<double, Dim>> X, x;
  std::vector<std::array<int, 3>> cells;
  std::vector<int> group;
  std::vector<int> mask;
  int n = 0;     // per axis
  double h = 0;  // spacing
};

/// n × n lattice of spacing h, every square split along its rising diagonal: each interior
/// particle's cell neighbours are ±e₁, ±e₂, ±(e₁ + e₂), a point-symmetric neighbourhood.
Layout<2> lattice(int n, double h) {
  Layout<2> L;
  L.n = n;
  L.h = h;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) L.X.push_back({i * h, j * h});
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = i + n * j, b = a + 1, c = a + n + 1, d = a + n;
      L.cells.push_back({a, b, c});
      L.cells.push_back({a, c, d});
    }
  L.x = L.X;
  L.group.assign(L.X.size(), -1);
  return L;
}

/// n particles on a line, spacing h (graded by g: spacing h (1 + g·i/n)).
Layout<1> line(int n, double h, double g) {
  Layout<1> L;
  L.n = n;
  L.h = h;
  double p = 0;
  for (int i = 0; i < n; ++i) {
    L.X.push_back({p});
    p += h * (1 + g * i / n);
  }
  for (int i = 0; i + 1 < n; ++i) L.cells.push_back({i, i + 1, -1});
  L.x = L.X;
  L.group.assign(L.X.size(), -1);
  return L;
}

/// L with every current coordinate moved by a random ±1e-3 (seed `seed`).
template <int Dim>
Layout<Dim> jittered(Layout<Dim> L, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-1e-3, 1e-3);
  for (auto& p : L.x)
    for (double& c : p) c += noise(rng);
  return L;
}

/// Φ = Σ_i Σ_j |d_ij − F_i D_ij|² over cell neighbours (D²_min summed), on the host.
template <int Dim>
double phi(const Layout<Dim>& L) {
  const std::size_t N = L.X.size();
  std::vector<std::vector<int>> nb(N);
  for (const auto& c : L.cells)
    for (int q = 0; q <= Dim; ++q)
      for (int r = 0; r <= Dim; ++r)
        if (q != r) nb[c[q]].push_back(c[r]);
  double total = 0;
  for (std::size_t i = 0; i < N; ++i) {
    double A[Dim][Dim] = {}, B[Dim][Dim] = {}, F[Dim][Dim] = {};
    for (int j : nb[i])
      for (int a = 0; a < Dim; ++a)
        for (int b = 0; b < Dim; ++b) {
          A[a][b] += (L.X[j][a] - L.X[i][a]) * (L.X[j][b] - L.X[i][b]);
          B[a][b] += (L.x[j][a] - L.x[i][a]) * (L.X[j][b] - L.X[i][b]);
        }
    if (!tsph::affine_fit<Dim, double>(A, B, F)) continue;
    for (int j : nb[i])
      for (int a = 0; a < Dim; ++a) {
        double r = L.x[j][a] - L.x[i][a];
        for (int b = 0; b < Dim; ++b) r -= F[a][b] * (L.X[j][b] - L.X[i][b]);
        total += r * r;
      }
  }
  return total;
}

/// `sweeps` sweeps of the engine's relaxation on backend ExecSpace; returns the layout with the
/// new positions, and checks that x − u is still X.
template <class ExecSpace, int Dim>
Layout<Dim> relax(Layout<Dim> L, double alpha, int sweeps) {
  using Mem = typename ExecSpace::memory_space;
  using Field = Kokkos::View<double*, Mem>;
  const int N = int(L.X.size());
  Kokkos::Array<Field, Dim> x, u;
  for (int a = 0; a < Dim; ++a) {
    x[a] = Field("x", N);
    u[a] = Field("u", N);
    auto hx = Kokkos::create_mirror_view(x[a]);
    auto hu = Kokkos::create_mirror_view(u[a]);
    for (int i = 0; i < N; ++i) {
      hx(i) = L.x[i][a];
      hu(i) = L.x[i][a] - L.X[i][a];
    }
    Kokkos::deep_copy(x[a], hx);
    Kokkos::deep_copy(u[a], hu);
  }
  Kokkos::View<int* [3], Mem> cells("cells", L.cells.size());
  auto hc = Kokkos::create_mirror_view(cells);
  std::vector<int> count(N + 1, 0);
  for (std::size_t c = 0; c < L.cells.size(); ++c)
    for (int q = 0; q < 3; ++q) {
      hc(c, q) = L.cells[c][q];
      if (q <= Dim) ++count[L.cells[c][q] + 1];
    }
  for (int i = 0; i < N; ++i) count[i + 1] += count[i];
  Kokkos::View<int*, Mem> io("io", N + 1), inc("inc", count[N]), grp("grp", N),
      mask("mask", std::max<std::size_t>(1, L.mask.size()));
  auto hio = Kokkos::create_mirror_view(io);
  auto hinc = Kokkos::create_mirror_view(inc);
  auto hg = Kokkos::create_mirror_view(grp);
  auto hm = Kokkos::create_mirror_view(mask);
  std::vector<int> fill(count.begin(), count.end() - 1);
  for (int i = 0; i <= N; ++i) hio(i) = count[i];
  for (std::size_t c = 0; c < L.cells.size(); ++c)
    for (int q = 0; q <= Dim; ++q) hinc(fill[L.cells[c][q]]++) = int(c);
  for (int i = 0; i < N; ++i) hg(i) = L.group[i];
  for (std::size_t k = 0; k < L.mask.size(); ++k) hm(k) = L.mask[k];
  Kokkos::deep_copy(cells, hc);
  Kokkos::deep_copy(io, hio);
  Kokkos::deep_copy(inc, hinc);
  Kokkos::deep_copy(grp, hg);
  Kokkos::deep_copy(mask, hm);

  tsph::PositionRelaxation<Dim, double, Mem> r;
  r.alpha = alpha;
  for (int s = 0; s < sweeps; ++s) r.apply(ExecSpace(), x, u, cells, io, inc, grp, mask);
  ExecSpace().fence();
  for (int a = 0; a < Dim; ++a) {
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x[a]);
    auto hu = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), u[a]);
    for (int i = 0; i < N; ++i) {
      L.x[i][a] = hx(i);
      EXPECT_NEAR(hx(i) - hu(i), L.X[i][a], 1e-12 * L.h * L.n) << "x − u moved, particle " << i;
    }
  }
  return L;
}

template <int Dim>
double max_shift(const Layout<Dim>& a, const Layout<Dim>& b,
                 const std::vector<bool>* only = nullptr) {
  double m = 0;
  for (std::size_t i = 0; i < a.x.size(); ++i) {
    if (only && !(*only)[i]) continue;
    for (int d = 0; d < Dim; ++d) m = std::max(m, std::abs(a.x[i][d] - b.x[i][d]));
  }
  return m;
}

template <class T>
class PositionRelaxation : public ::testing::Test {};
TYPED_TEST_SUITE(PositionRelaxation, tsph::testing::Backends, tsph::testing::BackendName);

TYPED_TEST(PositionRelaxation, AffineMapsAreLeftAlone) {
  Layout<2> L = lattice(9, 0.1);
  const double c = std::cos(0.7), s = std::sin(0.7);
  const double G[2][2] = {{1.1 * c - 0.3 * s, 0.2 * c - 0.9 * s},
                          {1.1 * s + 0.3 * c, 0.2 * s + 0.9 * c}};
  for (std::size_t i = 0; i < L.X.size(); ++i)
    for (int a = 0; a < 2; ++a)
      L.x[i][a] = 0.37 * (a + 1) + G[a][0] * L.X[i][0] + G[a][1] * L.X[i][1];
  const Layout<2> R = relax<TypeParam>(L, 1.0, 1);
  EXPECT_LT(max_shift(L, R), 1e-14);
  Layout<1> l = line(12, 0.1, 0.5);  // graded
  for (std::size_t i = 0; i < l.X.size(); ++i) l.x[i][0] = -0.2 + 1.3 * l.X[i][0];
  EXPECT_LT(max_shift(l, relax<TypeParam>(l, 1.0, 1)), 1e-14);
}

TYPED_TEST(PositionRelaxation, QuadraticDisplacementIsLeftAloneOnSymmetricNeighbourhoods) {
  Layout<2> L = lattice(11, 0.1);
  // u_a = ½ Σ H_abc X_b X_c, a strain of a few per cent over the lattice.
  const double H[2][2][2] = {{{0.10, -0.04}, {-0.04, 0.06}}, {{0.03, 0.08}, {0.08, -0.05}}};
  std::vector<bool> interior(L.X.size());
  for (std::size_t i = 0; i < L.X.size(); ++i) {
    const int ix = int(i) % L.n, iy = int(i) / L.n;
    interior[i] = ix >= 2 && iy >= 2 && ix <= L.n - 3 && iy <= L.n - 3;
    for (int a = 0; a < 2; ++a) {
      double q = 0;
      for (int b = 0; b < 2; ++b)
        for (int c = 0; c < 2; ++c) q += 0.5 * H[a][b][c] * L.X[i][b] * L.X[i][c];
      L.x[i][a] = L.X[i][a] + q;
    }
  }
  const Layout<2> R = relax<TypeParam>(L, 1.0, 1);
  std::vector<bool> edge(interior.size());
  for (std::size_t i = 0; i < edge.size(); ++i) edge[i] = !interior[i];
  const double inside = max_shift(L, R, &interior), outside = max_shift(L, R, &edge);
  std::cout << "[ measured ] quadratic displacement, one sweep at α = 1: largest shift " << inside
            << " m inside, " << outside << " m at the edge\n";
  EXPECT_LT(inside, 1e-15);
  EXPECT_GT(outside, 1e-6);  // where a neighbourhood is one-sided the sweep does act
  // 1D, uniform spacing: u = ½ k X².
  Layout<1> l = line(12, 0.1, 0.0);
  for (std::size_t i = 0; i < l.X.size(); ++i) l.x[i][0] = l.X[i][0] + 0.05 * l.X[i][0] * l.X[i][0];
  const Layout<1> r = relax<TypeParam>(l, 1.0, 1);
  std::vector<bool> in1(l.X.size(), true);
  in1.front() = in1[1] = in1[l.X.size() - 2] = in1.back() = false;
  EXPECT_LT(max_shift(l, r, &in1), 1e-15);
}

TYPED_TEST(PositionRelaxation, ParticleScaleNoiseIsRemoved) {
  Layout<2> L = lattice(13, 0.1);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-1e-3, 1e-3);
  for (std::size_t i = 0; i < L.X.size(); ++i) {
    L.x[i][0] = 1.02 * L.X[i][0] + 0.01 * L.X[i][1] + noise(rng);
    L.x[i][1] = 0.99 * L.X[i][1] + noise(rng);
  }
  const double phi0 = phi(L);
  const double phi1 = phi(relax<TypeParam>(L, 0.1, 1));
  const double phi20 = phi(relax<TypeParam>(L, 0.5, 20));
  std::cout << "[ measured ] noise of ±1e-2 spacings: Φ after one sweep at α = 0.1 " << phi1 / phi0
            << " of the start, after 20 at α = 0.5 " << phi20 / phi0 << "\n";
  // The residual falls by about the fraction α per sweep, so Φ by about (1 − α)² = 0.81.
  EXPECT_LT(phi1, 0.9 * phi0);
  EXPECT_GT(phi1, 0.7 * phi0);
  EXPECT_LT(phi20, 0.05 * phi0);
  Layout<1> l = line(40, 0.1, 0.3);
  for (auto& p : l.x) p[0] += noise(rng);
  EXPECT_LT(phi(relax<TypeParam>(l, 0.5, 20)), 0.05 * phi(l));
}

TYPED_TEST(PositionRelaxation, PrescribedVelocityHoldsItsCoordinate) {
  Layout<2> L = jittered(lattice(9, 0.1), 3);
  L.mask = {1 << int(tsph::Component::VelocityX)};
  for (std::size_t i = 0; i < L.X.size(); ++i)
    if (i % L.n == 0) L.group[i] = 0;  // the left column: velocity_x prescribed
  const Layout<2> R = relax<TypeParam>(L, 0.5, 1);
  double held = 0, free_y = 0;
  for (std::size_t i = 0; i < L.X.size(); i += L.n) {
    held = std::max(held, std::abs(R.x[i][0] - L.x[i][0]));
    free_y = std::max(free_y, std::abs(R.x[i][1] - L.x[i][1]));
  }
  EXPECT_EQ(held, 0.0);
  EXPECT_GT(free_y, 1e-5);
}

#ifdef KOKKOS_ENABLE_OPENMP
TEST(PositionRelaxationBits, OpenMPGivesSerialsBits) {
  const Layout<2> L = jittered(lattice(15, 0.1), 11);
  const Layout<2> a = relax<Kokkos::Serial>(L, 0.3, 5), b = relax<Kokkos::OpenMP>(L, 0.3, 5);
  EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(a.x[0])));
}
#endif

}  // namespace
