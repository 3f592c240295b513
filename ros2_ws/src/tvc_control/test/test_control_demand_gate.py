"""DemandGate staleness in real time: the setpoint is aged against the attitude's stamp.

In real time the attitude reaches the controller some milliseconds after its
sampling instant (bridge, attitude source, DDS); that delay is bounded by
``stale_periods`` (attitude stamp vs node clock) and must not also age the
setpoint paired with it, which the trajectory node published up to a period
before that instant.  A setpoint that stopped (a dead trajectory node) still
nulls the demand ``setpoint_stale_periods`` after the last one, as in lock-step.
"""

from __future__ import annotations

from tvc_interfaces.msg import Attitude, AttitudeSetpoint, ValveDemand
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform

from tvc_control.actuator_targets import ActuatorTargets
from tvc_control.controllers import make_controller
from tvc_control.demand_gate import DemandGate

PLATFORM = load_platform()
T = PLATFORM.daq.period          # s


def _gate() -> DemandGate:
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    return DemandGate(make_controller('p', platform=PLATFORM, kp=1.0e5), ActuatorTargets(kin), T,
                      stale_periods=5, setpoint_stale_periods=2)


def _stamped(msg, t: float):
    msg.header.stamp.sec = int(t)
    msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    return msg


def _attitude(t: float) -> Attitude:
    return _stamped(Attitude(theta=0.0, phi=0.0, status=Attitude.STATUS_CALIBRATED), t)


def test_a_late_attitude_does_not_age_its_setpoint():
    gate = _gate()
    t = 100.0
    gate.on_setpoint(_stamped(AttitudeSetpoint(theta=0.05, phi=0.3), t - 0.9 * T))
    # delivered 3 periods after sampling (< stale_periods): the setpoint is 3.9 periods behind the
    # node clock, but 0.9 of a period older than the attitude it is paired with
    d = gate.on_attitude(_attitude(t), now=t + 3 * T)
    assert d.status == ValveDemand.STATUS_OK, d.reason


def test_a_setpoint_that_stopped_nulls_the_demand_two_periods_on():
    gate = _gate()
    t = 100.0
    gate.on_setpoint(_stamped(AttitudeSetpoint(theta=0.05, phi=0.3), t))
    status = [gate.on_attitude(_attitude(t + k * T), now=t + k * T).status for k in range(5)]
    assert status == [ValveDemand.STATUS_OK] * 3 + [ValveDemand.STATUS_STALE_SETPOINT] * 2
    # the same however late the attitudes are delivered (within stale_periods)
    gate = _gate()
    gate.on_setpoint(_stamped(AttitudeSetpoint(theta=0.05, phi=0.3), t))
    status = [gate.on_attitude(_attitude(t + k * T), now=t + (k + 4) * T).status for k in range(5)]
    assert status == [ValveDemand.STATUS_OK] * 3 + [ValveDemand.STATUS_STALE_SETPOINT] * 2
