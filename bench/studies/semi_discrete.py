#!/usr/bin/env python3
"""Where the space discretisation makes energy: `./tsph study semi-discrete [--out DIR] [--n N]`
(env TSPH_BUILD; about 6 min at the default N = 15 on a quiet machine).

With fixed particles one step is y = A x, and A = A₀ + Δt A₁ + Δt² A₂ exactly (the two Taylor
steps; bench/studies/step_matrix.py, bench/study/step_matrix.hpp). A₁ on A₀'s range is the
semi-discrete operator, dx/dt = A₁ x: the space discretisation with no time stepping. An
energy-conserving space discretisation has every eigenvalue μ of A₁ on the imaginary axis; a μ
with Re μ > 0 is a mode the space discretisation feeds, which only the Taylor step's own damping
(of order Δt per unit time) holds back, so it grows once Δt is small enough.

The layout is an N × N square plate (0.5 m, plane stress, E = 10 MPa, ν = 0.3, ρ = 1000 kg/m³)
with two kinds of edges: all four clamped (v = 0, the stress free: no traction edge anywhere) and
all four on rollers (v_n = 0, σ_nt = 0); virtual particles on one diagonal per square,
alternating (the default), or on both at half weight (every real particle alike), and the
uncorrected operator on the latter. For each support ratio κ: max Re μ, the number of modes with
Re μ > 0 (above 1e-9 max |μ|), and where the top mode lives (its share of |x|² on the outline,
ring 0, the next ring, and deeper); then where A₁ makes energy: S = H A₁ + A₁ᵀ H with H the
energy weights from the engine's particle volumes (dE/dt = ½ xᵀ S x), by ring, the self-coupling
c_II (a particle's own weight in its gradient), and max Re μ with it removed.

Writes DIR (default docs/results/stability/): semi_discrete.csv, semi_discrete.md.
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import paper  # noqa: E402  (bench/studies/paper.py: read_vtp)
import step_matrix  # noqa: E402  (bench/studies/step_matrix.py: the step matrix of a scene)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
EXE = os.path.join(BUILD, "bench", "tsph_step_matrix")
KAPPAS = (1.2, 1.4, 1.6, 1.8, 2.0, 2.4)
E, NU, RHO = 1e7, 0.3, 1000.0  # the plate of BASE
# The default triangulation (one diagonal per lattice square, alternating: two kinds of real
# particle, with 4 and 8 cells) and both diagonals at half weight (every real particle alike, the
# layout point-symmetric about each); the plain operator on the latter.
VARIANTS = (("alternate", ()), ("both", ('virtual.cocircular="both"',)),
            ("both, plain", ('virtual.cocircular="both"', "kernel.correction=false")))

BASE = """title = "square plate, {edges}"
effects = []
[material]
model = "plane-stress"
youngs_modulus_Pa = 1e7
poisson_ratio = 0.3
density_kg_m3 = 1000
[particles]
shape = "rectangle"
origin_m = [0.0, 0.0]
size_m = [0.5, 0.5]
count = [{n}, {n}]
[kernel]
support_ratio = 1.4
[time]
courant = 0.8
end_s = 0.01
"""
EDGES = {"x_m = 0.0": "x", "x_m = 0.5": "x", "y_m = 0.0": "y", "y_m = 0.5": "y"}


def scene(edges, n, path):
    s = BASE.format(edges=edges, n=n)
    for k, (where, axis) in enumerate(EDGES.items()):
        s += f'[[boundary]]\nname = "edge{k}"\nwhere = {{ {where} }}\n'
        if edges == "clamped":
            s += "velocity_x = 0.0\nvelocity_y = 0.0\n"
        else:  # rollers: the normal velocity and the shear stress
            s += f"velocity_{axis} = 0.0\nstress_xy = 0.0\n"
    with open(path, "w") as f:
        f.write(s)


def volumes(path, sets, m, tmp):
    """The real particles' volumes Ω_I in the matrix's particle order, from the engine's first
    snapshot (the state's energy weights)."""
    out = os.path.join(tmp, "volumes")
    cmd = [os.path.join(BUILD, "engine", "tsph-engine"), "run", path, "--out", out,
           "--set", f"time.end_s={2 * m['dt']!r}"]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       env=step_matrix.ENV)
    if p.returncode != 0:
        sys.exit(f"semi-discrete study: {' '.join(cmd)} exited with {p.returncode}:\n{p.stderr}")
    d = paper.read_vtp(os.path.join(out, "snapshots", "real_000000.vtp"))
    shutil.rmtree(out)
    at = d["points"][:, :2]
    order = [int(np.argmin(((at - xi) ** 2).sum(1))) for xi in m["x"]]
    return d["volume"][order]


def energy_weights(vol, unit):
    """H with E = ½ xᵀ H x: ½ρΩ|v|² + ½Ω σ:C⁻¹:σ per particle (plane stress; σ in units ρc)."""
    N = len(vol)
    h = np.zeros((5 * N, 5 * N))
    compliance = np.array([[1, -NU, 0], [-NU, 1, 0], [0, 0, 2 * (1 + NU)]]) / E * unit**2
    i = np.arange(N)
    for f in range(2):
        h[f * N + i, f * N + i] = RHO * vol
    for a in range(3):
        for b in range(3):
            h[(2 + a) * N + i, (2 + b) * N + i] = compliance[a, b] * vol
    return h


def analyse(path, kappa, tmp, extra=()):
    """The spectrum of A₁, where its top mode lives, and where A₁ makes energy: the part of
    H A₁ that is not skew, S = H A₁ + A₁ᵀ H (dE/dt = ½ xᵀ S x), by ring of the outline."""
    sets = [f"kernel.support_ratio={kappa}"] + list(extra)
    m = step_matrix.matrix(path, sets, tmp)
    ms = [m] + [step_matrix.matrix(path, sets, tmp, m["dt"] * f) for f in (0.5, 0.25)]
    a0, a1 = step_matrix.taylor_parts(ms)
    u, sv, _ = np.linalg.svd(a0)
    q = u[:, sv > 0.5]
    mu, vec = np.linalg.eig(q.T @ a1 @ q)
    lam = np.abs(np.linalg.eigvals(m["a"]))
    tol = 1e-9 * np.abs(mu).max()
    top = int(np.argmax(mu.real))
    N, x = m["N"], m["x"]
    fields = m["n"] // N
    w = (np.abs((q @ vec[:, top]).reshape(fields, N)) ** 2).sum(0)
    w /= w.sum()
    h = np.min(np.diff(np.unique(x[:, 0])))
    lo, hi = x.min(0), x.max(0)
    ring = np.rint(np.minimum(x - lo, hi - x).min(1) / h)

    # Where energy is made: S's weight per particle (rows of every field), and the largest
    # per-particle defect beyond the support's reach from the outline, relative to H A₁'s.
    hw = energy_weights(volumes(path, sets, m, tmp), m["unit"])
    pr = q @ q.T
    s = pr @ (hw @ a1 + a1.T @ hw) @ pr
    ha = np.abs(pr @ hw @ a1 @ pr)
    per = np.abs(s).reshape(fields, N, m["n"]).sum((0, 2))
    scale = ha.reshape(fields, N, m["n"]).sum((0, 2)).max()
    deep = ring > kappa + 1

    # The operator's dependence on a particle's own value: v̇_x = c Σ_J c_IJ,x s_xx,J (s = σ/ρc),
    # so c_II = A₁[v_x I, σ_xx I] / c. Both equations carry it with the same sign.
    c = m["unit"] / RHO
    cii = np.hypot(np.diag(a1[0:N, 2 * N:3 * N]), np.diag(a1[N:2 * N, 3 * N:4 * N])) * h / c
    no_self = a1.copy()
    for f in range(fields):
        for g in range(fields):
            np.fill_diagonal(no_self[f * N:(f + 1) * N, g * N:(g + 1) * N], 0.0)
    return dict(kappa=kappa, dt_s=m["dt"], state=m["n"], max_re_mu=float(mu.real.max()),
                growing_semi=int((mu.real > tol).sum()), max_abs_mu=float(np.abs(mu).max()),
                top_mode_ring0=float(w[ring == 0].sum()), top_mode_ring1=float(w[ring == 1].sum()),
                top_mode_deeper=float(w[ring >= 2].sum()), top_mode_im=float(abs(mu[top].imag)),
                defect_ring0=float(per[ring == 0].sum() / per.sum()),
                defect_ring1=float(per[ring == 1].sum() / per.sum()),
                defect_ring2=float(per[ring == 2].sum() / per.sum()),
                defect_deeper=float(per[ring >= 3].sum() / per.sum()),
                defect_beyond_support=float(per[deep].max() / scale) if deep.any() else 0.0,
                self_coupling_ring1=float(cii[ring == 1].max()),
                max_re_mu_no_self=float(np.linalg.eigvals(q.T @ no_self @ q).real.max()),
                step_growing_c08=int((lam > 1 + 1e-9).sum()), step_max_lambda=float(lam.max()))


def fmt_list(rows, key, f=".2f"):
    return ", ".join(format(r[key], f) for r in rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "stability"))
    ap.add_argument("--n", type=int, default=15, help="particles per side (default 15)")
    a = ap.parse_args()
    if not os.path.exists(EXE):
        sys.exit(f"no {EXE} (set TSPH_BUILD)")
    os.makedirs(a.out, exist_ok=True)
    start = time.time()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for variant, extra in VARIANTS:
            for edges in ("clamped", "rollers"):
                path = os.path.join(tmp, f"{edges}.toml")
                scene(edges, a.n, path)
                # the plain operator only to show what the correction does: two supports
                for k in KAPPAS if "plain" not in variant else (1.6, 2.4):
                    r = dict(variant=variant, edges=edges, n=a.n, **analyse(path, k, tmp, extra))
                    rows.append(r)
                    print(f"{variant}, {edges}, κ = {k}: max Re μ {r['max_re_mu']:.3g} /s, "
                          f"{r['growing_semi']} with Re μ > 0", flush=True)
    with open(os.path.join(a.out, "semi_discrete.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        wr.writeheader()
        wr.writerows(rows)
    L = ["# Where the space discretisation makes energy: the semi-discrete operator", "",
         f"`./tsph study semi-discrete` (bench/studies/semi_discrete.py; {time.time() - start:.0f} s "
         "on this machine; semi_discrete.csv). A₁, the Δt-coefficient of the fixed-particle step "
         "matrix A = A₀ + Δt A₁ + Δt² A₂ restricted to A₀'s range, is the space discretisation "
         "alone (dx/dt = A₁ x, bench/studies/step_matrix.py). Its eigenvalues μ would all lie on "
         "the imaginary axis for an energy-conserving space discretisation; Re μ > 0 is a mode it "
         "feeds, held back only by the Taylor step's own damping, which is of order Δt per unit "
         "time: such a mode grows once Δt is small enough, and faster as κ grows.", "",
         f"Layout: a {a.n} × {a.n} square plate, 0.5 m, plane stress (E = 10 MPa, ν = 0.3, "
         "ρ = 1000 kg/m³); all four edges clamped (v = 0; no traction edge) or all four on "
         "rollers (v_n = 0, σ_nt = 0). Virtual particles at the centroids of one diagonal per "
         "lattice square, alternating (`alternate`, the default: two kinds of real particle, "
         "corners of 4 and of 8 cells), or of both diagonals' triangles at half weight (`both`: "
         "every real particle alike, the layout point-symmetric about each); `plain` is the "
         "uncorrected operator (`kernel.correction = false`). The step matrix at C = 0.8 beside "
         "it.", "",
         "| layout | edges | κ | max Re μ (1/s) | modes with Re μ > 0 | max \\|μ\\| (1/s) | top "
         "mode: share on the outline / next ring / deeper; \\|Im μ\\| (1/s) | C = 0.8: modes "
         "with \\|λ\\| > 1, max \\|λ\\| |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        top = (f"{r['top_mode_ring0']:.2f} / {r['top_mode_ring1']:.2f} / "
               f"{r['top_mode_deeper']:.2f}; {r['top_mode_im']:.3g}"
               if r["growing_semi"] else "–")
        L.append(f"| {r['variant']} | {r['edges']} | {r['kappa']} | {r['max_re_mu']:.3g} | "
                 f"{r['growing_semi']} | {r['max_abs_mu']:.3g} | {top} | "
                 f"{r['step_growing_c08']}, {r['step_max_lambda']:.9f} |")
    L += ["", "## Where the energy is made", "",
          "With H the energy weights (E = ½ xᵀ H x = Σ_I Ω_I (½ρ|v_I|² + ½ σ_I : C⁻¹ : σ_I), Ω_I "
          "the engine's particle volumes), dE/dt = ½ xᵀ S x with S = H A₁ + A₁ᵀ H: S = 0 is "
          "an operator that conserves this energy exactly (H A₁ skew). The table gives the share "
          "of \\|S\\| (summed over each particle's rows) on the outline, the next two rings and "
          "deeper; the largest per-particle \\|S\\| further than κ + 1 spacings from the outline "
          "(beyond the reach of a support that an edge cuts), relative to the largest "
          "per-particle \\|H A₁\\|; the self-coupling \\|c_II\\| Δx on the ring next to the "
          "outline, c_II the weight of a particle's own value in its gradient (v̇_I = ρ⁻¹ Σ_J "
          "c_IJ σ_J and σ̇_I = C Σ_J c_IJ v_J use the same weights, so the two equations carry it "
          "with the same sign: a pair v̇ = a σ, σ̇ = a v grows like e^{at}); and max Re μ with "
          "every c_II set to zero.", "",
          "| layout | edges | κ | \\|S\\| share: outline / ring 1 / ring 2 / deeper | "
          "beyond the support | \\|c_II\\| Δx, ring 1 | max Re μ without c_II (1/s) |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['variant']} | {r['edges']} | {r['kappa']} | {r['defect_ring0']:.2f} / "
                 f"{r['defect_ring1']:.2f} / {r['defect_ring2']:.2f} / {r['defect_deeper']:.2f} "
                 f"| {r['defect_beyond_support']:.1e} | {r['self_coupling_ring1']:.2e} | "
                 f"{r['max_re_mu_no_self']:.3g} |")

    def sel(variant, edges, fed=None):
        return [r for r in rows if r["variant"] == variant and r["edges"] == edges and
                (fed is None or (r["growing_semi"] > 0) == fed)]
    L += ["", "## What it shows", ""]
    alt_n, alt_f = sel("alternate", "clamped", False), sel("alternate", "clamped", True)
    L.append(f"- Clamped all round (no traction edge), default layout: no mode is fed at κ = "
             f"{fmt_list(alt_n, 'kappa', '')}" +
             (f"; modes are fed at κ = {fmt_list(alt_f, 'kappa', '')} (up to Re μ = "
              f"{max(r['max_re_mu'] for r in alt_f):.3g} /s)." if alt_f else "."))
    both = sel("both", "clamped")
    worst_deep = max(r["defect_beyond_support"] for r in both)
    fed_b = [r for r in both if r["growing_semi"] > 0]
    L.append(f"- With every real particle alike (`both`), the energy defect further than κ + 1 "
             f"spacings from the outline is at most {worst_deep:.1e} of the largest (κ = "
             f"{fmt_list(both, 'kappa', '')}: {fmt_list(both, 'defect_beyond_support', '.1e')}; "
             f"it reaches a little past κ + 1 spacings because the operator is a gradient of "
             f"cell values, one cell wider than the support): the wide stencil is energy-neutral "
             f"in the interior. Yet it feeds modes at κ = {fmt_list(fed_b, 'kappa', '')} (up to "
             f"Re μ = {max([r['max_re_mu'] for r in fed_b] or [0]):.3g} /s) on the clamped "
             f"plate: the energy is made where an edge cuts the support, the ring next to the "
             f"outline carrying {fmt_list(both, 'defect_ring1')} of \\|S\\| (κ = "
             f"{fmt_list(both, 'kappa', '')}).")
    alt = sel("alternate", "clamped")
    L.append(f"- On the default layout the defect beyond the support is "
             f"{fmt_list(alt, 'defect_beyond_support', '.1e')} (same κ): the two kinds of real "
             f"particle make the interior stencil non-skew in this energy; at κ where no mode is "
             f"fed it conserves some other positive quadratic form.")
    L.append(f"- The self-coupling on the ring next to the clamp grows with κ "
             f"(\\|c_II\\| Δx = {fmt_list(both, 'self_coupling_ring1', '.2e')}; zero in the "
             f"interior, where the neighbourhood is point-symmetric). Setting it to zero leaves max "
             f"Re μ = {fmt_list(both, 'max_re_mu_no_self', '.3g')} /s: it alone feeds the "
             f"modes at the smaller supports; at the wide ones the rest of the edge stencil's "
             f"asymmetry (Ω_I c_IJ ≠ −Ω_J c_JI between particles the edge's cut reaches) feeds "
             f"them too.")
    plain = sel("both, plain", "clamped")
    if plain:
        L.append(f"- Without the correction (the plain kernel gradient, which is not consistent "
                 f"at edges) max Re μ = {fmt_list(plain, 'max_re_mu', '.3g')} /s at κ = "
                 f"{fmt_list(plain, 'kappa', '')} clamped, "
                 f"{fmt_list(sel('both, plain', 'rollers'), 'max_re_mu', '.3g')} /s on rollers: "
                 f"on the clamped plate the per-target correction of the particles an edge cuts "
                 f"is what feeds the modes.")
    ro = [r for r in rows if r["edges"] == "rollers" and r["variant"] == "alternate"
          and r["growing_semi"] > 0]
    if ro:
        L.append(f"- On rollers (default layout), modes are fed at κ = "
                 f"{fmt_list(ro, 'kappa', '')}; the top mode's share on the outline: "
                 f"{fmt_list(ro, 'top_mode_ring0')}.")
    L.append("- A mode with Re μ > 0 is what makes a smaller time step less stable (the "
             "small-Courant tables of stability.md and step_matrix.md): the step's damping of it "
             "falls with Δt while its growth rate, Re μ, does not.")
    with open(os.path.join(a.out, "semi_discrete.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print("\n".join(L))


if __name__ == "__main__":
    main()
