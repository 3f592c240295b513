"""The controller's setpoint rate limit (issue 12, item 2), on the ROS-free DemandGate.

References: the bound is ``tvc_model.motion_limits.max_rod_speed`` (full valve stroke at the supply
pressure, eq. 4.1); a jump is then followed in exactly ceil(|l_1 - l_0| / (v T)) periods (closed
form), the thesis's circle (sec. 6.1.3, about 66 mm/s of rod speed) is never limited, and the
limited lengths stay inside the stroke (a segment of the stroke box).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tvc_interfaces.msg import Attitude, AttitudeSetpoint, ValveDemand
from tvc_model.kinematics import PlatformKinematics
from tvc_model.motion_limits import max_rod_speed
from tvc_model.params import load_platform
from tvc_model.rotations import gimbal_angles_from_axis, table_axis

from tvc_control.actuator_targets import ActuatorTargets
from tvc_control.controllers import make_controller
from tvc_control.demand_gate import DemandGate
from tvc_control.setpoint_rate_limit import SetpointRateLimit

PLATFORM = load_platform()
T = PLATFORM.daq.period
V = max_rod_speed(PLATFORM)
KIN = PlatformKinematics(PLATFORM, 'gimbaled')
DEG = math.pi / 180.0


def _gate() -> DemandGate:
    return DemandGate(make_controller('p', platform=PLATFORM, kp=1.0e5), ActuatorTargets(KIN), T,
                      stale_periods=5, setpoint_stale_periods=2)


def _stamp(msg, t):
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9))
    return msg


def _attitude(t, theta=0.0, phi=0.0):
    alpha, beta = gimbal_angles_from_axis(table_axis(theta, phi))
    return _stamp(Attitude(theta=theta, phi=phi, alpha=alpha, beta=beta, status=Attitude.STATUS_CALIBRATED), t)


def _setpoint(t, theta, phi, theta_rate=0.0, phi_rate=0.0):
    return _stamp(AttitudeSetpoint(theta=theta, phi=phi, theta_rate=theta_rate, phi_rate=phi_rate), t)


def test_the_bound_is_faster_than_the_thesis_circle_and_slower_than_a_jump():
    assert 0.066 < V < 1.0        # m/s: the circle's 66 mm/s peak rod speed passes, a jump does not


def test_a_setpoint_jump_is_followed_at_the_largest_rod_speed():
    """The circle's start (sec. 6.1.3): from the vertical to 10 deg in one setpoint, the table still."""
    gate, t0 = _gate(), 100.0
    target = KIN.lengths_for(10.0 * DEG, 0.0)
    start = KIN.lengths_for(0.0, 0.0)
    periods = math.ceil(np.abs(target - start).max() / (V * T) - 1e-12)
    assert periods >= 3
    desired = []
    for k in range(periods + 3):
        t = t0 + k * T
        gate.on_setpoint(_setpoint(t, 10.0 * DEG, 0.0))
        d = gate.on_attitude(_attitude(t), now=t)
        assert d.status == ValveDemand.STATUS_OK, d.reason
        desired.append(d.desired)
    steps = np.abs(np.diff(np.vstack([start, *desired]), axis=0))
    assert np.all(steps <= V * T * (1 + 1e-12))
    np.testing.assert_allclose(steps[:periods - 1].max(axis=1), V * T, rtol=1e-12)   # at the bound until there
    np.testing.assert_allclose(desired[periods - 1], target, atol=1e-12)             # there after `periods`
    np.testing.assert_allclose(desired[-1], target, atol=1e-12)
    assert gate.rate_limit.limited == periods - 1
    assert 'setpoint rate limited' in gate.rate_limit.reason and f'{V:.3f} m/s' in gate.rate_limit.reason
    for d in desired:
        assert KIN.within_stroke(d)


def test_the_thesis_circle_is_never_limited():
    """theta = 10 deg, phi at pi rad/s (sec. 6.1.3), the table on it: the demand is the setpoint's lengths."""
    gate, t0 = _gate(), 10.0
    for k in range(int(2.0 / T)):
        t = t0 + k * T
        phi = math.pi * k * T
        gate.on_setpoint(_setpoint(t, 10.0 * DEG, phi, 0.0, math.pi))
        d = gate.on_attitude(_attitude(t, 10.0 * DEG, phi), now=t)
        assert d.status == ValveDemand.STATUS_OK, d.reason
        np.testing.assert_allclose(d.desired, KIN.lengths_for(10.0 * DEG, phi), atol=1e-12)
    assert gate.rate_limit.limited == 0


def test_after_a_null_the_limit_starts_again_from_where_the_table_is():
    gate, t0 = _gate(), 50.0
    gate.on_setpoint(_setpoint(t0, 2.0 * DEG, 0.0))
    gate.on_attitude(_attitude(t0, 2.0 * DEG, 0.0), now=t0)
    # a stale attitude: null, then control resumes with the table at 4 deg and the setpoint at 12 deg
    t1 = t0 + 10 * T
    gate.on_setpoint(_setpoint(t1, 12.0 * DEG, math.pi / 2))
    stale = gate.on_attitude(_attitude(t1 - 6 * T, 4.0 * DEG, math.pi / 2), now=t1)
    assert stale.status == ValveDemand.STATUS_STALE_FEEDBACK
    d = gate.on_attitude(_attitude(t1, 4.0 * DEG, math.pi / 2), now=t1)
    assert d.status == ValveDemand.STATUS_OK
    actual = KIN.lengths_for(4.0 * DEG, math.pi / 2)
    assert np.abs(d.desired - actual).max() == pytest.approx(V * T, rel=1e-12)


def test_the_rate_limit_itself():
    from tvc_control.actuator_targets import DesiredState
    with pytest.raises(ValueError, match='must be > 0'):
        SetpointRateLimit(0.0)
    lim = SetpointRateLimit(0.1)
    want = DesiredState(np.zeros(2), np.zeros(2), np.array([0.30, 0.25]), np.array([0.5, -0.01]))
    out = lim.apply(want, np.array([0.25, 0.25]), 0.02)          # 50 mm asked, 2 mm allowed
    np.testing.assert_allclose(out.lengths, [0.252, 0.25])
    np.testing.assert_allclose(out.length_rates, [0.1, -0.01])   # the feedforward clipped to the bound
    assert lim.limited == 1
    again = lim.apply(DesiredState(np.zeros(2), np.zeros(2), np.array([0.253, 0.25]), np.zeros(2)),
                      np.array([0.0, 0.0]), 0.02)                 # within 2 mm of the last: passed on
    np.testing.assert_allclose(again.lengths, [0.253, 0.25])
    assert lim.limited == 1
    lim.restart()
    restarted = lim.apply(want, np.array([0.29, 0.25]), 0.02)
    np.testing.assert_allclose(restarted.lengths, [0.292, 0.25])
