"""Fixtures of the FMU tests: the `tophammer` binary (built by scripts/test, or named by
TOPHAMMER_BIN), FMUs it writes for scenarios, and runs of `tophammer run` to compare with."""

import csv
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
BIN = Path(os.environ.get("TOPHAMMER_BIN", ROOT / "target" / "debug" / "tophammer"))
# the stress wave's detail does not matter to what these tests check: 20 axial modes
LEAN = ["drill_string.modes.axial=20"]


def tophammer(*args):
    """Runs the tophammer command; its output on failure."""
    r = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"tophammer {' '.join(map(str, args))}: {r.stderr}"
    return r.stdout


def sets(overrides):
    out = []
    for o in overrides:
        out += ["--set", o]
    return out


def write_fmu(scenario, out, overrides=()):
    """The FMU of scenario (a path under scenarios/) with overrides, written to out."""
    tophammer("fmu", ROOT / "scenarios" / scenario, "--out", out, *sets([*LEAN, *overrides]))
    return out


def run_drill(scenario, out, overrides=()):
    """`tophammer run` of scenario with overrides: the drill group as {column: values}."""
    tophammer("run", ROOT / "scenarios" / scenario, "--out", out, "--quiet",
              *sets([*LEAN, *overrides]))
    with open(Path(out) / "drill.csv", newline="") as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    return {n: [float(r[i]) for r in rows[1:]] for i, n in enumerate(names)}


@pytest.fixture(scope="session")
def paper_fmu(tmp_path_factory):
    """The FMU of the lean paper scenario."""
    return write_fmu("paper.toml", tmp_path_factory.mktemp("fmu") / "paper.fmu")
