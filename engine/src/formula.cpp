// Scene formulas on muparser: compiled once from the text, then evaluated from its bytecode.
#include "tsph/formula.hpp"

#include <muParser.h>

#include <cmath>
#include <sstream>

#include "tsph/scene.hpp"

namespace tsph {

// muparser binds variables by address, so each Formula owns its parser and the doubles it reads;
// a copy compiles the text again rather than sharing them.
struct Formula::Compiled {
  mu::Parser parser;
  double x = 0, y = 0, t = 0;

  Compiled(const std::string& text, const std::vector<std::string>& variables) {
    parser.DefineConst("pi", M_PI);
    parser.DefineConst("e", M_E);
    for (const auto& v : variables) {
      if (v == "x") parser.DefineVar("x", &x);
      if (v == "y") parser.DefineVar("y", &y);
      if (v == "t") parser.DefineVar("t", &t);
    }
    try {
      parser.SetExpr(text);
      parser.Eval();  // muparser parses on the first evaluation: syntax errors show here
    } catch (const mu::Parser::exception_type& e) {
      // The caller says where, from the position: muparser's own "at position N" goes.
      std::string what = e.GetMsg();
      if (!what.empty() && what.back() == '.') what.pop_back();
      for (const char* phrase : {" found at position ", " at position "}) {
        const auto at = what.find(phrase);
        if (at != std::string::npos) {
          what.erase(at);
          break;
        }
      }
      throw FormulaError(what, e.GetPos(), e.GetToken());
    }
  }
};

Formula::Formula() = default;

Formula::Formula(std::string text, std::vector<std::string> variables, FormulaSource where)
    : text_(std::move(text)),
      variables_(std::move(variables)),
      where_(std::move(where)),
      compiled_(std::make_unique<Compiled>(text_, variables_)) {}

Formula::Formula(const Formula& o)
    : text_(o.text_),
      variables_(o.variables_),
      where_(o.where_),
      compiled_(o.compiled_ ? std::make_unique<Compiled>(text_, variables_) : nullptr) {}

Formula& Formula::operator=(const Formula& o) {
  if (this != &o) *this = Formula(o);
  return *this;
}

Formula::Formula(Formula&&) noexcept = default;
Formula& Formula::operator=(Formula&&) noexcept = default;
Formula::~Formula() = default;

double Formula::operator()(double x, double y, double t) const {
  if (!compiled_) return 0;
  Compiled& c = *compiled_;
  c.x = x;
  c.y = y;
  c.t = t;
  const double v = c.parser.Eval();
  if (std::isfinite(v)) return v;
  std::ostringstream at;
  at.precision(17);
  const char* sep = "";
  for (const auto& name : variables_) {
    at << sep << name << " = " << (name == "x" ? x : name == "y" ? y : t);
    sep = ", ";
  }
  throw SceneError(where_.file, where_.line, where_.key,
                   "the formula \"" + where_.shown + "\" is " +
                       (std::isnan(v) ? "nan" : "infinite") +
                       (variables_.empty() ? std::string() : " at " + at.str()));
}

}  // namespace tsph
