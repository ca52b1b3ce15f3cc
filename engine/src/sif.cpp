#include "tsph/sif.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace tsph {

SifSampler::SifSampler(const Scene& scene, const InitialState& init) {
  const SifOptions& o = scene.sif;
  const double tol = o.tol >= 0 ? o.tol : 0.25 * scene.min_spacing();
  const double ax = o.ahead[0], ay = o.ahead[1];
  normal_axis_ = ax != 0 ? 1 : 0;                         // the axis across the crack line
  normal_stress_ = normal_axis_ == 1 ? 1 /*YY*/ : 0 /*XX*/;
  scale_ = o.sigma0 * std::sqrt(o.height);
  t_c_ = o.height / scene.material.wave_speed();

  std::vector<std::pair<double, int>> ligament;         // (r, particle)
  std::map<long, std::vector<int>> behind;              // distance key -> particles
  double side_sum = 0;
  const double ux = -ay, uy = ax;                       // normal n: ahead turned +90°
  for (std::size_t i = 0; i < init.size(); ++i) {
    const double px = init.x[i] - o.tip[0], py = init.y[i] - o.tip[1];
    const double along = px * ax + py * ay, across = px * ux + py * uy;
    side_sum += across;
    if (std::abs(across) > tol) continue;
    if (along > tol)
      ligament.emplace_back(along, int(i));
    else if (along < -tol)
      behind[std::lround(-along / tol)].push_back(int(i));
  }
  body_side_ = side_sum >= 0 ? 1 : -1;
  std::sort(ligament.begin(), ligament.end());
  auto add = [&](int i) {
    particles_.push_back(i);
    return particles_.size() - 1;
  };
  for (const auto& [r, i] : ligament) {
    const bool in_window = r >= o.window[0] && r <= o.window[1];
    const bool near_tip = ahead_.size() < 4;
    if (!in_window && !near_tip) continue;
    const std::size_t k = add(i);
    if (in_window) fit_.emplace_back(k, r);
    if (near_tip) ahead_.push_back(k);
  }
  for (const auto& [key, ps] : behind) {
    if (faces_.size() == 4) break;
    Face f;
    for (int i : ps) {
      const int face = init.face.empty() ? 0 : init.face[i];
      if (face < 0)
        f.lower = int(add(i));
      else
        f.upper = int(add(i));
    }
    if (f.upper >= 0) faces_.push_back(f);
  }
  if (fit_.size() < 2)
    throw SceneError(scene.file, 0, "sif.window_m",
                     "holds " + std::to_string(fit_.size()) +
                         " ligament particles; the stress fit needs at least 2");
}

SifSample SifSampler::evaluate(const std::vector<double>& rows, int stride) const {
  auto value = [&](std::size_t k, int field) { return rows[k * stride + field]; };
  const int sig = 2 + normal_stress_, vel = normal_axis_;
  SifSample s;
  // Least-squares line K_app(r) = K + b r.
  double n = 0, sr = 0, sk = 0, srr = 0, srk = 0;
  std::vector<double> kr;
  for (const auto& [k, r] : fit_) {
    const double ka = std::sqrt(2 * M_PI * r) * value(k, sig);
    kr.push_back(ka);
    n += 1;
    sr += r;
    sk += ka;
    srr += r * r;
    srk += r * ka;
  }
  const double det = n * srr - sr * sr;
  const double b = det != 0 ? (n * srk - sr * sk) / det : 0.0;
  s.k = (sk - b * sr) / n;
  s.k_normalised = s.k / scale_;
  double res = 0;
  for (std::size_t j = 0; j < fit_.size(); ++j) {
    const double e = kr[j] - (s.k + b * fit_[j].second);
    res += e * e;
  }
  s.fit_residual = std::sqrt(res / n) / std::abs(scale_);

  auto odd_even = [](const std::vector<double>& v) {
    if (v.size() < 2) return 0.0;
    double alt = 0, mean = 0;
    for (std::size_t j = 0; j < v.size(); ++j) {
      alt += (j % 2 ? -1.0 : 1.0) * v[j];
      mean += std::abs(v[j]);
    }
    return mean > 0 ? std::abs(alt) / mean : 0.0;
  };
  std::vector<double> st, op;
  for (std::size_t k : ahead_) st.push_back(value(k, sig));
  for (const Face& f : faces_) {
    const double vu = value(std::size_t(f.upper), vel);
    op.push_back(f.lower >= 0 ? vu - value(std::size_t(f.lower), vel) : -2 * body_side_ * vu);
  }
  // The odd–even component of an even number of samples only (a trailing odd one would bias it).
  if (st.size() % 2) st.pop_back();
  if (op.size() % 2 && op.size() > 1) op.pop_back();
  s.tip_mode_stress = odd_even(st);
  s.tip_mode_opening = odd_even(op);
  s.opening_velocity = op.empty() ? 0.0 : op.front();
  return s;
}

double freund_normalised(double t_over_tc, double nu) {
  if (t_over_tc < 1) return 0;
  return 2 / (1 - nu) * std::sqrt((1 - 2 * nu) / M_PI) * std::sqrt(t_over_tc - 1);
}

}  // namespace tsph
