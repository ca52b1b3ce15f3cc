#include <gtest/gtest.h>

#include "backends.hpp"
#include "tsph/particle_set.hpp"

namespace {

template <class Exec>
class ParticleSetTest : public ::testing::Test {};
TYPED_TEST_SUITE(ParticleSetTest, tsph::testing::Backends, tsph::testing::BackendName);

template <class Set>
void fill_host(Set& h) {
  for (std::size_t i = 0; i < h.size(); ++i) {
    for (int d = 0; d < Set::dim; ++d) {
      h.position(d)(i) = 10.0 * i + d;
      h.velocity(d)(i) = -1.0 * i - d;
    }
    for (int c = 0; c < Set::stress_components; ++c) h.stress(c)(i) = 100.0 * i + c;
    h.volume()(i) = 0.5 + i;
    h.mass()(i) = 2.0 + i;
    h.group()(i) = int(i % 3) - 1;
  }
}

template <class Exec, int Dim>
void round_trip() {
  using Mem = typename Exec::memory_space;
  tsph::ParticleSet<Dim, double, Mem> p("real", 7);
  EXPECT_EQ(p.size(), 7u);
  EXPECT_EQ(p.position(0).extent(0), 7u);
  EXPECT_EQ(int(tsph::ParticleSet<Dim, double, Mem>::stress_components), Dim * (Dim + 1) / 2);
  // Fresh particles belong to no boundary group.
  auto h0 = p.to_host();
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(h0.group()(i), -1);

  auto h = p.to_host();
  fill_host(h);
  p.copy_from(h);
  auto back = p.to_host();
  for (std::size_t i = 0; i < 7; ++i) {
    for (int d = 0; d < Dim; ++d) {
      EXPECT_EQ(back.position(d)(i), 10.0 * i + d);
      EXPECT_EQ(back.velocity(d)(i), -1.0 * i - d);
    }
    for (int c = 0; c < Dim * (Dim + 1) / 2; ++c) EXPECT_EQ(back.stress(c)(i), 100.0 * i + c);
    EXPECT_EQ(back.volume()(i), 0.5 + i);
    EXPECT_EQ(back.mass()(i), 2.0 + i);
    EXPECT_EQ(back.group()(i), int(i % 3) - 1);
  }
  // Growing keeps the old values and puts new particles in no group; shrinking truncates.
  p.resize(10);
  auto g = p.to_host();
  EXPECT_EQ(g.size(), 10u);
  EXPECT_EQ(g.mass()(6), 8.0);
  for (std::size_t i = 7; i < 10; ++i) EXPECT_EQ(g.group()(i), -1);
  p.resize(3);
  auto s = p.to_host();
  EXPECT_EQ(s.size(), 3u);
  EXPECT_EQ(s.position(0)(2), 20.0);
  p.resize(0);
  EXPECT_EQ(p.size(), 0u);
  EXPECT_EQ(p.to_host().size(), 0u);
}

TYPED_TEST(ParticleSetTest, RoundTrip1D) { round_trip<TypeParam, 1>(); }
TYPED_TEST(ParticleSetTest, RoundTrip2D) { round_trip<TypeParam, 2>(); }
TYPED_TEST(ParticleSetTest, RoundTrip3D) { round_trip<TypeParam, 3>(); }

TYPED_TEST(ParticleSetTest, FloatFieldsAreSeparate) {
  tsph::ParticleSet<2, float, typename TypeParam::memory_space> p("virtual", 4);
  auto h = p.to_host();
  h.velocity(0)(1) = 1.5f;
  h.velocity(1)(1) = -2.5f;
  p.copy_from(h);
  auto b = p.to_host();
  EXPECT_EQ(b.velocity(0)(1), 1.5f);
  EXPECT_EQ(b.velocity(1)(1), -2.5f);
  EXPECT_EQ(b.position(0)(1), 0.0f);
}

}  // namespace
