// Scene sections: [material], [particles], [kernel], [time], [initial].
#include "scene/reader.hpp"
#include "scene/sections.hpp"

namespace tsph::scene_file {

// ---- Sections ----------------------------------------------------------------------------------

namespace {

/// An array of [x, y] points at key k of r (at least `least` of them).
std::vector<std::array<double, 2>> points(const Context& c, const toml::node& n,
                                          const std::string& key, std::size_t least) {
  const toml::array& a = to_array(c, n, key);
  if (a.size() < least)
    c.fail(&n, key,
           "must have at least " + std::to_string(least) + " [x, y] corners, got " +
               std::to_string(a.size()));
  std::vector<std::array<double, 2>> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto xy = to_numbers(c, a[i], indexed(key, i), 2, " ([x, y] in m)");
    out.push_back({xy[0], xy[1]});
  }
  return out;
}

/// shape = "polygon": outline_m, holes, spacing_m. The geometry (a simple outline, holes inside
/// it and apart) is checked where the particles are placed (initial_state/polygon.cpp).
void parse_polygon(const TableReader& r, ParticleLayout& p) {
  const Context& c = r.context();
  if (r.has("points_file")) {
    p.points_file = r.string("points_file");
    if (p.points_file.empty()) r.fail("points_file", "must name a CSV file, got \"\"");
    if (r.has("jitter"))
      r.fail("jitter", "is not applied to the particles of a points_file (they are as read)");
    if (r.has("placement"))
      r.fail("placement", "places the particles inside; a points_file gives them all");
  }
  if (r.has("placement")) {
    const std::string placement = r.string("placement");
    if (placement != "lattice" && placement != "poisson")
      r.fail("placement", "must be \"lattice\" or \"poisson\", got " + quoted(placement));
    p.poisson = placement == "poisson";
    if (p.poisson && r.has("jitter"))
      r.fail("jitter", "moves a lattice's points; placement = \"poisson\" has no lattice");
  }
  for (const char* k : {"origin_m", "size_m", "count", "grading", "centre_m", "radius_m", "rings"})
    if (r.has(k))
      r.fail(k, "is not used by shape = \"polygon\" (it takes outline_m, holes and spacing_m)");
  p.outline = points(c, r.required("outline_m"), r.key("outline_m"), 3);
  const auto hole_tables = r.tables("holes");
  for (std::size_t h = 0; h < hole_tables.size(); ++h) {
    const toml::table* t = hole_tables[h];
    const std::string key = indexed(r.key("holes"), h);
    const TableReader hr(c, *t, key, {"polygon_m", "circle_m"});
    const std::string form =
        hr.only_one_of({"polygon_m", "circle_m"},
                       "a hole: { polygon_m = [[x, y], ...] } or { circle_m = [cx, cy, r] }", *t);
    PolygonHole hole;
    if (form == "polygon_m") {
      hole.polygon = points(c, hr.required("polygon_m"), hr.key("polygon_m"), 3);
    } else {
      const auto v = hr.numbers("circle_m", 3, " ([cx, cy, r] in m)");
      if (!(v[2] > 0)) hr.fail_element("circle_m", 2, "must be > 0 (the radius), got " + fmt(v[2]));
      hole.circle = {v[0], v[1], v[2]};
    }
    p.holes.push_back(hole);
  }
  const double h = r.number("spacing_m");
  double x0 = INF, y0 = INF, x1 = -INF, y1 = -INF;
  for (const auto& q : p.outline) {
    x0 = std::min(x0, q[0]);
    x1 = std::max(x1, q[0]);
    y0 = std::min(y0, q[1]);
    y1 = std::max(y1, q[1]);
  }
  if (!(x1 > x0 && y1 > y0)) r.fail("outline_m", "encloses no area (its corners are on a line)");
  const double extent = std::max(x1 - x0, y1 - y0);
  if (!(h > 0) || !(h <= extent))
    r.fail("spacing_m",
           "must be in (0, " + fmt(extent) + "] (the outline's extent), got " + fmt(h));
  // The lattice's bounding box (Scene::spacing() = spacing_m) and a bound on the count.
  const double nx = std::ceil((x1 - x0) / h) + 1, ny = std::ceil((y1 - y0) / h) + 1;
  if (nx * ny > MAX_PARTICLES)
    r.fail("spacing_m", "gives more than the 5e7 particles a scene may have");
  p.origin = {x0, y0};
  p.count = {int(nx), int(ny)};
  p.size = {(nx - 1) * h, (ny - 1) * h};
}

}  // namespace

Material parse_material(const TableReader& root) {
  const TableReader r(root.context(), root.subtable("material"), "material",
                      {"model", "youngs_modulus_Pa", "poisson_ratio", "density_kg_m3"});
  Material m;
  const std::string model = r.string("model");
  if (model == "bar")
    m.model = MaterialModel::Bar1D;
  else if (model == "plane-stress")
    m.model = MaterialModel::PlaneStress;
  else if (model == "plane-strain")
    m.model = MaterialModel::PlaneStrain;
  else
    r.fail("model", "must be \"bar\", \"plane-stress\" or \"plane-strain\", got " + quoted(model));
  m.youngs_modulus = r.number("youngs_modulus_Pa");
  if (!(m.youngs_modulus > 0))
    r.fail("youngs_modulus_Pa", "must be > 0, got " + fmt(m.youngs_modulus));
  m.poisson_ratio = r.number("poisson_ratio", 0.0);
  if (m.model != MaterialModel::Bar1D && !(m.poisson_ratio > -1 && m.poisson_ratio < 0.5))
    r.fail("poisson_ratio", "must be in (-1, 0.5) for " + model + ", got " + fmt(m.poisson_ratio));
  m.density = r.number("density_kg_m3");
  if (!(m.density > 0)) r.fail("density_kg_m3", "must be > 0, got " + fmt(m.density));
  return m;
}

ParticleLayout parse_particles(const TableReader& root, const Material& material) {
  const Context& c = root.context();
  const TableReader r(
      c, root.subtable("particles"), "particles",
      {"shape", "origin_m", "size_m", "count", "jitter", "seed", "grading", "centre_m", "radius_m",
       "rings", "order", "outline_m", "holes", "spacing_m", "points_file", "placement"});
  ParticleLayout p;
  const std::string shape = r.string("shape");
  if (shape == "line")
    p.shape = ParticleShape::Line;
  else if (shape == "rectangle")
    p.shape = ParticleShape::Rectangle;
  else if (shape == "disk")
    p.shape = ParticleShape::Disk;
  else if (shape == "polygon")
    p.shape = ParticleShape::Polygon;
  else
    r.fail("shape",
           "must be \"line\", \"rectangle\", \"disk\" or \"polygon\", got " + quoted(shape));
  if ((material.model == MaterialModel::Bar1D) != (p.shape == ParticleShape::Line))
    r.fail("shape",
           "must be \"line\" for material.model = \"bar\" and \"rectangle\", \"disk\" or "
           "\"polygon\" for \"plane-stress\" and \"plane-strain\", got " +
               quoted(shape));
  for (const char* k : {"outline_m", "holes", "spacing_m", "points_file", "placement"})
    if (p.shape != ParticleShape::Polygon && r.has(k))
      r.fail(k, "is a key of shape = \"polygon\" only");
  if (p.shape == ParticleShape::Polygon) parse_polygon(r, p);
  // BEGIN tensile: the disk layout (concentric rings, scene.hpp)
  for (const char* k : {"centre_m", "radius_m", "rings"})
    if (p.shape != ParticleShape::Disk && r.has(k)) r.fail(k, "is a key of shape = \"disk\" only");
  if (p.shape == ParticleShape::Disk) {
    for (const char* k : {"origin_m", "size_m", "count", "grading"})
      if (r.has(k))
        r.fail(k, "is not used by shape = \"disk\" (it takes centre_m, radius_m and rings)");
    std::array<double, 2> centre{0, 0};
    if (r.has("centre_m")) {
      const auto o = r.numbers("centre_m", 2, " (x and y of the centre)");
      centre = {o[0], o[1]};
    }
    const double radius = r.number("radius_m");
    if (!(radius > 0)) r.fail("radius_m", "must be > 0, got " + fmt(radius));
    const std::int64_t rings = r.integer("rings", 0);
    if (!r.has("rings")) r.fail("rings", "missing; this key is required");
    if (rings < 1 || rings > MAX_DISK_RINGS)
      r.fail("rings", "must be in [1, " + std::to_string(MAX_DISK_RINGS) +
                          "] rings around the centre particle, got " + std::to_string(rings));
    // The bounding square with the ring spacing R/rings on both axes, so spacing() and
    // Scene::spacing() need no special case.
    p.origin = {centre[0] - radius, centre[1] - radius};
    p.size = {2 * radius, 2 * radius};
    p.count = {int(2 * rings + 1), int(2 * rings + 1)};
    p.rings = int(rings);
  }
  // END tensile
  const int dim = p.dim();
  const std::string why = per_axis(dim);

  // jitter and seed apply to every shape.
  auto jitter_and_seed = [&]() {
    p.jitter = r.number("jitter", 0.0);
    if (!(p.jitter >= 0 && p.jitter < MAX_JITTER))
      r.fail("jitter", "must be in [0, 0.45) (a fraction of the spacing), got " + fmt(p.jitter));
    const std::int64_t seed = r.integer("seed", 1);
    if (seed < 0 || seed > std::int64_t(std::numeric_limits<unsigned>::max()))
      r.fail("seed", "must be in [0, 4294967295], got " + std::to_string(seed));
    p.seed = unsigned(seed);
    const std::string order = r.string("order", "morton");
    if (order == "morton")
      p.order = ParticleOrder::Morton;
    else if (order == "cells")
      p.order = ParticleOrder::Cells;
    else if (order == "layout")
      p.order = ParticleOrder::Layout;
    else  // ParticleOrder::Shuffled, the caches' worst case, is for benchmarks, not scenes
      r.fail("order", "must be \"morton\", \"cells\" or \"layout\", got " + quoted(order));
  };
  if (p.shape == ParticleShape::Disk || p.shape == ParticleShape::Polygon) {
    jitter_and_seed();
    return p;
  }
  p.origin = {0, 0};
  if (r.has("origin_m")) {
    const auto o = r.numbers("origin_m", dim, why);
    std::copy(o.begin(), o.end(), p.origin.begin());
  }
  const auto size = r.numbers("size_m", dim, why);
  p.size = {0, 0};
  for (int a = 0; a < dim; ++a) {
    if (!(size[a] > 0)) r.fail_element("size_m", a, "must be > 0, got " + fmt(size[a]));
    p.size[a] = size[a];
  }

  const toml::array& count = to_array(c, r.required("count"), r.key("count"));
  if (count.size() != std::size_t(dim))
    r.fail("count", "must have " + std::to_string(dim) + (dim == 1 ? " entry" : " entries") + why +
                        ", got " + std::to_string(count.size()));
  p.count = {1, 1};
  double total = 1;
  for (int a = 0; a < dim; ++a) {
    const std::int64_t n = to_integer(c, count[a], indexed(r.key("count"), a));
    if (n < 2)
      r.fail_element("count", a, "must be >= 2 particles per axis, got " + std::to_string(n));
    total *= double(n);
    if (total > MAX_PARTICLES)
      r.fail("count", "gives more than the 5e7 particles a scene may have");
    p.count[a] = int(n);
  }

  jitter_and_seed();
  p.grading = r.number("grading", 0.0);
  if (!(std::abs(p.grading) < 1))
    r.fail("grading",
           "must be in (-1, 1) so that the spacing stays positive, got " + fmt(p.grading));
  return p;
}

KernelOptions parse_kernel(const TableReader& root) {
  const TableReader r(root.context(), root.subtable("kernel"), "kernel",
                      {"support_ratio", "fi", "correction"});
  KernelOptions k;
  k.support_ratio = r.number("support_ratio");
  if (!(k.support_ratio >= MIN_SUPPORT_RATIO))
    r.fail("support_ratio", "must be >= 1.05; " + fmt(k.support_ratio) +
                                " is too small to give a particle enough neighbours");
  const std::string fi = r.string("fi", "linear-exact");
  if (fi == "linear-exact")
    k.fi = FiChoice::LinearExact;
  else if (fi == "paper")
    k.fi = FiChoice::Paper;
  else
    r.fail("fi", "must be \"linear-exact\" or \"paper\", got " + quoted(fi));
  k.correction = r.boolean("correction", true);
  return k;
}

TimeOptions parse_time(const TableReader& root) {
  const TableReader r(
      root.context(), root.subtable("time"), "time",
      {"courant", "dt_s", "end_s", "step2_geometry", "advection", "position_relaxation"});
  TimeOptions t;
  if (r.has("courant") == r.has("dt_s"))
    r.fail(r.has("dt_s") ? "dt_s" : "courant",
           "give exactly one of time.courant and time.dt_s, got " +
               std::string(r.has("dt_s") ? "both" : "neither"));
  if (r.has("courant")) {
    t.courant = r.number("courant");
    if (!(t.courant > 0)) r.fail("courant", "must be > 0, got " + fmt(t.courant));
  } else {
    t.dt = r.number("dt_s");
    if (!(t.dt > 0)) r.fail("dt_s", "must be > 0, got " + fmt(t.dt));
  }
  t.end = r.number("end_s");
  if (!(t.end > 0)) r.fail("end_s", "must be > 0, got " + fmt(t.end));
  if (r.has("step2_geometry")) {
    const std::string g = r.string("step2_geometry");
    if (g != "start" && g != "midpoint")
      r.fail("step2_geometry", "must be \"start\" or \"midpoint\", got " + quoted(g));
    t.midpoint_geometry = g == "midpoint";
  }
  if (r.has("advection")) {
    const std::string a = r.string("advection");
    if (a != "trapezoid" && a != "field")
      r.fail("advection", "must be \"trapezoid\" or \"field\", got " + quoted(a));
    t.field_advection = a == "field";
  }
  if (r.has("position_relaxation")) {
    t.position_relaxation = r.number("position_relaxation");
    if (!(t.position_relaxation >= 0 && t.position_relaxation <= 1))
      r.fail("position_relaxation", "must be in [0, 1], got " + fmt(t.position_relaxation));
  }
  return t;
}

std::array<SpaceFunction, COMPONENTS> parse_initial(const TableReader& root, int dim) {
  std::array<SpaceFunction, COMPONENTS> fields{};
  if (!root.has("initial")) return fields;
  const TableReader r(root.context(), root.subtable("initial"), "initial", component_keys());
  for (int i = 0; i < COMPONENTS; ++i) {
    const char* k = component_key(Component(i));
    if (!r.has(k)) continue;
    check_component_allowed(r, Component(i), dim);
    fields[i] = parse_space_function(root.context(), *r.get(k), r.key(k), dim);
  }
  return fields;
}

}  // namespace tsph::scene_file
