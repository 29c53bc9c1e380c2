"""A PID controller and a random policy through the Gymnasium environment tophammer/Drill-v0,
compared by their returns.

The PID holds the rotation pressure at a set point below the jamming limit of the reward
(115 bar) by backing the feed off (anti-jamming: a rising rotation pressure means the bit
bites too hard); the rotation supply and the percussion flow stay fixed. The random policy
samples the action space uniformly. Same scenario, same seeds.

    python python/examples/pid_vs_random.py                 # 3 episodes of 1 s each
    python python/examples/pid_vs_random.py --time-limit 0.05 --episodes 1   # (the test)
"""

import argparse

import gymnasium as gym
import numpy as np

import tophammer.gym  # noqa: F401  (registers tophammer/Drill-v0)

BAR = 1e5
LPM = 1e-3 / 60.0


class Pid:
    """PI(D) on the rotation pressure [Pa] -> feed supply pressure [Pa], with anti-windup."""

    def __init__(self, dt, setpoint=100 * BAR, kp=1.0, ki=40.0, kd=0.0, u0=150 * BAR, lo=20 * BAR, hi=200 * BAR):
        self.dt, self.setpoint, self.kp, self.ki, self.kd = dt, setpoint, kp, ki, kd
        self.u0, self.lo, self.hi = u0, lo, hi
        self.integral, self.last_error = 0.0, 0.0

    def __call__(self, obs):
        error = self.setpoint - obs[1]  # obs[1]: rotation pressure [Pa]
        derivative = (error - self.last_error) / self.dt
        self.last_error = error
        u = self.u0 + self.kp * error + self.ki * self.integral + self.kd * derivative
        if self.lo < u < self.hi:  # integrate only while not saturated (anti-windup)
            self.integral += error * self.dt
        return float(np.clip(u, self.lo, self.hi))


def episode(env, make_policy, seed):
    """The return of one episode from seed `seed` with a fresh policy of `make_policy()`."""
    policy = make_policy()
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += reward
        done = terminated or truncated
    return total


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=1.0, help="episode length [s]")
    args = ap.parse_args(argv)
    env = gym.make("tophammer/Drill-v0", scenario=args.scenario, time_limit_s=args.time_limit).unwrapped
    fixed = (None, 190 * BAR, 100 * LPM)  # the PID's feed; rotation supply, percussion flow

    def pid_policy():
        pid = Pid(env.control_period_s)
        return lambda obs: np.array([pid(obs), fixed[1], fixed[2]])

    rng = np.random.default_rng(0)

    def random_policy():
        low, high = env.action_space.low, env.action_space.high
        return lambda obs: low + rng.random(3) * (high - low)

    returns = {}
    for name, policy in (("PID", pid_policy), ("random", random_policy)):
        returns[name] = [episode(env, policy, seed) for seed in range(args.episodes)]
        print(f"{name:>6}: mean return {np.mean(returns[name]):9.3f}  ({', '.join(f'{r:.3f}' for r in returns[name])})")
    return returns


if __name__ == "__main__":
    main()
