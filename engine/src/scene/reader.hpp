#pragma once
// The scene parser's shared pieces (internal to engine/src/scene/): the error context, node
// conversions, the TableReader that checks a table's keys up front, and the functions of time
// and space that several sections read.
#include <toml++/toml.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string_view>

#include "tsph/scene.hpp"

namespace tsph::scene_file {

const char* const OVERRIDE_SOURCE = "--set";
constexpr double INF = std::numeric_limits<double>::infinity();
constexpr double MAX_PARTICLES = 5e7;
constexpr double MIN_SUPPORT_RATIO = 1.05;
constexpr double MAX_JITTER = 0.45;
constexpr std::int64_t MAX_DISK_RINGS = 4000;  // tensile: about 5e7 particles

inline std::string fmt(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

inline std::string type_name(const toml::node& n) {
  std::ostringstream s;
  s << n.type();
  return s.str();
}

// BEGIN hostile: what a message may echo of the user's text
constexpr std::size_t MAX_ECHO = 80;  // characters of a user string quoted in a message
// A run of more steps is no run anyone can wait for (1e9 steps of the 101-particle shock bar
// would take hours), and the step count must stay far inside a `long`.
constexpr double MAX_STEPS = 1e9;
// Particle spacing relative to the largest coordinate: below this, positions lose the spacing to
// double rounding (1e-12 is about 4500 ulps), and particles coincide for the triangulation.
constexpr double MIN_RELATIVE_SPACING = 1e-12;
// toml++ 3.3 walks the table tree recursively after parsing (parser::update_region_ends), so a
// key of some 10^4 dotted parts overflows the stack: `a.a.(...).a = 1` with 5e4 parts crashed
// tsph-engine (SIGSEGV), 2e4 did not. Scene keys have at most 4 parts.
constexpr int MAX_KEY_PARTS = 16;
constexpr std::size_t MAX_SCENE_BYTES = std::size_t(16) << 20;  // a scene file is a few kB

/// `s` as it may appear in a message: control bytes as \xNN, cut after MAX_ECHO bytes (at a
/// UTF-8 character boundary), so a 10 MB string or terminal escape codes in a scene do not end
/// up on stderr.
inline std::string printable(std::string_view s) {
  static const char* const HEX = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto b = static_cast<unsigned char>(s[i]);
    if (out.size() >= MAX_ECHO && (b & 0xc0) != 0x80)
      return out + "...(" + std::to_string(s.size()) + " bytes)";
    if (b < 0x20 || b == 0x7f) {
      out += std::string("\\x") + HEX[b >> 4] + HEX[b & 15];
      continue;
    }
    // Invisible code points (C1 controls, zero-width and direction marks, BOM) as \u{XXXX}:
    // a key spelled with one must not look like the key it imitates.
    unsigned cp = 0;
    std::size_t len = 1;
    if ((b & 0xe0) == 0xc0 && i + 1 < s.size()) {
      cp = (b & 0x1fu) << 6 | (static_cast<unsigned char>(s[i + 1]) & 0x3fu);
      len = 2;
    } else if ((b & 0xf0) == 0xe0 && i + 2 < s.size()) {
      cp = (b & 0x0fu) << 12 | (static_cast<unsigned char>(s[i + 1]) & 0x3fu) << 6 |
           (static_cast<unsigned char>(s[i + 2]) & 0x3fu);
      len = 3;
    }
    const bool invisible = (cp >= 0x80 && cp <= 0xa0) || cp == 0xad ||
                           (cp >= 0x200b && cp <= 0x200f) || (cp >= 0x2028 && cp <= 0x202e) ||
                           (cp >= 0x2060 && cp <= 0x2064) || cp == 0xfeff;
    if (len > 1 && invisible) {
      char u[16];
      std::snprintf(u, sizeof u, "\\u{%04x}", cp);
      out += u;
      i += len - 1;
    } else {
      out += s[i];
    }
  }
  return out;
}
// END hostile

inline std::string quoted(std::string_view s) {
  return "\"" + printable(s) + "\"";
}

inline std::string join(const std::vector<std::string>& words) {
  std::string s;
  for (const auto& w : words) s += (s.empty() ? "" : ", ") + w;
  return s;
}

inline std::string indexed(const std::string& key, std::size_t i) {
  return key + "[" + std::to_string(i) + "]";
}

/// Knows the file name, and turns a node into "file:line" for errors.
class Context {
 public:
  explicit Context(std::string name) : name_(std::move(name)) {}

  [[noreturn]] void fail(const toml::node* at, const std::string& key,
                         const std::string& what) const {
    const auto [file, line] = where(at);
    throw SceneError(file, line, key, what);
  }

  /// The file (or "--set") and the line (0 when none) of a node, as errors name them.
  std::pair<std::string, int> where(const toml::node* at) const {
    if (!at) return {name_, 0};
    const toml::source_region& src = at->source();
    // The line of "v = <value>" in an override would mean nothing to the user.
    if (src.path && *src.path == OVERRIDE_SOURCE) return {OVERRIDE_SOURCE, 0};
    return {name_, static_cast<int>(src.begin.line)};
  }

 private:
  std::string name_;
};

// ---- Single nodes ------------------------------------------------------------------------------

inline double to_number(const Context& c, const toml::node& n, const std::string& key) {
  double x = 0;
  if (const auto* i = n.as_integer())
    x = static_cast<double>(i->get());
  else if (const auto* f = n.as_floating_point())
    x = f->get();
  else
    c.fail(&n, key, "must be a number, got a " + type_name(n));
  if (!std::isfinite(x)) c.fail(&n, key, "must be a finite number, got " + fmt(x));
  return x;
}

inline std::int64_t to_integer(const Context& c, const toml::node& n, const std::string& key) {
  if (const auto* i = n.as_integer()) return i->get();
  c.fail(&n, key, "must be an integer, got a " + type_name(n));
}

inline std::string to_string(const Context& c, const toml::node& n, const std::string& key) {
  if (const auto* s = n.as_string()) return s->get();
  c.fail(&n, key, "must be a string, got a " + type_name(n));
}

inline bool to_bool(const Context& c, const toml::node& n, const std::string& key) {
  if (const auto* b = n.as_boolean()) return b->get();
  c.fail(&n, key, "must be true or false, got a " + type_name(n));
}

inline const toml::array& to_array(const Context& c, const toml::node& n, const std::string& key) {
  if (const auto* a = n.as_array()) return *a;
  c.fail(&n, key, "must be an array, got a " + type_name(n));
}

/// An array of numbers; `want` = 0 accepts any length, else `why` explains the length.
inline std::vector<double> to_numbers(const Context& c, const toml::node& n, const std::string& key,
                                      std::size_t want = 0, const std::string& why = "") {
  const toml::array& a = to_array(c, n, key);
  if (want != 0 && a.size() != want)
    c.fail(&n, key,
           "must have " + std::to_string(want) + (want == 1 ? " entry" : " entries") + why +
               ", got " + std::to_string(a.size()));
  std::vector<double> out;
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(to_number(c, a[i], indexed(key, i)));
  return out;
}

// ---- Tables ------------------------------------------------------------------------------------

/// Reads one table: checks its keys against `keys` at construction, then reads them by name.
class TableReader {
 public:
  TableReader(const Context& c, const toml::table& t, std::string path,
              std::vector<std::string> keys)
      : c_(c), t_(t), path_(std::move(path)), keys_(std::move(keys)) {
    for (auto&& [k, v] : t_) {
      if (std::find(keys_.begin(), keys_.end(), k.str()) == keys_.end())
        c_.fail(&v, key(printable(k.str())),
                "unknown key; " +
                    (path_.empty() ? std::string("the top level") : "'" + path_ + "'") + " takes " +
                    join(keys_));
    }
  }

  const Context& context() const { return c_; }
  const toml::table& table() const { return t_; }
  std::string key(std::string_view k) const {
    return path_.empty() ? std::string(k) : path_ + "." + std::string(k);
  }
  const toml::node* get(std::string_view k) const { return t_.get(k); }
  bool has(std::string_view k) const { return get(k) != nullptr; }

  /// Fails at key k (at its line when present, else at the table's).
  [[noreturn]] void fail(std::string_view k, const std::string& what) const {
    const toml::node* n = get(k);
    c_.fail(n ? n : &t_, key(k), what);
  }
  /// Fails at element i of the array at key k.
  [[noreturn]] void fail_element(std::string_view k, std::size_t i, const std::string& what) const {
    c_.fail(get(k)->as_array()->get(i), indexed(key(k), i), what);
  }

  const toml::node& required(std::string_view k) const {
    if (const toml::node* n = get(k)) return *n;
    c_.fail(&t_, key(k), "missing; this key is required");
  }

  double number(std::string_view k) const { return to_number(c_, required(k), key(k)); }
  double number(std::string_view k, double fallback) const { return has(k) ? number(k) : fallback; }
  std::int64_t integer(std::string_view k, std::int64_t fallback) const {
    return has(k) ? to_integer(c_, *get(k), key(k)) : fallback;
  }
  std::string string(std::string_view k) const { return to_string(c_, required(k), key(k)); }
  std::string string(std::string_view k, const std::string& fallback) const {
    return has(k) ? string(k) : fallback;
  }
  bool boolean(std::string_view k, bool fallback) const {
    return has(k) ? to_bool(c_, *get(k), key(k)) : fallback;
  }
  std::vector<double> numbers(std::string_view k, std::size_t want = 0,
                              const std::string& why = "") const {
    return to_numbers(c_, required(k), key(k), want, why);
  }

  const toml::table& subtable(std::string_view k) const {
    const toml::node& n = required(k);
    if (const auto* t = n.as_table()) return *t;
    c_.fail(&n, key(k), "must be a table, got a " + type_name(n));
  }
  /// The elements of an optional array of tables ([[k]]), each checked to be a table.
  std::vector<const toml::table*> tables(std::string_view k) const {
    std::vector<const toml::table*> out;
    if (!has(k)) return out;
    const toml::array& a = to_array(c_, *get(k), key(k));
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_table()) fail_element(k, i, "must be a table, got a " + type_name(a[i]));
      out.push_back(a[i].as_table());
    }
    return out;
  }

  /// Which one of the alternative keys `forms` the table holds; fails unless exactly one.
  std::string only_one_of(const std::vector<std::string>& forms, const std::string& expected,
                          const toml::node& at) const {
    std::vector<std::string> present;
    for (const auto& f : forms)
      if (has(f)) present.push_back(f);
    if (present.size() != 1)
      c_.fail(&at, path_,
              "must be " + expected + ", got " +
                  (present.empty() ? "none of " + join(forms) : "more than one: " + join(present)));
    return present.front();
  }

 private:
  const Context& c_;
  const toml::table& t_;
  std::string path_;
  std::vector<std::string> keys_;
};

// ---- Shared pieces -----------------------------------------------------------------------------

inline std::string per_axis(int dim) {
  return dim == 1 ? " (one per axis of a \"line\" scene)"
                  : " (one per axis of a \"rectangle\" scene)";
}

inline bool needs_2d(Component comp) {
  return comp == Component::VelocityY || comp == Component::StressYY || comp == Component::StressXY;
}

/// The five component keys (velocity_x ...) in Component order.
inline std::vector<std::string> component_keys() {
  std::vector<std::string> keys;
  for (int i = 0; i < COMPONENTS; ++i) keys.push_back(component_key(Component(i)));
  return keys;
}

inline void check_component_allowed(const TableReader& r, Component comp, int dim) {
  if (dim == 1 && needs_2d(comp))
    r.fail(component_key(comp),
           "a \"line\" (1D) scene has only velocity_x and stress_xx; this component needs a "
           "\"rectangle\" scene");
}

const char* const TIME_FORMS =
    "a number, { step = v, from_s = 0, to_s = 1e300 }, { table = [[t0, v0], [t1, v1], ...] }, "
    "{ sine = A, frequency_hz = f, phase_rad = 0, offset = 0 } or { formula = \"f(t)\" }";

/// A function of time (a number, or one of the forms of TIME_FORMS), and of space (initial
/// fields): engine/src/scene/functions.cpp.
TimeFunction parse_time_function(const Context& c, const toml::node& n, const std::string& key);
SpaceFunction parse_space_function(const Context& c, const toml::node& n, const std::string& key,
                                   int dim);

}  // namespace tsph::scene_file
