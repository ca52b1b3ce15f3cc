#pragma once
// Structure-of-arrays particle buffers: one Kokkos::View per named field.
// The real and the virtual particles of a run are two instances of ParticleSet.
#include <Kokkos_Core.hpp>

#include <cstddef>
#include <string>

#include "tsph/kernels/voigt.hpp"

namespace tsph {

template <int Dim, class Scalar, class MemorySpace>
class ParticleSet {
  static_assert(Dim >= 1 && Dim <= 3, "ParticleSet: Dim must be 1, 2 or 3");

 public:
  static constexpr int dim = Dim;
  static constexpr int stress_components = voigt_size(Dim);
  using scalar_type = Scalar;
  using memory_space = MemorySpace;
  using field_type = Kokkos::View<Scalar*, MemorySpace>;
  using group_type = Kokkos::View<int*, MemorySpace>;
  using host_mirror_type = ParticleSet<Dim, Scalar, Kokkos::HostSpace>;

  ParticleSet() = default;
  explicit ParticleSet(const std::string& name, std::size_t n = 0) : name_(name) { allocate(n); }

  std::size_t size() const { return n_; }
  const std::string& name() const { return name_; }

  /// Resizes every field to n particles, keeping the first min(n, size()) values.
  void resize(std::size_t n) {
    const std::size_t old = n_;
    for (int d = 0; d < Dim; ++d) {
      Kokkos::resize(x_[d], n);
      Kokkos::resize(v_[d], n);
    }
    for (int c = 0; c < stress_components; ++c) Kokkos::resize(s_[c], n);
    Kokkos::resize(volume_, n);
    Kokkos::resize(mass_, n);
    Kokkos::resize(group_, n);
    if (n > old) Kokkos::deep_copy(Kokkos::subview(group_, Kokkos::make_pair(old, n)), -1);
    n_ = n;
  }

  field_type position(int d) const { return x_[d]; }
  field_type velocity(int d) const { return v_[d]; }
  /// Stress component c in Voigt order (tsph::voigt::XX, YY, XY, ...).
  field_type stress(int c) const { return s_[c]; }
  field_type volume() const { return volume_; }
  field_type mass() const { return mass_; }
  /// Boundary-group id of each particle (-1: interior, no prescription).
  group_type group() const { return group_; }

  Kokkos::Array<field_type, Dim> positions() const { return x_; }
  Kokkos::Array<field_type, Dim> velocities() const { return v_; }
  Kokkos::Array<field_type, stress_components> stresses() const { return s_; }

  /// A host copy of every field.
  host_mirror_type to_host() const {
    host_mirror_type h(name_ + "_host", n_);
    h.copy_from(*this);
    return h;
  }

  /// Deep-copies every field of `other` (same size required; resizes when needed).
  template <class OtherSpace>
  void copy_from(const ParticleSet<Dim, Scalar, OtherSpace>& other) {
    if (other.size() != n_) resize(other.size());
    for (int d = 0; d < Dim; ++d) {
      Kokkos::deep_copy(x_[d], other.position(d));
      Kokkos::deep_copy(v_[d], other.velocity(d));
    }
    for (int c = 0; c < stress_components; ++c) Kokkos::deep_copy(s_[c], other.stress(c));
    Kokkos::deep_copy(volume_, other.volume());
    Kokkos::deep_copy(mass_, other.mass());
    Kokkos::deep_copy(group_, other.group());
  }

 private:
  void allocate(std::size_t n) {
    const char* axis[3] = {"x", "y", "z"};
    for (int d = 0; d < Dim; ++d) {
      x_[d] = field_type(name_ + "::position_" + axis[d], n);
      v_[d] = field_type(name_ + "::velocity_" + axis[d], n);
    }
    for (int c = 0; c < stress_components; ++c)
      s_[c] = field_type(name_ + "::stress_" + std::to_string(c), n);
    volume_ = field_type(name_ + "::volume", n);
    mass_ = field_type(name_ + "::mass", n);
    group_ = group_type(name_ + "::group", n);
    Kokkos::deep_copy(group_, -1);
    n_ = n;
  }

  std::string name_ = "particles";
  std::size_t n_ = 0;
  Kokkos::Array<field_type, Dim> x_;
  Kokkos::Array<field_type, Dim> v_;
  Kokkos::Array<field_type, stress_components> s_;
  field_type volume_, mass_;
  group_type group_;
};

}  // namespace tsph
