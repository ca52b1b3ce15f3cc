// Serial reference of the UL-TSPH method (docs/method.md §1–§6 with the choices of
// docs/numerics.md).
//
// Deliberately plain: every step recomputes the cell geometry, searches every target against
// every source (|x_J − x_I|² ≤ R²), and forms each target's operator weights from scratch with
// Eigen for the d×d correction matrix. No Kokkos, no engine kernels.
//
// Choices made here where docs/method.md / numerics.md leave room (reported to the lead):
// - u accumulates Δt·½(vⁿ + vⁿ⁺¹) also without moving particles (the vibrating-bar u profile
//   of docs/method.md §9 is quoted for fixed particles); x moves only with moving-particles.
// - Times are t0 + k·Δt and t0 + (k+½)·Δt, formed as products (a running sum of 5e-5 would put
//   the shock bar's 2.5 ms switch one step late).
// - correction = false: value weights a_J = w_J at real particles whatever fi says; at virtual
//   particles fi = linear-exact still means the cell-vertex average (numerics.md says so).
// - Step 2's S uses σ̄ after the prescribed components were replaced (σ^{n+½} of docs/method.md §4).
// - Traction edges: σ_nn^{n+1} in the constrained law is the prescribed value at t^{n+1} or the
//   unconstrained step-2 value; several traction groups at one particle are applied in group order,
//   each from the unconstrained values.
// - traction_normal = "outward" (scene.hpp): the edge's neighbours from the boundary edges of the
//   given mesh (at a corner with a side that is not such an edge, the particle itself stands for
//   the neighbour on that side); its frame Q = [n t] at tⁿ, t^{n+½}, t^{n+1} from the neighbours at
//   x + τv (τ = 0, Δt/2, Δt; all 0 with fixed particles); §5.2: σ̄' = Qᵀσ̄Q at t^{n+½} with σ'_nn,
//   σ'_nt replaced; §5.4: σ_tt^{n+1} = (Qⁿᵀσⁿ Qⁿ)_tt + ν̄(σ_nn^{n+1} − (Qⁿᵀσⁿ Qⁿ)_nn) + Δt Ē t·L·t,
//   σ^{n+1} = Q^{n+1} [σ_nn σ_nt; σ_nt σ_tt] Q^{n+1}ᵀ. A wall (velocity = { normal = v }) keeps
//   σ_nn and σ_tt and prescribes σ_nt and v·n instead, at t^{n+½} in Q^{n+½} and at t^{n+1} (no
//   constrained law) in Q^{n+1}; v ← v + (v_n − v·n) n. A stress another group prescribes at an
//   outward particle is not imposed (the frame holds it). At a corner of an outward traction edge
//   (both neighbours on it, its facets p → i and i → q turning by more than 45° initially) σ is
//   the least-squares fit of (σ_nn, σ_nt) on both facets (Eigen's QR), at t^{n+½} and t^{n+1}.
// - 1D: prescriptions of velocity_y, stress_yy, stress_xy are ignored (they have no slot).
// - time.step2_geometry = "midpoint" (moving particles only): step 2's L and stress gradients are
//   mapped to the positions at t^{n+½}, L ← L F⁻¹, ∇σ_c ← F⁻ᵀ ∇σ_c, F = I + ½Δt L.
// - time.advection = "field": u (and x) advance by Δt v̄, v̄ = the step-2 value of the virtual
//   velocities at the particle after the prescribed components at t^{n+½} replaced it.
// - time.position_relaxation = α (moving particles): after the kinematics, every particle's
//   neighbours are the other corners of its cells (an edge of two cells listed twice), its fit
//   F_i = (Σ d Dᵀ)(Σ D Dᵀ)⁻¹ (d = x_j − x_i, D = the same at u = 0; none where det(Σ D Dᵀ)
//   ≤ 1e-12 tr²), and x_i, u_i gain α mean_j [w_i (d − F_i D) + w_j (d − F_j D)], w = ½ where
//   the fit exists, 0 where not; no shift along a prescribed velocity component.
// - The mesh is kept as given (no re-triangulation); an inverted or degenerate cell throws.
#include "reference/reference_solver.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

namespace tsph::reference {

namespace {

using Vec = Eigen::Vector2d;  // only the first d entries are used
using Mat = Eigen::Matrix2d;

// ---- kernel ----
double kernel_constant(int dim, double h) {
  return dim == 1 ? 1.0 / h : 15.0 / (7.0 * M_PI * h * h);
}

// ---- material (docs/method.md §1) ----
Eigen::Matrix3d elastic_matrix(const Material& m) {
  const double E = m.youngs_modulus, nu = m.poisson_ratio;
  Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
  switch (m.model) {
    case MaterialModel::Bar1D:
      D(0, 0) = E;
      break;
    case MaterialModel::PlaneStress: {
      const double c = E / (1 - nu * nu);
      D << c, c * nu, 0, c * nu, c, 0, 0, 0, c * (1 - nu) / 2;
      break;
    }
    case MaterialModel::PlaneStrain: {
      const double c = E / ((1 + nu) * (1 - 2 * nu));
      D << c * (1 - nu), c * nu, 0, c * nu, c * (1 - nu), 0, 0, 0, c * (1 - 2 * nu) / 2;
      break;
    }
  }
  return D;
}

// Voigt (xx, yy, xy) <-> symmetric 2×2.
/// v ← v + (v_n − v·n) n: the normal component prescribed (a wall), the tangential one kept.
void set_normal_velocity(const Vec& n, double vn, std::array<double, 2>& v) {
  const double dv = vn - (v[0] * n(0) + v[1] * n(1));
  v[0] += dv * n(0);
  v[1] += dv * n(1);
}

Mat tensor(const std::array<double, 3>& s) {
  Mat m;
  m << s[0], s[2], s[2], s[1];
  return m;
}

// Rate De:d − S, d = sym L, ω = skw L, S = σω − ωσ (only with jaumann), as Voigt.
std::array<double, 3> stress_rate(int dim, const Eigen::Matrix3d& De, const Mat& L,
                                  const std::array<double, 3>& sigma, bool jaumann) {
  if (dim == 1) return {De(0, 0) * L(0, 0), 0, 0};
  const Mat d = 0.5 * (L + L.transpose());
  const Eigen::Vector3d dv(d(0, 0), d(1, 1), 2 * d(0, 1));
  const Eigen::Vector3d r = De * dv;
  std::array<double, 3> out{r(0), r(1), r(2)};
  if (jaumann) {
    const Mat w = 0.5 * (L - L.transpose());
    const Mat s = tensor(sigma);
    const Mat S = s * w - w * s;
    out[0] -= S(0, 0);
    out[1] -= S(1, 1);
    out[2] -= S(0, 1);
  }
  return out;
}

// ---- operators at one target over its neighbours of the other set (numerics.md) ----
enum class ValueRule { Shepard, Fpm, Raw };

struct Operator {
  std::vector<int> nb;
  std::vector<double> a;  // value weights
  std::vector<Vec> gt;    // corrected gradient weights g̃_J
  Vec G = Vec::Zero();    // Σ g̃_J
};

Operator build_operator(int dim, const std::array<double, 2>& xt,
                        const std::vector<std::array<double, 2>>& xs,
                        const std::vector<double>& vol, double R, double h, bool correction,
                        ValueRule rule, const char* what, int index) {
  Operator op;
  std::vector<double> w;
  std::vector<Vec> g;
  double sw = 0;
  Vec swr = Vec::Zero(), sg = Vec::Zero();
  Mat M = Mat::Zero();
  for (std::size_t s = 0; s < xs.size(); ++s) {
    double r2 = 0;
    for (int k = 0; k < dim; ++k) r2 += (xs[s][k] - xt[k]) * (xs[s][k] - xt[k]);
    if (r2 > R * R) continue;
    const double r = std::sqrt(r2);
    Vec rv = Vec::Zero(), gv = Vec::Zero();
    for (int k = 0; k < dim; ++k) rv(k) = xs[s][k] - xt[k];
    const double wv = kernel_w(dim, r, h) * vol[s];
    if (r > 0) gv = (-rv) / (r * h) * kernel_dw_dxi(dim, r, h) * vol[s];
    op.nb.push_back(int(s));
    w.push_back(wv);
    g.push_back(gv);
    sw += wv;
    swr += wv * rv;
    sg += gv;
    M += gv * rv.transpose();  // M_ab = Σ g_a r_b
  }
  const int n = int(op.nb.size());
  auto fail = [&](const std::string& why) {
    std::ostringstream os;
    os << "reference: " << why << " at " << what << " particle " << index << " (x = " << xt[0];
    if (dim == 2) os << ", y = " << xt[1];
    os << ") with " << n << " neighbours";
    throw std::runtime_error(os.str());
  };
  Mat Minv = Mat::Identity();
  if (correction) {
    const double tau = dim == 1 ? M(0, 0) : M.trace() / 2;
    const double det = dim == 1 ? M(0, 0) : M.determinant();
    if (!(tau > 0) || !(det > 1e-10 * std::pow(tau, dim))) fail("singular correction matrix");
    if (dim == 1)
      Minv(0, 0) = 1 / M(0, 0);
    else
      Minv = M.inverse();
  }
  op.gt.resize(n);
  for (int j = 0; j < n; ++j) {
    op.gt[j] = Minv * g[j];
    op.G += op.gt[j];
  }
  op.a.resize(n);
  if (!correction) rule = ValueRule::Raw;
  if (rule == ValueRule::Fpm) {
    const double s = sw - swr.dot(Minv * sg);
    if (s <= 1e-3 * sw) {
      rule = ValueRule::Shepard;
    } else {
      for (int j = 0; j < n; ++j) op.a[j] = (w[j] - swr.dot(op.gt[j])) / s;
    }
  }
  if (rule == ValueRule::Shepard) {
    if (!(sw > 0)) fail("empty kernel sum");
    for (int j = 0; j < n; ++j) op.a[j] = w[j] / sw;
  } else if (rule == ValueRule::Raw) {
    for (int j = 0; j < n; ++j) op.a[j] = w[j];
  }
  return op;
}

// Field values at the sources, one per component, gathered by the operator.
template <class Get>
double value(const Operator& op, Get f) {
  double s = 0;
  for (std::size_t j = 0; j < op.nb.size(); ++j) s += op.a[j] * f(op.nb[j]);
  return s;
}
template <class Get>
Vec gradient(const Operator& op, Get f, double fi) {
  Vec s = Vec::Zero();
  for (std::size_t j = 0; j < op.nb.size(); ++j) s += op.gt[j] * f(op.nb[j]);
  return s - fi * op.G;
}

// Velocity gradient L (L_ij = ∂v_i/∂x_j) and stress divergence, given the target values.
void kinematics(int dim, const Operator& op, const std::vector<std::array<double, 2>>& v,
                const std::vector<std::array<double, 3>>& sig, const std::array<double, 2>& vi,
                const std::array<double, 3>& si, Mat& L, Vec& div) {
  L.setZero();
  div.setZero();
  for (int i = 0; i < dim; ++i) {
    const Vec gv = gradient(op, [&](int J) { return v[J][i]; }, vi[i]);
    for (int j = 0; j < dim; ++j) L(i, j) = gv(j);
  }
  const Vec gxx = gradient(op, [&](int J) { return sig[J][0]; }, si[0]);
  if (dim == 1) {
    div(0) = gxx(0);
    return;
  }
  const Vec gyy = gradient(op, [&](int J) { return sig[J][1]; }, si[1]);
  const Vec gxy = gradient(op, [&](int J) { return sig[J][2]; }, si[2]);
  div(0) = gxx(0) + gxy(1);
  div(1) = gxy(0) + gyy(1);
}

// Prescriptions of one particle: component -> time function (nullptr: free).
struct Prescription {
  std::array<const TimeFunction*, COMPONENTS> f{};
  std::vector<int> traction_axes;  // normal axis of each traction group holding the particle
  const BoundaryGroup* outward = nullptr;  // a traction_normal = "outward" group holding it
  int prev = -1, next = -1;                // its neighbours along the boundary of the mesh
  double per_length = 0;                   // a force load's group: 1 / its boundary length
  bool corner = false;  // an outward particle whose two facets turn by more than 45° there
  bool has(Component c) const { return f[int(c)] != nullptr; }
};

/// The stress that best carries (σ_nn, σ_nt) on both facets of a corner, of outward normals a
/// and b: the least-squares solution of the four conditions on (σ_xx, σ_yy, σ_xy).
/// (σ_nn, σ_nt) of the facet of normal n are load(n).
template <class Load>
std::array<double, 3> corner_stress(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                    const Load& load) {
  Eigen::Matrix<double, 4, 3> A;
  Eigen::Vector4d rhs;
  int row = 0;
  for (const Eigen::Vector2d& n : {a, b}) {
    const Eigen::Vector2d t(-n(1), n(0));
    const auto [snn, snt] = load(n);
    // n·σ·n and n·σ·t, linear in (σ_xx, σ_yy, σ_xy).
    A.row(row) << n(0) * n(0), n(1) * n(1), 2 * n(0) * n(1);
    rhs(row++) = snn;
    A.row(row) << n(0) * t(0), n(1) * t(1), n(0) * t(1) + n(1) * t(0);
    rhs(row++) = snt;
  }
  const Eigen::Vector3d x = A.colPivHouseholderQr().solve(rhs);
  return {x(0), x(1), x(2)};
}

/// What an outward edge holds on a facet of outward normal n at time t: (σ_nn, σ_nt) as given,
/// or a force load's traction F/L resolved on n (σ·n = t).
std::pair<double, double> frame_load(const Prescription& p, const Eigen::Vector2d& n, double t) {
  const TurningFrame& tf = p.outward->turning;
  if (!tf.force) return {tf.stress_nn(t), tf.stress_nt(t)};
  const Eigen::Vector2d tr(tf.force_n_per_m[0](t) * p.per_length,
                           tf.force_n_per_m[1](t) * p.per_length);
  return {tr.dot(n), tr.dot(Eigen::Vector2d(-n(1), n(0)))};
}

double& slot(std::array<double, 2>& v, std::array<double, 3>& s, int c) {
  return c < 2 ? v[c] : s[c - 2];
}

void impose(int dim, const Prescription& p, double t, std::array<double, 2>& v,
            std::array<double, 3>& s) {
  for (int c = 0; c < COMPONENTS; ++c) {
    if (!p.f[c]) continue;
    if (dim == 1 && c != int(Component::VelocityX) && c != int(Component::StressXX)) continue;
    slot(v, s, c) = (*p.f[c])(t);
  }
}

}  // namespace

double kernel_w(int dim, double r, double h) {
  const double xi = r / h, C = kernel_constant(dim, h);
  if (xi <= 1) return C * (2.0 / 3.0 - xi * xi + 0.5 * xi * xi * xi);
  if (xi <= 2) return C * (2 - xi) * (2 - xi) * (2 - xi) / 6.0;
  return 0;
}

double kernel_dw_dxi(int dim, double r, double h) {
  const double xi = r / h, C = kernel_constant(dim, h);
  if (xi <= 1) return C * (-2 * xi + 1.5 * xi * xi);
  if (xi <= 2) return -C * 0.5 * (2 - xi) * (2 - xi);
  return 0;
}

RefGeometry cell_geometry(int dim, const RefMesh& mesh,
                          const std::vector<std::array<double, 2>>& x) {
  RefGeometry g;
  const std::size_t nc = mesh.cells.size();
  g.virtual_x.resize(nc);
  g.virtual_volume.resize(nc);
  g.real_volume.assign(x.size(), 0.0);
  for (std::size_t k = 0; k < nc; ++k) {
    const auto& c = mesh.cells[k];
    if (dim == 1) {
      const double a = x[c[0]][0], b = x[c[1]][0];
      const double len = b - a;
      if (!(len > 0)) {
        std::ostringstream os;
        os << "reference: segment " << k << " (" << c[0] << ", " << c[1]
           << ") is inverted or degenerate, length " << len;
        throw std::runtime_error(os.str());
      }
      g.virtual_x[k] = {0.5 * (a + b), 0.0};
      g.virtual_volume[k] = len;
      g.real_volume[c[0]] += 0.5 * len;
      g.real_volume[c[1]] += 0.5 * len;
    } else {
      const auto &A = x[c[0]], &B = x[c[1]], &Cc = x[c[2]];
      const double area =
          0.5 * ((B[0] - A[0]) * (Cc[1] - A[1]) - (Cc[0] - A[0]) * (B[1] - A[1]));
      if (!(area > 0)) {
        std::ostringstream os;
        os << "reference: triangle " << k << " (" << c[0] << ", " << c[1] << ", " << c[2]
           << ") is inverted or degenerate, area " << area;
        throw std::runtime_error(os.str());
      }
      const double volume = mesh.weight.empty() ? area : area * mesh.weight[k];
      g.virtual_x[k] = {(A[0] + B[0] + Cc[0]) / 3.0, (A[1] + B[1] + Cc[1]) / 3.0};
      g.virtual_volume[k] = volume;
      for (int q = 0; q < 3; ++q) g.real_volume[c[q]] += volume / 3.0;
    }
  }
  return g;
}

RefMesh line_mesh(int n) {
  RefMesh m;
  for (int i = 0; i + 1 < n; ++i) m.cells.push_back({i, i + 1, -1});
  return m;
}

RefMesh lattice_mesh(int nx, int ny) {
  RefMesh m;
  auto id = [nx](int i, int j) { return i + nx * j; };
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int p00 = id(i, j), p10 = id(i + 1, j), p01 = id(i, j + 1), p11 = id(i + 1, j + 1);
      if ((i + j) % 2 == 0) {  // rising diagonal p00-p11
        m.cells.push_back({p00, p10, p11});
        m.cells.push_back({p00, p11, p01});
      } else {  // falling diagonal p10-p01
        m.cells.push_back({p00, p10, p01});
        m.cells.push_back({p10, p11, p01});
      }
    }
  return m;
}

RefState initial_state(const Scene& scene, const std::vector<std::array<double, 2>>& x,
                       const RefMesh& mesh) {
  const int dim = scene.dim();
  const std::size_t n = x.size();
  RefState s;
  s.x = x;
  s.v.assign(n, {0, 0});
  s.u.assign(n, {0, 0});
  s.sigma.assign(n, {0, 0, 0});
  for (std::size_t i = 0; i < n; ++i) {
    const double px = x[i][0], py = dim == 2 ? x[i][1] : 0.0;
    s.v[i][0] = scene.initial[int(Component::VelocityX)](px, py);
    s.sigma[i][0] = scene.initial[int(Component::StressXX)](px, py);
    if (dim == 2) {
      s.v[i][1] = scene.initial[int(Component::VelocityY)](px, py);
      s.sigma[i][1] = scene.initial[int(Component::StressYY)](px, py);
      s.sigma[i][2] = scene.initial[int(Component::StressXY)](px, py);
    }
  }
  s.volume = cell_geometry(dim, mesh, x).real_volume;
  s.mass.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.mass[i] = scene.material.density * s.volume[i];
  return s;
}

/// time.position_relaxation: one sweep of x_i, u_i += α mean_j [½(d − F_i D) + ½(d − F_j D)].
static void relax_positions(int dim, double alpha, const std::vector<std::vector<int>>& nb,
                            const std::vector<Prescription>& pre, RefState& st) {
  const int N = int(st.x.size());
  auto vec = [&](int i, int j, bool initial) {  // d (current) or D (initial), zero past dim
    Vec v = Vec::Zero();
    for (int c = 0; c < dim; ++c)
      v(c) = st.x[j][c] - st.x[i][c] - (initial ? st.u[j][c] - st.u[i][c] : 0.0);
    return v;
  };
  std::vector<Mat> F(N, Mat::Zero());
  std::vector<bool> ok(N, false);
  for (int i = 0; i < N; ++i) {
    Mat A = Mat::Zero(), B = Mat::Zero();
    for (int j : nb[i]) {
      A += vec(i, j, true) * vec(i, j, true).transpose();
      B += vec(i, j, false) * vec(i, j, true).transpose();
    }
    if (dim == 1) {
      ok[i] = A(0, 0) > 0;
      if (ok[i]) F[i](0, 0) = B(0, 0) / A(0, 0);
    } else {
      ok[i] = A.determinant() > 1e-12 * A.trace() * A.trace();
      if (ok[i]) F[i] = B * A.inverse();
    }
  }
  std::vector<Vec> shift(N, Vec::Zero());
  for (int i = 0; i < N; ++i) {
    if (nb[i].empty()) continue;
    for (int j : nb[i]) {
      const Vec d = vec(i, j, false), D = vec(i, j, true);
      if (ok[i]) shift[i] += 0.5 * (d - F[i] * D);
      if (ok[j]) shift[i] += 0.5 * (d - F[j] * D);
    }
    shift[i] *= alpha / double(nb[i].size());
    for (int c = 0; c < dim; ++c)
      if (pre[i].f[int(Component::VelocityX) + c]) shift[i](c) = 0;
  }
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < dim; ++c) {
      st.x[i][c] += shift[i](c);
      st.u[i][c] += shift[i](c);
    }
}

RefState run_reference(const Scene& scene, const RefState& initial, const RefMesh& mesh,
                       double dt, int steps) {
  const int dim = scene.dim();
  const int N = int(initial.x.size());
  const double R = scene.support_radius();
  const double h = R / 2;
  const bool corr = scene.kernel.correction;
  const bool linear_exact = scene.kernel.fi == FiChoice::LinearExact;
  const bool jaumann = scene.effects.jaumann && dim == 2;
  const bool moving = scene.effects.moving_particles;
  const bool midpoint = moving && scene.time.midpoint_geometry;
  const bool field = scene.time.field_advection;  // time.advection = "field"
  const Eigen::Matrix3d De = elastic_matrix(scene.material);
  const double E = scene.material.youngs_modulus, nu = scene.material.poisson_ratio;
  const bool plane_strain = scene.material.model == MaterialModel::PlaneStrain;
  const double nu_bar = plane_strain ? nu / (1 - nu) : nu;
  const double E_bar = plane_strain ? E / (1 - nu * nu) : E;

  RefState st = initial;
  st.v.resize(N, {0, 0});
  st.u.resize(N, {0, 0});
  st.sigma.resize(N, {0, 0, 0});

  // Boundary membership, once, on the initial positions.
  std::vector<Prescription> pre(N);
  const double default_tol = 0.25 * scene.spacing();
  for (const auto& grp : scene.boundaries) {
    const double tol = grp.where.tol >= 0 ? grp.where.tol : default_tol;
    int axis = -1;
    if (grp.traction && !grp.outward) {
      const double nx = grp.normal[0], ny = grp.normal[1];
      if (dim != 2 || !((nx != 0) != (ny != 0)))
        throw std::runtime_error("reference: traction_normal of group '" + grp.name +
                                 "' must be ±x or ±y in 2D");
      axis = nx != 0 ? 0 : 1;
    }
    for (int i = 0; i < N; ++i) {
      const double px = initial.x[i][0], py = dim == 2 ? initial.x[i][1] : 0.0;
      if (!grp.where.contains(px, py, tol)) continue;
      for (const auto& [comp, fn] : grp.prescribed) {
        const TimeFunction*& f = pre[i].f[int(comp)];
        if (f && !(*f == fn))
          throw std::runtime_error("reference: particle " + std::to_string(i) +
                                   " gets two different prescriptions of " +
                                   component_key(comp));
        f = &fn;
      }
      if (axis >= 0) pre[i].traction_axes.push_back(axis);
      if (grp.outward) {
        const BoundaryGroup* o = pre[i].outward;
        if (o && !(o->turning == grp.turning))
          throw std::runtime_error("reference: particle " + std::to_string(i) +
                                   " gets two different outward edges");
        pre[i].outward = &grp;
      }
    }
  }
  // Boundary edges of the mesh: a → b of a (counter-clockwise) cell with no cell holding b → a.
  std::map<std::pair<int, int>, int> directed;
  if (dim == 2)
    for (const auto& c : mesh.cells)
      for (int q = 0; q < 3; ++q) ++directed[{c[q], c[(q + 1) % 3]}];
  for (const auto& [e, count] : directed) {
    if (directed.count({e.second, e.first})) continue;
    if (pre[e.first].outward) pre[e.first].next = e.second;
    if (pre[e.second].outward) pre[e.second].prev = e.first;
  }
  for (int i = 0; i < N; ++i)
    if (pre[i].outward && (pre[i].prev < 0 || pre[i].next < 0))
      throw std::runtime_error("reference: particle " + std::to_string(i) +
                               " of an outward edge is not on the mesh boundary");
  // A force load's length: the boundary pieces with both ends in its group.
  for (const auto& grp : scene.boundaries) {
    if (!grp.turning.force) continue;
    double length = 0;
    for (int i = 0; i < N; ++i) {
      const int j = pre[i].next;
      if (pre[i].outward == &grp && pre[j].outward == &grp)
        length +=
            (Vec(initial.x[j][0], initial.x[j][1]) - Vec(initial.x[i][0], initial.x[i][1])).norm();
    }
    for (int i = 0; i < N; ++i)
      if (pre[i].outward == &grp) pre[i].per_length = 1 / length;
  }
  // A corner of an outward edge with a side that is not one: the edge's own normal, from the
  // neighbour on the edge (the union of §5.6).
  for (int i = 0; i < N; ++i) {
    if (!pre[i].outward) continue;
    const bool prev_on = pre[pre[i].prev].outward != nullptr;  // membership, not neighbours:
    const bool next_on = pre[pre[i].next].outward != nullptr;  // in place is safe
    if (!prev_on && next_on) pre[i].prev = i;
    if (!next_on && prev_on) pre[i].next = i;
    // The frame holds σ_nn, σ_nt; a stress component another group prescribes there (a roller's
    // σ_xy at the corner it shares with the edge) is the frame's own, and is not imposed.
    for (Component c : {Component::StressXX, Component::StressYY, Component::StressXY})
      pre[i].f[int(c)] = nullptr;
  }
  // Corners of outward edges: the facets p → i and i → q turn by more than 45° at i.
  for (int i = 0; i < N; ++i) {
    const int p = pre[i].prev, q = pre[i].next;
    if (!pre[i].outward || p == i || q == i) continue;
    const Vec xp(initial.x[p][0], initial.x[p][1]), xi(initial.x[i][0], initial.x[i][1]);
    const Vec xq(initial.x[q][0], initial.x[q][1]);
    const Vec ta = (xi - xp).normalized(), tb = (xq - xi).normalized();
    pre[i].corner = ta.dot(tb) < std::sqrt(0.5);
  }

  // Geometry and masses.
  RefGeometry geo = cell_geometry(dim, mesh, st.x);
  st.volume = geo.real_volume;
  if (int(st.mass.size()) != N) {
    st.mass.resize(N);
    for (int i = 0; i < N; ++i) st.mass[i] = scene.material.density * st.volume[i];
  }

  const double t0 = initial.t;
  for (int i = 0; i < N; ++i) impose(dim, pre[i], t0, st.v[i], st.sigma[i]);  // §5.1

  const int NV = int(mesh.cells.size());
  std::vector<std::array<double, 2>> vv(NV);
  std::vector<std::array<double, 3>> sv(NV);
  const int nverts = dim == 1 ? 2 : 3;

  // [tip_faces]: a cell with a crack tip as a vertex and its centroid behind the tip (initial
  // positions) leaves the tip's traction components (σ_yy, σ_xy for a crack along x) out of its
  // vertex average: taken as 0, as at the faces.
  std::vector<int> tip_vertex(NV, -1);
  std::vector<std::array<bool, 3>> tip_drop(NV, {false, false, false});
  if (scene.tip_faces.enabled) {
    for (std::size_t t = 0; t < scene.tip_faces.tips.size(); ++t) {
      const auto& tip = scene.tip_faces.tips[t];
      const auto& ahead = scene.tip_faces.ahead[t];
      int p = 0;
      for (int i = 1; i < N; ++i)
        if (std::hypot(initial.x[i][0] - tip[0], initial.x[i][1] - tip[1]) <
            std::hypot(initial.x[p][0] - tip[0], initial.x[p][1] - tip[1]))
          p = i;
      for (int k = 0; k < NV; ++k) {
        const auto& c = mesh.cells[k];
        double centroid[2] = {0, 0};
        for (int q = 0; q < 3; ++q)
          for (int a = 0; a < 2; ++a) centroid[a] += initial.x[c[q]][a] / 3.0;
        const double along = (centroid[0] - initial.x[p][0]) * ahead[0] +
                             (centroid[1] - initial.x[p][1]) * ahead[1];
        if (along >= 0 || (c[0] != p && c[1] != p && c[2] != p)) continue;
        tip_vertex[k] = p;
        tip_drop[k] = ahead[0] != 0 ? std::array<bool, 3>{false, true, true}   // σ_yy, σ_xy
                                    : std::array<bool, 3>{true, false, true};  // σ_xx, σ_xy
      }
    }
  }

  // Each particle's cell neighbours, in the order of its cells (for the position relaxation).
  std::vector<std::vector<int>> neighbours(N);
  for (const auto& c : mesh.cells)
    for (int q = 0; q < nverts; ++q)
      for (int r = 0; r < nverts; ++r)
        if (r != q) neighbours[c[q]].push_back(c[r]);

  for (int step = 0; step < steps; ++step) {
    const double t_half = t0 + (step + 0.5) * dt;
    const double t_new = t0 + (step + 1.0) * dt;
    if (moving && step > 0) {
      geo = cell_geometry(dim, mesh, st.x);
      st.volume = geo.real_volume;
    }
    std::vector<double> rho(N);
    for (int i = 0; i < N; ++i) rho[i] = st.mass[i] / st.volume[i];

    // Step 1: real at tⁿ -> virtual at t^{n+½}.
    for (int k = 0; k < NV; ++k) {
      const Operator op =
          build_operator(dim, geo.virtual_x[k], st.x, st.volume, R, h, corr,
                         ValueRule::Shepard, "virtual", k);
      std::array<double, 2> vh{0, 0};
      std::array<double, 3> sh{0, 0, 0};
      double rh = 0;
      if (linear_exact) {  // average of the cell's vertices
        for (int q = 0; q < nverts; ++q) {
          const int J = mesh.cells[k][q];
          for (int c = 0; c < 2; ++c) vh[c] += st.v[J][c] / nverts;
          for (int c = 0; c < 3; ++c)
            if (J != tip_vertex[k] || !tip_drop[k][c]) sh[c] += st.sigma[J][c] / nverts;
          rh += rho[J] / nverts;
        }
      } else {
        for (int c = 0; c < 2; ++c) vh[c] = value(op, [&](int J) { return st.v[J][c]; });
        for (int c = 0; c < 3; ++c) sh[c] = value(op, [&](int J) { return st.sigma[J][c]; });
        rh = value(op, [&](int J) { return rho[J]; });
      }
      Mat L;
      Vec div;
      kinematics(dim, op, st.v, st.sigma, vh, sh, L, div);
      const auto rate = stress_rate(dim, De, L, sh, jaumann);
      for (int c = 0; c < dim; ++c) vv[k][c] = vh[c] + 0.5 * dt * div(c) / rh;
      if (dim == 1) vv[k][1] = 0;
      for (int c = 0; c < 3; ++c) sv[k][c] = sh[c] + 0.5 * dt * rate[c];
    }

    // Frames of the outward edges at tⁿ, t^{n+½}, t^{n+1}: columns n, t.
    std::vector<std::array<Mat, 3>> frame(N);
    std::vector<std::array<std::array<Vec, 2>, 3>> facets(N);  // corners: the two facet normals
    for (int i = 0; i < N; ++i) {
      if (!pre[i].outward) continue;
      const int p = pre[i].prev, q = pre[i].next;
      const double taus[3] = {0.0, moving ? 0.5 * dt : 0.0, moving ? dt : 0.0};
      for (int k = 0; k < 3; ++k) {
        Vec tan;
        for (int c = 0; c < 2; ++c)
          tan(c) = (st.x[q][c] + taus[k] * st.v[q][c]) - (st.x[p][c] + taus[k] * st.v[p][c]);
        tan.normalize();
        frame[i][k].col(0) = Vec(tan(1), -tan(0));
        frame[i][k].col(1) = tan;
        if (!pre[i].corner) continue;
        const auto at = [&](int j) {
          return Vec(st.x[j][0] + taus[k] * st.v[j][0], st.x[j][1] + taus[k] * st.v[j][1]);
        };
        const Vec ta = (at(i) - at(p)).normalized(), tb = (at(q) - at(i)).normalized();
        facets[i][k] = {Vec(ta(1), -ta(0)), Vec(tb(1), -tb(0))};
      }
    }
    auto voigt = [](const Mat& m) { return std::array<double, 3>{m(0, 0), m(1, 1), m(0, 1)}; };

    // Step 2: virtual at t^{n+½} -> real at t^{n+1}.
    std::vector<std::array<double, 2>> vnew(N), vfield(N);
    std::vector<std::array<double, 3>> snew(N);
    for (int i = 0; i < N; ++i) {
      const Operator op =
          build_operator(dim, st.x[i], geo.virtual_x, geo.virtual_volume, R, h, corr,
                         linear_exact ? ValueRule::Fpm : ValueRule::Shepard, "real", i);
      std::array<double, 2> vb{0, 0};
      std::array<double, 3> sb{0, 0, 0};
      for (int c = 0; c < dim; ++c) vb[c] = value(op, [&](int K) { return vv[K][c]; });
      for (int c = 0; c < (dim == 1 ? 1 : 3); ++c)
        sb[c] = value(op, [&](int K) { return sv[K][c]; });
      impose(dim, pre[i], t_half, vb, sb);
      if (pre[i].corner && !pre[i].outward->turning.wall) {
        sb = corner_stress(facets[i][1][0], facets[i][1][1],
                           [&](const Vec& n) { return frame_load(pre[i], n, t_half); });
      } else if (pre[i].outward) {
        const TurningFrame& tf = pre[i].outward->turning;
        const Mat& Q = frame[i][1];
        Mat local = Q.transpose() * tensor(sb) * Q;
        const auto [snn, snt] = frame_load(pre[i], Q.col(0), t_half);
        if (!tf.wall) local(0, 0) = snn;  // a wall keeps σ_nn
        local(0, 1) = local(1, 0) = snt;
        sb = voigt(Q * local * Q.transpose());
        if (tf.wall) set_normal_velocity(Q.col(0), tf.velocity_n(t_half), vb);
      }
      vfield[i] = vb;
      Mat L;
      Vec div;
      kinematics(dim, op, vv, sv, vb, sb, L, div);
      if (midpoint && dim == 2) {
        const Mat Finv = (Mat::Identity() + 0.5 * dt * L).inverse();
        Vec g[3];
        for (int c = 0; c < 3; ++c)
          g[c] = Finv.transpose() * gradient(op, [&](int K) { return sv[K][c]; }, sb[c]);
        L = L * Finv;
        div(0) = g[0](0) + g[2](1);
        div(1) = g[2](0) + g[1](1);
      } else if (midpoint) {
        const double finv = 1 / (1 + 0.5 * dt * L(0, 0));
        L(0, 0) *= finv;
        div(0) *= finv;
      }
      const auto rate = stress_rate(dim, De, L, sb, jaumann);
      vnew[i] = st.v[i];
      for (int c = 0; c < dim; ++c) vnew[i][c] += dt * div(c) / rho[i];
      snew[i] = st.sigma[i];
      for (int c = 0; c < 3; ++c) snew[i][c] += dt * rate[c];
      if (dim == 1) snew[i][1] = snew[i][2] = 0;

      // Traction edges: constrained law for σ_tt (docs/method.md §5.4).
      const std::array<double, 3> unconstrained = snew[i];
      for (int n_ax : pre[i].traction_axes) {
        const int t_ax = 1 - n_ax;
        const Component c_nn = n_ax == 0 ? Component::StressXX : Component::StressYY;
        const Component c_tt = t_ax == 0 ? Component::StressXX : Component::StressYY;
        if (pre[i].has(c_tt)) continue;
        const double snn_new =
            pre[i].has(c_nn) ? (*pre[i].f[int(c_nn)])(t_new) : unconstrained[n_ax];
        snew[i][t_ax] = st.sigma[i][t_ax] + nu_bar * (snn_new - st.sigma[i][n_ax]) +
                        dt * E_bar * L(t_ax, t_ax);
      }
      if (pre[i].outward && pre[i].outward->turning.wall) {
        // A wall: σ_nt and v·n prescribed in the frame at t^{n+1}; σ_nn, σ_tt the step's own.
        const TurningFrame& tf = pre[i].outward->turning;
        const Mat& Q = frame[i][2];
        Mat local = Q.transpose() * tensor(snew[i]) * Q;
        local(0, 1) = local(1, 0) = tf.stress_nt(t_new);
        snew[i] = voigt(Q * local * Q.transpose());
        set_normal_velocity(Q.col(0), tf.velocity_n(t_new), vnew[i]);
      } else if (pre[i].corner) {  // all three stresses prescribed: no constrained law
        snew[i] = corner_stress(facets[i][2][0], facets[i][2][1],
                                [&](const Vec& n) { return frame_load(pre[i], n, t_new); });
      } else if (pre[i].outward) {
        const Mat old = frame[i][0].transpose() * tensor(st.sigma[i]) * frame[i][0];
        const Vec t_half_dir = frame[i][1].col(1);
        const auto [snn, snt] = frame_load(pre[i], frame[i][2].col(0), t_new);
        Mat local;
        local(0, 0) = snn;
        local(0, 1) = local(1, 0) = snt;
        local(1, 1) = old(1, 1) + nu_bar * (snn - old(0, 0)) +
                      dt * E_bar * t_half_dir.dot(L * t_half_dir);
        snew[i] = voigt(frame[i][2] * local * frame[i][2].transpose());
      }
      impose(dim, pre[i], t_new, vnew[i], snew[i]);
    }

    // Kinematics (§6).
    for (int i = 0; i < N; ++i) {
      for (int c = 0; c < dim; ++c) {
        const double dx = field ? dt * vfield[i][c] : dt * 0.5 * (st.v[i][c] + vnew[i][c]);
        st.u[i][c] += dx;
        if (moving) st.x[i][c] += dx;
      }
      st.v[i] = vnew[i];
      st.sigma[i] = snew[i];
    }
    if (moving && scene.time.position_relaxation > 0)
      relax_positions(dim, scene.time.position_relaxation, neighbours, pre, st);
    st.t = t_new;
  }
  if (moving && steps > 0) st.volume = cell_geometry(dim, mesh, st.x).real_volume;
  return st;
}

}  // namespace tsph::reference
