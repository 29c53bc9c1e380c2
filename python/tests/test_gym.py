"""tophammer/Drill-v0: the Gymnasium checker, vector environments, seeds, the reward's formula."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tophammer
import tophammer.gym as tgym
from conftest import SHORT

# short episodes: 30 ms of drilling in 10 ms steps
ENV = dict(scenario="paper", overrides=SHORT, time_limit_s=0.03)


@pytest.fixture(scope="module")
def env():
    return gym.make("tophammer/Drill-v0", **ENV).unwrapped


def test_the_environment_passes_the_gymnasium_checker(env):
    check_env(env, skip_render_check=True)


def test_the_same_seed_and_actions_give_the_same_episode_and_the_time_limit_truncates(env):
    def episode(seed):
        obs, _ = env.reset(seed=seed)
        out, rng = [obs], np.random.default_rng(5)
        while True:
            obs, r, term, trunc, info = env.step(env.action_space.low + rng.random(3) * (env.action_space.high - env.action_space.low))
            out.append(np.append(obs, r))
            if term or trunc:
                return np.concatenate(out), trunc, info

    a, trunc, info = episode(3)
    b, _, _ = episode(3)
    assert np.array_equal(a, b)
    assert trunc and math.isclose(info["t"], 0.03, abs_tol=1e-9), info


def test_the_reward_is_the_documented_weighted_sum_of_rate_jamming_contact_and_reflection(env):
    obs0, _ = env.reset(seed=0)
    obs, r, *_, info = env.step(np.array([160e5, 190e5, 1.3333e-3]))
    p = info["reward_parts"]
    rate = (obs[4] - env.scenario["drilling.initial_depth_m"]) / 0.01 * 60.0  # m/min
    assert math.isclose(p["rate"], rate, rel_tol=1e-12, abs_tol=1e-12)
    jam = max(0.0, obs[1] - 115e5) / 115e5
    assert math.isclose(p["jam"], jam, abs_tol=1e-15)
    w = {"rate": 1.0, "jam": 10.0, "contact": 1.0, "reflect": 1.0}
    want = w["rate"] * p["rate"] - w["jam"] * p["jam"] - w["contact"] * p["contact"] - w["reflect"] * p["reflect"]
    assert math.isclose(r, want, rel_tol=1e-12, abs_tol=1e-12)
    assert 0.0 <= p["contact"] <= 1.0 and 0.0 <= p["reflect"] <= 1.0 + 1e-9, p


@pytest.mark.parametrize(
    "action, key",
    [
        (np.array([np.nan, 190e5, 1e-3]), "feed_supply_pressure_pa"),
        (np.array([160e5, 1e9, 1e-3]), "rotation_supply_pressure_pa"),
        (np.array([160e5, 190e5]), "action"),
    ],
)
def test_a_bad_action_raises(env, action, key):
    env.reset(seed=0)
    with pytest.raises(tophammer.ScenarioError) as e:
        env.step(action)
    assert e.value.key == key


def test_the_environment_runs_in_a_vector_environment():
    envs = gym.vector.SyncVectorEnv([lambda: tgym.DrillEnv(**ENV) for _ in range(2)])
    obs, _ = envs.reset(seed=[1, 2])
    assert obs.shape == (2, len(tgym.OBSERVATION))
    for _ in range(2):  # 20 ms: the feed has started to move
        obs, rew, term, trunc, _ = envs.step(np.tile(envs.single_action_space.high, (2, 1)))
    assert obs.shape == (2, 7) and rew.shape == (2,)
    # the same actions on two drills of one scenario: the same physics (no sensor noise)
    assert np.array_equal(obs[0], obs[1])
    assert obs[0, 4] > 0.0, "drilled deeper than the initial depth (0 m) at full action"
    envs.close()


def test_the_environment_runs_in_an_async_vector_environment_of_subprocesses():
    envs = gym.vector.AsyncVectorEnv([lambda: tgym.DrillEnv(**ENV) for _ in range(2)])
    try:
        obs, _ = envs.reset(seed=[1, 2])
        for _ in range(2):
            obs, rew, *_ = envs.step(np.tile(envs.single_action_space.high, (2, 1)))
        assert obs.shape == (2, 7) and np.array_equal(obs[0], obs[1]), obs
    finally:
        envs.close()
