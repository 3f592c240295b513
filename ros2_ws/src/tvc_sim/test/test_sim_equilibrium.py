"""Static equilibrium at a tilted attitude under the actuator forces computed to hold it."""

import math

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_sim.dynamics import RigidBodyDynamics
from tvc_sim.plant_model import PlantModel

TILT, AZIMUTH = math.radians(12.0), math.radians(35.0)


@pytest.fixture(scope='module')
def platform():
    return load_platform()


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
@pytest.mark.parametrize('load', ['none', 'load1', 'load2'])
def test_holding_forces_give_zero_acceleration(platform, joint, load):
    dyn = RigidBodyDynamics(platform, joint, load)
    q = dyn.joint.from_theta_phi(TILT, AZIMUTH)
    forces = dyn.holding_forces(q)
    # J_l^T F = -J_w^T M_g, and the moment balance about O closes through the joint alone
    assert dyn.acceleration(q, np.zeros(2), forces) == pytest.approx([0.0, 0.0], abs=1e-12)
    # gravity pulls the tilted table further over: the actuators must push and pull, not be idle
    assert np.abs(forces).max() > 10.0 * (1.0 if load == 'none' else 3.0)
    # any other force pair accelerates it
    assert np.abs(dyn.acceleration(q, np.zeros(2), forces * 1.01)).max() > 1e-4


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
@pytest.mark.parametrize('fluid', ['incompressible', 'compressible'])
def test_valves_set_for_the_holding_forces_keep_the_table_still(platform, joint, fluid):
    """Spools at spool_angle_for(0, F_hold): the plant stays at the tilt for 1 s."""
    model = PlantModel(platform, joint, 'load1', fluid)
    q = model.dynamics.joint.from_theta_phi(TILT, AZIMUTH)
    forces = model.dynamics.holding_forces(q)
    spool = np.array([model.valve.spool_angle_for(0.0, f) for f in forces])
    model.reset(q)
    for _ in range(50):
        s = model.advance(0.02, lambda t: np.repeat(spool[:, None], np.size(t), axis=1))
    assert s.theta == pytest.approx(TILT, abs=math.radians(0.01))
    assert s.phi == pytest.approx(AZIMUTH, abs=math.radians(0.05))
    assert np.abs(s.velocities).max() < 1e-4
    assert s.forces == pytest.approx(forces, rel=1e-3, abs=0.5)
