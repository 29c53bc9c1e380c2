"""Bad input raises tophammer.ScenarioError (key, value, allowed), never crashes the interpreter."""

import math

import numpy as np
import pytest

import tophammer
from conftest import PAPER


def test_an_out_of_range_value_raises_with_key_value_allowed_and_the_cli_message(cli):
    with pytest.raises(tophammer.ScenarioError) as e:
        tophammer.load(PAPER, {"drilling.duration_s": -1.0})
    err = e.value
    assert isinstance(err, ValueError)
    assert err.key == "drilling.duration_s" and float(err.value) == -1.0, (err.key, err.value)
    assert err.allowed and "must be" in err.allowed, err.allowed
    # the message is the command line's (`tophammer validate`), word for word
    out = cli("validate", PAPER, "--set", "drilling.duration_s=-1.0", check=False)
    assert out.returncode != 0
    assert f"error: {err}" in out.stderr, (str(err), out.stderr)


def test_an_unknown_key_raises_and_names_it(cli):
    with pytest.raises(tophammer.ScenarioError) as e:
        tophammer.load(PAPER, ["drilling.no_such_key=1"])
    assert "no_such_key" in str(e.value)
    out = cli("validate", PAPER, "--set", "drilling.no_such_key=1", check=False)
    assert f"error: {e.value}" in out.stderr, (str(e.value), out.stderr)


def test_get_and_set_read_and_change_a_value_and_a_refused_set_changes_nothing(short_paper):
    sc = short_paper.with_overrides({})
    assert sc["drilling.duration_s"] == 0.05
    assert sc.get("rock_profile.layers[0].to_m") == 100.0
    sc["drilling.commands.feed_valve"] = {"constant": 0.5}
    assert sc.get("drilling.commands.feed_valve") == {"constant": 0.5}
    with pytest.raises(tophammer.ScenarioError) as e:
        sc.set("drill_string.rod.area_m2", -1.0)
    assert e.value.key == "drill_string.rod.area_m2"
    assert sc.overrides[-1].startswith("drilling.commands.feed_valve="), "the refused set is not kept"
    with pytest.raises(tophammer.ScenarioError):
        sc.get("drilling.nothing")


@pytest.fixture(scope="module")
def drill(short_paper):
    return tophammer.Drill(short_paper)


@pytest.mark.parametrize(
    "commands, key",
    [
        ({"feed_supply_pressure_pa": math.nan}, "feed_supply_pressure_pa"),
        ({"feed_valve": 2.0}, "feed_valve"),
        ({"percussion_flow_m3_per_s": -1e-3}, "percussion_flow_m3_per_s"),
        ({"no_such_command": 1.0}, "no_such_command"),
        (np.zeros((2, 3)), "commands"),
        ([1.0, 2.0], "commands"),
        ("feed", "commands"),
    ],
)
def test_a_bad_command_raises_and_the_drill_is_untouched(drill, commands, key):
    before = drill.get_state()
    with pytest.raises(tophammer.ScenarioError) as e:
        drill.step(commands, 0.001)
    assert e.value.key == key, (e.value.key, str(e.value))
    assert drill.get_state() == before, "nothing was stepped"


@pytest.mark.parametrize("duration", [math.nan, -1.0, 0.0, math.inf])
def test_a_bad_duration_raises(drill, duration):
    with pytest.raises(tophammer.ScenarioError) as e:
        drill.step(None, duration)
    assert e.value.key == "duration"


def test_a_state_that_is_not_one_raises(drill):
    with pytest.raises(tophammer.ScenarioError) as e:
        tophammer.DrillState.from_bytes(b"not a state")
    assert e.value.key == "state"
    # the interpreter and the drill still work
    r = drill.step(None, 0.001)
    assert r["t"] <= drill.t


def test_an_unknown_bundled_scenario_raises():
    with pytest.raises(tophammer.ScenarioError) as e:
        tophammer.load("no_such_scenario")
    assert e.value.key == "scenario" and "paper" in e.value.allowed
