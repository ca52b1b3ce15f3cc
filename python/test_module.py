#!/usr/bin/python3
"""The Python module against the command line (ctest python.module).

    test_module.py TSPH_ENGINE SOURCE_DIR        (PYTHONPATH: the folder of the built module)

1. A 1D and a 2D scene of cases/, with an override, through tsph.run(out_dir=...) and through
   `tsph-engine run --set`: the run folders byte for byte (summary.json without its timings), the
   module's series equal to the CSVs' values and its final fields to the CLI's last snapshot (read
   by VTK), exactly.
2. Scene.from_dict of the parsed TOML gives the results of Scene.from_file, bit for bit.
3. scene.set with a bad key or value raises tsph.SceneError naming the key, and changes nothing;
   scene.check() refuses an unstable Courant number, as tsph-engine check does.
4. A run that blows up (C = 1.5 with allow_unstable) is status "failed" with a message.
5. The first run's thread count (1; one thread, so a busy machine does not slow OpenMP's
   barriers) stays: another is refused.
Run with Debian's /usr/bin/python3 (python3-numpy, python3-vtk9).
"""
import csv
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

import tsph

engine, root = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2]).resolve()
os.chdir(root)  # the scene's name, relative, is in summary.json: the same for both
failures = []


def check(ok, message):
    if not ok:
        failures.append(message)
        print("FAIL:", message, file=sys.stderr)


def same_bits(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def csv_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {c: np.array([float(r[k]) for r in rows[1:]]) for k, c in enumerate(rows[0])}


def last_snapshot(folder, dim):
    entries = ET.parse(folder / "snapshots.pvd").getroot().iter("DataSet")
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(folder / list(entries)[-1].get("file")))
    reader.Update()
    poly = reader.GetOutput()
    points = vtk_to_numpy(poly.GetPoints().GetData())
    arrays = {"x": points[:, 0].copy()}
    if dim == 2:
        arrays["y"] = points[:, 1].copy()
    data = poly.GetPointData()
    for k in range(data.GetNumberOfArrays()):
        arrays[data.GetArrayName(k)] = vtk_to_numpy(data.GetArray(k))
    return arrays


def timeless(path):
    s = json.loads(path.read_text())
    for k in ("wall_s", "particle_steps_per_s"):
        s.pop(k, None)
    return s


def compare_with_cli(case, override, out):
    key, value = override
    cli_dir, mod_dir = out / (case + "_cli"), out / (case + "_module")
    scene_file = f"cases/{case}.toml"
    subprocess.run([engine, "--threads", "1", "run", scene_file, "--out", str(cli_dir), "--set", f"{key}={value}"],
                   cwd=root, check=True, stderr=subprocess.DEVNULL)
    scene = tsph.Scene.from_file(scene_file)
    scene.set(key, value)
    run = tsph.run(scene, out_dir=str(mod_dir), threads=1)
    check(run.status == "ok", f"{case}: status {run.status}: {run.message}")

    files = sorted(p.relative_to(cli_dir) for p in cli_dir.rglob("*") if p.is_file())
    check(files == sorted(p.relative_to(mod_dir) for p in mod_dir.rglob("*") if p.is_file()),
          f"{case}: the run folders hold different files")
    for f in files:
        if f.name == "summary.json":
            check(timeless(cli_dir / f) == timeless(mod_dir / f), f"{case}: {f} differs")
        else:
            check((cli_dir / f).read_bytes() == (mod_dir / f).read_bytes(), f"{case}: {f} differs")
    check({k: v for k, v in run.summary.items() if k not in ("wall_s", "particle_steps_per_s")}
          == timeless(cli_dir / "summary.json"), f"{case}: run.summary is not summary.json")

    for name, series in (("energy", run.energy), ("probes", run.probes)):
        if not (cli_dir / f"{name}.csv").exists():  # a scene without probes
            check(series == {}, f"{case}: {name} without {name}.csv")
            continue
        expected = csv_columns(cli_dir / f"{name}.csv")
        check(list(series) == list(expected), f"{case}: {name} columns {list(series)}")
        for c, v in expected.items():
            check(same_bits(series.get(c), v), f"{case}: {name}.{c} differs from {name}.csv")
    snapshot = last_snapshot(cli_dir, 2 if "y" in run.fields else 1)
    check(sorted(run.fields) == sorted(snapshot), f"{case}: fields {sorted(run.fields)}")
    for name, v in snapshot.items():
        check(same_bits(run.fields.get(name), v), f"{case}: field {name} differs from the snapshot")
    return run


with tempfile.TemporaryDirectory() as tmp:
    out = pathlib.Path(tmp)
    # 1. A shortened shock bar (probes, 1D), the half crack model (2D, a crack, SIF series).
    bar = compare_with_cli("shock_bar", ("time.end_s", 0.01), out)
    check(bar.steps == 200 and bar.fields["x"].shape == (101,), f"shock bar: {bar}")
    crack = compare_with_cli("crack_half", ("time.end_s", 5e-4), out)
    check("sif" in crack.series and "K" in crack.series["sif"], "crack: no sif series")
    check(crack.fields["stress"].shape == (len(crack.fields["x"]), 9), "crack: stress tensor")

    # 2. The same scene from a dict: the same results, bit for bit (nothing written).
    with open(root / "cases/shock_bar.toml", "rb") as f:
        as_dict = tomllib.load(f)
    from_dict = tsph.Scene.from_dict(as_dict)
    from_dict.set("time.end_s", 0.01)
    again = tsph.run(from_dict)
    for what in ("energy", "probes", "fields"):
        a, b = getattr(bar, what), getattr(again, what)
        check(list(a) == list(b) and all(same_bits(a[k], b[k]) for k in a),
              f"from_dict: {what} differs from from_file's")
    check(tsph.Scene.from_text((root / "cases/shock_bar.toml").read_text()).overrides == [],
          "from_text")

    # 3. Bad overrides: the engine's message, naming the key; the scene unchanged.
    scene = tsph.Scene.from_file(str(root / "cases/shock_bar.toml"))
    for key, value in (("kernel.support_ratoi", 1.8), ("kernel.support_ratio", -1.0),
                       ("time.courant", "fast")):
        try:
            scene.set(key, value)
            check(False, f"set({key!r}, {value!r}) was accepted")
        except tsph.SceneError as e:
            check(key in str(e) and e.key == key, f"set({key!r}): {e} (key {e.key!r})")
    check(scene.overrides == [], f"a refused set changed the scene: {scene.overrides}")
    try:
        tsph.Scene.from_dict({"title": "no material"})
        check(False, "a scene without [material] was accepted")
    except tsph.SceneError as e:
        check("<dict>" in str(e), f"from_dict error: {e}")

    unstable = tsph.Scene.from_file("cases/shock_bar.toml")
    unstable.set("time.courant", 1.5)  # parses; the stable limit needs the initial state
    try:
        unstable.check()
        check(False, "check() accepted C = 1.5")
    except tsph.SceneError as e:
        check(e.key == "time.courant", f"check(): {e}")

    # 4. A run that blows up ends "failed" with a message, and keeps what it had.
    scene.set("allow_unstable", True)
    scene.set("time.courant", 1.5)
    failed = tsph.run(scene)
    check(failed.status == "failed" and failed.message and failed.steps < 267,
          f"unstable run: {failed.status}, {failed.steps} steps: {failed.message}")
    check(failed.summary["status"] == "failed" and len(failed.energy["t"]) > 0,
          "unstable run: no summary or energy")

    # 5. Kokkos keeps the first run's thread count.
    try:
        tsph.run(scene, threads=2)
        check(False, "threads=2 after a run on 1 thread was accepted")
    except ValueError as e:
        check("threads=2" in str(e), f"threads: {e}")

print("test_module:", "FAILED" if failures else "ok", f"({len(failures)} failures)")
sys.exit(1 if failures else 0)
