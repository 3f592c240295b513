"""Controllers of sec. 5.2 / 6.5 and the model-based one (core, no ROS)."""

import math

import numpy as np
import pytest

from tvc_control.actuator_targets import ActuatorTargets
from tvc_control.controllers import (ModelBasedController, PController, gain_errors,
                                     make_controller)
from tvc_control.static_load import StaticLoad
from tvc_control.trajectories import Trajectory, TrajectorySpec
from tvc_model.hydraulics import ValveHydraulics
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform

PLATFORM = load_platform()
LIMIT = PLATFORM.valve.output_full_scale
DEG = math.pi / 180.0


def test_p_output_is_kp_times_error_saturated():
    c = make_controller('p', output_limit=LIMIT)
    assert isinstance(c, PController) and c.kp == 1.0e5          # sec. 5.2
    np.testing.assert_allclose(c.update(np.array([1.0e-3, -0.5e-3]), 0.02), [100.0, -50.0])
    np.testing.assert_allclose(c.update(np.array([5.0e-3, -3.0e-3]), 0.02), [LIMIT, -LIMIT])
    # 200 units = 14.4 deg of spool (sec. 5.2)
    assert LIMIT * PLATFORM.valve.rad_per_output_unit == pytest.approx(14.4 * DEG)


def test_pi_integrates_the_error():
    c = make_controller('pi', output_limit=LIMIT)
    assert (c.kp, c.ki) == (1.5e5, 2.0e3)                         # sec. 6.5
    e = np.array([2.0e-4, -1.0e-4])
    for k in range(1, 51):
        u = c.update(e, 0.02)
        np.testing.assert_allclose(c.integral, e * 0.02 * k)
        np.testing.assert_allclose(u, c.kp * e + c.ki * e * 0.02 * k)
    c.reset()
    np.testing.assert_allclose(c.integral, 0.0)


def test_pi_anti_windup_resets_the_integral_above_the_limit():
    c = make_controller('pi', output_limit=LIMIT, windup_limit=120.0)
    small = np.array([5.0e-4, 5.0e-4])                           # 75 units: below the limit
    for _ in range(10):
        c.update(small, 0.02)
    assert np.all(c.integral > 0)
    # HA1 jumps to a large error (150 units > 120): its integral restarts, HA2's keeps going
    u = c.update(np.array([1.0e-3, 5.0e-4]), 0.02)
    assert c.integral[0] == 0.0 and c.integral[1] == pytest.approx(11 * 5.0e-4 * 0.02)
    assert u[0] == pytest.approx(c.kp * 1.0e-3)
    # far beyond saturation: output saturated, integral held at zero
    for _ in range(5):
        u = c.update(np.array([0.05, 5.0e-4]), 0.02)
        assert u[0] == LIMIT and c.integral[0] == 0.0


def test_default_windup_limit_is_the_saturation():
    assert make_controller('pi', output_limit=LIMIT).windup_limit == LIMIT


@pytest.mark.parametrize('kind, gains, named', [
    ('p', {'kp': -1.0}, 'p.kp must be >= 0'),
    ('pi', {'ki': math.nan}, 'pi.ki must be a finite'),
    ('pi', {'windup_limit': 0.0}, 'pi.windup_limit must be > 0'),
    ('p', {'ki': 1.0}, "unknown gain 'ki'"),
    ('pd', {}, "controller 'pd' unknown"),
])
def test_invalid_gains_are_rejected(kind, gains, named):
    assert any(named in p for p in gain_errors(kind, gains))
    with pytest.raises(ValueError, match=named.split("'")[0]):
        make_controller(kind, output_limit=LIMIT, **gains)


def test_invalid_output_limit_is_rejected():
    with pytest.raises(ValueError, match='output_limit must be > 0'):
        make_controller('p', output_limit=-1.0)


@pytest.fixture(scope='module')
def hydraulics():
    return ValveHydraulics(PLATFORM)


@pytest.mark.parametrize('joint', ['gimbaled', 'homokinetic'])
def test_desired_length_rates_match_finite_differences_along_the_circle(joint):
    targets = ActuatorTargets(PlatformKinematics(PLATFORM, joint))
    tr = Trajectory(TrajectorySpec(kind='circle', rest_duration=0.0), PLATFORM.geometry.table_centre_height)
    h = 1e-5
    for t in np.linspace(0.1, 1.9, 10):
        sp = tr(t)
        d = targets.desired(sp.theta, sp.phi, sp.theta_rate, sp.phi_rate)
        lp = targets.kinematics.lengths_for(tr(t + h).theta, tr(t + h).phi)
        lm = targets.kinematics.lengths_for(tr(t - h).theta, tr(t - h).phi)
        np.testing.assert_allclose(d.length_rates, (lp - lm) / (2 * h), rtol=1e-6, atol=1e-9)


def test_static_load_balances_gravity_by_virtual_work():
    """F . dl equals the potential-energy change dV for a small joint motion (J_l^T F = dV/dq)."""
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    load = StaticLoad(kin, PLATFORM.load('load2'))
    mass_moment = load.mass_moment

    def potential(q):
        return -mass_moment * float(kin.joint.rotation(q)[:, 2] @ PLATFORM.geometry.gravity)

    q = kin.joint.from_theta_phi(12 * DEG, 0.7)
    f = load.actuator_forces(q)
    for dq in (np.array([1e-6, 0.0]), np.array([0.0, 1e-6])):
        dl = kin.lengths(q + dq) - kin.lengths(q - dq)
        dv = potential(q + dq) - potential(q - dq)
        assert float(f @ dl) == pytest.approx(dv, rel=1e-6)
    # tilted towards -y (phi = 0), gravity compresses HA2 (at -y): it must push
    f0 = load.actuator_forces(kin.joint.from_theta_phi(10 * DEG, 0.0))
    assert f0[1] > 0 and abs(f0[0]) < 1e-9 * abs(f0[1])


def test_model_based_feedforward_inverts_the_valve_model(hydraulics):
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    targets = ActuatorTargets(kin)
    static = StaticLoad(kin, PLATFORM.load('load1'))
    c = make_controller('model_based', output_limit=LIMIT, hydraulics=hydraulics, static_load=static,
                        rad_per_output_unit=PLATFORM.valve.rad_per_output_unit)
    assert isinstance(c, ModelBasedController)
    d = targets.desired(10 * DEG, 0.8, 0.0, math.pi)                # on the circle of sec. 6.1.3
    assert np.all(np.abs(d.length_rates) > 0.01)
    u = c.feedforward(d)
    forces = static.actuator_forces(d.q)
    for i in range(2):
        theta_v = u[i] * PLATFORM.valve.rad_per_output_unit
        # sign: extending needs a positive spool angle (CONTRACTS.md), and the valve, fed that
        # angle, reaches the demanded speed against the gravity load (steady_speed round trip)
        assert np.sign(u[i]) == np.sign(d.length_rates[i])
        assert hydraulics.steady_speed(theta_v, forces[i]) == pytest.approx(d.length_rates[i], rel=1e-6)
        assert 0 < abs(u[i]) < LIMIT
    # zero error: the output is the feedforward; an error adds kv e to the demanded speed
    np.testing.assert_allclose(c.update(np.zeros(2), 0.02, d), u)
    e = np.array([1e-3, -1e-3])
    ue = c.update(e, 0.02, d)
    for i in range(2):
        speed = hydraulics.steady_speed(ue[i] * PLATFORM.valve.rad_per_output_unit, forces[i])
        assert speed == pytest.approx(d.length_rates[i] + 15.0 * e[i], rel=1e-6)   # kv of MODEL_BASED_GAINS


def test_model_based_integral_and_reset(hydraulics):
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    c = make_controller('model_based', output_limit=LIMIT, hydraulics=hydraulics,
                        static_load=StaticLoad(kin, PLATFORM.load('none')),
                        rad_per_output_unit=PLATFORM.valve.rad_per_output_unit, kv=10.0, ki=50.0,
                        windup_limit=100.0)
    d = ActuatorTargets(kin).desired(0.0, 0.0)
    e = np.array([1e-3, 4e-2])          # HA2: 10 * 0.04 = 0.4 m/s demanded, beyond 100 units
    u = c.update(e, 0.02, d)
    assert c.integral[0] == pytest.approx(2e-5) and c.integral[1] == 0.0
    speed = hydraulics.steady_speed(u[0] * PLATFORM.valve.rad_per_output_unit, 0.0)
    assert speed == pytest.approx(10.0 * 1e-3 + 50.0 * 2e-5, rel=1e-6)
    assert abs(u[1]) > 100.0
    c.reset()
    np.testing.assert_allclose(c.integral, 0.0)


def test_model_based_gravity_compensation_opens_more_against_the_load(hydraulics):
    """Same speed, heavier load -> a larger opening when extending against gravity."""
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    targets = ActuatorTargets(kin)
    d = targets.desired(10 * DEG, 0.0, 0.0, 0.0)
    moving = type(d)(d.q, d.q_rate, d.lengths, np.array([0.0, 0.05]))   # HA2 extends at 50 mm/s
    outs = []
    for load in ('none', 'load1', 'load2'):
        c = make_controller('model_based', output_limit=LIMIT, hydraulics=hydraulics,
                            static_load=StaticLoad(kin, PLATFORM.load(load)),
                            rad_per_output_unit=PLATFORM.valve.rad_per_output_unit)
        outs.append(c.feedforward(moving)[1])
    assert outs[0] < outs[1] < outs[2]


def test_defaults_come_from_the_platform():
    assert make_controller('p').output_limit == LIMIT
    c = make_controller('model_based', joint='homokinetic', load='load2')
    assert c.static_load.mass_moment == pytest.approx(4.52 * 0.26 + 31.67 * 0.4828)   # Table 1, sec. 6.4
    assert c.static_load.kinematics.joint.name == 'homokinetic'
    with pytest.raises(ValueError, match='load9'):
        make_controller('model_based', load='load9')
