"""The FMU from a master's side (fmpy): validation, a simulation with an input table against
`tophammer run` replaying the same commands, state save and restore, and a closed loop."""

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import run_drill, write_fmu

H = 1e-4  # the paper's exchange interval [s]: communication points lie on its multiples


def test_fmpy_validation_reports_no_problem(paper_fmu):
    problems = validate_fmu(str(paper_fmu))
    assert problems == [], problems


def test_model_description_has_units_and_causalities(paper_fmu):
    md = read_model_description(str(paper_fmu))
    v = {x.name: x for x in md.modelVariables}
    assert v["feed_supply_pressure_pa"].causality == "input"
    assert v["feed_supply_pressure_pa"].unit == "Pa"
    assert v["rotation_speed_rad_per_s"].causality == "output"
    assert v["rock_profile.layer_0.k_axial_n_per_m"].variability == "tunable"
    assert v["drill_string.rod.length_m"].variability == "fixed"
    assert float(v["drill_string.rod.length_m"].start) == 3.1
    assert {u.name for u in md.unitDefinitions} >= {"Pa", "m", "m/s", "rad/s", "m3/s", "J"}


# The commands as an input table and as the scenario's series: points on multiples of H
FLOW = [(0.0, 1.0e-3), (0.012, 1.5e-3), (0.03, 1.2e-3)]  # m^3/s
FEED = [(0.0, 160e5), (0.02, 130e5), (0.03, 130e5)]  # Pa


def series(points):
    return "{ series = [" + ", ".join(f"[{t!r}, {v!r}]" for t, v in points) + "] }"


def test_outputs_equal_tophammer_run_with_the_commands_replayed(paper_fmu, tmp_path):
    t_end = 0.03
    times = sorted({t for t, _ in FLOW + FEED})
    table = np.array(
        [(t, np.interp(t, *zip(*FLOW)), np.interp(t, *zip(*FEED))) for t in times],
        dtype=[("time", float), ("percussion_flow_m3_per_s", float),
               ("feed_supply_pressure_pa", float)])
    res = simulate_fmu(str(paper_fmu), stop_time=t_end, output_interval=H, input=table,
                       output=["depth_m", "feed_velocity_m_per_s", "feed_pressure_a_pa",
                               "feed_pump_pressure_pa", "rotation_pressure_a_pa",
                               "rotation_speed_rad_per_s", "rock_d_axial_n_s_per_m",
                               "wave_incident_energy_j", "blows"])
    run = run_drill("paper.toml", tmp_path / "run", [
        f"drilling.duration_s={t_end}", f"drilling.drill_period_s={H}",
        f"drilling.strain_period_s={H}",
        f"drilling.commands.percussion_flow_m3_per_s={series(FLOW)}",
        f"drilling.commands.feed_supply_pressure_pa={series(FEED)}"])
    n = len(run["depth"])
    assert n >= 290 and res["blows"][-1] >= 1, (n, res["blows"][-1])
    np.testing.assert_allclose(res["time"][:n], run["t"], rtol=0, atol=1e-12)
    pairs = {"depth_m": "depth", "feed_velocity_m_per_s": "feed.v",
             "feed_pressure_a_pa": "feed.p_a", "feed_pump_pressure_pa": "feed.p_s",
             "rotation_pressure_a_pa": "rotation.p_a", "rotation_speed_rad_per_s":
             "rotation.speed", "rock_d_axial_n_s_per_m": "rock.d_axial",
             "wave_incident_energy_j": "wave.incident_energy", "blows": "percussion.blows"}
    for out, chan in pairs.items():
        got, want = np.asarray(res[out][:n], float), np.asarray(run[chan])
        # the same model on inputs interpolated by two codes (fmpy's, the scenario's series):
        # equal to rounding, 1e-9 of each channel's scale (the CSV's 17 digits are exact)
        tol = 1e-9 * max(np.abs(want).max(), 1e-30)
        err = np.abs(got - want).max()
        assert err <= tol, f"{out}: max deviation {err:e}, tolerance {tol:e}"


def open_fmu(path, name):
    md = read_model_description(str(path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def test_state_saved_stepped_restored_and_repeated_gives_the_same_outputs(paper_fmu):
    fmu, vr = open_fmu(paper_fmu, "state")
    outs = [vr[n] for n in ("depth_m", "gauge_0_strain", "feed_pressure_a_pa")]
    h = 10 * H
    for k in range(3):
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    state, t0 = fmu.getFMUState(), 3 * h
    blob = fmu.serializeFMUState(state)

    def steps():
        for k in range(3):
            fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
        return fmu.getFloat64(outs)

    first = steps()
    fmu.setFMUState(state)
    assert steps() == first
    fmu.setFMUState(fmu.deserializeFMUState(blob))
    assert steps() == first
    fmu.terminate()
    fmu.freeInstance()


def rotation_limited_feed(p_rot):
    """The master's law: 125 bar of feed supply, less 3 bar per bar of rotation pressure
    above 100 bar, at least 40 bar."""
    return min(125e5, max(40e5, 125e5 - 3.0 * (p_rot - 100e5)))


def drive(path, name, law, t_end, h):
    """Steps the FMU at path every h to t_end with the feed supply of law(rotation pressure)
    (None: the scenario's); returns the rotation pressures, feed supplies and depths."""
    fmu, vr = open_fmu(path, name)
    p_rot, supply, depth = [], [], []
    t = 0.0
    while t < t_end - 1e-12:
        p, d = fmu.getFloat64([vr["rotation_pressure_a_pa"], vr["depth_m"]])
        if law is not None:
            fmu.setFloat64([vr["feed_supply_pressure_pa"]], [law(p)])
        p_rot.append(p)
        depth.append(d)
        supply.append(fmu.getFloat64([vr["feed_supply_pressure_pa"]])[0])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    fmu.terminate()
    fmu.freeInstance()
    return np.array(p_rot), np.array(supply), np.array(depth)


def test_closed_loop_master_backs_the_feed_off_when_the_rotation_pressure_rises(tmp_path):
    # the anti-jamming hole (a hard band at 15 mm) entered from 13 mm, without its built-in
    # controller: the master is the controller; open loop at the law's top feed supply
    over = ["controller.kind=\"none\"", "drilling.initial_depth_m=0.013",
            "drilling.commands.feed_supply_pressure_pa={ constant = 125e5 }"]
    fmu = write_fmu("anti_jamming.toml", tmp_path / "aj.fmu", over)
    t_end, h = 0.25, 1e-3  # h = 20 H of this scenario
    p_open, _, d_open = drive(fmu, "open", None, t_end, h)
    p_closed, supply, d_closed = drive(fmu, "closed", rotation_limited_feed, t_end, h)
    assert p_open.max() > 110e5, f"open loop: the band raises the rotation pressure, peak {p_open.max():.4e} Pa"
    # the law acted: the feed supply was backed off while the rotation pressure was high
    assert supply.min() < 110e5, f"lowest feed supply {supply.min():.4e} Pa"
    backed = supply < 125e5
    assert np.all(p_closed[backed] > 100e5), "backed off only above 100 bar of rotation pressure"
    # and it kept the rotation pressure lower than the open loop did, still drilling
    # (measured: 142 bar open, 130 bar closed, the feed backed off to 40 bar)
    assert p_closed.max() < p_open.max() - 5e5, (p_closed.max(), p_open.max())
    assert d_closed[-1] > 0.013 + 1e-3, f"depth {d_closed[-1]} m: the closed loop still drills"
