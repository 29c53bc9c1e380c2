"""Sweeps: the table of `tophammer sweep`, in process and on a Dask LocalCluster."""

import pytest

import tophammer
from conftest import PAPER, SHORT, set_args

BASE = {**SHORT, "drilling.duration_s": 0.03}
VARY = {
    "drill_string.boundary.d_axial_n_s_per_m": ["4e6", "5e6"],
    "drilling.commands.rotation_valve": ["0.6", "0.8"],
}


@pytest.fixture(scope="module")
def local_table():
    return tophammer.sweep(tophammer.load(PAPER, BASE), VARY, jobs=2)


def test_the_in_process_sweep_table_equals_the_cli_sweep_csv(tmp_path, cli, local_table):
    vary = [a for k, v in VARY.items() for a in ("--vary", f"{k}={','.join(v)}")]
    cli("sweep", PAPER, *set_args(BASE), *vary, "--jobs", "1", "--out", tmp_path / "s")
    assert local_table.csv == (tmp_path / "s" / "sweep.csv").read_text()
    assert len(local_table) == 4 and local_table.rows[2]["run"] == "run_0003"
    assert local_table.rows[2]["drilling.commands.rotation_valve"] == 0.6
    assert local_table.header[1] == "drill_string.boundary.d_axial_n_s_per_m [N s/m]"
    assert local_table.units["percussion_work_per_blow_j"] == "J"
    assert local_table.names[3:5] == ["simulated_s", "final_depth_m"], "the summary's order"


def test_a_sweep_into_a_folder_writes_the_table_and_one_results_folder_per_run(tmp_path, local_table):
    t = tophammer.sweep(tophammer.load(PAPER, BASE), VARY, jobs=1, out=tmp_path / "s")
    assert t.csv == local_table.csv, "the same table for one job and two"
    assert (tmp_path / "s" / "sweep.csv").read_text() == t.csv
    for key in VARY:
        assert (tmp_path / "s" / f"sweep_{key}.png").stat().st_size > 0, f"the plot against {key}"
    for i in range(1, 5):
        status = (tmp_path / "s" / f"run_{i:04d}" / "status.json").read_text()
        assert '"complete"' in status


def test_a_dask_local_cluster_sweep_equals_the_in_process_sweep(local_table):
    from dask import distributed
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            table = tophammer.sweep(tophammer.load(PAPER, BASE), VARY, client=client)
    assert table.csv == local_table.csv


def test_a_bad_varied_value_is_refused_before_any_run():
    with pytest.raises(tophammer.ScenarioError) as e:
        tophammer.sweep(tophammer.load(PAPER, BASE), {"drilling.duration_s": [0.01, -1.0]})
    assert e.value.key == "drilling.duration_s"
