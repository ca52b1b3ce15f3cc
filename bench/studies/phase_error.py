#!/usr/bin/env python3
"""Phase (wave-speed) error per support ratio and particles per wavelength:
`./tsph study phase-error [--out DIR]` (env TSPH_BUILD; about 4 min on 2 cores).

With fixed particles one step is y = A x and A = A₀ + Δt A₁ + Δt² A₂ exactly
(bench/studies/step_matrix.py, semi_discrete.py): A₁ on A₀'s range is the space discretisation
alone (dx/dt = A₁ x), A the full scheme at its Δt. For a standing wave whose exact shape is known
on a bounded layout, the eigenvalue whose eigenspace lies closest to that shape (the largest
overlap: cos² of the principal angle to the span of the exact velocity and stress shapes) gives
the discrete angular frequency ω_h: |Im μ| for an eigenvalue μ of A₁ (semi-discrete, Δt → 0),
and |arg λ| / Δt for an eigenvalue λ of A. The phase error is ω_h/ω − 1: negative, the discrete
wave is slower than the exact one (it lags). An overlap below OVERLAP_OK means the wave is split
between several eigenmodes; such figures are marked and left out of the orders.

Standing waves (λ = 1 m the wavelength, k half-waves on a length L = kλ/2, ppw = λ/Δx):
- 1D P: a bar with v = 0 at both ends, v = sin(kπx/L), ω = c kπ/L, c = √(E/ρ); L = 2λ (k = 4),
  and L = λ/2 (k = 1) to show how much the ends add.
- 2D P: a plane-strain rectangle of 7 rows on rollers all round (v_n = 0, σ_nt = 0),
  v_x = sin(kπx/L) uniform in y, ω = c_d kπ/L; L = λ (k = 2), and L = 2λ at ppw 10 and 20.
- 2D S: the same rectangle with v_y = 0, σ_xx = 0 on the x-edges and v_x = 0, σ_yy = 0 on the
  y-edges, v_y = sin(kπx/L), ω = c_s kπ/L, c_s = √(μ/ρ); the exact S mode has σ_xx = σ_yy = 0
  everywhere, so both prescriptions are exact for it.
2D layouts: triangle centroids with alternating diagonals (the default) and both triangulations
of each square (virtual.cocircular = "both").

The three matrices per case are taken at C = 0.8, 0.4 and 0.2 (C = c_d Δt/Δx in 2D, so the S
wave's own Courant number is c_s/c_d times it); A is reported at C = 0.8 and 0.4. A cross-check
runs the 2D P standing wave at κ = 2.4, 20 ppw with tsph-engine run for 20 periods and fits the
period at a probe.

Writes DIR (default docs/results/stability/): phase_error.csv, phase_error.md.
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.linalg

import step_matrix  # noqa: E402  (bench/studies/step_matrix.py: the step matrix of a scene)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
EXE = os.path.join(BUILD, "bench", "tsph_step_matrix")
ENGINE = os.path.join(BUILD, "engine", "tsph-engine")
# One engine thread: the study shares a small machine, and the matrices are small.
ENV = dict(os.environ, OMP_NUM_THREADS="1", OMP_PROC_BIND="false")
step_matrix.ENV = ENV

KAPPAS_1D = (1.2, 1.4, 1.6, 1.8, 2.0, 2.4, 3.0)  # the 1D range with a measured stable C
KAPPAS_2D = (1.2, 1.4, 1.6, 1.8, 2.0, 2.4)
PPW_1D = (10, 20, 40, 80)
PPW_2D = (10, 20, 40)
COURANTS = (0.8, 0.4, 0.2)  # the three steps that separate A₀, A₁, A₂; A reported at the first two
REPORTED_C = COURANTS[:2]
ROWS = 7  # rows of the 2D rectangle: the middle one 3 spacings from the edges, past κ = 2.4
DENSE_MAX = 400  # states up to this size: the full eigen-decomposition; above: ritz_pairs
OVERLAP_OK = 0.95  # below: the mode found is mixed with another one, and its figure is marked

BAR = dict(E=80e6, rho=2000.0)  # c = 200 m/s
PLANE = dict(E=80e6, nu=0.25, rho=2000.0)  # λ_L = μ = 32 MPa: c_d = 219.09 m/s, c_s = 126.49 m/s
LAME = PLANE["E"] * PLANE["nu"] / ((1 + PLANE["nu"]) * (1 - 2 * PLANE["nu"]))
SHEAR = PLANE["E"] / (2 * (1 + PLANE["nu"]))
SPEED = {"bar": math.sqrt(BAR["E"] / BAR["rho"]),
         "P": math.sqrt((LAME + 2 * SHEAR) / PLANE["rho"]), "S": math.sqrt(SHEAR / PLANE["rho"])}

# (case, dimension, wave, layout, half-waves k, κ values, ppw values)
CASES = [("1D P", 1, "P", "line", 4, KAPPAS_1D, PPW_1D),
         ("1D P, L = λ/2", 1, "P", "line", 1, KAPPAS_1D, PPW_1D),
         ("2D P", 2, "P", "alternate", 2, KAPPAS_2D, PPW_2D),
         ("2D S", 2, "S", "alternate", 2, KAPPAS_2D, PPW_2D),
         ("2D P, both", 2, "P", "both", 2, KAPPAS_2D, PPW_2D),
         ("2D S, both", 2, "S", "both", 2, KAPPAS_2D, PPW_2D),
         ("2D P, L = 2λ", 2, "P", "alternate", 4, KAPPAS_2D, PPW_2D[:2]),
         ("2D S, L = 2λ", 2, "S", "alternate", 4, KAPPAS_2D, PPW_2D[:2])]
CROSS = dict(case="2D P", kappa=2.4, ppw=20, periods=20)


def scene_text(dim, wave, layout, k, ppw):
    """The standing wave's layout and prescriptions (wavelength 1 m, L = k/2 m), C = 0.8."""
    L = k / 2
    nx = int(round(ppw * L)) + 1
    head = 'title = "phase error: {} {} wave, {} half-waves, {} ppw"\neffects = []\n'.format(
        f"{dim}D", wave, k, ppw)
    if dim == 1:
        s = head + (f"[material]\nmodel = \"bar\"\nyoungs_modulus_Pa = {BAR['E']!r}\n"
                    f"density_kg_m3 = {BAR['rho']!r}\n"
                    f"[particles]\nshape = \"line\"\norigin_m = [0.0]\nsize_m = [{L!r}]\n"
                    f"count = [{nx}]\n")
    else:
        h = (ROWS - 1) / ppw  # square lattice: Δy = Δx
        s = head + (f"[material]\nmodel = \"plane-strain\"\nyoungs_modulus_Pa = {PLANE['E']!r}\n"
                    f"poisson_ratio = {PLANE['nu']!r}\ndensity_kg_m3 = {PLANE['rho']!r}\n"
                    f"[particles]\nshape = \"rectangle\"\norigin_m = [0.0, 0.0]\n"
                    f"size_m = [{L!r}, {h!r}]\ncount = [{nx}, {ROWS}]\n"
                    f"[virtual]\ncocircular = \"{layout}\"\n")
    s += f"[kernel]\nsupport_ratio = 1.4\n[time]\ncourant = {COURANTS[0]}\nend_s = 1.0\n"
    if dim == 1:
        for name, x in (("left", 0.0), ("right", L)):
            s += f'[[boundary]]\nname = "{name}"\nwhere = {{ x_m = {x!r} }}\nvelocity_x = 0.0\n'
        return s
    for name, where, axis in (("left", "x_m = 0.0", "x"), ("right", f"x_m = {L!r}", "x"),
                              ("bottom", "y_m = 0.0", "y"), ("top", f"y_m = {h!r}", "y")):
        s += f'[[boundary]]\nname = "{name}"\nwhere = {{ {where} }}\n'
        if wave == "P":  # rollers: the normal velocity and the shear stress
            s += f"velocity_{axis} = 0.0\nstress_xy = 0.0\n"
        elif axis == "x":  # S: the velocity along the edge and the normal stress, both 0 exactly
            s += "velocity_y = 0.0\nstress_xx = 0.0\n"
        else:
            s += "velocity_x = 0.0\nstress_yy = 0.0\n"
    return s


def mode_shapes(m, dim, wave):
    """The exact standing wave's two real shapes over the state (step_matrix.hpp's order): the
    velocity (at cos ωt) and the stress (at sin ωt, in units of ρc); its eigenvectors ±iω span
    exactly these two."""
    N, x = m["N"], m["x"][:, 0]
    kx = 2 * math.pi  # 2π/λ, λ = 1 m: k half-waves on L = k/2
    s = np.zeros((m["n"], 2))
    if dim == 1:
        s[:N, 0], s[N:, 1] = np.sin(kx * x), np.cos(kx * x)
    elif wave == "P":  # uniaxial strain: σ_yy = λ_L/(λ_L + 2μ) σ_xx
        s[:N, 0] = np.sin(kx * x)
        s[2 * N:3 * N, 1] = np.cos(kx * x)
        s[3 * N:4 * N, 1] = LAME / (LAME + 2 * SHEAR) * np.cos(kx * x)
    else:  # shear: v_y and σ_xy only
        s[N:2 * N, 0], s[4 * N:, 1] = np.sin(kx * x), np.cos(kx * x)
    return s


def ritz_pairs(mat, start, target, size):
    """Eigenpairs of `mat` near `target` without the full decomposition: Rayleigh–Ritz on the
    block Krylov space of (mat − target)⁻¹ from `start` (the exact shapes) and two random
    vectors, `size` vectors in all. Returns the Ritz values, vectors (unit norm) and residuals
    |mat y − θ y| / |target|; only small residuals are eigenpairs."""
    n = mat.shape[0]
    lu = scipy.linalg.lu_factor(mat - target * np.eye(n))
    rng = np.random.default_rng(1)
    q = np.linalg.qr(np.c_[start, rng.standard_normal((n, 2))].astype(complex))[0]
    block = q
    while q.shape[1] < size:
        w = scipy.linalg.lu_solve(lu, block)
        w /= np.linalg.norm(w, axis=0)
        for _ in range(2):  # twice: one Gram–Schmidt pass against the basis is not enough
            w -= q @ (q.conj().T @ w)
        # Keep only the new directions: a block that has (nearly) run into an invariant
        # subspace leaves round-off, which normalised would spoil the basis's orthogonality.
        u, sv, _ = np.linalg.svd(w, full_matrices=False)
        block = u[:, sv > 1e-8]
        if block.shape[1] == 0:  # an invariant subspace: go on from fresh random directions
            block = rng.standard_normal((n, 2)).astype(complex)
            block -= q @ (q.conj().T @ block)
            block = np.linalg.qr(block)[0]
        block -= q @ (q.conj().T @ block)
        block = np.linalg.qr(block)[0]
        q = np.hstack([q, block])
    theta, y = np.linalg.eig(q.conj().T @ (mat @ q))
    vec = q @ y
    return theta, vec, np.linalg.norm(mat @ vec - vec * theta, axis=0) / abs(target)


def closest_mode(mat, shapes, target, dense):
    """The eigenvalue of `mat` whose eigenspace lies closest to span(shapes): the largest
    cos² of the principal angle between the two (the overlap). Eigenvalues within 1e-7 |target|
    of each other count as one eigenspace, since the semi-discrete operator at compact κ has a
    smooth mode and its period-2Δx twin at one frequency (the 2Δx-wide central difference).
    Dense: every eigenvalue. Else converged Ritz pairs (residual < 1e-8), the Krylov space
    enlarged while the best of them overlaps less than OVERLAP_OK. Returns the eigenvalue, the
    overlap, the eigenspace's dimension and the residual."""
    qs = np.linalg.qr(shapes)[0]
    if dense:
        w, v = np.linalg.eig(mat)
        cands = [(w, v, np.zeros(len(w)))]
    else:
        cands = (ritz_pairs(mat, shapes, target, size) for size in (120, 360))
    for w, v, res in cands:
        ok = res < 1e-8
        w, v, res = w[ok], v[:, ok], res[ok]
        best = (-1.0, 0, 0)
        for j in range(len(w)):
            same = np.abs(w - w[j]) <= 1e-7 * abs(target)
            qc = np.linalg.qr(v[:, same])[0]
            ov = float(np.linalg.svd(qs.T @ qc, compute_uv=False)[0] ** 2)
            if ov > best[0] + 1e-12:
                best = (ov, j, int(same.sum()))
        if best[0] >= OVERLAP_OK:
            break
    ov, j, mult = best
    if ov < 0:
        return complex("nan"), 0.0, 0, math.nan
    return complex(w[j]), ov, mult, float(res[j])


def analyse(case, dim, wave, layout, k, kappa, ppw, tmp, dense=None):
    """Phase errors of one case: the semi-discrete operator and the step at REPORTED_C."""
    path = os.path.join(tmp, "scene.toml")
    with open(path, "w") as f:
        f.write(scene_text(dim, wave, layout, k, ppw))
    sets = [f"kernel.support_ratio={kappa}"]
    m = step_matrix.matrix(path, sets, tmp)
    dx = 1.0 / ppw
    c_dt = COURANTS[0] * dx / m["dt"]  # the engine's Courant speed, from its own Δt
    c_step = SPEED["bar"] if dim == 1 else SPEED["P"]
    if abs(c_dt / c_step - 1) > 1e-9:
        sys.exit(f"phase-error study: the engine's wave speed {c_dt} is not {c_step}")
    ms = [m] + [step_matrix.matrix(path, sets, tmp, m["dt"] * c / COURANTS[0])
                for c in COURANTS[1:]]
    a0, a1 = step_matrix.taylor_parts(ms)
    # A₀ is a projection; with edges along the axes it is diagonal (prescribed components
    # zeroed), and A₀'s range is the unprescribed components: no SVD needed.
    d = np.diag(a0)
    if np.abs(a0 - np.diag(d)).max() > 1e-9 or np.abs(d * (1 - d)).max() > 1e-9:
        sys.exit("phase-error study: A₀ is not a diagonal projection")
    keep = d > 0.5
    shapes = mode_shapes(m, dim, wave)[keep]
    c = SPEED["bar"] if dim == 1 else SPEED[wave]
    omega = c * 2 * math.pi  # c kπ/L with L = kλ/2, λ = 1 m
    if dense is None:
        dense = int(keep.sum()) <= DENSE_MAX
    sub = np.ix_(keep, keep)
    mu, ov, mult, res = closest_mode(a1[sub], shapes, 1j * omega, dense)
    r = dict(case=case, dim=dim, wave=wave, layout=layout, half_waves=k, length_m=k / 2,
             rows=ROWS if dim == 2 else 1, kappa=kappa, ppw=ppw, dx_m=dx, state=m["n"],
             solver="dense" if dense else "krylov", omega_exact=omega,
             semi_phase_error=abs(mu.imag) / omega - 1, semi_re_over_im=mu.real / abs(mu.imag),
             semi_overlap=ov, semi_multiplicity=mult, semi_residual=res)
    for cn, q in zip(REPORTED_C, ms):
        lam, ov, mult, res = closest_mode(q["a"][sub], shapes, np.exp(1j * omega * q["dt"]), dense)
        w = abs(np.angle(lam)) / q["dt"]
        tag = f"c{int(round(cn * 10)):02d}"
        r.update({f"{tag}_dt_s": q["dt"], f"{tag}_phase_error": w / omega - 1,
                  f"{tag}_amp_per_period": abs(lam) ** (2 * math.pi / (w * q["dt"])) - 1,
                  f"{tag}_overlap": ov, f"{tag}_residual": res})
    return r


def cross_check(tmp, predicted):
    """The 2D P standing wave run by tsph-engine from v_x = 0.01 sin(kπx/L), σ = 0 (exactly the
    mode's shape at t = 0), for CROSS["periods"] exact periods; v_x at the antinode x = L/4
    fitted by a sin ωt + b cos ωt + c, ω by golden section around the exact ω."""
    k, ppw = 2, CROSS["ppw"]
    L = k / 2
    omega = SPEED["P"] * 2 * math.pi
    text = scene_text(2, "P", "alternate", k, ppw)
    text = text.replace("end_s = 1.0", f"end_s = {CROSS['periods'] * 2 * math.pi / omega!r}")
    text += (f"[initial]\nvelocity_x = {{ sine = 0.01, wavenumber_rad_m = [{k * math.pi / L!r}, 0.0] }}\n"
             f"[[probe]]\nname = \"antinode\"\nat_m = [{L / 4!r}, {(ROWS - 1) / ppw / 2!r}]\n"
             "[output]\nprobe_every = 1\nenergy_every = 0\nsnapshot_every = 0\nprogress = false\n")
    path, out = os.path.join(tmp, "cross.toml"), os.path.join(tmp, "cross")
    with open(path, "w") as f:
        f.write(text)
    cmd = [ENGINE, "run", path, "--out", out, "--set", f"kernel.support_ratio={CROSS['kappa']}"]
    t0 = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    if p.returncode != 0:
        sys.exit(f"phase-error study: {' '.join(cmd)} exited with {p.returncode}:\n{p.stderr}")
    wall = time.time() - t0
    with open(os.path.join(out, "probes.csv")) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    v = np.array([float(r["antinode.velocity_x"]) for r in rows])

    def residual(w):
        a = np.c_[np.sin(w * t), np.cos(w * t), np.ones_like(t)]
        return float(np.sum((a @ np.linalg.lstsq(a, v, rcond=None)[0] - v) ** 2))

    lo, hi = 0.9 * omega, 1.02 * omega
    g = 0.5 * (math.sqrt(5) - 1)
    for _ in range(80):
        a_, b_ = hi - g * (hi - lo), lo + g * (hi - lo)
        if residual(a_) < residual(b_):
            hi = b_
        else:
            lo = a_
    w = 0.5 * (lo + hi)
    # The amplitude over the first and the last quarter of the run: the mode's growth per period.
    amp = []
    for part in (t <= t[-1] / 4, t >= 3 * t[-1] / 4):
        a = np.c_[np.sin(w * t[part]), np.cos(w * t[part]), np.ones(part.sum())]
        coef = np.linalg.lstsq(a, v[part], rcond=None)[0]
        amp.append(math.hypot(coef[0], coef[1]))
    growth = (amp[1] / amp[0]) ** (1 / (0.75 * CROSS["periods"])) - 1
    return dict(case="engine run (2D P)", dim=2, wave="P", layout="alternate", half_waves=k,
                length_m=L, rows=ROWS, kappa=CROSS["kappa"], ppw=ppw, dx_m=1.0 / ppw,
                omega_exact=omega, c08_phase_error=w / omega - 1, c08_amp_per_period=growth,
                run_periods=CROSS["periods"],
                run_samples=len(t), run_wall_s=wall, run_period_s=2 * math.pi / w,
                matrix_period_s=2 * math.pi / (omega * (1 + predicted)),
                exact_period_s=2 * math.pi / omega,
                run_fit_rms=math.sqrt(residual(w) / len(t)) / np.abs(v).max())


def slope(ppws, errs):
    """The observed order: −(slope of log|error| against log ppw), by least squares over all the
    points and between the two finest; None with fewer than two points or where the error
    changes sign (no power law)."""
    e = np.array(errs)
    if len(e) < 2 or np.any(e == 0) or (np.any(e > 0) and np.any(e < 0)):
        return None, None
    lp, le = np.log(np.array(ppws, dtype=float)), np.log(np.abs(e))
    return float(-np.polyfit(lp, le, 1)[0]), float(-(le[-1] - le[-2]) / (lp[-1] - lp[-2]))


def good(r, tag):
    """The mode found for scheme `tag` (semi, c08, c04) is the standing wave, not a mixture."""
    return r[f"{tag}_overlap"] >= OVERLAP_OK


def order(rows, case, kappa, tag):
    """The observed order of one row of a table, over its unmarked cells."""
    sel = sorted((r for r in rows if r["case"] == case and r["kappa"] == kappa and good(r, tag)),
                 key=lambda r: r["ppw"])
    return slope([r["ppw"] for r in sel], [r[f"{tag}_phase_error"] for r in sel])


def pct(v):
    return f"{100 * v:+.3g}"


def table(rows, case, tag):
    """Rows κ, columns ppw: the phase error in %, and the observed order."""
    sel = [r for r in rows if r["case"] == case]
    kappas = sorted({r["kappa"] for r in sel})
    ppws = sorted({r["ppw"] for r in sel})
    out = ["| κ | " + " | ".join(f"ppw {p}" for p in ppws) + " | order: fit (finest pair) |",
           "|---|" + "---|" * (len(ppws) + 1)]
    for kap in kappas:
        cells = []
        for p in ppws:
            r = next(q for q in sel if q["kappa"] == kap and q["ppw"] == p)
            cells.append(pct(r[f"{tag}_phase_error"]) + ("" if good(r, tag) else " *"))
        fit, last = order(rows, case, kap, tag)
        o = f"{fit:.2f} ({last:.2f})" if fit is not None else "–"
        out.append(f"| {kap} | " + " | ".join(cells) + f" | {o} |")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "stability"))
    a = ap.parse_args()
    for exe in (EXE, ENGINE):
        if not os.path.exists(exe):
            sys.exit(f"no {exe} (set TSPH_BUILD)")
    os.makedirs(a.out, exist_ok=True)
    start = time.time()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case, dim, wave, layout, k, kappas, ppws in CASES:
            for kap in kappas:
                for p in ppws:
                    rows.append(analyse(case, dim, wave, layout, k, kap, p, tmp))
                    r = rows[-1]
                    print(f"{case} κ = {kap} ppw {p}: semi {pct(r['semi_phase_error'])} %, "
                          f"C = 0.8 {pct(r['c08_phase_error'])} % ({r['solver']}, overlaps "
                          f"{r['semi_overlap']:.3f}, {r['c08_overlap']:.3f})", flush=True)
        # The Krylov solve against the full eigen-decomposition, on a case where the mode lies
        # among many others (S, L = 2λ, ppw 10: the semi-discrete eigenvalue is 6 % off).
        check = dict(case="2D S, L = 2λ", kappa=1.4, ppw=10)
        ref = next(r for r in rows if all(r[q] == v for q, v in check.items()))
        full = analyse(check["case"], 2, "S", "alternate", 4, check["kappa"], check["ppw"], tmp,
                       dense=True)
        solver_check = dict(check, state=ref["state"], solver=ref["solver"],
                            diff=max(abs(full[f"{t}_phase_error"] - ref[f"{t}_phase_error"])
                                     for t in ("semi", "c08", "c04")))
        predicted = next(r for r in rows if r["case"] == CROSS["case"] and r["kappa"] == CROSS["kappa"]
                         and r["ppw"] == CROSS["ppw"])
        cross = cross_check(tmp, predicted["c08_phase_error"])
    rows.append(cross)
    elapsed = time.time() - start
    keys = list(dict.fromkeys(q for r in rows for q in r))
    with open(os.path.join(a.out, "phase_error.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    write_page(a.out, rows, elapsed, solver_check, cross)


def write_page(out, rows, elapsed, solver_check, cross):
    mat = [r for r in rows if "semi_phase_error" in r]
    ok = {t: [r for r in mat if good(r, t)] for t in ("semi", "c08", "c04")}

    def get(case, kap, p, key):
        return next(r[key] for r in mat if r["case"] == case and r["kappa"] == kap and r["ppw"] == p)

    L = ["# Phase error: the scheme's wave speed per support ratio and particles per wavelength", "",
         f"`./tsph study phase-error` (bench/studies/phase_error.py; {elapsed:.0f} s on this "
         "machine, one engine thread; phase_error.csv). With fixed particles one step is y = A x "
         "and A = A₀ + Δt A₁ + Δt² A₂ exactly (step_matrix.md, semi_discrete.md); three time steps "
         "(C = 0.8, 0.4, 0.2) separate A₁, the space discretisation alone. For a standing wave "
         "whose exact shape is known on a bounded layout, the eigenvalue whose eigenspace lies "
         "closest to that shape gives the discrete angular frequency ω_h: |Im μ| for an "
         "eigenvalue μ of A₁ on A₀'s range (semi-discrete, Δt → 0), |arg λ|/Δt for an eigenvalue "
         "λ of A (the full scheme at its Courant number). Closest: the largest overlap, cos² of "
         "the principal angle between the eigenspace and the span of the exact velocity and "
         "stress shapes. **Phase error = ω_h/ω − 1, in %: negative, the discrete wave is slower "
         "than the exact one (it lags); positive, it leads.**", "",
         "Standing waves (wavelength λ = 1 m, ppw = λ/Δx, k half-waves on L = kλ/2):", "",
         f"- **1D P**: a bar (E = 80 MPa, ρ = 2000 kg/m³, c = {SPEED['bar']:.0f} m/s) with v = 0 "
         "at both ends, v = sin(kπx/L), ω = ckπ/L; L = 2λ (k = 4: four half-waves, so the ends "
         "weigh less), and L = λ/2 (k = 1) to show what the ends add.",
         f"- **2D P**: a plane-strain rectangle (E = 80 MPa, ν = 0.25, ρ = 2000 kg/m³: "
         f"c_d = {SPEED['P']:.2f} m/s, c_s = {SPEED['S']:.2f} m/s) of {ROWS} rows (Δy = Δx) on "
         "rollers all round (v_n = 0, σ_nt = 0), v_x = sin(kπx/L) uniform in y (uniaxial "
         "strain, σ_yy = λ_L/(λ_L + 2μ) σ_xx), ω = c_d kπ/L; L = λ (k = 2), and L = 2λ (k = 4) "
         "at ppw 10 and 20.",
         "- **2D S**: the same rectangle with v_y = 0, σ_xx = 0 on the x-edges and v_x = 0, "
         "σ_yy = 0 on the y-edges (each edge holds one component of each pair, which the engine "
         "accepts), v_y = sin(kπx/L), σ_xy ∝ cos(kπx/L), ω = c_s kπ/L. The exact S mode has "
         "σ_xx = σ_yy = 0 everywhere, so these prescriptions are exact for it.",
         "- 2D layouts: triangle centroids with alternating diagonals (the default, "
         "`virtual.cocircular = \"alternate\"`) and both triangulations of each square "
         "(`\"both\"`).",
         "- The Courant number is the engine's, C = c Δt/Δx with c = c_d in 2D (the time step "
         f"is checked to give the speeds above): at C = 0.8 the S wave runs at "
         f"c_s Δt/Δx = {0.8 * SPEED['S'] / SPEED['P']:.2f}.", "",
         f"States of more than {DENSE_MAX} unknowns use Rayleigh–Ritz on a block Krylov space of "
         "(M − σ)⁻¹ (σ the exact eigenvalue, the exact shapes its start; only Ritz pairs with a "
         "residual below 1e-8 |σ|) in place of the full decomposition; on "
         f"{solver_check['case']}, κ = {solver_check['kappa']}, ppw {solver_check['ppw']} "
         f"({solver_check['state']} unknowns) the two agree to {solver_check['diff']:.1e} in the "
         f"phase error. **A cell marked * has an overlap below {OVERLAP_OK}**: there the "
         "standing wave is split between two or more eigenmodes of nearly its frequency (another "
         "mode of the layout, or a spurious one), and the figure is that of the closest one, not "
         "the wave's; such cells are left out of the orders and of the list at the end.", ""]
    sections = [("1D P (bar, L = 2λ)", "1D P"), ("2D P (alternating diagonals, L = λ)", "2D P"),
                ("2D S (alternating diagonals, L = λ)", "2D S"),
                ("2D P, both triangulations", "2D P, both"),
                ("2D S, both triangulations", "2D S, both"),
                ("1D P on a bar of L = λ/2", "1D P, L = λ/2"),
                ("2D P, L = 2λ", "2D P, L = 2λ"), ("2D S, L = 2λ", "2D S, L = 2λ")]
    for title, case in sections:
        L += [f"## {title}", ""]
        for label, tag in (("semi-discrete (A₁)", "semi"), ("C = 0.8", "c08"), ("C = 0.4", "c04")):
            L += [f"{label}, phase error (%):", ""] + table(mat, case, tag) + [""]
    L += ["Order: −(slope of log|phase error| against log ppw) over the row's unmarked cells, by "
          "least squares, and between its two finest in brackets.", "",
          "## Cross-check by a run", "",
          f"`tsph-engine run` of the 2D P standing wave at κ = {cross['kappa']}, {cross['ppw']} "
          f"ppw, C = 0.8 (the layout above, `[initial] velocity_x = {{ sine = 0.01, "
          f"wavenumber_rad_m = [{2 * math.pi:.6f}, 0.0] }}`, σ = 0: the mode's shape at t = 0), "
          f"for {cross['run_periods']} exact periods ({cross['run_samples']} probe samples, "
          f"{cross['run_wall_s']:.1f} s); the period fitted to v_x at the antinode x = L/4 "
          "(least squares a sin ωt + b cos ωt + c, ω by golden section):", "",
          "| | period (ms) | phase error (%) |", "|---|---|---|",
          f"| exact, λ/c_d | {1e3 * cross['exact_period_s']:.5f} | 0 |",
          f"| step matrix, C = 0.8 | {1e3 * cross['matrix_period_s']:.5f} | "
          f"{100 * (cross['exact_period_s'] / cross['matrix_period_s'] - 1):+.4f} |",
          f"| engine run | {1e3 * cross['run_period_s']:.5f} | "
          f"{100 * cross['c08_phase_error']:+.4f} |", "",
          f"The fit's rms residual is {cross['run_fit_rms']:.1e} of the largest |v_x| (other "
          "modes the start excites, and the mode's change of amplitude). The amplitude fitted "
          "over the first and the last quarter of the run changes by "
          f"{100 * cross['c08_amp_per_period']:+.3f} % per period; the step matrix's eigenvalue "
          f"gives {100 * get(CROSS['case'], CROSS['kappa'], CROSS['ppw'], 'c08_amp_per_period'):+.3f} %.",
          ""]

    # What it shows: every figure below comes from the rows above (unmarked cells only).
    sh = []
    k12 = [r for r in mat if r["case"] == "1D P" and r["kappa"] == 1.2]
    th = [2 * math.pi / r["ppw"] for r in k12]
    cd = max(abs(r["semi_phase_error"] - (math.sin(t) / t - 1)) for r, t in zip(k12, th))

    def lw(t, c):  # two-step Lax–Wendroff (method.md §7.2): arg G / (Cθ) − 1
        return math.atan2(c * math.sin(t), 1 - c * c * (1 - math.cos(t))) / (c * t) - 1
    dlw = max(abs(r["c08_phase_error"] - lw(t, 0.8)) for r, t in zip(k12, th))
    fit, last = order(mat, "1D P", 1.2, "semi")
    fit8, last8 = order(mat, "1D P", 1.2, "c08")
    sh.append(f"- Check against the known: in 1D at κ = 1.2 (compact coupling) the semi-discrete "
              f"phase error is the 2Δx-wide central difference's sin θ/θ − 1 (θ = 2π/ppw) to "
              f"{cd:.1e}, and the step at C = 0.8 is two-step Lax–Wendroff's "
              f"arg G(θ)/(Cθ) − 1 to {dlw:.1e}. Its observed order is {fit:.3f} over ppw "
              f"10–80 ({last:.3f} between 40 and 80) semi-discrete, {fit8:.3f} ({last8:.3f}) at "
              "C = 0.8: second order, as a central scheme's.")
    parts = []
    for case in ("1D P", "2D P", "2D S"):
        for tag, label in (("semi", "semi-discrete"), ("c08", "C = 0.8")):
            o = [order(mat, case, kap, tag)[1] for kap in sorted({r["kappa"] for r in mat
                                                                  if r["case"] == case})]
            o = [v for v in o if v is not None]
            parts.append(f"{case} {label} {min(o):.2f}–{max(o):.2f}")
    sh.append("- Observed order between the two finest unmarked ppw, over κ: " + "; ".join(parts) + ".")
    marked = {t: [r for r in mat if not good(r, t)] for t in ok}
    sh.append(f"- Cells marked (overlap < {OVERLAP_OK}): " + "; ".join(
        f"{label} {len(marked[t])} of {len(mat)} (" + ", ".join(
            f"ppw {p}: {sum(r['ppw'] == p for r in marked[t])}"
            for p in sorted({r['ppw'] for r in marked[t]})) + ")"
        for t, label in (("semi", "semi-discrete"), ("c08", "C = 0.8"), ("c04", "C = 0.4")))
              + ": the wave mixes with other modes mostly in A₁ and at coarse ppw.")
    wild = []
    for case in ("1D P", "2D P", "2D S", "2D P, both", "2D S, both"):
        for tag, label in (("semi", "semi-discrete"), ("c08", "C = 0.8"), ("c04", "C = 0.4")):
            for kap in sorted({r["kappa"] for r in mat if r["case"] == case}):
                o = order(mat, case, kap, tag)[1]
                if o is not None and abs(o - 2) > 0.2:
                    wild.append(f"{case} {label} κ = {kap} ({o:.2f})")
    sh.append("- Rows whose finest-pair order is off 2 by more than 0.2 (main tables): " +
              (", ".join(wild) if wild else "none") + ".")
    sh.append(f"- The discrete waves lag: the phase error is negative in "
              f"{sum(r['semi_phase_error'] < 0 for r in ok['semi'])} of {len(ok['semi'])} unmarked "
              f"semi-discrete cells, {sum(r['c08_phase_error'] < 0 for r in ok['c08'])} of "
              f"{len(ok['c08'])} at C = 0.8.")
    for case, p in (("1D P", 20), ("2D P", 20), ("2D S", 20)):
        ks = sorted({r["kappa"] for r in mat if r["case"] == case})
        sh.append(f"- {case} at {p} ppw, κ = " + ", ".join(map(str, ks)) + ": semi-discrete " +
                  ", ".join(pct(get(case, kap, p, "semi_phase_error")) for kap in ks) +
                  " %; at C = 0.8 " + ", ".join(pct(get(case, kap, p, "c08_phase_error"))
                                                  for kap in ks) + " %.")
    both = [r for r in mat if good(r, "semi") and good(r, "c08") and good(r, "c04")]
    smaller = sum(abs(r["c08_phase_error"]) < abs(r["semi_phase_error"]) for r in both)
    between = sum(min(r["semi_phase_error"], r["c08_phase_error"]) <= r["c04_phase_error"]
                  <= max(r["semi_phase_error"], r["c08_phase_error"]) for r in both)
    sh.append(f"- The time step makes up part of the space lag: |error at C = 0.8| < "
              f"|semi-discrete| in {smaller} of {len(both)} cells unmarked in all three; the "
              f"error at C = 0.4 lies between the two in {between}.")
    for short, long_, p in (("1D P, L = λ/2", "1D P", 40), ("2D P", "2D P, L = 2λ", 20),
                            ("2D S", "2D S, L = 2λ", 20)):
        for tag, label in (("semi", "semi-discrete"), ("c08", "C = 0.8")):
            pairs = [(next(r for r in ok[tag] if r["case"] == short and r["kappa"] == kap and r["ppw"] == p),
                      next(r for r in ok[tag] if r["case"] == long_ and r["kappa"] == kap and r["ppw"] == p))
                     for kap in sorted({r["kappa"] for r in mat if r["case"] == long_})
                     if any(r["case"] == short and r["kappa"] == kap and r["ppw"] == p for r in ok[tag])
                     and any(r["case"] == long_ and r["kappa"] == kap and r["ppw"] == p for r in ok[tag])]
            d = [100 * (a[f"{tag}_phase_error"] - b[f"{tag}_phase_error"]) for a, b in pairs]
            ref = [100 * abs(b[f"{tag}_phase_error"]) for _, b in pairs]
            if d:
                sh.append(f"- Boundaries, {label}: {short} against {long_} at {p} ppw, the shorter "
                          f"layout's error minus the longer's: {min(d):+.2g} … {max(d):+.2g} "
                          f"percentage points over {len(d)} κ (the longer's |error| "
                          f"{min(ref):.3g} … {max(ref):.3g} %).")
    for alt, bo in (("2D P", "2D P, both"), ("2D S", "2D S, both")):
        for tag, label in (("semi", "semi-discrete"), ("c08", "C = 0.8")):
            pairs = [(q, r) for r in ok[tag] if r["case"] == bo for q in ok[tag]
                     if q["case"] == alt and q["kappa"] == r["kappa"] and q["ppw"] == r["ppw"]]
            d = [100 * (r[f"{tag}_phase_error"] - q[f"{tag}_phase_error"]) for q, r in pairs]
            q, r = max(pairs, key=lambda qr: abs(qr[1][f"{tag}_phase_error"] - qr[0][f"{tag}_phase_error"]))
            sh.append(f"- Both triangulations against alternating diagonals ({alt}, {label}): "
                      f"the phase error changes by {min(d):+.2g} … {max(d):+.2g} percentage "
                      f"points, the most at κ = {r['kappa']}, ppw {r['ppw']} "
                      f"({pct(q[f'{tag}_phase_error'])} → {pct(r[f'{tag}_phase_error'])} %).")
    need = []
    for case in ("1D P", "2D P", "2D S"):
        cells = []
        for kap in sorted({r["kappa"] for r in mat if r["case"] == case}):
            sel = sorted((r for r in ok["c08"] if r["case"] == case and r["kappa"] == kap),
                         key=lambda r: r["ppw"])
            o = order(mat, case, kap, "c08")[1]
            e = abs(sel[-1]["c08_phase_error"])
            cells.append(f"{kap}: {sel[-1]['ppw'] * (e / 0.01) ** (1 / o):.0f}" if o else f"{kap}: –")
        need.append(f"{case} " + ", ".join(cells))
    sh.append("- Particles per wavelength for a 1 % lag at C = 0.8 (from the finest ppw and the "
              "order of the finest pair), κ: ppw — " + "; ".join(need) + ".")
    main_cases = ("1D P", "2D P", "2D S", "2D P, both", "2D S, both")
    fed = [r for r in ok["semi"] if abs(r["semi_re_over_im"]) > 1e-10]
    sh.append(f"- The space discretisation neither feeds nor damps the wave (|Re μ|/|Im μ| < 1e-10, "
              f"round-off) in {len(ok['semi']) - len(fed)} of {len(ok['semi'])} unmarked cells" +
              ("; the others: " + ", ".join(f"{r['case']} κ = {r['kappa']} ppw {r['ppw']} "
                                            f"({r['semi_re_over_im']:+.1e})" for r in fed) if fed else "")
              + ".")
    for lo, hi, label in ((10, 10, "at ppw 10"), (20, 80, "at ppw 20 and more")):
        sel = [r for r in ok["c08"] if r["case"] in main_cases and lo <= r["ppw"] <= hi]
        grow = [r for r in sel if r["c08_amp_per_period"] > 1e-6]
        lo_r = min(sel, key=lambda r: r["c08_amp_per_period"])
        hi_r = max(sel, key=lambda r: r["c08_amp_per_period"])
        sh.append(f"- Amplitude at C = 0.8 {label} (main tables, c08_amp_per_period in "
                  f"phase_error.csv): from {100 * lo_r['c08_amp_per_period']:+.2g} % per period "
                  f"({lo_r['case']}, κ = {lo_r['kappa']}, ppw {lo_r['ppw']}) to "
                  f"{100 * hi_r['c08_amp_per_period']:+.2g} % ({hi_r['case']}, κ = {hi_r['kappa']}, "
                  f"ppw {hi_r['ppw']}); the wave itself grows in {len(grow)} of {len(sel)} cells" +
                  (", at κ = " + ", ".join(str(k) for k in sorted({r["kappa"] for r in grow}))
                   if grow else "") + ".")
    sh.append(f"- The run agrees with the step matrix: the engine's period "
              f"{1e3 * cross['run_period_s']:.5f} ms against the matrix's "
              f"{1e3 * cross['matrix_period_s']:.5f} ms "
              f"({100 * (cross['run_period_s'] / cross['matrix_period_s'] - 1):+.2g} %), a phase "
              f"error of {100 * cross['c08_phase_error']:+.3f} % against "
              f"{100 * (cross['exact_period_s'] / cross['matrix_period_s'] - 1):+.3f} %.")
    L += ["## What it shows", ""] + sh
    with open(os.path.join(out, "phase_error.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print("\n".join(L))
    print(f"phase-error study: {elapsed:.0f} s -> {out}/phase_error.{{csv,md}}")


if __name__ == "__main__":
    main()
