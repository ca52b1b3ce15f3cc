#pragma once
// Dynamic stress intensity factor at a crack tip (docs/method.md §9) and tip diagnostics.
// Host-only.
//
// Stress fit: K_app(r) = √(2πr)·σ_nn(tip + r·ahead) on the ligament particles with r in the
// scene's window (metres), least-squares line, K = intercept at r = 0.
// Opening velocity: at the face position nearest to the tip.
// Alternating tip mode, separated from the singular profile (least squares, lattice columns
// c = round(along/Δx) from the tip, Δx the smallest spacing):
//   stress: σ_nn at the real particles within 4Δx of the tip (not the tip, not the faces, where
//   σ_nn is prescribed) fitted by the terms n = 1, 3, 5, 6 of the Williams expansion of mode I
//   (terms 2 and 4 have no σ_nn), Σ a_n r^{n/2−1} f_n(θ), plus A (−1)^c; tip_alt_stress =
//   A / σ_near, σ_near = K/√(2πΔx) the singular term's σ_nn at r = Δx ahead (the near-tip stress).
//   tip_alt_stress_kj = A / (K_J/√(2πΔx)): the same amplitude over the singular stress at r = Δx
//   that the J integral's K gives (below), which does not depend on the near-tip fit.
//   opening: the face opening velocity at the first six face positions behind the tip (r = jΔx)
//   fitted by b1 √r + b3 r^{3/2} + b5 r^{5/2} (the powers of the face displacement of the
//   Williams expansion) plus A (−1)^j; tip_alt_opening = A / (RMS of the smooth part).
//   A smooth field of those forms gives 0 to round-off (tests/test_tip_mode.cpp).
// Domain integral (beyond the paper): the dynamic J integral of a stationary crack in its domain
// form (Moran & Shih 1987) over the virtual cells (the triangles of the real particles, which
// never cross a crack), with the weight q = 1 within window[0] of the tip, falling linearly to 0
// at window[1]:
//   J = ∫_A { [σ_ij u_i,1 − (W + T) δ_1j] q,j + (ρ ü_i u_i,1 − ρ u̇_i u̇_i,1) q } dA,
// axis 1 = `ahead`, W = ½ σ_ij ε_ij, T = ½ ρ u̇·u̇, ü the backward difference of the velocities
// of two consecutive samples (at the first sample, and without a time: ρ ü = ∇·σ of the
// interpolated stress, which the near-tip odd–even mode spoils). Per triangle the displacement,
// velocity, stress and q are the linear interpolants of the vertex values (constant gradients,
// centroid values). A half model (crack faces one-sided) integrates one half: J = 2 J_half.
// K_J = sign(J) √(|J| E'), E' = E/(1 − ν²) in plane strain, E in plane stress (mode I).
#include <cstddef>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "tsph/initial_state.hpp"
#include "tsph/scene.hpp"

namespace tsph {

struct SifSample {
  double k = 0;                 // K (Pa√m)
  double k_normalised = 0;      // K/(σ0√H)
  double fit_residual = 0;      // RMS residual of the line fit, normalised like K
  double opening_velocity = 0;  // at the face position nearest to the tip (m/s): the rate the
                                // faces separate, (v_upper − v_lower)·n (one-sided: twice the
                                // face's velocity away from the symmetry line), > 0 opening
  double k_j = 0;               // K from the domain J integral (Pa√m)
  double k_j_normalised = 0;    // K_J/(σ0√H)
  double tip_alt_stress = 0;    // alternating σ_nn amplitude / near-tip σ_nn (Williams fit)
  double tip_alt_opening = 0;   // alternating opening-velocity amplitude / smooth RMS
  double near_tip_stress = 0;   // σ_near/σ0: the singular term's σ_nn at r = Δx ahead
  double tip_alt_stress_kj = 0;  // the same amplitude / (K_J/√(2πΔx))
};

/// Least-squares amplitude of the alternating part of `f` over `basis` (smooth columns) plus
/// `parity` (±1): returns {A, coefficients of the smooth columns}. Normal equations, partial
/// pivoting; all zeros when singular.
std::vector<double> fit_alternating(const std::vector<std::vector<double>>& basis,
                                    const std::vector<double>& parity, const std::vector<double>& f);
/// Mode-I Williams term n (n ≥ 1) of σ_yy in the tip frame at (ρ = r/Δx, θ), with a_n = 1.
double williams_normal_stress(int n, double rho, double theta);

class SifSampler {
 public:
  SifSampler(const Scene& scene, const InitialState& init);

  /// The real particles whose fields a sample needs (gather them in this order).
  const std::vector<int>& particles() const { return particles_; }
  /// `rows`: per particle of particles(), `stride` values: velocity (2), stress (3), displ. (2).
  /// `t`: the sample's time; samples in time order keep the velocities for ü (see above).
  SifSample evaluate(const std::vector<double>& rows, int stride,
                     double t = std::numeric_limits<double>::quiet_NaN());
  /// The state carried between samples (the previous velocities and time), for checkpoints.
  std::vector<double> state() const;
  void restore(const std::vector<double>& state);

  double t_c() const { return t_c_; }
  std::size_t fit_points() const { return fit_.size(); }
  std::size_t j_cells() const { return cells_.size(); }

 private:
  struct Fields {  // the gathered rows: particle k, field f
    const std::vector<double>& rows;
    int stride;
    double operator()(std::size_t k, int f) const {
      return rows[k * std::size_t(stride) + std::size_t(f)];
    }
  };
  struct Tip {  // what the plans share
    double tol = 0;
    std::map<long, std::vector<int>> behind;  // distance key -> particles behind on the line
  };
  std::size_t add_particle(int i);
  Tip plan_stress_fit(const Scene& scene, const InitialState& init);
  void plan_alternating(const Scene& scene, const InitialState& init, const Tip& tip);
  void plan_j_domain(const Scene& scene, const InitialState& init);
  void fit_stress(const Fields& value, SifSample& s) const;
  double fit_tip_modes(const Fields& value, SifSample& s) const;
  double j_integral(const Fields& value, double t);

  struct Face {
    int upper = -1, lower = -1;  // positions in particles_; lower = -1: one-sided (half model)
  };
  std::vector<int> particles_;
  std::vector<std::pair<std::size_t, double>> fit_;  // (position in particles_, r)
  std::vector<Face> faces_;
  struct Cell {
    int v[3];            // positions in particles_
    double area;         // initial area
    double gx[3], gy[3];  // shape-function gradients of the vertices
    double q[3];         // domain weight at the vertices
  };
  std::vector<Cell> cells_;
  struct AltPoint {
    std::size_t k;       // position in particles_
    double rho, theta;   // r/Δx, angle from `ahead` (towards the body on a one-sided face)
    double parity;       // (−1)^column
  };
  std::vector<AltPoint> alt_stress_;
  std::vector<Face> alt_faces_;  // the first six face positions behind the tip
  std::vector<double> prev_v_;  // velocities (x, y) per particle at prev_t_
  double prev_t_ = std::numeric_limits<double>::quiet_NaN();
  double ahead_x_ = 1, ahead_y_ = 0, density_ = 0, e_prime_ = 0, j_factor_ = 1;
  double dx_ = 0;  // the smallest spacing: the alternating fits' column unit
  int normal_stress_ = 1, normal_axis_ = 1;
  double opening_sign_ = 1;  // n's component along normal_axis_ (±1)
  double body_side_ = 1;  // one-sided faces: +1 when the body lies on the +n side
  double scale_ = 1, t_c_ = 1, o_sigma0_ = 1;
};

/// Freund's K(t)/(σ0√H) for a step load σ0 on a semi-infinite crack (docs/method.md §9), t in t_c.
double freund_normalised(double t_over_tc, double poisson_ratio);

}  // namespace tsph
