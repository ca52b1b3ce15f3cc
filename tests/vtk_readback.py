#!/usr/bin/python3
"""Reads tsph particle output with VTK's own XML reader, as ParaView would.

    vtk_readback.py DIR_OR_PVD [--expect-points N] [--sample]

Every .pvd in DIR (or the one named) is parsed; each dataset it names must exist, read without
VTK errors, hold vertex cells of one point each (one per point) and point arrays of one tuple per
point, with non-decreasing times. --sample also checks the exact values that write_sample_vtp
writes. Exits 1 on any mismatch. Run with Debian's /usr/bin/python3 (python3-vtk9).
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
    return len(datasets)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("target", type=pathlib.Path, help="output directory or a .pvd file")
    parser.add_argument("--expect-points", type=int, help="points every dataset must have")
    parser.add_argument("--sample", action="store_true", help="check write_sample_vtp's values")
    args = parser.parse_args()

    pvds = [args.target] if args.target.suffix == ".pvd" else sorted(args.target.glob("*.pvd"))
    if not pvds:
        fail(f"no .pvd in {args.target}")
    count = sum(check_pvd(p, args.expect_points, args.sample) for p in pvds)
    if failures:
        print(f"{len(failures)} failure(s)", file=sys.stderr)
        return 1
    print(f"ok: {count} dataset(s) in {len(pvds)} collection(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
