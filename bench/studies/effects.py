#!/usr/bin/env python3
"""The price of each effect: the same scene with each effect on and off (moving-particles,
jaumann and both), in 1D and 2D, timed per step and compared in its results.

    ./tsph study effects [--out DIR] [--runs DIR] [--quick] [--repeats N]

Scenes: the vibrating bar (1D, N = 2001, κ = 1.2, C = 0.5; its 7% strain is the geometric
nonlinearity moving particles add) and the Mode-I crack half model (2D, 0.1 m spacing, the
scene's κ = 1.4, C = 0.9; strains about 1%, rotations about 1.4°; and, for the cost, 0.05 m to
1.8 t_c). Each configuration runs twice over, a "short" and a "long" run (bar: the scene's
end time and 6 times it; crack: a quarter or an eighth of the end time and the end time),
--repeats times each (default 5, round-robin over all runs), one run at a time on one thread.
The cost per step is (median wall_s long − median wall_s short) / (steps long − steps short),
which removes the set-up (initial state, triangulation, neighbour lists) and the first/last
outputs; the same difference of the engine process's CPU time is given beside it. The crack
cannot run longer than its scene: with moving particles its cells degenerate soon after
3.3 t_c at 0.1 m (2.4 t_c at 0.05 m) and the run stops. What an effect changes (from the run
that ends at the scene's end time): the errors against the exact (linear) solution, and the
relative L2 difference of the final fields (and of the K(t) series in 2D) between the run with
the effect and the run without any.

Writes into DIR (default docs/results/effects/): effects.csv (one row per run, with the exact engine
command), effects.md (the table). Run directories go to --runs (default out/effects-runs/).
Environment: TSPH_BUILD (default build/openmp). --quick: smaller scenes, for smoke testing.
Exit status 1 when a run fails, 2 without an engine.
"""
import argparse
import csv
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from accuracy_cost import ROOT, Engine, find_engine, g, rel  # noqa: E402

COMBOS = [(), ("moving-particles",), ("jaumann",), ("moving-particles", "jaumann")]


def scenes(quick):
    """The scenes: file, --set list, error keys, end time and the short run's fraction of it."""
    common = ["output.progress=false", "output.snapshot_every=0"]
    vib_n = 201 if quick else 2001
    # 0.1 m: with moving particles the half model stops before its end time on finer spacings
    # (docs/results/accuracy_cost: degenerate cells at 2.4 t_c on 0.05 m, 1.7 t_c on 0.025 m).
    crack_d = 0.1
    nx, ny = int(round(10 / crack_d)) + 1, int(round(2 / crack_d)) + 1
    out = [
        dict(name="1D vibrating bar", key="vib", scene="cases/vibrating_bar.toml", dim=1,
             sets=[f"particles.count=[{vib_n}]", "kernel.support_ratio=1.2", "time.courant=0.5"]
             + common, errors=["stress", "displacement"], end=0.353,
             lengths=dict(short=1.0, long=4.0 if quick else 6.0), ref="short",
             desc=f"N = {vib_n}, κ = 1.2, C = 0.5, to t = 0.353 s"),
        dict(name="2D crack (half model)", key="crack", scene="cases/crack_half.toml", dim=2,
             sets=[f"particles.count=[{nx},{ny}]", "kernel.support_ratio=1.4",
                   "time.courant=0.9"] + common, errors=["K_normalised"], end=1.11e-3,
             lengths=dict(short=0.25, long=1.0), ref="long",
             desc=f"Δx = {crack_d:g} m ({nx} × {ny}), κ = 1.4, C = 0.9, to t = 3.3 t_c"),
    ]
    if not quick:
        # The 0.1 m crack steps only 74 times: too few for a per-step time that stands out of
        # the set-up. A finer one to 1.8 t_c (before moving particles break it at 2.4 t_c) for
        # the cost; its K error (summary.json) covers only [1.5, 1.8] t_c of the window.
        out.append(dict(name="2D crack, 0.05 m to 1.8 t_c", key="crack05",
                        scene="cases/crack_half.toml", dim=2,
                        sets=["particles.count=[201,41]", "kernel.support_ratio=1.4",
                              "time.courant=0.9"] + common, errors=["K_normalised"],
                        end=0.6e-3, lengths=dict(short=0.125, long=1.0), ref="long",
                        desc="Δx = 0.05 m (201 × 41), κ = 1.4, C = 0.9, to t = 0.6 ms = 1.8 t_c; "
                             "its K error covers [1.5, 1.8] t_c only"))
    return out


def num(v):
    """A summary.json number; null (an error norm whose window the run never reached) is NaN."""
    return float("nan") if v is None else float(v)


def effects_set(combo):
    return "effects=[" + ",".join(f'"{e}"' for e in combo) + "]"


def combo_name(combo):
    return " + ".join(combo) if combo else "none"


def read_last_snapshot(run_dir):
    import xml.etree.ElementTree as ET

    import vtk  # only /usr/bin/python3 has it
    from vtk.util.numpy_support import vtk_to_numpy

    root = ET.parse(os.path.join(run_dir, "snapshots.pvd")).getroot()
    last = list(root.iter("DataSet"))[-1].get("file")
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(run_dir, last))
    r.Update()
    pd = r.GetOutput().GetPointData()
    return {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)).astype(float)
            for i in range(pd.GetNumberOfArrays())}


def read_sif(run_dir):
    with open(os.path.join(run_dir, "sif.csv")) as f:
        rows = list(csv.DictReader(f))
    return (np.array([float(r["t_over_tc"]) for r in rows]),
            np.array([float(r["K_normalised"]) for r in rows]))


def rel_diff(a, b):
    """100 · ‖a − b‖ / ‖b‖ (b the run without effects)."""
    den = float(np.sqrt(np.sum(b ** 2)))
    return 100.0 * float(np.sqrt(np.sum((a - b) ** 2))) / den if den > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "effects"))
    ap.add_argument("--runs", default=None,
                    help="engine run directories (default out/effects-runs/, OUT/runs with "
                         "--quick)")
    ap.add_argument("--quick", action="store_true", help="smaller scenes, for smoke testing")
    ap.add_argument("--repeats", type=int, default=None,
                    help="repeats of each run, median taken (default 5, 3 with --quick)")
    args = ap.parse_args()
    args.repeats = args.repeats or (3 if args.quick else 5)
    if args.repeats < 3:
        ap.error("--repeats must be at least 3 (the median of fewer runs is no timing)")
    t_start = time.time()
    out = os.path.abspath(args.out)
    runs_dir = os.path.abspath(args.runs or (os.path.join(out, "runs") if args.quick else
                                             os.path.join(ROOT, "out", "effects-runs")))
    engine = find_engine()
    if not os.access(engine, os.X_OK):
        print(f"effects: no engine at {engine} (set TSPH_BUILD)", file=sys.stderr)
        return 2
    os.makedirs(out, exist_ok=True)
    os.makedirs(runs_dir, exist_ok=True)
    E = Engine(engine, runs_dir)
    problems, rows, res = [], [], {}
    print(f"effects: engine {rel(engine)}, {args.repeats} repeats, load "
          f"{os.getloadavg()[0]:.2f}", flush=True)
    # Repeats go round-robin over every run, so that a change of the machine's load touches all
    # configurations alike rather than one of them.
    plan = [(sc, combo, length) for sc in scenes(args.quick) for combo in COMBOS
            for length in ("short", "long")]
    walls, cpus, first = {}, {}, {}
    for rep in range(args.repeats):
        for sc, combo, length in plan:
            key = (sc["key"], combo, length)
            if key in walls and walls[key] is None:
                continue  # failed before
            end = sc["end"] * sc["lengths"][length]
            name = f"{sc['key']}_{'+'.join(combo) or 'none'}_{length}"
            sets = sc["sets"] + [effects_set(combo), f"time.end_s={end:.6g}"]
            r = E.run_once(name, sc["scene"], 1, sets)
            s = r["summary"] or {}
            if r["rc"] != 0 or s.get("status") != "ok":
                problems.append(f"{name}: rc={r['rc']} status {s.get('status')}")
                print("    " + r["log"].strip().replace("\n", "\n    "))
                walls[key] = None
                continue
            walls.setdefault(key, []).append(float(s["wall_s"]))
            cpus.setdefault(key, []).append(r["cpu_s"])
            if key not in first:
                first[key] = r
                # Read the results now: the next repeat overwrites the directory.
                r["snapshot"] = read_last_snapshot(r["out"])
                if sc["dim"] == 2:
                    r["sif"] = read_sif(r["out"])
            print(f"  [{rep + 1}/{args.repeats}] {name:<40} steps {s['steps']:>5}  wall "
                  f"{s['wall_s']:.4g} s  load {r['load1']:.1f}", flush=True)
    for sc, combo, length in plan:
        key = (sc["key"], combo, length)
        if not walls.get(key):
            continue
        r = first[key]
        s = r["summary"]
        res[key] = dict(run=r, walls=walls[key], wall=float(np.median(walls[key])),
                        cpu=float(np.median(cpus[key])))
        row = dict(scene=sc["name"], effects=combo_name(combo), length=length,
                   end_s=s["simulated_time_s"], steps=s["steps"],
                   real_particles=s["real_particles"], virtual_particles=s["virtual_particles"],
                   wall_s_median=res[key]["wall"],
                   wall_s_repeats=" ".join(f"{w:.4g}" for w in walls[key]),
                   cpu_s_median=res[key]["cpu"],
                   cpu_s_repeats=" ".join(f"{w:.4g}" for w in cpus[key]), load1=r["load1"],
                   retriangulations=s.get("extra", {}).get("retriangulations", ""),
                   command=r["command"])
        for k in sc["errors"]:
            row["error_" + k] = num(s.get("errors", {}).get(k))
        rows.append(row)

    # Per scene and combination: cost per step, differences against "none".
    table = {}
    for sc in scenes(args.quick):
        base_full = res.get((sc["key"], (), sc["ref"]))
        for combo in COMBOS:
            a, b = res.get((sc["key"], combo, "long")), res.get((sc["key"], combo, "short"))
            ref = res.get((sc["key"], combo, sc["ref"]))
            if not a or not b:
                continue
            sa, sb, sr = a["run"]["summary"], b["run"]["summary"], ref["run"]["summary"]
            per_step = (a["wall"] - b["wall"]) / (sa["steps"] - sb["steps"])
            per_step_cpu = (a["cpu"] - b["cpu"]) / (sa["steps"] - sb["steps"])
            t = dict(per_step=per_step, per_step_cpu=per_step_cpu,
                     incl=ref["wall"] / sr["steps"], steps=sr["steps"],
                     errors={k: num(sr.get("errors", {}).get(k))
                             for k in sc["errors"]},
                     warnings=sr.get("warnings", []),
                     extra=sr.get("extra", {}))
            if base_full:
                s0, s1 = base_full["run"]["snapshot"], ref["run"]["snapshot"]
                diffs = {}
                for f in ("stress_xx", "stress_yy", "stress_xy", "displacement"):
                    if f in s0 and f in s1 and np.any(s0[f] != 0):
                        diffs[f] = rel_diff(s1[f], s0[f])
                if sc["dim"] == 2:
                    t0, k0 = base_full["run"]["sif"]
                    t1, k1 = ref["run"]["sif"]
                    m = (t0 >= 1.5) & (t0 <= 3.0)
                    if len(k0) == len(k1) and np.any(m):
                        hi = min(3.0, float(t0.max()))
                        diffs[f"K(t) on [1.5, {hi:.2g}] t_c"] = rel_diff(k1[m], k0[m])
                t["diffs"] = diffs
            table[(sc["key"], combo)] = t

    # effects.csv
    fields = ["scene", "effects", "length", "end_s", "steps", "real_particles",
              "virtual_particles", "wall_s_median", "wall_s_repeats", "cpu_s_median",
              "cpu_s_repeats",
              "load1", "retriangulations",
              "error_stress", "error_displacement", "error_K_normalised", "command"]
    with open(os.path.join(out, "effects.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})

    # effects.md
    sc_list = scenes(args.quick)
    md = ["# The price of each effect", "",
          "Generated by `bench/studies/effects.py` (`./tsph study effects"
          + (" --quick" if args.quick else "") + "`); every run, with its exact engine "
          "command, is in [effects.csv](effects.csv). Scenes: "
          + "; ".join(f"**{s['name']}** ({s['desc']})" for s in sc_list) + ". One thread. "
          f"Each configuration ran {args.repeats} times (round-robin) as a short and a long "
          "run (bar: to the scene's end time and to 6 times it; crack: to a quarter or an "
          "eighth of its end time and to its end time); **cost per step = (median wall_s long − "
          "median wall_s short) / (steps long − steps short)**, which removes the set-up and the "
          "first/last outputs (in brackets: the set-up-inclusive wall_s/steps of the run that "
          "ends at the scene's end time); the same difference of the engine process's CPU time "
          "(user + system) is given beside it, as it is much less disturbed by other jobs on a "
          "shared machine. \"Changes\" compares the runs that end at the scene's end time: "
          "errors against the exact linear solution "
          "(summary.json), and the relative L2 difference of the final fields from the run "
          "without effects (stress, displacement; K(t) over [1.5, 3] t_c in 2D). The machine "
          f"was shared (1-minute load {min(r['load1'] for r in rows):.1f}–"
          f"{max(r['load1'] for r in rows):.1f} during the runs), so the times are noisy; "
          "rerun on a quiet machine for figures to quote."
          + ("" if args.quick else " The 0.1 m crack steps only 56 times between its short and "
             "long runs, so its per-step figures are the least reliable; the 0.05 m rows give "
             "the 2D cost."), ""]
    md.append("| effect | scene | cost per step, µs: wall (set-up incl.) / CPU | ratio to none: "
              "wall / CPU | errors % | difference from none, % | when a scene needs it |")
    md.append("|---|---|---|---|---|---|---|")
    need = {
        (): "the default: small strains (< 1%) and rotations (< 1°); the engine warns above "
            "those",
        ("moving-particles",): "strains above about 1% or large displacements (the engine "
                               "warns when the strain passes 1% without it); the linear exact "
                               "solutions no longer apply",
        ("jaumann",): "2D with material rotation above about 1° (the engine warns); in 1D "
                      "the spin is zero and it is a no-op",
        ("moving-particles", "jaumann"): "large deformation with rotation (the full "
                                         "geometrically nonlinear formulation)",
    }
    for combo in COMBOS:
        for sc in sc_list:
            t = table.get((sc["key"], combo))
            t0 = table.get((sc["key"], ()))
            if not t:
                md.append(f"| {combo_name(combo)} | {sc['name']} | (failed) | | | | |")
                continue
            ratio = t["per_step"] / t0["per_step"] if t0 and t0["per_step"] > 0 else float("nan")
            ratio_cpu = (t["per_step_cpu"] / t0["per_step_cpu"] if t0 and t0["per_step_cpu"] > 0
                         else float("nan"))
            errs = ", ".join(f"{k} {g(v)}" for k, v in t["errors"].items())
            diffs = ", ".join(f"{k} {g(v, 2)}" for k, v in t.get("diffs", {}).items()) \
                if combo else "–"
            extra = t["extra"]
            notes = []
            if extra.get("retriangulations"):
                notes.append(f"{extra['retriangulations']:g} re-triangulations")
            if sc["dim"] == 2 and "tip_alt_stress_final" in extra:
                notes.append(f"tip mode σ {g(extra['tip_alt_stress_final'], 2)}")
            if notes:
                errs += " (" + ", ".join(notes) + ")"
            when = need[combo]
            if not combo and t["warnings"]:
                when += ". Here: " + "; ".join(w.split(" without")[0] for w in t["warnings"])
            md.append(f"| {combo_name(combo)} | {sc['name']} | {t['per_step'] * 1e6:.4g} "
                      f"({t['incl'] * 1e6:.4g}) / {t['per_step_cpu'] * 1e6:.4g} | {ratio:.3g} / "
                      f"{ratio_cpu:.3g} | {errs} | {diffs} | {when} |")
    md.append("")
    with open(os.path.join(out, "effects.md"), "w") as f:
        f.write("\n".join(md))

    print("\neffects summary (cost per step, µs; ratio to none; errors %)")
    for sc in sc_list:
        t0 = table.get((sc["key"], ()))
        for combo in COMBOS:
            t = table.get((sc["key"], combo))
            if not t:
                continue
            ratio = t["per_step"] / t0["per_step"] if t0 and t0["per_step"] > 0 else float("nan")
            rc = (t["per_step_cpu"] / t0["per_step_cpu"] if t0 and t0["per_step_cpu"] > 0
                  else float("nan"))
            print(f"  {sc['key']:<6} {combo_name(combo):<28} wall {t['per_step'] * 1e6:9.4g} µs "
                  f"x{ratio:.3g}  cpu {t['per_step_cpu'] * 1e6:9.4g} µs x{rc:.3g}  "
                  + ", ".join(f"{k} {g(v)}" for k, v in t["errors"].items())
                  + ("  diff " + ", ".join(f"{k} {g(v, 2)}" for k, v in t.get("diffs", {}).items())
                     if combo else ""))
            if t["per_step"] <= 0:
                print(f"  {sc['key']:<6} {combo_name(combo)}: negative cost per step: the "
                      "timings are dominated by noise (raise --repeats or use a quiet machine)")
    print(f"effects: wrote {rel(out)}/effects.csv, effects.md ({time.time() - t_start:.0f} s)")
    for p in problems:
        print(f"effects: PROBLEM {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
