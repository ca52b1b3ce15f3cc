#!/usr/bin/env python3
"""The stress concentration at a circular hole: `./tsph study kirsch [--quick] [--out DIR]`
(env TSPH_BUILD; output docs/results/kirsch.md, kirsch.csv, kirsch.png, plate_hole.png).

cases/plate_hole.toml (a square plane-stress plate of side W = 0.5 m with a central hole of
radius a = W/20, a `polygon` body, pulled at both ends by σ0 applied suddenly at t = 0, the
hole's rim traction-free in the turning frame, mass-proportional damping) at a/Δx = 4, 5, 6, 8,
10 and run for 30 transits of the plate. The stress concentration factor K = σ_xx/σ0 at the
top of the hole (the probe at (cx, cy + a)) is the mean over the last quarter of the run.

The references: Kirsch's K = 3 in an infinite plate; for the finite width, Peterson's fit to
Howland's solution for a strip, K_gross = K_net / (1 − d/W) with K_net = 3 − 3.14 (d/W) +
3.667 (d/W)² − 1.527 (d/W)³ (d = 2a): 3.023 at d/W = 0.1. --quick runs the case's own a/Δx = 5
for 10 transits (the ctest's subset: no blow-up, σ_rr = 0 on the rim, K as measured). The case itself, as written (1 ms,
snapshots), gives plate_hole.png: σ_xx around the hole at four times, from its snapshots.

What bounds it: the same hole at a/Δx = 10 in a smaller plate (side 8a) for 2 ms, with one thing
changed at a time (the rim's condition, κ, C, the interior's placement), through the Python
module (docs/python.md): which runs blow up, when and where.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
ENGINE = os.path.join(BUILD, "engine", "tsph-engine")
OUT = os.path.join(ROOT, "docs", "results")

CASE = os.path.join(ROOT, "cases", "plate_hole.toml")
E, NU, RHO = 70e9, 0.33, 2700.0      # the case's material (plane stress)
SIGMA0 = 1e6                          # Pa, the case's far-field tension
W, A = 0.5, 0.025                     # m, the case's plate side and hole radius
C_D = math.sqrt(E / (RHO * (1 - NU * NU)))  # the plane-stress dilatational wave speed
T_END = 30 * W / C_D                  # 30 transits of the plate
T_END_QUICK = 10 * W / C_D            # --quick: 10
LEVELS = [4, 5, 6, 8, 10]             # a/Δx
QUICK_K = 2.7590                      # K at a/Δx = 5 after 10 transits, as measured (--quick)


def peterson(d_over_w):
    k_net = 3 - 3.14 * d_over_w + 3.667 * d_over_w ** 2 - 1.527 * d_over_w ** 3
    return k_net / (1 - d_over_w)


def run(out, a_over_dx, end=T_END):
    """The case at spacing a / a_over_dx until `end`, without snapshots."""
    sets = [f"particles.spacing_m={A / a_over_dx:.17g}", f"time.end_s={end:.17g}",
            "output.snapshot_every=0", "output.virtual_snapshots=false", "output.progress=false"]
    cmd = [ENGINE, "run", CASE, "--overwrite", "--out", os.path.join(out, "run")]
    for x in sets:
        cmd += ["--set", x]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       env=dict(os.environ, OMP_PROC_BIND="false"))
    if r.returncode not in (0, 3):  # 3: the run failed (a blow-up), and says so in its summary
        sys.exit(f"kirsch: a/dx = {a_over_dx} exited {r.returncode}:\n{r.stderr[-3000:]}")
    with open(os.path.join(out, "run", "summary.json")) as f:
        summary = json.load(f)
    if summary["status"] != "ok":
        return dict(a_over_dx=a_over_dx, particles=summary["real_particles"],
                    steps=summary["steps"], wall_s=summary["wall_s"], status=summary["status"],
                    message=summary["message"], t_fail=summary["simulated_time_s"])
    with open(os.path.join(out, "run", "probes.csv")) as f:
        rows = list(csv.DictReader(f))
    t = [float(q["t"]) for q in rows]
    late = [q for q, tk in zip(rows, t) if tk >= 0.75 * t[-1]]
    k = sum(float(q["hole_top.stress_xx"]) for q in late) / len(late) / SIGMA0
    spread = (max(float(q["hole_top.stress_xx"]) for q in late) -
              min(float(q["hole_top.stress_xx"]) for q in late)) / SIGMA0
    side = sum(float(q["hole_side.stress_yy"]) for q in late) / len(late) / SIGMA0
    rim = rim_stress(os.path.join(out, "run"))
    return dict(a_over_dx=a_over_dx, particles=summary["real_particles"], steps=summary["steps"],
                wall_s=summary["wall_s"], status=summary["status"], K=k, K_spread=spread, side=side,
                **rim,
                series=[(tk, float(q["hole_top.stress_xx"]) / SIGMA0) for q, tk in zip(rows, t)])


BOUNDS_END = 2e-3  # s: the smaller plate's runs (about 54 transits of its side)
BOUNDS = [  # (what changes, scene text replacements, --set overrides)
    ("none: the rim traction-free (\"outward\"), κ = 1.8, C = 0.5", [], {}),
    ("C = 0.25", [], {"time.courant": 0.25}),
    ("κ = 1.6", [], {"kernel.support_ratio": 1.6}),
    ("κ = 2.0", [], {"kernel.support_ratio": 2.0}),
    ("κ = 2.4", [], {"kernel.support_ratio": 2.4}),
    ("the rim clamped (v = 0)", [('traction_normal = "outward"', "velocity_x = 0.0\nvelocity_y = 0.0")],
     {}),
    ("the interior by Poisson-disk sampling", [], {"particles.placement": "poisson"}),
]


def bounds():
    """The rows of "What bounds it": each variant of the smaller plate, run by the module."""
    import re
    sys.path.insert(0, os.path.join(BUILD, "python"))
    import tsph
    lo, hi, c = W / 2 - 4 * A, W / 2 + 4 * A, W / 2
    with open(CASE) as f:
        text = f.read()
    text = text.replace("[[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]]",
                        f"[[{lo}, {lo}], [{hi}, {lo}], [{hi}, {hi}], [{lo}, {hi}]]")
    for axis in "xy":
        text = text.replace(f"{axis}_m = 0.0 }}", f"{axis}_m = {lo} }}").replace(
            f"{axis}_m = 0.5 }}", f"{axis}_m = {hi} }}")
    rows = []
    for what, edits, sets in BOUNDS:
        t = text
        for a, b in edits:
            assert a in t, a
            t = t.replace(a, b)
        scene = tsph.Scene.from_text(t, "plate_hole (side 8a)")
        for k, v in dict({"particles.spacing_m": A / 10, "time.end_s": BOUNDS_END,
                          "output.progress": False}, **sets).items():
            scene.set(k, v)
        run = tsph.run(scene)
        m = re.search(r"largest at real particle \d+ at \(([-0-9.e]+), ([-0-9.e]+)\)", run.message)
        where = ""
        if m:
            x, y = float(m.group(1)), float(m.group(2))
            r = math.hypot(x - c, y - c)
            where = (f"({x:.4f}, {y:.4f}): {(r - A) / (A / 10):.1f} Δx from the rim"
                     if r < 2 * A else f"({x:.4f}, {y:.4f}): {min(x - lo, hi - x, y - lo, hi - y) / (A / 10):.1f} Δx from the plate's edge")
        rows.append(dict(what=what, status=run.status, steps=run.steps,
                         t=run.summary["simulated_time_s"], where=where,
                         wall=run.summary["wall_s"]))
        print(f"bounds: {what}: {run.status} at {1e3 * rows[-1]['t']:.3f} ms {where}", flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true",
                    help="the case's own a/dx = 5 for 10 transits, checked (ctest)")
    ap.add_argument("--out", default=None, help="output folder (default docs/results/)")
    a = ap.parse_args()
    out = a.out or (os.path.join(BUILD, "kirsch_quick") if a.quick else OUT)
    work = os.path.join(BUILD, "kirsch_quick_runs" if a.quick else "kirsch_runs")
    levels = [5] if a.quick else LEVELS
    ref_w = peterson(2 * A / W)
    res = [run(os.path.join(work, f"a{n}"), n, T_END_QUICK if a.quick else T_END) for n in levels]
    for r in res:
        if r["status"] != "ok":
            print(f"a/dx = {r['a_over_dx']}: {r['particles']} particles: {r['status']} at "
                  f"t = {1e3 * r['t_fail']:.3f} ms: {r['message'][:300]}", flush=True)
            continue
        r["err_inf"] = r["K"] / 3.0 - 1
        r["err_w"] = r["K"] / ref_w - 1
        print(f"a/dx = {r['a_over_dx']}: {r['particles']} particles, {r['steps']} steps, "
              f"{r['wall_s']:.1f} s: K = {r['K']:.4f} (spread {r['K_spread']:.1e}), "
              f"{100 * r['err_inf']:+.2f} % of 3, {100 * r['err_w']:+.2f} % of {ref_w:.3f}; "
              f"sigma_yy/sigma0 at the side {r['side']:.3f}; rim: K {r['K_rim']:.4f}, "
              f"sigma_tt error rms {r['rim_rms']:.3f} max {r['rim_max']:.3f}, "
              f"|sigma_rr| <= {r['rim_srr']:.1e}", flush=True)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "kirsch.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["a_over_dx", "particles", "steps", "wall_s", "status", "t_fail_s", "K",
                    "K_spread", "error_vs_3", "error_vs_finite_width", "side_sigma_yy_over_sigma0",
                    "K_rim", "rim_sigma_tt_rms_error", "rim_sigma_tt_max_error", "rim_sigma_rr_max"])
        for r in res:
            ok = r["status"] == "ok"
            g = (lambda k, fmt: format(r[k], fmt) if ok else "")
            w.writerow([r["a_over_dx"], r["particles"], r["steps"], f"{r['wall_s']:.2f}",
                        r["status"], "" if ok else f"{r['t_fail']:.6g}", g("K", ".6f"),
                        g("K_spread", ".3g"), g("err_inf", ".5f"), g("err_w", ".5f"),
                        g("side", ".5f"), g("K_rim", ".5f"), g("rim_rms", ".5f"),
                        g("rim_max", ".5f"), g("rim_srr", ".3g")])
    if a.quick:
        # The subset's contract: the case runs its 10 transits without a blow-up, its rim holds
        # σ_rr = 0 (the turning frame's prescription), and K is the one measured (a regression
        # check of the engine's figure, not of the physics: kirsch.md says how far it is off).
        r = res[0]
        ok = (r["status"] == "ok" and r["rim_srr"] < 1e-12 and abs(r["K"] - QUICK_K) < 0.01 and
              r["K_spread"] < 0.05)
        print("kirsch quick:", "ok" if ok else "FAILED", flush=True)
        return 0 if ok else 1
    plot(res, out)
    case = plot_case(os.path.join(work, "case"), out)
    limits = bounds()
    done = [r for r in res if r["status"] == "ok"]
    with open(os.path.join(out, "kirsch.md"), "w") as f:
        f.write(f"""# Stress concentration at a circular hole

Regenerate: `./tsph study kirsch` (bench/studies/kirsch.py; the runs below took
{(sum(r['wall_s'] for r in res) + sum(r['wall'] for r in limits)) / 60:.0f} min on the 2-vCPU development machine).

`cases/plate_hole.toml`: a square plane-stress plate (E = 70 GPa, ν = 0.33, ρ = 2700 kg/m³) of
side W = {W} m with a central hole of radius a = W/20, a `polygon` body, pulled at both ends by
σ0 = 1 MPa from t = 0; the hole's rim traction-free in the turning frame, κ = 1.8, C = 0.5,
mass-proportional damping c = 17,000 /s; here at several spacings, each run for
{T_END * 1e3:.2f} ms (30 transits of the plate). K = σ_xx/σ0 at the probe on top of the hole,
averaged over the last quarter of the run (spread: its max − min there); on the rim, from the
last snapshot, K interpolated to θ = ±90° and the error of σ_θθ/σ0 against Kirsch's
1 − 2 cos 2θ over every rim particle. References: Kirsch, K = 3 (infinite plate); Peterson's fit
to Howland's strip, K = {ref_w:.3f} at d/W = 0.1.

| a/Δx | particles | steps | wall (s) | status | K | spread | vs 3 | vs {ref_w:.3f} | σ_yy/σ0 at the side (Kirsch: −1) | K on the rim at ±90° | rim σ_θθ error, RMS / max |
|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|
""")
        for r in res:
            if r["status"] != "ok":
                f.write(f"| {r['a_over_dx']} | {r['particles']} | {r['steps']} | {r['wall_s']:.1f} | "
                        f"{r['status']} at {1e3 * r['t_fail']:.3f} ms | | | | | | | |\n")
                continue
            f.write(f"| {r['a_over_dx']} | {r['particles']} | {r['steps']} | {r['wall_s']:.1f} | ok | "
                    f"{r['K']:.4f} | {r['K_spread']:.1e} | {100 * r['err_inf']:+.2f} % | "
                    f"{100 * r['err_w']:+.2f} % | {r['side']:.3f} | {r['K_rim']:.3f} | "
                    f"{r['rim_rms']:.3f} / {r['rim_max']:.3f} |\n")
        fails = [r for r in res if r["status"] != "ok"]
        f.write(f"""
The target (K within 3 % of 3, converging with resolution) is not met, and the cause is not
the resolution: a mode near the rim grows. Where the runs finish, σ_rr on the rim is 0 to
round-off (the frame prescribes it), but σ_θθ along the rim scatters by
{min(r['rim_rms'] for r in done):.2f}–{max(r['rim_rms'] for r in done):.2f} σ0 (RMS) about Kirsch's
distribution at the end, more than after 10 transits (`--quick`: K = {QUICK_K} at a/Δx = 5, the
spread of K over the last quarter {min(r['K_spread'] for r in done):.2f}–{max(r['K_spread'] for r in done):.2f} here), and the finer
layouts blow up, the guard naming a particle beside the rim. The growth is slow, so the case as
written (1 ms, about 11 transits) finishes.
""")
        if fails:
            f.write("\nRuns that blew up (the runaway-energy guard's message):\n\n")
            for r in fails:
                f.write(f"- a/Δx = {r['a_over_dx']}: {r['message'].split('. The Courant')[0]}.\n")
        f.write(f"""
## What bounds it

The hole at a/Δx = 10 in a smaller plate (side 8a, the same loads and damping) for
{BOUNDS_END * 1e3:g} ms, with one thing changed at a time:

| changed | status | at (ms) | steps | where the guard points |
|---|---|---:|---:|---|
""")
        for r in limits:
            f.write(f"| {r['what']} | {r['status']} | {1e3 * r['t']:.3f} | {r['steps']} | "
                    f"{r['where']} |\n")
        f.write("""
With the rim clamped, the same layout runs; with it traction-free it blows up, at κ = 1.8 and
sooner at κ = 2.0 and 2.4, at about the same time whatever the time step (a growth fixed in physical time,
fed by the space discretisation), and a disordered interior fails sooner, at the plate's axis
traction edges. This is the fed mode of docs/method.md §7.4: at a particle whose support an edge
cuts, the corrected gradient depends on the particle's own value (c_II ≠ 0), more so the wider
the support and the less symmetric its neighbourhood; a traction edge, where the stress is held
and the velocity is free, lets it grow. The remedy there (gradient and divergence adjoint by
construction, consistent at edges) is open. A narrower support, where c_II is smaller, holds
for these 2 ms; that it holds for every run is not shown here.
""")
        f.write(f"""
![K against time](kirsch.png)

The case as written (a/Δx = 5, {case['steps']} steps, {case['frames']} snapshots): σ_xx/σ0 around the hole
at four times, drawn from its snapshots.

![the case's snapshots](plate_hole.png)
""")
    return 0


def plot(res, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in res:
        if r["status"] != "ok":
            continue
        t, k = zip(*r["series"])
        ax.plot([1e3 * x for x in t], k, label=f"a/Δx = {r['a_over_dx']}")
    ax.axhline(3.0, color="k", lw=0.8, ls="--", label="Kirsch, 3")
    ax.axhline(peterson(2 * A / W), color="gray", lw=0.8, ls=":", label="finite width")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("σ_xx / σ0 at the top of the hole")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "kirsch.png"), dpi=110)


def rim_stress(run_dir):
    """From the last snapshot: σ_θθ/σ0 on the hole's rim against Kirsch's 1 − 2 cos 2θ (RMS and
    largest error over the rim particles), the largest |σ_rr|/σ0 there, and K at the top and
    bottom of the hole (σ_θθ interpolated to θ = ±90° from the rim particles either side)."""
    import glob
    import numpy as np
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    f = sorted(glob.glob(os.path.join(run_dir, "snapshots", "real_*.vtp")))[-1]
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(f)
    r.Update()
    o = r.GetOutput()
    p = vtk_to_numpy(o.GetPoints().GetData())
    d = o.GetPointData()
    sxx, syy, sxy = (vtk_to_numpy(d.GetArray(k)) / SIGMA0 for k in ("stress_xx", "stress_yy", "stress_xy"))
    rim = vtk_to_numpy(d.GetArray("group_hole")) == 1
    th = np.arctan2(p[rim, 1] - W / 2, p[rim, 0] - W / 2)
    c, s_ = np.cos(th), np.sin(th)
    stt = sxx[rim] * s_ ** 2 + syy[rim] * c ** 2 - 2 * sxy[rim] * s_ * c
    srr = sxx[rim] * c ** 2 + syy[rim] * s_ ** 2 + 2 * sxy[rim] * s_ * c
    err = stt - (1 - 2 * np.cos(2 * th))
    order = np.argsort(th)
    th_s, stt_s = th[order], stt[order]
    k_top = np.interp(np.pi / 2, th_s, stt_s)
    k_bottom = np.interp(-np.pi / 2, th_s, stt_s)
    return dict(rim_rms=float(np.sqrt(np.mean(err ** 2))), rim_max=float(np.max(np.abs(err))),
                rim_srr=float(np.max(np.abs(srr))), K_rim=0.5 * float(k_top + k_bottom),
                rim_particles=int(rim.sum()))


def read_vtp(path):
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    o = r.GetOutput()
    return vtk_to_numpy(o.GetPoints().GetData()), vtk_to_numpy(o.GetPointData().GetArray("stress_xx"))


def plot_case(work, out):
    """Runs the case as written, with its snapshots, and draws σ_xx near the hole at 4 times."""
    import xml.etree.ElementTree as ET
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    run_dir = os.path.join(work, "run")
    r = subprocess.run([ENGINE, "run", CASE, "--overwrite", "--out", run_dir, "--set",
                        "output.progress=false"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       env=dict(os.environ, OMP_PROC_BIND="false"))
    if r.returncode != 0:
        sys.exit(f"kirsch: the case failed ({r.returncode}):\n{r.stderr[-3000:]}")
    frames = [(float(d.get("timestep")), d.get("file")) for d in
              ET.parse(os.path.join(run_dir, "snapshots.pvd")).getroot().findall("./Collection/DataSet")]
    with open(os.path.join(run_dir, "summary.json")) as f:
        steps = json.load(f)["steps"]
    picks = [frames[round(k * (len(frames) - 1) / 3)] for k in (0.25, 1, 2, 3)]
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.8))
    for ax, (t, name) in zip(axes, picks):
        p, sxx = read_vtp(os.path.join(run_dir, name))
        near = (abs(p[:, 0] - W / 2) < 4 * A) & (abs(p[:, 1] - W / 2) < 4 * A)
        sc = ax.scatter(p[near, 0], p[near, 1], c=sxx[near] / SIGMA0, s=9, cmap="RdBu_r",
                        vmin=-1.5, vmax=3.5)
        ax.set_title(f"t = {1e3 * t:.3f} ms")
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(sc, ax=axes, label="σ_xx / σ0", shrink=0.9)
    fig.savefig(os.path.join(out, "plate_hole.png"), dpi=100)
    return dict(steps=steps, frames=len(frames))


if __name__ == "__main__":
    sys.exit(main())
