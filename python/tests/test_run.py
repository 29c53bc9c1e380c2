"""`tophammer.run`: the results folder of the CLI, bit for bit; groups with names and units."""

import json

import numpy as np

import tophammer
from conftest import PAPER, SHORT, set_args


def _files(folder):
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())


def _status_without_clock(path):
    s = json.loads(path.read_text())
    s.pop("started_unix_s")
    s.pop("finished_unix_s")
    return s


def test_results_folder_from_python_equals_the_cli_folder_bit_for_bit(tmp_path, cli):
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    cli("run", PAPER, "--quiet", *set_args(SHORT), "--out", cli_out)
    res = tophammer.run(tophammer.load(PAPER, SHORT), out=py_out)
    files = _files(cli_out)
    assert files == _files(py_out), "the same files (CSV, NPZ, MAT, summary, plots, status)"
    for f in files:
        if f.name == "status.json":
            # the only difference allowed: the wall-clock times of the run
            assert _status_without_clock(cli_out / f) == _status_without_clock(py_out / f)
        else:
            assert (cli_out / f).read_bytes() == (py_out / f).read_bytes(), f"{f} differs"
    assert res.summary == json.loads((cli_out / "summary.json").read_text())
    # the arrays handed to Python are the folder's, bit for bit
    for group in res.groups.values():
        npz = np.load(cli_out / f"{group.name}.npz")
        for ch in group.names:
            assert np.array_equal(group[ch], npz[ch]), f"{group.name}.{ch}"


def test_an_in_memory_run_gives_the_arrays_and_summary_of_the_folder_run(tmp_path, short_paper):
    mem = tophammer.run(short_paper)
    disk = tophammer.run(short_paper, out=tmp_path / "r")
    assert mem.summary == disk.summary
    assert list(mem.groups) == list(disk.groups) == ["strain", "drill", "blows"]
    for name, g in mem.groups.items():
        d = disk[name]
        assert g.names == d.names and g.units == d.units and g.period_s == d.period_s
        for ch in g.names:
            assert np.array_equal(g[ch], d[ch]), f"{name}.{ch}"
    strain = mem["strain"]
    assert strain.units["t"] == "s" and strain.units["string.gauge_0.stress"] == "Pa"
    # 0.05 s at the 1e-4 s recording period: 500 rows (slots 0 .. 0.0499) or 501
    assert len(strain.t) in (500, 501), len(strain.t)
    assert mem.summary["blows"] >= 2, mem.summary


def test_a_bundled_scenario_loads_by_name_and_equals_the_file(short_paper):
    by_name = tophammer.load("paper", SHORT)
    assert by_name.text == short_paper.text
    assert "paper" in tophammer.bundled_scenarios()
