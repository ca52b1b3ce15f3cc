#pragma once
// Initial fields for the tests' hand-built scenes.
#include "tsph/scene.hpp"

namespace tsph::testing {

/// c0 + cx x + cy y.
inline SpaceFunction linear(double c0, double cx, double cy) {
  SpaceFunction f;
  f.kind = SpaceFunction::Kind::Linear;
  f.value = c0;
  f.vector = {cx, cy};
  return f;
}

}  // namespace tsph::testing
