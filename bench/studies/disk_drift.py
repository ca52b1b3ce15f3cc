#!/usr/bin/env python3
"""The spinning disk's particle drift: `./tsph study disk-drift [--out DIR]` (env TSPH_BUILD).

The requirement is "no growth of particle disorder" in the spinning disk
(cases/stability/spinning_disk.toml). The disorder measured without the rigid motion, the
non-affine displacement D²_min over each particle's first ring of cell neighbours
(baseline::non_affine_disorder, column `non_affine` of the driver, in units of Δx), grows. This
study measures how, with the driver $TSPH_BUILD/bench/tsph_tensile_study (bench/tensile_study.cpp,
mode `disk`, the scene as written: traction-free "outward" rim, midpoint step-2 geometry):

1. resolution: rings 5, 10, 20 (Δx = R/rings), a quarter revolution, C = 0.8;
2. the Mach number ΩR/c: Ω = 5, 10, 20 rad/s at rings 5, a quarter revolution, and E × 4 at
   Ω = 10;
3. the Courant number: rings 5, four revolutions, C = 0.4, 0.5, 0.6, 0.8;
4. variants at rings 5, a quarter revolution: κ = 1.4 and 2.2, step-2 geometry at tⁿ, moving
   particles without the Jaumann rate (--no-jaumann);
5. time.advection = "field": rings 5, 10, 20 for a quarter revolution, rings 5 for four
   revolutions at C = 0.8, and a quarter revolution at C = 0.4 and 0.2 (with the trapezoid too).

Writes DIR (default docs/results/stability/): disk_drift.csv (one row per run), disk_drift.png, and
disk_drift.md, whose figures are all computed here from the runs' own CSV files.
"""
import argparse
import concurrent.futures as cf
import csv
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tensile import ROOT, driver  # noqa: E402  (the same driver, bench/tensile_study.cpp)


def spin(group, label, rings=5, courant=0.8, omega=10.0, revolutions=0.25, sets=(), every=100,
         flags=(), tmp="."):
    """One run of the disk; returns its row (dict) and its time series."""
    end = revolutions * 2 * math.pi / omega
    csv_path = os.path.join(tmp, f"{group}_{label}.csv".replace(" ", "_").replace("=", ""))
    cmd = [driver(), "disk", ROOT, csv_path, "--every", str(every),
           "--set", f"particles.rings={rings}", "--set", f"time.courant={courant}",
           "--set", f"time.end_s={end!r}",
           "--set", f"initial.velocity_x={{ linear = [0.0, 0.0, {-omega!r}] }}",
           "--set", f"initial.velocity_y={{ linear = [0.0, {omega!r}, 0.0] }}"]
    for s in sets:
        cmd += ["--set", s]
    cmd += list(flags)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    if p.returncode not in (0, 3):
        sys.exit(f"disk_drift study: {' '.join(cmd)} exited with {p.returncode}:\n{p.stderr}")
    m = re.search(r"disk: (\d+) particles, (\d+) of (\d+) steps \(([0-9.]+) revolutions\), "
                  r"dt ([0-9.e+-]+) s", p.stdout)
    particles, done, planned, revs, dt = int(m[1]), int(m[2]), int(m[3]), float(m[4]), float(m[5])
    with open(csv_path) as f:
        series = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    na = [r["non_affine"] for r in series]
    steps = [r["t"] / dt for r in series]
    quarter = max(i for i, s in enumerate(steps) if 4 * s <= planned + 0.5)
    half = max(i for i, s in enumerate(steps) if 2 * s <= done + 0.5)
    slope = (na[-1] - na[half]) / (steps[-1] - steps[half]) if steps[-1] > steps[half] else math.nan
    dx = 1.0 / rings
    row = dict(group=group, label=label, rings=rings, particles=particles, courant=courant,
               omega=omega, dt_s=dt, steps_planned=planned, steps_done=done,
               revolutions_done=revs, completed=int(p.returncode == 0),
               non_affine_quarter=na[quarter], non_affine_end=na[-1],
               growth_quarter_to_end=na[-1] / na[quarter] if na[quarter] > 0 else math.nan,
               drift_per_step=slope, drift_end_m=na[-1] * dx,
               max_angular_momentum_drift=max(abs(r["angular_momentum_drift"]) for r in series),
               max_energy_drift=max(abs(r["energy_drift"]) for r in series),
               max_stress_ratio=max(max(r["max_rr"], r["max_tt"]) for r in series))
    return row, [(r["revolutions"], r["non_affine"]) for r in series]


def fmt(x, digits=3):
    return f"{x:.{digits}e}" if isinstance(x, float) and math.isfinite(x) else str(x)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "stability"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    start = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [("resolution", f"rings {n}", dict(rings=n, every=100 * n // 5)) for n in (5, 10, 20)]
        jobs += [("mach", f"omega {w:g}", dict(omega=w, every=max(25, int(100 * 10 / w))))
                 for w in (5.0, 20.0)]
        jobs += [("mach", "E x4", dict(sets=["material.youngs_modulus_Pa=840e9"]))]
        jobs += [("courant", f"C {c}", dict(courant=c, revolutions=4.0, every=500))
                 for c in (0.4, 0.5, 0.6, 0.8)]
        jobs += [("variant", "kappa 1.4", dict(sets=["kernel.support_ratio=1.4"])),
                 ("variant", "kappa 2.2", dict(sets=["kernel.support_ratio=2.2"])),
                 ("variant", "geometry start", dict(sets=['time.step2_geometry="start"'])),
                 ("variant", "no Jaumann", dict(flags=["--no-jaumann"]))]
        field = ['time.advection="field"']
        jobs += [("field", f"rings {n}", dict(rings=n, every=100 * n // 5, sets=field))
                 for n in (5, 10, 20)]
        jobs += [("field", "C 0.8", dict(revolutions=4.0, every=500, sets=field))]
        for c in (0.4, 0.2):  # a quarter revolution at smaller steps, both advections
            jobs += [("field", f"quarter C {c}", dict(courant=c, every=int(100 * 0.8 / c), sets=field)),
                     ("trapezoid", f"quarter C {c}", dict(courant=c, every=int(100 * 0.8 / c)))]
        with cf.ThreadPoolExecutor(2) as ex:
            futures = [ex.submit(spin, g, l, tmp=tmp, **kw) for g, l, kw in jobs]
            results = [f.result() for f in futures]
    rows = [r for r, _ in results]
    series = {(r["group"], r["label"]): s for r, s in results}
    with open(os.path.join(a.out, "disk_drift.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    by = {(r["group"], r["label"]): r for r in rows}
    res = [by[("resolution", f"rings {n}")] for n in (5, 10, 20)]
    orders_dx = [math.log2(res[i]["non_affine_end"] / res[i + 1]["non_affine_end"]) for i in (0, 1)]
    orders_m = [math.log2(res[i]["drift_end_m"] / res[i + 1]["drift_end_m"]) for i in (0, 1)]
    base = res[0]
    mach = [by[("mach", "omega 5")], base, by[("mach", "omega 20")]]
    cour = [by[("courant", f"C {c}")] for c in (0.4, 0.5, 0.6, 0.8)]
    var = [base] + [by[("variant", v)] for v in ("kappa 1.4", "kappa 2.2", "geometry start",
                                                  "no Jaumann")]
    fres = [by[("field", f"rings {n}")] for n in (5, 10, 20)]
    fcour = by[("field", "C 0.8")]
    forders_m = [math.log2(fres[i]["drift_end_m"] / fres[i + 1]["drift_end_m"]) for i in (0, 1)]

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for r in cour:
        s = series[(r["group"], r["label"])]
        ax[0].loglog([p[0] for p in s[1:]], [p[1] for p in s[1:]],
                       label=f"C = {r['courant']}" + ("" if r["completed"] else " (stopped)"))
    ax[0].set_xlabel("revolutions")
    ax[0].set_ylabel("non-affine disorder D²_min / Δx")
    ax[0].set_title("rings 5, four revolutions (slope 1: linear in time)")
    ax[0].legend()
    dxs = [1.0 / r["rings"] for r in res]
    ax[1].loglog(dxs, [r["drift_end_m"] for r in res], "o-", label="D²_min · Δx (m)")
    ax[1].loglog(dxs, [r["non_affine_end"] for r in res], "s-", label="D²_min / Δx")
    ax[1].set_xlabel("Δx (m)")
    ax[1].set_title("a quarter revolution, C = 0.8")
    ax[1].legend()
    fig.suptitle("Spinning disk: the non-affine drift of the particles (bench/studies/disk_drift.py)")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "disk_drift.png"), dpi=110)

    def table(head, rs, cols):
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in rs:
            lines.append("| " + " | ".join(c(r) for c in cols) + " |")
        return "\n".join(lines)

    md = f"""# The spinning disk's particle drift ("no growth of particle disorder")

`./tsph study disk-drift` (bench/studies/disk_drift.py; {time.time() - start:.0f} s on this machine)
runs cases/stability/spinning_disk.toml as written (traction-free rim turning with the body,
midpoint step-2 geometry, κ = 1.8) through `build/openmp/bench/tsph_tensile_study disk`, for
example

    build/openmp/bench/tsph_tensile_study disk . OUT.csv --set particles.rings=5 --every 100 \\
        --set time.courant=0.8 --set time.end_s=0.15708

(a quarter revolution at Ω = 10 rad/s). The measure is the non-affine disorder: the rms of each
particle's D²_min over its first ring of cell neighbours, against the initial layout, in units
of Δx = R/rings (`baseline::non_affine_disorder`; zero for any rigid motion and any affine
deformation, so neither the rotation nor the breathing counts). Drift per step = its slope over
the second half of a run. Figures: disk_drift.csv, disk_drift.png.

![disk drift](disk_drift.png)

## It is a discretisation error: it falls with Δx

{table(["rings (particles)", "Δx (m)", "steps", "D²_min / Δx at ¼ revolution", "in metres", "drift per step (Δx)"], res,
       [lambda r: f"{r['rings']} ({r['particles']})", lambda r: f"{1 / r['rings']:g}",
        lambda r: str(r["steps_done"]), lambda r: fmt(r["non_affine_end"]),
        lambda r: fmt(r["drift_end_m"]), lambda r: fmt(r["drift_per_step"])])}

Observed order under refinement: {orders_dx[0]:.2f} and {orders_dx[1]:.2f} in units of Δx,
{orders_m[0]:.2f} and {orders_m[1]:.2f} in metres. At a fixed resolution the drift grows
linearly in time, so "no growth" is not met at any resolution; but the amount after a given
time vanishes under refinement, faster than the spacing.

## It is made per step, in proportion to (ΩR/c)²

{table(["Ω (rad/s)", "steps to ¼ revolution", "D²_min / Δx at ¼ revolution", "drift per step (Δx)"], mach,
       [lambda r: f"{r['omega']:g}", lambda r: str(r["steps_done"]), lambda r: fmt(r["non_affine_end"]),
        lambda r: fmt(r["drift_per_step"])])}

Ω doubled: the drift per step ×{mach[1]['drift_per_step'] / mach[0]['drift_per_step']:.2f} and
×{mach[2]['drift_per_step'] / mach[1]['drift_per_step']:.2f} (4 would be ∝ Ω²), so per revolution
(∝ 1/Ω steps) it grows ∝ Ω. Scaling E by 4 at Ω = 10 instead (c doubled, Δt halved) gives
{fmt(by[("mach", "E x4")]["non_affine_end"])} at a quarter revolution against
{fmt(mach[0]["non_affine_end"])} for Ω = 5: the problem depends on ΩR/c and on the layout only.

## The Courant number: the same per step at first; the smaller C, the sooner it grows

{table(["C", "steps", "revolutions", "D²_min / Δx ¼ → end", "end / ¼ (4 if linear)", "drift per step (Δx, 2nd half)", "max σ/σ_steady", "max |ΔL/L0|"], cour,
       [lambda r: str(r["courant"]), lambda r: f"{r['steps_done']} of {r['steps_planned']}",
        lambda r: f"{r['revolutions_done']:.3f}" + ("" if r["completed"] else " (stopped by the guard)"),
        lambda r: f"{fmt(r['non_affine_quarter'])} → {fmt(r['non_affine_end'])}",
        lambda r: f"{r['growth_quarter_to_end']:.2f}", lambda r: fmt(r["drift_per_step"]),
        lambda r: f"{r['max_stress_ratio']:.2f}", lambda r: fmt(r["max_angular_momentum_drift"])])}

At C = 0.8 the drift is linear over four revolutions (end / ¼ = {cour[3]['growth_quarter_to_end']:.2f}; a
constant amount per step). With smaller steps the amount per step stays about the same at first,
so per revolution it grows as 1/C, and a growing mode sets in on top of it: end / ¼ =
{cour[2]['growth_quarter_to_end']:.2f} at C = 0.6, {cour[1]['growth_quarter_to_end']:.2f} at C = 0.5 (which ends four revolutions with the
stress at {cour[1]['max_stress_ratio']:.2f} σ_steady, above the specified bound of 2.5), and C = 0.4 is stopped by the
guard (particles crossing) after {cour[0]['revolutions_done']:.2f} revolutions. This is the lower Courant limit of
stability.md ("Small Courant numbers") again, in rotation.

## Neither the kernel width, the step-2 geometry nor the Jaumann rate causes it

{table(["run (rings 5, ¼ revolution)", "D²_min / Δx at ¼ revolution", "end / ¼ of the run (4 if linear)", "drift per step (Δx)"], var,
       [lambda r: "κ = 1.8, midpoint, Jaumann (the scene)" if r is base else r["label"].replace("kappa", "κ ="),
        lambda r: fmt(r["non_affine_end"]), lambda r: f"{r['growth_quarter_to_end']:.2f}",
        lambda r: fmt(r["drift_per_step"])])}

A wider kernel makes it larger and, at κ = 2.2, no longer linear (the growing mode of the
Courant table); the Jaumann rate and the step-2 geometry change it by less than a factor two.

## Moved by the velocity field (`time.advection = "field"`)

The same runs with the particles moved by the velocity field step 2's gradients differentiate
(scene.hpp; the drift is the integral of the difference between it and the particles' own
velocity, disk_rings.md):

{table(["rings", "D²_min / Δx at ¼ revolution, field", "the scene's (trapezoid)", "less by", "drift per step (Δx), field"], list(zip(fres, res)),
       [lambda p: str(p[0]["rings"]), lambda p: fmt(p[0]["non_affine_end"]), lambda p: fmt(p[1]["non_affine_end"]),
        lambda p: f"{p[1]['non_affine_end'] / p[0]['non_affine_end']:.1f} ×", lambda p: fmt(p[0]["drift_per_step"])])}

It is smaller at every resolution, but by less as Δx falls: under refinement, in metres, orders
{forders_m[0]:.2f} and {forders_m[1]:.2f} against the scene's {orders_m[0]:.2f} and {orders_m[1]:.2f}.
And it still grows linearly. Four revolutions at rings 5, C = 0.8, from one revolution (a
quarter of the run) to four: D²_min {fmt(fcour['non_affine_quarter'])} → {fmt(fcour['non_affine_end'])} Δx
(× {fcour['growth_quarter_to_end']:.2f}; the scene's {fmt(cour[3]['non_affine_quarter'])} →
{fmt(cour[3]['non_affine_end'])}), drift per step {fmt(fcour['drift_per_step'])} Δx against
{fmt(cour[3]['drift_per_step'])} ({cour[3]['drift_per_step'] / fcour['drift_per_step']:.1f} × less),
max σ/σ_steady {fcour['max_stress_ratio']:.2f}, max |ΔL/L0|
{fmt(fcour['max_angular_momentum_drift'])} (the scene's {fmt(cour[3]['max_angular_momentum_drift'])}){"" if fcour["completed"] else " (stopped by the guard)"}.

What is left depends on the step: a quarter revolution at rings 5 with smaller steps gives
D²_min / Δx

{table(["C", "field", "trapezoid (the scene)", "less by"], [(0.8, fres[0], base)] + [(c, by[("field", f"quarter C {c}")], by[("trapezoid", f"quarter C {c}")]) for c in (0.4, 0.2)],
       [lambda p: str(p[0]), lambda p: fmt(p[1]["non_affine_end"]), lambda p: fmt(p[2]["non_affine_end"]),
        lambda p: f"{p[2]['non_affine_end'] / p[1]['non_affine_end']:.1f} ×"])}

so with either advection the smaller the step, the larger the drift (from C = 0.8 to 0.4 about
in proportion to the number of steps, faster below): the lower Courant limit of the Courant
table above (and of stability.md), which the field advection reduces but does not remove.

## What this means

At the scene's C = 0.8 the disorder is a steady drift: the same amount every step, in proportion
to (ΩR/c)², that shrinks under refinement (order {orders_m[0]:.1f}–{orders_m[1]:.1f} in metres). It does
not accelerate there over four revolutions, but it is growth, so the criterion "no growth of
particle disorder" is not met by the scene as it is. The position relaxation meets it
(`SpinningDisk.OneRevolutionFullSpecificationWithPositionRelaxation`; disk_rings.md). With
smaller time steps (rings 5: C ≤ 0.5) the rotating disk is not stable over long runs.

Ring by ring ([disk_rings.md](disk_rings.md), `./tsph study disk-rings`): the drift is the rim
moving out and the ring inside it moving in, without the stress responding; the separation is
made per unit time (converged in Δt) and in the steady rotating state, not by the sudden start.
"""
    with open(os.path.join(a.out, "disk_drift.md"), "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    main()
