"""The examples run (short): the PID and the random policy through the Gym environment."""

import importlib.util
import math
import pathlib

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def test_the_pid_and_random_policy_example_runs_and_reports_both_returns(capsys):
    spec = importlib.util.spec_from_file_location("pid_vs_random", EXAMPLES / "pid_vs_random.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    returns = mod.main(["--time-limit", "0.03", "--episodes", "1"])
    assert set(returns) == {"PID", "random"}
    assert all(len(r) == 1 and math.isfinite(r[0]) for r in returns.values()), returns
    out = capsys.readouterr().out
    assert "PID" in out and "random" in out
