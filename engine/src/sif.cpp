#include "tsph/sif.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace tsph {

SifSampler::SifSampler(const Scene& scene, const InitialState& init) {
  const SifOptions& o = scene.sif;
  const double tol = o.tol >= 0 ? o.tol : 0.25 * scene.spacing();
  const double ax = o.ahead[0], ay = o.ahead[1];
  normal_axis_ = ax != 0 ? 1 : 0;                         // the axis across the crack line
  normal_stress_ = normal_axis_ == 1 ? 1 /*YY*/ : 0 /*XX*/;
  opening_sign_ = (normal_axis_ == 1 ? ax : -ay) > 0 ? 1 : -1;  // n = ahead turned +90°, its axis
  scale_ = o.sigma0 * std::sqrt(o.height);
  o_sigma0_ = o.sigma0;
  t_c_ = o.height / scene.material.wave_speed();

  // (r along `ahead`, particle) on the ligament; the particles behind the tip on the crack line
  // by distance.
  const Tip tip = plan_stress_fit(scene, init);
  plan_alternating(scene, init, tip);
  plan_j_domain(scene, init);
  if (fit_.size() < 2)
    throw SceneError(scene.file, scene.line_of("sif.window_m"), "sif.window_m",
                     "holds " + std::to_string(fit_.size()) +
                         " ligament particles; the stress fit needs at least 2");
}

std::size_t SifSampler::add_particle(int i) {
  particles_.push_back(i);
  return particles_.size() - 1;
}

// The stress fit's ligament particles (those in the window), and the first four face positions
// behind the tip (the opening velocity is read at the first).
SifSampler::Tip SifSampler::plan_stress_fit(const Scene& scene, const InitialState& init) {
  const SifOptions& o = scene.sif;
  Tip tip;
  tip.tol = o.tol >= 0 ? o.tol : 0.25 * scene.spacing();
  const double tol = tip.tol, ax = o.ahead[0], ay = o.ahead[1];
  auto& behind = tip.behind;
  std::vector<std::pair<double, int>> ligament;  // (r, particle)
  double side_sum = 0;
  const double ux = -ay, uy = ax;  // normal n: ahead turned +90°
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
  // The window is [r0, r1), to within 1e-6 Δx at both ends: a particle on an end is in (r0) or
  // out (r1) whatever the rounding of its position (a crack along y selects as one along x).
  const double eps = 1e-6 * scene.spacing();
  for (const auto& [r, i] : ligament)
    if (r >= o.window[0] - eps && r < o.window[1] - eps) fit_.emplace_back(add_particle(i), r);
  for (const auto& [key, ps] : behind) {
    if (faces_.size() == 4) break;
    Face f;
    for (int i : ps) {
      const int face = init.face.empty() ? 0 : init.face[i];
      if (face < 0)
        f.lower = int(add_particle(i));
      else
        f.upper = int(add_particle(i));
    }
    if (f.upper >= 0) faces_.push_back(f);
  }
  return tip;
}

// The alternating-mode fits (see the header): particles within 4Δx, faces up to 6 behind.
void SifSampler::plan_alternating(const Scene& scene, const InitialState& init, const Tip& tip) {
  const SifOptions& o = scene.sif;
  const double tol = tip.tol, ax = o.ahead[0], ay = o.ahead[1], ux = -ay, uy = ax;
  const auto& behind = tip.behind;
  const double dx = scene.spacing();
  dx_ = dx;
  std::map<int, std::size_t> at;
  for (std::size_t k = 0; k < particles_.size(); ++k) at.emplace(particles_[k], k);
  auto slot_of = [&](int i) {
    auto it = at.find(i);
    if (it == at.end()) it = at.emplace(i, add_particle(i)).first;
    return it->second;
  };
  for (std::size_t i = 0; i < init.size(); ++i) {
    const double px = init.x[i] - o.tip[0], py = init.y[i] - o.tip[1];
    const double along = px * ax + py * ay, across = px * ux + py * uy;
    const double r = std::hypot(px, py);
    if (r <= tol || r > 4 * dx + tol) continue;
    if (std::abs(across) <= tol && along < 0) continue;  // a face: σ_nn prescribed
    AltPoint p;
    p.k = slot_of(int(i));
    p.rho = r / dx;
    p.theta = std::atan2(body_side_ * across, along);
    p.parity = std::lround(along / dx) % 2 ? -1.0 : 1.0;
    alt_stress_.push_back(p);
  }
  for (const auto& [key, ps] : behind) {
    if (alt_faces_.size() == 6) break;
    Face f;
    for (int i : ps) {
      const int face = init.face.empty() ? 0 : init.face[i];
      (face < 0 ? f.lower : f.upper) = int(slot_of(i));
    }
    if (f.upper >= 0) alt_faces_.push_back(f);
  }
}

// The J-integral domain: every cell with a vertex where q > 0.
void SifSampler::plan_j_domain(const Scene& scene, const InitialState& init) {
  const SifOptions& o = scene.sif;
  const double ax = o.ahead[0], ay = o.ahead[1];
  ahead_x_ = ax;
  ahead_y_ = ay;
  density_ = scene.material.density;
  const double E = scene.material.youngs_modulus, nu = scene.material.poisson_ratio;
  e_prime_ = scene.material.model == MaterialModel::PlaneStrain ? E / (1 - nu * nu) : E;
  bool two_sided = false;
  for (const Face& f : faces_) two_sided = two_sided || f.lower >= 0;
  j_factor_ = two_sided ? 1.0 : 2.0;
  const double r1 = o.window[0], r2 = o.window[1];
  auto weight = [&](int i) {
    const double r = std::hypot(init.x[i] - o.tip[0], init.y[i] - o.tip[1]);
    return r <= r1 ? 1.0 : r >= r2 ? 0.0 : (r2 - r) / (r2 - r1);
  };
  std::map<int, std::size_t> slot;
  for (std::size_t k = 0; k < particles_.size(); ++k) slot.emplace(particles_[k], k);
  if (init.mesh.dim == 2)
    for (std::size_t k = 0; k < init.mesh.cells.size(); ++k) {
      const auto& c = init.mesh.cells[k];
      const double q[3] = {weight(c[0]), weight(c[1]), weight(c[2])};
      if (q[0] == 0 && q[1] == 0 && q[2] == 0) continue;
      Cell cell;
      const double x[3] = {init.x[c[0]], init.x[c[1]], init.x[c[2]]};
      const double y[3] = {init.y[c[0]], init.y[c[1]], init.y[c[2]]};
      const double twice = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
      if (!(std::abs(twice) > 0)) continue;
      cell.area = 0.5 * std::abs(twice) * init.mesh.weight_of(k);
      for (int a = 0; a < 3; ++a) {
        const int b = (a + 1) % 3, d = (a + 2) % 3;
        cell.gx[a] = (y[b] - y[d]) / twice;
        cell.gy[a] = (x[d] - x[b]) / twice;
        cell.q[a] = q[a];
        auto it = slot.find(c[a]);
        if (it == slot.end()) it = slot.emplace(c[a], add_particle(c[a])).first;
        cell.v[a] = int(it->second);
      }
      cells_.push_back(cell);
    }
}

std::vector<double> SifSampler::state() const {
  std::vector<double> s{prev_t_};
  s.insert(s.end(), prev_v_.begin(), prev_v_.end());
  return s;
}

void SifSampler::restore(const std::vector<double>& s) {
  if (s.empty()) return;
  prev_t_ = s[0];
  prev_v_.assign(s.begin() + 1, s.end());
}

SifSample SifSampler::evaluate(const std::vector<double>& rows, int stride, double t) {
  const Fields value{rows, stride};
  SifSample s;
  fit_stress(value, s);
  const double alt_amplitude = fit_tip_modes(value, s);
  const double J = j_integral(value, t);
  s.k_j = (J < 0 ? -1.0 : 1.0) * std::sqrt(std::abs(J) * e_prime_);
  s.k_j_normalised = s.k_j / scale_;
  const double near_j = std::abs(s.k_j) / std::sqrt(2 * M_PI * dx_);
  s.tip_alt_stress_kj = near_j > 0 ? alt_amplitude / near_j : 0.0;
  return s;
}

// Least-squares line K_app(r) = K + b r.
void SifSampler::fit_stress(const Fields& value, SifSample& s) const {
  const int sig = 2 + normal_stress_;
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
}

// The tip modes and the opening velocity; returns |A| of the alternating σ_nn fit (Pa).
double SifSampler::fit_tip_modes(const Fields& value, SifSample& s) const {
  const int sig = 2 + normal_stress_, vel = normal_axis_;
  // (v_upper − v_lower)·n at a face position; one-sided: twice the face's velocity off the line.
  auto opening = [&](const Face& f) {
    const double vu = value(std::size_t(f.upper), vel);
    return opening_sign_ * (f.lower >= 0 ? vu - value(std::size_t(f.lower), vel) : 2 * body_side_ * vu);
  };
  double alt_amplitude = 0;  // |A| of the alternating σ_nn fit (Pa)
  {
    // Terms 1, 3, 5, 6 (terms 2 and 4 have no σ_nn: σ_xx = const, σ_xx ∝ x).
    constexpr int TERMS[4] = {1, 3, 5, 6};
    std::vector<std::vector<double>> basis(4);
    std::vector<double> parity, f;
    for (const AltPoint& p : alt_stress_) {
      for (int t = 0; t < 4; ++t) basis[std::size_t(t)].push_back(williams_normal_stress(TERMS[t], p.rho, p.theta));
      parity.push_back(p.parity);
      f.push_back(value(p.k, sig));
    }
    if (f.size() > 6) {
      const auto c = fit_alternating(basis, parity, f);
      const double near = c[1];  // term 1 at r = Δx ahead: K/√(2πΔx)
      s.near_tip_stress = near / o_sigma0_;
      s.tip_alt_stress = near != 0 ? std::abs(c[0]) / std::abs(near) : 0.0;
      alt_amplitude = std::abs(c[0]);
    }
    std::vector<std::vector<double>> fb(3);
    std::vector<double> fp, fo;
    for (std::size_t j = 0; j < alt_faces_.size(); ++j) {
      const Face& q = alt_faces_[j];
      const double rho = double(j + 1);
      fo.push_back(opening(q));
      fb[0].push_back(std::sqrt(rho));
      fb[1].push_back(rho * std::sqrt(rho));
      fb[2].push_back(rho * rho * std::sqrt(rho));
      fp.push_back(j % 2 ? 1.0 : -1.0);  // (−1)^j, j = 1 at the first face position
    }
    if (fo.size() > 4) {
      const auto c = fit_alternating(fb, fp, fo);
      double rms = 0;
      for (std::size_t j = 0; j < fo.size(); ++j) {
        const double sm = c[1] * fb[0][j] + c[2] * fb[1][j] + c[3] * fb[2][j];
        rms += sm * sm;
      }
      rms = std::sqrt(rms / double(fo.size()));
      s.tip_alt_opening = rms > 0 ? std::abs(c[0]) / rms : 0.0;
    }
  }
  s.opening_velocity = faces_.empty() ? 0.0 : opening(faces_.front());
  return alt_amplitude;
}

// The J integral of this sample; keeps its velocities for the next one's ü.
double SifSampler::j_integral(const Fields& value, double t) {
  // Dynamic J integral, domain form (see the header). Fields per vertex: v (0, 1),
  // σ xx, yy, xy (2, 3, 4), u (5, 6).
  const double ex = ahead_x_, ey = ahead_y_;
  const std::size_t np = particles_.size();
  const bool have_prev = prev_v_.size() == 2 * np && t > prev_t_;
  auto accel = [&](std::size_t k, int i) {  // ü_i at particle slot k (backward difference)
    return (value(k, i) - prev_v_[2 * k + std::size_t(i)]) / (t - prev_t_);
  };
  double J = 0;
  for (const Cell& c : cells_) {
    double du[2][2] = {}, dv[2][2] = {}, ds[3][2] = {}, dq[2] = {};
    double vc[2] = {}, sc[3] = {}, ac[2] = {}, qc = 0;
    for (int a = 0; a < 3; ++a) {
      const std::size_t k = std::size_t(c.v[a]);
      const double g[2] = {c.gx[a], c.gy[a]};
      for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
          du[i][j] += value(k, 5 + i) * g[j];
          dv[i][j] += value(k, i) * g[j];
        }
        for (int m = 0; m < 3; ++m) ds[m][j] += value(k, 2 + m) * g[j];
        dq[j] += c.q[a] * g[j];
      }
      for (int i = 0; i < 2; ++i) vc[i] += value(k, i) / 3;
      if (have_prev)
        for (int i = 0; i < 2; ++i) ac[i] += accel(k, i) / 3;
      for (int m = 0; m < 3; ++m) sc[m] += value(k, 2 + m) / 3;
      qc += c.q[a] / 3;
    }
    const double sig[2][2] = {{sc[0], sc[2]}, {sc[2], sc[1]}};
    const double div[2] = {have_prev ? density_ * ac[0] : ds[0][0] + ds[2][1],
                           have_prev ? density_ * ac[1] : ds[2][0] + ds[1][1]};  // ρ ü
    double u1[2], v1[2];  // derivatives along the crack axis
    for (int i = 0; i < 2; ++i) {
      u1[i] = du[i][0] * ex + du[i][1] * ey;
      v1[i] = dv[i][0] * ex + dv[i][1] * ey;
    }
    const double eps_xy = 0.5 * (du[0][1] + du[1][0]);
    const double W = 0.5 * (sig[0][0] * du[0][0] + sig[1][1] * du[1][1] + 2 * sig[0][1] * eps_xy);
    const double T = 0.5 * density_ * (vc[0] * vc[0] + vc[1] * vc[1]);
    const double e[2] = {ex, ey};
    double flux = 0;
    for (int j = 0; j < 2; ++j) {
      double t = -(W + T) * e[j];
      for (int i = 0; i < 2; ++i) t += sig[i][j] * u1[i];
      flux += t * dq[j];
    }
    double body = 0;
    for (int i = 0; i < 2; ++i) body += div[i] * u1[i] - density_ * vc[i] * v1[i];
    J += c.area * (flux + body * qc);
  }
  J *= j_factor_;
  if (t == t) {  // keep this sample's velocities for the next one
    prev_t_ = t;
    prev_v_.resize(2 * np);
    for (std::size_t k = 0; k < np; ++k)
      for (int i = 0; i < 2; ++i) prev_v_[2 * k + std::size_t(i)] = value(k, i);
  }
  return J;
}

std::vector<double> fit_alternating(const std::vector<std::vector<double>>& basis,
                                    const std::vector<double>& parity, const std::vector<double>& f) {
  // Columns: parity first, then the basis; normal equations M c = b.
  const std::size_t m = basis.size() + 1, n = f.size();
  auto col = [&](std::size_t a, std::size_t i) { return a == 0 ? parity[i] : basis[a - 1][i]; };
  std::vector<double> M(m * m, 0.0), b(m, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t a = 0; a < m; ++a) {
      b[a] += col(a, i) * f[i];
      for (std::size_t c = 0; c < m; ++c) M[a * m + c] += col(a, i) * col(c, i);
    }
  for (std::size_t p = 0; p < m; ++p) {
    std::size_t best = p;
    for (std::size_t r = p + 1; r < m; ++r)
      if (std::abs(M[r * m + p]) > std::abs(M[best * m + p])) best = r;
    if (!(std::abs(M[best * m + p]) > 1e-300)) return std::vector<double>(m, 0.0);
    if (best != p) {
      for (std::size_t c = 0; c < m; ++c) std::swap(M[p * m + c], M[best * m + c]);
      std::swap(b[p], b[best]);
    }
    for (std::size_t r = p + 1; r < m; ++r) {
      const double q = M[r * m + p] / M[p * m + p];
      for (std::size_t c = p; c < m; ++c) M[r * m + c] -= q * M[p * m + c];
      b[r] -= q * b[p];
    }
  }
  std::vector<double> x(m, 0.0);
  for (std::size_t p = m; p-- > 0;) {
    double t = b[p];
    for (std::size_t c = p + 1; c < m; ++c) t -= M[p * m + c] * x[c];
    x[p] = t / M[p * m + p];
  }
  return x;
}

double williams_normal_stress(int n, double rho, double theta) {
  // σ_yy of term n: (n/2) r^{n/2−1} [(2 − n/2 − (−1)^n) cos((n/2 − 1)θ) + (n/2 − 1) cos((n/2 − 3)θ)]
  const double h = 0.5 * n, sign = n % 2 ? -1.0 : 1.0;
  return h * std::pow(rho, h - 1) *
         ((2 - h - sign) * std::cos((h - 1) * theta) + (h - 1) * std::cos((h - 3) * theta));
}

double freund_normalised(double t_over_tc, double nu) {
  if (t_over_tc < 1) return 0;
  return 2 / (1 - nu) * std::sqrt((1 - 2 * nu) / M_PI) * std::sqrt(t_over_tc - 1);
}

}  // namespace tsph
