#pragma once
// The scene file's sections, one parser each (engine/src/scene/*.cpp); parse_document
// (document.cpp) calls them in order.
#include "scene/reader.hpp"

namespace tsph::scene_file {

// body.cpp
Material parse_material(const TableReader& root);
ParticleLayout parse_particles(const TableReader& root, const Material& material);
KernelOptions parse_kernel(const TableReader& root);
TimeOptions parse_time(const TableReader& root);
std::array<SpaceFunction, COMPONENTS> parse_initial(const TableReader& root, int dim);
// boundaries.cpp
Selector parse_selector(const TableReader& group, const ParticleLayout& particles);
std::vector<BoundaryGroup> parse_boundaries(const TableReader& root,
                                            const ParticleLayout& particles);
std::vector<Probe> parse_probes(const TableReader& root, int dim);
// options.cpp
VirtualOptions parse_virtual(const TableReader& root);
OutputOptions parse_output(const TableReader& root);
Effects parse_effects(const TableReader& root);
std::vector<Crack> parse_cracks(const TableReader& root, int dim);
SifOptions parse_sif(const TableReader& root, int dim);
TipFilterOptions parse_tip_filter(const TableReader& root, int dim,
                                  const std::vector<Crack>& cracks, const SifOptions& sif);
TipFacesOptions parse_tip_faces(const TableReader& root, int dim, const KernelOptions& kernel,
                                const std::vector<Crack>& cracks, const SifOptions& sif);
AnalyticReference parse_reference(const TableReader& root, const std::vector<Probe>& probes,
                                  const SifOptions& sif);

}  // namespace tsph::scene_file
