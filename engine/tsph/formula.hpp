#pragma once
// A formula of x, y and t written in a scene file, compiled by muparser (host only).
// The engine evaluates it once per particle for an initial field and once per step and group for
// a boundary value, on the host; a kernel never sees it (docs/scenes.md, "Formulas").
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace tsph {

/// Where a formula was written, for its errors: the scene file, the line and the dotted key.
struct FormulaSource {
  std::string file;
  int line = 0;
  std::string key;
  std::string shown;  // the formula as a message may quote it (control bytes escaped, cut short)
};

/// The formula does not compile: muparser's message, with the position and the offending token.
struct FormulaError : std::runtime_error {
  FormulaError(const std::string& what, int position, std::string token)
      : std::runtime_error(what), position(position), token(std::move(token)) {}
  int position;  // 0-based character offset in the formula; -1 when muparser gives none
  std::string token;
};

class Formula {
 public:
  Formula();
  /// Compiles `text` with the variables `variables` (some of "x", "y", "t"), the constants pi
  /// and e, and muparser's functions and operators. Throws FormulaError.
  Formula(std::string text, std::vector<std::string> variables, FormulaSource where);
  Formula(const Formula& o);
  Formula& operator=(const Formula& o);
  Formula(Formula&&) noexcept;
  Formula& operator=(Formula&&) noexcept;
  ~Formula();

  /// The value at (x, y, t); a variable the formula does not have is ignored. Throws SceneError
  /// (the formula's file, line and key, and the point) when the value is not finite. Not
  /// thread-safe: one Formula is evaluated by one thread at a time.
  double operator()(double x, double y, double t) const;

  const std::string& text() const { return text_; }
  bool operator==(const Formula& o) const { return text_ == o.text_ && variables_ == o.variables_; }

 private:
  struct Compiled;
  std::string text_;
  std::vector<std::string> variables_;
  FormulaSource where_;
  std::unique_ptr<Compiled> compiled_;
};

}  // namespace tsph
