"""The seals' leakage above their rating (tvc_model.seal_leakage) where it acts: step halving and peaks.

The 15 deg load-2 circle (pi rad/s, P controller kp = 1e5 on the true lengths,
2 s from rest), where meter-out braking at the valve reversals takes the
rod sides past the 30 bar rating: the largest angle between the table axes at
2 ms and 1 ms maximum steps, and the largest chamber peak, for each oil model,
with the platform's seal conductance and with it at 0 (no bound).
"""

import dataclasses
import math

import numpy as np

from tvc_model.params import load_platform
from tvc_sim.plant_model import PlantModel


def circle(platform, fluid, max_step):
    model = PlantModel(platform, 'gimbaled', 'load2', fluid, max_step=max_step)
    kin, rpu, period = model.kinematics, platform.valve.rad_per_output_unit, platform.daq.period
    s, axes, peak = model.state, [], 0.0
    for k in range(int(round(2.0 / period))):
        desired = kin.lengths_for(math.radians(15.0), math.pi * k * period)
        theta_v = np.clip(1e5 * (desired - s.lengths), -200.0, 200.0) * rpu
        s = model.advance(period, lambda t, th=theta_v: np.repeat(th[:, None], np.size(t), axis=1))
        axes.append(s.rotation[:, 2])
        peak = max(peak, float(model.interval_peaks[0].max()))
    return np.array(axes), peak


def main() -> None:
    nominal = load_platform()
    unbounded = dataclasses.replace(nominal, actuator=dataclasses.replace(nominal.actuator,
                                                                          seal_leakage_conductance=0.0))
    for label, platform in (('seals', nominal), ('no_leak', unbounded)):
        for fluid in ('incompressible', 'compressible'):
            (a, peak), (b, _) = circle(platform, fluid, 2e-3), circle(platform, fluid, 1e-3)
            err = np.degrees(np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0))).max()
            print(f'sim_seal_step_halving_load2_15deg_{fluid}_{label}: {err:.4f} deg', flush=True)
            print(f'sim_seal_peak_load2_15deg_{fluid}_{label}: {peak * 1e-5:.1f} bar', flush=True)


if __name__ == '__main__':
    main()
