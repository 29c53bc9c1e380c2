"""Sweep throughput on a Dask LocalCluster: one worker against two (one thread each).

    python python/bench/bench_dask.py [--runs 4] [--duration 1.0]

A sweep of `--runs` paper runs (percussion flows from 60 to 100 L/min) of `--duration` s,
gauge recorded at 10 kHz in memory, each a Dask task running the scenario in Rust on a worker.
The clusters are started and warmed up (one task each) outside the timing; each sweep is
timed `--repeat` times, the median kept. Gain = time with one worker / time with two.
"""

import argparse
import statistics
import time

from dask.distributed import Client, LocalCluster

import tophammer


def timed_sweep(client, sc, vary, repeat):
    tophammer.sweep(sc, {"drilling.duration_s": [0.01]}, client=client)  # warm up the workers
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        tophammer.sweep(sc, vary, client=client)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    sc = tophammer.load("paper", {"drilling.duration_s": a.duration, "drilling.strain_period_s": 1e-4})
    flows = [(60 + 40 * i / max(1, a.runs - 1)) * 1e-3 / 60 for i in range(a.runs)]
    vary = {"drilling.commands.percussion_flow_m3_per_s": [{"constant": q} for q in flows]}
    medians = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
            with Client(cl) as client:
                medians[workers], times = timed_sweep(client, sc, vary, a.repeat)
        print(f"{workers} worker(s): {a.runs} runs of {a.duration} s: median {medians[workers]:.2f} s ({', '.join(f'{t:.2f}' for t in times)})")
    print(f"throughput gain of two workers: {medians[1] / medians[2]:.2f}")


if __name__ == "__main__":
    main()
