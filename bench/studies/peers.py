#!/usr/bin/env python3
"""Throughput beside a peer, measured in one run: `./tsph study peers [--out DIR] [--steps N]`
(env TSPH_BUILD; output docs/results/peers.md and peers.csv).

The peer is PySPH (Debian's python3-pysph, installed here when missing): its shipped solid
mechanics example `rings` (two colliding elastic rings, the Gray-Monaghan-Swift elastic solid
scheme, cubic spline with h = 1.5 Δx, 17,592 particles), run with OpenMP on 2 threads for
--steps steps after an untimed run that compiles its kernels. Its rate is particles × steps over
the "Run took" time it prints. The engine's rates are those of `bench_step` (Google Benchmark),
the 2D full step with fixed and with moving particles (κ = 2.4, double), at N = 1e4 and 1e5
around the peer's N, in the same run. Nothing is typed in: every figure is measured here.

The two codes do not do the same work per particle-step (a different scheme, support and
neighbour count): the table says what each step is. Accuracy at equal cost is a separate
question (an error against wall time on a case both ship), not answered here.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TSPH_BUILD", os.path.join(ROOT, "build", "openmp"))
OUT = os.path.join(ROOT, "docs", "results")
RINGS = "/usr/lib/python3/dist-packages/pysph/examples/solid_mech/rings.py"
RINGS_DT = 1e-8  # the example's own time step (rings.py)
THREADS = 2


def ensure_pysph():
    ok = subprocess.run(["dpkg-query", "-W", "-f=${Status}", "python3-pysph"],
                        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    if "install ok installed" in ok.stdout:
        return
    print("peers: installing python3-pysph (Debian)", flush=True)
    root = [] if os.geteuid() == 0 else ["sudo"]
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(root + ["apt-get", "install", "-y", "-qq", "--no-install-recommends",
                           "python3-pysph"], check=True, env=env, stdout=subprocess.DEVNULL)


def pysph_rings(steps, work):
    """(particles, steps, seconds) of the rings example: an untimed run first (it compiles)."""
    env = dict(os.environ, OMP_NUM_THREADS=str(THREADS))
    result = None
    for n in (2, steps):
        out = os.path.join(work, f"rings_{n}")
        p = subprocess.run(["/usr/bin/python3", RINGS, "--openmp", "--disable-output", "-d", out,
                            "--tf", f"{n * RINGS_DT:.17g}"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                           cwd=work)
        if p.returncode != 0:
            sys.exit(f"peers: PySPH rings exited {p.returncode}:\n{p.stdout[-3000:]}")
        took = re.search(r"Run took: ([0-9.eE+-]+) secs", p.stdout)
        count = re.search(r"solid: (\d+)", p.stdout)
        if not took or not count:
            sys.exit(f"peers: cannot read PySPH's output:\n{p.stdout[-3000:]}")
        result = (int(count.group(1)), n, float(took.group(1)))
    return result


def engine_steps():
    """bench_step's 2D double full steps, fixed and moving, at N = 1e4 and 1e5."""
    exe = os.path.join(BUILD, "bench", "bench_step")
    p = subprocess.run([exe, "--benchmark_filter=Step2D/double/(fixed|moving)/full_step/N:(10000|100000)/",
                        "--benchmark_format=json", f"--kokkos-threads={THREADS}"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       env=dict(os.environ, OMP_PROC_BIND="false"))
    if p.returncode != 0:
        sys.exit(f"peers: bench_step exited {p.returncode}:\n{p.stderr[-3000:]}")
    rows = []
    for b in json.loads(p.stdout)["benchmarks"]:
        m = re.match(r"Step2D/double/(fixed|moving)/full_step/N:(\d+)/", b["name"])
        if m:
            rows.append(dict(kind=m.group(1), n=int(b["real"]), rate=b["particle_steps_per_s"],
                             threads=int(b["threads"])))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=OUT)
    ap.add_argument("--steps", type=int, default=300, help="PySPH steps in the timed run")
    a = ap.parse_args()
    ensure_pysph()
    work = tempfile.mkdtemp(prefix="tsph_peers_")
    try:
        n_peer, steps, took = pysph_rings(a.steps, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    peer = n_peer * steps / took
    print(f"peers: PySPH rings, {n_peer} particles, {steps} steps in {took:.3f} s: "
          f"{peer:.3e} particle-steps/s", flush=True)
    ours = engine_steps()
    for r in ours:
        print(f"peers: tsph {r['kind']} step, N = {r['n']}: {r['rate']:.3e} particle-steps/s, "
              f"{r['rate'] / peer:.2f} x PySPH", flush=True)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "peers.csv"), "w") as f:
        f.write("code,step,particles,threads,particle_steps_per_s,ratio_to_pysph\n")
        f.write(f"pysph,rings (elastic solid scheme),{n_peer},{THREADS},{peer:.6g},1\n")
        for r in ours:
            f.write(f"tsph,{r['kind']} full step,{r['n']},{r['threads']},{r['rate']:.6g},"
                    f"{r['rate'] / peer:.4g}\n")
    version = subprocess.run(["/usr/bin/python3", "-c", "import pysph; print(pysph.__version__)"],
                             stdout=subprocess.PIPE, text=True).stdout.strip()
    with open(os.path.join(a.out, "peers.md"), "w") as f:
        f.write(f"""# Throughput beside PySPH

Regenerate: `./tsph study peers` (bench/studies/peers.py), on the 2-vCPU development machine,
{THREADS} threads each, in one run.

| code | step | particles | particle-steps/s | × PySPH |
|---|---|---:|---:|---:|
| PySPH {version} | `rings` example ({steps} steps after a compiling run) | {n_peer} | {peer:.3e} | 1 |
""")
        for r in ours:
            f.write(f"| tsph | 2D {r['kind']}-particle full step, κ = 2.4, double | {r['n']} | "
                    f"{r['rate']:.3e} | {r['rate'] / peer:.2f} |\n")
        f.write("""
PySPH's step is its elastic-solid scheme (Gray, Monaghan and Swift: continuity, momentum with
artificial viscosity and stress, Hooke's law with the Jaumann rate) on one particle set, the
cubic spline with h = 1.5 Δx (support 3 Δx), neighbour lists rebuilt every step, compiled from
Cython with OpenMP. The engine's moving step is the Updated-Lagrangian path (the neighbour
lists and the corrected weights remade every step, the virtual particles moved with their cells,
both Taylor steps); its fixed step reuses the cached weights. The rates are per particle-step
of each code's own scheme, not per unit of accuracy.
""")
    return 0


if __name__ == "__main__":
    sys.exit(main())
