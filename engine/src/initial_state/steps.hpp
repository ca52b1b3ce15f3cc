#pragma once
// The steps of build_initial_state (build.cpp), each in the file named after it.
#include <string>
#include <vector>

#include "tsph/initial_state.hpp"

namespace tsph::detail {

/// 2D: snaps the particles on each crack line onto it, triangulates with the cracks as
/// barriers and splits the particles behind each tip into an upper and a lower copy, the cells
/// on the lower side taking the copy (docs/method.md §5.7). Sets s.mesh, s.face, s.crack_of.
void split_cracks(const Scene& scene, InitialState& s);

/// shape = "polygon" (polygon.cpp): the particles along the loops and on the lattice inside, and
/// the cells of the constrained triangulation restricted to the body; refuses (SceneError) an
/// outline or hole that crosses itself, a hole outside the outline or across another.
void polygon_layout(const Scene& scene, InitialState& s);

/// particles.points_file (points_file.cpp): the particles as read, each one's line in the file,
/// and their volumes where the file has a volume_m2 column (else empty).
struct PointsFile {
  std::vector<double> x, y, volume;
  std::vector<int> line;
};
/// Reads the scene's points_file; throws SceneError naming the CSV file and line.
PointsFile read_points_file(const Scene& scene);
/// The points_file's path: as written if absolute, else from the scene file's folder.
std::string points_file_path(const Scene& scene);

/// The scene's boundary groups and, after them, one traction-free group per crack's faces.
std::vector<BoundaryGroup> boundary_groups(const Scene& scene);
/// Each particle's combination of the groups that select it (the union of their
/// prescriptions, §5.6), and the prescribed initial values; throws SceneError for conflicting
/// prescriptions or a group that selects no particle.
void assign_combinations(const Scene& scene, const std::vector<BoundaryGroup>& groups,
                         InitialState& s);
/// The neighbours along the boundary of the cells of every particle of an "outward" edge.
void link_outward_edges(const Scene& scene, const std::vector<BoundaryGroup>& groups,
                        InitialState& s);

// What build_initial_state refuses, each a SceneError naming the key.
void check_tip_faces(const Scene& scene, const InitialState& s);
void check_traction_normals(const Scene& scene, const InitialState& s);
void check_cell_aspect(const Scene& scene, const InitialState& s);
void check_tip_filter(const Scene& scene, const InitialState& s);
void check_edges_held(const Scene& scene, const InitialState& s);
void check_probes_on_body(const Scene& scene, const InitialState& s);

}  // namespace tsph::detail
