"""No chamber pressure below absolute zero, in either fluid model, under overrunning loads."""

import math

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_sim.plant_model import PlantModel


@pytest.mark.parametrize('fluid', ['incompressible', 'compressible'])
@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_pressures_stay_above_vacuum(fluid, joint):
    p = load_platform()
    atm = p.hydraulics.atmospheric_pressure
    model = PlantModel(p, joint, 'load2', fluid)
    # heavy load tilted over, valves slammed between the stroke ends at 5 Hz:
    # gravity then drives the actuators faster than the valve feeds them
    model.reset(model.kinematics.joint.from_theta_phi(math.radians(12.0), math.radians(200.0)))
    lowest = np.inf
    cavitated = 0
    for k in range(60):
        sign = 1.0 if (k // 5) % 2 == 0 else -1.0
        angle = sign * p.valve.stroke * np.array([1.0, -1.0])
        s = model.advance(0.02, lambda t: np.repeat(angle[:, None], np.size(t), axis=1))
        pa, pb = s.pressure_a + atm, s.pressure_b + atm
        lowest = min(lowest, pa.min(), pb.min())
        cavitated += int(np.any(np.isclose(np.concatenate([pa, pb]), p.hydraulics.vapour_pressure)))
        assert np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.pressure_a))
    assert lowest >= p.hydraulics.vapour_pressure - 1e-6 > 0.0
    assert cavitated > 0          # the test does reach the vapour floor
