#!/usr/bin/env python3
"""The stability envelope over random scenes: `./tsph study envelope [--out DIR] [--count N]
[--seed S] [--keep-all] [--subset]` (env TSPH_BUILD, or TSPH_ENGINE for the engine binary itself;
about 27 min on 2 quiet cores at the default 6000 scenes, two single-thread runs at a time).

A generator of small random 2D scenes, each run to its end on one thread, and classified from its
own summary.json and energy.csv. Scene k of seed S is drawn from numpy's default_rng([S, k]) alone,
so it does not depend on --count, and `--seed S --count N` is a prefix of `--count N + 1`.

The scenes (every drawn value is a column of envelope.csv):
- shape: a rectangle (70 %) or a disk (30 %); plane strain or plane stress (50/50).
- rectangle: a square lattice, the short side 4-9 particles, aspect ratio log-uniform in 1-20
  (the long side capped at 60 particles and the total at 500), long along x or y; spacing
  log-uniform 5 mm-0.1 m. Each edge independently clamped (v_x = v_y = 0), on rollers (v_n = 0,
  σ_nt = 0) or free; the free edges of a scene are either all axis traction edges
  (traction_normal = [n], σ_nn = σ_nt = 0 as stress components) or all `"outward"` edges. Corners
  (docs/scenes.md, groups meet at corners): axis groups span their whole edge and the corner takes
  the union; an outward edge leaves a corner it shares with a clamp to the clamp (as
  cases/stability/cantilever.toml does), and shares a corner with a roller (the corner takes the
  roller's v_n and the edge's frame, which implies the roller's σ_nt = 0).
- disk: rings 4-8 (R = rings × spacing), the rim free (`"outward"`) or clamped.
- material: E log-uniform 1e6-2e11 Pa, ν uniform 0-0.499, ρ uniform 1000-8000 kg/m³.
- effects: fixed particles, moving particles, or moving particles + Jaumann (a third each).
  A moving disk with a free rim spins with probability 1/2: v = Ω × x, σ = 0, ΩR drawn
  log-uniform in 0.002-0.02 c, and step2_geometry = "midpoint" (as cases/stability/spinning_disk.toml).
- particles.jitter 0 (a quarter of the scenes) or uniform in 0-0.3, with a random jitter seed;
  κ = kernel.support_ratio uniform in 1.2-2.4, the documented 2D range.
- Courant number C uniform in 0.05 to 1.05 × the engine's 2D limit at κ (docs/scenes.md,
  `time.courant`): the last 5 % are above the limit and refused, which checks the refusal too.
- the initial velocity: a smooth low mode, v = 1e-3 c (cos α, sin α) sin(kx x + ky y + φ) per
  component, k = π m / L with m ∈ {0, 1, 2} along the longer axis and {0, 1} along the shorter
  (not both 0), L the body's size along the axis; the spinning disk gets the rotation alone (its sudden start sets it breathing).
- the run: 20 transits of the P wave across the longest dimension (t_end = 20 L / c, c the
  plane-strain or plane-stress c_d); a spinning disk 5 revolutions, with ΩR raised where that
  would take more than 40 000 steps, up to 0.05 c, and beyond that 40 000 steps (fewer
  revolutions: the column `revolutions`). Any run is cut at 40 000 steps (`transits` says how far
  it got), so no run takes much over ~40 s on one thread. Output: energy every 50 steps, no
  probes, snapshots of the first and last steps only.

The outcomes:
- "refused": the engine refuses the scene before running (exit 2): the key and the reason.
- "ok": status ok, and E − W bounded: the largest gain (E − E(0) − W) / (E(0) + W⁺) and the
  largest rise of E − W above its lowest earlier sample over the same scale (docs/method.md §11,
  bench/energy_budget.py, whose W⁺ stand-in makes both upper bounds of the guard's) stay within
  the guard's 25 %; and E itself within 25 % of E(0) (below).
- "stopped": the engine stopped the run with a message (exit 3): the energy guard, the strain
  guard, a non-finite value, crossed particles or a degenerate cell, a singular correction
  matrix; the kind and the message are recorded.
- "unbounded-ok": status ok but the energy grew beyond the 25 %: a silent failure, the worst kind.
  Either E − W did, or E did while E − W stayed bounded: no edge of these scenes does work
  (each prescribes zeros), so W is the boundary facet sum's error, and a gain booked as work is
  hidden from the guard too (columns max_e_gain = max E / E(0) − 1, max_abs_w = max |W| / E(0),
  hidden_gain).
- "crash": anything else (another exit status, no summary.json, past the time limit).
A failure is any accepted (not refused) scene that is not "ok". Failing scenes are copied to
tests/scenes/envelope/envelope_<seed>_<k>.toml (a header says what failed and how to rerun): every
"unbounded-ok" and "crash", and the first stopped scene of each class (how it failed, shape,
particles, κ < 1.5 or not, jitter 0 or not), since a full run stops hundreds of scenes, mostly
alike; `--keep-all` copies every one. envelope.csv has them all.

`--subset` (ctest study.envelope_subset): the first 8 scenes of seed 2 whose predicted work is
small (the step count from the engine's own Δt × particles, ×10 with moving particles, under
about 6 s each; the choice looks at the cost only, never at an outcome): a few seconds, two
single-thread runs at a time. It does not require every accepted scene to be ok: some scenes inside the documented
ranges do fail today (envelope.md), and a subset that demanded otherwise would either fail CI or
have to be picked to pass. It checks the guard contract that holds today instead: every subset
scene the engine accepts either stays bounded ("ok") or is stopped by the engine with a message
that names the step, the particle and the quantity. No "unbounded-ok", no "crash", no stop
without such a message; it prints the outcome table and exits 1 otherwise. The subset writes
nothing but envelope_subset.csv into --out (when given), never into tests/scenes/.

Writes DIR (default docs/results/stability/): envelope.csv, envelope.md, envelope.png.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import energy_budget  # noqa: E402  (bench/energy_budget.py: the guard's two measures)

BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
ENGINE = os.environ.get("TSPH_ENGINE", os.path.join(BUILD, "engine", "tsph-engine"))
OUT = os.path.join(ROOT, "docs", "results", "stability")
KEEP = os.path.join(ROOT, "tests", "scenes", "envelope")
# One thread per run, two runs at a time: the scenes are small (at most ~500 particles), and
# the machine's cores are shared.
ENV = dict(os.environ, OMP_NUM_THREADS="1", OMP_PROC_BIND="false")
WORKERS = 2

# The engine's measured 2D Courant limits (docs/method.md §7.3, engine/src/stability.cpp),
# linear in κ in between.
LIMIT_KAPPA = [1.2, 1.4, 1.6, 1.8, 2.0, 2.4]
LIMIT_C = [0.9187, 0.95, 0.965, 0.9725, 1.0, 0.8313]
GAIN_STOP = 0.25          # the energy guard's stop (RunOptions::energy_gain_stop)
TRANSITS = 20             # wave transits of the longest dimension
REVOLUTIONS = 5           # of a spinning disk
MAX_STEPS = 40000         # per run: ~40 s of a 227-particle moving disk on one thread
MAX_SPIN_MACH = 0.05      # ΩR / c at most, when 5 revolutions must fit in MAX_STEPS
AMPLITUDE = 1e-3          # the initial velocity mode, in units of c
ENERGY_EVERY = 50
RUN_TIMEOUT_S = 600
EDGES = ("left", "bottom", "right", "top")

SUBSET_SEED = 2
SUBSET_SIZE = 8
SUBSET_WORK_S = 6.0       # predicted seconds per subset scene at most
FIXED_RATE = 5e6          # particle-steps/s on one thread, fixed particles (this machine)
MOVING_RATE = 5e5         # with moving particles (the geometry every step)


def courant_limit(kappa):
    """The engine's stable Courant number in 2D at support ratio κ (0 beyond 2.4)."""
    if kappa > LIMIT_KAPPA[-1] + 1e-12:
        return 0.0
    return float(np.interp(kappa, LIMIT_KAPPA, LIMIT_C))


def wave_speed(model, e, nu, rho):
    """c_d of docs/scenes.md [material]: the speed the engine's time step uses."""
    if model == "plane-strain":
        return math.sqrt(e * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho))
    return math.sqrt(e / (rho * (1 - nu * nu)))


def disk_particles(rings):
    """A centre particle and round(2πk) particles on ring k (docs/scenes.md [particles])."""
    return 1 + sum(int(round(2 * math.pi * k)) for k in range(1, rings + 1))


def nice(x):
    """x to 10 significant digits, so the TOML shows 0.249572 rather than 0.24957200000000002."""
    return float(f"{x:.10g}")


def draw(seed, k):
    """Scene k of seed: every drawn parameter, as a flat dict (the CSV's first columns)."""
    rng = np.random.default_rng([seed, k])
    u = rng.uniform
    p = dict(seed=seed, k=k)
    p["shape"] = "rectangle" if u() < 0.7 else "disk"
    p["model"] = "plane-strain" if u() < 0.5 else "plane-stress"
    p["E_Pa"] = float(f"{10 ** u(6, math.log10(2e11)):.4g}")
    p["nu"] = round(u(0, 0.499), 4)
    p["rho"] = round(u(1000, 8000), 1)
    p["c_m_s"] = wave_speed(p["model"], p["E_Pa"], p["nu"], p["rho"])
    p["dx_m"] = float(f"{10 ** u(math.log10(0.005), -1):.4g}")
    p["effects"] = ["fixed", "moving", "moving+jaumann"][int(rng.integers(3))]
    p["jitter"] = 0.0 if u() < 0.25 else round(u(0, 0.3), 3)
    p["jitter_seed"] = int(rng.integers(1, 2 ** 31))
    p["kappa"] = round(u(1.2, 2.4), 3)
    p["courant_limit"] = courant_limit(p["kappa"])
    p["courant"] = round(u(0.05, 1.05 * p["courant_limit"]), 4)
    if p["shape"] == "rectangle":
        short = int(rng.integers(4, 10))
        aspect = 10 ** u(0, math.log10(20))
        long_ = max(short, min(1 + int(round(aspect * (short - 1))), 60, 500 // short))
        p["nx"], p["ny"] = (long_, short) if u() < 0.5 else (short, long_)
        p["rings"] = 0
        p["radius_m"] = 0.0
        p["aspect"] = round((long_ - 1) / (short - 1), 3)
        p["particles"] = p["nx"] * p["ny"]
        for e in EDGES:
            p[f"edge_{e}"] = ["clamped", "roller", "free"][int(rng.integers(3))]
        p["rim"] = ""
        p["free_form"] = ("outward" if u() < 0.5 else "axis") if any(
            p[f"edge_{e}"] == "free" for e in EDGES) else ""
        size = (nice((p["nx"] - 1) * p["dx_m"]), nice((p["ny"] - 1) * p["dx_m"]))
    else:
        p["nx"] = p["ny"] = 0
        p["rings"] = int(rng.integers(4, 9))
        p["radius_m"] = nice(p["rings"] * p["dx_m"])
        p["aspect"] = 1.0
        p["particles"] = disk_particles(p["rings"])
        for e in EDGES:
            p[f"edge_{e}"] = ""
        p["rim"] = "free" if u() < 0.5 else "clamped"
        p["free_form"] = "outward" if p["rim"] == "free" else ""
        size = (nice(2 * p["rings"] * p["dx_m"]),) * 2
    p["length_m"] = max(size)
    p["spin"] = int(p["shape"] == "disk" and p["rim"] == "free" and p["effects"] != "fixed"
                    and u() < 0.5)
    p["spin_mach_drawn"] = round(10 ** u(math.log10(0.002), math.log10(0.02)), 5) if p["spin"] else 0.0
    # The velocity mode: wavenumbers π m / L per axis, a direction α, a phase per component.
    # m ∈ {0, 1, 2} along the longer axis, {0, 1} along the shorter (a 4-particle side cannot
    # carry two half-waves smoothly), not both 0.
    top = (3, 2) if size[0] >= size[1] else (2, 3)
    while True:
        m = (int(rng.integers(0, top[0])), int(rng.integers(0, top[1])))
        if any(m):
            break
    p["mode_mx"], p["mode_my"] = m
    p["mode_alpha"] = round(u(0, 2 * math.pi), 4)
    p["mode_phase_x"], p["mode_phase_y"] = round(u(0, 2 * math.pi), 4), round(u(0, 2 * math.pi), 4)
    p["size_x_m"], p["size_y_m"] = size
    return p


def box(p, edge, drop):
    """The `where` of a rectangle edge as a box, without the corners named in drop (a set of
    'lo', 'hi'); tol a quarter spacing (the lattice's edge particles are not jittered)."""
    dx, lx, ly = p["dx_m"], p["size_x_m"], p["size_y_m"]
    lo = 0.5 * dx if "lo" in drop else 0.0
    if edge in ("left", "right"):
        x = 0.0 if edge == "left" else lx
        hi = ly - 0.5 * dx if "hi" in drop else ly
        b = [x, lo, x, hi]
    else:
        y = 0.0 if edge == "bottom" else ly
        hi = lx - 0.5 * dx if "hi" in drop else lx
        b = [lo, y, hi, y]
    return f"{{ box_m = [{', '.join(repr(nice(v)) for v in b)}], tol_m = {nice(0.25 * dx)!r} }}"


# The two edges at each end of an edge: (edge at its low end, edge at its high end).
NEIGHBOURS = {"left": ("bottom", "top"), "right": ("bottom", "top"),
              "bottom": ("left", "right"), "top": ("left", "right")}
NORMAL = {"left": "[-1.0, 0.0]", "right": "[1.0, 0.0]", "bottom": "[0.0, -1.0]", "top": "[0.0, 1.0]"}


def rectangle_boundaries(p):
    """The four edge groups of a rectangle (see the docstring for the corners)."""
    out = []
    kind = {e: p[f"edge_{e}"] for e in EDGES}
    outward = p["free_form"] == "outward"
    for e in EDGES:
        x_edge = e in ("left", "right")
        drop = set()
        for end, other in zip(("lo", "hi"), NEIGHBOURS[e]):
            if not outward:
                continue
            if kind[e] == "free" and kind[other] == "clamped":
                drop.add(end)   # the clamp keeps the corner (the cantilever's convention)
        s = f'[[boundary]]\nname = "{e}"\nwhere = {box(p, e, drop)}\n'
        if kind[e] == "clamped":
            s += "velocity_x = 0.0\nvelocity_y = 0.0\n"
        elif kind[e] == "roller":
            s += f"velocity_{'x' if x_edge else 'y'} = 0.0\nstress_xy = 0.0\n"
        elif outward:
            s += 'traction_normal = "outward"\n'
        else:
            s += (f"traction_normal = {NORMAL[e]}\nstress_{'xx' if x_edge else 'yy'} = 0.0\n"
                  "stress_xy = 0.0\n")
        out.append(s)
    return "\n".join(out)


def disk_boundaries(p):
    """The rim: traction-free in the turning frame, or clamped."""
    r = p["radius_m"]
    s = f'[[boundary]]\nname = "rim"\nwhere = {{ circle_m = [0.0, 0.0, {r!r}] }}\n'
    if p["rim"] == "free":
        return s + 'traction_normal = "outward"\n'
    return s + "velocity_x = 0.0\nvelocity_y = 0.0\n"


def initial_velocity(p):
    """[initial]: the rotation of a spinning disk, else the low velocity mode."""
    if p["spin"]:
        w = p["omega_rad_s"]
        return (f"velocity_x = {{ linear = [0.0, 0.0, {-w!r}] }}\n"
                f"velocity_y = {{ linear = [0.0, {w!r}, 0.0] }}\n")
    lx, ly = (p["size_x_m"], p["size_y_m"])
    kx, ky = math.pi * p["mode_mx"] / lx, math.pi * p["mode_my"] / ly
    a = AMPLITUDE * p["c_m_s"]
    s = ""
    for comp, amp, ph in (("x", a * math.cos(p["mode_alpha"]), p["mode_phase_x"]),
                          ("y", a * math.sin(p["mode_alpha"]), p["mode_phase_y"])):
        s += (f"velocity_{comp} = {{ sine = {amp!r}, wavenumber_rad_m = [{kx!r}, {ky!r}], "
              f"phase_rad = {ph!r} }}\n")
    return s


def scene_text(p, end_s):
    """The scene's TOML."""
    effects = {"fixed": "[]", "moving": '["moving-particles"]',
               "moving+jaumann": '["moving-particles", "jaumann"]'}[p["effects"]]
    s = (f'title = "envelope seed {p["seed"]} scene {p["k"]}"\neffects = {effects}\n\n'
         f'[material]\nmodel = "{p["model"]}"\nyoungs_modulus_Pa = {p["E_Pa"]!r}\n'
         f'poisson_ratio = {p["nu"]!r}\ndensity_kg_m3 = {p["rho"]!r}\n\n[particles]\n')
    if p["shape"] == "rectangle":
        s += (f'shape = "rectangle"\norigin_m = [0.0, 0.0]\n'
              f'size_m = [{p["size_x_m"]!r}, {p["size_y_m"]!r}]\ncount = [{p["nx"]}, {p["ny"]}]\n')
    else:
        s += (f'shape = "disk"\ncentre_m = [0.0, 0.0]\nradius_m = {p["radius_m"]!r}\n'
              f'rings = {p["rings"]}\n')
    s += f'jitter = {p["jitter"]!r}\nseed = {p["jitter_seed"]}\n\n'
    s += f'[kernel]\nsupport_ratio = {p["kappa"]!r}\n\n'
    s += f'[time]\ncourant = {p["courant"]!r}\nend_s = {end_s!r}\n'
    if p["spin"]:
        s += 'step2_geometry = "midpoint"\n'
    s += "\n[initial]\n" + initial_velocity(p) + "\n"
    s += rectangle_boundaries(p) if p["shape"] == "rectangle" else disk_boundaries(p)
    s += (f"\n[output]\nprobe_every = 0\nenergy_every = {ENERGY_EVERY}\nsnapshot_every = 0\n"
          "progress = false\n")
    return s


def refusal(stderr):
    """(key, first line of the reason) of a refusal: 'tsph: error: FILE:LINE: 'KEY': REASON'."""
    line = next((ln for ln in stderr.splitlines() if "error:" in ln), stderr.strip()[:300])
    m = re.search(r"'([^']+)': (.*)", line)
    return (m.group(1), m.group(2)) if m else ("?", line)


def probe_dt(p, path):
    """The engine's Δt for the scene (from its refusal of an end_s below one step), or the
    refusal (key, reason) if it refuses the scene for another cause first."""
    p0 = dict(p, omega_rad_s=1.0)  # any Ω: the time step does not depend on it
    with open(path, "w") as f:
        f.write(scene_text(p0, 1e-30))
    r = subprocess.run([ENGINE, "check", path], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True, env=ENV)
    m = re.search(r"shorter than one time step \(([0-9.eE+-]+) s\)", r.stderr)
    if m:
        return float(m.group(1)), None
    return None, refusal(r.stderr)


def plan(p, dt):
    """The end time: 20 transits, or 5 revolutions of a spinning disk; at most MAX_STEPS."""
    c = p["c_m_s"]
    if p["spin"]:
        r = p["radius_m"]
        need = REVOLUTIONS * 2 * math.pi / (MAX_STEPS * dt) * r / c  # ΩR/c for 5 rev in MAX_STEPS
        mach = min(max(p["spin_mach_drawn"], need), MAX_SPIN_MACH)
        omega = mach * c / r
        end = min(REVOLUTIONS * 2 * math.pi / omega, MAX_STEPS * dt)
        p.update(spin_mach=mach, omega_rad_s=omega, revolutions=end * omega / (2 * math.pi))
    else:
        end = min(TRANSITS * p["length_m"] / c, MAX_STEPS * dt)
        p.update(spin_mach=0.0, omega_rad_s=0.0, revolutions=0.0)
    p["transits"] = end * c / p["length_m"]
    p["dt_s"] = dt
    p["end_s"] = end
    p["steps_planned"] = int(math.ceil(end / dt - 1e-9))
    return end


def predicted_s(p):
    """Predicted single-thread seconds of the run (for the subset's choice only)."""
    rate = FIXED_RATE if p["effects"] == "fixed" else MOVING_RATE
    return p["steps_planned"] * p["particles"] / rate


STOP_KINDS = [  # (message pattern, kind): the engine's RunFailure messages
    (r"runaway energy", "energy guard"),
    (r"runaway strain", "strain guard"),
    (r"is not finite", "non-finite value"),
    (r"re-triangulating fails", "re-triangulation failed"),
    (r"degenerate cell remains", "degenerate cell"),
    (r"inverted or degenerate", "particles crossed"),
    (r"correction matrix .* singular", "singular correction matrix"),
]


def stop_kind(message):
    """The kind of a stop message (STOP_KINDS), or "other"."""
    for pat, kind in STOP_KINDS:
        if re.search(pat, message):
            return kind
    return "other"


def names_step_particle_quantity(message):
    """The guard contract: the message names the step, a particle and the quantity."""
    return bool(re.search(r"step \d+", message) and re.search(r"particles? \d+", message)
                and stop_kind(message) != "other")


def energy(folder):
    """The energy figures of a run folder, from its energy.csv:
    max_gain, final_gain, max_rise: E − W over E(0) + W⁺, the guard's measures
    (bench/energy_budget.py); max_e_gain: the largest (E − E(0)) / E(0), W left out, and
    max_abs_w: the largest |W| / E(0). Every edge of these scenes prescribes zeros (v = 0, or
    σ_nn = σ_nt = 0, or v_n = σ_nt = 0), so the boundaries do no work: W is the facet sum's
    error, and a run whose E grows while E − W stays bounded has booked the gain as work."""
    out = dict.fromkeys(("max_gain", "final_gain", "max_rise", "max_e_gain", "max_abs_w"),
                        math.nan)
    path = os.path.join(folder, "energy.csv")
    m = energy_budget.measures(folder) if os.path.isfile(path) else None
    if m is None:
        return out
    d = np.genfromtxt(path, delimiter=",", names=True)
    e, w = d["total"], d["boundary_work"]
    out.update(max_gain=m[0], max_rise=m[1],
               final_gain=float((e[-1] - e[0] - w[-1]) / (e[0] + np.abs(w).max())),
               max_e_gain=float(e.max() / e[0] - 1), max_abs_w=float(np.abs(w).max() / e[0]))
    return out


def run_one(p, tmp):
    """Probes, plans and runs scene p; returns its CSV row (p plus the outcome)."""
    t0 = time.monotonic()
    name = f"envelope_{p['seed']}_{p['k']}"
    path = os.path.join(tmp, name + ".toml")
    folder = os.path.join(tmp, name)
    row = dict(p, dt_s=math.nan, end_s=math.nan, steps_planned=0, transits=0.0, spin_mach=0.0,
               omega_rad_s=0.0, revolutions=0.0, outcome="", reason="", message="", steps=0,
               exit_code=0, gain_warning=0, max_gain=math.nan, final_gain=math.nan,
               max_rise=math.nan, max_e_gain=math.nan, max_abs_w=math.nan, hidden_gain=0,
               retriangulations=0, conditioning=math.nan, wall_s=0.0)
    dt, refused = probe_dt(p, path)
    if refused:
        row.update(outcome="refused", reason=refused[0], message=refused[1], exit_code=2)
    else:
        end = plan(row, dt)
        text = scene_text(row, end)
        with open(path, "w") as f:
            f.write(text)
        row["scene_text"] = text
        try:
            r = subprocess.run([ENGINE, "--threads", "1", "run", path, "--out", folder],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               env=ENV, timeout=RUN_TIMEOUT_S)
            rc, err = r.returncode, r.stderr
        except subprocess.TimeoutExpired:
            rc, err = -1, f"past the {RUN_TIMEOUT_S} s limit"
        row["exit_code"] = rc
        summ = None
        if os.path.isfile(os.path.join(folder, "summary.json")):
            with open(os.path.join(folder, "summary.json")) as f:
                summ = json.load(f)
        if rc == 2:
            key, why = refusal(err)
            row.update(outcome="refused", reason=key, message=why)
        elif summ is None or rc not in (0, 3):
            row.update(outcome="crash", reason=f"exit {rc}", message=err.strip()[-300:])
        else:
            row["steps"] = summ.get("steps", 0)
            row["retriangulations"] = int(summ.get("extra", {}).get("retriangulations", 0))
            row["conditioning"] = summ.get("extra", {}).get("correction_conditioning_min", math.nan)
            row["gain_warning"] = int(any("energy gain" in w for w in summ.get("warnings", [])))
            row.update(energy(folder))
            if summ.get("status") == "ok" and rc == 0:
                bounded = all(not (v > GAIN_STOP)
                              for v in (row["max_gain"], row["final_gain"], row["max_rise"]))
                # No edge of these scenes does work, so E itself must stay bounded too: a run
                # whose E grows while E − W stays bounded has booked the gain as boundary work
                # (the facet sum's error), which hides it from the guard as well.
                row["hidden_gain"] = int(bounded and row["max_e_gain"] > GAIN_STOP)
                row["outcome"] = "ok" if bounded and not row["hidden_gain"] else "unbounded-ok"
                if not bounded:
                    row["reason"] = "E − W gained beyond 25 % of E(0) + W⁺"
                elif row["hidden_gain"]:
                    row["reason"] = "E gained beyond 25 % of E(0), booked as boundary work W"
            elif summ.get("status") == "failed" and rc == 3:
                msg = summ.get("message", "")
                row.update(outcome="stopped", reason=stop_kind(msg),
                           message=msg.split(". The Courant number")[0],
                           named=int(names_step_particle_quantity(msg)))
            else:
                row.update(outcome="crash", reason=f"status {summ.get('status')}, exit {rc}",
                           message=summ.get("message", "")[:300])
        shutil.rmtree(folder, ignore_errors=True)
    row["wall_s"] = round(time.monotonic() - t0, 3)
    return row


COLUMNS = ["seed", "k", "shape", "model", "E_Pa", "nu", "rho", "c_m_s", "dx_m", "nx", "ny",
           "rings", "radius_m", "aspect", "particles", "length_m", "size_x_m", "size_y_m", "edge_left",
           "edge_bottom", "edge_right", "edge_top", "rim", "free_form", "effects", "spin",
           "spin_mach_drawn", "spin_mach", "omega_rad_s", "jitter", "jitter_seed", "kappa",
           "courant", "courant_limit", "mode_mx", "mode_my", "mode_alpha", "mode_phase_x",
           "mode_phase_y", "dt_s", "end_s", "steps_planned", "transits", "revolutions",
           "outcome", "reason", "steps", "exit_code", "gain_warning", "max_gain", "final_gain",
           "max_rise", "max_e_gain", "max_abs_w", "hidden_gain", "retriangulations", "conditioning", "wall_s",
           "message"]


def run_all(params, tmp, label):
    """Runs the scenes two at a time; prints one line per scene as it ends."""
    rows = []
    with cf.ThreadPoolExecutor(WORKERS) as ex:
        futs = {ex.submit(run_one, p, tmp): p for p in params}
        for n, fut in enumerate(cf.as_completed(futs), 1):
            r = fut.result()
            rows.append(r)
            print(f"{label} {n}/{len(params)} scene {r['k']}: {r['shape']} {r['effects']} "
                  f"κ {r['kappa']} C {r['courant']}: {r['outcome']} {r['reason']} "
                  f"({r['steps']} steps, {r['wall_s']:.1f} s)", flush=True)
    return sorted(rows, key=lambda r: r["k"])


def failed(r):
    """An accepted scene that is not ok."""
    return r["outcome"] in ("stopped", "unbounded-ok", "crash")


def edge_kinds(r):
    """The kinds of edge a scene has (a scene counts once under each kind it has)."""
    if r["shape"] == "disk":
        return {f"disk rim {r['rim']}"}
    kinds = set()
    for e in EDGES:
        k = r[f"edge_{e}"]
        kinds.add(f"free ({r['free_form']})" if k == "free" else k)
    return kinds


def band(v, edges, fmt="{:g}"):
    """The label of the band [edges[i], edges[i+1]) holding v (the last band closed)."""
    for lo, hi in zip(edges[:-1], edges[1:]):
        if lo <= v < hi or (hi == edges[-1] and v == hi):
            return f"{fmt.format(lo)}–{fmt.format(hi)}"
    return f"> {fmt.format(edges[-1])}" if v > edges[-1] else f"< {fmt.format(edges[0])}"


def table(rows, title, key):
    """Markdown lines: failure fraction among the accepted scenes, grouped by key(row) (a label
    or a set of labels)."""
    groups = {}
    for r in rows:
        ks = key(r)
        for g in (ks if isinstance(ks, set) else {ks}):
            groups.setdefault(g, []).append(r)
    L = [f"| {title} | scenes | refused | accepted | ok | stopped | unbounded-ok | crash | "
         "failing / accepted |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for g in sorted(groups, key=label_order):
        rs = groups[g]
        n = {o: sum(r["outcome"] == o for r in rs)
             for o in ("refused", "ok", "stopped", "unbounded-ok", "crash")}
        acc = len(rs) - n["refused"]
        bad = n["stopped"] + n["unbounded-ok"] + n["crash"]
        frac = f"{bad / acc:.0%}" if acc else "–"
        L.append(f"| {g} | {len(rs)} | {n['refused']} | {acc} | {n['ok']} | {n['stopped']} | "
                 f"{n['unbounded-ok']} | {n['crash']} | {frac} |")
    return L + [""]


def label_order(label):
    """Bands by their lower end ("< a" first), other labels alphabetically after them."""
    m = re.match(r"(<)? ?(-?[0-9.]+)", label)
    return (0, float(m.group(2)) - (1e-9 if m.group(1) else 0), label) if m else (1, 0.0, label)


def outcome_counts(rows):
    """Scenes per outcome."""
    return {o: sum(r["outcome"] == o for r in rows)
            for o in ("refused", "ok", "stopped", "unbounded-ok", "crash")}


def describe(r):
    """One scene in a few words, for the lists."""
    if r["shape"] == "disk":
        geo = f"disk rings {r['rings']}, rim {r['rim']}" + (
            f", spinning ΩR = {r['spin_mach']:.3g} c" if r["spin"] else "")
    else:
        edges = "/".join(r[f"edge_{e}"][0] for e in EDGES)
        geo = (f"rectangle {r['nx']}×{r['ny']}, edges L/B/R/T {edges}"
               + (f" ({r['free_form']})" if r["free_form"] else ""))
    return (f"{geo}, {r['model']}, ν {r['nu']}, {r['effects']}, jitter {r['jitter']}, "
            f"κ {r['kappa']}, C {r['courant']}")


def write_csv(rows, path):
    """envelope.csv: one row per scene, the COLUMNS."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            # The message abridged: the CSV holds thousands of rows.
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else
                            re.sub(r"\s+", " ", v)[:200] if k == "message" else v)
                        for k, v in r.items()})


def share_map(ax, rows, x, xb, y, yb, xlabel, ylabel, ylabels=None):
    """The failing share of the accepted scenes per bin of x(r) × y(r), with the counts."""
    share = np.full((len(yb) - 1, len(xb) - 1), np.nan)
    acc = [r for r in rows if r["outcome"] != "refused"]
    for i in range(len(yb) - 1):
        for j in range(len(xb) - 1):
            rs = [r for r in acc if xb[j] <= x(r) < xb[j + 1] + 1e-9 and yb[i] <= y(r) < yb[i + 1]]
            if rs:
                share[i, j] = sum(failed(r) for r in rs) / len(rs)
                ax.text(0.5 * (xb[j] + xb[j + 1]), 0.5 * (yb[i] + yb[i + 1]),
                        f"{share[i, j]:.0%}\n({len(rs)})", ha="center", va="center", fontsize=7)
    im = ax.pcolormesh(xb, yb, share, cmap="Reds", vmin=0, vmax=1)
    ax.set(xlabel=xlabel, ylabel=ylabel, title="failing share of the accepted scenes (count)")
    if ylabels:
        ax.set_yticks([0.5 * (a + b) for a, b in zip(yb[:-1], yb[1:])], ylabels)
    return im


def plot(rows, path, title):
    """Three maps: κ–C coloured by outcome, and the failing share over κ × C / limit and over
    κ × jitter."""
    style = {"ok": ("o", "tab:green", 5), "refused": ("+", "0.55", 12),
             "stopped": ("x", "tab:red", 10), "crash": ("s", "black", 30),
             "unbounded-ok": ("*", "magenta", 60)}  # drawn in this order: failures on top
    fig, axes = plt.subplots(1, 3, figsize=(18, 5.4), layout="constrained")
    kk = np.linspace(1.2, 2.4, 200)
    axes[0].plot(kk, [courant_limit(k) for k in kk], "k-", lw=1, label="engine's limit")
    for o, (m, col, size) in style.items():
        rs = [r for r in rows if r["outcome"] == o]
        if rs:
            axes[0].scatter([r["kappa"] for r in rs], [r["courant"] for r in rs], marker=m,
                            color=col, s=size, lw=0.7, alpha=0.7, label=f"{o} ({len(rs)})")
    axes[0].set(xlabel="support ratio κ", ylabel="Courant number C", title="outcome")
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left", framealpha=0.9)
    kb = np.linspace(1.2, 2.4, 7)
    share_map(axes[1], rows, lambda r: r["kappa"], kb, lambda r: r["courant"] / r["courant_limit"],
              np.linspace(0.0, 1.0, 6), "support ratio κ", "C / the engine's limit at κ")
    # Jitter bins: exactly 0 (the regular lattice), then (0, 0.1], (0.1, 0.2], (0.2, 0.3].
    im = share_map(axes[2], rows, lambda r: r["kappa"], kb,
                   lambda r: 0.5 if r["jitter"] == 0 else 1 + min(int(r["jitter"] / 0.1 - 1e-12), 2),
                   np.arange(0, 5), "support ratio κ", "particles.jitter",
                   ["0", "0-0.1", "0.1-0.2", "0.2-0.3"])
    fig.colorbar(im, ax=axes[1:], label="failing / accepted", shrink=0.9)
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def failure_class(r):
    """The class a failing scene is kept under: how it failed, the shape, the particles, a
    compact (κ < 1.5) or wide stencil, a regular or jittered lattice."""
    return (r["outcome"], r["reason"], r["shape"], r["effects"] + (" spinning" if r["spin"] else ""),
            "κ < 1.5" if r["kappa"] < 1.5 else "κ ≥ 1.5",
            "jitter 0" if r["jitter"] == 0 else "jittered")


def keep_failures(rows, seed, keep_all):
    """Copies failing scenes to tests/scenes/envelope/ with a header: every "unbounded-ok" and
    "crash", and of the stopped ones the first (lowest k) of each failure_class, or all of them
    with keep_all (a full run stops hundreds, mostly alike). Returns {k: path} of those kept."""
    os.makedirs(KEEP, exist_ok=True)
    for f in os.listdir(KEEP):  # this seed's previous failures: the folder mirrors the last run
        if re.fullmatch(rf"envelope_{seed}_\d+\.toml", f):
            os.remove(os.path.join(KEEP, f))
    kept, classes = {}, set()
    for r in rows:
        if not failed(r):
            continue
        cls = failure_class(r)
        if not (keep_all or r["outcome"] != "stopped" or cls not in classes):
            continue
        classes.add(cls)
        name = f"envelope_{r['seed']}_{r['k']}.toml"
        rel = os.path.join("tests", "scenes", "envelope", name)
        what = (f"{r['outcome']} ({r['reason']}) at step {r['steps']} of {r['steps_planned']}"
                if r["outcome"] == "stopped" else
                f"{r['outcome']} ({r['reason']}), max gain {100 * r['max_gain']:.3g} %, "
                f"max rise {100 * r['max_rise']:.3g} %")
        head = ["# A failing scene of the stability-envelope study (bench/studies/envelope.py,",
                "# docs/results/stability/envelope.md), drawn by draw(seed, k) there:",
                *[f"# {line}" for line in wrap(f"seed {r['seed']}, scene {r['k']}: {describe(r)}.", 96)],
                f"# Outcome with the engine of the study: {what}:",
                *[f"#   {line}" for line in wrap(r["message"], 94)],
                f"# Rerun: ./tsph run {rel} --out out/{name[:-5]}",
                "#   (or build/openmp/engine/tsph-engine run ... on one thread: OMP_NUM_THREADS=1).",
                "# Fixed when it runs to its end with status ok and E - W bounded (envelope.py).", ""]
        with open(os.path.join(KEEP, name), "w") as f:
            f.write("\n".join(head) + r["scene_text"])
        kept[r["k"]] = rel
    return kept


def wrap(text, width):
    """Splits text into lines of at most about width characters, at spaces."""
    lines, cur = [], ""
    for word in text.split():
        if cur and len(cur) + 1 + len(word) > width:
            lines.append(cur)
            cur = word
        else:
            cur = f"{cur} {word}" if cur else word
    return lines + ([cur] if cur else [])


def write_md(rows, path, a, wall, kept):
    """envelope.md: the generator, the command, the outcomes and the tables."""
    n = outcome_counts(rows)
    acc = len(rows) - n["refused"]
    bad = [r for r in rows if failed(r)]
    cmd = f"./tsph study envelope --seed {a.seed} --count {a.count}"
    L = ["# The stability envelope: random scenes", "",
         f"`{cmd}` (bench/studies/envelope.py; {wall / 60:.1f} min wall on this machine, "
         f"{WORKERS} runs at a time on one thread each, {sum(r['wall_s'] for r in rows) / 60:.1f} "
         "min of runs; envelope.csv holds every drawn parameter and outcome, envelope.png the "
         "maps). The study's docstring describes the generator in full; in short:", "",
         "- rectangles (70 %; a square lattice, short side 4-9 particles, aspect 1-20 "
         "log-uniform, at most 60 × 500/short particles) with each edge clamped, on rollers or "
         "free (the free edges of a scene all axis traction edges or all `\"outward\"`), and "
         "disks (30 %; rings 4-8) with a free (`\"outward\"`) or clamped rim; plane strain or "
         "plane stress;",
         "- E log-uniform 1e6-2e11 Pa, ν uniform 0-0.499, ρ uniform 1000-8000 kg/m³;",
         "- fixed particles, moving particles, moving particles + Jaumann (a third each); a "
         "moving free disk spins with probability 1/2 (v = Ω × x, ΩR drawn in 0.002-0.02 c);",
         "- jitter 0 (a quarter) or uniform 0-0.3; κ uniform 1.2-2.4; C uniform from 0.05 to "
         "1.05 × the engine's limit at κ (so about 5 % are refused by the Courant check);",
         f"- a low velocity mode of amplitude {AMPLITUDE:g} c; {TRANSITS} P-wave transits of the "
         f"longest dimension, or {REVOLUTIONS} revolutions of a spinning disk with ΩR raised "
         f"(up to {MAX_SPIN_MACH} c) so that they fit in {MAX_STEPS} steps; every run cut at "
         f"{MAX_STEPS} steps.", "",
         "Outcomes: **refused** (the engine refuses the scene before running), **ok** (status "
         "ok, and E − W never rises by more than the guard's 25 % of E(0) + ∫|P| dt, from the "
         "start or from an earlier low: docs/method.md §11, bench/energy_budget.py), **stopped** "
         "(the engine stopped the run with a message), **unbounded-ok** (status ok with the "
         "energy beyond that: a silent failure; also when E itself rose above 1.25 E(0) while "
         "E − W stayed bounded, since no edge of these scenes does work and such a W is the "
         "facet sum's error), **crash** (anything else). A failing scene is an accepted one "
         "that is not ok.", "",
         "## Outcomes", "",
         f"{len(rows)} scenes: {n['refused']} refused, {acc} accepted; of those {n['ok']} ok, "
         f"{n['stopped']} stopped, {n['unbounded-ok']} unbounded-ok, {n['crash']} crash. "
         f"**{len(bad)} of {acc} accepted scenes fail ({len(bad) / max(acc, 1):.1%}).** "
         f"{sum(r['gain_warning'] for r in rows if r['outcome'] == 'ok')} of the ok runs were "
         "warned of an energy gain above 10 %; "
         f"{sum(r['hidden_gain'] for r in rows)} unbounded-ok runs gained in E with E − W "
         "bounded (booked as boundary work).", ""]
    stops = {}
    for r in rows:
        if r["outcome"] == "stopped":
            stops[r["reason"]] = stops.get(r["reason"], 0) + 1
    if stops:
        L += ["How the stopped runs were stopped: " +
              ", ".join(f"{k} {v}" for k, v in sorted(stops.items(), key=lambda kv: -kv[1])) +
              ". " + ("Every stop message names the step, the particle and the quantity."
                      if all(r.get("named", 1) for r in rows if r["outcome"] == "stopped") else
                      "Some stop messages do not name the step, the particle and the quantity: "
                      "see the list below."), ""]
    refusals = {}
    for r in rows:
        if r["outcome"] == "refused":
            why = re.sub(r"-?\d[\d.]*(e[-+]?\d+)?", "#", r["message"])[:100]
            refusals[(r["reason"], why)] = refusals.get((r["reason"], why), 0) + 1
    if refusals:
        L += ["Refusals (numbers replaced by #):", "", "| key | reason | scenes |", "|---|---|---:|"]
        L += [f"| `{k}` | {w} | {v} |" for (k, w), v in sorted(refusals.items(),
                                                             key=lambda kv: -kv[1])]
        L.append("")
    L += patterns(rows)
    L += ["## Failure fraction by parameter", "",
          "Each table groups all scenes; `failing / accepted` is the share of the accepted "
          "scenes of the group that fail. Edge kinds: a scene counts under every kind of edge it "
          "has.", ""]
    L += table(rows, "κ", lambda r: band(r["kappa"], [1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4], "{:.1f}"))
    L += table(rows, "C", lambda r: band(r["courant"], [0.05, 0.2, 0.4, 0.6, 0.8, 1.05],
                                         "{:.2f}"))
    L += table(rows, "C / limit", lambda r: band(r["courant"] / r["courant_limit"],
                                                  [0.0, 0.25, 0.5, 0.75, 0.9, 1.0 + 1e-9, 1.05],
                                                  "{:.2f}"))
    L += table(rows, "edge kind", edge_kinds)
    L += table(rows, "ν", lambda r: band(r["nu"], [0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.499], "{:.3g}"))
    L += table(rows, "particles", lambda r: r["effects"] + (" (spinning)" if r["spin"] else ""))
    L += table(rows, "jitter", lambda r: "0" if r["jitter"] == 0 else
               band(r["jitter"], [0.0, 0.1, 0.2, 0.3], "{:.1f}"))
    L += table(rows, "shape, model", lambda r: f"{r['shape']}, {r['model']}")
    L += table(rows, "κ, jitter", lambda r: band(r["kappa"], [1.2, 1.5, 1.8, 2.1, 2.4], "{:.1f}") +
               (", jitter 0" if r["jitter"] == 0 else ", jittered"))
    L += table(rows, "particles, edges", lambda r: {f"{r['effects']}, {k}" for k in edge_kinds(r)})
    L += failing_list(rows, kept)
    with open(path, "w") as f:
        f.write("\n".join(L))


def free_roller(r):
    """A rectangle with a free edge and a roller edge that share a corner."""
    if r["shape"] != "rectangle":
        return False
    kinds = {e: r[f"edge_{e}"] for e in EDGES}
    return any({kinds[a], kinds[b]} == {"free", "roller"}
               for a in ("left", "right") for b in ("bottom", "top"))


def patterns(rows):
    """Markdown lines: the main patterns, each as counts computed from the rows."""
    acc = [r for r in rows if r["outcome"] != "refused"]

    def share(sel):
        rs = [r for r in acc if sel(r)]
        return f"{sum(map(failed, rs))} of {len(rs)}" + (
            f" ({sum(map(failed, rs)) / len(rs):.0%})" if rs else "")

    def count(sel, within=rows):
        return sum(1 for r in within if sel(r))

    stopped = [r for r in rows if r["outcome"] == "stopped"]
    early = [r for r in stopped if r["steps"] <= 20]
    small_jit = lambda r: r["kappa"] < 1.5 and r["jitter"] > 0  # noqa: E731
    regular_small = [r for r in rows if r["kappa"] < 1.5 and r["jitter"] == 0]
    rect = lambda r, form, lo, hi: (r["shape"] == "rectangle" and r["free_form"] == form  # noqa: E731
                                    and lo <= r["kappa"] < hi)
    by_nu = []
    for lo, hi in ((0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.4), (0.4, 0.45), (0.45, 0.5)):
        rs = [r for r in acc if lo <= r["nu"] < hi]
        if rs:
            by_nu.append(sum(map(failed, rs)) / len(rs))
    strain = [r for r in stopped if r["reason"] == "strain guard"]
    cells = [r for r in stopped if r["reason"] in ("degenerate cell", "particles crossed",
                                                   "re-triangulation failed")]
    L = ["## Patterns", "", "Counts over the accepted scenes (failing of accepted):", "",
         f"- **Early stops, compact stencils.** {len(early)} runs "
         f"were stopped within 20 steps, {count(small_jit, early)} of them with κ < 1.5 and "
         f"jitter > 0; κ < 1.5 with jitter > 0 fails in {share(small_jit)}. On the regular "
         f"lattice κ < 1.5 is refused in {count(lambda r: r['outcome'] == 'refused', regular_small)}"
         f" of {len(regular_small)} scenes (a corner or edge particle's correction matrix is "
         "singular, or C above the limit) and fails in "
         f"{share(lambda r: r['kappa'] < 1.5 and r['jitter'] == 0)} of the rest.",
         f"- **κ and C.** κ 1.6-2.0: {share(lambda r: 1.6 <= r['kappa'] < 2.0)}; "
         f"κ ≥ 2.2: {share(lambda r: r['kappa'] >= 2.2)}, and with C < 0.2 × the limit "
         f"{share(lambda r: r['kappa'] >= 2.2 and r['courant'] < 0.2 * r['courant_limit'])} "
         "(small C is where docs/method.md §7.4 expects the modes the space discretisation "
         "feeds to grow). Regular lattice, no `\"outward\"` edge, "
         f"1.6 ≤ κ < 2.0: {share(lambda r: r['jitter'] == 0 and r['free_form'] != 'outward' and 1.6 <= r['kappa'] < 2.0)}.",
         "- **Free edges, `\"outward\"` or axis stresses.** Rectangles at 1.6 ≤ κ < 2.0: outward "
         f"{share(lambda r: rect(r, 'outward', 1.6, 2.0))}, axis "
         f"{share(lambda r: rect(r, 'axis', 1.6, 2.0))}, no free edge "
         f"{share(lambda r: rect(r, '', 1.6, 2.0))}; over all κ outward "
         f"{share(lambda r: rect(r, 'outward', 0, 9))}, axis "
         f"{share(lambda r: rect(r, 'axis', 0, 9))}." + (
             f" The strain guard's {len(strain)} stops: "
             f"{count(lambda r: r['effects'] == 'fixed', strain)} with fixed particles, "
             f"{count(lambda r: r['free_form'] == 'outward', strain)} with outward edges."
             if strain else ""),
         "- **Free edges meeting rollers.** Rectangles with a free edge that meets a roller at "
         f"a corner (the corner in both groups): outward {share(lambda r: free_roller(r) and r['free_form'] == 'outward')}, "
         f"axis {share(lambda r: free_roller(r) and r['free_form'] == 'axis')}.",
         "- **Correction-matrix floor.** "
         f"{count(lambda r: r['outcome'] == 'refused' and 'det(M)' in r['message'])} scenes are "
         "refused before the first step because a correction matrix has det(M)/τ^d below 0.01 "
         f"(docs/method.md §3.6), {count(lambda r: r['outcome'] == 'refused' and 'det(M)' in r['message'] and r['kappa'] < 1.5 and r['jitter'] > 0)} "
         "of them with κ < 1.5 and jitter > 0; "
         f"{count(lambda r: r['outcome'] == 'stopped' and r['reason'] == 'singular correction matrix')} "
         "runs are stopped when their particles move into such a matrix.",
         f"- **Moving particles.** Crossed or degenerate cells stop {len(cells)} runs, "
         f"{count(lambda r: r['effects'] != 'fixed', cells)} with moving particles (every run "
         "uses the default time.advection = \"trapezoid\"; the engine's message advises "
         "\"field\"). The failing share by particles: fixed "
         f"{share(lambda r: r['effects'] == 'fixed')}, moving "
         f"{share(lambda r: r['effects'] == 'moving' and not r['spin'])}, moving + Jaumann "
         f"{share(lambda r: r['effects'] == 'moving+jaumann' and not r['spin'])}, spinning "
         f"disks {share(lambda r: r['spin'])}.",
         f"- **Disks.** Clamped rim {share(lambda r: r['rim'] == 'clamped')}, free rim "
         f"{share(lambda r: r['rim'] == 'free')}.",
         "- **ν.** The failing share per ν band (0-0.1 … 0.45-0.499) lies "
         f"between {min(by_nu):.0%} and {max(by_nu):.0%}." if by_nu else "",
         ""]
    return L


def failing_list(rows, kept):
    """Markdown lines: the failing scenes by failure_class, each class's count, its first scene
    and the file it is kept in."""
    groups = {}
    for r in rows:
        if failed(r):
            groups.setdefault(failure_class(r), []).append(r)
    L = ["## Failing scenes", "",
         f"{sum(map(len, groups.values()))} failing scenes in {len(groups)} classes (how it "
         "failed, shape, particles, κ below or above 1.5, jitter 0 or not); envelope.csv lists "
         "each one with every parameter (`outcome` not ok or refused). Kept as regression scenes "
         f"in tests/scenes/envelope/: {len(kept)} files `envelope_<seed>_<k>.toml`, every "
         "unbounded-ok and crash and the first scene of each class (`--keep-all` keeps every "
         "failing scene); each header says what failed and how to rerun it.", "",
         "| class: outcome, reason, shape, particles, κ, jitter | scenes | first scene | at step / "
         "of | max gain | message (abridged) | kept as |", "|---|---:|---|---|---:|---|---|"]
    for cls, rs in sorted(groups.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        r = rs[0]
        msg = re.sub(r"\s+", " ", r["message"][:150]).replace("|", "\\|")
        gain = f"{100 * r['max_gain']:.3g} %" if not math.isnan(r["max_gain"]) else "–"
        L.append(f"| {', '.join(cls)} | {len(rs)} | {r['k']}: {describe(r)} | {r['steps']} / "
                 f"{r['steps_planned']} | {gain} | {msg} | "
                 f"{os.path.basename(kept[r['k']]) if r['k'] in kept else '–'} |")
    return L + [""]


def subset_params(tmp):
    """The subset: the first SUBSET_SIZE scenes of SUBSET_SEED predicted to take under
    SUBSET_WORK_S each (refused scenes cost nothing and are taken as they come)."""
    chosen = []
    k = 0
    while len(chosen) < SUBSET_SIZE and k < 500:
        p = draw(SUBSET_SEED, k)
        dt, refused = probe_dt(p, os.path.join(tmp, "probe.toml"))
        if refused or predicted_s(dict(p, **_planned(p, dt))) <= SUBSET_WORK_S:
            chosen.append(p)
        k += 1
    return chosen


def _planned(p, dt):
    """plan() on a copy: the planned columns only."""
    q = dict(p)
    plan(q, dt)
    return {k: q[k] for k in ("steps_planned", "end_s", "dt_s")}


def main():
    """The full study (or, with --subset, the subset): runs, writes, keeps the failures."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=None, help="output folder (default docs/results/stability/; "
                    "with --subset: where envelope_subset.csv goes, default nowhere)")
    # 6000 scenes: about 27 min wall with two runs at a time on a quiet 2-core machine (2400
    # took 10.6 min; most scenes are small or stop early), up to 3× that while the cores are
    # busy with other work (the same 2400 took 31 min beside a build).
    ap.add_argument("--count", type=int, default=6000, help="scenes (default 6000)")
    ap.add_argument("--seed", type=int, default=1, help="generator seed (default 1)")
    ap.add_argument("--keep-all", action="store_true",
                    help="copy every failing scene to tests/scenes/envelope/ (default: one per class)")
    ap.add_argument("--subset", action="store_true",
                    help="the quick fixed-seed subset and its guard-contract check (ctest)")
    a = ap.parse_args()
    if not os.access(ENGINE, os.X_OK):
        sys.exit(f"envelope study: no engine at {ENGINE} (set TSPH_BUILD or TSPH_ENGINE)")
    start = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        if a.subset:
            return subset(a, tmp, start)
        out = a.out or OUT
        os.makedirs(out, exist_ok=True)
        rows = run_all([draw(a.seed, k) for k in range(a.count)], tmp, "envelope")
        wall = time.monotonic() - start
        kept = keep_failures(rows, a.seed, a.keep_all)
    write_csv(rows, os.path.join(out, "envelope.csv"))
    n = outcome_counts(rows)
    acc = len(rows) - n["refused"]
    plot(rows, os.path.join(out, "envelope.png"),
         f"{len(rows)} random scenes (seed {a.seed}): "
         f"{sum(failed(r) for r in rows)} of {acc} accepted fail")
    write_md(rows, os.path.join(out, "envelope.md"), a, wall, kept)
    print(f"envelope: {len(rows)} scenes in {wall:.0f} s: " +
          ", ".join(f"{k} {v}" for k, v in n.items()) + f"; {len(kept)} kept in {KEEP}")
    return 0


def subset(a, tmp, start):
    """--subset: runs the subset, prints the outcome table, checks the guard contract."""
    params = subset_params(tmp)
    rows = run_all(params, tmp, "subset")
    out = a.out
    if out:
        os.makedirs(out, exist_ok=True)
        write_csv(rows, os.path.join(out, "envelope_subset.csv"))
    print(f"\nenvelope subset (seed {SUBSET_SEED}, scenes "
          f"{', '.join(str(r['k']) for r in rows)}), {time.monotonic() - start:.0f} s:")
    print(f"{'k':>4} {'outcome':13s} {'steps':>7} {'max gain':>9}  scene / reason")
    broken = []
    for r in rows:
        gain = f"{100 * r['max_gain']:.2f} %" if not math.isnan(r["max_gain"]) else "–"
        print(f"{r['k']:4d} {r['outcome']:13s} {r['steps']:7d} {gain:>9}  {describe(r)}"
              + (f"; {r['reason']}: {r['message'][:120]}" if r["outcome"] != "ok" else ""))
        if r["outcome"] in ("unbounded-ok", "crash") or (
                r["outcome"] == "stopped" and not r.get("named", 0)):
            broken.append(r)
    n = outcome_counts(rows)
    print("outcomes: " + ", ".join(f"{k} {v}" for k, v in n.items()))
    if broken:
        print(f"envelope subset: the guard contract is broken by scene(s) "
              f"{', '.join(str(r['k']) for r in broken)}: an accepted scene must stay bounded or "
              "be stopped with a message naming the step, the particle and the quantity")
        return 1
    print("envelope subset: the guard contract holds (every accepted scene bounded, or stopped "
          "with a message naming the step, the particle and the quantity)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
