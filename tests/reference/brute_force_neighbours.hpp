#pragma once
// Serial reference neighbour search for tests: every target against every source, plain C++.
#include <array>
#include <cstddef>
#include <vector>

namespace tsph::reference {

template <int Dim>
using Points = std::vector<std::array<double, Dim>>;

/// neighbours[t] = the sources s with |x_t - x_s|^2 <= radius^2, in increasing index order.
/// The squared distance is formed as the engine forms it (sum over axes of (x_s - x_t)^2).
template <int Dim, class Scalar = double>
std::vector<std::vector<int>> brute_force_neighbours(const Points<Dim>& targets,
                                                     const Points<Dim>& sources, double radius) {
  std::vector<std::vector<int>> out(targets.size());
  const Scalar r2 = Scalar(radius) * Scalar(radius);
  for (std::size_t t = 0; t < targets.size(); ++t)
    for (std::size_t s = 0; s < sources.size(); ++s) {
      Scalar d2 = 0;
      for (int d = 0; d < Dim; ++d) {
        const Scalar dx = Scalar(sources[s][d]) - Scalar(targets[t][d]);
        d2 += dx * dx;
      }
      if (d2 <= r2) out[t].push_back(int(s));
    }
  return out;
}

}  // namespace tsph::reference
