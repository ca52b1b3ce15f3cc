#pragma once
// The strain guard, and the warnings that a scene seems to need an effect it left out (said
// once each, with the measured value).
#include <algorithm>
#include <cmath>

#include "observer.hpp"
#include "tsph/solver/state.hpp"
#include "tsph/stability.hpp"

namespace tsph::detail {

/// Above these the run warns that the scene seems to need moving-particles / jaumann.
constexpr double STRAIN_WARNING = 0.01;              // 1 % strain
constexpr double ROTATION_WARNING_RAD = M_PI / 180;  // 1 degree
/// A small-strain linear elastic run past 100 % strain has blown up, whatever the energy balance
/// says (an unstable mode at a driven edge feeds the boundaries' work as well:
/// tests/test_stability.cpp, OpenEdges).
constexpr double STRAIN_FAILURE = 1.0;

template <class Solver>
class StrainGuard : public Observer<Solver> {
  using Effects = typename Solver::State::Effects;
  static constexpr int Dim = Solver::State::Dim;

 public:
  explicit StrainGuard(const RunContext& run)
      : run_(run),
        any_axis_traction_(std::any_of(run.init.combinations.begin(), run.init.combinations.end(),
                                       [](const BoundaryCombination& c) {
                                         return c.traction_axis == 0 || c.traction_axis == 1;
                                       })) {}

  void check(const Solver& s) override {
    const auto [i, e] = s.most_strained();
    if (e > STRAIN_FAILURE)
      throw RunFailure(
          "runaway strain at step " + std::to_string(s.step_count()) +
          " (t = " + std::to_string(s.time()) + " s): the strain De⁻¹σ reaches " +
          std::to_string(100 * e) + " % at real particle " + std::to_string(i) + " at (" +
          std::to_string(run_.init.x[i]) + ", " + std::to_string(run_.init.y[i]) +
          ") initially, above the " + std::to_string(int(100 * STRAIN_FAILURE)) +
          " % no linear elastic run reaches. " + runaway_advice(run_.scene, run_.courant));
    effect_warnings(s, e);
  }
  // The edge-rotation warning is not carried: a resumed run may say it again.
  void save(Checkpoint& c) const override {
    c.integers["run.warned"] = {warned_strain_, warned_rotation_};
  }
  void restore(const Checkpoint& c) override {
    const auto& warned = c.integer("run.warned");
    warned_strain_ = warned.at(0);
    warned_rotation_ = warned.at(1);
  }

 private:
  void effect_warnings(const Solver& s, double strain) {
    const auto at = [&s]() { return " at step " + std::to_string(s.step_count()); };
    const auto degrees = [](double r) { return std::to_string(r * 180 / M_PI); };
    if (!Effects::moving_particles && !warned_strain_ && strain > STRAIN_WARNING) {
      warned_strain_ = true;
      run_.warnings.push_back("strain reaches " + std::to_string(100 * strain) + " %" + at() +
                              " without the moving-particles effect: the geometric "
                              "nonlinearity is ignored (above " +
                              std::to_string(100 * STRAIN_WARNING) + " %)");
    }
    if (Dim == 2 && !Effects::jaumann && !warned_rotation_) {
      const double r = s.max_rotation();
      if (r > ROTATION_WARNING_RAD) {
        warned_rotation_ = true;
        run_.warnings.push_back("material rotation reaches " + degrees(r) + " degrees" + at() +
                                " without the jaumann effect: stresses are not rotated (above " +
                                degrees(ROTATION_WARNING_RAD) + " degrees)");
      }
    }
    // An axis-aligned traction edge keeps its x/y frame while moving particles turn it: its
    // traction then does work it should not (a traction-free cantilever gains energy).
    if (Dim == 2 && Effects::moving_particles && any_axis_traction_ && !warned_edge_rotation_) {
      const double r = s.max_rotation(true);
      if (r > ROTATION_WARNING_RAD) {
        warned_edge_rotation_ = true;
        run_.warnings.push_back(
            "an axis-aligned traction edge (stress_nn, stress_nt as x/y components) has turned "
            "by " +
            degrees(r) + " degrees" + at() + ": its frame does not turn with it (above " +
            degrees(ROTATION_WARNING_RAD) + " degrees); traction_normal = \"outward\" does");
      }
    }
  }

  const RunContext& run_;
  bool any_axis_traction_;
  bool warned_strain_ = false, warned_rotation_ = false, warned_edge_rotation_ = false;
};

}  // namespace tsph::detail
