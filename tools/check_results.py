#!/usr/bin/env python3
"""Check a tophammer results folder with NumPy and SciPy.

Usage: python3 tools/check_results.py RESULTS_DIR

For every group listed in status.json: loads <group>.csv (numpy.loadtxt), <group>.npz
(numpy.load) and <group>.mat (scipy.io.loadmat), and checks that they hold the same columns,
bit for bit, with the names, units and sample counts of the manifest. Prints one line per group
and exits non-zero on the first mismatch.
"""
import json
import os
import sys

import numpy as np
import scipy.io


def fail(msg):
    print(f"check_results: FAIL: {msg}")
    sys.exit(1)


def same_bits(what, got, expected):
    got = np.asarray(got, dtype=np.float64).reshape(-1)
    expected = np.asarray(expected, dtype=np.float64).reshape(-1)
    if got.shape != expected.shape:
        fail(f"{what}: shape {got.shape}, expected {expected.shape}")
    if not np.array_equal(got.view(np.uint64), expected.view(np.uint64)):
        i = int(np.flatnonzero(got.view(np.uint64) != expected.view(np.uint64))[0])
        fail(f"{what}[{i}]: {got[i]!r}, expected {expected[i]!r} (bitwise)")


def main(folder):
    with open(os.path.join(folder, "status.json")) as f:
        status = json.load(f)
    if status["status"] != "complete":
        fail(f"status is {status['status']!r}, not 'complete'")
    for g in status["manifest"]["groups"]:
        names = ["t"] + [c["name"] for c in g["channels"]]
        units = ["s"] + [c["unit"] for c in g["channels"]]
        mat_names = ["t"] + [c["mat_name"] for c in g["channels"]]
        n = g["n_samples"]
        if not g["csv"]:
            fail(f"group {g['name']}: this check needs the CSV")
        path = os.path.join(folder, g["csv"])
        with open(path) as f:
            header = f.readline().rstrip("\n").split(",")
        want = [f"{a} [{u}]" for a, u in zip(names, units)]
        if header != want:
            fail(f"{path}: header {header}, expected {want}")
        csv = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2).reshape(n, len(names))
        checked = ["csv"]
        if g["npz"]:
            npz = np.load(os.path.join(folder, g["npz"]))
            if sorted(npz.files) != sorted(names):
                fail(f"{g['npz']}: arrays {sorted(npz.files)}, expected {sorted(names)}")
            for k, name in enumerate(names):
                same_bits(f"{g['npz']}[{name}]", npz[name], csv[:, k])
            checked.append("npz")
        if g["mat"]:
            mat = scipy.io.loadmat(os.path.join(folder, g["mat"]))
            for k, name in enumerate(mat_names):
                if name not in mat:
                    fail(f"{g['mat']}: no variable {name}")
                if mat[name].shape != (n, 1):
                    fail(f"{g['mat']}[{name}]: shape {mat[name].shape}, expected {(n, 1)}")
                same_bits(f"{g['mat']}[{name}]", mat[name], csv[:, k])
            checked.append("mat")
        print(f"check_results: group {g['name']}: {n} samples x {len(names)} columns, "
              f"{' = '.join(checked)} bitwise")
    print("check_results: OK")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    main(sys.argv[1])
