// Writes a known two-frame particle output (7 points in 2D, a scalar, a vector, a 3 × 3 tensor
// with an absent component, an Int64 array and non-finite values) into the directory given on the
// command line, for vtk_readback.py --sample to check with VTK's own reader. The values are exact
// quotients, so Python can recompute them bit for bit.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "tsph/output.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  constexpr int N = 7;
  const double inf = std::numeric_limits<double>::infinity();
  try {
    tsph::PvdIndex index;
    for (int frame = 0; frame < 2; ++frame) {
      tsph::Snapshot s;
      s.dim = 2;
      s.n = N;
      std::vector<double> pressure;
      std::array<std::vector<double>, 3> velocity;  // z left empty: written as 0
      for (int i = 0; i < N; ++i) {
        s.x.push_back((i + 1) / 3.0);
        s.y.push_back(-(i + frame) / 7.0);
        pressure.push_back((1000.0 * i + frame) / 9.0);
        velocity[0].push_back((i + 2) / 11.0);
        velocity[1].push_back(-(i + frame) / 13.0);
      }
      const std::vector<double> special = {
          0.0, -0.0, 1e-310, std::nan(""), inf, -inf, 1.7976931348623157e308};
      s.scalars = {{"pressure", pressure}, {"special", special}};
      s.vectors = {{"velocity", velocity}};
      std::array<std::vector<double>, 9> tensor;  // component k of point i: (9 i + k + frame) / 17
      std::vector<std::int64_t> ids;              // 2^40 + 3 i − frame: beyond a 32-bit int
      for (int k = 0; k < 9; ++k)
        if (k != 5)  // yz left empty: written as 0
          for (int i = 0; i < N; ++i) tensor[k].push_back((9.0 * i + k + frame) / 17.0);
      for (int i = 0; i < N; ++i) ids.push_back((std::int64_t(1) << 40) + 3 * i - frame);
      s.tensors = {{"stress", tensor}};
      s.integers = {{"id", ids}};
      const std::string name = "sample_" + std::to_string(frame) + ".vtp";
      tsph::write_vtp(dir + "/" + name, s);
      index.add(frame * 0.5e-3, name);
    }
    index.write(dir + "/sample.pvd");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "write_sample_vtp: %s\n", e.what());
    return 1;
  }
  return 0;
}
