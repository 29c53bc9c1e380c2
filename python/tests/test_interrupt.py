"""Ctrl-C stops a run from Python cleanly: KeyboardInterrupt, the folder finished as partial."""

import json
import signal
import subprocess
import sys
import time

from conftest import PAPER

SCRIPT = """
import sys, tophammer
sc = tophammer.load(sys.argv[1], {"drilling.duration_s": 30.0, "drilling.strain_period_s": 1e-3})
print("started", flush=True)
try:
    tophammer.run(sc, out=sys.argv[2])
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


def test_ctrl_c_ends_a_run_between_intervals_and_marks_its_folder_partial(tmp_path):
    out = tmp_path / "run"
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(PAPER), str(out)], stdout=subprocess.PIPE, text=True
    )
    assert p.stdout.readline().strip() == "started"
    # the run is under way once its folder exists (30 s simulated: far from done); a fixed
    # sleep could fall before that on a loaded machine
    deadline = time.monotonic() + 60
    while not (out / "status.json").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    stdout, _ = p.communicate(timeout=60)
    assert p.returncode == 0 and "interrupted" in stdout, stdout
    status = json.loads((out / "status.json").read_text())
    assert status["status"] == "partial", status
    assert "KeyboardInterrupt" in status["reason"], status
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and 0.0 <= summary["simulated_s"] < 30.0, summary
