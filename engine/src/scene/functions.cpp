// Functions of time (boundary values) and of space (initial fields) in scene files.
#include "scene/reader.hpp"

namespace tsph::scene_file {

namespace {

// A formula is a line or two; muparser's stacks grow with the text, so a megabyte of nested
// parentheses is refused before it is compiled.
constexpr std::size_t MAX_FORMULA_BYTES = 4096;

/// The formula at r's key "formula", compiled with `variables`; a syntax error names the file,
/// the line, the key, the position and the offending token.
Formula read_formula(const TableReader& r, const std::vector<std::string>& variables,
                     const std::string& knows) {
  const toml::node& n = r.required("formula");
  const std::string text = to_string(r.context(), n, r.key("formula"));
  if (text.size() > MAX_FORMULA_BYTES)
    r.fail("formula", "is " + std::to_string(text.size()) +
                          " characters long; a formula has at most " +
                          std::to_string(MAX_FORMULA_BYTES));
  const auto [file, line] = r.context().where(&n);
  try {
    return Formula(text, variables, FormulaSource{file, line, r.key("formula"), printable(text)});
  } catch (const FormulaError& e) {
    std::string what = "the formula " + quoted(text) + " does not parse: " + printable(e.what());
    if (e.position > 0 && std::size_t(e.position) <= text.size())
      what += " (after " + quoted(text.substr(0, std::size_t(e.position))) + ")";
    r.fail("formula", what + "; " + knows);
  }
}

}  // namespace

TimeFunction parse_time_function(const Context& c, const toml::node& n, const std::string& key) {
  TimeFunction f;
  if (n.is_number()) {
    f.value = to_number(c, n, key);
    return f;
  }
  const toml::table* t = n.as_table();
  if (!t) c.fail(&n, key, std::string("must be ") + TIME_FORMS + ", got a " + type_name(n));
  // First every key of every form (catches typos), then only the chosen form's keys.
  const TableReader any(c, *t, key,
                        {"step", "from_s", "to_s", "table", "sine", "frequency_hz", "phase_rad",
                         "offset", "formula"});
  const std::string form = any.only_one_of({"step", "table", "sine", "formula"}, TIME_FORMS, n);
  if (form == "formula") {
    const TableReader r(c, *t, key, {"formula"});
    f.kind = TimeFunction::Kind::Formula;
    f.formula = read_formula(r, {"t"},
                             "a boundary value's formula is a function of t (s) alone, with the "
                             "constants pi and e");
  } else if (form == "step") {
    const TableReader r(c, *t, key, {"step", "from_s", "to_s"});
    f.kind = TimeFunction::Kind::Step;
    f.value = r.number("step");
    f.from = r.number("from_s", 0.0);
    f.to = r.number("to_s", INF);
    if (!(f.from < f.to))
      r.fail("to_s", "must be greater than from_s = " + fmt(f.from) + ", got " + fmt(f.to));
  } else if (form == "table") {
    const TableReader r(c, *t, key, {"table"});
    f.kind = TimeFunction::Kind::Table;
    const toml::array& rows = to_array(c, r.required("table"), r.key("table"));
    if (rows.empty()) r.fail("table", "needs at least one [t_s, value] pair");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const std::string row_key = indexed(r.key("table"), i);
      const auto row = to_numbers(c, rows[i], row_key, 2, " ([t_s, value])");
      if (i > 0 && !(row[0] > f.table.back().first))
        c.fail(&rows[i], row_key,
               "times must be strictly increasing, got " + fmt(row[0]) + " after " +
                   fmt(f.table.back().first));
      f.table.emplace_back(row[0], row[1]);
    }
  } else {
    const TableReader r(c, *t, key, {"sine", "frequency_hz", "phase_rad", "offset"});
    f.kind = TimeFunction::Kind::Sine;
    f.value = r.number("sine");
    f.frequency = r.number("frequency_hz");
    f.phase = r.number("phase_rad", 0.0);
    f.offset = r.number("offset", 0.0);
  }
  return f;
}

SpaceFunction parse_space_function(const Context& c, const toml::node& n, const std::string& key,
                                   int dim) {
  const std::string FORMS =
      dim == 1 ? "a number, { sine = A, wavenumber_rad_m = [kx], phase_rad = 0 }, "
                 "{ linear = [c0, cx] }, { quadratic = [c0, cx, cxx] } or { formula = \"f(x)\" }"
               : "a number, { sine = A, wavenumber_rad_m = [kx, ky], phase_rad = 0 }, "
                 "{ linear = [c0, cx, cy] }, { quadratic = [c0, cx, cy, cxx, cxy, cyy] } or "
                 "{ formula = \"f(x, y)\" }";
  SpaceFunction f;
  if (n.is_number()) {
    f.value = to_number(c, n, key);
    return f;
  }
  const toml::table* t = n.as_table();
  if (!t) c.fail(&n, key, "must be " + FORMS + ", got a " + type_name(n));
  const TableReader any(
      c, *t, key, {"sine", "wavenumber_rad_m", "phase_rad", "linear", "quadratic", "formula"});
  const std::string form = any.only_one_of({"sine", "linear", "quadratic", "formula"}, FORMS, n);
  if (form == "formula") {
    const TableReader r(c, *t, key, {"formula"});
    f.kind = SpaceFunction::Kind::Formula;
    f.formula = dim == 1 ? read_formula(r, {"x"},
                                        "an initial field's formula in a \"line\" scene is a "
                                        "function of x (m) alone, with the constants pi and e")
                         : read_formula(r, {"x", "y"},
                                        "an initial field's formula is a function of x and y (m), "
                                        "with the constants pi and e");
  } else if (form == "sine") {
    const TableReader r(c, *t, key, {"sine", "wavenumber_rad_m", "phase_rad"});
    f.kind = SpaceFunction::Kind::Sine;
    f.value = r.number("sine");
    const auto k = r.numbers("wavenumber_rad_m", dim, per_axis(dim));
    std::copy(k.begin(), k.end(), f.vector.begin());
    f.phase = r.number("phase_rad", 0.0);
  } else if (form == "linear") {
    const TableReader r(c, *t, key, {"linear"});
    f.kind = SpaceFunction::Kind::Linear;
    const auto coef = r.numbers("linear", dim + 1,
                                dim == 1 ? " ([c0, cx] for a \"line\" scene)"
                                         : " ([c0, cx, cy] for a \"rectangle\" scene)");
    f.value = coef[0];
    std::copy(coef.begin() + 1, coef.end(), f.vector.begin());
  } else if (form == "quadratic") {
    const TableReader r(c, *t, key, {"quadratic"});
    f.kind = SpaceFunction::Kind::Quadratic;
    const auto coef = r.numbers("quadratic", dim == 1 ? 3 : 6,
                                dim == 1 ? " ([c0, cx, cxx] for a \"line\" scene)"
                                         : " ([c0, cx, cy, cxx, cxy, cyy] for a 2D scene)");
    f.value = coef[0];
    f.vector[0] = coef[1];
    if (dim == 1) {
      f.second[0] = coef[2];
    } else {
      f.vector[1] = coef[2];
      std::copy(coef.begin() + 3, coef.end(), f.second.begin());
    }
  }
  return f;
}

}  // namespace tsph::scene_file
