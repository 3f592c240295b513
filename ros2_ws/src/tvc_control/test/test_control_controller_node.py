"""Node-level tests of ``tvc_control controller`` under sim time: publish inputs, assert the demand."""

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from tvc_model.param_spec import ParamSpecError
from rclpy.duration import Duration
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from tvc_control.actuator_targets import ActuatorTargets
from tvc_control.controller_node import ControllerNode
from tvc_control.controller_params import LIVE_GAIN_FACTOR
from tvc_control.controllers import P_GAINS
from tvc_control.controllers import make_controller
from tvc_interfaces.msg import Attitude, AttitudeSetpoint, ValveDemand
from tvc_model.hydraulics import ValveHydraulics
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_model.rotations import gimbal_angles_from_axis, table_axis
from tvc_runtime.parameters import parameter_changes
from tvc_testing.fixtures import spin_for, spin_until

PLATFORM = load_platform()
PERIOD = PLATFORM.daq.period
DEG = math.pi / 180.0


def _time(msg, t):
    msg.sec, msg.nanosec = int(t), int(round((t - int(t)) * 1e9))
    return msg


def _seconds(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


class Rig:
    """A controller node plus a probe node that drives /clock, attitude and setpoint."""

    def __init__(self, node_factory, executor, **params):
        overrides = [Parameter('use_sim_time', value=True)] + [Parameter(k, value=v) for k, v in params.items()]
        self.node = node_factory(ControllerNode, parameter_overrides=overrides)
        self.executor = executor
        probe = node_factory('probe')
        self.demands, self.diagnostics = [], []
        probe.create_subscription(ValveDemand, 'valves/demand', self.demands.append, 10)
        probe.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        self.clock = probe.create_publisher(Clock, '/clock', 10)
        self.attitude = probe.create_publisher(Attitude, 'attitude', 10)
        self.setpoint = probe.create_publisher(AttitudeSetpoint, 'attitude/setpoint', 10)
        assert spin_until(executor, lambda: all(p.get_subscription_count() > 0
                                                for p in (self.clock, self.attitude, self.setpoint))
                          and self.node.count_subscribers('valves/demand') > 0)

    def tick(self, t):
        """Advance the sim clock to ``t`` and wait until the node sees it."""
        self.clock.publish(Clock(clock=_time(Clock().clock, t)))
        assert spin_until(self.executor, lambda: abs(self.node.get_clock().now().nanoseconds * 1e-9 - t) < 1e-6)

    def send_setpoint(self, t, theta, phi, theta_rate=0.0, phi_rate=0.0):
        """Publish a setpoint and wait until the node's reader holds it (taken at its next attitude or check)."""
        msg = AttitudeSetpoint(theta=theta, phi=phi, theta_rate=theta_rate, phi_rate=phi_rate)
        _time(msg.header.stamp, t)
        self.setpoint.publish(msg)
        assert self.setpoint.wait_for_all_acked(Duration(seconds=3.0))

    def send_attitude(self, t, theta, phi, status=0):
        alpha, beta = gimbal_angles_from_axis(table_axis(theta, phi))
        msg = Attitude(theta=theta, phi=phi, alpha=alpha, beta=beta, status=status)
        _time(msg.header.stamp, t)
        n = len(self.demands)
        self.attitude.publish(msg)
        assert spin_until(self.executor, lambda: any(abs(_seconds(d.header.stamp) - t) < 1e-9
                                                     for d in self.demands[n:]), timeout=3.0)
        return [d for d in self.demands[n:] if abs(_seconds(d.header.stamp) - t) < 1e-9][-1]


def _expected_lengths(theta_d, phi_d, theta_a, phi_a, joint='gimbaled'):
    kin = PlatformKinematics(PLATFORM, joint)
    return kin.lengths_for(theta_d, phi_d), kin.lengths_for(theta_a, phi_a)


def test_p_demand_from_attitude_and_setpoint(node_factory, executor):
    rig = Rig(node_factory, executor, controller='p')
    rig.tick(10.0)
    rig.send_setpoint(10.0, 1.0 * DEG, 0.0)
    d = rig.send_attitude(10.0, 0.5 * DEG, 0.3)
    ld, la = _expected_lengths(1.0 * DEG, 0.0, 0.5 * DEG, 0.3)
    assert d.status == ValveDemand.STATUS_OK and d.reason == ''
    np.testing.assert_allclose(d.length_desired, ld, atol=1e-12)
    np.testing.assert_allclose(d.length_actual, la, atol=1e-12)
    np.testing.assert_allclose(d.length_error, ld - la, atol=1e-12)
    expected = np.clip(1.0e5 * (ld - la), -200, 200)                           # sec. 5.2
    assert np.all(np.abs(expected) < 200)
    np.testing.assert_allclose(d.output, expected, rtol=1e-9)
    np.testing.assert_allclose(d.spool_angle, expected * PLATFORM.valve.rad_per_output_unit, rtol=1e-9)
    assert list(d.saturated) == [False, False]
    # a large error saturates at 200 units = 14.4 deg
    rig.tick(10.02)
    rig.send_setpoint(10.02, 15.0 * DEG, 0.0)
    d = rig.send_attitude(10.02, 0.0, 0.0)
    assert d.status == ValveDemand.STATUS_OK
    # tilting towards -y (phi = 0) shortens HA2 (mounted at -y): full retraction
    assert d.length_error[1] < -2e-3
    assert d.output[1] == pytest.approx(-200.0) and d.saturated[1]
    assert d.spool_angle[1] == pytest.approx(-14.4 * DEG)


def test_homokinetic_uses_theta_phi(node_factory, executor):
    rig = Rig(node_factory, executor, controller='pi', joint='homokinetic')
    rig.tick(1.0)
    rig.send_setpoint(1.0, 1.2 * DEG, 1.0)
    d = rig.send_attitude(1.0, 1.0 * DEG, 1.05)
    ld, la = _expected_lengths(1.2 * DEG, 1.0, 1.0 * DEG, 1.05, 'homokinetic')
    np.testing.assert_allclose(d.length_actual, la, atol=1e-12)
    assert not any(d.saturated)
    np.testing.assert_allclose(d.output, 1.5e5 * (ld - la) + 2.0e3 * (ld - la) * PERIOD, rtol=1e-9)


def test_model_based_demand_includes_the_valve_feedforward(node_factory, executor):
    rig = Rig(node_factory, executor, controller='model_based', load='load2')
    rig.tick(3.0)
    rig.send_setpoint(3.0, 10.0 * DEG, 0.5, 0.0, math.pi)
    d = rig.send_attitude(3.0, 10.0 * DEG, 0.5)
    assert d.status == ValveDemand.STATUS_OK
    np.testing.assert_allclose(d.length_error, 0.0, atol=1e-12)
    # zero error: the demand is the feedforward alone; check it against the valve model directly
    kin = PlatformKinematics(PLATFORM, 'gimbaled')
    q = kin.joint.from_theta_phi(10.0 * DEG, 0.5)
    h = 1e-6
    rates = (kin.lengths_for(10 * DEG, 0.5 + h * math.pi) - kin.lengths_for(10 * DEG, 0.5 - h * math.pi)) / (2 * h)
    hyd = ValveHydraulics(PLATFORM)
    assert all(abs(u) > 5 for u in d.output)
    for i in range(2):
        theta_v = d.spool_angle[i]
        speed = hyd.steady_speed(theta_v, rig.node._gate.controller.static_load.actuator_forces(q)[i])
        assert speed == pytest.approx(rates[i], rel=1e-5)
    assert kin.within_stroke(d.length_desired)


def test_stale_setpoint_gives_a_null_demand_with_the_reason(node_factory, executor):
    # the trajectory stops (a killed node): setpoint_stale_periods (2) periods later, null
    rig = Rig(node_factory, executor, controller='p', stale_periods=5)
    rig.tick(5.0)
    rig.send_setpoint(5.0, 2.0 * DEG, 0.0)
    assert rig.send_attitude(5.0, 0.0, 0.0).status == ValveDemand.STATUS_OK
    status = []
    for k in range(1, 6):                           # attitudes keep coming, the setpoint stops
        t = 5.0 + k * PERIOD
        rig.tick(t)
        status.append(rig.send_attitude(t, 0.0, 0.0))
    assert [d.status for d in status] == [ValveDemand.STATUS_OK] * 2 + [ValveDemand.STATUS_STALE_SETPOINT] * 3
    last = status[-1]
    assert last.status == ValveDemand.STATUS_STALE_SETPOINT
    assert list(last.output) == [0.0, 0.0] and list(last.spool_angle) == [0.0, 0.0]
    assert 'setpoint' in last.reason and 'old' in last.reason


def test_stale_feedback_gives_a_null_demand(node_factory, executor):
    rig = Rig(node_factory, executor, controller='pi', stale_periods=3)
    rig.tick(5.0)
    rig.send_setpoint(5.0, 2.0 * DEG, 0.0)
    assert rig.send_attitude(5.0, 0.0, 0.0).status == ValveDemand.STATUS_OK
    # an attitude that arrives too late: null demand with its own stamp
    rig.tick(5.2)
    rig.send_setpoint(5.2, 2.0 * DEG, 0.0)
    late = rig.send_attitude(5.1, 0.0, 0.0)
    assert late.status == ValveDemand.STATUS_STALE_FEEDBACK and 'attitude' in late.reason
    assert list(late.output) == [0.0, 0.0]
    # no attitude at all: the watchdog publishes null demands stamped with the node clock
    n = len(rig.demands)
    for k in range(1, 6):
        rig.tick(5.2 + k * PERIOD)
    assert spin_until(executor, lambda: any(d.status == ValveDemand.STATUS_STALE_FEEDBACK
                                            for d in rig.demands[n:]), timeout=3.0)
    watchdog = [d for d in rig.demands[n:] if d.status == ValveDemand.STATUS_STALE_FEEDBACK][-1]
    assert 'no attitude' in watchdog.reason and list(watchdog.output) == [0.0, 0.0]


def test_sim_time_watchdog_runs_once_a_period_as_the_clock_advances(node_factory, executor):
    # under sim time the watchdog is checked as the node clock takes each /clock (no timer of its
    # own): /clock every quarter period still gives one null demand a period once attitudes stop
    rig = Rig(node_factory, executor, controller='p', stale_periods=2)
    rig.tick(1.0)
    n = len(rig.demands)
    for k in range(1, 41):                   # ten periods
        rig.tick(1.0 + k * PERIOD / 4)
    spin_for(executor, 0.2)
    nulls = [d for d in rig.demands[n:] if d.status == ValveDemand.STATUS_STALE_FEEDBACK]
    # stale once more than two periods passed without an attitude: 1.06 s to 1.20 s
    assert 7 <= len(nulls) <= 9, [_seconds(d.header.stamp) for d in nulls]
    np.testing.assert_allclose(np.diff([_seconds(d.header.stamp) for d in nulls]), PERIOD, atol=1e-6)


def test_setpoints_cost_no_wake_and_are_taken_at_the_watchdog_check_without_attitudes(node_factory, executor):
    # Two executor wakes a lock-step step: the attitude and the /clock tick; the setpoints are read
    # through the node's tap (a reader no executor dispatches) when an attitude or a check comes.
    rig = Rig(node_factory, executor, controller='p')
    assert sorted(sub.topic_name for sub in rig.node.subscriptions) == ['/attitude', '/clock']
    rig.tick(2.0)
    rig.send_setpoint(2.0, math.inf, 0.0)
    spin_for(executor, 0.3)
    assert rig.node.counts['rejected_setpoint'] == 0          # not taken: no attitude, no check yet
    rig.tick(2.0 + PERIOD)                                    # the watchdog's check, once a period
    assert spin_until(executor, lambda: rig.node.counts['rejected_setpoint'] == 1, timeout=3.0)


def test_nan_inputs_are_rejected_and_counted(node_factory, executor):
    rig = Rig(node_factory, executor, controller='p')
    rig.tick(2.0)
    rig.send_setpoint(2.0, 1.0 * DEG, 0.0)
    bad = Attitude(theta=math.nan, phi=0.0, alpha=0.0, beta=0.0)
    _time(bad.header.stamp, 2.0)
    rig.attitude.publish(bad)
    assert spin_until(executor, lambda: rig.demands and rig.demands[-1].status == ValveDemand.STATUS_INVALID_INPUT)
    assert rig.node.counts['rejected_attitude'] == 1 and list(rig.demands[-1].output) == [0.0, 0.0]
    assert 'non-finite' in rig.demands[-1].reason
    assert all(math.isfinite(v) for v in (*rig.demands[-1].length_desired, *rig.demands[-1].length_actual))
    rig.tick(2.02)
    rig.send_setpoint(2.02, math.inf, 0.0)
    d = rig.send_attitude(2.02, 0.0, 0.0)
    assert rig.node.counts['rejected_setpoint'] == 1
    assert d.status == ValveDemand.STATUS_INVALID_INPUT and list(d.output) == [0.0, 0.0]
    rig.tick(2.04)
    rig.send_setpoint(2.04, 1.0 * DEG, 0.0)        # a valid setpoint recovers
    assert rig.send_attitude(2.04, 0.0, 0.0).status == ValveDemand.STATUS_OK
    # counts reach /diagnostics (1 Hz on the node clock)
    rig.diagnostics.clear()
    rig.tick(3.5)
    assert spin_until(executor, lambda: bool(rig.diagnostics), timeout=3.0)
    values = {kv.key: kv.value for kv in rig.diagnostics[-1].status[0].values}
    assert values['rejected_attitude'] == '1' and values['rejected_setpoint'] == '1'
    assert values['controller'] == 'p'


def test_no_setpoint_yet_is_not_ready(node_factory, executor):
    rig = Rig(node_factory, executor)
    rig.tick(1.0)
    d = rig.send_attitude(1.0, 0.0, 0.0)
    assert d.status == ValveDemand.STATUS_NOT_READY and list(d.output) == [0.0, 0.0]
    # every field filled: hold where the table is (desired = actual, error 0)
    np.testing.assert_allclose(d.length_actual, PlatformKinematics(PLATFORM, 'gimbaled').lengths_for(0.0, 0.0))
    np.testing.assert_allclose(d.length_desired, d.length_actual)
    assert list(d.length_error) == [0.0, 0.0] and list(d.spool_angle) == [0.0, 0.0]


@pytest.mark.parametrize('flag', [Attitude.STATUS_INITIALISING, Attitude.STATUS_DEGRADED])
def test_attitude_not_ready_gives_a_null_demand(node_factory, executor, flag):
    # An estimator still calibrating must not be acted on (sec. 5.4.1: 2 s at rest).
    rig = Rig(node_factory, executor, controller='p')
    rig.tick(1.0)
    rig.send_setpoint(1.0, 10.0 * DEG, 0.0)
    d = rig.send_attitude(1.0, 0.0, 0.0, status=flag | Attitude.STATUS_GYRO_ONLY)
    assert d.status == ValveDemand.STATUS_NOT_READY and list(d.output) == [0.0, 0.0]
    assert 'not ready' in d.reason
    # once calibrated the same input is acted on
    d = rig.send_attitude(1.0, 0.0, 0.0, status=Attitude.STATUS_CALIBRATED)
    assert d.status == ValveDemand.STATUS_OK and np.any(np.abs(d.output) > 0)


def test_the_setpoint_used_is_the_latest_at_or_before_the_attitude(node_factory, executor):
    # The trajectory publishes a period ahead: attitude k pairs with setpoint k, not k + 1.
    rig = Rig(node_factory, executor, controller='p')
    rig.tick(2.0)
    rig.send_setpoint(2.0, 1.0 * DEG, 0.0)
    rig.send_setpoint(2.02, 3.0 * DEG, 0.0)
    d = rig.send_attitude(2.0, 0.0, 0.0)
    ld, la = _expected_lengths(1.0 * DEG, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(d.length_desired, ld, atol=1e-12)
    rig.tick(2.02)
    d = rig.send_attitude(2.02, 0.0, 0.0)
    ld, la = _expected_lengths(3.0 * DEG, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(d.length_desired, ld, atol=1e-12)


def test_lock_step_attitude_waits_for_its_setpoint(node_factory, executor):
    # await_setpoint (the lock-step graph): an attitude that outruns its setpoint is held, not
    # paired with the previous setpoint, and released as soon as the setpoint comes.
    rig = Rig(node_factory, executor, controller='p', await_setpoint=True, setpoint_wait=5.0)
    rig.tick(2.0)
    rig.send_setpoint(2.0, 1.0 * DEG, 0.0)
    n = len(rig.demands)
    msg = Attitude(theta=0.0, phi=0.0, alpha=0.0, beta=0.0)
    _time(msg.header.stamp, 2.02)
    rig.attitude.publish(msg)
    assert spin_until(executor, lambda: rig.node._gate.held is not None, timeout=3.0)
    assert len(rig.demands) == n                         # held: nothing published yet
    rig.setpoint.publish(_stamped_setpoint(2.02, 2.0 * DEG))     # (a step the rod speed allows in a period)
    assert spin_until(executor, lambda: len(rig.demands) > n, timeout=3.0)
    d = rig.demands[-1]
    assert _seconds(d.header.stamp) == pytest.approx(2.02) and d.status == ValveDemand.STATUS_OK
    np.testing.assert_allclose(d.length_desired, _expected_lengths(2.0 * DEG, 0.0, 0.0, 0.0)[0], atol=1e-12)


def test_lock_step_wait_expires_on_a_dead_trajectory(node_factory, executor):
    # No setpoint within setpoint_wait (wall s, sim time standing still): the attitude is acted on
    # with the latest setpoint, the expiry counted, and the staleness then nulls the demand.
    rig = Rig(node_factory, executor, controller='p', await_setpoint=True, setpoint_wait=0.05)
    rig.tick(2.0)
    rig.send_setpoint(2.0, 1.0 * DEG, 0.0)
    d = rig.send_attitude(2.02, 0.0, 0.0)
    assert d.status == ValveDemand.STATUS_OK and rig.node.counts['setpoint_waits_expired'] == 1
    np.testing.assert_allclose(d.length_desired, _expected_lengths(1.0 * DEG, 0.0, 0.0, 0.0)[0], atol=1e-12)
    rig.tick(2.06)
    d = rig.send_attitude(2.06, 0.0, 0.0)                # not held again: no setpoint since the expiry
    assert d.status == ValveDemand.STATUS_STALE_SETPOINT and rig.node.counts['setpoint_waits_expired'] == 1


def test_lock_step_re_offered_attitude_restarts_the_wait(node_factory, executor):
    # Set 0's setpoint lost (the trajectory and the controller not matched yet): the plant re-offers
    # set 0, and the repeat restarts the wait instead of ending it, so the setpoint the re-offer
    # brings is still used, and the next attitude waits for its own setpoint again.
    wait = 1.0
    rig = Rig(node_factory, executor, controller='p', await_setpoint=True, setpoint_wait=wait)
    rig.tick(0.0)
    n = len(rig.demands)
    first = Attitude(theta=0.0, phi=0.0, alpha=0.0, beta=0.0, status=Attitude.STATUS_CALIBRATED)
    start = time.monotonic()
    rig.attitude.publish(first)
    assert spin_until(executor, lambda: rig.node._gate.held is not None, timeout=3.0)
    spin_for(executor, 0.6 * wait)
    rig.attitude.publish(first)                         # the re-offer, before the wait ends
    spin_for(executor, 0.6 * wait)                      # past the first wait, within the restarted one
    assert len(rig.demands) == n and rig.node._gate.held is not None, \
        f'{len(rig.demands) - n} demands {time.monotonic() - start:.2f} s after the hold'
    rig.setpoint.publish(_stamped_setpoint(0.02, 1.0 * DEG))
    assert spin_until(executor, lambda: len(rig.demands) > n, timeout=3.0)
    assert rig.node.counts['setpoint_waits_expired'] == 0
    assert [_seconds(d.header.stamp) for d in rig.demands[n:]] == [0.0]    # one answer for set 0
    rig.tick(0.02)
    n = len(rig.demands)
    later = Attitude(theta=0.0, phi=0.0, alpha=0.0, beta=0.0, status=Attitude.STATUS_CALIBRATED)
    _time(later.header.stamp, 0.04)
    rig.attitude.publish(later)
    assert spin_until(executor, lambda: rig.node._gate.held is not None, timeout=3.0)   # held again


def _stamped_setpoint(t, theta, phi=0.0):
    msg = AttitudeSetpoint(theta=theta, phi=phi)
    _time(msg.header.stamp, t)
    return msg


def test_invalid_gains_at_start_up_and_on_change(node_factory):
    with pytest.raises(ParamSpecError, match='p.kp'):
        node_factory(ControllerNode, parameter_overrides=[Parameter('p.kp', value=-1.0)])
    with pytest.raises(ParamSpecError, match="controller: 'pd' is not one of"):
        node_factory(ControllerNode, parameter_overrides=[Parameter('controller', value='pd')])
    with pytest.raises(ValueError, match='load'):
        node_factory(ControllerNode, parameter_overrides=[Parameter('load', value='load9')])
    node = node_factory(ControllerNode, parameter_overrides=[Parameter('controller', value='pi')])
    nan = node.set_parameters([Parameter('pi.ki', value=math.nan)])[0]
    assert not nan.successful
    over = node.set_parameters([Parameter('output_limit', value=500.0)])[0]   # beyond the valve stroke
    assert not over.successful
    ok = node.set_parameters([Parameter('pi.ki', value=0.0)])[0]
    assert ok.successful and node._gate.controller.ki == 0.0


def test_run_time_changes_stay_in_the_envelope_and_safety_limits_are_read_only(node_factory):
    """The safety probe's p.kp := 1e8 and stale_periods := 10000 at run time are refused; a gain inside
    [0, 3 x default] is accepted, logged at WARN and counted; a wide gain is still a start-up choice."""
    node = node_factory(ControllerNode)
    huge = node.set_parameters([Parameter('p.kp', value=1.0e8)])[0]
    assert not huge.successful and 'run-time envelope' in huge.reason
    assert node._gate.controller.kp == P_GAINS['kp']
    for name in ('stale_periods', 'setpoint_stale_periods'):
        assert not node.set_parameters([Parameter(name, value=10000)])[0].successful
    assert node._gate.stale_periods == 5 and parameter_changes(node) == 0
    edge = LIVE_GAIN_FACTOR * P_GAINS['kp']
    assert node.set_parameters([Parameter('p.kp', value=edge)])[0].successful
    assert node._gate.controller.kp == edge and parameter_changes(node) == 1
    wide = node_factory(ControllerNode, parameter_overrides=[Parameter('p.kp', value=1.0e7)])
    assert wide._gate.controller.kp == 1.0e7


@pytest.mark.parametrize('kind', ['gravity_comp', 'computed_torque', 'robust_id'])
def test_node_demand_is_the_core_laws_and_nulls_on_a_stale_setpoint(node_factory, executor, kind):
    rig = Rig(node_factory, executor, controller=kind, load='load2')
    core = make_controller(kind, platform=PLATFORM, joint='gimbaled', load='load2')
    targets = ActuatorTargets(PlatformKinematics(PLATFORM, 'gimbaled'))
    for k in range(2):                     # two periods: the inverse dynamics differences the setpoint rate
        t, phi = 4.0 + k * PERIOD, 0.5 + math.pi * k * PERIOD
        rig.tick(t)
        rig.send_setpoint(t, 8.0 * DEG, phi, 0.0, math.pi)
        d = rig.send_attitude(t, 7.5 * DEG, phi - 0.05)
        desired = targets.desired(8.0 * DEG, phi, 0.0, math.pi)
        actual = targets.actual_lengths(np.array(gimbal_angles_from_axis(table_axis(7.5 * DEG, phi - 0.05))))
        assert d.status == ValveDemand.STATUS_OK
        np.testing.assert_allclose(d.output, core.update(desired.lengths - actual, PERIOD, desired),
                                   rtol=1e-6, atol=1e-6)
        assert np.any(np.abs(d.output) > 1.0)
    status = []
    for k in range(2, 6):                  # attitudes keep coming, the setpoint stops: fail to null
        t = 4.0 + k * PERIOD
        rig.tick(t)
        status.append(rig.send_attitude(t, 7.5 * DEG, 0.5))
    assert status[-1].status == ValveDemand.STATUS_STALE_SETPOINT
    assert list(status[-1].output) == [0.0, 0.0]


def test_a_setpoint_jump_is_rate_limited_and_counted_on_diagnostics(node_factory, executor):
    """Issue 12, item 2: a jump to 15 deg is acted on at most at the platform's largest rod speed
    (tvc_model.motion_limits.max_rod_speed) per period, and each limited demand is counted with its reason."""
    from tvc_model.motion_limits import max_rod_speed
    bound = max_rod_speed(PLATFORM) * PERIOD
    rig = Rig(node_factory, executor, controller='p')
    start = PlatformKinematics(PLATFORM, 'gimbaled').lengths_for(0.0, 0.0)
    desired = [start]
    for k in range(4):
        t = 5.0 + k * PERIOD
        rig.tick(t)
        rig.send_setpoint(t, 15.0 * DEG, 0.0)      # > 4 bounds of length away
        d = rig.send_attitude(t, 0.0, 0.0)
        assert d.status == ValveDemand.STATUS_OK, d.reason
        desired.append(np.array(d.length_desired))
    steps = np.abs(np.diff(np.vstack(desired), axis=0)).max(axis=1)
    np.testing.assert_allclose(steps, bound, rtol=1e-9)          # at the bound, never beyond
    assert rig.node._gate.rate_limit.limited == 4
    rig.diagnostics.clear()
    rig.tick(6.5)
    assert spin_until(executor, lambda: bool(rig.diagnostics), timeout=3.0)
    status = rig.diagnostics[-1].status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert values['setpoint_rate_limited'] == '4' and 'setpoint rate limited' in status.message
