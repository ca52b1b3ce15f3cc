#pragma once
// The host-side initial state of a scene: real particles from the layout, the virtual cells,
// volumes and masses, initial fields, and the boundary prescriptions (docs/numerics.md).
#include <array>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "tsph/scene.hpp"
#include "tsph/triangulation.hpp"

namespace tsph {

/// The union of the prescriptions of the groups a particle belongs to.
struct BoundaryCombination {
  /// traction_axis of a traction_normal = "outward" edge (scene.hpp): the frame turns with it.
  static constexpr int OUTWARD = 2;
  int mask = 0;             // bit k: Component k prescribed
  int traction_axis = -1;   // normal axis of a traction edge (0: x, 1: y), OUTWARD, -1: none
  std::array<TimeFunction, COMPONENTS> f;
  TurningFrame turning;     // OUTWARD: what the edge prescribes in its (n, t) frame
  std::vector<int> groups;  // indices into Scene::boundaries
  bool prescribes(Component c) const { return mask & (1 << int(c)); }
};

struct InitialState {
  int dim = 1;
  std::vector<double> x, y;                         // positions
  std::array<std::vector<double>, COMPONENTS> field;  // indexed by Component
  std::vector<double> volume, mass;
  std::vector<int> combination;                    // per particle, -1: interior
  std::vector<BoundaryCombination> combinations;
  std::vector<std::size_t> group_sizes;            // per Scene::boundaries entry
  // Particles of an "outward" traction edge: their neighbours along the boundary of the cells,
  // the body on the left going from edge_prev to edge_next (the cells are counter-clockwise);
  // -1 for every other particle. Fixed for the run (re-triangulation keeps particle identity).
  std::vector<int> edge_prev, edge_next;
  /// Where an outward edge's boundary turns by more than 45° (the cosine between two facets'
  /// normals below this) it has a corner: the corner treatment (turning_edges.hpp) and the check
  /// that a corner is held on both sides (initial_state/checks.cpp) use the same bound.
  static constexpr double CORNER_COS = 0.70710678118654752;  // cos 45°
  Mesh mesh;
  // Cracks (docs/method.md §5.7): face = +1 / −1 for the upper / lower copy of a split particle
  // (upper: on the side of the crack normal n = the crack direction turned +90°), 0 otherwise;
  // crack_of = the crack a face particle lies on, -1 otherwise.
  std::vector<int> face, crack_of;
  std::size_t split_particles = 0;
  /// A real particle's index in the layout (after crack splitting, before the memory order of
  /// particles.order): the same particle has the same id whatever the order (output "id").
  std::vector<long> id;
  /// Δx_min of the time step (docs/method.md §7): the nominal spacing (Scene::spacing()) of a
  /// regular lattice, the shortest cell edge of a jittered, graded or disk one.
  double shortest_spacing = 0;
  std::size_t size() const { return x.size(); }
};

/// The real particle nearest to `point` (the first of equals) and its distance; {-1, ∞} if none.
std::pair<int, double> nearest_particle(const InitialState& init, std::array<double, 2> point);

/// Cell measures (1D length, 2D signed area) and real volumes (a share of each incident cell).
std::vector<double> cell_measures(const Mesh& mesh, const std::vector<double>& x,
                                  const std::vector<double>& y);
std::vector<double> real_volumes(const Mesh& mesh, const std::vector<double>& measures,
                                 std::size_t n_real);

/// The real particles of a shape = "disk" layout (scene.hpp): a centre particle and rings
/// k = 1..n at radius kR/n with round(2πk) particles each; all but the outer ring jittered.
void disk_layout(const ParticleLayout& layout, std::vector<double>& x, std::vector<double>& y);

/// Neighbours along the boundary of the cells (2D): for every directed cell edge a → b that no
/// cell has as b → a, next[a] = b and prev[b] = a; -1 off the boundary. Throws SceneError (key
/// `key`) where the boundary pinches (a vertex with two boundary edges leaving it).
void boundary_neighbours(const Mesh& mesh, std::size_t n, std::vector<int>& prev,
                         std::vector<int>& next, const std::string& file, const std::string& key);

/// Builds the initial state, in the scene's particles.order (cell side R = κ Δx_min); throws
/// SceneError for an empty group or conflicting prescriptions.
InitialState build_initial_state(const Scene& scene);

const char* to_string(ParticleOrder o);

/// The real particles a scene's layout asks for, before it is built.
double layout_particle_count(const Scene& scene);
/// The peak memory a run of the scene is expected to take, bytes: about 1000 B per real
/// particle in 1D and 1800 + 260 κ² B in 2D, from the peak resident sizes of runs of 1e6
/// particles (docs/run_folder.md, "Memory").
double estimated_run_bytes(const Scene& scene);
/// The memory this process may use: the machine's, or its cgroup's limit where lower; bytes.
double available_memory_bytes();

/// Renumbers the real particles of `s` into `order` and the cells' vertices with them; the
/// cells are sorted again by vertex index (as delaunay_mesh does), so the virtual particles
/// follow the real ones. Every per-particle array moves; a run is the same up to round-off
/// (sums over neighbours in another order). Returns new_index[old_index].
std::vector<int> reorder_particles(InitialState& s, ParticleOrder order, double cell,
                                   unsigned seed = 1);

}  // namespace tsph
