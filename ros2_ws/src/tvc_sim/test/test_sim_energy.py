"""Energy of the free platform (no actuators, no friction) under gravity is conserved."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tvc_model.params import load_platform
from tvc_sim.dynamics import RigidBodyDynamics
from tvc_sim.plant_model import PlantModel

# Hanging below O (theta = 2.6 rad) with a spin about the vertical: a 3-D
# spherical-pendulum motion in which both coordinates move for the whole 10 s.
START_TILT, START_AZIMUTH, START_RATES = 2.6, 0.4, np.array([0.8, -0.5])


@pytest.fixture(scope='module')
def platform():
    return load_platform()


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
@pytest.mark.parametrize('load', ['none', 'load2'])
def test_equations_conserve_energy(platform, joint, load):
    """The Newton-Euler equations themselves (DOP853, tight tolerances): drift <= 1e-6 over 10 s."""
    dyn = RigidBodyDynamics(platform, joint, load)
    q0 = dyn.joint.from_theta_phi(START_TILT, START_AZIMUTH)
    zero = np.zeros(2)

    def rhs(_t, y):
        return np.concatenate([y[2:], dyn.acceleration(y[:2], y[2:], zero)])

    sol = solve_ivp(rhs, (0.0, 10.0), np.concatenate([q0, START_RATES]), method='DOP853',
                    rtol=1e-12, atol=1e-12, dense_output=False, t_eval=np.linspace(0, 10, 201))
    assert sol.success
    energy = np.array([dyn.kinetic_energy(y[:2], y[2:]) + dyn.potential_energy(y[:2]) for y in sol.y.T])
    assert np.ptp(sol.y[0]) > 0.3 and np.ptp(sol.y[1]) > 0.3          # a real 3-D motion
    assert np.max(np.abs(energy - energy[0])) / abs(energy[0]) <= 1e-6


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
@pytest.mark.parametrize('max_step,bound', [(2e-3, 5e-5), (2.5e-4, 1e-6)])
def test_plant_integrator_conserves_energy(platform, joint, max_step, bound):
    """PlantModel with actuators disabled, its own BDF2 scheme.

    BDF2 damps an oscillation of frequency w by about (w h)^4 / 4 per step, so
    the relative drift over 10 s falls as h^2: measured 7.5e-6 (gimbaled) and
    2.1e-5 (homokinetic) at the default 2 ms, 4e-8 and 2.4e-7 at 0.25 ms.
    """
    model = PlantModel(platform, joint, 'load1', max_step=max_step, actuated=False)
    model.reset(model.kinematics.joint.from_theta_phi(START_TILT, START_AZIMUTH), START_RATES)
    e0 = model.state.kinetic_energy + model.state.potential_energy
    worst = 0.0
    for _ in range(50):
        s = model.advance(0.2, lambda t: np.zeros((2, np.size(t))))
        worst = max(worst, abs(s.kinetic_energy + s.potential_energy - e0))
    assert s.t == pytest.approx(10.0)
    assert worst / abs(e0) <= bound
    assert np.all(s.forces == 0.0) and np.all(s.friction == 0.0)
