#pragma once
// A scene, parsed and validated once (engine/src/scene_toml.cpp) into this typed struct.
// Host-only: no Kokkos here. Units are SI; scene-file keys carry them in their names.
//
// Scene file (TOML), every key with its meaning; [] marks optional keys and their defaults:
//
//   title = "shock bar"                       [""]
//   effects = ["moving-particles", "jaumann"] [[]]   the physics this scene needs (see Effects)
//   allow_unstable = false                    [false] run above the stable Courant number
//   allow_open_edges = false                  [false] run a 2D body with an open edge: a real
//                                             particle on the boundary of the cells held neither
//                                             across nor along an edge (v_n or σ_nn, and v_t or
//                                             σ_nt, prescribed). Every condition is a Dirichlet
//                                             prescription (method.md §5): an edge without one is
//                                             not free but unprescribed, and unstable
//                                             (README, Stability suite); refused unless set
//   precision = "double" | "float"            ["double"] scalar type of the particle fields;
//                                             E², ρ² and c² must be normal numbers of it
//
//   [material]
//   model = "bar" | "plane-stress" | "plane-strain"
//   youngs_modulus_Pa = 80e6                  E > 0
//   poisson_ratio = 0.3                       [0] -1 < ν < 0.5 (ignored by "bar")
//   density_kg_m3 = 2000                      ρ > 0
//
//   [particles]
//   shape = "line" | "rectangle" | "disk"     line: 1D; rectangle, disk: 2D
//   origin_m = [0.0] | [x0, y0]               [zeros]
//   size_m = [L] | [Lx, Ly]                   > 0
//   count = [n] | [nx, ny]                    ≥ 2 each, total ≤ 5e7
//   jitter = 0.0                              [0] random offset of interior particles, fraction
//                                             of the spacing, in [0, 0.45)
//   seed = 1                                  [1] of the jitter
//   order = "morton" | "cells" | "layout"     ["morton"] the particles' order in memory (and in
//           | "shuffled"                      the outputs): Z-order or rows of cells of side R,
//                                             the layout's own (lattice rows), or random (seed);
//                                             measured fastest: morton (README, Benchmarks)
//   grading = 0.0                             [0] graded spacing along x:
//                                             x = x0 + L[ξ + (g/2π) sin 2πξ], |g| < 1
//   disk (instead of origin_m, size_m, count, grading; jitter and seed as above, the outer ring
//   is not jittered): concentric rings, a centre particle and ring k = 1..n at radius k R/n
//   with round(2πk) equally spaced particles (spacing ≈ R/n along and across the rings); the
//   convex polygon of the outer ring is the body, so its Delaunay cells all lie inside r ≤ R.
//   centre_m = [cx, cy]                       [[0, 0]]
//   radius_m = 1.0                            R > 0
//   rings = 10                                n in [1, 4000]; Δx = R/n
//
//   [kernel]
//   support_ratio = 1.2                       κ = R/Δx (R = 2h), method.md §2; ≥ 1.05
//   fi = "linear-exact" | "paper"             ["linear-exact"] f_I of method.md §3
//   correction = true                         [true] corrected kernel and gradient (eqs. 19-20)
//
//   [time]
//   courant = 1.0      or      dt_s = 5e-5    exactly one of them; C = c Δt / Δx_min
//   end_s = 0.02                              ≥ one time step
//   step2_geometry = "start" | "midpoint"     ["start"] the positions step 2's gradients refer
//                                             to, with moving particles: tⁿ (where the step's
//                                             weights are computed), or t^{n+½}, pulled forward
//                                             by F⁻¹ = (I + ½Δt L)⁻¹ (taylor_step.hpp; without
//                                             it a spinning body drifts outward by πΩΔt of its
//                                             radius per revolution)
//   advection = "trapezoid" | "field"         ["trapezoid"] the velocity that moves the real
//                                             particles (and their output displacement):
//                                             "trapezoid", each particle's own ½(vⁿ + vⁿ⁺¹)
//                                             (method.md §6); "field", the velocity field at
//                                             t^{n+½} that step 2's gradients differentiate (the
//                                             linear-exact value f_I of the virtual velocities at
//                                             the particle, prescribed components at t^{n+½}),
//                                             so the positions and the stress see one motion.
//                                             Both are second order; they differ by the part of
//                                             a particle's velocity the virtual particles do not
//                                             carry, which "trapezoid" integrates into the
//                                             positions: a spinning disk's rim drifts outward
//                                             with it (docs/stability/disk_rings.md)
//   position_relaxation = 0.01                [0] α in [0, 1], moving particles only; not in
//                                             method.md: after each step, one sweep that moves
//                                             each real particle by α times the mean over its
//                                             cell neighbours of x_j − x_i − ½(F_i + F_j)(X_j −
//                                             X_i), F the best affine map of the neighbours from
//                                             the initial layout X = x − u: the fraction α of the
//                                             non-affine displacement goes, affine motion stays
//                                             (engine/tsph/position_relaxation.hpp). For a drift
//                                             of the arrangement that no strain records (a
//                                             spinning disk's, docs/stability/disk_rings.md);
//                                             velocities and stresses are not touched
//
//   [initial]                                 [all zero] initial fields, each a spatial function:
//   velocity_x = 0.0 | velocity_y | stress_xx | stress_yy | stress_xy
//     a number (constant),
//     { sine = A, wavenumber_rad_m = [kx(, ky)], phase_rad = 0 }   A sin(k·x + phase)
//     { linear = [c0, cx(, cy)] }                                   c0 + cx x + cy y
//     { quadratic = [c0, cx, cy, cxx, cxy, cyy] }   c0 + cx x + cy y + cxx x² + cxy xy + cyy y²
//                                             (1D: [c0, cx, cxx]); e.g. a disk's steady
//                                             centrifugal stress
//
//   [[boundary]]                              boundary groups (Dirichlet, method.md §5)
//   name = "left"
//   where = { x_m = 0.0 } | { y_m = 2.0 } | { box_m = [x0, y0, x1, y1] } (1D: [x0, x1])
//         | { segment_m = [x0, y0, x1, y1] }
//         | { circle_m = [cx, cy, r] }          particles at distance r from (cx, cy), r > 0
//         each with [tol_m = a quarter of the smallest particle spacing]
//   velocity_x | velocity_y | stress_xx | stress_yy | stress_xy = a time function:
//     a number (constant),
//     { step = v, from_s = 0, to_s = 1e300 }    v on [from, to), 0 elsewhere (method.md §5.8)
//     { table = [[t0, v0], [t1, v1], ...] }     piecewise linear, held constant outside
//     { sine = A, frequency_hz = f, phase_rad = 0, offset = 0 }   offset + A sin(2πft + phase)
//   traction_normal = [nx, ny]                [none] marks a traction edge with this outward
//                                             normal: σ_tt follows the constrained law (§5.4);
//                                             [1, 0], [-1, 0], [0, 1] or [0, -1], refused where
//                                             the group's boundary faces the other axis. A group that
//                                             prescribes σ_nn and σ_nt of an axis edge
//                                             (stress_yy + stress_xy without stress_xx, or
//                                             stress_xx + stress_xy without stress_yy) is a
//                                             traction edge on that axis without it, unless
//                                             its selector is the other axis's line (x_m or a
//                                             vertical segment_m for the first pair)
//   traction_normal = "outward"               a traction edge of any shape whose (n, t) frame
//                                             turns with the body: every particle of the group
//                                             must lie on the boundary of the virtual cells
//                                             (an edge of exactly one cell); its normal is
//                                             recomputed every step from its two neighbours
//                                             along that boundary, n ⟂ (x_next − x_prev), at
//                                             the positions predicted for t^{n+½} and t^{n+1}
//                                             (x + τ v); prescribed in that frame:
//     stress_nn = a time function             [0] σ_nn = n·σ·n (tension positive)
//     stress_nt = a time function             [0] σ_nt = n·σ·t, t = n turned +90°
//                                             (stress_xx/yy/xy are not allowed on such a
//                                             group, nor at a particle it shares with a group
//                                             prescribing them; velocities are); at a corner
//                                             of the boundary the normal bisects the two sides,
//                                             or, where the other side is not such an edge
//                                             (a clamped side), is this side's own
//
//   [[probe]]                                 time series of the fields at the real particle
//                                             nearest to `at_m` (refused farther than the
//                                             longest cell edge: off the body)
//   name = "end"                              no comma, quote or control character (it heads
//                                             the columns of probes.csv)
//   at_m = [1.0] | [x, y]
//
//   [virtual]                                 virtual-particle placement (method.md §6)
//   max_edge_m = 1e300                        [none] drop triangles with a longer edge
//   barriers_m = [[x0, y0, x1, y1], ...]      [none] drop triangles with an edge crossing one
//   min_area_ratio = 1e-3                     [1e-3] re-triangulate below this area / initial
//   max_aspect = 10                           [10] re-triangulate above this aspect ratio
//   cocircular = "alternate" | "both"         ["alternate"] four cocircular particles (a square
//                                             of a lattice): one diagonal, alternating square
//                                             by square, or both triangulations at half weight
//                                             (no period-two structure; twice the cells there;
//                                             the cantilever's fixed-particle beam gains 7 % of
//                                             its energy in 8 periods with it, with no work done:
//                                             docs/stability/step_matrix.md)
//
//   [[crack]]                                 straight cracks (2D; method.md §5.7), axis-aligned
//   mouth_m = [x, y]                          the end on the body's outline (within tol_m)
//   tip_m = [x, y]                            the crack tip, inside the body
//   tol_m = ...                               [a quarter of the smallest spacing] particles
//                                             closer than this to the crack line (behind the
//                                             tip) are split into an upper- and a lower-face copy
//
//   [sif]                                     [none] stress intensity at a crack tip (mode I)
//   tip_m = [x, y]                            the tip
//   ahead = [1, 0]                            unit axis vector from the tip into the ligament
//   tol_m = ...                               [a quarter of the smallest spacing] ligament and
//                                             face particles lie this close to the crack line
//   window_m = [0.2, 0.6]                     [[0.2, 0.6]] r-window of the stress fit, metres:
//                                             the ligament particles with r0 ≤ r < r1 (to
//                                             within 1e-6 Δx, whatever the rounding)
//   every = 1                                 [1] steps between samples
//   sigma0_Pa = 500e6                         load σ0, for K/(σ0√H)
//   height_m = 2.0                            H, for K/(σ0√H) and t_c = H/c_d
//
//   [tip_filter]                              [none] low-pass filter of the real fields near crack
//                                             tips, against the odd–even tip mode (method.md §9):
//                                             every `every` steps, real particles within the radius
//                                             get f ← f + α(r)(f̃ − f), f̃ the linear-exact value of
//                                             the cell-vertex averages (real → virtual → real, the
//                                             1-2-1 filter on a line: it removes the period-2Δx
//                                             component and keeps linear fields), α(r) = strength ·
//                                             ½(1 + cos πr/R); prescribed components are left alone
//   tip_m = [x, y]                            [every [[crack]] tip, else sif.tip_m] the centre
//   radius_spacings = 3                       [3] R in units of the smallest spacing, in (0, 100]
//   every = 1                                 [1] steps between applications
//   strength = 1.0                            [1] α at the tip, in (0, 1]
//   order = 2                                 [2] even, 2 … 16: f ← f − α(−D)^{order/2} f with
//                                             D f = f̃ − f (order 2 is the update above). On a
//                                             line the transfer is 1 − α sin^order(θ/2): the
//                                             period-2Δx component still goes, a smooth field
//                                             changes by O(Δx^order). Above 2: fixed particles
//                                             only (the halo of D's powers is planned once), and
//                                             the stress only with stress_increment (on σ itself
//                                             an edge mode with |−D| > 1 is amplified)
//   fields = "velocity"                       ["velocity"] "velocity", "stress" or "both"
//   stress_increment = false                  [false] filter the stress's change over each step
//                                             (σ ← σ + α(Δ̃σ − Δσ), Δσ = σ − σ at the step's
//                                             start), not the stress itself: what the filter
//                                             takes out is taken once, where filtering σ every
//                                             step smooths the singular profile again and again.
//                                             Needs fields = "stress" or "both" and every = 1
//   side = "all"                              ["all"] "behind": only the particles behind the
//                                             tip ((x − tip)·ahead < −Δx/4: the tip's own column
//                                             and the ligament ahead are left alone). Not a
//                                             treatment of the mode: with the stress filtered it
//                                             inflates the near-tip field and does not converge
//                                             (docs/stability/tip_mode.md, "Behind the tip only")
//   ahead = [1, 0]                            [each [[crack]]'s mouth → tip, else sif.ahead]
//                                             unit vector into the ligament, with side =
//                                             "behind" and tip_m
//
//   [tip_faces]                               [none] the traction-free crack faces reach the
//                                             tip (method.md §9, the tip mode): in step 1 a cell
//                                             that has the tip particle as a vertex and its
//                                             centroid behind the tip (initial positions) takes,
//                                             in its vertex average, the tip's traction
//                                             components on the crack line as 0 (σ_yy, σ_xy for
//                                             a crack along x), as at the face particles; cells
//                                             ahead of the tip see its whole stress. For
//                                             traction-free faces; needs kernel.fi =
//                                             "linear-exact" with the correction (the vertex
//                                             average)
//   tip_m = [x, y]                            [every [[crack]] tip, else sif.tip_m] the tip: the
//                                             real particle nearest to it (within ½ spacing)
//   ahead = [1, 0]                            [each [[crack]]'s mouth → tip, else sif.ahead] axis
//                                             unit vector from the tip into the ligament
//
//   [output]
//   probe_every = 1                           [1] steps between probe samples (0: never)
//   energy_every = 1                          [1] steps between energy samples (0: never)
//   snapshot_every = 0                        [0] steps between VTK snapshots (0: first & last)
//   guard_every = 10                          [10] steps between blow-up checks (NaN/Inf,
//                                             runaway energy, inverted cells; 0: last step only)
//   progress = true                           [true] progress line on a terminal
//
//   [reference]                               [none] analytic solution for `errors` in summary
//   kind = "shock-bar" | "vibrating-bar" | "freund"
//   shock-bar:      velocity_m_s = 10, duration_s = 2.5e-3, probe = "end" (σ history there)
//   vibrating-bar:  amplitude_m_s = 0.1   (v(x,0) = A sin(πx/L), ends fixed; profiles at end)
//   freund:         multiplier = 1 (2 for the half model), window_tc = [1.5, 3.0]
//                   Freund's K(t) for a step load on a semi-infinite crack, needs [sif]
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace tsph {

enum class MaterialModel { Bar1D, PlaneStress, PlaneStrain };

struct Material {
  MaterialModel model = MaterialModel::Bar1D;
  double youngs_modulus = 0;  // E, Pa
  double poisson_ratio = 0;   // ν
  double density = 0;         // ρ0, kg/m³
  /// Dilatational wave speed: √(E/ρ) in 1D, method.md §1 in 2D.
  double wave_speed() const;
  /// Shear wave speed √(μ/ρ) (0 in 1D).
  double shear_speed() const;
};

enum class ParticleShape { Line, Rectangle, Disk };

/// Orders of the real particles in memory (reorder_particles, initial_state.hpp):
///   Layout    as the layout generates them (lattice rows, x fastest);
///   Cells     by cell of a grid of side R (rows of cells, x fastest), then layout order;
///   Morton    by the Z-order (bit-interleaved) index of that grid's cell, then layout order;
///   Shuffled  a random permutation (seed): the worst case for the caches.
enum class ParticleOrder { Layout, Cells, Morton, Shuffled };

struct ParticleLayout {
  ParticleShape shape = ParticleShape::Line;
  std::array<double, 2> origin{0, 0};  // m
  std::array<double, 2> size{1, 0};    // m
  std::array<int, 2> count{2, 1};      // particles per axis (count[1] = 1 for a line)
  double jitter = 0;                   // fraction of the spacing
  unsigned seed = 1;
  double grading = 0;
  ParticleOrder order = ParticleOrder::Morton;
  int rings = 0;  // disk: rings around the centre; origin/size/count hold its bounding square
                  // with count = 2 rings + 1, so spacing() is R/rings on both axes
  int dim() const { return shape == ParticleShape::Line ? 1 : 2; }
  /// Initial spacing along each axis (before grading and jitter).
  double spacing(int axis) const { return size[axis] / (count[axis] - 1); }
};

enum class FiChoice { LinearExact, Paper };

struct KernelOptions {
  double support_ratio = 2.4;  // κ = R/Δx
  FiChoice fi = FiChoice::LinearExact;
  bool correction = true;
};

struct TimeOptions {
  double courant = 0;  // > 0 when given
  double dt = 0;       // s, > 0 when given
  double end = 0;      // s
  bool midpoint_geometry = false;  // step2_geometry = "midpoint"
  bool field_advection = false;    // advection = "field"
  double position_relaxation = 0;  // α in [0, 1]: the non-affine fraction removed per step
};

/// Time function of a prescribed value (method.md §5).
struct TimeFunction {
  enum class Kind { Constant, Step, Table, Sine };
  Kind kind = Kind::Constant;
  double value = 0;  // Constant: value; Step: value on [from, to); Sine: amplitude
  double from = 0, to = std::numeric_limits<double>::infinity();
  std::vector<std::pair<double, double>> table;  // (t, value), t increasing
  double frequency = 0, phase = 0, offset = 0;
  double operator()(double t) const;
  bool operator==(const TimeFunction& o) const;
};

/// Spatial function of an initial field.
struct SpaceFunction {
  enum class Kind { Constant, Sine, Linear, Quadratic };
  Kind kind = Kind::Constant;
  double value = 0;                       // Constant: value; Sine: amplitude; Linear, Quadratic: c0
  std::array<double, 2> vector{0, 0};     // Sine: wavenumber; Linear, Quadratic: (cx, cy)
  std::array<double, 3> second{0, 0, 0};  // Quadratic: (cxx, cxy, cyy)
  double phase = 0;                       // Sine
  double operator()(double x, double y) const;
};

/// Which real particles a boundary group holds.
struct Selector {
  enum class Kind { LineX, LineY, Box, Segment, Circle };
  Kind kind = Kind::LineX;
  std::array<double, 4> a{0, 0, 0, 0};  // LineX/LineY: a[0] = c; Box: x0 y0 x1 y1; Segment: ends;
                                        // Circle: cx cy r
  double tol = -1;                      // < 0: a quarter of the smallest spacing
  /// True when (x, y) is selected, with the tolerance `tol_used` (tol, or the default).
  bool contains(double x, double y, double tol_used) const;
};

/// Prescribable components, in this order everywhere (bit i of a mask = component i).
enum class Component { VelocityX = 0, VelocityY = 1, StressXX = 2, StressYY = 3, StressXY = 4 };
constexpr int COMPONENTS = 5;
const char* component_key(Component c);  // "velocity_x", ...

struct BoundaryGroup {
  std::string name;
  Selector where;
  std::vector<std::pair<Component, TimeFunction>> prescribed;
  bool traction = false;
  std::array<double, 2> normal{0, 0};  // outward unit normal of a traction edge; only its axis
                                       // is used ([0, 1] or [1, 0] when inferred from stresses)
  /// traction_normal = "outward": the normal follows the boundary of the cells and turns with
  /// the body; σ_nn, σ_nt prescribed in that frame (traction is true as well).
  bool outward = false;
  TimeFunction stress_nn, stress_nt;
};

struct Probe {
  std::string name;
  std::array<double, 2> at{0, 0};
};

/// How a quad of four cocircular real particles (Delaunay is not unique there) is split.
enum class Cocircular { Alternate, Both };

struct VirtualOptions {
  Cocircular cocircular = Cocircular::Alternate;
  double max_edge = std::numeric_limits<double>::infinity();
  std::vector<std::array<double, 4>> barriers;
  double min_area_ratio = 1e-3;
  double max_aspect = 10;
};

struct Crack {
  std::array<double, 2> mouth{0, 0}, tip{0, 0};
  double tol = -1;  // < 0: a quarter of the smallest spacing
  /// Unit vector from the mouth to the tip: the direction into the ligament.
  std::array<double, 2> direction() const {
    const double dx = tip[0] - mouth[0], dy = tip[1] - mouth[1], n = std::hypot(dx, dy);
    return {dx / n, dy / n};
  }
};

struct SifOptions {
  bool enabled = false;
  std::array<double, 2> tip{0, 0};
  std::array<double, 2> ahead{1, 0};
  double tol = -1;
  std::array<double, 2> window{0.2, 0.6};
  int every = 1;
  double sigma0 = 1;
  double height = 1;
};

/// The tip filter (method.md §9, the tip mode); see the doc comment above.
struct TipFilterOptions {
  bool enabled = false;
  std::vector<std::array<double, 2>> tips;  // resolved centres
  double radius_spacings = 3;
  int every = 1;
  double strength = 1;
  int order = 2;                  // 2m: f ← f − α(−D)^m f, D = F − I (tip_filter.hpp)
  bool velocity = true, stress = false;
  bool stress_increment = false;  // filter the stress's change over each step (every = 1)
  bool behind_only = false;       // side = "behind": only particles behind the tip
  std::vector<std::array<double, 2>> ahead;  // behind_only: per tip, into the ligament; else empty
};

/// The crack faces reaching the tip in step 1 (method.md §9); see the doc comment above.
struct TipFacesOptions {
  bool enabled = false;
  std::vector<std::array<double, 2>> tips;   // resolved tips
  std::vector<std::array<double, 2>> ahead;  // per tip: axis unit vector into the ligament
};

struct OutputOptions {
  int probe_every = 1;
  int energy_every = 1;
  int snapshot_every = 0;
  int guard_every = 10;
  bool progress = true;
};

struct Effects {
  bool moving_particles = false;
  bool jaumann = false;
};

struct AnalyticReference {
  enum class Kind { None, ShockBar, VibratingBar, Freund };
  Kind kind = Kind::None;
  double velocity = 0;   // shock-bar v0, m/s
  double duration = 0;   // shock-bar pulse, s
  std::string probe;     // shock-bar probe name
  double amplitude = 0;  // vibrating-bar v0, m/s
  double multiplier = 1;                  // freund: exact K = multiplier × Freund(σ0)
  std::array<double, 2> window_tc{1.5, 3.0};  // freund: t/t_c range of the error norm
};

enum class Precision { Double, Float };

struct Scene {
  std::string file;  // where it was read from ("" when built in code)
  std::string title;
  Material material;
  ParticleLayout particles;
  KernelOptions kernel;
  TimeOptions time;
  std::array<SpaceFunction, COMPONENTS> initial;  // indexed by Component
  std::vector<BoundaryGroup> boundaries;
  std::vector<Probe> probes;
  VirtualOptions virtuals;
  std::vector<Crack> cracks;
  SifOptions sif;
  TipFilterOptions tip_filter;
  TipFacesOptions tip_faces;
  OutputOptions output;
  Effects effects;
  bool allow_unstable = false;
  bool allow_open_edges = false;
  Precision precision = Precision::Double;
  AnalyticReference reference;
  /// Line of each key in the scene file ("material.density_kg_m3", "boundary[2]",
  /// "boundary.left", "probe[0].at_m", ...), for errors found after parsing; absent: 0.
  std::map<std::string, int> lines;

  int dim() const { return particles.dim(); }
  /// Smallest initial spacing over the axes in use (before grading and jitter).
  double min_spacing() const;
  /// The tip filter's radius R in metres (radius_spacings · the smallest spacing).
  double tip_filter_radius() const { return tip_filter.radius_spacings * min_spacing(); }
  /// The line of `key`, or of the nearest enclosing key that has one ("a.b.c", then "a.b",
  /// then "a"); 0 when none has.
  int line_of(const std::string& key) const;
};

/// Error in a scene: file, line (0 when unknown), key, and what was expected.
struct SceneError : std::runtime_error {
  SceneError(const std::string& file, int line, const std::string& key, const std::string& what);
  std::string file, key;
  int line;
};

/// Parses and validates a scene file; `overrides` are "dotted.key=value" strings (--set),
/// applied before validation through the same path. Throws SceneError.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
/// Same, from TOML text (`name` stands for the file in messages).
Scene parse_scene(const std::string& toml_text, const std::string& name,
                  const std::vector<std::string>& overrides = {});
/// The bytes of a scene file, read once (regular files, pipes, FIFOs, /dev/stdin), at most
/// MAX_SCENE_BYTES; a FIFO that no writer opens within FIFO_WAIT_S is refused. Throws SceneError.
std::string read_scene_text(const std::string& path);
/// Seconds read_scene_text waits for a writer on a FIFO.
constexpr int FIFO_WAIT_S = 10;

}  // namespace tsph
