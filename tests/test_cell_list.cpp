#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "backends.hpp"
#include "reference/brute_force_neighbours.hpp"
#include "tsph/cell_list.hpp"

namespace {

using tsph::reference::Points;

template <class Exec>
class CellListTest : public ::testing::Test {};
TYPED_TEST_SUITE(CellListTest, tsph::testing::Backends, tsph::testing::BackendName);

template <int Dim, class Mem>
Kokkos::Array<Kokkos::View<double*, Mem>, Dim> to_views(const Points<Dim>& p) {
  Kokkos::Array<Kokkos::View<double*, Mem>, Dim> v;
  for (int d = 0; d < Dim; ++d) {
    v[d] = Kokkos::View<double*, Mem>("x", p.size());
    auto h = Kokkos::create_mirror_view(v[d]);
    for (std::size_t i = 0; i < p.size(); ++i) h(i) = p[i][d];
    Kokkos::deep_copy(v[d], h);
  }
  return v;
}

template <class Exec, int Dim>
std::vector<std::vector<int>> engine_lists(const Points<Dim>& targets, const Points<Dim>& sources,
                                           double radius, std::size_t* pairs = nullptr) {
  using Mem = typename Exec::memory_space;
  auto list = tsph::find_neighbours<Dim, double>(Exec(), to_views<Dim, Mem>(targets),
                                                 targets.size(), to_views<Dim, Mem>(sources),
                                                 sources.size(), radius);
  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), list.offsets);
  auto idx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), list.indices);
  std::vector<std::vector<int>> out(targets.size());
  for (std::size_t t = 0; t < targets.size(); ++t)
    for (auto k = off(t); k < off(t + 1); ++k) out[t].push_back(idx(k));
  if (pairs) *pairs = list.pairs();
  return out;
}

/// Engine lists equal the brute-force lists as sets, and hold no duplicates.
template <class Exec, int Dim>
void expect_same_sets(const Points<Dim>& targets, const Points<Dim>& sources, double radius) {
  std::size_t pairs = 0;
  auto got = engine_lists<Exec, Dim>(targets, sources, radius, &pairs);
  auto want = tsph::reference::brute_force_neighbours<Dim>(targets, sources, radius);
  std::size_t want_pairs = 0;
  for (std::size_t t = 0; t < targets.size(); ++t) {
    auto g = got[t];
    std::sort(g.begin(), g.end());
    EXPECT_EQ(std::adjacent_find(g.begin(), g.end()), g.end()) << "duplicate at target " << t;
    ASSERT_EQ(g, want[t]) << "target " << t;
    want_pairs += want[t].size();
  }
  EXPECT_EQ(pairs, want_pairs);
}

template <int Dim>
Points<Dim> random_points(std::size_t n, double lo, double hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  Points<Dim> p(n);
  for (auto& x : p)
    for (int d = 0; d < Dim; ++d) x[d] = u(rng);
  return p;
}

template <int Dim>
Points<Dim> lattice(int n_per_axis, double spacing) {
  Points<Dim> p;
  int total = 1;
  for (int d = 0; d < Dim; ++d) total *= n_per_axis;
  for (int i = 0; i < total; ++i) {
    std::array<double, Dim> x;
    int r = i;
    for (int d = 0; d < Dim; ++d) {
      x[d] = spacing * (r % n_per_axis);
      r /= n_per_axis;
    }
    p.push_back(x);
  }
  return p;
}

TYPED_TEST(CellListTest, RandomPoints1D) {
  expect_same_sets<TypeParam, 1>(random_points<1>(300, 0, 1, 1), random_points<1>(500, 0, 1, 2),
                                 0.013);
}
TYPED_TEST(CellListTest, RandomPoints2D) {
  expect_same_sets<TypeParam, 2>(random_points<2>(400, 0, 1, 3), random_points<2>(700, 0, 1, 4),
                                 0.07);
}
TYPED_TEST(CellListTest, RandomPoints3D) {
  expect_same_sets<TypeParam, 3>(random_points<3>(300, 0, 1, 5), random_points<3>(600, 0, 1, 6),
                                 0.15);
}

// Spacing 0.25 is exact in binary: lattice points lie exactly on cell faces (cell side = radius)
// and pairs sit exactly at the radius.
TYPED_TEST(CellListTest, LatticeOnCellFacesAndAtRadius2D) {
  auto p = lattice<2>(9, 0.25);
  expect_same_sets<TypeParam, 2>(p, p, 0.25);
  expect_same_sets<TypeParam, 2>(p, p, 0.5);
  auto got = engine_lists<TypeParam, 2>(p, p, 0.25);
  EXPECT_EQ(got[40].size(), 5u);  // interior point: itself and its 4 axis neighbours at r = R
}
TYPED_TEST(CellListTest, LatticeOnCellFacesAndAtRadius3D) {
  auto p = lattice<3>(5, 0.25);
  expect_same_sets<TypeParam, 3>(p, p, 0.25);
}
TYPED_TEST(CellListTest, LatticeAtRadius1D) {
  auto p = lattice<1>(33, 0.125);
  expect_same_sets<TypeParam, 1>(p, p, 0.125);
  expect_same_sets<TypeParam, 1>(p, p, 0.25);
}

TYPED_TEST(CellListTest, StronglyNonUniformDensity) {
  // A dense cluster (1e-4 wide) inside a sparse cloud: most cells empty, one overfull.
  auto sparse = random_points<2>(200, 0, 100, 7);
  auto dense = random_points<2>(400, 50, 50.0001, 8);
  Points<2> src = sparse;
  src.insert(src.end(), dense.begin(), dense.end());
  expect_same_sets<TypeParam, 2>(src, src, 3.0);
  expect_same_sets<TypeParam, 2>(src, src, 0.00005);
}

TYPED_TEST(CellListTest, ZeroAndOneSource) {
  auto targets = random_points<2>(20, 0, 1, 9);
  expect_same_sets<TypeParam, 2>(targets, Points<2>{}, 0.3);
  expect_same_sets<TypeParam, 2>(targets, Points<2>{{0.5, 0.5}}, 0.3);
  expect_same_sets<TypeParam, 2>(Points<2>{}, targets, 0.3);
}

TYPED_TEST(CellListTest, AllSourcesInOneCell) {
  auto src = random_points<2>(100, 0.4, 0.41, 10);
  expect_same_sets<TypeParam, 2>(random_points<2>(50, 0, 1, 11), src, 0.5);
  auto same = Points<2>(30, {0.3, 0.3});  // coincident points
  expect_same_sets<TypeParam, 2>(same, same, 0.1);
}

TYPED_TEST(CellListTest, TargetsOutsideSourceBox) {
  auto src = random_points<2>(300, 0, 1, 12);
  auto targets = random_points<2>(300, -2, 3, 13);
  expect_same_sets<TypeParam, 2>(targets, src, 0.2);
  expect_same_sets<TypeParam, 3>(random_points<3>(100, -1, 2, 14), random_points<3>(200, 0, 1, 15),
                                 0.3);
}

TYPED_TEST(CellListTest, FixedOrderAndBoundedCells) {
  auto src = random_points<2>(1000, 0, 1, 16);
  auto a = engine_lists<TypeParam, 2>(src, src, 0.05);
  auto b = engine_lists<TypeParam, 2>(src, src, 0.05);
  EXPECT_EQ(a, b);
  // The same lists on the Serial backend, order included.
  auto s = engine_lists<Kokkos::Serial, 2>(src, src, 0.05);
  EXPECT_EQ(a, s);
  // A sparse cloud with a tiny radius must not allocate a cell per radius^2.
  using Mem = typename TypeParam::memory_space;
  auto far = random_points<2>(100, 0, 1e6, 17);
  tsph::CellList<2, double, TypeParam> cells;
  cells.build(TypeParam(), to_views<2, Mem>(far), far.size(), 1e-3);
  EXPECT_LE(cells.cells(), 200u);
  EXPECT_GE(cells.cell_size(), 1e-3);
}

TYPED_TEST(CellListTest, RejectsBadRadius) {
  using Mem = typename TypeParam::memory_space;
  auto src = random_points<2>(10, 0, 1, 18);
  tsph::CellList<2, double, TypeParam> cells;
  EXPECT_THROW(cells.build(TypeParam(), to_views<2, Mem>(src), src.size(), 0.0),
               std::invalid_argument);
  EXPECT_THROW(cells.build(TypeParam(), to_views<2, Mem>(src), src.size(), -1.0),
               std::invalid_argument);
}

}  // namespace
