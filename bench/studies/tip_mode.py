#!/usr/bin/env python3
"""Crack-tip mode study: `bench/studies/tip_mode.py` (env TSPH_BUILD,
output docs/results/stability/tip_mode.{csv,png}, tip_mode_refinement.csv, tip_mode_scan.csv,
tip_mode_order_scan.csv; ten 10 t_c runs, eighteen in the filter scan, twenty-five in the order scan
and twenty-two under refinement, about 30 min on 2 cores, 22 of them the four runs at 0.00625 m).

Runs the Mode-I half model to 10 t_c (cases/stability/crack_half_10tc.toml) untreated and with
the tip treatments named in RUNS (filters, [tip_faces]), and from their own output:
- the time series of the alternating tip mode (sif.csv: tip_alt_stress, tip_alt_opening)
  → tip_mode.csv, tip_mode.png (left, middle);
- the change of K (stress fit) and K_J against the untreated run on [1.5, 3] t_c and their errors
  against 2 × Freund (summary.json) → printed table;
- the high-pass σ_yy − ½(left + right neighbour) near the tip at 10 t_c (the last snapshot):
  where the mode lives → tip_mode.png (right);
- [tip_faces] + the velocity filter over its radius and strength (SCAN_RADII, SCAN_STRENGTHS)
  → tip_mode_scan.csv and a printed table;
- [tip_faces] + the stress-increment filter over its order and radius (SCAN_ORDERS,
  SCAN_ORDER_RADII) → tip_mode_order_scan.csv and a printed table;
- the mode under refinement (REFINE: 0.05, 0.025, 0.0125, 0.00625 m; untreated, filtered, tip
  faces, tip faces + stress-increment filter; FINEST_RUNS at
  0.00625 m) → tip_mode_refinement.csv and a second printed table.
Needs /usr/bin/python3 with numpy, matplotlib and VTK (python3-vtk9).
"""
import csv
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
ENGINE = os.path.join(BUILD, "engine", "tsph-engine")
OUT = os.path.join(ROOT, "docs", "results", "stability")
SCENE = os.path.join(ROOT, "cases", "stability", "crack_half_10tc.toml")
TIP, DX = (5.0, 0.0), 0.05

# [tip_faces] with the filter on both fields, the stress by its change over each step.
FACES_INCREMENT = ["tip_faces.ahead=[1.0, 0.0]", "tip_filter.radius_spacings=3",
                   'tip_filter.fields="both"', "tip_filter.stress_increment=true"]
# The same filter of order 16 (tip_filter.order: f − α(−D)^8 f) over R = 8Δx.
HIGH_ORDER = ["tip_faces.ahead=[1.0, 0.0]", "tip_filter.radius_spacings=8",
              'tip_filter.fields="both"', "tip_filter.stress_increment=true", "tip_filter.order=16"]
RUNS = {
    "untreated": [],
    "velocity filter R=3Δx": ["tip_filter.radius_spacings=3"],
    "velocity filter R=6Δx, strength 0.5": ["tip_filter.radius_spacings=6", "tip_filter.strength=0.5"],
    "velocity+stress filter R=3Δx": ["tip_filter.radius_spacings=3", 'tip_filter.fields="both"'],
    "both diagonals, no filter": ['virtual.cocircular="both"'],
    "tip faces": ["tip_faces.ahead=[1.0, 0.0]"],
    "tip faces + velocity filter R=3Δx": ["tip_faces.ahead=[1.0, 0.0]", "tip_filter.radius_spacings=3"],
    "tip faces + velocity and stress-increment filter R=3Δx": FACES_INCREMENT,
    "tip faces + the same filter of order 16, R=8Δx": HIGH_ORDER,
}
# Refinement: the scene at 0.05, 0.025, 0.0125 and 0.00625 m (FINEST: three runs), untreated, with the R = 3Δx velocity filter
# (its radius is in spacings, the mode's fit windows too), with [tip_faces], with [tip_faces]
# + the stress-increment filter →
# tip_mode_refinement.csv (ΔK against the untreated run at the same spacing).
REFINE = {0.05: "[201, 41]", 0.025: "[401, 81]", 0.0125: "[801, 161]", 0.00625: "[1601, 321]"}
REFINE_RUNS = {"untreated": [], "velocity filter R=3Δx": ["tip_filter.radius_spacings=3"],
               "tip faces": ["tip_faces.ahead=[1.0, 0.0]"],
               "tip faces + velocity and stress-increment filter R=3Δx": FACES_INCREMENT,
               "tip faces + the same filter of order 16, R=8Δx": HIGH_ORDER}
# At 0.00625 m (514k particles, about 5 min a run) only these (the untreated run first).
FINEST, FINEST_RUNS = 0.00625, ("untreated", "tip faces",
                                "tip faces + velocity and stress-increment filter R=3Δx",
                                "tip faces + the same filter of order 16, R=8Δx")


def read_vtp(path):
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    o = r.GetOutput()
    pts = vtk_to_numpy(o.GetPoints().GetData())
    return pts[:, 0], pts[:, 1], vtk_to_numpy(o.GetPointData().GetArray("stress_yy"))


def highpass_map(snapshot):
    """σ_yy − ½(left + right neighbour) near the tip (MPa): period-2Δx patterns along x stand out
    (the smooth field's curvature is small except beside the tip)."""
    x, y, s = read_vtp(snapshot)
    ii, jj = np.rint(x / DX).astype(int), np.rint(y / DX).astype(int)
    field = {(i, j): v for i, j, v in zip(ii, jj, s)}
    i0 = int(round(TIP[0] / DX))
    grid = np.full((12, 13), np.nan)
    for j in range(12):
        for k in range(13):
            i = i0 - 6 + k
            if (i, j) in field and (i - 1, j) in field and (i + 1, j) in field:
                grid[j, k] = (field[(i, j)] - 0.5 * (field[(i - 1, j)] + field[(i + 1, j)])) / 1e6
    return grid


def run_engine(out, sets):
    """One run of the scene with `sets` overrides into `out`: (sif.csv columns, summary.json)."""
    cmd = [ENGINE, "run", "--overwrite", SCENE, "--out", out]
    for x in sets:
        cmd += ["--set", x]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=dict(os.environ, OMP_PROC_BIND="false"))
    with open(os.path.join(out, "sif.csv")) as f:
        data = list(csv.DictReader(f))
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    return {k: np.array([float(r[k]) for r in data]) for k in data[0]}, summary


def write_rows(name, rows):
    """The dicts `rows` as docs/results/stability/`name`, columns in the first row's order."""
    with open(os.path.join(OUT, name), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        wr.writeheader()
        wr.writerows(rows)


def at(s, key, t):
    """Column `key` of a run's sif.csv columns `s` at the sample nearest t / t_c = t."""
    return s[key][np.argmin(np.abs(s["t_over_tc"] - t))]


def max_change(s, base, key="K_normalised"):
    """The largest relative change of `key` against the run `base` on [1.5, 3] t_c, in %."""
    w = (base["t_over_tc"] >= 1.5) & (base["t_over_tc"] <= 3.0)
    return 100 * np.max(np.abs(s[key][w] / base[key][w] - 1))


def refinement(tmp):
    """The mode under refinement (no snapshots): one row per spacing and treatment."""
    rows = []
    for dx, count in REFINE.items():
        base = None
        for name, sets in REFINE_RUNS.items():
            if dx == FINEST and name not in FINEST_RUNS:
                continue
            out = os.path.join(tmp, f"refine_{dx}_{len(rows)}")
            s, summary = run_engine(out, [f"particles.count={count}", "output.snapshot_every=0"]
                                    + sets)
            e = summary["errors"]
            base = s if base is None else base  # REFINE_RUNS starts with the untreated run
            rows.append(dict(spacing_m=dx, run=name, alt_stress_3tc=at(s, "tip_alt_stress", 3),
                             alt_stress_10tc=at(s, "tip_alt_stress", 10),
                             alt_stress_kj_3tc=at(s, "tip_alt_stress_kj", 3),
                             alt_stress_kj_10tc=at(s, "tip_alt_stress_kj", 10),
                             alt_opening_3tc=at(s, "tip_alt_opening", 3),
                             alt_opening_10tc=at(s, "tip_alt_opening", 10),
                             near_tip_stress_10tc=at(s, "near_tip_stress_normalised", 10),
                             amplitude_over_sigma0_10tc=at(s, "tip_alt_stress", 10)
                             * at(s, "near_tip_stress_normalised", 10),
                             max_change_K_percent=max_change(s, base),
                             error_K_percent=e["K_normalised"],
                             error_K_J_percent=e["K_J_normalised"]))
    write_rows("tip_mode_refinement.csv", rows)
    print("\n| spacing | run | alt σ_yy 3 / 10 t_c | over K_J 3 / 10 t_c | alt opening 3 / 10 t_c | "
          "σ_near/σ0 at 10 t_c | amplitude / σ0 at 10 t_c | max ΔK on [1.5, 3] t_c | "
          "error vs 2×Freund K / K_J |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['spacing_m']} m | {r['run']} | {r['alt_stress_3tc']:.4f} / "
              f"{r['alt_stress_10tc']:.4f} | {r['alt_stress_kj_3tc']:.4f} / "
              f"{r['alt_stress_kj_10tc']:.4f} | {r['alt_opening_3tc']:.3f} / {r['alt_opening_10tc']:.3f} | "
              f"{r['near_tip_stress_10tc']:.2f} | {r['amplitude_over_sigma0_10tc']:.3f} | "
              f"{r['max_change_K_percent']:.2f} % | "
              f"{r['error_K_percent']:.3f} % / {r['error_K_J_percent']:.3f} % |")


# Scan: [tip_faces] with the velocity filter over its radius (spacings) and strength →
# tip_mode_scan.csv (ΔK against the untreated run of main()).
SCAN_RADII = (2, 2.5, 3, 3.5, 4, 5)
SCAN_STRENGTHS = (1.0, 0.7, 0.5)


def scan(tmp, base):
    rows = []
    for radius in SCAN_RADII:
        for strength in SCAN_STRENGTHS:
            out = os.path.join(tmp, f"scan_{radius}_{strength}")
            s, summary = run_engine(out, ["output.snapshot_every=0", "tip_faces.ahead=[1.0, 0.0]",
                                          f"tip_filter.radius_spacings={radius}",
                                          f"tip_filter.strength={strength}"])
            rows.append(dict(radius_spacings=radius, strength=strength,
                             alt_stress_3tc=at(s, "tip_alt_stress", 3),
                             alt_stress_10tc=at(s, "tip_alt_stress", 10),
                             alt_stress_kj_3tc=at(s, "tip_alt_stress_kj", 3),
                             alt_stress_kj_10tc=at(s, "tip_alt_stress_kj", 10),
                             max_change_K_percent=max_change(s, base),
                             error_K_percent=summary["errors"]["K_normalised"],
                             error_K_J_percent=summary["errors"]["K_J_normalised"]))
    write_rows("tip_mode_scan.csv", rows)
    print("\n| R (Δx) | strength | alt σ_yy 3 / 10 t_c | over K_J 3 / 10 t_c | max ΔK on [1.5, 3] t_c "
          "| error vs 2×Freund K / K_J |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['radius_spacings']:g} | {r['strength']:g} | {r['alt_stress_3tc']:.4f} / "
              f"{r['alt_stress_10tc']:.4f} | {r['alt_stress_kj_3tc']:.4f} / "
              f"{r['alt_stress_kj_10tc']:.4f} | {r['max_change_K_percent']:.2f} % | "
              f"{r['error_K_percent']:.3f} % / {r['error_K_J_percent']:.3f} % |")


# Order scan: [tip_faces] + the stress-increment filter on both fields over its order and
# radius (spacings) at 0.05 m → tip_mode_order_scan.csv; K/K_untreated − 1 on [1.5, 3] t_c
# signed, its least and largest, so a small max |ΔK| from opposite shifts cancelling shows.
SCAN_ORDERS = (2, 4, 8, 12, 16)
SCAN_ORDER_RADII = (3, 4, 6, 8, 10)


def order_scan(tmp, base):
    rows = []
    w = (base["t_over_tc"] >= 1.5) & (base["t_over_tc"] <= 3.0)
    for order in SCAN_ORDERS:
        for radius in SCAN_ORDER_RADII:
            out = os.path.join(tmp, f"order_{order}_{radius}")
            s, summary = run_engine(out, ["output.snapshot_every=0", "tip_faces.ahead=[1.0, 0.0]",
                                          f"tip_filter.radius_spacings={radius}",
                                          'tip_filter.fields="both"',
                                          "tip_filter.stress_increment=true",
                                          f"tip_filter.order={order}"])
            change = 100 * (s["K_normalised"][w] / base["K_normalised"][w] - 1)
            rows.append(dict(order=order, radius_spacings=radius,
                             alt_stress_10tc=at(s, "tip_alt_stress", 10),
                             alt_stress_kj_10tc=at(s, "tip_alt_stress_kj", 10),
                             max_change_K_percent=max_change(s, base),
                             K_change_least_percent=float(change.min()),
                             K_change_largest_percent=float(change.max()),
                             max_change_K_J_percent=max_change(s, base, "K_J_normalised"),
                             met=bool(at(s, "tip_alt_stress", 10) < 0.05
                                      and at(s, "tip_alt_stress_kj", 10) < 0.05
                                      and max_change(s, base) < 1.0),
                             wall_s=summary["wall_s"]))
    write_rows("tip_mode_order_scan.csv", rows)
    print("\n| order | R (Δx) | alt σ_yy 10 t_c, over K_J | K/K_untreated − 1 on [1.5, 3] t_c "
          "(least … largest) | max ΔK, ΔK_J | target met |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['order']} | {r['radius_spacings']:g} | {r['alt_stress_10tc']:.4f}, "
              f"{r['alt_stress_kj_10tc']:.4f} | {r['K_change_least_percent']:+.2f} … "
              f"{r['K_change_largest_percent']:+.2f} % | {r['max_change_K_percent']:.2f} %, "
              f"{r['max_change_K_J_percent']:.2f} % | {'yes' if r['met'] else 'no'} |")


def main():
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("order-scan",),
                    help="rerun one table only (with the untreated run it needs)")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="tsph-tip-")
    if args.only == "order-scan":
        base, _ = run_engine(os.path.join(tmp, "base"), ["output.snapshot_every=0"])
        order_scan(tmp, base)
        return 0
    series, rows, maps = {}, [], {}
    for name, sets in RUNS.items():
        out = os.path.join(tmp, str(len(series)))
        series[name], summary = run_engine(out, sets)
        snaps = sorted(f for f in os.listdir(os.path.join(out, "snapshots")) if f.startswith("real_"))
        maps[name] = highpass_map(os.path.join(out, "snapshots", snaps[-1]))
        rows.append((name, " ".join("--set " + s for s in sets), summary))
    base = series["untreated"]
    print("| run | alt σ_yy 3 t_c / 10 t_c | over K_J 3 / 10 t_c | alt opening 3 / 10 t_c | "
          "max ΔK, ΔK_J on [1.5, 3] t_c | error vs Freund K / K_J |")
    print("|---|---|---|---|---|---|")
    for name, sets, summary in rows:
        s = series[name]
        dk, dkj = max_change(s, base), max_change(s, base, "K_J_normalised")
        e = summary["errors"]
        print(f"| {name} (`{sets or 'none'}`) | {at(s, 'tip_alt_stress', 3):.4f} / "
              f"{at(s, 'tip_alt_stress', 10):.4f} | {at(s, 'tip_alt_stress_kj', 3):.4f} / "
              f"{at(s, 'tip_alt_stress_kj', 10):.4f} | {at(s, 'tip_alt_opening', 3):.3f} / "
              f"{at(s, 'tip_alt_opening', 10):.3f} | "
              f"{dk:.2f} %, {dkj:.2f} % | {e['K_normalised']:.3f} % / {e['K_J_normalised']:.3f} % |")

    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "tip_mode.csv"), "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(["run", "t_over_tc", "K_normalised", "K_J_normalised", "tip_alt_stress",
                     "tip_alt_opening", "near_tip_stress_normalised",
                     "tip_alt_stress_kj"])
        for name, s in series.items():
            for k in range(0, len(s["t_over_tc"]), 5):
                wr.writerow([name] + [f"{s[c][k]:.6g}" for c in
                                      ("t_over_tc", "K_normalised", "K_J_normalised",
                                       "tip_alt_stress", "tip_alt_opening",
                                       "near_tip_stress_normalised", "tip_alt_stress_kj")])
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.5))
    for name, s in series.items():
        late = s["t_over_tc"] >= 1.2  # before, σ_near is too small for a ratio
        line, = ax[0].plot(s["t_over_tc"][late], s["tip_alt_stress"][late], label=name)
        ax[0].plot(s["t_over_tc"][late], s["tip_alt_stress_kj"][late], ls="--",
                   color=line.get_color())
        ax[1].plot(s["t_over_tc"][late], s["tip_alt_opening"][late], label=name)
    ax[0].axhline(0.05, color="k", ls=":", label="target 0.05")
    ax[0].set(xlabel="t / t_c", ylabel="|A| / σ_near",
              title="alternating σ_yy: over the fit's σ_near (solid), over K_J's (dashed)",
              ylim=(0, 0.3))
    ax[1].set(xlabel="t / t_c", ylabel="|A| / RMS", title="alternating face opening velocity")
    ax[0].legend(fontsize=7)
    grid = maps["untreated"]
    lim = np.nanpercentile(np.abs(grid), 95)
    im = ax[2].imshow(grid, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim,
                      extent=(-6.5, 6.5, -0.5, 11.5))
    ax[2].set(xlabel="column from the tip (Δx)", ylabel="row (Δx)",
              title="untreated, 10 t_c: σ_yy − ½(left + right), MPa")
    fig.colorbar(im, ax=ax[2])
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "tip_mode.png"), dpi=110)
    print("wrote", os.path.join(OUT, "tip_mode.csv"), os.path.join(OUT, "tip_mode.png"))
    scan(tmp, base)
    order_scan(tmp, base)
    refinement(tmp)


if __name__ == "__main__":
    sys.exit(main())
