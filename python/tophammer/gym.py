"""The drill as a Gymnasium environment: ``tophammer/Drill-v0``.

    import gymnasium as gym, tophammer.gym
    env = gym.make("tophammer/Drill-v0", scenario="paper")

One environment step holds the action for ``control_period_s`` (default 10 ms, whole exchange
intervals) on the coupled drill of the scenario (any bundled name, TOML file or ``Scenario``,
with ``overrides``); the sensors' noise and delay are the scenario's ``[controller.sensors]``.

Observation (float64, SI units): what a rig's sensors read at the end of the step::

    0 feed_pressure_a_pa         feed cylinder side-A pressure [Pa]
    1 rotation_pressure_a_pa     rotation motor port-A pressure [Pa]
    2 feed_velocity_m_per_s      feed speed [m/s]
    3 rotation_speed_rad_per_s   rotation speed [rad/s]
    4 depth_m                    hole depth [m]
    5 incident_wave_energy_j     E_i of the last blow analysed at gauge 0 [J]
    6 reflected_wave_energy_j    E_r = (E_r / E_i) E_i of that blow [J]

Action (float64 ``Box`` with physical bounds, ``action_low`` / ``action_high``)::

    0 feed_supply_pressure_pa      feed pump set point [Pa]        default [20, 200] bar
    1 rotation_supply_pressure_pa  rotation pump supply [Pa]       default [50, 250] bar
    2 percussion_flow_m3_per_s     percussion flow [m^3/s]         default [20, 120] L/min

The feed and rotation valves and the percussion pressure stay at the scenario's schedules at
t = 0. An action outside the bounds, of another shape or not finite raises
``tophammer.ScenarioError`` (it is not clipped).

Reward of a step of length dt, from the readings (so from what the sensors see)::

    r =   w_rate    * (depth - depth_before) / dt * 60           penetration rate [m/min]
        - w_jam     * max(0, p_rot - p_jam) / p_jam              jamming: rotation pressure
                                                                 over the limit, relative
        - w_contact * poor_contact_time_in_step / dt             poor bit-rock contact (the
                                                                 share of the step the
                                                                 boundary pulls the bit, true)
        - w_reflect * sum(E_r) / sum(E_i) over the step's blows  energy reflected from the bit

with the defaults w_rate = 1, w_jam = 10, p_jam = 115 bar (the anti-jamming scenario's
set point), w_contact = 1, w_reflect = 1. An episode terminates when the depth reaches
``target_depth_m`` (default: the scenario's initial depth + 20 mm) and is truncated at
``time_limit_s`` of drilling (default 1 s). ``reset(seed=...)`` is reproducible: the seed fixes
the sensors' noise streams.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Sequence, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import Drill, Scenario, _refused, load

BAR = 1e5
LPM = 1e-3 / 60.0

#: The reading behind each observation entry (the last is derived: E_r = fraction * E_i).
OBSERVATION = (
    "feed_pressure_a_pa",
    "rotation_pressure_a_pa",
    "feed_velocity_m_per_s",
    "rotation_speed_rad_per_s",
    "depth_m",
    "incident_wave_energy_j",
    "reflected_wave_energy_j",
)
#: The command channel behind each action entry.
ACTION = ("feed_supply_pressure_pa", "rotation_supply_pressure_pa", "percussion_flow_m3_per_s")
#: Default action bounds (SI): feed 20-200 bar, rotation 50-250 bar, percussion 20-120 L/min
#: (the percussion tables end at 120 L/min).
ACTION_LOW = (20.0 * BAR, 50.0 * BAR, 20.0 * LPM)
ACTION_HIGH = (200.0 * BAR, 250.0 * BAR, 120.0 * LPM)

ENV_ID = "tophammer/Drill-v0"


class DrillEnv(gym.Env):
    """The coupled drill of a scenario as a Gymnasium environment (module doc: spaces, reward,
    episode ends)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: Union[str, Scenario] = "paper",
        overrides: Any = None,
        control_period_s: float = 0.01,
        time_limit_s: float = 1.0,
        target_depth_m: Optional[float] = None,
        action_low: Sequence[float] = ACTION_LOW,
        action_high: Sequence[float] = ACTION_HIGH,
        jam_pressure_pa: float = 115.0 * BAR,
        weights: Optional[Dict[str, float]] = None,
        render_mode: Optional[str] = None,
    ):
        super().__init__()
        self.scenario = load(scenario, overrides)
        self.drill = Drill(self.scenario)
        self.control_period_s = _positive("control_period_s", control_period_s)
        self.time_limit_s = _positive("time_limit_s", time_limit_s)
        depth0 = float(self.scenario["drilling.initial_depth_m"])
        self.target_depth_m = depth0 + 0.02 if target_depth_m is None else float(target_depth_m)
        self.jam_pressure_pa = _positive("jam_pressure_pa", jam_pressure_pa)
        self.weights = {"rate": 1.0, "jam": 10.0, "contact": 1.0, "reflect": 1.0}
        self.weights.update(weights or {})
        low = np.asarray(action_low, dtype=np.float64)
        high = np.asarray(action_high, dtype=np.float64)
        if low.shape != (3,) or high.shape != (3,) or not np.all(low <= high):
            raise _refused("action_low, action_high", (low, high), "three bounds each, low <= high")
        self.action_space = spaces.Box(low, high, dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(OBSERVATION),), dtype=np.float64)
        self.render_mode = render_mode
        self._depth = depth0
        self._poor_contact_s = 0.0

    def _observe(self, r: Dict[str, Any]) -> np.ndarray:
        e_i = r["incident_wave_energy_j"]
        return np.array(
            [
                r["feed_pressure_a_pa"],
                r["rotation_pressure_a_pa"],
                r["feed_velocity_m_per_s"],
                r["rotation_speed_rad_per_s"],
                r["depth_m"],
                e_i,
                r["reflected_wave_fraction"] * e_i,
            ],
            dtype=np.float64,
        )

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> Tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        r = self.drill.reset(int(self.np_random.integers(2**63)))
        self._depth = float(self.scenario["drilling.initial_depth_m"])
        self._poor_contact_s = 0.0
        return self._observe(r), {"t": self.drill.t}

    def _commands(self, action: Any) -> Dict[str, float]:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (3,):
            raise _refused("action", f"shape {a.shape}", f"must have shape (3,): {', '.join(ACTION)}")
        low, high = self.action_space.low, self.action_space.high
        for name, x, lo, hi in zip(ACTION, a, low, high):
            if not (np.isfinite(x) and lo <= x <= hi):
                raise _refused(name, x, f"must be in [{lo}, {hi}] (the action space)")
        return dict(zip(ACTION, (float(x) for x in a)))

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, dict]:
        r = self.drill.step(self._commands(action), self.control_period_s)
        dt = self.control_period_s
        poor = self.drill.totals()["poor_contact_time_s"]
        blows = r["blows"]
        e_i = float(np.sum(blows["wave.incident_energy"]))
        parts = {
            "rate": (r["depth_m"] - self._depth) / dt * 60.0,
            "jam": max(0.0, r["rotation_pressure_a_pa"] - self.jam_pressure_pa) / self.jam_pressure_pa,
            "contact": (poor - self._poor_contact_s) / dt,
            "reflect": float(np.sum(blows["wave.reflected_energy"])) / e_i if e_i > 0 else 0.0,
        }
        w = self.weights
        reward = (
            w["rate"] * parts["rate"]
            - w["jam"] * parts["jam"]
            - w["contact"] * parts["contact"]
            - w["reflect"] * parts["reflect"]
        )
        self._depth, self._poor_contact_s = r["depth_m"], poor
        terminated = bool(r["depth_m"] >= self.target_depth_m)
        truncated = bool(self.drill.t >= self.time_limit_s - 1e-9) and not terminated
        info = {"t": self.drill.t, "blows": len(blows["wave.t_blow"]), "reward_parts": parts}
        return self._observe(r), float(reward), terminated, truncated, info


def _positive(key: str, x: float) -> float:
    x = float(x)
    if not (np.isfinite(x) and x > 0):
        raise _refused(key, x, "must be > 0")
    return x


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="tophammer.gym:DrillEnv")
