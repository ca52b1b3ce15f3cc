// The Python module `tsph` (docs/python.md): scenes from files, text or dicts, --set overrides,
// runs through the same run_scene as tsph-engine, and their results as numpy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tsph/backend.hpp"
#include "tsph/run.hpp"
#include "tsph/run_folder.hpp"
#include "tsph/scene.hpp"

namespace py = pybind11;

namespace {

// ---- Python values as TOML text --------------------------------------------------------------
// A dict scene is written as TOML and parsed by the engine's own parser, so a dict and a file with
// the same content are the same scene, validated the same way. Floats are written by Python's
// repr (the shortest text that reads back to the same double).

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (const unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += char(ch);
    } else if (ch < 0x20 || ch == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", unsigned(ch));
      out += b;
    } else {
      out += char(ch);
    }
  }
  return out + "\"";
}

std::string toml_key(const std::string& k) {
  bool bare = !k.empty();
  for (const unsigned char ch : k) bare = bare && (std::isalnum(ch) || ch == '_' || ch == '-');
  return bare ? k : toml_string(k);
}

bool is_list(const py::handle& v) {
  return py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v);
}

/// A non-empty list of dicts: an array of tables ([[boundary]]).
bool is_table_array(const py::handle& v) {
  if (!is_list(v) || py::len(v) == 0) return false;
  for (const auto& e : v)
    if (!py::isinstance<py::dict>(e)) return false;
  return true;
}

/// `v` as a TOML value on one line (arrays and inline tables); `key` names it in a TypeError.
std::string toml_value(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return py::str(v);
  if (py::isinstance<py::float_>(v))
    return py::repr(py::float_(py::reinterpret_borrow<py::object>(v)));
  if (py::isinstance<py::str>(v)) return toml_string(v.cast<std::string>());
  if (py::hasattr(v, "__index__")) return py::str(py::int_(py::reinterpret_borrow<py::object>(v)));
  if (py::hasattr(v, "__float__"))  // numpy's floating scalars
    return py::repr(py::float_(py::reinterpret_borrow<py::object>(v)));
  if (is_list(v)) {
    std::string out = "[";
    for (const auto& e : v) out += (out.size() > 1 ? ", " : "") + toml_value(e, key);
    return out + "]";
  }
  if (py::isinstance<py::dict>(v)) {
    std::string out = "{";
    for (const auto& [k, e] : v.cast<py::dict>()) {
      const std::string name = py::str(k);
      out +=
          (out.size() > 1 ? ", " : " ") + toml_key(name) + " = " + toml_value(e, key + "." + name);
    }
    return out + (out.size() > 1 ? " }" : "}");
  }
  throw py::type_error("scene key '" + key + "': cannot write a " +
                       std::string(py::str(py::type::of(v).attr("__name__"))) + " as a TOML value");
}

/// The table `d` at dotted `path`: its plain keys, then its tables and arrays of tables.
void toml_table(std::string& out, const std::string& path, const py::dict& d) {
  for (const auto& [k, v] : d)
    if (!py::isinstance<py::dict>(v) && !is_table_array(v)) {
      const std::string name = py::str(k);
      out += toml_key(name) + " = " + toml_value(v, path.empty() ? name : path + "." + name) + "\n";
    }
  for (const auto& [k, v] : d) {
    const std::string sub = (path.empty() ? "" : path + ".") + toml_key(py::str(k));
    if (py::isinstance<py::dict>(v)) {
      out += "\n[" + sub + "]\n";
      toml_table(out, sub, v.cast<py::dict>());
    } else if (is_table_array(v)) {
      for (const auto& e : v) {
        out += "\n[[" + sub + "]]\n";
        toml_table(out, sub, e.cast<py::dict>());
      }
    }
  }
}

// ---- Kokkos ----------------------------------------------------------------------------------
// Kokkos starts once per process, at the first run or check (so that run's `threads` is the
// thread count; a later different one is refused), and stops at interpreter exit.

int kokkos_threads(std::optional<int> threads) {
  if (threads && *threads < 1)
    throw py::value_error("threads=" + std::to_string(*threads) + ": expected 1 or more");
  if (!Kokkos::is_initialized()) {
    // As tsph-engine: unset, OpenMP leaves the threads unbound and Kokkos warns on every run.
    ::setenv("OMP_PROC_BIND", "false", 0);
    Kokkos::InitArguments args;
    args.num_threads = threads.value_or(-1);
    Kokkos::initialize(args);
    py::module_::import("atexit").attr("register")(py::cpp_function([] {
      if (Kokkos::is_initialized()) Kokkos::finalize();
    }));
  }
  const int running = tsph::DefaultExecSpace::concurrency();
  if (threads && *threads != running)
    throw py::value_error("threads=" + std::to_string(*threads) + ": Kokkos runs with " +
                          std::to_string(running) +
                          " threads in this process (set by the first run); it cannot change");
  return running;
}

// ---- Scene -----------------------------------------------------------------------------------

/// A parsed and validated scene, with the text and overrides it came from (a run stores them in
/// its checkpoints, as tsph-engine does).
struct PyScene {
  std::string text, name;
  std::vector<std::string> overrides;
  tsph::Scene scene;

  PyScene(std::string t, std::string n) : text(std::move(t)), name(std::move(n)) {
    scene = tsph::parse_scene(text, name, overrides);
  }
  /// As --set key=value: the whole scene is validated again; on an error nothing changes.
  void set(const std::string& key, const py::handle& value) {
    auto next = overrides;
    next.push_back(key + "=" + toml_value(value, key));
    scene = tsph::parse_scene(text, name, next);
    overrides = std::move(next);
  }
};

// ---- Run -------------------------------------------------------------------------------------

struct PyRun {
  std::string status, message;
  long steps = 0;
  py::dict summary, energy, probes, series, fields;
};

py::array_t<double> array_of(const std::vector<double>& v) {
  py::array_t<double> a(py::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

/// Column -> array of one series, as its CSV holds it.
py::dict columns_of(const tsph::RunRecord::Series& s) {
  py::dict d;
  for (std::size_t c = 0; c < s.columns.size(); ++c) {
    py::array_t<double> a(py::ssize_t(s.rows.size()));
    double* p = a.mutable_data();
    for (std::size_t r = 0; r < s.rows.size(); ++r) p[r] = s.rows[r][c];
    d[py::str(s.columns[c])] = a;
  }
  return d;
}

/// The arrays of a real snapshot in the layout of its .vtp: x and y, scalars (n), vectors (n, 3)
/// and tensors (n, 9) with absent components 0, integers as int64.
py::dict fields_of(const tsph::Snapshot& s) {
  py::dict d;
  if (s.n == 0) return d;
  const auto n = py::ssize_t(s.n);
  d["x"] = array_of(s.x);
  if (!s.y.empty()) d["y"] = array_of(s.y);
  for (const auto& [name, v] : s.scalars) d[py::str(name)] = array_of(v);
  const auto components = [&](const auto& c, py::ssize_t k) {
    py::array_t<double> a({n, k});
    auto m = a.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i)
      for (py::ssize_t j = 0; j < k; ++j) m(i, j) = c[j].empty() ? 0.0 : c[j][i];
    return a;
  };
  for (const auto& [name, c] : s.vectors) d[py::str(name)] = components(c, 3);
  for (const auto& [name, c] : s.tensors) d[py::str(name)] = components(c, 9);
  for (const auto& [name, v] : s.integers) {
    py::array_t<std::int64_t> a(n);
    std::copy(v.begin(), v.end(), a.mutable_data());
    d[py::str(name)] = a;
  }
  return d;
}

PyRun run(const PyScene& scene, std::optional<std::string> out_dir, std::optional<int> threads,
          bool overwrite) {
  kokkos_threads(threads);
  tsph::RunOptions options;
  options.write_files = out_dir.has_value();
  options.out_dir = out_dir.value_or("");
  options.scene_text = scene.text;
  options.overrides = scene.overrides;
  tsph::RunRecord record;
  options.record = &record;
  // The folder as tsph-engine makes it: locked, refused if it holds another run's files.
  std::unique_ptr<tsph::RunFolder> folder;
  const auto mode = overwrite ? tsph::RunFolder::Mode::Overwrite : tsph::RunFolder::Mode::Fresh;
  if (options.write_files)
    options.before_writing = [&] {
      folder = std::make_unique<tsph::RunFolder>(options.out_dir, mode);
    };
  tsph::RunSummary sum;
  {
    py::gil_scoped_release free_python;
    sum = tsph::run_scene(scene.scene, options);
  }
  PyRun r;
  r.status = sum.status;
  r.message = sum.message;
  r.steps = sum.steps;
  r.summary = py::module_::import("json").attr("loads")(tsph::summary_json(sum));
  for (const auto& s : record.series) {
    py::dict d = columns_of(s);
    r.series[py::str(s.name)] = d;
    if (s.name == "energy") r.energy = d;
    if (s.name == "probes") r.probes = d;
  }
  r.fields = fields_of(record.last_snapshot);
  return r;
}

}  // namespace

PYBIND11_MODULE(tsph, m) {
  m.doc() = "tsph: Updated-Lagrangian Taylor-SPH for solid elastodynamics (docs/python.md)";
  m.attr("__version__") = tsph::VERSION;
  m.attr("backend") = tsph::BACKEND_NAME;

  // tsph.SceneError(ValueError): the engine's message (file, line, key), and those three as
  // attributes.
  static py::exception<tsph::SceneError> scene_error(m, "SceneError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const tsph::SceneError& e) {
      py::object err = py::handle(scene_error.ptr())(e.what());  // an instance, not raised yet
      err.attr("file") = e.file;
      err.attr("line") = e.line;
      err.attr("key") = e.key;
      PyErr_SetObject(scene_error.ptr(), err.ptr());
    }
  });

  py::class_<PyScene>(m, "Scene", "A parsed and validated scene")
      .def_static(
          "from_file",
          [](const std::string& path) { return PyScene(tsph::read_scene_text(path), path); },
          py::arg("path"), "Reads a scene file (TOML)")
      .def_static(
          "from_text",
          [](const std::string& text, const std::string& name) { return PyScene(text, name); },
          py::arg("text"), py::arg("name") = "<text>",
          "A scene from TOML text; `name` stands for the file in messages")
      .def_static(
          "from_dict",
          [](const py::dict& d, const std::string& name) {
            std::string text;
            toml_table(text, "", d);
            return PyScene(text, name);
          },
          py::arg("scene"), py::arg("name") = "<dict>",
          "A scene from a nested dict, as the TOML file would be (tomllib.load gives one)")
      .def("set", &PyScene::set, py::arg("key"), py::arg("value"),
           "As tsph-engine's --set key=value: validates at once, raises tsph.SceneError")
      .def(
          "check",
          [](const PyScene& s) {
            kokkos_threads(std::nullopt);
            tsph::RunOptions options;
            options.validate_only = true;
            options.write_files = false;
            py::gil_scoped_release free_python;
            tsph::run_scene(s.scene, options);
          },
          "Validates as tsph-engine check does (the initial state, the time step, ...)")
      .def_readonly("text", &PyScene::text, "The TOML text, before the overrides")
      .def_readonly("name", &PyScene::name)
      .def_readonly("overrides", &PyScene::overrides, "The set() calls as key=value")
      .def("__repr__", [](const PyScene& s) {
        return "<tsph.Scene " + s.name + " (" + std::to_string(s.overrides.size()) + " overrides)>";
      });

  py::class_<PyRun>(m, "Run", "A finished run: status, summary, series and final fields")
      .def_readonly("status", &PyRun::status, "\"ok\", \"failed\" or \"interrupted\"")
      .def_readonly("message", &PyRun::message)
      .def_readonly("steps", &PyRun::steps)
      .def_readonly("summary", &PyRun::summary, "summary.json as a dict")
      .def_readonly("energy", &PyRun::energy, "energy.csv: column -> array")
      .def_readonly("probes", &PyRun::probes, "probes.csv: column -> array (empty: no probes)")
      .def_readonly("series", &PyRun::series, "every series by name (energy, probes, sif)")
      .def_readonly("fields", &PyRun::fields, "the last real snapshot: array name -> array")
      .def("__repr__", [](const PyRun& r) {
        return "<tsph.Run " + r.status + ", " + std::to_string(r.steps) + " steps>";
      });

  m.def("run", &run, py::arg("scene"), py::arg("out_dir") = py::none(),
        py::arg("threads") = py::none(), py::arg("overwrite") = false,
        "Runs a scene. out_dir: write the run folder tsph-engine run writes (None: nothing). "
        "threads: Kokkos' thread count, fixed by the first run of the process. A blow-up is "
        "status \"failed\", not an exception; a refused scene raises tsph.SceneError.");
}
