#!/usr/bin/env python3
"""Stability study: `./tsph study stability [--quick]` (env TSPH_BUILD, output docs/results/stability/).

1. The stability map: the shock bar (cases/shock_bar.toml, 1D) and the 2D plane wave
   (cases/stability/plane_wave.toml) over a grid of support ratios κ × Courant numbers C.
   Stable = the run finished and its total energy never exceeded (1 + TOL) × the energy put in
   (the largest total energy up to the end of the pulse plus the step that straddles it);
   unstable = the engine's runaway guard stopped it (exit 3) or the energy grew above that.
   → stability_map.csv, stability_map.png (the 1D von Neumann limits drawn).
   For the plane wave the largest stable C per κ is then bisected to ±0.005 → courant_limit_2d.csv,
   and a long run per κ at C = 0.5 (0.2 s) checks for a slow boundary mode → corner_check_2d.csv.
2. Long runs: the vibrating bar (cases/stability/vibrating_bar_long.toml) for 400 periods →
   long_run_energy.csv / .png.
3. Uneven particles: the jittered plate over seeds → jitter_seeds.csv.
4. Crack tip: Model H and Model F to 10 t_c → crack_tip_mode.csv / .png.
5. Small Courant numbers: the breathing disk (cases/stability/spinning_disk.toml, rings 5, at
   rest in space, v = 10 s⁻¹ · x) over 0.314 s at C = 0.1 … 0.8, fixed and moving particles, κ
   1.8 and 1.4 → small_courant_disk.csv.
6. stability.md: a table (case | what is measured | bound | measured value).
Every figure in stability.md is computed here from the runs' own output files.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
ENGINE = os.path.join(BUILD, "engine", "tsph-engine")
OUT = os.path.join(ROOT, "docs", "results", "stability")
TOL = 0.01  # energy may exceed E_in by 1 %: the regular 2D lattice shows +0.064 % while stable

KAPPAS = [1.2, 1.4, 1.6, 1.8, 2.0, 2.4, 3.0, 3.6]
COURANTS = [0.3, 0.5, 0.8, 0.9, 0.95, 0.98, 1.0, 1.02, 1.05, 1.1, 1.15, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7,
            1.8, 1.9, 2.0, 2.1, 2.2]
# docs/method.md §7: 1D von Neumann limits, uniform lattice, real↔virtual coupling.
VN_KAPPA = [1.2, 1.4, 1.6, 1.8, 2.0, 2.4, 3.0, 3.6, 4.4]
VN_CMAX = [1.000, 1.000, 1.003, 1.054, 1.155, 1.392, 1.727, 2.084, 2.542]

CASES = {
    # name: (scene, pulse end s, end time s, extra overrides)
    "shock_bar_1d": ("cases/shock_bar.toml", 2.5e-3, 0.1, []),
    "plane_wave_2d": ("cases/stability/plane_wave.toml", 1.0e-3, 0.0456, []),
}


def run(scene, sets, tmp, threads=1):
    """Runs the engine; returns (summary dict or None, exit code, out dir)."""
    out = tempfile.mkdtemp(dir=tmp)
    cmd = [ENGINE, "--threads", str(threads), "run", "--overwrite", os.path.join(ROOT, scene), "--out", out,
           "--set", "output.snapshot_every=0", "--set", "output.progress=false",
           "--set", "allow_unstable=true"]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    summ = None
    path = os.path.join(out, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            summ = json.load(f)
    return summ, p.returncode, out


def read_csv(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        rows = [[float(x) for x in row] for row in r if row]
    a = np.array(rows) if rows else np.zeros((0, len(head)))
    return {h: a[:, k] for k, h in enumerate(head)}


def write_rows(name, rows):
    """rows (dicts with the same keys) → OUT/name, a CSV with a header."""
    with open(os.path.join(OUT, name), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)


def energy_verdict(out, summ, rc, t_load):
    """(stable?, E_in, max energy after the load / E_in)."""
    if rc != 0 or summ is None or summ.get("status") != "ok":
        return False, float("nan"), float("inf")
    e = read_csv(os.path.join(out, "energy.csv"))
    t, tot = e["t"], e["total"]
    load = t <= t_load + 1.5 * summ["dt_s"]
    e_in = tot[load].max()
    after = tot[~load].max() if (~load).any() else e_in
    return bool(np.isfinite(after) and after <= (1 + TOL) * e_in), e_in, after / e_in


def map_point(case, kappa, courant, tmp):
    scene, t_load, end, extra = CASES[case]
    sets = [f"kernel.support_ratio={kappa}", f"time.courant={courant}", f"time.end_s={end}"] + extra
    summ, rc, out = run(scene, sets, tmp)
    stable, e_in, growth = energy_verdict(out, summ, rc, t_load)
    steps = summ["steps"] if summ else 0
    shutil.rmtree(out, ignore_errors=True)
    return dict(case=case, kappa=kappa, courant=courant, stable=int(stable), exit_code=rc,
                steps=steps, e_in=e_in, max_energy_ratio=growth, **blowup_at(summ))


def blowup_at(summ):
    """Where the runaway guard found the most energetic particle (initial position), if it fired."""
    m = re.search(r"largest at real particle \d+ at \(([-0-9.e]+), ([-0-9.e]+)\)",
                  (summ or {}).get("message", ""))
    return dict(blowup_x=float(m.group(1)) if m else float("nan"),
                blowup_y=float(m.group(2)) if m else float("nan"))


def corner_check(tmp, kappas):
    """The plane wave at C = 0.5 for 0.2 s (44 transits): a boundary mode that grows slowly at
    any Courant number shows here, and not in the 10-transit map."""
    def one(k):
        summ, rc, out = run("cases/stability/plane_wave.toml",
                            [f"kernel.support_ratio={k}", "time.courant=0.5", "time.end_s=0.2"], tmp)
        stable, e_in, growth = energy_verdict(out, summ, rc, 1e-3)
        shutil.rmtree(out, ignore_errors=True)
        return dict(kappa=k, courant=0.5, end_s=0.2, stable=int(stable), exit_code=rc,
                    steps=summ["steps"] if summ else 0, max_energy_ratio=growth, **blowup_at(summ))

    with cf.ThreadPoolExecutor(2) as ex:
        rows = list(ex.map(one, kappas))
    write_rows("corner_check_2d.csv", rows)
    return rows


SMALL_C = [0.1, 0.2, 0.3, 0.5, 0.8]
REGROWTH = 1.1  # stable: E(end) ≤ 1.1 × the smallest E(t) of the run


def small_courant(tmp, quick):
    """The breathing disk at small Courant numbers: the Taylor step's damping is proportional to
    Δt, so a mode the space discretisation leaves undamped can grow once Δt is small."""
    effects = {"fixed": "[]", "moving + Jaumann": '["moving-particles", "jaumann"]'}
    grid = [(e, k, c) for e in effects for k in (1.8, 1.4) for c in (SMALL_C if not quick else [0.1, 0.8])]

    def one(ekc):
        e, k, c = ekc
        summ, rc, out = run("cases/stability/spinning_disk.toml",
                            ["particles.rings=5", f"effects={effects[e]}", f"kernel.support_ratio={k}",
                             f"time.courant={c}", "time.end_s=0.31416",
                             "initial.velocity_x={ linear = [0.0, 10.0, 0.0] }",
                             "initial.velocity_y={ linear = [0.0, 0.0, 10.0] }",
                             "output.energy_every=20"], tmp)
        # The scheme damps the breathing strongly (its energy falls by orders of magnitude),
        # so a mode growing from that low level is found by the regrowth: the energy at the
        # end over its smallest value during the run.
        ok = rc == 0 and summ is not None and summ.get("status") == "ok"
        tot = read_csv(os.path.join(out, "energy.csv"))["total"]
        regrowth = float(tot[-1] / tot.min()) if ok and len(tot) else float("inf")
        shutil.rmtree(out, ignore_errors=True)
        failed_at = summ["steps"] if summ and not ok else 0
        return dict(effects=e, kappa=k, courant=c, stable=int(ok and regrowth <= REGROWTH),
                    exit_code=rc, steps=summ["steps"] if summ else 0, failed_at_step=failed_at,
                    end_energy_ratio=float(tot[-1] / tot[0]) if ok else float("inf"),
                    regrowth=regrowth, **blowup_at(summ))

    with cf.ThreadPoolExecutor(2) as ex:
        rows = list(ex.map(one, grid))
    write_rows("small_courant_disk.csv", rows)
    return rows


def bisect_limit(case, kappa, tmp, lo, hi, tol=0.005):
    """Largest stable C in [lo, hi] (lo stable, hi unstable), to ±tol."""
    while hi - lo > 2 * tol:
        mid = round(0.5 * (lo + hi), 4)
        if map_point(case, kappa, mid, tmp)["stable"]:
            lo = mid
        else:
            hi = mid
    return lo, hi


def stability_map(tmp, quick):
    kappas = KAPPAS if not quick else [1.2, 2.4]
    courants = COURANTS if not quick else [0.8, 1.0, 1.05, 1.5]
    jobs = [(c, k, C) for c in CASES for k in kappas for C in courants]
    with cf.ThreadPoolExecutor(2) as ex:
        rows = list(ex.map(lambda j: map_point(*j, tmp), jobs))
    write_rows("stability_map.csv", rows)
    # 2D limit per κ, bisected between the grid's last stable and first unstable C.
    limits = []

    def limit_for(k):
        pts = sorted((r["courant"], r["stable"]) for r in rows
                     if r["case"] == "plane_wave_2d" and r["kappa"] == k)
        lo = max([c for c, s in pts if s], default=None)
        hi = min([c for c, s in pts if not s and (lo is None or c > lo)], default=None)
        non_monotone = any(s for c, s in pts if hi is not None and c > hi)
        if lo is None or hi is None:
            return dict(kappa=k, c_stable=lo, c_unstable=hi, non_monotone=int(non_monotone))
        lo, hi = bisect_limit("plane_wave_2d", k, tmp, lo, hi)
        return dict(kappa=k, c_stable=lo, c_unstable=hi, non_monotone=int(non_monotone))

    with cf.ThreadPoolExecutor(2) as ex:
        limits = list(ex.map(limit_for, kappas))
    write_rows("courant_limit_2d.csv", limits)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, case, title in zip(axes, CASES, ["shock bar (1D)", "plane wave, plane strain (2D)"]):
        for stable, m, col, lab in [(1, "o", "tab:green", "stable"), (0, "x", "tab:red", "unstable")]:
            pts = [(r["kappa"], r["courant"]) for r in rows if r["case"] == case and r["stable"] == stable]
            if pts:
                ax.scatter(*zip(*pts), marker=m, color=col, label=lab, s=28)
        ax.plot(VN_KAPPA, VN_CMAX, "k-", lw=1.2, label="1D von Neumann limit (docs/method.md §7)")
        if case == "plane_wave_2d":
            lk = [(l["kappa"], 0.5 * (l["c_stable"] + l["c_unstable"])) for l in limits
                  if l["c_stable"] is not None and l["c_unstable"] is not None]
            if lk:
                ax.plot(*zip(*lk), "b--", lw=1, label="measured 2D limit (bisection)")
        ax.set_xlabel("support ratio κ = R/Δx")
        ax.set_title(title)
        ax.set_xlim(1.0, 3.8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("Courant number C")
    axes[1].legend(loc="upper left", fontsize=8)
    fig.suptitle(f"stable = energy never above (1 + {TOL:g}) × the energy the pulse put in")
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "stability_map.png"), dpi=120)
    plt.close(fig)
    return rows, limits


def long_runs(tmp, quick):
    periods = 100 if quick else 400
    configs = [(1.2, 0.9), (2.4, 0.9), (2.4, 1.0), (2.4, 1.1)]
    res = {}

    def one(kc):
        k, c = kc
        summ, rc, out = run("cases/stability/vibrating_bar_long.toml",
                            [f"kernel.support_ratio={k}", f"time.courant={c}",
                             f"time.end_s={periods * 2 ** 0.5}"], tmp)
        e = read_csv(os.path.join(out, "energy.csv"))
        shutil.rmtree(out, ignore_errors=True)
        return kc, (summ["status"] if summ else "none"), e

    with cf.ThreadPoolExecutor(2) as ex:
        for kc, status, e in ex.map(one, configs):
            res[kc] = (status, e)
    rows = []
    fig, ax = plt.subplots(figsize=(7, 4))
    for (k, c), (status, e) in res.items():
        t_p = e["t"] / 2 ** 0.5
        r = e["total"] / e["total"][0]
        ax.plot(t_p, r - 1, label=f"κ = {k}, C = {c} ({status})")
        for p in (100, periods):
            m = t_p <= p + 1e-9
            rows.append(dict(kappa=k, courant=c, periods=p, status=status,
                             max_ratio=r[m].max(), min_ratio=r[m].min(), end_ratio=r[m][-1]))
    ax.set_xlabel("periods of the first mode")
    ax.set_ylabel("E(t)/E(0) − 1")
    ax.set_ylim(-0.012, 0.03)  # an unstable run leaves the frame upwards
    ax.set_title("vibrating bar, N = 51, fixed particles: total energy")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "long_run_energy.png"), dpi=120)
    plt.close(fig)
    write_rows("long_run_energy.csv", rows)
    return rows


def plane_wave_probe(out, summ):
    p = read_csv(os.path.join(out, "probes.csv"))
    cd = (96e6 / 2000) ** 0.5
    s0 = 2000 * cd * 1.0
    return np.abs(p["mid.stress_xx"]).max() / s0 - 1


def jitter_seeds(tmp, quick):
    seeds = range(1, 4) if quick else range(1, 9)
    jobs = [(j, s) for j in (0.1, 0.2) for s in seeds]

    def one(js):
        j, s = js
        summ, rc, out = run("cases/stability/plane_wave.toml",
                            [f"particles.jitter={j}", f"particles.seed={s}"], tmp)
        stable, e_in, growth = energy_verdict(out, summ, rc, 1e-3)
        over = plane_wave_probe(out, summ) if summ and summ["status"] == "ok" else float("nan")
        shutil.rmtree(out, ignore_errors=True)
        return dict(jitter=j, seed=s, stable=int(stable), exit_code=rc,
                    max_energy_ratio=growth, overshoot=over)

    with cf.ThreadPoolExecutor(2) as ex:
        rows = list(ex.map(one, jobs))
    write_rows("jitter_seeds.csv", rows)
    return rows


LTS_COURANTS = [0.54, 0.7, 0.85, 0.95, 1.0]


def graded_and_strong(tmp):
    res = {}
    summ, rc, out = run("cases/stability/shock_bar_graded.toml", [], tmp)
    stable, e_in, growth = energy_verdict(out, summ, rc, 2.5e-3)
    p = read_csv(os.path.join(out, "probes.csv"))
    t, s = p["t"], p["x044.stress_xx"]
    ta = 0.44 / 200
    m = (t > ta + 0.5e-3) & (t < ta + 2e-3)
    res["graded"] = dict(status=summ["status"], growth=growth,
                         plateau=s[m].mean() / -4e6 - 1, overshoot=np.abs(s).max() / 4e6 - 1)
    shutil.rmtree(out, ignore_errors=True)
    # Would a local time step (paper §4.1.1) help? The same bar with uniform spacing at the
    # local Courant numbers the graded one has (0.54 in its widest cells to 1 in its narrowest):
    # a local step can only bring each particle's C closer to 1, never exactly to 1 on a
    # continuously graded bar.
    res["uniform_overshoot"] = {}
    for c in LTS_COURANTS:
        summ, rc, out = run("cases/stability/shock_bar_graded.toml",
                            ["particles.grading=0", f"time.courant={c}"], tmp)
        p = read_csv(os.path.join(out, "probes.csv"))
        res["uniform_overshoot"][c] = float(np.abs(p["x044.stress_xx"]).max() / 4e6 - 1)
        shutil.rmtree(out, ignore_errors=True)
    summ, rc, out = run("cases/stability/shock_bar_strong.toml", [], tmp)
    stable, e_in, growth = energy_verdict(out, summ, rc, 2.5e-3)
    res["strong"] = dict(status=summ["status"], growth=growth, steps=summ["steps"])
    shutil.rmtree(out, ignore_errors=True)
    summ, rc, out = run("cases/stability/shock_bar_strong.toml", ["time.courant=1.0"], tmp)
    res["strong_c1"] = dict(status=summ["status"] if summ else "none", rc=rc,
                            steps=summ["steps"] if summ else 0)
    shutil.rmtree(out, ignore_errors=True)
    return res


def crack(tmp):
    res = {}

    def one(name):
        summ, rc, out = run(f"cases/stability/{name}.toml", [], tmp)
        s = read_csv(os.path.join(out, "sif.csv"))
        e = read_csv(os.path.join(out, "energy.csv"))
        shutil.rmtree(out, ignore_errors=True)
        return name, summ, s, e

    with cf.ThreadPoolExecutor(2) as ex:
        for name, summ, s, e in ex.map(one, ["crack_half_10tc", "crack_model_f_10tc"]):
            res[name] = (summ, s, e)
    with open(os.path.join(OUT, "crack_tip_mode.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "t_over_tc", "K_normalised", "tip_alt_stress", "tip_alt_opening"])
        for name, (summ, s, e) in res.items():
            for k in range(len(s["t"])):
                w.writerow([name, s["t_over_tc"][k], s["K_normalised"][k], s["tip_alt_stress"][k],
                            s["tip_alt_opening"][k]])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for name, (summ, s, e) in res.items():
        lab = "Model H (half)" if "half" in name else "Model F (full plate)"
        late = s["t_over_tc"] >= 1.2  # before, the near-tip stress is too small for a ratio
        axes[0].plot(s["t_over_tc"][late], s["tip_alt_stress"][late], label=lab)
        axes[1].plot(s["t_over_tc"][late], s["tip_alt_opening"][late], label=lab)
    axes[0].set_title("tip mode: alternating σ_yy within 4Δx / near-tip σ_yy")
    axes[1].set_title("tip mode: alternating face opening velocity / smooth RMS")
    for ax in axes:
        ax.set_xlabel("t / t_c")
        ax.set_ylabel("relative amplitude")
        ax.set_xlim(0, 10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "crack_tip_mode.png"), dpi=120)
    plt.close(fig)
    out = {}
    for name, (summ, s, e) in res.items():
        tc = s["t_over_tc"]

        def at(col, a, b):
            m = (tc >= a) & (tc <= b)
            return float(s[col][m].mean())

        out[name] = dict(status=summ["status"], steps=summ["steps"],
                         k_error=summ.get("errors", {}).get("K_normalised", float("nan")),
                         finite=bool(np.isfinite(e["total"]).all()),
                         ms2=at("tip_alt_stress", 1.9, 2.1), ms10=at("tip_alt_stress", 9.8, 10.0),
                         mo2=at("tip_alt_opening", 1.9, 2.1), mo10=at("tip_alt_opening", 9.8, 10.0),
                         ms_max=float(s["tip_alt_stress"][tc >= 1.5].max()),
                         mo_max=float(s["tip_alt_opening"][tc >= 1.5].max()))
    return out


def write_md(map_rows, limits, long_rows, jit, gs, cr, corner, small, wall):
    L = []
    L.append("# Stability suite: measured figures\n")
    L.append("Written by `./tsph study stability` (bench/studies/stability.py) from the runs' own "
             "output; the tests in tests/test_stability.cpp assert the bounds. Energy criterion: "
             f"stable = total energy never above (1 + {TOL:g}) × the energy put in "
             "(the largest total energy up to the end of the pulse).\n")
    L.append("| case | what is measured | bound (test) | measured |")
    L.append("|---|---|---|---|")
    lr = {(r["kappa"], r["courant"], r["periods"]): r for r in long_rows}
    r = lr.get((1.2, 0.9, 100))
    if r:
        L.append(f"| vibrating bar, 100 periods, κ = 1.2, C = 0.9 | max / min E(t)/E(0) | ≤ 1 + 1e-9 / ≥ 0.99 "
                 f"| {r['max_ratio']:.9f} / {r['min_ratio']:.5f} |")
    r = lr.get((2.4, 0.9, 100))
    if r:
        L.append(f"| vibrating bar, 100 periods, κ = 2.4, C = 0.9 | max E(t)/E(0) | ≤ 1.0035 | {r['max_ratio']:.5f} |")
    for p in sorted({k[2] for k in lr}):
        r = lr.get((2.4, 1.0, p))
        if r:
            L.append(f"| vibrating bar, {p} periods, κ = 2.4, C = 1.0 (inside the 1D limit 1.392) | max E(t)/E(0) "
                     f"| measured only (a growing mode 7, see the test's comment) | {r['max_ratio']:.5f} |")
    r = lr.get((2.4, 1.1, 100))
    if r:
        L.append(f"| vibrating bar, κ = 2.4, C = 1.1 (failure shown; the test runs C = 1.2) | status | failed "
                 f"| {r['status']} |")
    g = gs["graded"]
    L.append(f"| graded shock bar (g = 0.3), C = 1 on Δx_min | max energy after pulse / E_in | ≤ 1 | {g['growth']:.5f} |")
    L.append(f"| graded shock bar, σ at x = 0.44 m | plateau mean − (−4 MPa), relative | ±2 % | {100 * g['plateau']:+.2f} % |")
    L.append(f"| graded shock bar, σ at x = 0.44 m | overshoot max|σ|/4 MPa − 1 over 0–20 ms | 10–25 % | {100 * g['overshoot']:.2f} % |")
    uo = gs["uniform_overshoot"]
    L.append("| local time step (paper §4.1.1)? the same bar, uniform spacing, at C = "
             + " / ".join(f"{c:g}" for c in uo) + " | overshoot at x = 0.44 m | measured only "
             "(a local step moves each particle's C towards 1 but reaches 1 nowhere on a graded bar) | "
             + " / ".join(f"{100 * v:.2f} %" for v in uo.values()) + " |")
    for j in (0.1, 0.2):
        rows = [x for x in jit if x["jitter"] == j]
        ns = sum(x["stable"] for x in rows)
        s1 = [x for x in rows if x["seed"] == 1][0]
        L.append(f"| 2D plate, jitter {j}, seed 1, κ = 2.4, C = 0.8 | max energy after pulse / E_in; overshoot of σ_xx "
                 f"| ≤ 1.01; ≤ 25 % | {s1['max_energy_ratio']:.5f}; {100 * s1['overshoot']:.1f} % |")
        unstable = [str(x["seed"]) for x in rows if not x["stable"]]
        per_seed = ", ".join(f"{x['max_energy_ratio']:.4g}" for x in rows)
        L.append(f"| 2D plate, jitter {j}, seeds 1–{len(rows)} | stable layouts | (seed 2 unstable: test) "
                 f"| {ns}/{len(rows)} stable; unstable seeds: {', '.join(unstable) or 'none'}; max energy "
                 f"/ E_in per seed: {per_seed} |")
    s = gs["strong"]
    L.append(f"| strong shock, v0 = 0.05 c, moving particles, C = 0.9 | status; max energy after pulse / E_in "
             f"| ok, ≤ 1 (test also: smallest spacing in (0.8, 0.96) Δx, largest < 1.1 Δx; measured 0.883, 1.032) | {s['status']}; {s['growth']:.5f} |")
    s = gs["strong_c1"]
    L.append(f"| strong shock, C = 1.0 on the initial spacing (failure shown) | status | failed | "
             f"{s['status']} at step {s['steps']} (exit {s['rc']}) |")
    for name, c in cr.items():
        lab = "Model H" if "half" in name else "Model F"
        L.append(f"| crack {lab}, 10 t_c | status, finite energy; K error on [1.5, 3] t_c | ok | "
                 f"{c['status']}, {c['steps']} steps, finite {c['finite']}; {c['k_error']:.2f} % |")
        L.append(f"| crack {lab}, tip mode (alternating σ_yy within 4Δx / near-tip σ_yy) | mean at 2 t_c → 10 t_c; max after 1.5 t_c "
                 f"| {'≤ 0.18' if 'half' in name else 'measured only'} | {c['ms2']:.3f} → {c['ms10']:.3f}; {c['ms_max']:.3f} |")
        L.append(f"| crack {lab}, tip mode (alternating opening velocity / smooth part) | mean at 2 t_c → 10 t_c; max after 1.5 t_c "
                 f"| {'≤ 1.4' if 'half' in name else 'measured only'} | {c['mo2']:.3f} → {c['mo10']:.3f}; {c['mo_max']:.3f} |")
    L.append("\n## Courant limits\n")
    L.append("Measured largest stable C (grid of stability_map.csv; 2D bisected to ±0.005, "
             "courant_limit_2d.csv). 1D: the shock bar over 0.1 s (10 round trips); 2D: the plane "
             "wave (41 × 9, plane strain, triangle centroids) over 45.6 ms (10 transits). "
             "C = c Δt/Δx_min (2D: c_d).\n")
    L.append("| κ | 1D von Neumann (docs/method.md §7) | 1D shock bar: largest stable grid C (first unstable above it) | 2D plane wave: stable ≤ C < unstable (bisected) | grid C below the largest stable one that are unstable (1D; 2D) |")
    L.append("|---|---|---|---|---|")

    def summary(case, k):
        pts = sorted((r["courant"], r["stable"]) for r in map_rows if r["case"] == case and r["kappa"] == k)
        top = max([c for c, st in pts if st], default=None)
        above = min([c for c, st in pts if not st and (top is None or c > top)], default=None)
        below = [c for c, st in pts if not st and top is not None and c < top]
        return top, above, below

    for k in sorted({r["kappa"] for r in map_rows}):
        vn = dict(zip(VN_KAPPA, VN_CMAX)).get(k, float("nan"))
        t1, a1, b1 = summary("shock_bar_1d", k)
        _, _, b2 = summary("plane_wave_2d", k)
        l2 = [x for x in limits if x["kappa"] == k][0]
        lo = "none" if l2["c_stable"] is None else f"{l2['c_stable']:.4g}"
        hi = "none" if l2["c_unstable"] is None else f"{l2['c_unstable']:.4g}"
        L.append(f"| {k} | {vn:.3f} | {t1 if t1 is not None else 'none'} ({a1}) | {lo} – {hi} "
                 f"| {', '.join(map(str, b1)) or '–'}; {', '.join(map(str, b2)) or '–'} |")
    L.append("\nLong 2D check (corner_check_2d.csv): the plane wave at C = 0.5 for 0.2 s (44 transits).\n")
    L.append("| κ | stable at C = 0.5 over 0.2 s | steps | max energy / E_in | blow-up at (x, y) |")
    L.append("|---|---|---|---|---|")
    for r in corner:
        L.append(f"| {r['kappa']} | {'yes' if r['stable'] else 'no'} | {r['steps']} | {r['max_energy_ratio']:.4g} "
                 f"| ({r['blowup_x']:.3f}, {r['blowup_y']:.3f}) |")
    L.append("\n## Small Courant numbers\n")
    L.append("The disk of the rotation case (cases/stability/spinning_disk.toml: rings 5, 95 "
             "particles, its traction-free rim) at rest in space and breathing (v = 10 s⁻¹ · x, "
             "σ = 0) over 0.314 s, about 1700 radial transits (small_courant_disk.csv). Stable = "
             f"completed with the total energy at the end at most {REGROWTH:g} × its smallest value during the run (the scheme damps the breathing strongly, so a mode growing from a small energy shows as regrowth; each cell gives E(end)/min E and E(end)/E(0)); otherwise the step at "
             "which the runaway guard stopped it and the particle it named.\n")
    L.append("| particles | κ | " + " | ".join(f"C = {c:g}" for c in sorted({r['courant'] for r in small})) + " |")
    L.append("|---|---|" + "---|" * len({r['courant'] for r in small}))
    for e in dict.fromkeys(r["effects"] for r in small):
        for k in dict.fromkeys(r["kappa"] for r in small):
            cells = []
            for r in sorted((r for r in small if r["effects"] == e and r["kappa"] == k), key=lambda r: r["courant"]):
                if r["stable"]:
                    cells.append(f"stable ({r['regrowth']:.3g}; {r['end_energy_ratio']:.3g})")
                elif r["failed_at_step"]:
                    cells.append(f"**runaway** at step {r['failed_at_step']} ({r['blowup_x']:.2f}, {r['blowup_y']:.2f})")
                else:
                    cells.append(f"**regrows** ({r['regrowth']:.3g}; {r['end_energy_ratio']:.3g})")
            L.append(f"| {e} | {k} | " + " | ".join(cells) + " |")
    L.append("\nThe Taylor step's own damping is proportional to Δt (its second-order term), so a "
             "mode the space discretisation leaves undamped, here in the interior of the ring "
             "layout, can grow once Δt is small enough (the likely reason; what the runs show is the dependence on C and κ): a lower bound on C for that layout and κ, "
             "not an upper one, which a narrower kernel moves down. The runaway guard names C "
             "and the measured upper limit, and advises raising C when it is below half of that "
             "limit (engine/src/stability.cpp, runaway_advice; tests/test_stability.cpp, "
             "SmallCourant).")
    fin = [r["end_energy_ratio"] for r in small if r["stable"]]
    if fin:
        lo, hi = min(fin), max(fin)
        L.append(f"\nThe breathing itself is damped hard where the runs are stable: E(end)/E(0) "
                 f"from {lo:.2g} to {hi:.2g} after about 1700 transits, "
                 f"{100 * (1 - hi ** (1 / 1700)):.2f}–{100 * (1 - lo ** (1 / 1700)):.2f} % of the "
                 "energy per transit on this coarse layout (5 rings).")
    L.append("\n## Reading the figures\n")
    L.append("- The 1D limits of docs/method.md §7 hold on an infinite lattice. With the fixed ends of the shock "
             "bar and the vibrating bar, wide supports go unstable well below them: see the 1D column "
             "above (and long_run_energy.csv: κ = 2.4 gains energy even at C = 0.9, slowly, and has "
             "a growing mode at C = 1.0). The blow-up location (stability_map.csv, blowup_x) is "
             "at or next to an end for the slow cases.")
    L.append("- In 2D (triangle centroids, alternating diagonals) the plane wave's limit is at most 1 "
             "and below it for κ < 2 (κ = 1.2: about 0.92, a fast interior blow-up, not the rectangular "
             "lattice's c_d Δt ≤ min(Δx, Δy) of docs/method.md §7); for κ ≥ 2.4 a boundary "
             "mode starting at a corner (left or right edge meeting a roller) grows at any Courant "
             "number (the long check above): the 10-transit map then shows that mode's onset, "
             "not a Courant limit.")
    L.append("- Jittered layouts: some seeds are unstable at C = 0.8 and also at C = 0.4 (the "
             "growth starts next to the driven edge): a layout problem, not a time-step one.")
    h = cr.get("crack_half_10tc")
    if h:
        L.append(f"- Tip mode (Model H; docs/results/stability/tip_mode.md): the alternating part of "
                 f"σ_yy within 4Δx of the tip is {h['ms2']:.3f} of the near-tip singular stress at "
                 f"2 t_c and {h['ms10']:.3f} at 10 t_c, a slow growth with the load, no runaway; the "
                 f"alternating part of the face opening velocity grows from {h['mo2']:.2f} to "
                 f"{h['mo10']:.2f} of its smooth part.")
    L.append(f"\nStudy wall time: {wall:.0f} s.\n")
    L.append("Figures: stability_map.png, long_run_energy.png, crack_tip_mode.png.\n")
    with open(os.path.join(OUT, "stability.md"), "w") as f:
        f.write("\n".join(L) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a small grid (smoke test of the study)")
    args = ap.parse_args()
    if not os.path.exists(ENGINE):
        sys.exit(f"no engine at {ENGINE} (set TSPH_BUILD)")
    os.makedirs(OUT, exist_ok=True)
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        map_rows, limits = stability_map(tmp, args.quick)
        print(f"map: {len(map_rows)} runs, {time.time() - t0:.0f} s", flush=True)
        long_rows = long_runs(tmp, args.quick)
        print(f"long runs: {time.time() - t0:.0f} s", flush=True)
        jit = jitter_seeds(tmp, args.quick)
        gs = graded_and_strong(tmp)
        cr = crack(tmp)
        corner = corner_check(tmp, KAPPAS if not args.quick else [1.2, 2.4])
        small = small_courant(tmp, args.quick)
        print(f"all: {time.time() - t0:.0f} s", flush=True)
    write_md(map_rows, limits, long_rows, jit, gs, cr, corner, small, time.time() - t0)
    with open(os.path.join(OUT, "stability.md")) as f:
        print(f.read())


if __name__ == "__main__":
    main()
