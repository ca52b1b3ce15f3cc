#!/usr/bin/env python3
"""Linear stability by eigenvalues: `./tsph study step-matrix [--out DIR]` (env TSPH_BUILD).

With fixed particles one step of the scheme is a linear map of the real particles' fields
(prescribed values set to zero), y = A x; $TSPH_BUILD/bench/tsph_step_matrix writes A
(bench/study/step_matrix.hpp). Its eigenvalues λ are the scheme's amplification factors on the
layout, boundaries included: a mode with |λ| > 1 grows by e^{γt}, γ = ln|λ| / Δt. The two Taylor
steps make A exactly quadratic in Δt, A = A₀ + Δt A₁ + Δt² A₂ (A₀ the boundary prescriptions, a
projection); three time steps separate A₁, whose restriction to A₀'s range is the semi-discrete
operator (the space discretisation alone, dx/dt = A₁x), whose eigenvalues μ would all be
imaginary (Re μ = 0) for an energy-conserving space discretisation.

1. The cantilever layout (cases/stability/cantilever.toml at 41 × 5, Δx = 0.05 m: its clamp and
   its outward free edges), κ × C: max |λ|, γ, the number of growing modes; Re μ of A₁.
2. The breathing disk of stability.md's small-Courant table (cases/stability/spinning_disk.toml,
   rings 5, its outward rim), κ = 1.4 and 1.8 × C, beside that table's verdicts.
3. The cantilever case itself (81 × 9, κ = 1.8, C = 0.8, fixed particles): the top mode, and its
   predicted growth against the long run's (the engine to the runaway guard, 60 s, the energy's
   growth rate where the mode dominates); the same at 41 × 5;
4. treatments tried on that mode (C, κ, both triangulations, stress filters over the beam):
   each one's top odd eigenvalue and 8 periods of the fixed-particle beam with it.

Writes DIR (default docs/results/stability/): step_matrix.csv, step_matrix.md, step_matrix.png.
"""
import argparse
import csv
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

import cantilever  # noqa: E402  (bench/studies/cantilever.py: its engine runs and period fit)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
CANTILEVER = os.path.join(ROOT, "cases", "stability", "cantilever.toml")
DISK = os.path.join(ROOT, "cases", "stability", "spinning_disk.toml")
SMALL_C = os.path.join(ROOT, "docs", "results", "stability", "small_courant_disk.csv")
ENV = dict(os.environ, OMP_NUM_THREADS="2", OMP_PROC_BIND="false")
GROWING = 1e-9  # |λ| > 1 + GROWING counts as growing (round-off of A's entries is ~1e-16)


def read_matrix(path):
    b = open(path, "rb").read()
    n, N, dim = np.frombuffer(b[:24], dtype=np.int64)
    dt, unit = np.frombuffer(b[24:40], dtype=np.float64)
    off = 40 + 8 * N * dim
    x = np.frombuffer(b[40:off], dtype=np.float64).reshape(N, dim)
    a = np.frombuffer(b[off:], dtype=np.float64).reshape(n, n)
    return dict(n=int(n), N=int(N), dim=int(dim), dt=float(dt), unit=float(unit), x=x, a=a)


def matrix(scene, sets, tmp, dt=None):
    path = os.path.join(tmp, "a.bin")
    cmd = [os.path.join(BUILD, "bench", "tsph_step_matrix"), scene, path]
    for s in sets:
        cmd += ["--set", s]
    if dt:
        cmd += ["--dt", repr(dt)]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    if p.returncode != 0:
        sys.exit(f"step-matrix study: {' '.join(cmd)} exited with {p.returncode}:\n{p.stderr}")
    return read_matrix(path)


def spectrum(m):
    lam = np.linalg.eigvals(m["a"])
    top = lam[np.argmax(np.abs(lam))]
    rho = float(abs(top))
    return dict(rho_minus_1=rho - 1, growth_per_s=math.log(rho) / m["dt"],
                growing=int(np.sum(np.abs(lam) > 1 + GROWING)),
                top_angle_per_step=float(abs(np.angle(top))))


def taylor_parts(ms):
    """A₀, A₁ from A at three time steps (A = A₀ + Δt A₁ + Δt² A₂ exactly)."""
    inv = np.linalg.inv(np.vander(np.array([m["dt"] for m in ms]), 3, increasing=True))
    return tuple(sum(inv[p, k] * ms[k]["a"] for k in range(3)) for p in (0, 1))


def semi_discrete(ms):
    """A = A₀ + Δt A₁ + Δt² A₂ from A at three steps. A₀ is the boundary prescriptions, a
    projection (A₀² = A₀: prescribed components zeroed, traction edges' σ_nn, σ_nt removed in
    their frame); the state after every step lies in its range, and A₁ maps into it. The
    semi-discrete operator is A₁ on that range: Qᵀ A₁ Q, Q an orthonormal basis of it."""
    a0, a1 = taylor_parts(ms)
    u, sv, _ = np.linalg.svd(a0)
    q = u[:, sv > 0.5]
    mu = np.linalg.eigvals(q.T @ a1 @ q)
    return dict(max_re_mu=float(mu.real.max()), max_abs_mu=float(np.abs(mu).max()),
                unstable_mu=int(np.sum(mu.real > 1e-9 * np.abs(mu).max())),
                projection_error=float(np.abs(a0 @ a0 - a0).max()))


def mirror_classes(m):
    """The state split by the mirror y → y_min + y_max − y (a symmetry of the rectangle's layout:
    the alternating diagonals map onto themselves; S v_y = −v_y, S σ_xy = −σ_xy, the other fields
    kept). A commutes with S, so its modes are even (S x = x) or odd (S x = −x). A bending
    motion is odd (v_y the same at mirror particles), and a run from it excites only odd modes.
    Returns, per class (+1, −1), the top eigenvalue and its eigenvector in the full state."""
    x, N, n = m["x"], m["N"], m["n"]
    y0, y1 = x[:, 1].min(), x[:, 1].max()
    where = {(round(a, 9), round(b, 9)): i for i, (a, b) in enumerate(x)}
    mirror = np.array([where[(round(a, 9), round(y0 + y1 - b, 9))] for a, b in x])
    cols = {1: [], -1: []}  # (x ± S x)/√2 over mirror pairs; on the mirror line the unit vector
    for f, sign in enumerate((1, -1, 1, 1, -1)):
        for i in range(N):
            j = mirror[i]
            if j < i:
                continue
            if j == i:
                cols[sign].append([(f * N + i, 1.0)])
                continue
            r = 1 / math.sqrt(2)
            cols[sign].append([(f * N + i, r), (f * N + j, r)])
            cols[-sign].append([(f * N + i, r), (f * N + j, -r)])
    basis = {}
    for cls, vs in cols.items():
        q = np.zeros((n, len(vs)))
        for k, entries in enumerate(vs):
            for row, val in entries:
                q[row, k] = val
        basis[cls] = q
    if np.abs(basis[1].T @ m["a"] @ basis[-1]).max() > 1e-12:
        sys.exit("step-matrix study: A does not keep the mirror classes apart")
    out = {}
    for cls in (1, -1):
        q = basis[cls]
        lam, vec = np.linalg.eig(q.T @ m["a"] @ q)
        k = int(np.argmax(np.abs(lam)))
        out[cls] = (complex(lam[k]), q @ vec[:, k])
    return out


def mode_shape(m, v):
    """A mode's share of each field (of |x|²), and its σ_xx across the beam (row means, scaled to
    a largest magnitude of 1)."""
    N = m["N"]
    share = {f: float(np.linalg.norm(v[i * N:(i + 1) * N]) ** 2)
             for i, f in enumerate(("vx", "vy", "sxx", "syy", "sxy"))}
    total = sum(share.values())
    x = m["x"]
    dy = np.min(np.diff(np.unique(np.round(x[:, 1], 12))))
    j = np.rint((x[:, 1] - x[:, 1].min()) / dy).astype(int)
    sxx = v[N * 2:N * 3]
    sxx = np.real(sxx * np.exp(-1j * np.angle(sxx[np.argmax(np.abs(sxx))])))
    rows = {}
    for jj, val in zip(j, sxx):
        rows.setdefault(int(jj), []).append(val)
    profile = np.array([np.mean(rows[k]) for k in sorted(rows)])
    return dict(share={f: s / total for f, s in share.items()},
                profile=profile / np.abs(profile).max())


def long_run(sets, tmp, label):
    """The case with fixed particles for 60 s (cantilever.run), and the growth rate of its
    energy where the mode dominates: E − E(0) from E(0) to 8 E(0) (the physical energy stays
    below E(0) with no work done) grows as e^{2γt}. The energy guard is raised to stop at
    10 E(0) (--energy-gain-stop 9), past the default 25 %, so that the mode is followed that far."""
    row, energy, _ = cantilever.run(label, CANTILEVER, ["effects=[]", "time.end_s=60.0",
                                                        "output.probe_every=1000",
                                                        "output.energy_every=100"] + sets, tmp,
                                    args=["--energy-gain-stop", "9"])
    t, e = energy["t"], energy["total"]
    sel = (e > 2 * e[0]) & (e < 9 * e[0])
    slope = np.polyfit(t[sel], np.log(e[sel] - e[0]), 1)[0] if sel.sum() > 3 else math.nan
    return dict(status=row["status"], stopped_s=row["simulated_s"],
                measured_growth_per_s=0.5 * slope, t=t, e=e)


def short_run(sets, tmp, label):
    """10 s (8 periods) of the case with fixed particles: E(10 s)/E(0) and the tip's period."""
    row, _, _ = cantilever.run(label, CANTILEVER, ["effects=[]", "output.probe_every=20",
                                                   "output.energy_every=400"] + sets, tmp)
    return dict(energy_10s=row["energy_change"] + 1, period_s=row["period_s"])


# Treatments tried on the case's odd mode (81 × 9): each scene setting, its top odd eigenvalue
# and what it does to 8 periods of the fixed-particle beam. The filters are [tip_filter] over the
# whole beam (centre mid-beam, radius 100 spacings: α = 0.65–1 × strength).
GLOBAL_FILTER = ["tip_filter.tip_m=[1.0,0.1]", "tip_filter.radius_spacings=100",
                 "tip_filter.strength=0.01", 'tip_filter.fields="stress"']
TREATMENTS = [("the case (κ = 1.8, C = 0.8)", []),
              ("C = 0.5", ["time.courant=0.5"]),
              ("κ = 1.4", ["kernel.support_ratio=1.4"]),
              ('both triangulations of each square (virtual.cocircular = "both")',
               ['virtual.cocircular="both"']),
              ("stress filter, strength 0.01, every step", GLOBAL_FILTER),
              ("filter of the stress's increment, strength 0.01", GLOBAL_FILTER +
               ["tip_filter.stress_increment=true"])]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "stability"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    start = time.time()
    rows = []
    kappas = (1.2, 1.4, 1.6, 1.8, 2.0, 2.4)
    courants = (0.2, 0.4, 0.6, 0.8)
    with tempfile.TemporaryDirectory() as tmp:
        strip = ["particles.count=[41,5]"]
        semi = {}
        for k in kappas:
            ms = {}
            for c in courants:
                m = matrix(CANTILEVER, strip + [f"kernel.support_ratio={k}", f"time.courant={c}"], tmp)
                ms[c] = m
                rows.append(dict(layout="cantilever 41x5", kappa=k, courant=c, dt_s=m["dt"],
                                 state=m["n"], **spectrum(m)))
            semi[k] = semi_discrete([ms[0.8], ms[0.6], ms[0.4]])
            for r in rows:
                if r["layout"] == "cantilever 41x5" and r["kappa"] == k:
                    r.update(semi[k])
        for k in (1.4, 1.8):
            for c in (0.1, 0.2, 0.3, 0.5, 0.8):
                m = matrix(DISK, ["particles.rings=5", f"kernel.support_ratio={k}",
                                  f"time.courant={c}"], tmp)
                rows.append(dict(layout="disk rings 5", kappa=k, courant=c, dt_s=m["dt"],
                                 state=m["n"], **spectrum(m)))
        mats = {"81x9": matrix(CANTILEVER, [], tmp), "41x5": matrix(CANTILEVER, strip, tmp)}
        classes = {k: mirror_classes(m) for k, m in mats.items()}
        runs = {"81x9": long_run([], tmp, "long81"), "41x5": long_run(strip, tmp, "long41")}
        treated = []
        for k, (label, sets) in enumerate(TREATMENTS):
            m = mats["81x9"] if not sets else matrix(CANTILEVER, sets, tmp)
            lam = classes["81x9"][-1][0] if not sets else mirror_classes(m)[-1][0]
            treated.append(dict(label=label, sets=" ".join(sets), lam=lam, dt=m["dt"],
                                **short_run(sets, tmp, f"short{k}")))
    gamma = {k: {c: math.log(abs(classes[k][c][0])) / mats[k]["dt"] for c in (1, -1)}
             for k in mats}
    predicted = {k: gamma[k][-1] for k in mats}  # the bending motion's class
    shapes = {k: {c: mode_shape(mats[k], classes[k][c][1]) for c in (1, -1)} for k in mats}
    for key, m in mats.items():
        rows.append(dict(layout=f"cantilever {key} (the case, fixed particles)", kappa=1.8,
                         courant=0.8, dt_s=m["dt"], state=m["n"],
                         growth_per_s_even=gamma[key][1], growth_per_s=gamma[key][-1],
                         measured_growth_per_s=runs[key]["measured_growth_per_s"],
                         stopped_s=runs[key]["stopped_s"], status=runs[key]["status"]))
    keys = list(dict.fromkeys(k for r in rows for k in r))  # every row's keys, first seen first
    with open(os.path.join(a.out, "step_matrix.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)

    # Figure: γ over κ × C (strip), the disk's γ against C, the long runs against the prediction.
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.6))
    strip_rows = [r for r in rows if r["layout"] == "cantilever 41x5"]
    g = np.array([[next(r["growth_per_s"] for r in strip_rows if r["kappa"] == k and r["courant"] == c)
                   for c in courants] for k in kappas])
    im = ax[0].imshow(np.maximum(g, 1e-4), origin="lower", aspect="auto", cmap="magma_r",
                      norm=matplotlib.colors.LogNorm(vmin=1e-3, vmax=max(g.max(), 1e-2)))
    ax[0].set_xticks(range(len(courants)), [str(c) for c in courants])
    ax[0].set_yticks(range(len(kappas)), [str(k) for k in kappas])
    for i in range(len(kappas)):
        for j in range(len(courants)):
            ax[0].text(j, i, f"{g[i, j]:.2g}" if g[i, j] > 0 else "≤ 0", ha="center", va="center",
                       fontsize=8, color="tab:blue")
    ax[0].set_xlabel("C")
    ax[0].set_ylabel("κ")
    ax[0].set_title("cantilever 41 × 5: growth rate γ of the top mode (1/s)")
    fig.colorbar(im, ax=ax[0])
    for k, mk in ((1.4, "o"), (1.8, "s")):
        d = [r for r in rows if r["layout"] == "disk rings 5" and r["kappa"] == k]
        ax[1].semilogy([r["courant"] for r in d], [max(r["growth_per_s"], 1e-4) for r in d],
                       mk + "-", label=f"κ = {k}")
    ax[1].set_xlabel("C")
    ax[1].set_ylabel("γ (1/s), floored at 1e-4")
    ax[1].set_title("breathing disk, rings 5 (stability.md's small-C table)")
    ax[1].legend()
    r = runs["81x9"]
    ok = r["e"] > r["e"][0]
    ax[2].semilogy(r["t"][ok], r["e"][ok] / r["e"][0] - 1, color="tab:red",
                   label="81 × 9 (the case): E/E(0) − 1")
    if ok.any():
        tt = np.array([r["t"][ok][-1] - 10, r["t"][ok][-1]])
        ax[2].semilogy(tt, (r["e"][ok][-1] / r["e"][0] - 1) * np.exp(2 * predicted["81x9"] * (tt - tt[-1])),
                       "k--", label=f"e^(2γt), γ = {predicted['81x9']:.3f}/s (top odd mode)")
    ax[2].semilogy(runs["41x5"]["t"], runs["41x5"]["e"] / runs["41x5"]["e"][0], color="tab:blue",
                   label="41 × 5: E/E(0) (no growing odd mode)")
    ax[2].set_xlabel("t (s)")
    ax[2].set_title("long runs, fixed particles, κ = 1.8, C = 0.8")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "step_matrix.png"), dpi=110)

    def row(layout, k, c):
        return next(r for r in rows if r["layout"] == layout and r["kappa"] == k and r["courant"] == c)

    lines = [
        "# Linear stability by eigenvalues: the step matrix (the long-run mode)", "",
        "`./tsph study step-matrix` (bench/studies/step_matrix.py; "
        f"{time.time() - start:.0f} s on this machine). With fixed particles one step is a linear map "
        "of the real particles' fields (every prescribed value set to zero), y = A x: "
        "`build/openmp/bench/tsph_step_matrix SCENE OUT.bin [--dt S] [--set k=v]` writes A "
        "(bench/study/step_matrix.hpp; column j = one `Solver::step` from the unit state e_j). "
        "Its eigenvalues λ are the scheme's amplification factors on that layout, boundaries "
        "included: a mode with |λ| > 1 grows as e^{γt}, γ = ln|λ|/Δt. The two Taylor steps make A "
        "exactly quadratic in Δt, A = A₀ + Δt A₁ + Δt² A₂, A₀ the boundary prescriptions (a projection; "
        "tests/test_step_matrix.cpp checks both), so three time steps give A₁, and A₁ on A₀'s range "
        "is the semi-discrete operator (space discretisation alone); an "
        "energy-conserving space discretisation would have all its eigenvalues μ on the imaginary "
        "axis.", "",
        "Figures: step_matrix.csv, step_matrix.png.", "",
        "![step matrix](step_matrix.png)", "",
        "## The cantilever case's long-run mode is a linear eigenmode of the scheme", "",
        "The rectangle's layout is symmetric under the mirror y → h − y (the alternating diagonals "
        "map onto themselves), so A's modes are even or odd under it (S v_y = −v_y, S σ_xy = −σ_xy, "
        "the other fields kept). The bending motion the case starts from is odd, and a run from it "
        "excites only odd modes (up to round-off). Each class's top eigenvalue:", "",
        "| layout (κ = 1.8, C = 0.8, fixed particles) | state size | top odd mode: \\|λ\\| − 1 per step, γ (1/s) "
        "| top even mode: \\|λ\\| − 1, γ | long run (60 s) | measured γ (1/s) | odd mode: share of σ_xx in \\|x\\|² | its σ_xx across the beam (row means, bottom to top) |",
        "|---|---|---|---|---|---|---|---|"]
    for key, m in mats.items():
        odd, even = classes[key][-1][0], classes[key][1][0]
        sh = shapes[key][-1]
        r = runs[key]
        run = (f"stopped by the guard at {r['stopped_s']:.2f} s" if r["status"] != "ok"
               else f"completes, E(60 s)/E(0) = {r['e'][-1] / r['e'][0]:.3f}")
        lines.append(f"| cantilever {key.replace('x', ' × ')} | {m['n']} | {abs(odd) - 1:.3e}, "
                     f"{gamma[key][-1]:.4f} | {abs(even) - 1:.3e}, {gamma[key][1]:.4f} | {run} | "
                     + (f"{r['measured_growth_per_s']:.4f}" if math.isfinite(r["measured_growth_per_s"])
                        else "—") + f" | {sh['share']['sxx']:.3f} | "
                     + " ".join(f"{v:+.2f}" for v in sh["profile"]) + " |")
    lines += [
        "",
        "Measured γ: half the slope of ln(E − E(0)) over the energy samples with 2 E(0) < E < 9 E(0), "
        "where the mode carries most of the energy (`tsph-engine run cases/stability/cantilever.toml "
        "--set 'effects=[]' --set time.end_s=60.0 --set output.energy_every=100`, and "
        "`--set 'particles.count=[41,5]'`). The odd mode is a stress pattern with almost no "
        "velocity: σ_xx varying across the beam and slowly along it. In the continuum any σ_xx(y) "
        "with σ_yy = σ_xy = 0 is in equilibrium (divergence free), a stress no motion sees; the "
        "discrete operators hold such patterns only approximately, and the scheme lets them grow.", "",
        "## Treatments tried on the odd mode (81 × 9)", "",
        "Each scene setting's top odd eigenvalue, and 8 periods (10 s) of the fixed-particle beam "
        "with it (`tsph-engine run cases/stability/cantilever.toml --set 'effects=[]' --set KEY=VALUE`). "
        "The filters are `[tip_filter]` over the whole beam (`tip_m = [1.0, 0.1]`, "
        "`radius_spacings = 100`: α from 0.65 to 1 × the strength).", "",
        "| setting | --set | top odd mode: \\|λ\\| − 1, γ (1/s) | E(10 s)/E(0) | period (s) |",
        "|---|---|---|---|---|"]
    for t in treated:
        lines.append(f"| {t['label']} | `{t['sets'] or '—'}` | {abs(t['lam']) - 1:.3e}, "
                     f"{math.log(abs(t['lam'])) / t['dt']:.4f} | {t['energy_10s']:.4f} | "
                     f"{t['period_s']:.5f} |")
    lines += [
        "",
        "The stress filter every step removes the growth (top odd |λ| − 1 = "
        f"{abs(treated[4]['lam']) - 1:.2e}) but smooths the bending stress too: "
        f"E(10 s)/E(0) = {treated[4]['energy_10s']:.3f}. Filtering each step's increment keeps the "
        f"motion ({treated[5]['energy_10s']:.4f}) and leaves the mode ({abs(treated[5]['lam']) - 1:.2e}). "
        f"κ = 1.4 has no growing odd mode ({abs(treated[2]['lam']) - 1:.2e}) and keeps "
        f"{treated[2]['energy_10s']:.3f} of the energy; C = 0.5 slows the growth to "
        f"γ = {math.log(abs(treated[1]['lam'])) / treated[1]['dt']:.3f} /s; both triangulations slow it "
        f"to {math.log(abs(treated[3]['lam'])) / treated[3]['dt']:.3f} /s, but the beam's energy then "
        f"grows, E(10 s)/E(0) = {treated[3]['energy_10s']:.4f}. None keeps the motion and "
        "removes the growth; the mode is left as measured.", "",
        "## κ × C on the cantilever layout (41 × 5, Δx = 0.05 m)", "",
        "| κ | C = " + " | C = ".join(str(c) for c in courants) + " | semi-discrete A₁: max Re μ (1/s), "
        "modes with Re μ > 0, max \\|μ\\| (1/s) |",
        "|---|" + "---|" * len(courants) + "---|"]
    for k in kappas:
        cells = []
        for c in courants:
            r = row("cantilever 41x5", k, c)
            cells.append(f"γ = {r['growth_per_s']:.3g} ({r['growing']})" if r["growing"] else
                         f"none (\\|λ\\| ≤ 1 + {GROWING:g})")
        s = semi[k]
        lines.append(f"| {k} | " + " | ".join(cells) +
                     f" | {s['max_re_mu']:.3g}, {s['unstable_mu']}, {s['max_abs_mu']:.3g} |")
    lines += [
        "",
        "Each cell: γ of the top mode (1/s) and, in brackets, the number of modes with \\|λ\\| > 1.",
        "", "## The breathing disk of the small-Courant table (rings 5)", "",
        "| κ | " + " | ".join(f"C = {c}" for c in (0.1, 0.2, 0.3, 0.5, 0.8)) + " |",
        "|---|---|---|---|---|---|"]
    verdict = {}
    if os.path.exists(SMALL_C):
        with open(SMALL_C) as f:
            for r in csv.DictReader(f):
                if r["effects"] == "fixed":
                    v = ("stable" if r["stable"] == "1" else
                         f"runaway at step {r['failed_at_step']}" if int(r["failed_at_step"]) > 0
                         else f"regrows ({float(r['regrowth']):.3g} × its minimum)")
                    verdict[(float(r["kappa"]), float(r["courant"]))] = v
    for k in (1.4, 1.8):
        cells = []
        for c in (0.1, 0.2, 0.3, 0.5, 0.8):
            r = row("disk rings 5", k, c)
            v = verdict.get((k, c), "")
            g_ = f"γ = {r['growth_per_s']:.3g} ({r['growing']})" if r["growing"] else "none"
            cells.append(g_ + (f"; run: {v}" if v else ""))
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    lines += ["", "“run:” the verdict of stability.md's small-Courant table (fixed particles, 0.314 s)."]
    with open(os.path.join(a.out, "step_matrix.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"step-matrix study: {time.time() - start:.0f} s -> {a.out}/step_matrix.{{csv,md,png}}")


if __name__ == "__main__":
    main()
