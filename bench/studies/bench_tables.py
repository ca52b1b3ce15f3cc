#!/usr/bin/env python3
"""Runs the Google Benchmark executables and writes the tables of docs/results/benchmarks.md (medians
of repetitions).

    ./tsph study bench-tables [--out DIR] [--reps N] [--quick] [--only scale|knobs|formula]

DIR (default docs/results/bench/) receives neighbours.md, step.md, ceilings.md, knobs.md, scale.md,
formula.md and
the raw JSON of every run (*.json). The machine is shared and noisy: every figure is the median of
--reps repetitions (default 3), and the tables show ratios beside the absolute rates. --quick:
N ≤ 10^4, 1 repetition (a smoke run, seconds).
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(exe, flt, threads, reps, out_json, min_time=None):
    cmd = [exe, f"--benchmark_filter={flt}", f"--kokkos-threads={threads}",
           f"--benchmark_repetitions={reps}", "--benchmark_report_aggregates_only=true",
           "--benchmark_format=json", f"--benchmark_out={out_json}", "--benchmark_out_format=json"]
    if min_time:
        cmd.append(f"--benchmark_min_time={min_time}")
    env = dict(os.environ, OMP_PROC_BIND="false")
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    r = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit(f"bench_tables: {exe} failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return load(out_json), " ".join(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c for c in cmd[:5])


def load(out_json):
    """The medians (or single runs) of a Google Benchmark JSON file, by run name."""
    with open(out_json) as f:
        data = json.load(f)
    med = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        med[name] = b
    return med


def ms(b):
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
    return b["real_time"] * scale


def find(med, *parts):
    for k, v in med.items():
        if all(p in k for p in parts):
            return v
    return None


def g(x, digits=3):
    if x is None:
        return "–"
    return f"{x:.{digits}g}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "bench"))
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", choices=["scale", "knobs", "formula"],
                    help="scale: only scale.md, beside the step tables already in --out; "
                         "knobs: only knobs.md; formula: only formula.md")
    a = ap.parse_args()
    build = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
    os.makedirs(a.out, exist_ok=True)
    reps = 1 if a.quick else a.reps
    sizes = [1000, 10000] if a.quick else [1000, 10000, 100000, 1000000]
    bench = os.path.join(build, "bench")
    if a.only == "scale":
        st = {t: load(os.path.join(a.out, f"step_t{t}.json")) for t in (1, 2)}
        scale_table(a, bench, reps, st)
        print(open(os.path.join(a.out, "scale.md")).read())
        return
    if a.only == "knobs":
        knobs_table(a, bench, reps, sizes)
        print(open(os.path.join(a.out, "knobs.md")).read())
        return
    if a.only == "formula":
        formula_table(a, bench, reps)
        print(open(os.path.join(a.out, "formula.md")).read())
        return

    # --- neighbours ---------------------------------------------------------------------------
    nb_filter = "BM_Neighbour(Build|Query)/(" + "|".join(map(str, sizes)) + ")$|BruteForce"
    nb, nb_cmd = run(os.path.join(bench, "bench_neighbours"), nb_filter, 2, reps,
                     os.path.join(a.out, "neighbours.json"))
    lines = ["| N sources | build (ms) | build ns/source | query (ms) | query ns/source | "
             "pairs/s (query) | brute force (ms) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    base = None
    for n in sizes:
        b = nb.get(f"BM_NeighbourBuild/{n}")
        q = nb.get(f"BM_NeighbourQuery/{n}")
        bf = nb.get(f"BM_NeighbourBruteForceReference/{n}")
        if not b or not q:
            continue
        ns_b, ns_q = ms(b) * 1e6 / n, ms(q) * 1e6 / n
        lines.append(f"| {n:,} | {g(ms(b))} | {g(ns_b)} | {g(ms(q))} | {g(ns_q)} | "
                     f"{g(q.get('pairs_per_s'))} | {g(ms(bf)) if bf else '–'} |")
    with open(os.path.join(a.out, "neighbours.md"), "w") as f:
        f.write(f"2D, R = 2.4 Δx, OpenMP 2 threads, medians of {reps} repetitions "
                f"(`./tsph study bench-tables`, which runs `{nb_cmd} …`).\n\n")
        f.write("\n".join(lines) + "\n")

    # --- ceilings -----------------------------------------------------------------------------
    ceil = {}
    for t in (1, 2):
        ceil[t], c_cmd = run(os.path.join(bench, "bench_ceilings"), ".", t, reps,
                             os.path.join(a.out, f"ceilings_t{t}.json"))
    rows = ["| threads | triad cache-resident (GB/s) | triad DRAM (GB/s) | DRAM with write-allocate "
            "(GB/s) | FMA (GFLOP/s) |", "|---:|---:|---:|---:|---:|"]
    for t in (1, 2):
        small = find(ceil[t], "Triad/16384")
        big = find(ceil[t], "Triad/33554432")
        fma = find(ceil[t], "Fma")
        rows.append(f"| {t} | {g(small and small.get('GB_per_s'))} | {g(big and big.get('GB_per_s'))} | "
                    f"{g(big and big.get('GB_per_s_with_write_allocate'))} | "
                    f"{g(fma and fma.get('GFLOP_per_s'))} |")
    with open(os.path.join(a.out, "ceilings.md"), "w") as f:
        f.write(f"Medians of {reps} repetitions (`{c_cmd} …`).\n\n" + "\n".join(rows) + "\n")
    fma2 = find(ceil[2], "Fma")
    dram2 = find(ceil[2], "Triad/33554432")
    peak_f = fma2.get("GFLOP_per_s") if fma2 else None
    peak_b = dram2.get("GB_per_s") if dram2 else None

    # --- the step -----------------------------------------------------------------------------
    size_re = "|".join(map(str, sizes))
    st = {}
    for t in (1, 2):
        st[t], s_cmd = run(os.path.join(bench, "bench_step"),
                           f"Step2D/(double|float)/(fixed|moving)/full_step/N:({size_re})/", t, reps,
                           os.path.join(a.out, f"step_t{t}.json"))
    rows = ["| N (2D) | fixed, 1 thread | fixed, 2 threads | speed-up 2/1 | cost per particle-step "
            "vs N = 10^4 | moving, 2 threads | fixed / moving | float fixed, 2 threads |",
            "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    ref = find(st[2], "double/fixed/full_step/N:10000/")
    for n in sizes:
        f1 = find(st[1], "double/fixed/full_step", f"N:{n}/")
        f2 = find(st[2], "double/fixed/full_step", f"N:{n}/")
        m2 = find(st[2], "double/moving/full_step", f"N:{n}/")
        fl = find(st[2], "float/fixed/full_step", f"N:{n}/")
        if not f2:
            continue
        r1 = f1 and f1["particle_steps_per_s"]
        r2 = f2["particle_steps_per_s"]
        flat = ref and ref["particle_steps_per_s"] / r2
        rm = m2 and m2["particle_steps_per_s"]
        rows.append(f"| {int(f2['real']):,} | {g(r1)} | {g(r2)} | {g(r1 and r2 / r1)} | {g(flat)} | "
                    f"{g(rm)} | {g(rm and r2 / rm)} | {g(fl and fl['particle_steps_per_s'])} |")
    # phases at the largest size, 2 threads
    nmax = sizes[-1]
    ph, p_cmd = run(os.path.join(bench, "bench_step"),
                    f"Step2D/double/fixed/(step1|step2|prescribed|geometry|weights|check_finite)/N:{nmax}/",
                    2, reps, os.path.join(a.out, "phases_t2.json"))
    prow = ["| phase | time per call (ms) | real particles/s | pairs/s | GFLOP/s | of FMA ceiling | "
            "GB/s | of DRAM triad |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for phase in ("step1", "step2", "prescribed", "geometry", "weights", "check_finite"):
        b = find(ph, f"/{phase}/")
        if not b:
            continue
        gf, gb = b.get("GFLOP_per_s"), b.get("GB_per_s")
        prow.append(f"| {phase} | {g(ms(b))} | {g(b.get('particle_steps_per_s'))} | "
                    f"{g(b.get('pairs_per_s'))} | {g(gf)} | "
                    f"{g(gf and peak_f and 100 * gf / peak_f, 2)} % | {g(gb)} | "
                    f"{g(gb and peak_b and 100 * gb / peak_b, 2)} % |")
    with open(os.path.join(a.out, "step.md"), "w") as f:
        f.write(f"Real-particle steps per second, 2D plane strain, κ = 2.4, linear-exact f_I, double "
                f"unless stated; medians of {reps} repetitions (`{s_cmd} …`).\n\n")
        f.write("\n".join(rows) + "\n\n")
        f.write(f"Phases at N = {nmax:,}, fixed particles, 2 threads, against the ceilings of "
                f"ceilings.md (`{p_cmd} …`):\n\n" + "\n".join(prow) + "\n")
    knobs_table(a, bench, reps, sizes)
    scale_table(a, bench, reps, st)
    for name in ("neighbours.md", "ceilings.md", "step.md", "knobs.md", "scale.md"):
        print(open(os.path.join(a.out, name)).read())


FORMULAS = [  # (benchmark, what it evaluates, the built-in form it is compared with)
    ("BM_TimeBuiltinSine", "boundary value, built-in `{ sine = 2, frequency_hz = 50, phase_rad = 0.5, offset = -1 }`", None),
    ("BM_TimeFormulaSine", "boundary value, `\"-1 + 2*sin(2*pi*50*t + 0.5)\"`", "BM_TimeBuiltinSine"),
    ("BM_TimeFormulaStep", "boundary value, `\"-1e5 * (t < 2e-4)\"`", "BM_TimeBuiltinSine"),
    ("BM_SpaceBuiltinSine", "initial field, built-in `{ sine = 1e-3, wavenumber_rad_m = [2π, 3π] }`", None),
    ("BM_SpaceFormulaSine", "initial field, `\"1e-3*sin(2*pi*x + 3*pi*y)\"`", "BM_SpaceBuiltinSine"),
    ("BM_SpaceFormulaProduct", "initial field, `\"1e-3*sin(2*pi*x)*cos(3*pi*y)\"`", "BM_SpaceBuiltinSine"),
]


def formula_table(a, bench, reps):
    """formula.md: ns per evaluation of a scene formula against the built-in form, and against a
    step (step_t1.json in --out, when there)."""
    fm, f_cmd = run(os.path.join(bench, "bench_formula"), ".", 1, reps,
                    os.path.join(a.out, "formula.json"))
    rows = ["| evaluates | ns per evaluation | × built-in |", "|---|---:|---:|"]
    for name, what, ref in FORMULAS:
        b = fm.get(name)
        if not b:
            continue
        ns = ms(b) * 1e6
        ratio = ns / (ms(fm[ref]) * 1e6) if ref and fm.get(ref) else None
        rows.append(f"| {what} | {g(ns)} | {g(ratio) if ratio else '–'} |")
    step_note = ""
    step_json = os.path.join(a.out, "step_t1.json")
    if os.path.exists(step_json):
        st = find(load(step_json), "Step2D/double/fixed/full_step/N:1000/")
        sf = fm.get("BM_TimeFormulaSine")
        if st and sf:
            per_step = 2 * 4 * ms(sf) * 1e6  # two evaluations per step for each of four groups
            step_note = (f"\nA step of the 1,000-particle plate of `bench_step` (four groups, fixed "
                         f"particles, 1 thread) takes {g(ms(st) * 1e3)} µs (step_t1.json); a formula in "
                         f"each of its four groups adds 2 × 4 evaluations, {g(per_step)} ns, "
                         f"{g(per_step / (ms(st) * 1e6) * 100, 2)} % of it.\n")
    with open(os.path.join(a.out, "formula.md"), "w") as f:
        f.write(f"Medians of {reps} repetitions, 1 thread (`{f_cmd} …`). An initial field is "
                "evaluated once per particle before the first step; a boundary value twice per "
                "step and group (the half and the full step).\n\n" + "\n".join(rows) + "\n" + step_note)


def knobs_table(a, bench, reps, sizes):
    """The layout and loop-policy knobs, one at a time from the default → knobs.md."""
    ksizes = [n for n in sizes if n >= 10000] or sizes
    kn, k_cmd = run(os.path.join(bench, "bench_step"),
                    f"Knobs2D/double/fixed/.*/N:({'|'.join(map(str, ksizes))})/", 2, reps,
                    os.path.join(a.out, "knobs_t2.json"))
    default = "morton/range"
    def knob(kname, n):  # names may carry a "/manual_time" suffix
        for k, v in kn.items():
            if k == f"Knobs2D/double/fixed/{kname}/N:{n}" or k.startswith(f"Knobs2D/double/fixed/{kname}/N:{n}/"):
                return v
        return None
    knob_names = sorted({"/".join(k.split("/")[3:5]) for k in kn}, key=lambda x: (x != default, x))
    krow = ["| particle order / loop policy | " +
            " | ".join(f"N = {n:,}: particle-steps/s (× default)" for n in ksizes) + " |",
            "|---|" + "---:|" * len(ksizes)]
    for kname in knob_names:
        cells = []
        for n in ksizes:
            b = knob(kname, n)
            d = knob(default, n)
            if not b:
                cells.append("–")
                continue
            r, r0 = b["particle_steps_per_s"], d and d["particle_steps_per_s"]
            cells.append(f"{g(r)} ({g(r0 and r / r0)})")
        krow.append(f"| {kname} | " + " | ".join(cells) + " |")
    with open(os.path.join(a.out, "knobs.md"), "w") as f:
        f.write(f"2D full step, fixed particles, κ = 2.4, double, 2 threads; each row changes one "
                f"knob from the engine's default (Morton order, RangePolicy); medians of "
                f"{reps} repetitions (`{k_cmd} …`).\n\n" + "\n".join(krow) + "\n")


def scale_table(a, bench, reps, st):
    """Kokkos Serial and the serial reference (small N), beside the OpenMP step rates st[1], st[2]."""
    sc, sc_cmd = run(os.path.join(bench, "bench_step"),
                     "(SerialStep2D|Reference2D)/double/fixed/full_step/N:(1000|10000|100000)/", 1,
                     reps, os.path.join(a.out, "scale.json"))
    srow = ["| N (2D) | serial reference | Kokkos Serial | OpenMP, 1 thread | OpenMP, 2 threads |",
            "|---:|---:|---:|---:|---:|"]
    for n in (1000, 10000, 100000):
        ref_b = find(sc, "Reference2D", f"N:{n}/")
        ser_b = find(sc, "SerialStep2D", f"N:{n}/")
        o1 = find(st[1], "double/fixed/full_step", f"N:{n}/")
        o2 = find(st[2], "double/fixed/full_step", f"N:{n}/")
        if not ser_b:
            continue
        srow.append(f"| {int(ser_b['real']):,} | {g(ref_b and ref_b['particle_steps_per_s'])} | "
                    f"{g(ser_b['particle_steps_per_s'])} | {g(o1 and o1['particle_steps_per_s'])} | "
                    f"{g(o2 and o2['particle_steps_per_s'])} |")
    with open(os.path.join(a.out, "scale.md"), "w") as f:
        f.write(f"Real-particle steps per second of the 2D full step (fixed particles, double): the "
                f"serial reference (tests/reference: plain C++ and Eigen, brute-force neighbours; "
                f"its set-up excluded), Kokkos Serial, Kokkos OpenMP; medians of {reps} "
                f"repetitions (`{sc_cmd} …`); the OpenMP columns from step_t1.json and step_t2.json "
                f"of the same directory.\n\n" + "\n".join(srow) + "\n")


if __name__ == "__main__":
    main()
