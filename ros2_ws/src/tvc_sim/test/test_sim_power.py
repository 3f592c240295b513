"""Actuator power equals joint power; the length Jacobian and the energy balance agree."""

import numpy as np
import pytest

from tvc_model.params import load_platform
from tvc_sim.dynamics import RigidBodyDynamics
from tvc_sim.plant_model import PlantModel


@pytest.fixture(scope='module')
def platform():
    return load_platform()


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_power_balance_at_random_states(platform, joint):
    """F . l_dot = (J_l^T F) . q_dot = d(KE + PE)/dt with l_dot from finite differences of l(q)."""
    dyn = RigidBodyDynamics(platform, joint, 'load1')
    kin = dyn.kinematics
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = rng.uniform(-0.3, 0.3, size=2)
        qd = rng.normal(0, 1.0, size=2)
        forces = rng.uniform(-600, 600, size=2)
        e = 1e-6
        l_dot = (kin.lengths(q + e * qd) - kin.lengths(q - e * qd)) / (2 * e)
        jac = kin.actuators(q).jacobian
        assert jac @ qd == pytest.approx(l_dot, rel=1e-7, abs=1e-10)
        actuator_power = float(forces @ l_dot)
        joint_power = float((jac.T @ forces) @ qd)
        assert joint_power == pytest.approx(actuator_power, rel=1e-7, abs=1e-8)
        # mechanical energy rate along the motion, by a central difference in time
        qdd = dyn.acceleration(q, qd, forces)
        h = 1e-5

        def energy(dt):
            qq = q + qd * dt + 0.5 * qdd * dt * dt
            vv = qd + qdd * dt
            return dyn.kinetic_energy(qq, vv) + dyn.potential_energy(qq)
        e_rate = (energy(h) - energy(-h)) / (2 * h)
        assert e_rate == pytest.approx(actuator_power, rel=1e-5, abs=1e-6)


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_energy_balance_over_a_driven_run(platform, joint):
    """Integrated actuator work equals the change of table energy (the joint does no work)."""
    dt = 1e-3   # trapezoidal work and BDF2 agree to second order (0.06 % here)
    model = PlantModel(platform, joint, 'load1', max_step=5e-4)
    times = np.arange(0.0, 1.0, dt)

    def spool(t0):
        return lambda t: 0.25 * np.vstack([np.sin(9.0 * (t0 + np.atleast_1d(t))),
                                           np.cos(7.0 * (t0 + np.atleast_1d(t)))])
    s = model.state
    e0 = s.kinetic_energy + s.potential_energy
    work, p_prev = 0.0, float(s.forces @ s.velocities)
    for t0 in times:
        s = model.advance(dt, spool(t0))
        p_now = float(s.forces @ s.velocities)
        work += 0.5 * (p_prev + p_now) * dt
        p_prev = p_now
    gain = s.kinetic_energy + s.potential_energy - e0
    assert abs(gain) > 0.5
    assert gain == pytest.approx(work, rel=1.5e-3)


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_total_base_moment_is_the_rate_of_vertical_momentum(platform, joint):
    """base_moment_z_total integrates to the change of z . F_T_S I_O w (angular momentum about z)."""
    model = PlantModel(platform, joint, 'load1', max_step=5e-4)
    dyn = model.dynamics
    states = [model.state]
    dt = 0.002
    for k in range(300):
        states.append(model.advance(dt, lambda t, k=k: 0.1 * np.vstack(
            [np.sin(20.0 * (dt * k + np.atleast_1d(t))), np.sin(13.0 * (dt * k + np.atleast_1d(t)))])))
    hz = np.array([(s.rotation @ dyn.inertia @ s.omega)[2] for s in states])
    total = np.array([s.base_moment_z_total for s in states])
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (total[1:] + total[:-1]) * dt)])
    assert np.ptp(hz) > 0.01
    assert impulse == pytest.approx(hz - hz[0], abs=0.01 * np.ptp(hz))
