// Scene sections: the selectors, [[boundary]] groups, [[probe]]s.
#include "scene/reader.hpp"
#include "scene/sections.hpp"

namespace tsph::scene_file {

Selector parse_selector(const TableReader& group, const ParticleLayout& particles) {
  const int dim = particles.dim();
  const bool polygon = particles.shape == ParticleShape::Polygon;
  const Context& c = group.context();
  const toml::node& where = group.required("where");
  const std::string key = group.key("where");
  const toml::table* t = where.as_table();
  const std::string forms =
      dim == 1 ? "{ x_m = x }, { box_m = [x0, x1] } or { point_m = [x] }, each with an optional "
                 "tol_m"
               : "{ x_m = x }, { y_m = y }, { box_m = [x0, y0, x1, y1] }, "
                 "{ segment_m = [x0, y0, x1, y1] }, { circle_m = [cx, cy, r] }, "
                 "{ point_m = [x, y] }, { outline_edge = k } or { hole = k } (polygon bodies), "
                 "each with an optional tol_m";
  if (!t) c.fail(&where, key, "must be " + forms + ", got a " + type_name(where));
  const std::vector<std::string> all{"x_m",      "y_m",     "box_m",        "segment_m",
                                     "circle_m", "point_m", "outline_edge", "hole"};
  std::vector<std::string> keys = all;
  keys.push_back("tol_m");
  const TableReader any(c, *t, key, keys);
  const std::string form = any.only_one_of(all, forms, where);
  const TableReader r(c, *t, key, {form, "tol_m"});
  Selector s;
  if ((form == "outline_edge" || form == "hole") && !polygon)
    r.fail(form, "selects a part of a shape = \"polygon\" body; this scene's body is not one");
  if (form == "x_m") {
    s.kind = Selector::Kind::LineX;
    s.a[0] = r.number("x_m");
  } else if (form == "y_m") {
    if (dim == 1) r.fail("y_m", "a \"line\" (1D) scene has no y; use x_m or box_m");
    s.kind = Selector::Kind::LineY;
    s.a[0] = r.number("y_m");
  } else if (form == "point_m") {
    s.kind = Selector::Kind::Point;
    const auto p = r.numbers("point_m", dim, per_axis(dim));
    s.a = {p[0], dim == 2 ? p[1] : 0.0, 0, 0};
  } else if (form == "outline_edge") {
    const std::int64_t k = r.integer("outline_edge", -1);
    const auto n = std::int64_t(particles.outline.size());
    if (k < 0 || k >= n)
      r.fail("outline_edge", "must be an edge of the outline, 0 to " + std::to_string(n - 1) +
                                 " (edge k runs from corner k to corner k + 1), got " +
                                 std::to_string(k));
    const auto& p = particles.outline[std::size_t(k)];
    const auto& q = particles.outline[std::size_t((k + 1) % n)];
    s.kind = Selector::Kind::Segment;
    s.a = {p[0], p[1], q[0], q[1]};
  } else if (form == "hole") {
    const std::int64_t k = r.integer("hole", -1);
    const auto n = std::int64_t(particles.holes.size());
    if (k < 0 || k >= n)
      r.fail("hole", n == 0 ? std::string("selects a hole, but particles.holes has none")
                            : "must be a hole's index, 0 to " + std::to_string(n - 1) + ", got " +
                                  std::to_string(k));
    const PolygonHole& h = particles.holes[std::size_t(k)];
    if (h.polygon.empty()) {
      s.kind = Selector::Kind::Circle;
      s.a = {h.circle[0], h.circle[1], h.circle[2], 0};
    } else {
      s.kind = Selector::Kind::Loop;
      s.loop = h.polygon;
    }
  } else if (form == "box_m") {
    s.kind = Selector::Kind::Box;
    const auto b = r.numbers("box_m", 2 * dim,
                             dim == 1 ? " ([x0, x1] in a \"line\" scene)"
                                      : " ([x0, y0, x1, y1] in a \"rectangle\" scene)");
    s.a = dim == 1 ? std::array<double, 4>{b[0], 0, b[1], 0}
                   : std::array<double, 4>{b[0], b[1], b[2], b[3]};
    if (!(s.a[0] <= s.a[2] && s.a[1] <= s.a[3]))
      r.fail("box_m", "must have its lower corner first (x0 <= x1, y0 <= y1)");
  } else if (form == "circle_m") {
    if (dim == 1) r.fail("circle_m", "needs a 2D scene; use box_m in a \"line\" scene");
    s.kind = Selector::Kind::Circle;
    const auto e = r.numbers("circle_m", 3, " ([cx, cy, r])");
    if (!(e[2] > 0)) r.fail("circle_m", "needs a radius r > 0, got " + fmt(e[2]));
    s.a = {e[0], e[1], e[2], 0};
  } else {
    if (dim == 1) r.fail("segment_m", "needs a \"rectangle\" scene; use box_m in a \"line\" scene");
    s.kind = Selector::Kind::Segment;
    const auto e = r.numbers("segment_m", 4, " ([x0, y0, x1, y1])");
    std::copy(e.begin(), e.end(), s.a.begin());
  }
  if (r.has("tol_m")) {
    s.tol = r.number("tol_m");
    if (!(s.tol >= 0)) r.fail("tol_m", "must be >= 0, got " + fmt(s.tol));
  }
  return s;
}

std::vector<BoundaryGroup> parse_boundaries(const TableReader& root,
                                            const ParticleLayout& particles) {
  const int dim = particles.dim();
  const Context& c = root.context();
  std::vector<std::string> keys{"name",      "where",    "traction_normal", "stress_nn",
                                "stress_nt", "velocity", "force_n_per_m"};
  for (const auto& k : component_keys()) keys.push_back(k);
  std::vector<BoundaryGroup> groups;
  const auto tables = root.tables("boundary");
  for (std::size_t g = 0; g < tables.size(); ++g) {
    const TableReader r(c, *tables[g], indexed("boundary", g), keys);
    BoundaryGroup b;
    b.name = r.string("name");
    for (const auto& other : groups)
      if (other.name == b.name) r.fail("name", "duplicate boundary group name " + quoted(b.name));
    b.where = parse_selector(r, particles);
    for (int i = 0; i < COMPONENTS; ++i) {
      const char* k = component_key(Component(i));
      if (!r.has(k)) continue;
      check_component_allowed(r, Component(i), dim);
      b.prescribed.emplace_back(Component(i), parse_time_function(c, *r.get(k), r.key(k)));
    }
    // velocity = { normal = v }: a wall whose normal turns with the body, v·n = v(t) and
    // σ_nt = stress_nt (default 0: it slides freely); σ_nn and σ_tt follow from the step.
    const bool wall = r.has("velocity");
    if (wall) {
      if (dim == 1) r.fail("velocity", "a wall's normal velocity needs a 2D scene; use velocity_x");
      const TableReader w(c, r.subtable("velocity"), r.key("velocity"), {"normal"});
      b.turning.velocity_n = parse_time_function(c, w.required("normal"), w.key("normal"));
      b.turning.wall = true;
      for (const char* k : {"velocity_x", "velocity_y", "stress_nn"})
        if (r.has(k))
          r.fail(k,
                 "is not prescribable beside velocity = { normal = … }: a wall prescribes "
                 "v·n and σ_nt in the (n, t) frame of the boundary (σ_nn follows from the step)");
      if (r.has("traction_normal") && !(r.get("traction_normal")->is_string()))
        r.fail("traction_normal",
               "must be \"outward\" or absent beside velocity = { normal = … } "
               "(its normal turns with the boundary)");
    }
    // force_n_per_m = [F_x, F_y]: the traction F/L on the group's boundary length L, resolved in
    // each particle's turning frame (so the group is an "outward" edge, of any shape).
    const bool force = r.has("force_n_per_m");
    if (force) {
      if (dim == 1)
        r.fail("force_n_per_m",
               "a force per metre of thickness needs a 2D scene; in a \"line\" scene a load is "
               "a stress: use stress_xx");
      if (wall)
        r.fail("force_n_per_m",
               "is not prescribable beside velocity = { normal = … } (a wall holds v·n, not "
               "σ_nn)");
      for (const char* k : {"stress_nn", "stress_nt"})
        if (r.has(k))
          r.fail(k,
                 "is set by force_n_per_m beside it (σ·n = F/L at every particle): leave it "
                 "out");
      if (r.has("traction_normal") && !r.get("traction_normal")->is_string())
        r.fail("traction_normal",
               "must be \"outward\" or absent beside force_n_per_m (the force is resolved in "
               "each particle's turning (n, t) frame)");
      const toml::node& fn = *r.get("force_n_per_m");
      const toml::array* fa = fn.as_array();
      if (!fa || fa->size() != 2)
        r.fail("force_n_per_m",
               "must be [F_x, F_y], two functions of time in N per metre of thickness, got " +
                   (fa ? "an array of " + std::to_string(fa->size()) : "a " + type_name(fn)));
      for (std::size_t k = 0; k < 2; ++k)
        b.turning.force_n_per_m[k] =
            parse_time_function(c, *fa->get(k), indexed(r.key("force_n_per_m"), k));
      b.turning.force = true;
    }
    const bool outward =
        wall || force || (r.has("traction_normal") && r.get("traction_normal")->is_string());
    if (outward) {
      if (dim == 1) r.fail("traction_normal", "traction edges need a 2D scene");
      const std::string kind = r.string("traction_normal", "outward");
      if (kind != "outward")
        r.fail("traction_normal",
               "must be \"outward\" (the normal of the body's boundary, turning with it) or "
               "[nx, ny] along an axis, got " +
                   quoted(kind));
      for (const auto& [comp, f] : b.prescribed)
        if (comp != Component::VelocityX && comp != Component::VelocityY)
          r.fail(component_key(comp),
                 "a traction_normal = \"outward\" edge prescribes its stress in its own (n, t) "
                 "frame: use stress_nn and stress_nt (default 0, traction-free)");
      b.traction = b.outward = true;
      if (r.has("stress_nn"))
        b.turning.stress_nn = parse_time_function(c, *r.get("stress_nn"), r.key("stress_nn"));
      if (r.has("stress_nt"))
        b.turning.stress_nt = parse_time_function(c, *r.get("stress_nt"), r.key("stress_nt"));
    } else {
      for (const char* k : {"stress_nn", "stress_nt"})
        if (r.has(k))
          r.fail(k,
                 "is the stress in the (n, t) frame of a traction_normal = \"outward\" edge; "
                 "this group has " +
                     std::string(r.has("traction_normal") ? "an axis normal: use stress_xx, "
                                                            "stress_yy, stress_xy"
                                                          : "no traction_normal"));
    }
    if (r.has("traction_normal") && !outward) {
      if (dim == 1) r.fail("traction_normal", "traction edges need a \"rectangle\" (2D) scene");
      const auto n = r.numbers("traction_normal", 2, " ([nx, ny]) or the string \"outward\"");
      const bool axis = (std::abs(n[0]) == 1 && n[1] == 0) || (n[0] == 0 && std::abs(n[1]) == 1);
      if (!axis)
        r.fail("traction_normal",
               "must be [1, 0], [-1, 0], [0, 1] or [0, -1], or \"outward\" for an inclined or "
               "curved edge, got [" +
                   fmt(n[0]) + ", " + fmt(n[1]) + "]");
      b.traction = true;
      b.normal = {n[0], n[1]};
    }
    // σ_nn and σ_nt of an axis edge prescribed (stress_yy and stress_xy without stress_xx, or
    // stress_xx and stress_xy without stress_yy) make a traction edge (docs/method.md §5.4) whether
    // or not the group says traction_normal: σ_tt follows the constrained law. (Without it a
    // fixed-particle cantilever with such free edges gains energy until the runaway guard
    // stops it; tests/test_cantilever.cpp Cantilever.AxisStressPairsAreTractionEdges.)
    // Not where the selector names the other axis's edge (σ_yy, σ_xy on x_m = c: σ_tt and σ_nt).
    if (dim == 2 && !b.traction) {
      bool has[COMPONENTS] = {};
      for (const auto& [comp, f] : b.prescribed) has[int(comp)] = true;
      const bool xx = has[int(Component::StressXX)], yy = has[int(Component::StressYY)],
                 xy = has[int(Component::StressXY)];
      const auto& a = b.where.a;
      const bool vertical = b.where.kind == Selector::Kind::LineX ||
                            (b.where.kind == Selector::Kind::Segment && a[0] == a[2]);
      const bool horizontal = b.where.kind == Selector::Kind::LineY ||
                              (b.where.kind == Selector::Kind::Segment && a[1] == a[3]);
      if (xy && yy && !xx && !vertical) {
        b.traction = true;
        b.normal = {0, 1};
      } else if (xy && xx && !yy && !horizontal) {
        b.traction = true;
        b.normal = {1, 0};
      }
    }
    groups.push_back(std::move(b));
  }
  return groups;
}

std::vector<Probe> parse_probes(const TableReader& root, int dim) {
  std::vector<Probe> probes;
  const auto tables = root.tables("probe");
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const TableReader r(root.context(), *tables[i], indexed("probe", i), {"name", "at_m"});
    Probe p;
    p.name = r.string("name");
    // The name heads CSV columns (probes.csv): no separator, quote or line break in it.
    if (p.name.empty() || p.name.find_first_of(",\"") != std::string::npos ||
        std::any_of(p.name.begin(), p.name.end(),
                    [](char ch) { return static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f; }))
      r.fail("name",
             "must be a non-empty name without commas, quotes or control characters "
             "(it heads the columns of probes.csv), got " +
                 quoted(p.name));
    for (const auto& other : probes)
      if (other.name == p.name) r.fail("name", "duplicate probe name " + quoted(p.name));
    const auto at = r.numbers("at_m", dim, per_axis(dim));
    std::copy(at.begin(), at.end(), p.at.begin());
    probes.push_back(std::move(p));
  }
  return probes;
}

}  // namespace tsph::scene_file
