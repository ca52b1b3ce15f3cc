#!/usr/bin/env python3
"""Where the spinning disk's disorder lives: `./tsph study disk-rings [--out DIR]` (env TSPH_BUILD;
about 2 min on 2 cores).

disk_drift.py measures the disorder as one number (the non-affine D²_min). This study looks at
the particles ring by ring. It runs cases/stability/spinning_disk.toml at rings = 5 (Δx = 0.2 m)
with the engine ($TSPH_BUILD/engine/tsph-engine) and snapshots, and from each snapshot computes,
per ring of the initial layout:

- the radial drift: the mean over the ring of r − r0 (r about the particles' centroid, so the
  whole body's translation does not count), less the best uniform expansion e·r0 fitted over all
  particles (an affine map, which does not count either) — in µm;
- the mean σ_rr and σ_θθ (about the centroid) — in kPa, against the steady centrifugal solution
  of a plane-stress disk, σ_rr = (3+ν)/8 ρΩ²(R² − r²), σ_θθ = ρΩ²((3+ν)R² − (1+3ν)r²)/8.

Runs: one revolution at the scene's C = 0.8 (a snapshot every eighth of a revolution), the same
with time.advection = "field" (the particles moved by the virtual particles' velocity field), and
an eighth of a revolution at C = 0.8, 0.4 and 0.2 (is the drift made per step, or per unit time?).

What still grows with time.advection = "field" (two revolutions, a snapshot every quarter; and one
revolution's time at Ω = 5 and 20 rad/s and at C = 0.4), per group of particles (each ring, the
rim, the rings inside ring RINGS − 1), from each particle's neighbourhood (the particles within
1.5 Δx of it in the initial layout, itself included; this study's, close to but not the engine's
`baseline::non_affine_disorder`, which takes the first ring of cell neighbours):

- the non-affine displacement: the rms residual of the best affine map of the neighbourhood from
  its initial to its current positions, rms over the group, in units of Δx (a D²_min);
- the non-affine velocity: the same residual of the velocities over the current positions, µm/s;
- the within-ring spread: the standard deviation over a ring of the radial drift (as above) and
  of the azimuthal one (the angle about the centroid, less the best rigid rotation, times r0), µm;
- the strain from the positions against the strain from the stress: the symmetric U − I of the
  polar decomposition F = RU of the neighbourhood's best affine map, against the plane-stress
  compliance applied to Rᵀ σ R (the particle's stress turned back by the same R), both on the
  initial ring's radial and hoop axes, ring means, in 1e-6.

The same two revolutions with time.position_relaxation = ALPHA as well (the engine's sweep that
removes that fraction of the particles' non-affine displacement after each step), with the same
measures, against the field advection alone.

Writes DIR (default docs/results/stability/): disk_rings.csv (one row per run, snapshot and ring) and
disk_rings.md (its tables, all computed here).
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
ENGINE = os.path.join(BUILD, "engine", "tsph-engine")
SCENE = os.path.join(ROOT, "cases", "stability", "spinning_disk.toml")
RINGS, OMEGA, R, RHO, NU, E = 5, 10.0, 1.0, 8000.0, 0.3, 210e9  # as in the scene
REV = 2 * math.pi / OMEGA
ALPHA = 0.01  # time.position_relaxation of section 6


def read_vtp(path):
    """Positions (x, y) and the stress components of one snapshot (paper.read_vtp)."""
    from paper import read_vtp as read_all
    d = read_all(path)
    field = {n: d[n].astype(float) for n in ("stress_xx", "stress_yy", "stress_xy")}
    field["velocity"] = d["velocity"][:, :2].astype(float)
    return d["points"][:, :2].astype(float), field


def steady_sets():
    """--set overrides for the steady centrifugal stress of the scene's disk as the initial
    stress (Cartesian components of σ_rr, σ_θθ: quadratic in x, y)."""
    w = RHO * OMEGA ** 2 / 8
    a, b = (3 + NU) * w, (1 + 3 * NU) * w
    return ["--set", f"initial.stress_xx={{ quadratic = [{a * R * R!r}, 0.0, 0.0, {-a!r}, 0.0, {-b!r}] }}",
            "--set", f"initial.stress_yy={{ quadratic = [{a * R * R!r}, 0.0, 0.0, {-b!r}, 0.0, {-a!r}] }}",
            "--set", f"initial.stress_xy={{ quadratic = [0.0, 0.0, 0.0, 0.0, {-2 * (1 - NU) * w!r}, 0.0] }}"]


def run(out, courant, revolutions, snapshots, sets=()):
    """The scene at rings 5 with `snapshots` snapshots over `revolutions`; returns the step."""
    probe = subprocess.run([ENGINE, "run", "--overwrite", SCENE, "--out", out + "_probe", "--set",
                            f"particles.rings={RINGS}", "--set", f"time.courant={courant}",
                            "--set", "time.end_s=1e-9", "--set", "output.progress=false"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if probe.returncode != 0:
        sys.exit(f"disk_rings study: the engine failed:\n{probe.stdout}")
    with open(os.path.join(out + "_probe", "summary.json")) as f:
        dt = json.load(f)["dt_s"]
    steps = int(round(revolutions * REV / dt))
    every = max(1, steps // snapshots)
    cmd = [ENGINE, "run", "--overwrite", SCENE, "--out", out, "--set", f"particles.rings={RINGS}",
           "--set", f"time.courant={courant}", "--set", f"time.end_s={steps * dt!r}",
           "--set", f"output.snapshot_every={every}", "--set", "output.progress=false"] + list(sets)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       env=dict(os.environ, OMP_PROC_BIND="false"))
    if p.returncode != 0:
        sys.exit(f"disk_rings study: {' '.join(cmd)} exited with {p.returncode}:\n{p.stdout}")
    return dt


def snapshot_files(out):
    """The run's snapshot files, in step order."""
    return sorted(f for f in os.listdir(os.path.join(out, "snapshots"))
                  if f.startswith("real_") and f.endswith(".vtp"))


def radial_drift(r, r0):
    """The best uniform expansion e of the radii r against r0, and each particle's r − r0 − e r0."""
    e = np.sum((r - r0) * r0) / np.sum(r0 * r0)
    return e, r - r0 - e * r0


def rings_of(out):
    """Per snapshot (after the first): step and per ring (drift µm, σ_rr, σ_θθ kPa)."""
    snaps = snapshot_files(out)
    p0, _ = read_vtp(os.path.join(out, "snapshots", snaps[0]))
    q0 = p0 - p0.mean(0)
    r0 = np.hypot(q0[:, 0], q0[:, 1])
    ring = np.rint(r0 / (R / RINGS)).astype(int)
    rows = []
    for name in snaps[1:]:
        p, s = read_vtp(os.path.join(out, "snapshots", name))
        q = p - p.mean(0)
        r = np.hypot(q[:, 0], q[:, 1])
        e, drift = radial_drift(r, r0)
        c, sn = q[:, 0] / np.maximum(r, 1e-300), q[:, 1] / np.maximum(r, 1e-300)
        srr = s["stress_xx"] * c * c + s["stress_yy"] * sn * sn + 2 * s["stress_xy"] * c * sn
        stt = s["stress_xx"] * sn * sn + s["stress_yy"] * c * c - 2 * s["stress_xy"] * c * sn
        step = snapshot_step(name)
        per = {k: (1e6 * drift[ring == k].mean(), 1e-3 * srr[ring == k].mean(),
                   1e-3 * stt[ring == k].mean()) for k in range(1, RINGS + 1)}
        rows.append((step, e, per))
    return rows


def outer_band(out):
    """The last snapshot's radial velocity, with the rigid motion (mean velocity and best rotation
    about the centroid) and the best uniform expansion rate taken out, in µm/s: the ring means of
    rings RINGS − 1 and RINGS, and the mean over the cells between them of the vertex average
    (the virtual particles' values before step 1's half-step increment), with the cells of a
    Delaunay triangulation of the initial positions (matplotlib's, standing in for the engine's
    CGAL cells, which the snapshots do not hold)."""
    import matplotlib.tri as mtri
    snaps = snapshot_files(out)
    p0, _ = read_vtp(os.path.join(out, "snapshots", snaps[0]))
    r0 = np.hypot(*(p0 - p0.mean(0)).T)
    ring = np.rint(r0 / (R / RINGS)).astype(int)
    p, s = read_vtp(os.path.join(out, "snapshots", snaps[-1]))
    q = p - p.mean(0)
    r = np.hypot(*q.T)
    v = s["velocity"] - s["velocity"].mean(0)
    omega = np.sum(q[:, 0] * v[:, 1] - q[:, 1] * v[:, 0]) / np.sum(r * r)
    v = v - omega * np.c_[-q[:, 1], q[:, 0]]
    e = np.sum(np.sum(v * q, 1)) / np.sum(r * r)  # uniform expansion rate
    w = v - e * q
    band = [t for t in mtri.Triangulation(p0[:, 0], p0[:, 1]).triangles
            if set(ring[t]) == {RINGS - 1, RINGS}]
    cell = []
    for t in band:
        centre = q[t].mean(0)
        cell.append(np.dot(w[t].mean(0), centre / np.hypot(*centre)))
    radial = np.sum(w * q, 1) / np.maximum(r, 1e-300)
    return (1e6 * radial[ring == RINGS - 1].mean(), 1e6 * radial[ring == RINGS].mean(),
            1e6 * np.mean(cell), 1e6 * np.std(cell), len(band))


def neighbourhoods(p0, dx):
    """Each particle's neighbourhood in the initial layout: the particles within 1.5 dx of it,
    itself included."""
    return [np.flatnonzero(np.hypot(*(p0 - x).T) < 1.5 * dx) for x in p0]


def affine_fit(a, b):
    """The best affine map from the points a to the values b (least squares, both centred):
    the gradient F (b − b̄ ≈ F (a − ā)) and each point's residual."""
    a, b = a - a.mean(0), b - b.mean(0)
    f = np.linalg.lstsq(a, b, rcond=None)[0].T
    return f, b - a @ f.T


def snapshot_names(out):
    """The snapshots at the run's regular interval (not the last step's, when it is off it)."""
    snaps = snapshot_files(out)
    every = snapshot_step(snaps[1])
    return [n for n in snaps if snapshot_step(n) % every == 0]


def snapshot_step(name):
    return int(name.split("_")[1].split(".")[0])


def non_affine(out, snaps):
    """Per snapshot name: the per-particle rms non-affine residual of the displacement (m) and
    of the velocity (m/s) over the neighbourhoods, the radial and azimuthal drift (m), and
    the strain from the positions and from the stress on each particle's initial radial and
    hoop axes (eps_rr, eps_tt from the positions, then from the stress). Also each particle's
    ring."""
    p0, _ = read_vtp(os.path.join(out, "snapshots", snaps[0]))
    q0 = p0 - p0.mean(0)
    r0 = np.hypot(*q0.T)
    th0 = np.arctan2(q0[:, 1], q0[:, 0])
    axes = np.where(r0[:, None] > 1e-12, q0 / np.maximum(r0, 1e-300)[:, None], [1.0, 0.0])
    nb = neighbourhoods(p0, R / RINGS)
    res = {}
    for name in snaps:
        p, s = read_vtp(os.path.join(out, "snapshots", name))
        q = p - p.mean(0)
        r = np.hypot(*q.T)
        _, drift = radial_drift(r, r0)
        dth = np.angle(np.exp(1j * (np.arctan2(q[:, 1], q[:, 0]) - th0)))
        rot = np.sum(dth * r0 * r0) / np.sum(r0 * r0)
        dpos, dvel, eps = np.zeros(len(p)), np.zeros(len(p)), np.zeros((len(p), 4))
        for i, n in enumerate(nb):
            f, rp = affine_fit(p0[n], p[n])
            dpos[i] = math.sqrt(np.mean(np.sum(rp * rp, 1)))
            dvel[i] = math.sqrt(np.mean(np.sum(affine_fit(p[n], s["velocity"][n])[1] ** 2, 1)))
            u_, _, vt = np.linalg.svd(f)
            turn = u_ @ vt
            u = turn.T @ f
            from_pos = 0.5 * (u + u.T) - np.eye(2)
            sig = turn.T @ np.array([[s["stress_xx"][i], s["stress_xy"][i]],
                                     [s["stress_xy"][i], s["stress_yy"][i]]]) @ turn
            from_stress = ((1 + NU) * sig - NU * np.trace(sig) * np.eye(2)) / E
            radial_axis = axes[i]
            hoop_axis = np.array([-radial_axis[1], radial_axis[0]])
            eps[i] = [radial_axis @ from_pos @ radial_axis, hoop_axis @ from_pos @ hoop_axis,
                      radial_axis @ from_stress @ radial_axis, hoop_axis @ from_stress @ hoop_axis]
        res[name] = dict(disp=dpos, vel=dvel, radial=drift,
                         azimuthal=np.angle(np.exp(1j * (dth - rot))) * r0, eps=eps)
    return np.rint(r0 / (R / RINGS)).astype(int), res


def rms(x):
    return math.sqrt(np.mean(np.asarray(x) ** 2))


def ring_rows(name, courant, rows, dt):
    """The CSV rows of one run's snapshots (rings_of rows)."""
    return [dict(run=name, courant=courant, step=step, revolutions=f"{step * dt / REV:.4f}",
                 ring=k, uniform_expansion=f"{e:.6g}", radial_drift_um=f"{d:.6g}",
                 stress_rr_kPa=f"{srr:.6g}", stress_tt_kPa=f"{stt:.6g}")
            for step, e, per in rows for k, (d, srr, stt) in per.items()]


def steady(r):
    w = RHO * OMEGA ** 2
    return (1e-3 * (3 + NU) / 8 * w * (R * R - r * r),
            1e-3 * w * ((3 + NU) * R * R - (1 + 3 * NU) * r * r) / 8)


def growth_table(label, dt, snaps, ring, res, csv_rows):
    """The two-revolution runs' table per snapshot: D²_min (all, the rim, inside ring RINGS − 1),
    the rim's separation from ring RINGS − 1, the spreads, the non-affine velocity. Appends its
    CSV rows (run = label); returns the markdown table's lines and the separations."""
    rim, inner = ring == RINGS, ring < RINGS - 1
    dx = R / RINGS
    md = [f"| revolutions | D²_min, all | the rim | rings < {RINGS - 1} | ring {RINGS} − ring "
          f"{RINGS - 1}, ring means | radial spread in the rim | azimuthal spread in the rim | "
          f"radial spread in ring 1 | non-affine velocity, all | the rim |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    seps = []
    for name in snaps[1:]:
        m = res[name]
        step = snapshot_step(name)
        sep = 1e6 * (m["radial"][rim].mean() - m["radial"][ring == RINGS - 1].mean())
        seps.append(sep)
        spread = [1e6 * np.std(m["radial"][rim]), 1e6 * np.std(m["azimuthal"][rim]),
                  1e6 * np.std(m["radial"][ring == 1])]
        csv_rows.append(dict(
            run=label, courant=0.8, step=step,
            revolutions=f"{step * dt / REV:.4f}", disorder_all_dx=f"{rms(m['disp']) / dx:.6g}",
            disorder_rim_dx=f"{rms(m['disp'][rim]) / dx:.6g}",
            disorder_inner_dx=f"{rms(m['disp'][inner]) / dx:.6g}", separation_um=f"{sep:.6g}",
            rim_radial_spread_um=f"{spread[0]:.6g}", rim_azimuthal_spread_um=f"{spread[1]:.6g}",
            ring1_radial_spread_um=f"{spread[2]:.6g}",
            nonaffine_velocity_um_s=f"{1e6 * rms(m['vel']):.6g}",
            nonaffine_velocity_rim_um_s=f"{1e6 * rms(m['vel'][rim]):.6g}"))
        md.append(f"| {step * dt / REV:.2f} | {rms(m['disp']) / dx:.3e} | "
                  f"{rms(m['disp'][rim]) / dx:.3e} | {rms(m['disp'][inner]) / dx:.3e} | "
                  f"{sep:.2f} | {spread[0]:.2f} | {spread[1]:.2f} | {spread[2]:.2f} | "
                  f"{1e6 * rms(m['vel']):.1f} | {1e6 * rms(m['vel'][rim]):.1f} |")
    return md, seps


def strain_spread_table(label, dt, snaps, ring, res, csv_rows):
    """Every second snapshot's spread over the rings inside RINGS − 1 of the strain from the
    positions and from the stress. Appends CSV rows; returns the markdown table's lines."""
    inner = ring < RINGS - 1
    md = ["| revolutions | ε_rr, positions | ε_rr, stress | ε_θθ, positions | ε_θθ, stress |",
          "|---|---|---|---|---|"]
    for name in snaps[2::2]:
        sd = 1e6 * np.std(res[name]["eps"][inner], 0)
        step = snapshot_step(name)
        csv_rows.append(dict(run=f"{label}: strain spread inside ring {RINGS - 1}", courant=0.8,
                             step=step, revolutions=f"{step * dt / REV:.4f}",
                             eps_rr_positions=f"{sd[0]:.6g}", eps_rr_stress=f"{sd[2]:.6g}",
                             eps_tt_positions=f"{sd[1]:.6g}", eps_tt_stress=f"{sd[3]:.6g}"))
        md.append(f"| {step * dt / REV:.2f} | {sd[0]:.3f} | {sd[2]:.3f} | {sd[1]:.3f} | {sd[3]:.3f} |")
    return md


def ring_strain_table(label, snaps, ring, res, csv_rows):
    """The last snapshot's ring means of the strain from the positions and from the stress.
    Appends CSV rows; returns the markdown table's lines and the means inside ring RINGS − 1
    and over the outer band (rings RINGS − 1 and RINGS)."""
    last = res[snaps[-1]]
    md = ["| ring | ε_rr, positions | ε_rr, stress | ε_θθ, positions | ε_θθ, stress |",
          "|---|---|---|---|---|"]
    for k in range(0, RINGS + 1):
        a = 1e6 * last["eps"][ring == k].mean(0)
        csv_rows.append(dict(run=f"{label}: strain", courant=0.8,
                             step=snapshot_step(snaps[-1]), revolutions="2.0000",
                             ring=k, eps_rr_positions=f"{a[0]:.6g}", eps_rr_stress=f"{a[2]:.6g}",
                             eps_tt_positions=f"{a[1]:.6g}", eps_tt_stress=f"{a[3]:.6g}"))
        md.append(f"| {k} | {a[0]:.2f} | {a[2]:.2f} | {a[1]:.2f} | {a[3]:.2f} |")
    return (md, 1e6 * last["eps"][ring < RINGS - 1].mean(0),
            1e6 * last["eps"][ring >= RINGS - 1].mean(0))


def two_revolutions(tmp, name, sets):
    """Two revolutions at C = 0.8 with `sets`, a snapshot every quarter: dt, the snapshot
    names, each particle's ring and non_affine's measures."""
    out = os.path.join(tmp, name)
    dt = run(out, 0.8, 2.0, 8, sets)
    snaps = snapshot_names(out)
    ring, res = non_affine(out, snaps)
    return dt, snaps, ring, res


def field_growth(tmp, csv_rows):
    """Section 5: what still grows with time.advection = "field" (the module docstring's
    measures). Appends its rows to csv_rows; returns its markdown lines."""
    field = ["--set", 'time.advection="field"']
    label = "two revolutions, C = 0.8, time.advection = field"
    dt, snaps, ring, res = two_revolutions(tmp, "field2", field)
    dx = R / RINGS
    md = ["## What still grows with the field advection\n",
          "Two revolutions with `time.advection = \"field\"` (rings 5, C = 0.8), a snapshot "
          "every quarter revolution. D²_min here is this study's (the docstring: neighbours "
          "within 1.5 Δx, itself included), in Δx; the non-affine velocity in µm/s; the ring "
          "separation and the spreads in µm:\n"]
    table, seps = growth_table(label, dt, snaps, ring, res, csv_rows)
    md += table
    one, last = res[snaps[len(snaps) // 2]], res[snaps[-1]]
    half = res[snaps[len(snaps) // 4]]
    md.append("")
    md.append(f"The ring means settle: the separation of the rim from ring {RINGS - 1} grows by "
              f"{seps[1] - seps[0]:.2f} µm in the second quarter and by {seps[-1] - seps[-2]:.2f} "
              f"in the last. The spread within each ring and D²_min keep growing, about "
              f"linearly: D²_min adds {(rms(last['disp']) - rms(one['disp'])) / dx:.2e} Δx "
              f"over the second revolution, against "
              f"{2 * (rms(one['disp']) - rms(half['disp'])) / dx:.2e} over the second half of "
              f"the first, doubled. The rim carries most of it. The non-affine part of the "
              f"particles' own velocity does not grow: after the start's transient (the first "
              f"quarter: {1e6 * rms(res[snaps[1]]['vel']):.1f} µm/s) it holds at "
              f"{1e6 * rms(one['vel']):.1f} µm/s after one revolution and "
              f"{1e6 * rms(last['vel']):.1f} after two, a pattern fixed in the turning body. The "
              f"part of it that the velocity field carries moves the particles by the same "
              f"amount in every unit of time: the linear growth of disk_drift.md.\n")

    # The strain pattern in the positions, against the stress's, over time.
    md.append(f"The positions build up a strain pattern that the stress does not have: over the "
              f"rings inside ring {RINGS - 1}, the spread (standard deviation over the particles) "
              f"of the strain from the positions and from the stress, on the radial and hoop "
              f"axes, in 1e-6:\n")
    md += strain_spread_table(label, dt, snaps, ring, res, csv_rows)
    md.append("")
    md.append("The stress's pattern holds; the positions' grows about linearly. The particles move "
              "with the field's value at them, the stress integrates the field's gradient; the reading "
              "here is that the two differ on the field's rough part, so each step moves the particles "
              "relative to one another by a little that no strain rate records.\n")
    # The steady non-affine velocity against Ω and C, at the time of one revolution at Ω = 10.
    md.append("The steady non-affine velocity (µm/s, rms over all particles, at the time of one "
              "revolution at Ω = 10 rad/s) and D²_min's growth over the second half of that time "
              "(Δx):\n")
    md.append("| Ω (rad/s) | C | non-affine velocity | over the scene's | D²_min growth | over the scene's |")
    md.append("|---|---|---|---|---|---|")
    base = None
    for omega, courant in ((10.0, 0.8), (5.0, 0.8), (20.0, 0.8), (10.0, 0.4)):
        o = os.path.join(tmp, f"field_{omega}_{courant}")
        run(o, courant, 1.0, 4, field + [
            "--set", f"initial.velocity_x={{ linear = [0.0, 0.0, {-omega!r}] }}",
            "--set", f"initial.velocity_y={{ linear = [0.0, {omega!r}, 0.0] }}"])
        sn = snapshot_names(o)
        _, rw = non_affine(o, [sn[0], sn[2], sn[-1]])
        vel = 1e6 * rms(rw[sn[-1]]["vel"])
        growth = (rms(rw[sn[-1]]["disp"]) - rms(rw[sn[2]]["disp"])) / dx
        base = base or (vel, growth)
        csv_rows.append(dict(run=f"one revolution's time at Ω = 10, Ω = {omega:g}, C = {courant}, "
                                 "time.advection = field", courant=courant,
                             step=snapshot_step(sn[-1]), revolutions="1.0000",
                             nonaffine_velocity_um_s=f"{vel:.6g}",
                             disorder_growth_second_half_dx=f"{growth:.6g}"))
        md.append(f"| {omega:g} | {courant} | {vel:.1f} | {vel / base[0]:.2f} | {growth:.3e} | "
                  f"{growth / base[1]:.2f} |")
    md.append("")
    md.append("Both go about as Ω² and grow as the step falls (halving it gives about 3 ×). That "
              "fits a pattern forced by the centrifugal load and held by a damping that shrinks "
              "with Δt, as the Taylor scheme's own does; this study measures the scalings, not "
              "the damping. With smaller steps still the disk's modes grow: the lower Courant "
              "limit of disk_drift.md.\n")

    # Strain from the positions against strain from the stress, ring by ring, at the end.
    md.append("Where the particles and the stress disagree: ring means at the end of the two "
              "revolutions, strain in 1e-6 on the initial radial and hoop axes (ring 0 is the "
              "centre particle):\n")
    table, inside, band = ring_strain_table(label, snaps, ring, res, csv_rows)
    md += table
    md.append("")
    md.append(f"Inside ring {RINGS - 1} the two agree to a fraction of a microstrain on the mean "
              f"(ε_rr {inside[0]:.2f} against {inside[2]:.2f}, ε_θθ {inside[1]:.2f} against "
              f"{inside[3]:.2f}); over the outer band (rings {RINGS - 1} and {RINGS}) the "
              f"positions are stretched radially by {band[0]:.1f} against {band[2]:.2f} from the "
              f"stress, and by {band[1]:.2f} against {band[3]:.2f} around: the two sets "
              f"disagree at the free rim.\n")
    return md, (snaps, ring, res)


def relaxation_growth(tmp, csv_rows, field):
    """Section 6: the same two revolutions with time.position_relaxation = ALPHA as well, against
    the field advection alone (field: field_growth's snapshots, rings and measures). Appends its
    rows to csv_rows; returns its markdown lines."""
    sets = ["--set", 'time.advection="field"', "--set", f"time.position_relaxation={ALPHA}"]
    label = f"two revolutions, C = 0.8, time.advection = field, time.position_relaxation = {ALPHA}"
    dt, snaps, ring, res = two_revolutions(tmp, "relaxed2", sets)
    f_snaps, _, f_res = field
    dx = R / RINGS
    rim = ring == RINGS
    md = [f"## With the position relaxation (`time.position_relaxation = {ALPHA}`)\n",
          f"The same two revolutions, with `time.position_relaxation = {ALPHA}` as well "
          f"(engine/tsph/position_relaxation.hpp: after each step, one sweep that removes the "
          f"fraction {ALPHA} of the particles' non-affine displacement over their cells, leaving "
          f"affine motion alone). The same measures and units as above:\n"]
    table, seps = growth_table(label, dt, snaps, ring, res, csv_rows)
    md += table
    quarter, last = res[snaps[1]], res[snaps[-1]]
    f_quarter, f_last = f_res[f_snaps[1]], f_res[f_snaps[-1]]
    md.append("")
    md.append(f"D²_min no longer grows: {rms(quarter['disp']) / dx:.3e} Δx after a quarter "
              f"revolution and {rms(last['disp']) / dx:.3e} after two, against "
              f"{rms(f_quarter['disp']) / dx:.3e} and {rms(f_last['disp']) / dx:.3e} with the "
              f"field advection alone ({rms(f_last['disp']) / rms(last['disp']):.0f} × less at "
              f"the end). The rim's radial spread is {1e6 * np.std(quarter['radial'][rim]):.2f} "
              f"and {1e6 * np.std(last['radial'][rim]):.2f} µm (field alone: "
              f"{1e6 * np.std(f_quarter['radial'][rim]):.2f} and "
              f"{1e6 * np.std(f_last['radial'][rim]):.2f}). The non-affine velocity is the same "
              f"pattern as before ({1e6 * rms(last['vel']):.1f} against "
              f"{1e6 * rms(f_last['vel']):.1f} µm/s at the end): the sweep moves the particles, "
              f"not their velocities, and takes out each step what that velocity put in.\n")
    md.append(f"The spread of the strain over the rings inside ring {RINGS - 1}, from the "
              f"positions and from the stress, in 1e-6:\n")
    md += strain_spread_table(label, dt, snaps, ring, res, csv_rows)
    md.append("")
    md.append("Ring means of the strain at the end of the two revolutions, in 1e-6:\n")
    table, inside, band = ring_strain_table(label, snaps, ring, res, csv_rows)
    md += table
    md.append("")
    md.append(f"Inside ring {RINGS - 1}: ε_rr {inside[0]:.2f} from the positions against "
              f"{inside[2]:.2f} from the stress, ε_θθ {inside[1]:.2f} against {inside[3]:.2f}; "
              f"over the outer band: ε_rr {band[0]:.2f} against {band[2]:.2f}, ε_θθ "
              f"{band[1]:.2f} against {band[3]:.2f}.\n")
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "stability"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="tsph-disk-rings-")
    csv_rows, md = [], []

    # 1. One revolution at C = 0.8.
    dt = run(os.path.join(tmp, "rev"), 0.8, 1.0, 8)
    rev = rings_of(os.path.join(tmp, "rev"))
    rev = [row for row in rev if row[0] % max(1, rev[0][0]) == 0]  # the eighths, not the last step
    csv_rows += ring_rows("one revolution, C = 0.8", 0.8, rev, dt)
    md.append("## Ring by ring, over one revolution (rings 5, C = 0.8)\n")
    md.append("Radial drift of each ring (mean r − r0 about the centroid, less the best uniform "
              "expansion e·r0), µm:\n")
    md.append("| revolutions | uniform e | " + " | ".join(f"ring {k} (r0 = {k * R / RINGS:.1f} m)"
                                                      for k in range(1, RINGS + 1)) + " |")
    md.append("|---|---|" + "---|" * RINGS)
    for step, e, per in rev:
        md.append(f"| {step * dt / REV:.3f} | {e:.3g} | "
                  + " | ".join(f"{per[k][0]:.2f}" for k in range(1, RINGS + 1)) + " |")
    last_step, _, last = rev[-1]
    sep = last[RINGS][0] - last[RINGS - 1][0]
    half = [row for row in rev if abs(row[0] * dt / REV - 0.5) < 1e-3]
    sep_half = half[0][2][RINGS][0] - half[0][2][RINGS - 1][0] if half else float("nan")
    strain = 1e-6 * sep / (R / RINGS)
    max_rr = max(abs(last[k][1] - steady(k * R / RINGS)[0]) for k in range(1, RINGS + 1))
    max_tt_in = max(abs(last[k][2] - steady(k * R / RINGS)[1]) for k in range(1, RINGS))
    md.append("")
    md.append(f"The rim (ring {RINGS}) moves out and ring {RINGS - 1} moves in, steadily: the two "
              f"separate by {sep_half:.1f} µm in half a revolution and {sep:.1f} µm in one "
              f"({sep / sep_half:.2f} × as much: linear in time). As a strain across the "
              f"{R / RINGS:.1f} m between them that is {strain:.2e}, which would take "
              f"E·ε = {E * strain / 1e6:.0f} MPa of radial stress. The stresses stay at the "
              f"centrifugal level instead (below: hundreds of kPa; σ_rr within "
              f"{max_rr:.0f} kPa of the steady solution, σ_θθ within {max_tt_in:.0f} kPa inside "
              f"the rim, the rim's hoop stress {last[RINGS][2] / steady(R)[1]:.2f} × the "
              f"steady one). The particles drift apart without the stress seeing it. The "
              f"uniform expansion, which D²_min does not count (it is affine), is of the same "
              f"kind: e = {rev[-1][1]:.2e} after one revolution, which would take "
              f"E·e = {E * rev[-1][1] / 1e6:.1f} MPa, against a steady centrifugal strain of "
              f"about {(steady(0)[1] - NU * steady(0)[0]) * 1e3 / E:.1e} at the centre.\n")
    md.append("Mean σ_rr / σ_θθ per ring (kPa) at the end, against the steady centrifugal "
              "solution (plane stress):\n")
    md.append("| ring | r0 (m) | σ_rr | steady σ_rr | σ_θθ | steady σ_θθ |")
    md.append("|---|---|---|---|---|---|")
    for k in range(1, RINGS + 1):
        rr, tt = steady(k * R / RINGS)
        md.append(f"| {k} | {k * R / RINGS:.1f} | {last[k][1]:.1f} | {rr:.1f} | {last[k][2]:.1f} "
                  f"| {tt:.1f} |")
    md.append("")

    # 2. From the steady centrifugal stress instead of σ = 0.
    run(os.path.join(tmp, "steady"), 0.8, 0.25, 2, steady_sets())
    st = rings_of(os.path.join(tmp, "steady"))
    quarter = [row for row in rev if abs(row[0] * dt / REV - 0.25) < 1e-3][0]
    st_q = [row for row in st if row[0] == quarter[0]][0]
    csv_rows += ring_rows("quarter revolution from the steady stress, C = 0.8", 0.8, st, dt)

    def off_steady(per):
        return max(abs(per[k][1] - steady(k * R / RINGS)[0]) for k in range(1, RINGS + 1))

    md.append("## Not the sudden start\n")
    md.append("The scene starts impulsively (σ = 0 with v = Ω × x), which sets the disk breathing. "
              "Started instead from the steady centrifugal stress (`initial.stress_xx/yy/xy` as "
              "`quadratic` functions: the closed form in the docstring of bench/studies/disk_rings.py), a quarter revolution:\n")
    md.append("| start | uniform e | " + " | ".join(f"ring {k}" for k in range(1, RINGS + 1))
              + f" | ring {RINGS} − ring {RINGS - 1} | largest ring-mean σ_rr off the steady one (kPa) |")
    md.append("|---|---|" + "---|" * (RINGS + 2))
    for name, (step, e, per) in (("σ = 0 (the scene)", quarter), ("steady centrifugal stress", st_q)):
        md.append(f"| {name} | {e:.3g} | " + " | ".join(f"{per[k][0]:.2f}" for k in range(1, RINGS + 1))
                  + f" | {per[RINGS][0] - per[RINGS - 1][0]:.2f} | {off_steady(per):.1f} |")
    ratio = (st_q[2][RINGS][0] - st_q[2][RINGS - 1][0]) / (quarter[2][RINGS][0] - quarter[2][RINGS - 1][0])
    md.append("")
    md.append(f"The steady start removes most of the breathing (σ_rr off the steady solution by "
              f"{off_steady(st_q[2]):.1f} kPa instead of {off_steady(quarter[2]):.1f}) but not the "
              f"drift ({ratio:.2f} × the separation of the sudden start): the drift is made in the "
              f"steady rotating state, not by the start; so is the uniform expansion "
              f"({st_q[1]:.3g} against {quarter[1]:.3g}).\n")

    # The outer band of cells.
    w4, w5, wc, wsd, ncell = outer_band(os.path.join(tmp, "steady"))
    md.append("## The outer band of cells does not see it\n")
    md.append(f"At the end of the steady-start run, the radial velocity left after the rigid "
              f"motion and the uniform expansion rate (µm/s): ring {RINGS - 1} {w4:.1f}, the rim "
              f"{w5:.1f}; over the {ncell} cells between them, their vertex average (what the "
              f"virtual particles there carry into the gradients) is {wc:.1f} on the mean, with "
              f"a cell-to-cell spread of {wsd:.1f}. The rim and the ring inside it move apart in "
              f"nearly the proportion in which the band's vertex averages cancel, so the virtual "
              f"particles, and through them the stress, see little of it. That makes it a "
              f"near-zero-energy mode of the real → virtual vertex average at the boundary, of the "
              f"family of the crack-tip mode (tip_mode.md): the suspected mechanism, measured "
              f"here only through these averages. The section \"Moved by the velocity field\" "
              f"below settles it otherwise.\n")

    # A velocity filter over the whole disk, through the same cell averages.
    run(os.path.join(tmp, "filtered"), 0.8, 0.25, 2,
        ["--set", "tip_filter.tip_m=[0.0, 0.0]", "--set", "tip_filter.radius_spacings=100"])
    fq = [row for row in rings_of(os.path.join(tmp, "filtered")) if row[0] == quarter[0]][0]
    csv_rows += ring_rows("quarter revolution with the velocity filter over the disk", 0.8, [fq], dt)
    sep_f = fq[2][RINGS][0] - fq[2][RINGS - 1][0]
    sep_q = quarter[2][RINGS][0] - quarter[2][RINGS - 1][0]
    md.append(f"But the averages do see part of it: the tip filter's velocity low-pass over the "
              f"whole disk (`--set 'tip_filter.tip_m=[0.0, 0.0]' --set "
              f"tip_filter.radius_spacings=100`, strength 1, every step: each velocity replaced by "
              f"its linear-exact reconstruction from the cell averages) leaves {sep_f:.2f} µm of "
              f"the sudden start's {sep_q:.2f} µm at a quarter revolution. Either the mode is "
              f"rebuilt within each step (step 2 moves the particles before the filter acts), or "
              f"the averages reconstruct it; which, is not settled here.\n")

    # The particles moved by the velocity field step 2 differentiates (time.advection).
    run(os.path.join(tmp, "field"), 0.8, 1.0, 8, ["--set", 'time.advection="field"'])
    fr = rings_of(os.path.join(tmp, "field"))
    fr = [row for row in fr if row[0] % max(1, fr[0][0]) == 0]
    csv_rows += ring_rows('one revolution, C = 0.8, time.advection = "field"', 0.8, fr, dt)
    md.append("## Moved by the velocity field\n")
    md.append("The stress integrates the strain rate of the virtual particles' velocity field; the "
              "scene's particles move with their own ½(vⁿ + vⁿ⁺¹) (docs/method.md §6, `time.advection "
              "= \"trapezoid\"`). `--set 'time.advection=\"field\"'` moves each particle "
              "with the value of that field at it instead (step 2's f_I, scene.hpp): nothing "
              "else changes. One revolution, the same table as the first (µm):\n")
    md.append("| revolutions | uniform e | " + " | ".join(f"ring {k}" for k in range(1, RINGS + 1))
              + f" | ring {RINGS} − ring {RINGS - 1} | the scene's |")
    md.append("|---|---|" + "---|" * (RINGS + 2))
    for (step, e, per), (_, _, per0) in zip(fr, rev):
        md.append(f"| {step * dt / REV:.3f} | {e:.3g} | "
                  + " | ".join(f"{per[k][0]:.2f}" for k in range(1, RINGS + 1))
                  + f" | {per[RINGS][0] - per[RINGS - 1][0]:.2f} | "
                  f"{per0[RINGS][0] - per0[RINGS - 1][0]:.2f} |")
    fsep = fr[-1][2][RINGS][0] - fr[-1][2][RINGS - 1][0]
    fsep_half = [row for row in fr if abs(row[0] * dt / REV - 0.5) < 1e-3][0]
    fsep_half = fsep_half[2][RINGS][0] - fsep_half[2][RINGS - 1][0]
    md.append("")
    md.append(f"After one revolution the rim and ring {RINGS - 1} are {fsep:.2f} µm apart instead "
              f"of {sep:.1f} ({sep / fsep:.0f} × less) and the uniform expansion is "
              f"{fr[-1][1]:.3g} instead of {rev[-1][1]:.3g}; the separation's second half-"
              f"revolution adds {fsep - fsep_half:.2f} µm to the first's {fsep_half:.2f}. So the "
              f"drift is the particles moving with a part of their own velocity that the virtual "
              f"particles do not carry (the velocity field sees, and the stress resists, only "
              f"what the cells' vertex averages pass on): a kinematic mismatch of the two sets, "
              f"not a missing stiffness. What is left still grows, more slowly "
              f"(tests/test_disk.cpp, SpinningDisk.OneRevolutionConservesAndStaysBounded: the "
              f"non-affine disorder at rings 10).\n")

    # 3. An eighth of a revolution at three Courant numbers.
    md.append("## Made per unit time, not per step\n")
    md.append("An eighth of a revolution (rings 5) at three time steps: the separation of the rim "
              "from the ring inside it (µm), and that of each ring:\n")
    md.append("| C | steps | uniform e | " + " | ".join(f"ring {k}" for k in range(1, RINGS + 1))
              + f" | ring {RINGS} − ring {RINGS - 1} |")
    md.append("|---|---|---|" + "---|" * (RINGS + 1))
    seps, es = [], []
    for c in (0.8, 0.4, 0.2):
        out = os.path.join(tmp, f"c{c}")
        dtc = run(out, c, 0.125, 1)
        rows = rings_of(out)
        step, e, per = rows[-1]
        s = per[RINGS][0] - per[RINGS - 1][0]
        seps.append(s)
        csv_rows += ring_rows(f"eighth revolution, C = {c}", c, rows[-1:], dtc)
        es.append(e)
        md.append(f"| {c} | {step} | {e:.3g} | "
                  + " | ".join(f"{per[k][0]:.2f}" for k in range(1, RINGS + 1))
                  + f" | {s:.2f} |")
    md.append("")
    md.append(f"Four times the steps give {seps[2] / seps[0]:.2f} × the separation of the rim "
              f"from ring {RINGS - 1} (C = 0.4 → 0.2: {seps[2] / seps[1]:.3f} ×): it is made per "
              f"unit time and has converged in Δt, so it belongs to the space-discrete scheme, not "
              f"to the time step. The uniform expansion does depend on the step "
              f"({es[0]:.3g} → {es[1]:.3g} → {es[2]:.3g}): part of it is the time "
              f"discretisation's.\n")

    # 4. The angular velocity, at a fixed time (an eighth of the scene's revolution).
    md.append("## In proportion to Ω²\n")
    md.append(f"The same time, {0.125 * REV:.4f} s, at three angular velocities (C = 0.8): the "
              f"separation of the rim from ring {RINGS - 1} (µm):\n")
    md.append("| Ω (rad/s) | uniform e | ring 5 − ring 4 | over Ω = 10 |")
    md.append("|---|---|---|---|")
    by_omega = {}
    for omega in (5.0, 10.0, 20.0):
        out = os.path.join(tmp, f"w{omega}")
        run(out, 0.8, 0.125, 1, ["--set", f"initial.velocity_x={{ linear = [0.0, 0.0, {-omega!r}] }}",
                                 "--set", f"initial.velocity_y={{ linear = [0.0, {omega!r}, 0.0] }}"])
        step, e, per = rings_of(out)[-1]
        by_omega[omega] = (e, per[RINGS][0] - per[RINGS - 1][0])
        csv_rows += ring_rows(f"eighth revolution at Ω = 10, Ω = {omega}", 0.8,
                              [(step, e, per)], dt)
    for omega, (e, sep) in by_omega.items():
        md.append(f"| {omega:g} | {e:.3g} | {sep:.2f} | {sep / by_omega[10.0][1]:.3f} |")
    md.append("")
    md.append(f"Ω halved and doubled: × {by_omega[5.0][1] / by_omega[10.0][1]:.3f} and "
              f"× {by_omega[20.0][1] / by_omega[10.0][1]:.3f} (0.25 and 4 would be ∝ Ω²): the drift "
              f"speed is in proportion to the centrifugal load. disk_drift.md's E × 4 run (in "
              f"D²_min) is consistent with a speed that goes as the "
              f"centrifugal strain ρΩ²R²/E times the wave speed c: a spatial discretisation "
              f"effect of the loaded, rotating body.\n")

    # 5. What still grows with the field advection.
    field_md, field = field_growth(tmp, csv_rows)
    md += field_md

    # 6. The same with the position relaxation.
    md += relaxation_growth(tmp, csv_rows, field)

    with open(os.path.join(args.out, "disk_rings.csv"), "w", newline="") as f:
        names = list(dict.fromkeys(k for row in csv_rows for k in row))  # every run's columns
        w = csv.DictWriter(f, fieldnames=names, restval="")
        w.writeheader()
        w.writerows(csv_rows)
    with open(os.path.join(args.out, "disk_rings.md"), "w") as f:
        f.write("# The spinning disk's disorder, ring by ring\n\n"
                "`./tsph study disk-rings` (bench/studies/disk_rings.py): "
                "cases/stability/spinning_disk.toml at rings 5 (Δx = 0.2 m), the engine's own "
                "snapshots; see the script's docstring for the measures. disk_drift.md has the "
                "disorder as one number (D²_min) under refinement, Mach and Courant number.\n\n"
                + "\n".join(md))
    print("\n".join(md))
    print("wrote", os.path.join(args.out, "disk_rings.csv"), os.path.join(args.out, "disk_rings.md"))


if __name__ == "__main__":
    main()
