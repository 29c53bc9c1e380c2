"""The drill step by step: equal to the full run, forks through pickle, seeds, per-blow waves."""

import pickle

import numpy as np

import tophammer
from conftest import SHORT


def _step_to(drill, t_end, period=0.01, commands=None):
    readings = None
    blows = []
    while drill.t < t_end - 1e-9:
        readings = drill.step(commands, min(period, t_end - drill.t))
        blows.append(readings["blows"])
    return readings, blows


def test_stepping_with_the_schedules_commands_equals_the_full_run(short_paper):
    full = tophammer.run(short_paper)
    drill = tophammer.Drill(short_paper)
    _, blows = _step_to(drill, SHORT["drilling.duration_s"])
    stepped = drill.summary()
    # the same intervals with the same (constant) commands: every figure equal, bit for bit,
    # the peak gauge stress too (taken from every string step, recorded or not)
    assert full.summary["peak_gauge_stress_pa"] < -1e8, "a blow's compression recorded"
    assert stepped == full.summary
    # the per-blow wave analysis of the steps is the run's `blows` group, blow for blow
    for ch, _unit in tophammer.BLOW_CHANNELS:
        got = np.concatenate([b[ch] for b in blows])
        assert np.array_equal(got, full["blows"][ch]), ch
    assert full.summary["wave_blows_analysed"] == len(full["blows"].t) >= 1


def test_a_state_pickled_mid_run_continues_identically(short_paper):
    a = tophammer.Drill(short_paper)
    cmds = {"feed_supply_pressure_pa": 140e5, "percussion_flow_m3_per_s": 1.2e-3}
    _step_to(a, 0.02, commands=cmds)
    saved = pickle.loads(pickle.dumps(a.get_state()))
    assert saved == a.get_state() and saved.t == a.t
    ra, _ = _step_to(a, 0.04)
    b = tophammer.Drill(short_paper)  # a fresh drill (own stepper), forked from the state
    b.set_state(saved)
    assert b.commands == a.commands == {**b.commands, **cmds}, "the state's last commands"
    rb, _ = _step_to(b, 0.04)
    assert b.get_state() == a.get_state(), "the fork must continue bit for bit"
    for k in ra["blows"]:
        assert np.array_equal(ra["blows"][k], rb["blows"][k]), k
    readings = [{k: v for k, v in r.items() if k != "blows"} for r in (ra, rb)]
    assert readings[0] == readings[1]


def test_reset_with_a_seed_reproduces_the_sensor_noise_and_another_seed_changes_it(short_paper):
    noisy = short_paper.with_overrides({"controller.sensors.pressure_noise_pa": 1e5})
    drill = tophammer.Drill(noisy)

    def readings(seed):
        drill.reset(seed)
        return drill.step(None, 0.005)["feed_pressure_a_pa"]

    first = readings(1)
    assert readings(1) == first, "the same seed, the same noise"
    other = readings(2)
    # sigma = 1e5 Pa: two independent draws differ (equal with probability zero)
    assert other != first
    assert abs(other - first) < 10 * 1e5 * 2**0.5, "a noise difference, not a different run"
