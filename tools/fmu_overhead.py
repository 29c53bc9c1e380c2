"""The per-step overhead of the drill FMU from a Python master (fmpy), for docs/performance.md.

The same 0.1 s of drilling (from a state after 0.05 s, restored before each pass) is stepped
with communication steps of n = 1, 10 and 100 exchange intervals H; a master's loop sets the
six inputs, calls fmi3DoStep and gets every Float64 output at each step. The wall time of a
pass is

    T(n) = (N / n) a + N b          N = 0.1 s / H intervals

so a fit over n separates a, the cost of one communication step (the master's three calls
through ctypes, the FMU's wrapper and its outputs), from b, the drill's own cost per interval.
The fmi3DoStep call alone is timed the same way.

    python tools/fmu_overhead.py drill.fmu [repeats]
"""

import sys
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave


def main(path, repeats=3):
    md = read_model_description(path)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="overhead")
    fmu.instantiate()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    big_h = float(md.coSimulation.fixedInternalStepSize)
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    in_vr = [v.valueReference for v in inputs]
    in_x = [float(v.start) for v in inputs]
    out_vr = [v.valueReference for v in md.modelVariables
              if v.causality == "output" and v.type == "Float64"]
    warm = round(0.05 / big_h)
    for k in range(warm // 10):
        fmu.doStep(currentCommunicationPoint=k * 10 * big_h, communicationStepSize=10 * big_h)
    t0 = warm // 10 * 10 * big_h
    state = fmu.getFMUState()
    n_total = round(0.1 / big_h)

    def run(n, full):
        fmu.setFMUState(state)
        h = n * big_h
        s = time.perf_counter()
        for k in range(n_total // n):
            if full:
                fmu.setFloat64(in_vr, in_x)
            fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
            if full:
                fmu.getFloat64(out_vr)
        return time.perf_counter() - s

    ns = [1, 10, 100]
    for full in (True, False):
        best = {n: min(run(n, full) for _ in range(repeats)) for n in ns}
        # T(n) = (N/n) a + N b: least squares in (a, b)
        A = np.array([[n_total / n, n_total] for n in ns])
        (a, b), *_ = np.linalg.lstsq(A, np.array([best[n] for n in ns]), rcond=None)
        what = "set 6 inputs + doStep + get outputs" if full else "doStep alone"
        print(f"{what}: " + ", ".join(f"n={n}: {best[n]:.3f} s" for n in ns)
              + f"; per step a = {a * 1e6:.1f} us, per interval b = {b * 1e6:.1f} us"
              + f" ({len(out_vr)} outputs, H = {big_h} s, N = {n_total})")
    fmu.freeFMUState(state)
    fmu.terminate()
    fmu.freeInstance()


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3)
