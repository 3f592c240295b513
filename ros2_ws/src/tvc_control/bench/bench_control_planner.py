"""Benchmark of the PDHV stepper planner (tvc_model.stepper), the work of ``tvc_control planner``.

Plans one valve every 20 ms (the DAQ period) for a random demand sequence
that mixes small corrections, full-stroke jumps and reversals mid-motion, and
times each ``StepperPlanner.plan`` call.  Also prints the corner frequencies
of the swing envelope (fig. 4.10) computed from the planner.

Prints ``planner_plan_time_p50``, ``planner_plan_time_p99`` (us) and
``planner_envelope_corner_{stroke,velocity,motion}`` (Hz).
"""
import time

import numpy as np

from tvc_model.params import load_platform
from tvc_model.stepper import StepperPlanner, envelope_corners

N_PLANS = 20000


def main() -> None:
    platform = load_platform()
    valve, period = platform.valve, platform.daq.period
    rng = np.random.default_rng(1)
    # 80 %: a small correction of the last demand; 20 %: a jump anywhere (beyond the stroke too).
    demands = np.empty(N_PLANS)
    last = 0.0
    for k in range(N_PLANS):
        if rng.random() < 0.2:
            last = rng.uniform(-1.2, 1.2) * valve.stroke
        else:
            last = float(np.clip(last + rng.normal(0.0, 10 * valve.step_angle), -valve.stroke, valve.stroke))
        demands[k] = last
    planner = StepperPlanner(valve)
    times = np.empty(N_PLANS)
    for k, target in enumerate(demands):
        t0 = time.perf_counter_ns()
        planner.plan(k * period, float(target))
        times[k] = time.perf_counter_ns() - t0
    print(f'planner_plan_time_p50: {np.percentile(times, 50) * 1e-3:.1f} us')
    print(f'planner_plan_time_p99: {np.percentile(times, 99) * 1e-3:.1f} us')
    for name, f in envelope_corners(valve).items():
        print(f'planner_envelope_corner_{name}: {f:.3f} Hz')


if __name__ == '__main__':
    main()
