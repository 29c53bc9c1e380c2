"""The Python overhead of one 10 ms step, and env steps per second (paper scenario).

    python python/bench/bench_step.py [--steps 300]

Build the wheel in release first (`cd python && maturin build --release`, then pip install it).
Overhead of a step = wall time of `Drill.step` seen from Python less the wall time of its Rust
work (`Drill.last_step_rust_s`: `Drill::advance` alone), over the Rust time. The step API
records nothing (gauge recording off). Env steps per second: `tophammer/Drill-v0` with random
actions, 10 ms per step, episodes of 1 s (resets included).
"""

import argparse
import time

import gymnasium as gym
import numpy as np

import tophammer
import tophammer.gym  # noqa: F401


def step_overhead(steps):
    drill = tophammer.Drill(tophammer.load("paper"))
    for _ in range(10):  # warm up: the first blows, the caches
        drill.step(None, 0.01)
    py, rust = [], []
    for _ in range(steps):
        t0 = time.perf_counter()
        drill.step(None, 0.01)
        py.append(time.perf_counter() - t0)
        rust.append(drill.last_step_rust_s)
    py, rust = np.array(py), np.array(rust)
    over = (py - rust) / rust
    print(f"step of 10 ms, {steps} steps: Python {np.median(py) * 1e3:.3f} ms, Rust {np.median(rust) * 1e3:.3f} ms (medians)")
    print(f"  overhead per step: median {np.median(py - rust) * 1e6:.1f} us = {np.median(over) * 100:.2f} % of the Rust work; total {100 * (py.sum() - rust.sum()) / rust.sum():.2f} %")


def env_rate(steps):
    env = gym.make("tophammer/Drill-v0", scenario="paper", time_limit_s=1.0)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    low, high = env.action_space.low, env.action_space.high
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(low + rng.random(3) * (high - low))
        if term or trunc:
            env.reset()
    wall = time.perf_counter() - t0
    print(f"env: {steps} steps of 10 ms in {wall:.2f} s: {steps / wall:.1f} steps/s (real-time factor {steps * 0.01 / wall:.2f})")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=300)
    a = ap.parse_args()
    step_overhead(a.steps)
    env_rate(a.steps)
