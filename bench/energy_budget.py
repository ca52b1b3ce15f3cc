#!/usr/bin/env python3
"""The energy guard's two measures over finished runs: `bench/energy_budget.py DIR`.

DIR holds run folders (for example OUT/new of `bench/same_outputs.sh OLD NEW OUT`). For each
folder with an energy.csv it prints the largest energy gain (E − E(0) − W) / (E(0) + W⁺) and the
largest rise of E − W above its lowest earlier sample over the same scale (docs/method.md §11),
and the run's status. energy.csv has W but not W⁺ = ∫|P| dt; the running maximum of |W| stands
in for it, which is never larger, so both figures here are upper bounds of the guard's own.
"""
import json
import os
import sys

import numpy as np


def measures(folder):
    d = np.genfromtxt(os.path.join(folder, "energy.csv"), delimiter=",", names=True)
    if d.size < 2:
        return None
    e, w = d["total"], d["boundary_work"]
    scale = e[0] + np.maximum.accumulate(np.abs(w))
    scale = np.where(scale > 0, scale, np.nan)
    budget = e - w
    gain = (e - e[0] - w) / scale
    rise = (budget - np.minimum.accumulate(budget)) / scale
    return float(np.nanmax(gain)), float(np.nanmax(rise))


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = sys.argv[1]
    print(f"{'run':45s} {'status':8s} {'max gain':>10s} {'max rise':>10s}")
    for name in sorted(os.listdir(root)):
        folder = os.path.join(root, name)
        if not os.path.isfile(os.path.join(folder, "energy.csv")):
            continue
        m = measures(folder)
        if m is None:
            continue
        with open(os.path.join(folder, "summary.json")) as f:
            status = json.load(f).get("status", "?")
        print(f"{name:45s} {status:8s} {100 * m[0]:9.2f} % {100 * m[1]:9.2f} %")


if __name__ == "__main__":
    main()
