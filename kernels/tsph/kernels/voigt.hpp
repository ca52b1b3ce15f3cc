#pragma once
// Names for tensor components and dimension-dependent sizes (docs/method.md §1: Voigt order
// σ = (σ11, σ22, σ12) in 2D; 3D appends σ33, σ23, σ13 after the in-plane components).

namespace tsph {

/// Number of independent components of a symmetric Dim×Dim tensor (1, 3, 6).
constexpr int voigt_size(int dim) {
  return dim * (dim + 1) / 2;
}

/// Voigt component names. 1D uses XX only; 2D XX, YY, XY; 3D all six.
namespace voigt {
constexpr int XX = 0;
constexpr int YY = 1;
constexpr int XY = 2;
constexpr int ZZ = 3;
constexpr int YZ = 4;
constexpr int XZ = 5;
}  // namespace voigt

/// Voigt index of tensor entry (i, j) in dimension Dim.
template <int Dim>
constexpr int voigt_index(int i, int j) {
  if (i == j) {
    if constexpr (Dim == 3) return i == 2 ? voigt::ZZ : i;
    return i;
  }
  const int a = i < j ? i : j, b = i < j ? j : i;
  if (a == 0 && b == 1) return voigt::XY;
  if (a == 1 && b == 2) return voigt::YZ;
  return voigt::XZ;
}

}  // namespace tsph
