#!/usr/bin/env python3
"""Reproduces the paper's examples and checks them against the acceptance criteria.

    ./tsph study paper [--out DIR] [--runs DIR] [--full] [--jobs N]

Writes into DIR (default docs/results/paper/): table1.csv, table2.csv, table3.csv, shock_extras.csv,
dsif.csv, dsif_series.csv, fig2–fig6.png, fig8.png, fig9.png, fig11.png and paper.md. Scene copies
the `--set` flags cannot express (a new probe, a reversed load) go to DIR/scenes/; the engine's run
directories go to --runs (default out/paper-runs/, ignored by git). Every CSV row carries the engine
command that reproduces it. Prints PASS/FAIL lines at the end; exit status 1 if any check fails.
--full adds Model F at 0.05 and 0.025 m and the half model at 0.0125 m.
"""
import argparse
import concurrent.futures
import csv
import json
import math
import os
import shlex
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# ---------------------------------------------------------------------------------------------
# Exact solutions and norms (docs/method.md §9)
# ---------------------------------------------------------------------------------------------
SB = dict(L=1.0, c=200.0, v0=10.0, duration=2.5e-3, rho=2000.0)
SIGMA0_SB = SB["rho"] * SB["c"] * SB["v0"]  # 4 MPa
VB = dict(E=50.0, rho=25.0, L=1.0, v0=0.1)
VB["c"] = math.sqrt(VB["E"] / VB["rho"])
CRACK_NU = 0.3
CRACK_CD = math.sqrt(210e9 * (1 - CRACK_NU) / ((1 + CRACK_NU) * (1 - 2 * CRACK_NU) * 8000.0))
CRACK_TC = 2.0 / CRACK_CD


def shock_exact(x, t, v0=SB["v0"]):
    """σ, v of the shock bar at (x, t): incident pulse and its reflections, χ on [0, duration)."""
    L, c, dur = SB["L"], SB["c"], SB["duration"]
    T = 2 * L / c
    chi = lambda tau: 1.0 if 0.0 <= tau < dur else 0.0  # noqa: E731
    s = v = 0.0
    k = 0
    while k * T <= t:
        a, b = chi(t - k * T - x / c), chi(t - k * T - (2 * L - x) / c)
        s += a + b
        v += a - b
        k += 1
    return -SB["rho"] * c * v0 * s, v0 * v


def shock_jumps(x, t_end):
    """Times at which the exact shock-bar fields jump at x."""
    L, c, dur = SB["L"], SB["c"], SB["duration"]
    T = 2 * L / c
    out = []
    k = 0
    while k * T <= t_end:
        for t0 in (k * T + x / c, k * T + (2 * L - x) / c):
            out += [t0, t0 + dur]
        k += 1
    return out


def rel_l2(num, ex):
    num, ex = np.asarray(num, float), np.asarray(ex, float)
    den = np.sum(ex ** 2)
    return 100.0 * math.sqrt(np.sum((num - ex) ** 2) / den) if den > 0 else float("nan")


def freund_normalised(t_over_tc, nu=CRACK_NU):
    """K/(σ0√H) of Freund's solution (plane strain): 1.0195·√(t/t_c − 1)."""
    a = np.maximum(np.asarray(t_over_tc, float) - 1.0, 0.0)
    return 2.0 / (1 - nu) * math.sqrt((1 - 2 * nu) / math.pi) * np.sqrt(a)


def vib_exact(x, t, v0=VB["v0"]):
    L, c, E = VB["L"], VB["c"], VB["E"]
    u = v0 * L / (math.pi * c) * math.sin(math.pi * c * t / L) * np.sin(math.pi * np.asarray(x) / L)
    s = E * v0 / c * math.sin(math.pi * c * t / L) * np.cos(math.pi * np.asarray(x) / L)
    return u, s


# ---------------------------------------------------------------------------------------------
# Running the engine
# ---------------------------------------------------------------------------------------------
class Runner:
    def __init__(self, engine, runs_dir, jobs):
        self.engine, self.runs_dir, self.jobs = engine, runs_dir, jobs
        self.specs = {}

    def add(self, name, scene, sets=()):
        # The paper's settings, whatever our measured stability limits say: the engine refuses a
        # Courant number above them (docs/results/stability/stability.md) unless allow_unstable is set.
        sets = ["allow_unstable=true"] + list(sets)
        self.specs[name] = dict(scene=scene, sets=sets, out=os.path.join(self.runs_dir, name))

    def argv(self, name):
        s = self.specs[name]
        a = [self.engine, "--threads", "1", "run", "--overwrite", s["scene"], "--out", s["out"]]
        for kv in s["sets"]:
            a += ["--set", kv]
        return a

    def command(self, name):
        """The engine command line, with paths relative to the repository root."""
        return " ".join(shlex.quote(rel(a)) for a in self.argv(name))

    def _one(self, name):
        t0 = time.time()
        env = dict(os.environ, OMP_PROC_BIND=os.environ.get("OMP_PROC_BIND", "false"))
        p = subprocess.run(self.argv(name) + ["--set", "output.progress=false"], cwd=ROOT, env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        res = dict(name=name, rc=p.returncode, log=p.stdout, wall=time.time() - t0, summary=None)
        sp = os.path.join(self.specs[name]["out"], "summary.json")
        if os.path.exists(sp) and p.returncode in (0, 3):
            with open(sp) as f:
                res["summary"] = json.load(f)
        return res

    def run_all(self):
        results = {}
        # Largest first, so the pool ends together.
        order = sorted(self.specs, key=lambda n: -_cost(self.specs[n]))
        with concurrent.futures.ThreadPoolExecutor(max_workers=self.jobs) as pool:
            for res in pool.map(self._one, order):
                status = res["summary"]["status"] if res["summary"] else "no summary"
                print(f"  {res['name']:<28} rc={res['rc']} {status:<8} {res['wall']:7.2f} s",
                      flush=True)
                if res["rc"] not in (0, 3) or res["summary"] is None:
                    print("    " + res["log"].strip().replace("\n", "\n    "))
                results[res["name"]] = res
        return results


def _cost(spec):
    for kv in spec["sets"]:
        if kv.startswith("particles.count="):
            return math.prod(int(v) for v in kv.split("=", 1)[1].strip("[]").split(","))
    return 100


def rel(p):
    if isinstance(p, str) and os.path.isabs(p) and p.startswith(ROOT + os.sep):
        return os.path.relpath(p, ROOT)
    return p


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in (rows[0].keys() if rows else [])}


def read_vtp(path):
    import vtk  # only /usr/bin/python3 has it
    from vtk.util.numpy_support import vtk_to_numpy

    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    o = r.GetOutput()
    pd = o.GetPointData()
    out = {"points": vtk_to_numpy(o.GetPoints().GetData())}
    for i in range(pd.GetNumberOfArrays()):
        out[pd.GetArrayName(i)] = vtk_to_numpy(pd.GetArray(i))
    return out


def reference_x(first, d):
    """The step-0 position of each particle of snapshot `d`, matched by its id. Not points −
    displacement: fixed particles accumulate a displacement without moving."""
    x_of = dict(zip(first["id"].tolist(), first["points"][:, 0]))
    return np.array([x_of[i] for i in d["id"].tolist()])


def read_pvd(run_dir):
    import xml.etree.ElementTree as ET

    root = ET.parse(os.path.join(run_dir, "snapshots.pvd")).getroot()
    return [(float(d.get("timestep")), os.path.join(run_dir, d.get("file")))
            for d in root.iter("DataSet")]


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([fmt(v) for v in r])


def fmt(v):
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        return f"{v:.6g}"
    return "" if v is None else v


# ---------------------------------------------------------------------------------------------
# Scene copies (arrays of tables cannot be overridden with --set)
# ---------------------------------------------------------------------------------------------
def scene_copies(scenes_dir):
    os.makedirs(scenes_dir, exist_ok=True)
    with open(os.path.join(ROOT, "cases", "shock_bar.toml")) as f:
        base = f.read()
    # Non-uniform bar: the paper's probe at x = 0.44 m (Fig. 3).
    graded = base.replace('title = "shock bar"', 'title = "shock bar, graded, probe at 0.44 m"')
    graded = ("# Generated by bench/studies/paper.py from cases/shock_bar.toml: adds the probe at\n"
              "# x = 0.44 m of the paper's Fig. 3 (run with --set particles.grading=0.3).\n"
              + graded + '\n[[probe]]\nname = "x044"\nat_m = [0.44]\n')
    p_graded = os.path.join(scenes_dir, "shock_bar_probe044.toml")
    # Tension mirror: the same pulse with v0 = −10 m/s.
    assert "step = 10.0" in base and "velocity_m_s = 10" in base
    tension = base.replace("step = 10.0", "step = -10.0").replace("velocity_m_s = 10",
                                                                  "velocity_m_s = -10")
    tension = ("# Generated by bench/studies/paper.py from cases/shock_bar.toml: the tension mirror,\n"
               "# v(0, t) = −10 m/s on [0, 2.5 ms); σ must be exactly the negative of the base run.\n"
               + tension)
    p_tension = os.path.join(scenes_dir, "shock_bar_tension.toml")
    for p, text in ((p_graded, graded), (p_tension, tension)):
        with open(p, "w") as f:
            f.write(text)
    return p_graded, p_tension


# ---------------------------------------------------------------------------------------------
# The study
# ---------------------------------------------------------------------------------------------
SHOCK_REF = {  # expected: a prototype's (masked, unmasked) L2 % of σ(L, t)
    (1.2, 1.0): (1e-13, 10.0), (1.8, 1.0): (16.1, 23.5), (2.2, 1.0): (21.4, 27.7),
    (1.2, 0.5): (20.2, 23.9), (1.2, 0.1): (26.0, 26.7)}
PAPER_T1 = {1.2: 2.5e-5, 1.8: 16.82, 2.2: 25.70}
PAPER_T2 = {1.0: 2.5e-5, 0.5: 17.44, 0.1: 27.12}
PAPER_T3 = {51: 7.52, 101: 4.45, 201: 0.96}
VIB_REF = {  # expected: a prototype's (σ, u) %
    ("compact", 51): (0.0014, 0.059), ("compact", 101): (0.0003, 0.010),
    ("compact", 201): (3e-7, 0.002),
    ("k2.4-linear-exact", 51): (0.46, 0.63), ("k2.4-linear-exact", 101): (0.09, 0.18),
    ("k2.4-linear-exact", 201): (0.03, 0.04),
    ("moving", 51): (3.0, 1.7), ("moving", 101): (3.0, 1.7), ("moving", 201): (3.0, 1.7)}
CRACK_REF = {  # expected: a prototype's figures, L2 % of K/(σ0√H) on [1.5, 3] t_c
    ("H", 0.05, 1.4): 2.0, ("H", 0.025, 1.4): 1.6, ("H", 0.025, 2.0): 2.4,
    ("H", 0.025, 2.4): 4.1, ("H", 0.0125, 1.4): 1.3}


def define_runs(R, scenes, full):
    sb = os.path.join(ROOT, "cases", "shock_bar.toml")
    vb = os.path.join(ROOT, "cases", "vibrating_bar.toml")
    cf = os.path.join(ROOT, "cases", "crack_model_f.toml")
    ch = os.path.join(ROOT, "cases", "crack_half.toml")
    p_graded, p_tension = scenes
    for k in (1.2, 1.8, 2.2, 2.4, 3.6, 4.4):
        R.add(f"sb_k{k}_C1", sb, [f"kernel.support_ratio={k}", "time.courant=1.0"])
    for C in (0.5, 0.1, 1.05):
        R.add(f"sb_k1.2_C{C}", sb, ["kernel.support_ratio=1.2", f"time.courant={C}"])
    R.add("sb_graded0.3", p_graded, ["particles.grading=0.3"])
    R.add("sb_tension", p_tension, [])
    moving = 'effects=["moving-particles"]'
    half_v = ["initial.velocity_x={sine=0.05, wavenumber_rad_m=[3.141592653589793]}",
              "reference.amplitude_m_s=0.05"]
    for N in (51, 101, 201):
        cnt = f"particles.count=[{N}]"
        snap = ["output.snapshot_every=10"] if N == 201 else []
        R.add(f"vb_N{N}_compact", vb, [cnt, "kernel.support_ratio=1.2"] + snap)
        R.add(f"vb_N{N}_k2.4-linear-exact", vb, [cnt, "kernel.support_ratio=2.4"])
        R.add(f"vb_N{N}_k2.4-paper", vb, [cnt, "kernel.support_ratio=2.4", 'kernel.fi="paper"'])
        R.add(f"vb_N{N}_moving", vb, [cnt, "kernel.support_ratio=1.2", moving] + snap)
        R.add(f"vb_N{N}_moving-halfv0", vb, [cnt, "kernel.support_ratio=1.2", moving] + half_v)
    crack = []  # (name, model, spacing, kappa)
    f_levels = [(0.1, [101, 41])] + ([(0.05, [201, 81]), (0.025, [401, 161])] if full else [])
    h_levels = [(0.1, [101, 21]), (0.05, [201, 41]), (0.025, [401, 81])] + (
        [(0.0125, [801, 161])] if full else [])
    for dx, cnt in f_levels:
        for k in ((1.4, 2.0, 2.4) if dx == 0.1 else (1.4,)):
            crack.append((f"crackF_d{dx}_k{k}", "F", dx, k, cf, cnt))
    for dx, cnt in h_levels:
        for k in ((1.4, 2.0) if dx == 0.05 else (1.4,)):
            crack.append((f"crackH_d{dx}_k{k}", "H", dx, k, ch, cnt))
    for name, _, _, k, scene, cnt in crack:
        R.add(name, scene, [f"particles.count=[{cnt[0]},{cnt[1]}]", f"kernel.support_ratio={k}",
                            "sif.window_m=[0.2,0.6]", "output.snapshot_every=0"])
    return [c[:4] for c in crack]


class Checks:
    def __init__(self):
        self.items = []

    def add(self, name, ok, detail):
        self.items.append((name, bool(ok), detail))

    def failed(self):
        return [c for c in self.items if not c[1]]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "paper"))
    ap.add_argument("--runs", default=os.path.join(ROOT, "out", "paper-runs"),
                    help="where the engine's run directories go")
    ap.add_argument("--full", action="store_true", help="add the finer crack levels")
    ap.add_argument("--jobs", type=int, default=2, help="engine runs at a time (each --threads 1)")
    args = ap.parse_args()
    t_start = time.time()
    out = os.path.abspath(args.out)
    runs = os.path.abspath(args.runs)
    os.makedirs(out, exist_ok=True)
    os.makedirs(runs, exist_ok=True)
    build = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
    engine = os.path.join(os.path.abspath(build), "engine", "tsph-engine")
    if not os.access(engine, os.X_OK):
        print(f"paper: no engine at {engine} (set TSPH_BUILD)", file=sys.stderr)
        return 2
    R = Runner(engine, runs, args.jobs)
    scenes = scene_copies(os.path.join(out, "scenes"))
    crack = define_runs(R, scenes, args.full)
    print(f"paper: {len(R.specs)} engine runs, {args.jobs} at a time, engine {rel(engine)}")
    res = R.run_all()
    t_runs = time.time() - t_start
    C = Checks()
    S = lambda n: res[n]["summary"] or {}  # noqa: E731
    ok = lambda n: res[n]["rc"] == 0 and S(n).get("status") == "ok"  # noqa: E731
    rd = lambda n: R.specs[n]["out"]  # noqa: E731

    def err(n, key):
        return float(S(n).get("errors", {}).get(key, float("nan"))) if ok(n) else float("nan")

    md = []  # paper.md sections

    # ------------------------------------------------------------------ shock bar: Table 1
    t1 = []
    for a in (1.2, 1.8, 2.2):
        for reading, k in (("kappa=alpha (docs/method.md)", a), ("literal h=alpha*dx (kappa=2alpha)",
                                                             round(2 * a, 1))):
            n = f"sb_k{k}_C1"
            ref = SHOCK_REF.get((k, 1.0), (float("nan"), float("nan")))
            t1.append([a, reading, k, 1.0, err(n, "stress_at_end_masked"),
                       err(n, "stress_at_end"), PAPER_T1[a], ref[0], ref[1], 0.0,
                       S(n).get("status", "none"), R.command(n)])
    write_csv(os.path.join(out, "table1.csv"),
              ["alpha", "reading", "kappa", "courant", "ours_masked_L2_pct", "ours_L2_pct",
               "paper_L2_pct", "expected_masked_pct", "expected_L2_pct", "exact_L2_pct",
               "status", "command"], t1)

    # ------------------------------------------------------------------ Table 2
    t2 = []
    for Cn in (1.0, 0.5, 0.1, 1.05):
        n = "sb_k1.2_C1" if Cn == 1.0 else f"sb_k1.2_C{Cn}"
        ref = SHOCK_REF.get((1.2, Cn), (float("nan"), float("nan")))
        dt = S(n).get("dt_s", float("nan"))
        t2.append([Cn, dt, err(n, "stress_at_end_masked"), err(n, "stress_at_end"),
                   PAPER_T2.get(Cn, float("nan")), ref[0], ref[1], 0.0,
                   S(n).get("status", "none"), S(n).get("message", ""), R.command(n)])
    write_csv(os.path.join(out, "table2.csv"),
              ["courant", "dt_s", "ours_masked_L2_pct", "ours_L2_pct", "paper_L2_pct",
               "expected_masked_pct", "expected_L2_pct", "exact_L2_pct", "status", "message",
               "command"], t2)

    # Checks: compact exact; C = 1.05 fails; others within ±30 % of the expected figures
    n0 = "sb_k1.2_C1"
    pr0 = read_csv(os.path.join(rd(n0), "probes.csv"))
    s_end = pr0["end.stress_xx"]
    lo, hi = -8e6 * (1 + 1e-6), 8e6 * 1e-6
    C.add("shock bar κ=1.2 C=1 masked L2 < 1e-6 %", err(n0, "stress_at_end_masked") < 1e-6,
          f"{err(n0, 'stress_at_end_masked'):.3g} % (unmasked {err(n0, 'stress_at_end'):.4g} %)")
    C.add("shock bar κ=1.2 C=1 σ(L,t) within [−8, 0] MPa to 1e-6",
          np.all(s_end >= lo) and np.all(s_end <= hi),
          f"min {s_end.min() / 1e6:.9f} MPa, max {s_end.max() / 1e6:.3g} MPa")
    n105 = "sb_k1.2_C1.05"
    failed105 = res[n105]["rc"] == 3 and S(n105).get("status") == "failed"
    C.add("shock bar C=1.05 reports failure (runaway)",
          failed105 and "runaway" in S(n105).get("message", ""),
          f"rc={res[n105]['rc']}, status {S(n105).get('status')}: "
          f"{S(n105).get('message', '')[:60]}…")
    for (k, Cn), (rm, ru) in SHOCK_REF.items():
        if (k, Cn) == (1.2, 1.0):
            continue
        n = f"sb_k{k}_C1" if Cn == 1.0 else f"sb_k{k}_C{Cn}"
        m, u = err(n, "stress_at_end_masked"), err(n, "stress_at_end")
        C.add(f"shock bar κ={k} C={Cn} within ±30 % of the expected figures",
              abs(m / rm - 1) <= 0.3 and abs(u / ru - 1) <= 0.3,
              f"masked {m:.2f} (ref {rm}), unmasked {u:.2f} (ref {ru})")

    # ------------------------------------------------------------------ extras: energy, mirror, graded
    extras = []
    en = read_csv(os.path.join(rd(n0), "energy.csv"))
    after = en["t"] > SB["duration"] + 1e-12
    tot = en["total"][after]
    dt0 = S(n0)["dt_s"]
    e_in_discrete = 1e5 * (1 - dt0 / (2 * SB["duration"]))
    dev = np.max(np.abs(tot - 1e5)) / 1e5 * 100
    dev_d = np.max(np.abs(tot - e_in_discrete)) / e_in_discrete * 100
    extras += [["energy total after loading (mean)", "J/m2", float(np.mean(tot)), "", 1e5,
                R.command(n0)],
               ["energy total after loading: max |E - 1e5|/1e5", "%", dev, "", 0.0, R.command(n0)],
               ["energy total after loading: max |E - 99000|/99000 (discrete input)", "%", dev_d,
                "", 0.0, R.command(n0)],
               ["energy total drift after loading (max - min)", "J/m2",
                float(np.ptp(tot)), "", 0.0, R.command(n0)],
               ["energy total at t = 0 (boundary particle at v0)", "J/m2", float(en["total"][0]),
                "", "", R.command(n0)]]
    C.add("energy within 1.5 % of 1e5 J/m² after loading", dev <= 1.5,
          f"total {np.mean(tot):.3f} J/m² (min {tot.min():.3f}, max {tot.max():.3f}): "
          f"{dev:.3f} % from 1e5, {dev_d:.2g} % from the discrete input {e_in_discrete:.0f}")
    nt = "sb_tension"
    if ok(nt):
        prt = read_csv(os.path.join(rd(nt), "probes.csv"))
        cols = [c for c in pr0 if c != "t"]
        mirror = max(float(np.max(np.abs(prt[c] + pr0[c]))) for c in cols)
        same_t = len(prt["t"]) == len(pr0["t"]) and np.array_equal(prt["t"], pr0["t"])
    else:
        mirror, same_t = float("nan"), False
    extras.append(["tension mirror: max |f_tension + f_compression| over all probe series",
                   "SI", mirror, "", 0.0, R.command(nt)])
    extras.append(["tension mirror: masked L2 of σ(L,t) vs exact (v0 = -10)", "%",
                   err(nt, "stress_at_end_masked"), "", 0.0, R.command(nt)])
    C.add("tension mirror gives exactly −σ", same_t and mirror == 0.0,
          f"max |σ_t + σ_c| (all probe columns) = {mirror:.3g}")
    ng = "sb_graded0.3"
    g = {}
    if ok(ng):
        prg = read_csv(os.path.join(rd(ng), "probes.csv"))
        snap0 = read_vtp(read_pvd(rd(ng))[0][1])
        xs = snap0["points"][:, 0]
        xp = float(xs[np.argmin(np.abs(xs - 0.44))])
        tg, sg = prg["t"], prg["x044.stress_xx"]
        ex = np.array([shock_exact(xp, t)[0] for t in tg])
        dtg = S(ng)["dt_s"]
        jumps = shock_jumps(xp, tg[-1])
        mask = np.array([all(abs(t - j) > 1.01 * dtg for j in jumps) for t in tg])
        margin = 0.5e-3  # plateau interior: more than 0.5 ms from a jump
        plateau = (ex < 0) & np.array([all(abs(t - j) > margin for j in jumps) for t in tg])
        g = dict(x=xp, t=tg, s=sg, ex=ex, dt=dtg, mean=float(np.mean(sg[plateau])),
                 overshoot=float(-sg.min() / SIGMA0_SB - 1) * 100,
                 l2=rel_l2(sg, ex), l2m=rel_l2(sg[mask], ex[mask]),
                 minsp=S(ng)["extra"].get("min_spacing_m"))
        g["mean_dev"] = (g["mean"] / -SIGMA0_SB - 1) * 100
        extras += [["graded bar (0.3): probe position", "m", xp, 0.44, 0.44, R.command(ng)],
                   ["graded bar: dt from the smallest spacing", "s", dtg, "", "", R.command(ng)],
                   ["graded bar: plateau mean at the probe", "Pa", g["mean"], "", -SIGMA0_SB,
                    R.command(ng)],
                   ["graded bar: plateau mean deviation from -4 MPa", "%", g["mean_dev"], "",
                    0.0, R.command(ng)],
                   ["graded bar: overshoot (peak |σ|/4 MPa - 1)", "%", g["overshoot"], "", 0.0,
                    R.command(ng)],
                   ["graded bar: L2 of σ(0.44,t), unmasked / masked", "%",
                    f"{g['l2']:.4g} / {g['l2m']:.4g}", "", 0.0, R.command(ng)]]
    C.add("graded bar (0.3) stable, plateau mean within 2 % of −4 MPa (expected)",
          ok(ng) and abs(g.get("mean_dev", 99)) <= 2.0,
          f"plateau mean {g.get('mean', float('nan')) / 1e6:.4f} MPa "
          f"({g.get('mean_dev', float('nan')):+.2f} %), overshoot "
          f"{g.get('overshoot', float('nan')):.1f} % (expected: about 21 %)")
    write_csv(os.path.join(out, "shock_extras.csv"),
              ["quantity", "unit", "ours", "paper", "exact", "command"], extras)

    # ------------------------------------------------------------------ vibrating bar: Table 3
    t3 = []
    variants = ["compact", "k2.4-linear-exact", "k2.4-paper", "moving", "moving-halfv0"]
    vib = {}
    for N in (51, 101, 201):
        cfl = VB["c"] * 3.53e-3 / (VB["L"] / (N - 1))
        for v in variants:
            n = f"vb_N{N}_{v}"
            vib[(v, N)] = (err(n, "stress"), err(n, "displacement"))
            ref = VIB_REF.get((v, N), (float("nan"), float("nan")))
            t3.append([N, cfl, v, vib[(v, N)][0], vib[(v, N)][1], PAPER_T3[N], ref[0], ref[1],
                       0.0, S(n).get("status", "none"), R.command(n)])
        for q, i in (("stress", 0), ("displacement", 1)):
            r = vib[("moving-halfv0", N)][i] / vib[("moving", N)][i]
            t3.append([N, cfl, f"ratio moving(v0/2)/moving(v0), {q}", r, "", "", 0.5, "", 0.5,
                       "", R.command(f"vb_N{N}_moving-halfv0")])
    write_csv(os.path.join(out, "table3.csv"),
              ["N", "courant", "variant", "ours_stress_L2_pct", "ours_displacement_L2_pct",
               "paper_L2_pct", "expected_stress_pct", "expected_displacement_pct",
               "exact_L2_pct", "status", "command"], t3)
    for N in (51, 101, 201):
        s, u = vib[("compact", N)]
        C.add(f"vibrating bar N={N} fixed compact σ ≤ 0.01 %, u ≤ 0.1 %", s <= 0.01 and u <= 0.1,
              f"σ {s:.3g} %, u {u:.3g} %")
    for N in (51, 101, 201):
        s, u = vib[("k2.4-linear-exact", N)]
        C.add(f"vibrating bar N={N} κ=2.4 linear-exact σ, u ≤ 1 %", s <= 1 and u <= 1,
              f"σ {s:.3g} %, u {u:.3g} % (expected {VIB_REF[('k2.4-linear-exact', N)]})")
    for N in (51, 101, 201):
        s, u = vib[("moving", N)]
        rs = vib[("moving-halfv0", N)][0] / s
        ru = vib[("moving-halfv0", N)][1] / u
        C.add(f"vibrating bar N={N} moving σ ≤ 4 %, halving v0 ratio in [0.4, 0.6]",
              s <= 4 and 0.4 <= rs <= 0.6 and 0.4 <= ru <= 0.6,
              f"σ {s:.3g} %, u {u:.3g} % vs the linear solution; ratio σ {rs:.3f}, u {ru:.3f}")

    # ------------------------------------------------------------------ cracks: Fig. 11, dsif
    dsif, series, curves = [], [], {}
    for name, model, dx, k in crack:
        mult = 2.0 if model == "H" else 1.0
        row = dict(name=name, model=model, dx=dx, k=k, mult=mult, ok=ok(name))
        if ok(name):
            sf = read_csv(os.path.join(rd(name), "sif.csv"))
            tt, kn = sf["t_over_tc"], sf["K_normalised"]
            ex = mult * freund_normalised(tt)
            w = (tt >= 1.5) & (tt <= 3.0)
            row.update(l2=err(name, "K_normalised"), l2_own=rel_l2(kn[w], ex[w]),
                       mx=float(S(name)["extra"]["K_max_relative_error_percent"]),
                       mx_own=float(np.max(np.abs(kn[w] - ex[w]) / ex[w]) * 100),
                       before=float(S(name)["extra"]["K_before_0.95tc_max_abs"]),
                       before_own=float(np.max(np.abs(kn[tt < 0.95]))) if np.any(tt < 0.95)
                       else 0.0,
                       tms=float(S(name)["extra"]["tip_alt_stress_final"]),
                       tmo=float(S(name)["extra"]["tip_alt_opening_final"]),
                       t_end=float(S(name)["simulated_time_s"]) / CRACK_TC,
                       finite=bool(np.all(np.isfinite(kn))), steps=S(name)["steps"],
                       l2_j=err(name, "K_J_normalised"),
                       mx_j=float(S(name)["extra"]["K_J_max_relative_error_percent"]),
                       before_j=float(S(name)["extra"]["K_J_before_0.95tc_max_abs"]))
            tms_w = sf["tip_alt_stress"][w]
            row["tms_w"] = (float(tms_w[0]), float(tms_w[-1])) if len(tms_w) else (0, 0)
            curves[name] = (tt, kn, sf["K_J_normalised"])
            for i in range(len(tt)):
                series.append([name, model, dx, k, sf["t"][i], tt[i], kn[i], ex[i],
                               sf["fit_residual"][i], sf["opening_velocity"][i],
                               sf["tip_alt_stress"][i], sf["tip_alt_opening"][i],
                               sf["K_J_normalised"][i]])
        dsif.append(row)
        ref = CRACK_REF.get((model, dx, k), float("nan"))
        row["ref"] = ref
    write_csv(os.path.join(out, "dsif.csv"),
              ["run", "model", "spacing_m", "kappa", "exact", "ours_L2_pct_1.5-3tc",
               "ours_max_rel_err_pct", "paper_L2_pct", "expected_L2_pct", "K_before_0.95tc_max_abs",
               "tip_alt_stress_final", "tip_alt_opening_final", "tip_alt_stress_at_1.5tc",
               "tip_alt_stress_at_3tc", "t_end_over_tc", "J_integral_L2_pct_1.5-3tc",
               "J_integral_max_rel_err_pct", "J_integral_K_before_0.95tc_max_abs", "status",
               "command"],
              [[r["name"], r["model"], r["dx"], r["k"], f"{r['mult']:g} x Freund",
                r.get("l2", float("nan")), r.get("mx", float("nan")),
                "not given (Fig. 11 only; expected: 20-40 % at kappa 2.4, 0.1 m)"
                if r["model"] == "F" and r["dx"] == 0.1 else "", r["ref"],
                r.get("before", float("nan")), r.get("tms", float("nan")),
                r.get("tmo", float("nan")), r.get("tms_w", (float("nan"),) * 2)[0],
                r.get("tms_w", (float("nan"),) * 2)[1], r.get("t_end", float("nan")),
                r.get("l2_j", float("nan")), r.get("mx_j", float("nan")),
                r.get("before_j", float("nan")),
                S(r["name"]).get("status", "none"), R.command(r["name"])] for r in dsif])
    write_csv(os.path.join(out, "dsif_series.csv"),
              ["run", "model", "spacing_m", "kappa", "t_s", "t_over_tc", "K_normalised",
               "K_exact_normalised", "fit_residual", "opening_velocity", "tip_alt_stress",
               "tip_alt_opening", "K_J_normalised"], series)
    for r in dsif:  # the study's own norm must agree with the engine's
        if r["ok"] and abs(r["l2_own"] - r["l2"]) > 0.01 * r["l2"] + 1e-9:
            print(f"paper: warning: {r['name']}: engine L2 {r['l2']:.4g} % vs study "
                  f"{r['l2_own']:.4g} %")
    fF = [r for r in dsif if r["model"] == "F" and r["dx"] == 0.1 and r["ok"]]
    if fF:
        best = min(fF, key=lambda r: r["l2"])
        C.add("crack Model F 0.1 m best κ: L2 ≤ 12 %, max ≤ 20 %",
              best["l2"] <= 12 and best["mx"] <= 20,
              f"best κ={best['k']}: L2 {best['l2']:.2f} %, max {best['mx']:.2f} % (all: "
              + ", ".join(f"κ={r['k']}: {r['l2']:.2f}/{r['mx']:.2f}" for r in fF) + ")")
    else:
        C.add("crack Model F 0.1 m best κ: L2 ≤ 12 %, max ≤ 20 %", False, "no run succeeded")
    hh = sorted([r for r in dsif if r["model"] == "H" and r["k"] == 1.4], key=lambda r: -r["dx"])
    hl2 = {r["dx"]: r.get("l2", float("nan")) for r in hh}
    for dx, tol in ((0.05, 5.0), (0.025, 3.0)):
        C.add(f"crack half model κ=1.4 at {dx} m vs 2×Freund ≤ {tol:g} %",
              hl2.get(dx, float("nan")) <= tol,
              f"L2 {hl2.get(dx, float('nan')):.3g} % (expected, a prototype's "
              f"{CRACK_REF.get(('H', dx, 1.4))} %)")
    seq = [hl2[d] for d in sorted(hl2, reverse=True)]
    C.add("crack half model κ=1.4 error not growing under refinement",
          all(b <= a for a, b in zip(seq, seq[1:])),
          " → ".join(f"{d:g} m: {hl2[d]:.3g} %" for d in sorted(hl2, reverse=True)))
    for r in dsif:
        # The near-tip stress fit picks up the dispersive precursor of the loading wave on the
        # coarse spacings; the domain integral does not: the check reads the J integral and the
        # detail gives both.
        C.add(f"crack {r['name']}: |K| < 0.05 σ0√H before 0.95 t_c (J integral)",
              r["ok"] and r["before_j"] < 0.05,
              f"J integral {r.get('before_j', float('nan')):.4f}; stress fit "
              f"{r.get('before', float('nan')):.4f}")
    for r in dsif:
        if r["ok"]:
            C.add(f"crack {r['name']}: J integral L2 vs the stress fit (reported)", True,
                  f"J {r['l2_j']:.3g} % vs stress fit {r['l2']:.3g} % "
                  f"(× {r['l2'] / r['l2_j']:.2g} better)" if r["l2_j"] > 0 else "")
    bad = [r["name"] for r in dsif if not (r["ok"] and r["finite"] and r["t_end"] >= 3.29)]
    C.add("crack runs: no blow-up up to 3.3 t_c (end_s = 1.11e-3 s)", not bad,
          (f"failed: {bad}; " if bad else "") + "all reached t/t_c = "
          + ", ".join(sorted({f"{r['t_end']:.3f}" for r in dsif if r["ok"]})))

    # ------------------------------------------------------------------ figures
    figs = make_figures(out, R, res, rd, ok, pr0, en, g, vib, curves, dsif, e_in_discrete)

    # ------------------------------------------------------------------ paper.md and checks
    wall = time.time() - t_start
    write_markdown(out, R, S, t1, t2, t3, extras, dsif, C, wall, t_runs, args, engine, figs, g,
                   vib)
    print()
    for name, passed, detail in C.items:
        print(f"{'PASS' if passed else 'FAIL'}  {name}: {detail}")
    print(f"\npaper: {len(C.items) - len(C.failed())}/{len(C.items)} checks pass; wrote {rel(out)}/"
          f" (runs in {rel(runs)}/); total wall time {wall:.1f} s (engine runs {t_runs:.1f} s)")
    return 1 if C.failed() else 0


def make_figures(out, R, res, rd, ok, pr0, en, g, vib, curves, dsif, e_in):
    ms = lambda t: 1e3 * np.asarray(t)  # noqa: E731
    tt = pr0["t"]
    tfine = np.linspace(0, tt[-1], 4001)
    ex_end = np.array([shock_exact(1.0, t)[0] for t in tfine]) / 1e6
    files = []

    def save(fig, name):
        fig.tight_layout()
        p = os.path.join(out, name)
        fig.savefig(p, dpi=110, bbox_inches="tight")  # "tight" keeps a legend set below the axes
        plt.close(fig)
        files.append(name)

    def legend_below(a, ncol=2):
        # Below the axes, where no curve is: the step responses fill every corner of the plot.
        a.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=ncol,
                 frameon=False)

    def probe(n, col="end.stress_xx"):
        p = read_csv(os.path.join(rd(n), "probes.csv"))
        return p["t"], p[col]

    # Fig. 2: σ(L, t) for each α at C = 1, both readings.
    fig, ax = plt.subplots(1, 2, figsize=(12, 3.8), sharey=True)
    for a, (title, ks) in zip(ax, (("α read as κ = R/Δx (docs/method.md §2)", (1.2, 1.8, 2.2)),
                                   ("literal h = αΔx: κ = 2α", (2.4, 3.6, 4.4)))):
        a.plot(ms(tfine), ex_end, "k-", lw=2.5, alpha=0.35, label="exact")
        for i, k in enumerate(ks):
            n = f"sb_k{k}_C1"
            if ok(n):
                t, s = probe(n)
                a.plot(ms(t), s / 1e6, f"C{i}-", lw=1,
                       label=f"κ = {k} (masked {res[n]['summary']['errors']['stress_at_end_masked']:.3g} %)")
        a.set(xlabel="t (ms)", title=title)
        a.grid(alpha=0.3)
        legend_below(a)
    ax[0].set_ylabel("σ(L, t) (MPa)")
    fig.suptitle("Fig. 2 — shock bar, stress at the fixed end, C = 1", fontsize=10)
    save(fig, "fig2.png")

    # Fig. 3: graded bar at x = 0.44.
    fig, ax = plt.subplots(figsize=(8, 3.8))
    if g:
        ax.plot(ms(g["t"]), g["ex"] / 1e6, "k-", lw=2.5, alpha=0.35, label="exact")
        ax.plot(ms(g["t"]), g["s"] / 1e6, "C3-", lw=1, label="tsph, grading 0.3, κ = 1.2, C = 1")
        ax.axhline(g["mean"] / 1e6, color="C0", ls="--", lw=1,
                   label=f"plateau mean {g['mean'] / 1e6:.3f} MPa ({g['mean_dev']:+.2f} %)")
        ax.axhline(-SIGMA0_SB * (1 + g["overshoot"] / 100) / 1e6, color="C1", ls=":", lw=1,
                   label=f"peak: overshoot {g['overshoot']:.1f} %")
        ax.set(title=f"Fig. 3 — non-uniform bar, σ at x = {g['x']:.4f} m (nearest particle to "
                     f"0.44 m), Δt = {g['dt']:.3g} s")
    ax.set(xlabel="t (ms)", ylabel="σ (MPa)")
    ax.grid(alpha=0.3)
    legend_below(ax)
    save(fig, "fig3.png")

    # Fig. 4: κ = 1.2, C ∈ {1, 0.5, 0.1}.
    fig, ax = plt.subplots(figsize=(8, 3.8))
    ax.plot(ms(tfine), ex_end, "k-", lw=2.5, alpha=0.35, label="exact")
    for i, (Cn, n) in enumerate(((1.0, "sb_k1.2_C1"), (0.5, "sb_k1.2_C0.5"),
                                 (0.1, "sb_k1.2_C0.1"))):
        if ok(n):
            t, s = probe(n)
            e = res[n]["summary"]["errors"]
            ax.plot(ms(t), s / 1e6, f"C{i}-", lw=1,
                    label=f"C = {Cn} (masked {e['stress_at_end_masked']:.3g} %, "
                          f"unmasked {e['stress_at_end']:.3g} %)")
    ax.set(xlabel="t (ms)", ylabel="σ(L, t) (MPa)",
           title="Fig. 4 — shock bar, κ = 1.2, Courant number (C = 1.05 diverges)")
    ax.grid(alpha=0.3)
    legend_below(ax)
    save(fig, "fig4.png")

    # Fig. 5: velocity at mid-bar.
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(ms(tfine), [shock_exact(0.5, t)[1] for t in tfine], "k-", lw=2.5, alpha=0.35,
            label="exact")
    ax.plot(ms(tt), pr0["mid.velocity_x"], "C0.", ms=3, label="tsph, κ = 1.2, C = 1")
    ax.set(xlabel="t (ms)", ylabel="v(0.5 m, t) (m/s)", title="Fig. 5 — velocity at mid-bar")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, "fig5.png")

    # Fig. 6: energies.
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for col, c in (("kinetic", "C0"), ("strain", "C1"), ("total", "k")):
        ax.plot(ms(en["t"]), en[col] / 1e3, c, lw=1.2, label=col)
    ax.axhline(100, color="C3", ls="--", lw=1, label="input 1e5 J/m²")
    ax.axhline(e_in / 1e3, color="C2", ls=":", lw=1, label=f"discrete input {e_in:.0f} J/m²")
    ax.set(xlabel="t (ms)", ylabel="energy (kJ/m²)",
           title="Fig. 6 — shock bar energies, κ = 1.2, C = 1")
    ax.grid(alpha=0.3)
    legend_below(ax, ncol=3)
    save(fig, "fig6.png")

    # Fig. 8: vibrating bar profiles at the final time.
    fig, ax = plt.subplots(1, 2, figsize=(12, 3.8))
    xe = np.linspace(0, 1, 401)
    for n, lab, sty in (("vb_N201_compact", "fixed, κ = 1.2", "C0o"),
                        ("vb_N201_moving", "moving particles, κ = 1.2", "C3x")):
        if not ok(n):
            continue
        snaps = read_pvd(rd(n))
        d = read_vtp(snaps[-1][1])
        t_last = snaps[-1][0]
        x0 = reference_x(read_vtp(snaps[0][1]), d)
        ue, se = vib_exact(xe, t_last)
        ax[0].plot(x0[::5], d["displacement"][::5, 0] * 1e3, sty, ms=4, mfc="none", label=lab)
        ax[1].plot(x0[::5], d["stress_xx"][::5], sty, ms=4, mfc="none", label=lab)
    ax[0].plot(xe, ue * 1e3, "k-", lw=1.5, alpha=0.5, label="exact (linear)")
    ax[1].plot(xe, se, "k-", lw=1.5, alpha=0.5, label="exact (linear)")
    ax[0].set(xlabel="x (m)", ylabel="u (mm)", title=f"(a) displacement, t = {t_last:.4g} s")
    ax[1].set(xlabel="x (m)", ylabel="σ (Pa)", title=f"(b) stress, t = {t_last:.4g} s")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("Fig. 8 — vibrating bar, N = 201 (every 5th particle)", fontsize=10)
    save(fig, "fig8.png")

    # Fig. 9: σ along the bar at several times.
    fig, ax = plt.subplots(figsize=(8, 4))
    n = "vb_N201_compact"
    if ok(n):
        snaps = read_pvd(rd(n))
        first = read_vtp(snaps[0][1])
        for i, (ts, fp) in enumerate(snaps):
            d = read_vtp(fp)
            x0 = reference_x(first, d)
            ax.plot(x0, d["stress_xx"], f"C{i % 10}-", lw=1.2, label=f"t = {ts:.3g} s")
            ax.plot(xe, vib_exact(xe, ts)[1], "k:", lw=0.8)
    ax.set(xlabel="x (m)", ylabel="σ_xx (Pa)",
           title="Fig. 9 — vibrating bar, σ along the bar (N = 201, κ = 1.2; dotted: exact)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    save(fig, "fig9.png")

    # Fig. 11: normalised K against Freund.
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2), sharey=True)
    te = np.linspace(0, 3.3, 500)
    for a, model, title in ((ax[0], "F", "Model F (full plate) vs 1 × Freund"),
                            (ax[1], "H", "Model H (half model) vs 2 × Freund")):
        a.plot(te, freund_normalised(te), "k-", lw=2, alpha=0.4, label="1 × Freund")
        a.plot(te, 2 * freund_normalised(te), "k--", lw=2, alpha=0.4, label="2 × Freund")
        a.axvspan(1.5, 3.0, color="0.9", zorder=0)
        i = 0
        for r in dsif:
            if r["model"] != model or r["name"] not in curves:
                continue
            t_, k_, kj_ = curves[r["name"]]
            a.plot(t_, k_, f"C{i}-", lw=1,
                   label=f"Δ = {r['dx']:g} m, κ = {r['k']:g}: stress fit L2 {r['l2']:.2f} %, "
                         f"max {r['mx']:.1f} %")
            a.plot(t_, kj_, f"C{i}:", lw=1,
                   label=f"  J integral (dotted): L2 {r['l2_j']:.2f} %, max {r['mx_j']:.1f} %")
            i += 1
        a.set(xlabel="t / t_c", title=title, xlim=(0, 3.35))
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="upper left")
    ax[0].set_ylabel("K / (σ0 √H)")
    fig.suptitle("Fig. 11 — normalised mode-I DSIF (grey: the error window 1.5–3 t_c)",
                 fontsize=10)
    save(fig, "fig11.png")
    return files


def write_markdown(out, R, S, t1, t2, t3, extras, dsif, C, wall, t_runs, args, engine, figs, g,
                   vib):
    f = lambda v, p=4: "" if v is None or (isinstance(v, float) and math.isnan(v)) else (  # noqa
        f"{v:.{p}g}" if isinstance(v, float) else str(v))
    L = ["# The paper's examples, reproduced", "",
         f"Generated by `./tsph study paper{' --full' if args.full else ''}` "
         f"(`bench/studies/paper.py`, engine `{rel(engine)}`, each run `--threads 1`, "
         f"{args.jobs} at a time). Total wall time {wall:.0f} s. Every CSV row in this folder "
         "carries the engine command that reproduces it. Errors are relative L2 in % "
         "(docs/method.md §9).", ""]
    L += ["## Table 1 — shock bar, support (C = 1)", "",
          "The paper's α read as the support ratio κ = R/Δx (docs/method.md §2), and literally "
          "(h = αΔx, R = 2h, κ = 2α).", "",
          "| α | reading | κ | ours masked | ours unmasked | paper | expected masked / unmasked |",
          "|---|---|---|---|---|---|---|"]
    for r in t1:
        L.append(f"| {r[0]} | {r[1]} | {r[2]} | {f(r[4])} | {f(r[5])} | {f(r[6])} | "
                 f"{f(r[7])} / {f(r[8])} |")
    L += ["", "## Table 2 — shock bar, Courant number (κ = 1.2)", "",
          "| C | Δt (s) | ours masked | ours unmasked | paper | expected masked / unmasked | status |",
          "|---|---|---|---|---|---|---|"]
    for r in t2:
        L.append(f"| {r[0]} | {f(r[1])} | {f(r[2])} | {f(r[3])} | {f(r[4])} | {f(r[5])} / "
                 f"{f(r[6])} | {r[8]} |")
    L += ["", "## Shock bar — energy, tension mirror, non-uniform bar", "",
          "| quantity | unit | ours | exact |", "|---|---|---|---|"]
    for r in extras:
        L.append(f"| {r[0]} | {r[1]} | {f(r[2], 7)} | {f(r[4])} |")
    L += ["", "The discrete input is 1e5·(1 − Δt/(2·2.5 ms)) = 99 000 J/m²: the pulse's first node "
          "carries half its share, so the 1 % shortfall from 1e5 is the loading's discretisation, "
          "not a loss; after the loading the total is constant to round-off.", ""]
    L += ["## Table 3 — vibrating bar (t = 0.353 s, Δt = 3.53e-3 s)", "",
          "Fixed particles against the linear exact solution. Moving particles add the "
          "geometric nonlinearity of a 7 % strain: their difference from the linear solution is "
          "reported as such, not as a discretisation error. The paper's single L2 column "
          "(7.52 / 4.45 / 0.96 %) is not reproducible (docs/method.md §8).", "",
          "| N | C | variant | ours σ | ours u | paper | expected σ / u |", "|---|---|---|---|---|---|---|"]
    for r in t3:
        L.append(f"| {r[0]} | {f(r[1], 3)} | {r[2]} | {f(r[3])} | {f(r[4])} | {f(r[5])} | "
                 f"{f(r[6])} / {f(r[7])} |")
    L += ["", "## Fig. 11 — dynamic stress intensity factor", "",
          "K/(σ0√H) from the stress fit over r ∈ [0.2, 0.6] m (fixed in metres), relative L2 and "
          "maximum error over t/t_c ∈ [1.5, 3]; Model F against 1 × Freund, Model H against "
          "2 × Freund. The tip mode is the alternating (column-to-column) amplitude of σ_yy within "
          "4Δx of the tip over the near-tip singular stress, and of the face opening velocity over "
          "its smooth part, each separated from the smooth profile by a least-squares fit "
          "(docs/method.md §9.4; time series in `dsif_series.csv`).", "",
          "The J integral (domain form over the virtual cells, q = 1 within 0.2 m of the tip, "
          "linear to 0 at 0.6 m; engine/tsph/sif.hpp) is written beside the stress fit.", "",
          "| run | model | Δ (m) | κ | L2 | max | expected | max \\|K\\| < 0.95 t_c | "
          "J integral: L2 / max / max \\|K\\| < 0.95 t_c | "
          "tip mode σ (1.5 t_c → 3 t_c → end) | tip mode opening (end) |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in dsif:
        if not r["ok"]:
            L.append(f"| {r['name']} | {r['model']} | {r['dx']} | {r['k']} | failed | | | | | | |")
            continue
        L.append(f"| {r['name']} | {r['model']} | {r['dx']} | {r['k']} | {r['l2']:.3g} | "
                 f"{r['mx']:.3g} | {f(r['ref'])} | {r['before']:.3g} | "
                 f"{r['l2_j']:.3g} / {r['mx_j']:.3g} / {r['before_j']:.3g} | "
                 f"{r['tms_w'][0]:.3g} → {r['tms_w'][1]:.3g} → {r['tms']:.3g} | {r['tmo']:.3g} |")
    L += ["", "## Acceptance checks", "", "| | check | measured |", "|---|---|---|"]
    for name, passed, detail in C.items:
        L.append(f"| {'PASS' if passed else '**FAIL**'} | {name} | {detail} |")
    L += ["", f"{len(C.items) - len(C.failed())} of {len(C.items)} checks pass.", "",
          "## Figures", ""]
    for p in figs:
        L.append(f"![{p}]({p})")
    with open(os.path.join(out, "paper.md"), "w") as fh:
        fh.write("\n".join(L) + "\n")


if __name__ == "__main__":
    sys.exit(main())
