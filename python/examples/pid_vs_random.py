"""A PID controller and a random policy through the Gymnasium environment tophammer/Drill-v0,
compared by their returns.

The PID holds the rotation pressure at a set point below the jamming limit of the reward
(115 bar) by backing the feed off (anti-jamming: a rising rotation pressure means the bit
bites too hard); the rotation supply stays at its nominal 190 bar and the percussion runs at
the top of the action space (120 L/min), as an operator runs it once the hole is collared. The
random policy samples the action space uniformly. Same scenario, same seeds.

On the paper scenario the return is dominated by the penetration rate, which eq. (29) ties to
the percussion (its flow times its pressure); the feed pressure moves it little (1.34 to 1.55
m/min from 60 to 160 bar over 0.3 s; above the feed supply's 160 bar nothing changes) and the
rotation supply not at all. So the PID wins by its percussion command (a mean return of 77.9
against 37.3 over three episodes of 1 s), not by its feed loop, which stays at the feed's upper
bound: the feed gets authority over what the rock receives with
the hammer and rock models of issue 21.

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
    # the PID's feed; rotation supply (nominal), percussion flow (full: the action's upper bound)
    fixed = (None, 190 * BAR, float(env.action_space.high[2]))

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
