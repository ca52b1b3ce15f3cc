// Scene files: TOML text -> validated Scene, in one pass over the toml++ document.
//
// Every table is read through a TableReader that is told its allowed keys up front, so an
// unknown (usually misspelt) key is reported before anything else and never shows up as a
// confusing "missing" error for the key it was meant to be. Errors carry the file, the line of
// the offending node and the dotted key (SceneError). --set overrides are spliced into the
// document before validation, so they go through exactly the same checks; their nodes keep the
// source path "--set", which is how errors about them name "--set" instead of the file.
#include "scene/reader.hpp"
#include "scene/sections.hpp"

namespace tsph {
namespace scene_file {

std::string rough(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

void check_derived(const TableReader& root, const Scene& s) {
  const Context& c = root.context();
  const toml::table& mt = root.subtable("material");
  const toml::table& pt = root.subtable("particles");
  const toml::table& tt = root.subtable("time");
  auto at = [](const toml::table& t, const char* k) {
    const toml::node* n = t.get(k);
    return n ? n : &t;
  };
  const double wave = s.material.wave_speed(), shear = s.material.shear_speed();
  if (!(std::isfinite(wave) && wave > 0 && std::isfinite(shear)))
    c.fail(at(mt, "youngs_modulus_Pa"), "material.youngs_modulus_Pa",
           "with density_kg_m3 = " + fmt(s.material.density) + " gives a wave speed of " +
               fmt(wave) + " m/s; E/rho must be a finite, positive number in double precision");

  // Energies square stresses of order E and velocities of order c, and the stress rate carries
  // ρc²: each square must be a normal number of the fields' precision, or the run's diagnostics
  // overflow (inf) or vanish (0) while the fields still look fine.
  const bool single = s.precision == Precision::Float;
  const double big =
      single ? double(std::numeric_limits<float>::max()) : std::numeric_limits<double>::max();
  const double tiny =
      single ? double(std::numeric_limits<float>::min()) : std::numeric_limits<double>::min();
  const char* prec = single ? "float" : "double";
  for (const auto& [value, key] :
       {std::pair<double, const char*>{s.material.youngs_modulus, "youngs_modulus_Pa"},
        {s.material.density, "density_kg_m3"},
        {wave, "youngs_modulus_Pa"}}) {
    const double sq = value * value;
    if (!(sq <= big && sq >= tiny))
      c.fail(at(mt, key), std::string("material.") + key,
             std::string(value == wave ? "gives a wave speed of " + fmt(wave) + " m/s, whose"
                                       : "is " + fmt(value) + ", whose") +
                 " square is outside the normal range of " + prec + " precision (" + fmt(tiny) +
                 " to " + fmt(big) +
                 "): energies and stress rates would overflow or vanish; "
                 "use other units" +
                 (single ? " or precision = \"double\"" : ""));
  }

  const ParticleLayout& p = s.particles;
  // The smallest spacing the layout can produce: grading compresses it by up to 1 - |g|, and
  // two neighbours jittered towards each other close it by up to 2 × jitter.
  const double shrink = (1 - std::abs(p.grading)) * (1 - 2 * p.jitter);
  const char* size_key = pt.get("size_m") ? "size_m" : "radius_m";
  double smallest = INF;
  for (int a = 0; a < s.dim(); ++a) {
    const double lo = p.origin[a], hi = p.origin[a] + p.size[a];
    if (!std::isfinite(hi))
      c.fail(at(pt, size_key), std::string("particles.") + size_key,
             "puts the far edge of the body at " + fmt(hi) + " m, not a finite coordinate");
    const double h = p.spacing(a) * (a == 0 ? shrink : 1 - 2 * p.jitter);
    const double scale = std::max(std::abs(lo), std::abs(hi));
    if (!(h >= std::numeric_limits<double>::min() && h > MIN_RELATIVE_SPACING * scale))
      c.fail(at(pt, size_key), std::string("particles.") + size_key,
             "gives a particle spacing of " + fmt(h) +
                 " m (after grading and jitter), which "
                 "double precision cannot resolve next to coordinates of " +
                 fmt(scale) + " m (the spacing must exceed 1e-12 of the largest |coordinate|)");
    smallest = std::min(smallest, h);
  }

  const double dt = s.time.dt > 0 ? s.time.dt : s.time.courant * smallest / wave;
  const double steps = s.time.end / dt;
  if (!(steps <= MAX_STEPS))
    c.fail(at(tt, "end_s"), "time.end_s",
           "needs about " + rough(steps) + " time steps of " + fmt(dt) +
               " s, more than the 1e9 a run may take; shorten end_s or enlarge the time step");
}
// END hostile

Scene parse_document(const toml::table& doc, const std::string& name) {
  const Context c(name);
  const TableReader root(
      c, doc, "", {"title",     "effects",    "damping",   "allow_unstable", "allow_open_edges",
                   "precision", "material",   "particles", "kernel",         "time",
                   "initial",   "boundary",   "probe",     "virtual",        "crack",
                   "sif",       "tip_filter", "tip_faces", "output",         "reference"});
  Scene s;
  s.file = name;
  s.title = root.string("title", "");
  s.effects = parse_effects(root);
  s.allow_unstable = root.boolean("allow_unstable", false);
  s.allow_open_edges = root.boolean("allow_open_edges", false);
  const std::string precision = root.string("precision", "double");
  if (precision == "double")
    s.precision = Precision::Double;
  else if (precision == "float")
    s.precision = Precision::Float;
  else
    root.fail("precision", "must be \"double\" or \"float\", got " + quoted(precision));
  s.material = parse_material(root);
  s.particles = parse_particles(root, s.material);
  s.kernel = parse_kernel(root);
  s.time = parse_time(root);
  if (s.time.position_relaxation > 0 && !s.effects.moving_particles) {
    const toml::table& tt = root.subtable("time");
    root.context().fail(tt.get("position_relaxation"), "time.position_relaxation",
                        "moves the particles, so it needs the \"moving-particles\" effect; "
                        "add it to effects or remove the key");
  }
  check_derived(root, s);
  s.initial = parse_initial(root, s.dim());
  s.boundaries = parse_boundaries(root, s.particles);
  s.probes = parse_probes(root, s.dim());
  s.virtuals = parse_virtual(root);
  s.cracks = parse_cracks(root, s.dim());
  s.sif = parse_sif(root, s.dim());
  s.tip_filter = parse_tip_filter(root, s.dim(), s.cracks, s.sif);
  s.tip_faces = parse_tip_faces(root, s.dim(), s.kernel, s.cracks, s.sif);
  if (s.tip_filter.enabled && s.tip_filter.order > 2 && s.effects.moving_particles) {
    const toml::table& ft = root.subtable("tip_filter");
    root.context().fail(ft.get("order") ? ft.get("order") : &ft, "tip_filter.order",
                        "orders above 2 need fixed particles (the halo of D's powers is planned "
                        "once from the pairs and cells); drop the moving-particles effect or use "
                        "order = 2");
  }
  s.output = parse_output(root);
  s.reference = parse_reference(root, s.probes, s.sif);
  return s;
}

}  // namespace scene_file

namespace {
using namespace scene_file;

// ---- Overrides ---------------------------------------------------------------------------------

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

bool is_bare_key(const std::string& k) {
  return !k.empty() && std::all_of(k.begin(), k.end(), [](unsigned char ch) {
    return std::isalnum(ch) || ch == '_' || ch == '-';
  });
}

/// Splices one "dotted.key=value" into the document; returns the dotted key.
std::string apply_override(toml::table& doc, const std::string& text) {
  const auto eq = text.find('=');
  const std::string key = trim(std::string_view(text).substr(0, eq));
  auto bad = [&](const std::string& what) { return SceneError(OVERRIDE_SOURCE, 0, key, what); };
  if (eq == std::string::npos) throw bad("expected dotted.key=value, got " + quoted(text));

  std::vector<std::string> path;
  for (std::size_t begin = 0;;) {
    const auto dot = key.find('.', begin);
    path.push_back(key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin));
    if (!is_bare_key(path.back()))
      throw bad(
          "expected a dotted key of letters, digits, '_' and '-' (e.g. time.courant); keys "
          "inside arrays of tables such as [[boundary]] cannot be overridden");
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  if (path.size() > std::size_t(MAX_KEY_PARTS))
    throw bad("has " + std::to_string(path.size()) + " dotted parts; scene keys have at most " +
              std::to_string(MAX_KEY_PARTS));

  const std::string value = text.substr(eq + 1);
  if (trim(value).empty()) throw bad("missing value after '='");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view(OVERRIDE_SOURCE));
  } catch (const toml::parse_error& e) {
    throw bad("cannot read " + quoted(value) + " as a TOML value (" + std::string(e.description()) +
              "); strings need quotes, e.g. kernel.fi=\"paper\"");
  }
  if (parsed.size() != 1 || !parsed.contains("v")) throw bad("expected a single TOML value");

  toml::table* t = &doc;
  std::string prefix;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    prefix += (i ? "." : "") + path[i];
    toml::node* n = t->get(path[i]);
    if (!n) {
      // A table parsed from "--set" text, so that errors inside it name "--set" too.
      toml::table created = toml::parse("v = {}", std::string_view(OVERRIDE_SOURCE));
      n = &t->insert(path[i], std::move(*created.get_as<toml::table>("v"))).first->second;
    }
    if (n->is_array_of_tables())
      throw bad("cannot set a key inside '" + prefix +
                "', which is an array of tables; arrays of tables cannot be overridden");
    if (!n->is_table())
      throw bad("cannot set a key inside '" + prefix + "', which is a " + type_name(*n) +
                ", not a table");
    t = n->as_table();
  }
  // Moving (not copying) the node keeps its source path "--set" for error messages.
  parsed.get("v")->visit([&](auto& v) { t->insert_or_assign(path.back(), std::move(v)); });
  return key;
}

/// Each key's line (0 for keys set by --set), by its dotted path with [i] for array elements.
void record_lines(const toml::node& n, const std::string& path, std::map<std::string, int>& lines) {
  const toml::source_region& src = n.source();
  if (!path.empty())
    lines[path] = src.path && *src.path == OVERRIDE_SOURCE ? 0 : static_cast<int>(src.begin.line);
  if (const toml::table* t = n.as_table()) {
    for (const auto& [k, v] : *t)
      record_lines(v, path.empty() ? std::string(k.str()) : path + "." + std::string(k.str()),
                   lines);
  } else if (const toml::array* a = n.as_array()) {
    for (std::size_t i = 0; i < a->size(); ++i) record_lines(*a->get(i), indexed(path, i), lines);
  }
}

Scene parse_with_overrides(toml::table doc, const std::string& name,
                           const std::vector<std::string>& overrides) {
  std::set<std::string> set_keys;
  for (const auto& o : overrides) set_keys.insert(apply_override(doc, o));
  // courant and dt_s are two spellings of one choice: overriding one replaces the other, so
  // `--set time.courant=0.5` works on a scene that gives dt_s. Overriding both is still an error.
  const bool courant = set_keys.count("time.courant") > 0, dt = set_keys.count("time.dt_s") > 0;
  if (courant != dt)
    if (toml::table* time = doc["time"].as_table()) time->erase(courant ? "dt_s" : "courant");
  Scene s = parse_document(doc, name);
  record_lines(doc, "", s.lines);
  // Groups are named in errors found after parsing ("boundary.left"): their tables' lines too.
  if (const toml::array* groups = doc["boundary"].as_array())
    for (std::size_t i = 0; i < groups->size() && i < s.boundaries.size(); ++i)
      s.lines["boundary." + s.boundaries[i].name] = s.lines[indexed("boundary", i)];
  return s;
}

// BEGIN hostile: input toml++ must not see
/// Refuses text with a chain of more than MAX_KEY_PARTS dotted key parts (`a.b.c` is a chain of
/// 3), before toml++ parses it (see MAX_KEY_PARTS). A light scan: strings and comments are
/// skipped, and a chain is bare-key runs or quoted strings joined by dots, with blanks allowed
/// around the dots; a float such as 1.5 counts as a chain of 2, which is harmless.
void check_key_parts(std::string_view text, const std::string& name) {
  int line = 1, parts = 0;
  bool after_dot = false;  // the chain continues if a part follows
  auto is_bare = [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
  };
  auto part = [&] {
    parts = after_dot ? parts + 1 : 1;
    after_dot = false;
    if (parts > MAX_KEY_PARTS)
      throw SceneError(
          name, line, "",
          "a key with more than " + std::to_string(MAX_KEY_PARTS) +
              " dotted parts; scene keys have at most 4 (e.g. boundary.velocity_x.step)");
  };
  // Skips a string opened at text[i] by `quote`; returns the index after its closing quote.
  auto skip_string = [&](std::size_t i, char quote) {
    const bool multi = text.compare(i, 3, std::string(3, quote)) == 0;
    std::size_t j = i + (multi ? 3 : 1);
    for (; j < text.size(); ++j) {
      if (text[j] == '\n') {
        if (!multi) return j;  // unterminated: toml++ reports it
        ++line;
      } else if (text[j] == '\\' && quote == '"') {
        if (j + 1 < text.size() && text[j + 1] == '\n') ++line;
        ++j;
      } else if (text[j] == quote && !multi) {
        return j + 1;
      } else if (multi && text.compare(j, 3, std::string(3, quote)) == 0) {
        // Up to two more quotes right before the closing three belong to the string.
        for (int extra = 0; extra < 2 && j + 3 < text.size() && text[j + 3] == quote; ++extra) ++j;
        return j + 3;
      }
    }
    return j;
  };
  for (std::size_t i = 0; i < text.size();) {
    const char ch = text[i];
    if (ch == '"' || ch == '\'') {
      i = skip_string(i, ch);
      part();
    } else if (is_bare(ch)) {
      while (i < text.size() && is_bare(text[i])) ++i;
      part();
    } else if (ch == ' ' || ch == '\t') {
      ++i;
    } else if (ch == '.' && parts > 0 && !after_dot) {
      after_dot = true;
      ++i;
    } else {
      if (ch == '#')
        while (i < text.size() && text[i] != '\n') ++i;
      if (i < text.size() && text[i] == '\n') ++line;
      parts = 0;
      after_dot = false;
      ++i;
    }
  }
}
// END hostile

}  // namespace

Scene parse_scene(const std::string& toml_text, const std::string& name,
                  const std::vector<std::string>& overrides) {
  check_key_parts(toml_text, name);
  toml::table doc;
  try {
    doc = toml::parse(toml_text, std::string_view(name));
  } catch (const toml::parse_error& e) {
    throw SceneError(name, static_cast<int>(e.source().begin.line), "",
                     "TOML syntax error: " + std::string(e.description()));
  }
  return parse_with_overrides(std::move(doc), name, overrides);
}

std::string read_scene_text(const std::string& path) {
  // Non-blocking open: a FIFO without a writer must not hang in open(); it is waited for below.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0)
    throw SceneError(path, 0, "",
                     std::string("cannot open the scene file: ") + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || S_ISDIR(st.st_mode))
    throw SceneError(path, 0, "", "cannot read the scene file (is it a directory?)");
  if (S_ISFIFO(st.st_mode)) {
    pollfd p{fd, POLLIN, 0};
    int rc;
    do rc = ::poll(&p, 1, FIFO_WAIT_S * 1000);
    while (rc < 0 && errno == EINTR);
    if (rc == 0)
      throw SceneError(path, 0, "",
                       "is a FIFO that no writer opened within " + std::to_string(FIFO_WAIT_S) +
                           " s; start the writer first, or give a file");
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  // Read at most MAX_SCENE_BYTES + 1: `run /dev/zero` must fail, not fill the memory.
  std::string text;
  char buf[1 << 16];
  while (text.size() <= MAX_SCENE_BYTES) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      throw SceneError(path, 0, "",
                       std::string("cannot read the scene file: ") + std::strerror(errno));
    if (n == 0) break;
    text.append(buf, std::size_t(n));
  }
  if (text.size() > MAX_SCENE_BYTES)
    throw SceneError(
        path, 0, "",
        "longer than the " + std::to_string(MAX_SCENE_BYTES >> 20) + " MiB a scene file may have");
  return text;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_scene(read_scene_text(path), path, overrides);
}

int Scene::line_of(const std::string& key) const {
  for (std::string k = key; !k.empty();) {
    const auto it = lines.find(k);
    if (it != lines.end() && it->second > 0) return it->second;
    const auto cut = k.find_last_of(".[");
    if (cut == std::string::npos) break;
    k.resize(cut);
  }
  return 0;
}
}  // namespace tsph
