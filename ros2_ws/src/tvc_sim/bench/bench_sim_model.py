"""Real-time factor of the plant model core (no ROS): 10 s of a prescribed spool input.

Input: 2 Hz sine of 5 deg on both valves (HA2 a quarter period later), load 1,
advanced one 20 ms DAQ period at a time with the default 2 ms maximum step.
Prints ``sim_rtf_<joint>_<fluid>: X x`` (simulated time / wall time).
"""

import math
import time

import numpy as np

from tvc_model.params import load_platform
from tvc_sim.plant_model import PlantModel

DURATION = 10.0


def main() -> None:
    platform = load_platform()
    period = platform.daq.period
    amplitude = math.radians(5.0)
    w = 2.0 * math.pi * 2.0
    for joint in ('gimbaled', 'homokinetic'):
        for fluid in ('incompressible', 'compressible'):
            model = PlantModel(platform, joint, 'load1', fluid)
            model.advance(period, lambda t: np.zeros((2, np.size(t))))    # warm-up (loads the core)
            model.reset()
            t_start = time.perf_counter()
            for k in range(int(round(DURATION / period))):
                t0 = k * period

                def spool(t, t0=t0):
                    tt = t0 + np.atleast_1d(t)
                    return amplitude * np.vstack([np.sin(w * tt), np.cos(w * tt)])
                state = model.advance(period, spool)
            elapsed = time.perf_counter() - t_start
            assert np.all(np.isfinite(state.q))
            print(f'sim_rtf_{joint}_{fluid}: {DURATION / elapsed:.1f} x', flush=True)


if __name__ == '__main__':
    main()
