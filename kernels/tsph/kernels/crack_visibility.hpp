#pragma once
// Visibility criterion for cracks (docs/method.md §5.7): a neighbour pair whose connecting segment
// crosses a crack does not interact.
#include <Kokkos_Core.hpp>

namespace tsph {

/// A straight crack from its mouth A to its tip B.
template <class Scalar>
struct CrackSegment {
  Scalar ax = 0, ay = 0, bx = 0, by = 0;

  /// Twice the signed area of (A, B, P): > 0 on the side of the normal (B − A) turned +90°.
  KOKKOS_INLINE_FUNCTION Scalar orientation(Scalar px, Scalar py) const {
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
  }

  /// True when the segment I–J crosses the crack behind the tip. `face_i`, `face_j` are +1 / −1
  /// for particles that are an upper / lower face copy of this crack (they lie on its line but
  /// belong to one side), 0 otherwise.
  KOKKOS_INLINE_FUNCTION bool blocks(Scalar xi, Scalar yi, int face_i, Scalar xj, Scalar yj,
                                     int face_j) const {
    const Scalar oi = face_i ? Scalar(0) : orientation(xi, yi);
    const Scalar oj = face_j ? Scalar(0) : orientation(xj, yj);
    const int si = face_i ? face_i : (oi > 0) - (oi < 0);
    const int sj = face_j ? face_j : (oj > 0) - (oj < 0);
    if (si * sj >= 0) return false;  // same side, or one of them on the line ahead of the tip
    const Scalar d = oi - oj;
    const Scalar t = d != 0 ? oi / d : Scalar(0);
    const Scalar px = xi + t * (xj - xi), py = yi + t * (yj - yi);
    const Scalar ex = bx - ax, ey = by - ay;
    const Scalar s = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey);
    // Through the crack, not past its tip. Lattice pairs meet the crack's line exactly at the
    // tip (or the mouth): a crossing within END_TOL of the tip is at the tip (the segment
    // touches the crack, it does not cross it), one within END_TOL of the mouth goes through.
    // Round-off in s must not decide them (tests/test_kernels.cpp: CrackVisibility.*).
    // END_TOL, a fraction of the crack's length: far above the round-off of s, far below one
    // particle spacing on any crack the engine can resolve.
    constexpr Scalar END_TOL = sizeof(Scalar) == 4 ? Scalar(1e-5) : Scalar(1e-10);
    return s > -END_TOL && s < 1 - END_TOL;
  }
};

}  // namespace tsph
