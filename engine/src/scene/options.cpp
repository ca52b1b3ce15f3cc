// Scene sections: [virtual], [output], effects and [damping], [[crack]], [sif], [tip_filter],
// [tip_faces], [reference].
#include "scene/reader.hpp"
#include "scene/sections.hpp"

namespace tsph::scene_file {

VirtualOptions parse_virtual(const TableReader& root) {
  VirtualOptions v;
  if (!root.has("virtual")) return v;
  const Context& c = root.context();
  const TableReader r(c, root.subtable("virtual"), "virtual",
                      {"max_edge_m", "barriers_m", "min_area_ratio", "max_aspect", "cocircular"});
  v.max_edge = r.number("max_edge_m", INF);
  if (!(v.max_edge > 0)) r.fail("max_edge_m", "must be > 0, got " + fmt(v.max_edge));
  if (r.has("barriers_m")) {
    const toml::array& bars = to_array(c, *r.get("barriers_m"), r.key("barriers_m"));
    for (std::size_t i = 0; i < bars.size(); ++i) {
      const auto b =
          to_numbers(c, bars[i], indexed(r.key("barriers_m"), i), 4, " ([x0, y0, x1, y1])");
      v.barriers.push_back({b[0], b[1], b[2], b[3]});
    }
  }
  v.min_area_ratio = r.number("min_area_ratio", v.min_area_ratio);
  if (!(v.min_area_ratio > 0 && v.min_area_ratio < 1))
    r.fail("min_area_ratio", "must be in (0, 1), got " + fmt(v.min_area_ratio));
  v.max_aspect = r.number("max_aspect", v.max_aspect);
  if (!(v.max_aspect > 1)) r.fail("max_aspect", "must be > 1, got " + fmt(v.max_aspect));
  const std::string cocircular = r.string("cocircular", "alternate");
  if (cocircular == "alternate")
    v.cocircular = Cocircular::Alternate;
  else if (cocircular == "both")
    v.cocircular = Cocircular::Both;
  else
    r.fail("cocircular", "must be \"alternate\" or \"both\", got " + quoted(cocircular));
  return v;
}

OutputOptions parse_output(const TableReader& root) {
  OutputOptions o;
  if (!root.has("output")) return o;
  const TableReader r(root.context(), root.subtable("output"), "output",
                      {"probe_every", "energy_every", "snapshot_every", "guard_every", "progress",
                       "virtual_snapshots"});
  auto every = [&](const char* k, int fallback) {
    const std::int64_t n = r.integer(k, fallback);
    if (n < 0 || n > std::numeric_limits<int>::max())
      r.fail(k, "must be a number of steps >= 0 (0: never), got " + std::to_string(n));
    return int(n);
  };
  o.probe_every = every("probe_every", o.probe_every);
  o.energy_every = every("energy_every", o.energy_every);
  if (r.has("snapshot_every")) o.snapshot_every = every("snapshot_every", 0);
  o.guard_every = every("guard_every", o.guard_every);
  o.progress = r.boolean("progress", o.progress);
  o.virtual_snapshots = r.boolean("virtual_snapshots", o.virtual_snapshots);
  return o;
}

Effects parse_effects(const TableReader& root) {
  Effects e;
  const Context& c = root.context();
  std::vector<std::string> known;
  for (const auto& k : EFFECT_KEYWORDS) known.push_back(quoted(k.name));
  if (root.has("effects")) {
    const toml::array& names = to_array(c, *root.get("effects"), "effects");
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string name = to_string(c, names[i], indexed("effects", i));
      const auto k = std::find_if(std::begin(EFFECT_KEYWORDS), std::end(EFFECT_KEYWORDS),
                                  [&](const EffectKeyword& w) { return name == w.name; });
      if (k == std::end(EFFECT_KEYWORDS))
        root.fail_element("effects", i,
                          "unknown effect " + quoted(name) + "; known effects are " + join(known));
      e.*(k->on) = true;
    }
  }
  // [damping]: the coefficient c of the body force −ρ c v (1/s); each mode of angular
  // frequency ω ≫ c decays as exp(−c t / 2).
  if (root.has("damping")) {
    if (!e.damping)
      root.fail("damping", "is the damping effect's table; add \"damping\" to effects");
    const TableReader r(c, root.subtable("damping"), "damping", {"coefficient_per_s"});
    e.damping_per_s = r.number("coefficient_per_s");
    if (!(e.damping_per_s > 0) || !std::isfinite(e.damping_per_s))
      r.fail("coefficient_per_s", "must be a finite number > 0 (1/s), got " + fmt(e.damping_per_s));
  } else if (e.damping) {
    root.fail("effects", "the damping effect needs [damping] coefficient_per_s = c (1/s)");
  }
  return e;
}

std::vector<Crack> parse_cracks(const TableReader& root, int dim) {
  std::vector<Crack> cracks;
  const auto tables = root.tables("crack");
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const TableReader r(root.context(), *tables[i], indexed("crack", i),
                        {"mouth_m", "tip_m", "tol_m"});
    if (dim != 2) r.fail("tip_m", "cracks need a 2D (rectangle) scene");
    Crack k;
    const auto m = r.numbers("mouth_m", 2, " ([x, y])");
    const auto t = r.numbers("tip_m", 2, " ([x, y])");
    k.mouth = {m[0], m[1]};
    k.tip = {t[0], t[1]};
    const double dx = t[0] - m[0], dy = t[1] - m[1];
    if (!(dx * dx + dy * dy > 0)) r.fail("tip_m", "must differ from mouth_m");
    if (dx != 0 && dy != 0)
      r.fail("tip_m",
             "cracks must be parallel to the x or the y axis for now (traction edges "
             "of inclined faces are not supported yet)");
    k.tol = r.number("tol_m", -1.0);
    if (r.has("tol_m") && !(k.tol >= 0)) r.fail("tol_m", "must be >= 0, got " + fmt(k.tol));
    cracks.push_back(k);
  }
  return cracks;
}

SifOptions parse_sif(const TableReader& root, int dim) {
  SifOptions o;
  if (!root.has("sif")) return o;
  const TableReader r(root.context(), root.subtable("sif"), "sif",
                      {"tip_m", "ahead", "tol_m", "window_m", "every", "sigma0_Pa", "height_m"});
  if (dim != 2) r.fail("tip_m", "stress intensity needs a 2D (rectangle) scene");
  o.enabled = true;
  const auto tip = r.numbers("tip_m", 2, " ([x, y])");
  o.tip = {tip[0], tip[1]};
  if (r.has("ahead")) {
    const auto a = r.numbers("ahead", 2, " ([1, 0], [-1, 0], [0, 1] or [0, -1])");
    o.ahead = {a[0], a[1]};
  }
  if (!(std::abs(o.ahead[0]) + std::abs(o.ahead[1]) == 1 && o.ahead[0] * o.ahead[1] == 0))
    r.fail("ahead", "must be a unit axis vector ([1, 0], [-1, 0], [0, 1] or [0, -1])");
  o.tol = r.number("tol_m", -1.0);
  if (r.has("tol_m") && !(o.tol >= 0)) r.fail("tol_m", "must be >= 0, got " + fmt(o.tol));
  if (r.has("window_m")) {
    const auto w = r.numbers("window_m", 2, " ([r0, r1] in metres)");
    o.window = {w[0], w[1]};
  }
  if (!(o.window[0] >= 0 && o.window[1] > o.window[0]))
    r.fail("window_m", "must be [r0, r1] with 0 <= r0 < r1");
  const std::int64_t every = r.integer("every", 1);
  if (every < 1 || every > std::numeric_limits<int>::max())
    r.fail("every", "must be a number of steps >= 1, got " + std::to_string(every));
  o.every = int(every);
  o.sigma0 = r.number("sigma0_Pa");
  if (!(o.sigma0 != 0)) r.fail("sigma0_Pa", "must not be 0");
  o.height = r.number("height_m");
  if (!(o.height > 0)) r.fail("height_m", "must be > 0, got " + fmt(o.height));
  return o;
}

TipFilterOptions parse_tip_filter(const TableReader& root, int dim,
                                  const std::vector<Crack>& cracks, const SifOptions& sif) {
  TipFilterOptions o;
  if (!root.has("tip_filter")) return o;
  const TableReader r(
      root.context(), root.subtable("tip_filter"), "tip_filter",
      {"tip_m", "radius_spacings", "every", "strength", "order", "fields", "stress_increment"});
  if (dim != 2) r.fail("radius_spacings", "the tip filter needs a 2D (rectangle) scene");
  o.enabled = true;
  if (r.has("tip_m")) {
    const auto t = r.numbers("tip_m", 2, " ([x, y])");
    o.tips.push_back({t[0], t[1]});
  } else if (!cracks.empty()) {
    for (const auto& k : cracks) o.tips.push_back(k.tip);
  } else if (sif.enabled) {
    o.tips.push_back(sif.tip);
  } else {
    r.fail("tip_m", "missing; with no [[crack]] and no [sif] table the filter needs its centre");
  }
  o.radius_spacings = r.number("radius_spacings", 3.0);
  if (!(o.radius_spacings > 0 && o.radius_spacings <= 100))
    r.fail("radius_spacings", "must be in (0, 100], got " + fmt(o.radius_spacings));
  const std::int64_t every = r.integer("every", 1);
  if (every < 1 || every > std::numeric_limits<int>::max())
    r.fail("every", "must be a number of steps >= 1, got " + std::to_string(every));
  o.every = int(every);
  o.strength = r.number("strength", 1.0);
  if (!(o.strength > 0 && o.strength <= 1))
    r.fail("strength", "must be in (0, 1], got " + fmt(o.strength));
  const std::int64_t order = r.integer("order", 2);
  if (order < 2 || order > 16 || order % 2)
    r.fail("order", "must be an even number from 2 to 16, got " + std::to_string(order));
  o.order = int(order);
  const std::string fields = r.string("fields", "velocity");
  if (fields == "velocity" || fields == "stress" || fields == "both") {
    o.velocity = fields != "stress";
    o.stress = fields != "velocity";
  } else {
    r.fail("fields", "must be \"velocity\", \"stress\" or \"both\", got " + quoted(fields));
  }
  o.stress_increment = r.boolean("stress_increment", false);
  if (o.stress_increment && !o.stress)
    r.fail("stress_increment", "filters the stress's change: set fields = \"stress\" or \"both\"");
  if (o.stress_increment && o.every != 1)
    r.fail("stress_increment",
           "filters each step's change: needs every = 1, got every = " + std::to_string(o.every));
  if (o.order > 2 && o.stress && !o.stress_increment)
    r.fail("order",
           "orders above 2 filter the stress only by its change (stress_increment = "
           "true): on the stress itself the filter of order 16 amplifies a mode at the "
           "edges (docs/results/stability/tip_mode.md, \"Filters of higher order\")");
  return o;
}

TipFacesOptions parse_tip_faces(const TableReader& root, int dim, const KernelOptions& kernel,
                                const std::vector<Crack>& cracks, const SifOptions& sif) {
  TipFacesOptions o;
  if (!root.has("tip_faces")) return o;
  const TableReader r(root.context(), root.subtable("tip_faces"), "tip_faces", {"tip_m", "ahead"});
  if (dim != 2) r.fail("tip_m", "the crack faces need a 2D (rectangle) scene");
  if (!kernel.correction || kernel.fi != FiChoice::LinearExact)
    r.fail("tip_m",
           "edits step 1's cell-vertex average, which only kernel.fi = \"linear-exact\" "
           "with kernel.correction = true uses");
  o.enabled = true;
  const auto is_axis = [](const std::array<double, 2>& a) {
    return (std::abs(a[0]) == 1 && a[1] == 0) || (a[0] == 0 && std::abs(a[1]) == 1);
  };
  std::array<double, 2> ahead = sif.ahead;
  const bool has_ahead = r.has("ahead");
  if (has_ahead) {
    const auto a = r.numbers("ahead", 2, " ([ax, ay])");
    if (!is_axis({a[0], a[1]}))
      r.fail("ahead", "must be an axis unit vector ([1, 0], [-1, 0], [0, 1] or [0, -1]), got [" +
                          fmt(a[0]) + ", " + fmt(a[1]) + "]");
    ahead = {a[0], a[1]};
  }
  if (r.has("tip_m")) {
    const auto t = r.numbers("tip_m", 2, " ([x, y])");
    if (!has_ahead && !sif.enabled)
      r.fail("ahead",
             "missing; with tip_m and no [sif] table the direction into the ligament is "
             "needed");
    o.tips.push_back({t[0], t[1]});
    o.ahead.push_back(ahead);
  } else if (!cracks.empty()) {
    if (has_ahead)
      r.fail("ahead",
             "the [[crack]] tables give each tip's direction; name a tip with tip_m to "
             "set it");
    for (const auto& k : cracks) {
      const auto [dx, dy] = k.direction();
      o.tips.push_back(k.tip);
      o.ahead.push_back(std::abs(dx) >= std::abs(dy)
                            ? std::array<double, 2>{dx > 0 ? 1.0 : -1.0, 0.0}
                            : std::array<double, 2>{0.0, dy > 0 ? 1.0 : -1.0});
    }
  } else if (sif.enabled) {
    o.tips.push_back(sif.tip);
    o.ahead.push_back(ahead);
  } else {
    r.fail("tip_m", "missing; with no [[crack]] and no [sif] table the tip must be named");
  }
  for (const auto& a : o.ahead)
    if (!is_axis(a))
      r.fail("ahead", "the direction into the ligament must be along an axis (from [sif] ahead: [" +
                          fmt(a[0]) + ", " + fmt(a[1]) + "])");
  return o;
}

AnalyticReference parse_reference(const TableReader& root, const std::vector<Probe>& probes,
                                  const SifOptions& sif) {
  AnalyticReference ref;
  if (!root.has("reference")) return ref;
  const Context& c = root.context();
  const toml::table& t = root.subtable("reference");
  const TableReader any(
      c, t, "reference",
      {"kind", "velocity_m_s", "duration_s", "probe", "amplitude_m_s", "multiplier", "window_tc"});
  const std::string kind = any.string("kind");
  if (kind == "shock-bar") {
    const TableReader r(c, t, "reference", {"kind", "velocity_m_s", "duration_s", "probe"});
    ref.kind = AnalyticReference::Kind::ShockBar;
    ref.velocity = r.number("velocity_m_s");
    ref.duration = r.number("duration_s");
    if (!(ref.duration > 0)) r.fail("duration_s", "must be > 0, got " + fmt(ref.duration));
    ref.probe = r.string("probe");
    const bool found = std::any_of(probes.begin(), probes.end(),
                                   [&](const Probe& p) { return p.name == ref.probe; });
    if (!found) r.fail("probe", "names no [[probe]] of this scene: " + quoted(ref.probe));
  } else if (kind == "vibrating-bar") {
    const TableReader r(c, t, "reference", {"kind", "amplitude_m_s"});
    ref.kind = AnalyticReference::Kind::VibratingBar;
    ref.amplitude = r.number("amplitude_m_s");
  } else if (kind == "freund") {
    const TableReader r(c, t, "reference", {"kind", "multiplier", "window_tc"});
    ref.kind = AnalyticReference::Kind::Freund;
    if (!sif.enabled) r.fail("kind", "\"freund\" compares the stress intensity: add a [sif] table");
    ref.multiplier = r.number("multiplier", 1.0);
    if (!(ref.multiplier > 0)) r.fail("multiplier", "must be > 0, got " + fmt(ref.multiplier));
    if (r.has("window_tc")) {
      const auto w = r.numbers("window_tc", 2, " ([t0/t_c, t1/t_c])");
      ref.window_tc = {w[0], w[1]};
    }
    if (!(ref.window_tc[1] > ref.window_tc[0] && ref.window_tc[0] >= 1))
      r.fail("window_tc", "must be [a, b] with 1 <= a < b");
  } else {
    any.fail("kind", "must be \"shock-bar\", \"vibrating-bar\" or \"freund\", got " + quoted(kind));
  }
  return ref;
}

// BEGIN hostile: derived quantities the run divides by or loops over
/// What the layout, the triangulation and the time loop need of the numbers parsed so far: a
/// finite wave speed, finite coordinates, a spacing double precision resolves, and a bounded step
/// count. Values that pass every per-key check can still fail these (E = 1e300 with
/// ρ = 1e-300; origin_m = [1e20] with size_m = [1]; dt_s = 1e-300), and then reached the run as an
/// infinite Courant number, coincident particles or an out-of-range step count.

}  // namespace tsph::scene_file
