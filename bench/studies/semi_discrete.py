#!/usr/bin/env python3
"""Where the space discretisation makes energy: `./tsph study semi-discrete [--out DIR] [--n N]`
(env TSPH_BUILD; about 2 min at the default N = 15).

With fixed particles one step is y = A x, and A = A₀ + Δt A₁ + Δt² A₂ exactly (the two Taylor
steps; bench/studies/step_matrix.py, bench/study/step_matrix.hpp). A₁ on A₀'s range is the
semi-discrete operator, dx/dt = A₁ x: the space discretisation with no time stepping. An
energy-conserving space discretisation has every eigenvalue μ of A₁ on the imaginary axis; a μ
with Re μ > 0 is a mode the space discretisation feeds, which only the Taylor step's own damping
(of order Δt per unit time) holds back, so it grows once Δt is small enough.

The layout is an N × N square plate (0.5 m, plane stress, E = 10 MPa, ν = 0.3, ρ = 1000 kg/m³,
triangle centroids with alternating diagonals) with two kinds of edges: all four clamped
(v = 0, the stress free: no traction edge anywhere) and all four on rollers (v_n = 0, σ_nt = 0).
For each support ratio κ: max Re μ, the number of modes with Re μ > 0 (above 1e-9 max |μ|), and
where the top mode lives: its share of |x|² on the outline (ring 0), the next ring, and deeper.

Writes DIR (default docs/results/stability/): semi_discrete.csv, semi_discrete.md.
"""
import argparse
import csv
import os
import sys
import tempfile
import time

import numpy as np

import step_matrix  # noqa: E402  (bench/studies/step_matrix.py: the step matrix of a scene)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
EXE = os.path.join(BUILD, "bench", "tsph_step_matrix")
KAPPAS = (1.2, 1.4, 1.6, 1.8, 2.0, 2.4)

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


def matrix(path, kappa, tmp, dt=None):
    return step_matrix.matrix(path, [f"kernel.support_ratio={kappa}"], tmp, dt)


def analyse(path, kappa, tmp):
    m = matrix(path, kappa, tmp)
    ms = [m] + [matrix(path, kappa, tmp, m["dt"] * f) for f in (0.5, 0.25)]
    inv = np.linalg.inv(np.vander(np.array([q["dt"] for q in ms]), 3, increasing=True))
    a0 = sum(inv[0, k] * ms[k]["a"] for k in range(3))
    a1 = sum(inv[1, k] * ms[k]["a"] for k in range(3))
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
    return dict(kappa=kappa, dt_s=m["dt"], state=m["n"], max_re_mu=float(mu.real.max()),
                growing_semi=int((mu.real > tol).sum()), max_abs_mu=float(np.abs(mu).max()),
                top_mode_ring0=float(w[ring == 0].sum()), top_mode_ring1=float(w[ring == 1].sum()),
                top_mode_deeper=float(w[ring >= 2].sum()), top_mode_im=float(abs(mu[top].imag)),
                step_growing_c08=int((lam > 1 + 1e-9).sum()), step_max_lambda=float(lam.max()))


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
        for edges in ("clamped", "rollers"):
            path = os.path.join(tmp, f"{edges}.toml")
            scene(edges, a.n, path)
            for k in KAPPAS:
                r = dict(edges=edges, n=a.n, **analyse(path, k, tmp))
                rows.append(r)
                print(f"{edges} κ = {k}: max Re μ {r['max_re_mu']:.3g} /s, "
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
         "ρ = 1000 kg/m³), triangle centroids with alternating diagonals; all four edges clamped "
         "(v = 0; no traction edge) or all four on rollers (v_n = 0, σ_nt = 0). The step matrix "
         "at C = 0.8 beside it.", "",
         "| edges | κ | max Re μ (1/s) | modes with Re μ > 0 | max \\|μ\\| (1/s) | top mode: "
         "share on the outline / next ring / deeper; \\|Im μ\\| (1/s) | C = 0.8: modes with "
         "\\|λ\\| > 1, max \\|λ\\| |",
         "|---|---|---|---|---|---|---|"]
    for r in rows:
        top = (f"{r['top_mode_ring0']:.2f} / {r['top_mode_ring1']:.2f} / "
               f"{r['top_mode_deeper']:.2f}; {r['top_mode_im']:.3g}"
               if r["growing_semi"] else "–")
        L.append(f"| {r['edges']} | {r['kappa']} | {r['max_re_mu']:.3g} | {r['growing_semi']} | "
                 f"{r['max_abs_mu']:.3g} | {top} | {r['step_growing_c08']}, "
                 f"{r['step_max_lambda']:.9f} |")
    neutral = [r["kappa"] for r in rows if r["edges"] == "clamped" and r["growing_semi"] == 0]
    fed = [r for r in rows if r["edges"] == "clamped" and r["growing_semi"] > 0]
    L += ["", "## What it shows", ""]
    L.append(f"- Clamped all round (no traction edge, no corner between two kinds of condition), "
             f"the space discretisation is energy-neutral to round-off at κ = "
             f"{', '.join(map(str, neutral)) or 'none'}" +
             (f", and feeds modes at κ = {', '.join(str(r['kappa']) for r in fed)} (up to "
              f"Re μ = {max(r['max_re_mu'] for r in fed):.3g} /s), most of their weight away "
              f"from the outline (deeper than one ring: "
              f"{', '.join(format(r['top_mode_deeper'], '.2f') for r in fed)}): an interior property of "
              f"the wide stencil on this layout, not of a boundary treatment." if fed else "."))
    ro = [r for r in rows if r["edges"] == "rollers" and r["growing_semi"] > 0]
    if ro:
        L.append(f"- On rollers, modes are fed at κ = {', '.join(str(r['kappa']) for r in ro)}; "
                 f"the top mode's share on the outline: "
                 f"{', '.join(format(r['top_mode_ring0'], '.2f') for r in ro)}.")
    L.append("- A mode with Re μ > 0 is what makes a smaller time step less stable (the "
             "small-Courant tables of stability.md and step_matrix.md): the step's damping of it "
             "falls with Δt while its growth rate, Re μ, does not.")
    with open(os.path.join(a.out, "semi_discrete.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print("\n".join(L))


if __name__ == "__main__":
    main()
