// The scene's own small functions (parsing lives in engine/src/scene/).
#include <algorithm>
#include <cmath>

#include "tsph/scene.hpp"

namespace tsph {

double Material::wave_speed() const {
  const double E = youngs_modulus, nu = poisson_ratio, rho = density;
  switch (model) {
    case MaterialModel::Bar1D:
      return std::sqrt(E / rho);
    case MaterialModel::PlaneStress:
      return std::sqrt(E / (rho * (1 - nu * nu)));
    case MaterialModel::PlaneStrain:
      return std::sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho));
  }
  return 0;
}

double Material::shear_speed() const {
  if (model == MaterialModel::Bar1D) return 0;
  return std::sqrt(youngs_modulus / (2 * (1 + poisson_ratio)) / density);
}

double TimeFunction::operator()(double t) const {
  switch (kind) {
    case Kind::Constant:
      return value;
    case Kind::Step:
      return (t >= from && t < to) ? value : 0.0;  // half-open, docs/method.md §5.8
    case Kind::Table: {
      if (table.empty()) return 0;
      if (t <= table.front().first) return table.front().second;
      if (t >= table.back().first) return table.back().second;
      auto hi = std::upper_bound(table.begin(), table.end(), t,
                                 [](double a, const std::pair<double, double>& p) { return a < p.first; });
      auto lo = hi - 1;
      const double s = (t - lo->first) / (hi->first - lo->first);
      return lo->second + s * (hi->second - lo->second);
    }
    case Kind::Sine:
      return offset + value * std::sin(2 * M_PI * frequency * t + phase);
    case Kind::Formula:
      return formula(0, 0, t);
  }
  return 0;
}

bool TimeFunction::operator==(const TimeFunction& o) const {
  return kind == o.kind && value == o.value && from == o.from && to == o.to && table == o.table &&
         frequency == o.frequency && phase == o.phase && offset == o.offset && formula == o.formula;
}

double SpaceFunction::operator()(double x, double y) const {
  switch (kind) {
    case Kind::Constant:
      return value;
    case Kind::Sine:
      return value * std::sin(vector[0] * x + vector[1] * y + phase);
    case Kind::Linear:
      return value + vector[0] * x + vector[1] * y;
    case Kind::Quadratic:
      return value + vector[0] * x + vector[1] * y + second[0] * x * x + second[1] * x * y +
             second[2] * y * y;
    case Kind::Formula:
      return formula(x, y, 0);
  }
  return 0;
}

namespace {
/// Whether (x, y) lies within `tol` of the segment p q.
bool near_segment(double x, double y, std::array<double, 2> p, std::array<double, 2> q,
                  double tol) {
  const double ex = q[0] - p[0], ey = q[1] - p[1];
  const double len2 = ex * ex + ey * ey;
  double s = len2 > 0 ? ((x - p[0]) * ex + (y - p[1]) * ey) / len2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  const double dx = x - (p[0] + s * ex), dy = y - (p[1] + s * ey);
  return dx * dx + dy * dy <= tol * tol;
}
}  // namespace

bool Selector::contains(double x, double y, double tol_used) const {
  switch (kind) {
    case Kind::LineX:
      return std::abs(x - a[0]) <= tol_used;
    case Kind::LineY:
      return std::abs(y - a[0]) <= tol_used;
    case Kind::Box:
      return x >= a[0] - tol_used && x <= a[2] + tol_used && y >= a[1] - tol_used &&
             y <= a[3] + tol_used;
    case Kind::Segment:
      return near_segment(x, y, {a[0], a[1]}, {a[2], a[3]}, tol_used);
    case Kind::Circle:
      return std::abs(std::hypot(x - a[0], y - a[1]) - a[2]) <= tol_used;
    case Kind::Point:
      return std::hypot(x - a[0], y - a[1]) <= tol_used;
    case Kind::Loop:
      for (std::size_t k = 0; k < loop.size(); ++k)
        if (near_segment(x, y, loop[k], loop[(k + 1) % loop.size()], tol_used)) return true;
      return false;
  }
  return false;
}

const char* component_key(Component c) {
  switch (c) {
    case Component::VelocityX:
      return "velocity_x";
    case Component::VelocityY:
      return "velocity_y";
    case Component::StressXX:
      return "stress_xx";
    case Component::StressYY:
      return "stress_yy";
    case Component::StressXY:
      return "stress_xy";
  }
  return "?";
}

double Scene::spacing() const {
  double s = particles.spacing(0);
  if (dim() == 2) s = std::min(s, particles.spacing(1));
  return s;
}

static std::string format_error(const std::string& file, int line, const std::string& key,
                                const std::string& what) {
  std::string s = file.empty() ? std::string("<scene>") : file;
  if (line > 0) s += ":" + std::to_string(line);
  s += ": ";
  if (!key.empty()) s += "'" + key + "': ";
  return s + what;
}

SceneError::SceneError(const std::string& f, int l, const std::string& k, const std::string& w)
    : std::runtime_error(format_error(f, l, k, w)), file(f), key(k), line(l) {}

}  // namespace tsph
