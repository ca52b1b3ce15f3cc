#!/usr/bin/python3
"""Reads tsph particle output with VTK's own XML reader, as ParaView would.

    vtk_readback.py DIR_OR_PVD [--expect-points N] [--expect-virtual-points M] [--sample]

Every .pvd in DIR (or the one named) is parsed; each dataset it names must exist, read without
VTK errors, hold vertex cells of one point each (one per point) and point arrays of one tuple per
point, with non-decreasing times; N counts the points of the real-particle series (snapshots.pvd,
sample.pvd), M those of virtual.pvd. --sample also checks the exact values that write_sample_vtp
writes; otherwise each real_*.vtp of a run is checked for the derived fields (the stress tensor,
von Mises, pressure, ids, group and crack-face flags) against its stress components. Exits 1 on any mismatch. Run with Debian's /usr/bin/python3 (python3-vtk9).
"""
import argparse
import math
import pathlib
import struct
import sys
import xml.etree.ElementTree as ET

import vtk

failures = []


def fail(message):
    failures.append(message)
    print("FAIL:", message, file=sys.stderr)


def same_bits(a, b):
    return struct.pack("<d", a) == struct.pack("<d", b)


def read_polydata(path):
    errors = []
    reader = vtk.vtkXMLPolyDataReader()
    reader.AddObserver("ErrorEvent", lambda obj, event: errors.append(event))
    reader.SetFileName(str(path))
    reader.Update()
    if errors or reader.GetErrorCode() != 0:
        fail(f"{path}: VTK reported an error")
    return reader.GetOutput()


def check_structure(path, poly, expect_points):
    n = poly.GetNumberOfPoints()
    if expect_points is not None and n != expect_points:
        fail(f"{path}: {n} points, expected {expect_points}")
    if poly.GetNumberOfVerts() != n or poly.GetNumberOfCells() != n:
        fail(f"{path}: {poly.GetNumberOfVerts()} vertex cells for {n} points")
    ids = vtk.vtkIdList()
    verts = poly.GetVerts()
    verts.InitTraversal()
    seen = set()
    while verts.GetNextCell(ids):
        if ids.GetNumberOfIds() != 1:
            fail(f"{path}: a vertex cell with {ids.GetNumberOfIds()} points")
            break
        seen.add(ids.GetId(0))
    if seen != set(range(n)):
        fail(f"{path}: vertex cells do not cover every point once")
    data = poly.GetPointData()
    for a in range(data.GetNumberOfArrays()):
        array = data.GetArray(a)
        if array.GetNumberOfTuples() != n:
            fail(f"{path}: array {array.GetName()} has {array.GetNumberOfTuples()} tuples")


def check_sample(path, frame, poly):
    """The values of tests/write_sample_vtp.cpp."""
    n = 7
    inf = float("inf")
    special = [0.0, -0.0, 1e-310, math.nan, inf, -inf, 1.7976931348623157e308]
    data = poly.GetPointData()
    pressure, spec, velocity = (data.GetArray(k) for k in ("pressure", "special", "velocity"))
    if pressure is None or spec is None or velocity is None:
        fail(f"{path}: missing pressure, special or velocity")
        return
    if velocity.GetNumberOfComponents() != 3:
        fail(f"{path}: velocity has {velocity.GetNumberOfComponents()} components")
        return
    for i in range(min(n, poly.GetNumberOfPoints())):
        expected = {
            "point": ((i + 1) / 3.0, -(i + frame) / 7.0, 0.0),
            "pressure": ((1000.0 * i + frame) / 9.0,),
            "velocity": ((i + 2) / 11.0, -(i + frame) / 13.0, 0.0),
        }
        actual = {
            "point": poly.GetPoint(i),
            "pressure": (pressure.GetValue(i),),
            "velocity": velocity.GetTuple3(i),
        }
        for key in expected:
            if not all(same_bits(a, e) for a, e in zip(actual[key], expected[key])):
                fail(f"{path}: {key}[{i}] = {actual[key]}, expected {expected[key]}")
        got = spec.GetValue(i)
        ok = math.isnan(got) if math.isnan(special[i]) else same_bits(got, special[i])
        if not ok:
            fail(f"{path}: special[{i}] = {got!r}, expected {special[i]!r}")
    tensor, ids = data.GetArray("stress"), data.GetArray("id")
    if tensor is None or tensor.GetNumberOfComponents() != 9:
        fail(f"{path}: no 9-component tensor 'stress'")
        return
    if ids is None or ids.GetDataTypeAsString() not in ("long", "long long", "idtype"):
        fail(f"{path}: no Int64 array 'id' ({ids.GetDataTypeAsString() if ids else None})")
        return
    for i in range(min(n, poly.GetNumberOfPoints())):
        want = tuple(0.0 if k == 5 else (9.0 * i + k + frame) / 17.0 for k in range(9))
        got = tensor.GetTuple9(i)
        if not all(same_bits(a, e) for a, e in zip(got, want)):
            fail(f"{path}: stress[{i}] = {got}, expected {want}")
        if int(ids.GetValue(i)) != (1 << 40) + 3 * i - frame:
            fail(f"{path}: id[{i}] = {ids.GetValue(i)}")


def check_run_fields(path, poly, real):
    """A run's snapshot (docs/run_folder.md): the tensor, von Mises and pressure agree with the
    stress components, ids are a permutation, group and crack-face flags hold their values."""
    data = poly.GetPointData()
    n = poly.GetNumberOfPoints()
    arrays = {data.GetArrayName(a): data.GetArray(a) for a in range(data.GetNumberOfArrays())}
    needed = ("stress", "von_mises", "pressure", "stress_xx") + (("id",) if real else ())
    for name in needed:
        if name not in arrays:
            fail(f"{path}: no array '{name}'")
            return
    if arrays["stress"].GetNumberOfComponents() != 9:
        fail(f"{path}: 'stress' has {arrays['stress'].GetNumberOfComponents()} components")
        return
    comp = lambda key, i: arrays[key].GetValue(i) if key in arrays else 0.0
    for i in range(n):
        sxx, syy, sxy, szz = (comp(k, i) for k in ("stress_xx", "stress_yy", "stress_xy", "stress_zz"))
        t = arrays["stress"].GetTuple9(i)
        want = (sxx, sxy, 0.0, sxy, syy, 0.0, 0.0, 0.0, szz)
        if not all(same_bits(a, b) for a, b in zip(t, want)):
            fail(f"{path}: stress[{i}] = {t}, components {want}")
            return
        vm = math.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * sxy ** 2)
        scale = max(abs(sxx), abs(syy), abs(sxy), abs(szz), 1e-300)
        if abs(arrays["von_mises"].GetValue(i) - vm) > 1e-12 * scale:
            fail(f"{path}: von_mises[{i}] = {arrays['von_mises'].GetValue(i)}, expected {vm}")
            return
        if abs(arrays["pressure"].GetValue(i) + (sxx + syy + szz) / 3) > 1e-12 * scale:
            fail(f"{path}: pressure[{i}] = {arrays['pressure'].GetValue(i)}")
            return
    if real and sorted(int(arrays["id"].GetValue(i)) for i in range(n)) != list(range(n)):
        fail(f"{path}: 'id' is not a permutation of 0..{n - 1}")
    for name, a in arrays.items():
        allowed = {0, 1} if name.startswith("group_") else {-1, 0, 1} if name == "crack_face" else None
        if allowed is not None and not {int(a.GetValue(i)) for i in range(n)} <= allowed:
            fail(f"{path}: '{name}' holds values outside {sorted(allowed)}")
    # A particle is in a group exactly when its boundary_combination is not -1.
    groups = [a for name, a in arrays.items() if name.startswith("group_")]
    if groups and "boundary_combination" in arrays:
        for i in range(n):
            member = any(int(g.GetValue(i)) for g in groups)
            if member != (arrays["boundary_combination"].GetValue(i) >= 0):
                fail(f"{path}: particle {i}: group flags and boundary_combination disagree")
                return


def check_pvd(pvd, expect_points, sample):
    datasets = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    if not datasets:
        fail(f"{pvd}: names no datasets")
    times = [float(d.get("timestep")) for d in datasets]
    if any(b < a for a, b in zip(times, times[1:])):
        fail(f"{pvd}: times decrease: {times}")
    for frame, d in enumerate(datasets):
        path = pvd.parent / d.get("file")
        if not path.is_file():
            fail(f"{pvd}: names {path}, which does not exist")
            continue
        poly = read_polydata(path)
        check_structure(path, poly, expect_points)
        if sample:
            check_sample(path, frame, poly)
        elif path.name.startswith(("real_", "virtual_")):
            check_run_fields(path, poly, path.name.startswith("real_"))
    return len(datasets)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("target", type=pathlib.Path, help="output directory or a .pvd file")
    parser.add_argument("--expect-points", type=int, help="points every dataset must have")
    parser.add_argument("--expect-virtual-points", type=int, help="points of every virtual.pvd dataset")
    parser.add_argument("--sample", action="store_true", help="check write_sample_vtp's values")
    args = parser.parse_args()

    pvds = [args.target] if args.target.suffix == ".pvd" else sorted(args.target.glob("*.pvd"))
    if not pvds:
        fail(f"no .pvd in {args.target}")
    count = sum(check_pvd(p, args.expect_virtual_points if p.name == "virtual.pvd" else args.expect_points,
                          args.sample) for p in pvds)
    if failures:
        print(f"{len(failures)} failure(s)", file=sys.stderr)
        return 1
    print(f"ok: {count} dataset(s) in {len(pvds)} collection(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
