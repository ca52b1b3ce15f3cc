#!/usr/bin/env python3
"""The cantilever in bending: `./tsph study cantilever [--out DIR]` (env TSPH_BUILD).

cases/stability/cantilever.toml (a clamped plane-stress beam, L = 2 m, h = 0.2 m, vibrating in
its first bending mode) run with $TSPH_BUILD/engine/tsph-engine:

1. the first-mode period with fixed particles (the linear problem) at 41 × 5, 81 × 9 and
   161 × 17 particles, 3 s, against a Timoshenko beam (computed here by shooting);
2. the energy over 10 s (8 periods) at 81 × 9: the case (moving particles, field advection),
   the same with fixed particles, and the free edges' groups reaching the clamp's corners
   (tests/scenes/cantilever_outward_corners.toml: σ_xy = 0 prescribed there as well, the union
   of the adjacent prescriptions) at 81 × 9 and 161 × 17;
3. the case with σ_xy = 0, or σ_yy = 0, prescribed at the clamp's two corners (fixed
   particles, 10 s): which of the corner's stresses makes the energy grow;
4. the case with the particles moved by their own velocities (time.advection = "trapezoid");
5. long runs, 60 s (48 periods), at 81 × 9: fixed particles at κ = 1.8 (C = 0.8 and 0.5) and
   1.4, with the free end's corners held by axis groups σ = 0 (the condition the outward edges'
   corners impose themselves: the same run), with the clamp's corners in the free edges,
   and the case itself.

Writes DIR (default docs/results/stability/): cantilever.csv (one row per run), cantilever.png and
cantilever.md, whose figures are all computed here from the runs' own output files.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASE = os.path.join(ROOT, "cases", "stability", "cantilever.toml")
CORNERS = os.path.join(ROOT, "tests", "scenes", "cantilever_outward_corners.toml")
E, NU, RHO, H, L = 1e7, 0.3, 1000.0, 0.2, 2.0


def timoshenko_period():
    """First bending period of the cantilever Timoshenko beam (tests/test_cantilever.cpp has the
    same equations): RK4 shooting from the clamp, bisection on the free end's determinant."""
    G, A, I = E / (2 * (1 + NU)), H, H ** 3 / 12
    k = 10 * (1 + NU) / (12 + 11 * NU)

    def det(w):
        def f(y):
            return np.array([y[1], y[3] - RHO * w * w * y[0] / (k * G), y[3],
                             -(RHO * I * w * w * y[2] + k * G * A * (y[1] - y[2])) / (E * I)])
        cols = []
        for y in (np.array([0.0, 1, 0, 0]), np.array([0.0, 0, 0, 1])):
            n = 4000
            dx = L / n
            for _ in range(n):
                k1 = f(y)
                k2 = f(y + 0.5 * dx * k1)
                k3 = f(y + 0.5 * dx * k2)
                k4 = f(y + dx * k3)
                y = y + dx / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            cols.append((y[3], y[1] - y[2]))
        return cols[0][0] * cols[1][1] - cols[1][0] * cols[0][1]

    w_eb = 1.875104068711961 ** 2 * math.sqrt(E * I / (RHO * A)) / L ** 2
    lo, hi = 0.8 * w_eb, w_eb
    dlo = det(lo)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        dm = det(mid)
        if dlo * dm <= 0:
            hi = mid
        else:
            lo, dlo = mid, dm
    return 2 * math.pi / (0.5 * (lo + hi)), 2 * math.pi / w_eb


def fitted_period(t, u):
    """ω minimising the residual of u ≈ a sin ωt + b cos ωt + c + d t (scan, then refinement)."""
    def residual(w):
        A = np.c_[np.sin(w * t), np.cos(w * t), np.ones_like(t), t]
        c = np.linalg.lstsq(A, u, rcond=None)[0]
        return float(np.sum((A @ c - u) ** 2))
    ws = np.linspace(3.0, 7.0, 401)
    best = ws[int(np.argmin([residual(w) for w in ws]))]
    a, b = best - 0.01, best + 0.01
    g = 0.5 * (math.sqrt(5) - 1)
    for _ in range(60):
        c, d = b - g * (b - a), a + g * (b - a)
        rc, rd = residual(c), residual(d)
        if rc < rd:
            b = d
        else:
            a = c
    return 2 * math.pi / (0.5 * (a + b))


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def run(label, scene, sets, tmp, args=()):
    """One engine run with `sets` (scene keys) and `args` (options of `tsph-engine run`)."""
    out = os.path.join(tmp, label)
    cmd = [os.path.join(os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp")),
                        "engine", "tsph-engine"), "run", "--overwrite", *args, scene, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    env = dict(os.environ, OMP_NUM_THREADS="1", OMP_PROC_BIND="false")
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    if p.returncode != 0 and summary.get("status") != "failed":
        sys.exit(f"cantilever study: {' '.join(cmd)} exited with {p.returncode}:\n{p.stderr}")
    energy, probes = read(os.path.join(out, "energy.csv")), read(os.path.join(out, "probes.csv"))
    row = dict(label=label, scene=os.path.relpath(scene, ROOT), sets=" ".join(sets),
               particles=summary["real_particles"], status=summary["status"],
               simulated_s=summary["simulated_time_s"], steps=summary["steps"],
               wall_s=summary["wall_s"], particle_steps_per_s=summary["particle_steps_per_s"],
               energy_change=energy["total"][-1] / energy["total"][0] - 1,
               max_energy=energy["total"].max() / energy["total"][0],
               period_s=fitted_period(probes["t"], probes["tip.displacement_y"])
               if summary["status"] == "ok" else math.nan,
               warnings=len(summary["warnings"]), message=summary.get("message", "")[:200])
    return row, energy, probes


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "stability"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    start = time.time()
    fixed = ["effects=[]"]
    jobs = [(f"fixed {c}", CASE, fixed + ["time.end_s=3.0", f"particles.count=[{c}]"])
            for c in ("41,5", "81,9", "161,17")]
    jobs += [("case 10 s", CASE, []), ("fixed 10 s", CASE, fixed),
             ("corners 81,9", CORNERS, ["particles.count=[81,9]", "time.end_s=10.0"]),
             ("corners 161,17", CORNERS, ["particles.count=[161,17]", "time.end_s=10.0"]),
             ("trapezoid", CASE, ['time.advection="trapezoid"'])]
    sparse = ["time.end_s=60.0", "output.probe_every=1000", "output.energy_every=2000"]
    jobs += [("long 1.8 C 0.8", CASE, fixed + sparse),
             ("long 1.8 C 0.5", CASE, fixed + sparse + ["time.courant=0.5"]),
             ("long 1.4 C 0.8", CASE, fixed + sparse + ["kernel.support_ratio=1.4"]),
             ("long moving", CASE, sparse),
             ("long clamp corners", CORNERS, sparse + ["particles.count=[81,9]"])]
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(2) as ex:
        # The case with one stress component prescribed at the clamp's two corners as well.
        for comp in ("stress_xy", "stress_yy"):
            path = os.path.join(tmp, f"corner_{comp}.toml")
            with open(CASE) as src, open(path, "w") as dst:
                dst.write(src.read())
                for k, y in enumerate((0.0, 0.2)):
                    dst.write(f'\n[[boundary]]\nname = "corner{k}"\n'
                              f"where = {{ box_m = [0.0, {y}, 0.0, {y}], tol_m = 1e-3 }}\n"
                              f"{comp} = 0.0\n")
            jobs.append((f"corner {comp}", path, fixed))
        # The free end's corners held by axis groups σ = 0 (all three) instead of the outward
        # edges' own corner treatment, which imposes the same (docs/method.md §5.4).
        path = os.path.join(tmp, "end_corners.toml")
        with open(CASE) as src, open(path, "w") as dst:
            text = src.read()
            for y in ("0.0", "0.2"):
                text = text.replace(f"box_m = [0.01, {y}, 2.0, {y}]", f"box_m = [0.01, {y}, 1.99, {y}]")
            text = text.replace('where = { x_m = 2.0 }', 'where = { box_m = [2.0, 0.01, 2.0, 0.19], tol_m = 1e-3 }')
            dst.write(text)
            for k, y in enumerate((0.0, 0.2)):
                dst.write(f'\n[[boundary]]\nname = "end_corner{k}"\n'
                          f"where = {{ box_m = [2.0, {y}, 2.0, {y}], tol_m = 1e-3 }}\n"
                          "stress_xx = 0.0\nstress_yy = 0.0\nstress_xy = 0.0\n")
        jobs.append(("long end corners", path, fixed + sparse))
        results = list(ex.map(lambda j: run(*j, tmp), jobs))
    rows = [r for r, _, _ in results]
    by = {r["label"]: (r, e, p) for r, e, p in results}
    with open(os.path.join(a.out, "cantilever.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    t_timo, t_eb = timoshenko_period()
    T = [by[f"fixed {c}"][0]["period_s"] for c in ("41,5", "81,9", "161,17")]
    order = math.log2((T[0] - T[1]) / (T[1] - T[2]))
    extrap = T[2] - (T[1] - T[2]) / (2 ** order - 1)

    def rate(label):  # energy growth per second over the second half of the run
        _, e, _ = by[label]
        half = len(e["t"]) // 2
        return np.polyfit(e["t"][half:], e["total"][half:] / e["total"][0], 1)[0]

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for label in ("case 10 s", "fixed 10 s"):
        _, _, p = by[label]
        ax[0].plot(p["t"], p["tip.displacement_y"], label=label)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("tip displacement u_y (m)")
    ax[0].set_title(f"81 × 9; Timoshenko T1 = {t_timo:.4f} s")
    ax[0].legend()
    for label in ("case 10 s", "fixed 10 s", "corners 81,9", "corners 161,17"):
        _, e, _ = by[label]
        ax[1].plot(e["t"], e["total"] / e["total"][0], label=label)
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("E / E(0)")
    ax[1].set_title("energy; 'corners': the free edges' σ_nn = σ_nt = 0 at the clamp's corners too")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "cantilever.png"), dpi=90)

    r = {k: v[0] for k, v in by.items()}
    md = [
        "# The cantilever in bending",
        "",
        "Generated by `./tsph study cantilever` (bench/studies/cantilever.py) in "
        f"{time.time() - start:.0f} s; one row per run in [cantilever.csv](cantilever.csv).",
        "",
        "[cases/stability/cantilever.toml](../../../cases/stability/cantilever.toml): a plane-stress "
        "beam L = 2 m, h = 0.2 m, E = 10 MPa, ν = 0.3, ρ = 1000 kg/m³, clamped at x = 0, "
        "traction-free elsewhere (traction_normal = \"outward\"), started with v_y = 0.25 x² m/s; "
        "moving particles, Jaumann, time.advection = \"field\", κ = 1.8, C = 0.8.",
        "",
        "## The first-mode period against a Timoshenko beam (fixed particles, 3 s)",
        "",
        f"Timoshenko (Cowper's shear coefficient, shooting): T1 = {t_timo:.5f} s; "
        f"Euler-Bernoulli {t_eb:.5f} s.",
        "",
        "| particles | period (s) | off Timoshenko |",
        "|---|---|---|",
    ]
    for c, t in zip(("41 × 5", "81 × 9", "161 × 17"), T):
        md.append(f"| {c} | {t:.5f} | {100 * (t / t_timo - 1):+.2f} % |")
    md += [
        "",
        f"Order {order:.2f}; Richardson's extrapolation {extrap:.5f} s, "
        f"{100 * (extrap / t_timo - 1):+.3f} % off Timoshenko's period.",
        "",
        "## Energy over 10 s (8 periods)",
        "",
        "| run | particles | status | E(end)/E(0) − 1 | max E/E(0) | growth per s (second half) | period (s) | wall (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label in ("case 10 s", "fixed 10 s", "corners 81,9", "corners 161,17",
                  "corner stress_xy", "corner stress_yy"):
        x = r[label]
        md.append(f"| {label} | {x['particles']} | {x['status']} | {100 * x['energy_change']:+.2f} % "
                  f"| {x['max_energy']:.4f} | {100 * rate(label):+.3f} % | {x['period_s']:.5f} "
                  f"| {x['wall_s']:.1f} |")
    g81, g161 = rate("corners 81,9"), rate("corners 161,17")
    md += [
        "",
        "With the free edges' groups reaching the clamp's corners (the union of docs/method.md §5.6: "
        "v = 0 and σ_nn = σ_nt = 0 there), the energy grows steadily with no work done on the "
        f"body: {100 * g81:+.3f} % per second at 81 × 9, {100 * g161:+.3f} % at 161 × 17 "
        f"(order {math.log2(g81 / g161):.2f} in the spacing if both are positive). Of the two "
        "stresses, σ_xy = 0 at those corners alone "
        f"({100 * rate('corner stress_xy'):+.3f} % per second, fixed particles, 81 × 9) does it, "
        f"σ_yy = 0 alone does not ({100 * rate('corner stress_yy'):+.3f} %): the case leaves the "
        "corners to the clamp.",
        "",
        "![cantilever](cantilever.png)",
        "",
        "## Long runs (60 s, 48 periods)",
        "",
        "| run | status | stopped at (s) | E/E(0) at 21 s | E/E(0), last sample (every 2000 steps) | message |",
        "|---|---|---|---|---|---|",
    ]
    for label, what in (("long 1.8 C 0.8", "fixed, κ = 1.8, C = 0.8 (the case's)"),
                        ("long 1.8 C 0.5", "fixed, κ = 1.8, C = 0.5"),
                        ("long 1.4 C 0.8", "fixed, κ = 1.4, C = 0.8"),
                        ("long end corners", "fixed, κ = 1.8, the free end's corners σ = 0 as axis groups"),
                        ("long clamp corners", "fixed, κ = 1.8, the clamp's corners in the free edges"),
                        ("long moving", "the case: moving particles, κ = 1.8")):
        x, e, _ = by[label]
        at21 = e["total"][min(np.searchsorted(e["t"], 21.0), len(e["t"]) - 1)] / e["total"][0]
        md.append(f"| {what} | {x['status']} | {x['simulated_s']:.2f} | {at21:.4f} "
                  f"| {e['total'][-1] / e['total'][0]:.4f} | {x['message'][:90]} |")
    md += [
        "",
        "## The particles moved by their own velocities",
        "",
        f"time.advection = \"trapezoid\" (docs/method.md §6): {r['trapezoid']['status']} at "
        f"t = {r['trapezoid']['simulated_s']:.3f} s ({r['trapezoid']['simulated_s'] / t_timo:.2f} "
        f"of a period): {r['trapezoid']['message']}…",
        "",
    ]
    with open(os.path.join(a.out, "cantilever.md"), "w") as f:
        f.write("\n".join(md))
    print("\n".join(md))


if __name__ == "__main__":
    main()
