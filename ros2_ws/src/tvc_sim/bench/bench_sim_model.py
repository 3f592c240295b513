"""Real-time factor of the plant model core (no ROS): 10 s of a prescribed spool input.

Input: 2 Hz sine of 5 deg on both valves (HA2 a quarter period later), load 1,
advanced one 20 ms DAQ period at a time with the default 2 ms maximum step,
for each joint, oil model and supply model (the pumps of
:mod:`tvc_model.supply`, the default, or the thesis's constant pressure).
Prints ``sim_rtf_<joint>_<fluid>: X x`` (simulated time / wall time, pump
supply) and ``sim_rtf_cpu_<joint>_<fluid>_<supply>: X x`` (simulated time /
CPU time of the thread, the figure that survives a loaded machine; the
median of three 10 s runs).
"""

import math
import time

import numpy as np

from tvc_model.params import load_platform
from tvc_sim.plant_model import PlantModel

DURATION = 10.0
REPEATS = 3


def run(model: PlantModel, period: float) -> tuple[float, float]:
    """Wall and thread-CPU seconds of DURATION s of the sine input, from rest."""
    amplitude = math.radians(5.0)
    w = 2.0 * math.pi * 2.0
    model.reset()
    t_start, c_start = time.perf_counter(), time.thread_time()
    for k in range(int(round(DURATION / period))):
        t0 = k * period

        def spool(t, t0=t0):
            tt = t0 + np.atleast_1d(t)
            return amplitude * np.vstack([np.sin(w * tt), np.cos(w * tt)])
        state = model.advance(period, spool)
    wall, cpu = time.perf_counter() - t_start, time.thread_time() - c_start
    assert np.all(np.isfinite(state.q))
    return wall, cpu


def main() -> None:
    platform = load_platform()
    period = platform.daq.period
    for joint in ('gimbaled', 'homokinetic'):
        for fluid in ('incompressible', 'compressible'):
            for supply in ('pump', 'constant'):
                model = PlantModel(platform, joint, 'load1', fluid, supply=supply)
                model.advance(period, lambda t: np.zeros((2, np.size(t))))    # warm-up (loads the core)
                runs = [run(model, period) for _ in range(REPEATS)]
                wall = float(np.median([r[0] for r in runs]))
                cpu = float(np.median([r[1] for r in runs]))
                if supply == 'pump':
                    print(f'sim_rtf_{joint}_{fluid}: {DURATION / wall:.1f} x', flush=True)
                print(f'sim_rtf_cpu_{joint}_{fluid}_{supply}: {DURATION / cpu:.1f} x', flush=True)


if __name__ == '__main__':
    main()
