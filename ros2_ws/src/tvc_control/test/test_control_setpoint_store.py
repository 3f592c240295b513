"""What the controller core keeps per setpoint: the stamp and the inverse kinematics, computed once.

References: the eager inverse kinematics the controller computed for every attitude
(``q = from_theta_phi``, ``l_d = |l(q)|``, ``q_dot`` by the central difference,
``l_d_dot = J_l q_dot``, eq. 3.13-3.17), written out here; the setpoint pairing rule
of :mod:`tvc_control.demand_gate` (the latest setpoint stamped at or before the attitude).
"""

from __future__ import annotations

import numpy as np
from tvc_interfaces.msg import Attitude, AttitudeSetpoint, ValveDemand
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform

from tvc_control.actuator_targets import ActuatorTargets, DesiredState
from tvc_control.controllers import make_controller
from tvc_control.demand_gate import DemandGate

PLATFORM = load_platform()
T = PLATFORM.daq.period
H = 1.0e-6          # the central-difference step of actuator_targets


def _setpoint(t: float, theta: float, phi: float, theta_rate: float = 0.0, phi_rate: float = 0.0):
    msg = AttitudeSetpoint(theta=theta, phi=phi, theta_rate=theta_rate, phi_rate=phi_rate)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(t * 1e9)), 10 ** 9)
    return msg


def _attitude(t: float, alpha: float, beta: float):
    msg = Attitude(alpha=alpha, beta=beta, status=Attitude.STATUS_CALIBRATED)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(t * 1e9)), 10 ** 9)
    return msg


def test_setpoint_state_equals_the_eager_inverse_kinematics():
    for joint in ('gimbaled', 'homokinetic'):
        kin = PlatformKinematics(PLATFORM, joint)
        d = ActuatorTargets(kin).desired(0.15, 0.7, 0.3, -1.2)
        q = kin.joint.from_theta_phi(0.15, 0.7)
        q_rate = (kin.joint.from_theta_phi(0.15 + H * 0.3, 0.7 - H * 1.2)
                  - kin.joint.from_theta_phi(0.15 - H * 0.3, 0.7 + H * 1.2)) / (2.0 * H)
        act = kin.actuators(q)
        assert np.array_equal(d.q, q) and np.array_equal(d.lengths, act.length)
        assert np.array_equal(d.q_rate, q_rate)
        assert np.array_equal(d.length_rates, act.jacobian @ q_rate)
        assert d.length_rates is d.length_rates              # computed once


def test_desired_state_from_given_values_keeps_them():
    values = [np.array([0.1, 0.2]), np.array([0.0, 1.0]), np.array([0.25, 0.26]), np.array([0.0, 0.05])]
    d = DesiredState(*values)
    assert all(got is v for got, v in zip((d.q, d.q_rate, d.lengths, d.length_rates), values))


def _gate(kind: str = 'p') -> DemandGate:
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    return DemandGate(make_controller(kind, platform=PLATFORM), ActuatorTargets(kin), T,
                      stale_periods=5, setpoint_stale_periods=2)


def test_kept_setpoints_pair_with_attitudes_as_a_fresh_computation_does():
    """Setpoints arriving out of order: each attitude takes the latest at or before its stamp."""
    gate, targets = _gate('model_based'), ActuatorTargets(PlatformKinematics(PLATFORM, 'gimbaled'))
    sps = [_setpoint(k * T, 0.05 + 0.01 * k, 0.3 * k, 0.1, 0.5) for k in (0, 2, 1, 3)]
    for sp in sps:
        assert gate.on_setpoint(sp) == ''
    assert gate.setpoints == tuple(sps)
    for k, (alpha, beta) in enumerate([(0.01, 0.02), (0.03, 0.01), (0.05, -0.02), (0.04, 0.0)]):
        att = _attitude(k * T, alpha, beta)
        expected_sp = next(sp for sp in sps if sp.header.stamp.nanosec == int(round(k * T * 1e9)))
        assert gate.setpoint_for(k * T) is expected_sp
        d = gate.on_attitude(att, None)
        assert d.status == ValveDemand.STATUS_OK
        fresh = targets.desired(expected_sp.theta, expected_sp.phi, expected_sp.theta_rate, expected_sp.phi_rate)
        assert np.array_equal(d.desired, fresh.lengths)
        assert np.array_equal(d.actual, targets.actual_lengths(np.array([alpha, beta])))


def test_keep_clear_snapshot_and_restore_the_setpoint_store():
    gate = _gate()
    first, second = _setpoint(0.0, 0.1, 0.0), _setpoint(T, 0.1, 0.1)
    gate.keep_setpoint(first)
    state = gate.snapshot()
    gate.clear_setpoints()
    assert gate.setpoints == () and gate.setpoint_for(1.0) is None
    gate.keep_setpoint(second)
    assert gate.setpoint_for(1.0) is second
    gate.restore(state)
    assert gate.setpoints == (first,) and gate.setpoint_for(1.0) is first


def test_an_out_of_reach_setpoint_is_refused_with_the_reason_and_not_kept():
    gate = _gate()
    why = gate.on_setpoint(_setpoint(0.0, 0.9, 0.0))          # 52 deg: beyond the stroke
    assert why.startswith('setpoint theta=51.57 deg') and why.endswith(': rejected')
    assert gate.setpoints == () and gate.setpoint_invalid == why
