#pragma once
// A scene, parsed and validated once (engine/src/scene/) into this typed struct.
// Host-only: no Kokkos here. Units are SI; scene-file keys carry them in their names.
//
// Every scene-file key, with its unit, default and allowed values: docs/scenes.md (kept complete
// by the test docs.scene_keys). The comments below say what each field means to the engine.
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tsph/effects.hpp"
#include "tsph/formula.hpp"

namespace tsph {

enum class MaterialModel { Bar1D, PlaneStress, PlaneStrain };

struct Material {
  MaterialModel model = MaterialModel::Bar1D;
  double youngs_modulus = 0;  // E, Pa
  double poisson_ratio = 0;   // ν
  double density = 0;         // ρ0, kg/m³
  /// Dilatational wave speed: √(E/ρ) in 1D, docs/method.md §1 in 2D.
  double wave_speed() const;
  /// Shear wave speed √(μ/ρ) (0 in 1D).
  double shear_speed() const;
};

enum class ParticleShape { Line, Rectangle, Disk, Polygon };

/// A hole of a polygon body: a polygon (its corners, either orientation) or, when `polygon` is
/// empty, the circle (cx, cy, r).
struct PolygonHole {
  std::vector<std::array<double, 2>> polygon;
  std::array<double, 3> circle{0, 0, 0};
};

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
  // polygon: the outer loop's corners and the holes; origin/size/count hold a bounding box of
  // the lattice of spacing spacing_m, so spacing() is that spacing on both axes
  std::vector<std::array<double, 2>> outline;
  std::vector<PolygonHole> holes;
  // polygon: the real particles from this CSV file (columns x_m, y_m and optionally volume_m2)
  // instead of the loops and the lattice; as written in the scene (Scene::path_of resolves it)
  std::string points_file;
  // polygon: placement = "poisson": the interior by Poisson-disk sampling (seed) instead of the
  // lattice (polygon.cpp)
  bool poisson = false;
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

/// Time function of a prescribed value (docs/method.md §5).
struct TimeFunction {
  enum class Kind { Constant, Step, Table, Sine, Formula };
  Kind kind = Kind::Constant;
  double value = 0;  // Constant: value; Step: value on [from, to); Sine: amplitude
  double from = 0, to = std::numeric_limits<double>::infinity();
  std::vector<std::pair<double, double>> table;  // (t, value), t increasing
  double frequency = 0, phase = 0, offset = 0;
  Formula formula;  // Formula: of t
  double operator()(double t) const;
  bool operator==(const TimeFunction& o) const;
};

/// What an edge whose (n, t) frame turns with the body prescribes in that frame: the host side
/// of a turning boundary kind (boundary/turning_edges.hpp applies it). A kind is its fields here,
/// its keys in scene/boundaries.cpp, and its table and device functions in turning_edges.hpp.
struct TurningFrame {
  /// traction_normal = "outward": σ_nn and σ_nt (default 0: traction-free).
  TimeFunction stress_nn, stress_nt;
  /// velocity = { normal = v }: a wall, v·n = velocity_n(t) and σ_nt = stress_nt; σ_nn is not
  /// prescribed.
  bool wall = false;
  TimeFunction velocity_n;
  /// force_n_per_m = [F_x, F_y]: a force per metre of thickness spread over the group's boundary
  /// length L by the particles' shares of it, i.e. the traction t = F/L held as σ·n = t (σ_nn =
  /// t·n, σ_nt = t·t in each particle's frame). `per_length` = 1/L, set with the initial state.
  bool force = false;
  std::array<TimeFunction, 2> force_n_per_m;
  double per_length = 0;
  bool operator==(const TurningFrame& o) const {
    return stress_nn == o.stress_nn && stress_nt == o.stress_nt && wall == o.wall &&
           velocity_n == o.velocity_n && force == o.force &&
           force_n_per_m[0] == o.force_n_per_m[0] && force_n_per_m[1] == o.force_n_per_m[1] &&
           per_length == o.per_length;
  }
};

/// Spatial function of an initial field.
struct SpaceFunction {
  enum class Kind { Constant, Sine, Linear, Quadratic, Formula };
  Kind kind = Kind::Constant;
  double value = 0;                       // Constant: value; Sine: amplitude; Linear, Quadratic: c0
  std::array<double, 2> vector{0, 0};     // Sine: wavenumber; Linear, Quadratic: (cx, cy)
  std::array<double, 3> second{0, 0, 0};  // Quadratic: (cxx, cxy, cyy)
  double phase = 0;                       // Sine
  Formula formula;                        // Formula: of x (1D) or x, y (2D)
  double operator()(double x, double y) const;
};

/// Which real particles a boundary group holds.
struct Selector {
  enum class Kind { LineX, LineY, Box, Segment, Circle, Point, Loop };
  Kind kind = Kind::LineX;
  std::array<double, 4> a{0, 0, 0, 0};  // LineX/LineY: a[0] = c; Box: x0 y0 x1 y1; Segment: ends;
                                        // Circle: cx cy r; Point: x y
  std::vector<std::array<double, 2>> loop;  // Loop: a closed polygon's corners (a polygon hole)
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
  /// traction_normal = "outward" (or a wall): the normal follows the boundary of the cells and
  /// turns with the body; `turning` says what is prescribed in that frame (traction is true).
  bool outward = false;
  TurningFrame turning;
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

/// The tip filter (docs/method.md §9, the tip mode); see the doc comment above.
struct TipFilterOptions {
  bool enabled = false;
  std::vector<std::array<double, 2>> tips;  // resolved centres
  double radius_spacings = 3;
  int every = 1;
  double strength = 1;
  int order = 2;                  // 2m: f ← f − α(−D)^m f, D = F − I (tip_filter.hpp)
  bool velocity = true, stress = false;
  bool stress_increment = false;  // filter the stress's change over each step (every = 1)
};

/// The crack faces reaching the tip in step 1 (docs/method.md §9); see the doc comment above.
struct TipFacesOptions {
  bool enabled = false;
  std::vector<std::array<double, 2>> tips;   // resolved tips
  std::vector<std::array<double, 2>> ahead;  // per tip: axis unit vector into the ligament
};

struct OutputOptions {
  int probe_every = 1;
  int energy_every = 1;
  int snapshot_every = -1;  // -1 (not given): about 100 frames per run (snapshots_every)
  int guard_every = 10;
  bool progress = true;
  bool virtual_snapshots = true;  // the virtual particles' .vtp beside each real snapshot
};

/// Steps between snapshots of a run of `steps` steps: output.snapshot_every when given (0: the
/// first and last step only), else ⌈steps / 100⌉, so that a run writes about 100 frames.
inline long snapshots_every(const OutputOptions& o, long steps) {
  if (o.snapshot_every >= 0) return o.snapshot_every;
  constexpr long FRAMES = 100;
  return steps > FRAMES ? (steps + FRAMES - 1) / FRAMES : 1;
}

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
  /// The nominal spacing Δx: the smallest lattice spacing over the axes in use, before grading
  /// and jitter (R/rings on a disk). It sets the lengths below; the time step uses the layout's
  /// shortest spacing (InitialState::shortest_spacing).
  double spacing() const;
  /// The kernel's support radius R = κ Δx (m).
  double support_radius() const { return kernel.support_ratio * spacing(); }
  /// The tip filter's radius in metres (radius_spacings · Δx).
  double tip_filter_radius() const { return tip_filter.radius_spacings * spacing(); }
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
