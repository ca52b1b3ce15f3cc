#pragma once
// [tip_faces]: behind a crack tip, a virtual cell with the tip as a vertex takes the tip's
// traction on the crack line as the faces' (zero) in its vertex average, not the tip's singular
// value. Planned from the initial positions, which decide "behind the tip" for every mesh the
// run uses (so a resumed or re-triangulated run plans the same); read in step 1.
#include <Kokkos_Core.hpp>

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/kernels/voigt.hpp"
#include "tsph/scene.hpp"

namespace tsph {

template <class Mem>
struct TipFaces {
  Kokkos::View<int*, Mem> slot, zero;  // per cell: the tip's vertex slot (-1: none), the mask
                                       // of the stress components taken as 0 (empty without)
  std::vector<int> face_cells;         // the cells that have a tip slot

  /// Each tip's real particle (the nearest to tip_m, within half a spacing) and the stress
  /// components that are its traction on the crack line.
  void resolve(const Scene& scene, const InitialState& init) {
    const auto& o = scene.tip_faces;
    if (!o.enabled || init.dim != 2) return;
    x0_ = init.x;
    y0_ = init.y;
    for (std::size_t t = 0; t < o.tips.size(); ++t) {
      const auto [best, distance] = nearest_particle(init, o.tips[t]);
      if (!(distance <= 0.5 * scene.spacing()))
        throw std::invalid_argument("tip_faces.tip_m = [" + std::to_string(o.tips[t][0]) + ", " +
                                    std::to_string(o.tips[t][1]) +
                                    "]: no real particle within half a spacing of it (" +
                                    "the nearest is " + std::to_string(distance) + " m away)");
      particle_.push_back(best);
      ahead_.push_back(o.ahead[t]);
      // n ⟂ the crack line: σ_nn and σ_nt are the traction the faces carry (zero).
      zero_bits_.push_back(o.ahead[t][0] != 0 ? (1 << voigt::YY) | (1 << voigt::XY)
                                              : (1 << voigt::XX) | (1 << voigt::XY));
    }
  }

  /// The cells of `mesh` that see a tip as part of the faces: the tip is a vertex and the
  /// centroid (at the initial positions) lies behind it.
  void plan(const Mesh& mesh) {
    const std::size_t nc = particle_.empty() ? 0 : mesh.cells.size();
    slot = Kokkos::View<int*, Mem>("tsph::tip_faces::slot", nc);
    zero = Kokkos::View<int*, Mem>("tsph::tip_faces::zero", nc);
    face_cells.clear();
    if (nc == 0) return;
    auto hs = Kokkos::create_mirror_view(slot);
    auto hz = Kokkos::create_mirror_view(zero);
    for (std::size_t c = 0; c < nc; ++c) {
      hs(c) = -1;
      hz(c) = 0;
      const auto& v = mesh.cells[c];
      const double cx = (x0_[v[0]] + x0_[v[1]] + x0_[v[2]]) / 3;
      const double cy = (y0_[v[0]] + y0_[v[1]] + y0_[v[2]]) / 3;
      for (std::size_t t = 0; t < particle_.size(); ++t) {
        const int p = particle_[t];
        const double along = (cx - x0_[p]) * ahead_[t][0] + (cy - y0_[p]) * ahead_[t][1];
        for (int q = 0; q < 3; ++q) {
          if (v[q] != p || !(along < 0)) continue;
          if (hs(c) >= 0)
            throw std::invalid_argument("tip_faces: two crack tips are vertices of cell " +
                                        std::to_string(c));
          hs(c) = q;
          hz(c) = zero_bits_[t];
          face_cells.push_back(int(c));
        }
      }
    }
    Kokkos::deep_copy(slot, hs);
    Kokkos::deep_copy(zero, hz);
  }

 private:
  std::vector<int> particle_, zero_bits_;
  std::vector<std::array<double, 2>> ahead_;
  std::vector<double> x0_, y0_;
};

}  // namespace tsph
