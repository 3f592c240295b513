"""Node-level tests of ``tvc_control trajectory`` (in-process under sim time, and as a process)."""

import math
import signal
import subprocess
from pathlib import Path

import pytest
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from tvc_control.trajectories import Trajectory, TrajectorySpec
from tvc_control.trajectory_node import TrajectoryNode
from tvc_interfaces.msg import AttitudeSetpoint
from tvc_model.params import load_platform
from tvc_testing.fixtures import ros_env, spin_until

ROOT = Path(__file__).resolve().parents[4]
ROS2RUN = ROOT / 'tools' / 'ros2run'
PERIOD = load_platform().daq.period
H = load_platform().geometry.table_centre_height


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class ClockRig:
    """A sim-time trajectory node (circle) and a probe that drives /clock and collects the setpoints."""

    def __init__(self, node_factory, executor, **params):
        overrides = {'use_sim_time': True, 'trajectory': 'circle', **params}
        self.node = node_factory(TrajectoryNode, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()])
        self.executor = executor
        probe = node_factory('probe')
        self.got = []
        probe.create_subscription(AttitudeSetpoint, 'attitude/setpoint', self.got.append, 10)
        self.clock = probe.create_publisher(Clock, '/clock', 10)
        assert spin_until(executor, lambda: self.clock.get_subscription_count() > 0
                          and self.node.count_publishers('attitude/setpoint') > 0
                          and self.node.count_subscribers('attitude/setpoint') > 0)

    def tick(self, t: float) -> None:
        """Publish /clock = ``t`` s and wait for the setpoint it gives."""
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = int(t), int(round((t - int(t)) * 1e9))
        n = len(self.got)
        self.clock.publish(msg)
        assert spin_until(self.executor, lambda: len(self.got) > n, timeout=3.0), f'no setpoint after /clock {t}'


def test_start_time_anchors_the_rest(node_factory, executor):
    # The lock-step graph sets start_time 0: a first clock reading at 1.2 s is already
    # 1.2 s into the rest, whatever the node missed.
    rig = ClockRig(node_factory, executor, start_time=0.0, rest_duration=2.0, lookahead_periods=0)
    ref = Trajectory(TrajectorySpec(kind='circle', amplitude=math.radians(10.0), rest_duration=2.0), H)
    for t in (1.2, 1.98, 2.5):
        rig.tick(t)
        assert rig.got[-1].theta == pytest.approx(ref(t).theta) and rig.got[-1].phi == pytest.approx(ref(t).phi)
    assert rig.got[0].theta == 0.0 and rig.got[-1].theta == pytest.approx(math.radians(10.0))


def test_one_setpoint_per_clock_tick_a_period_ahead(node_factory, executor):
    # Lock-step: every /clock tick gives the setpoint of the next period, stamped with it.
    rig = ClockRig(node_factory, executor, start_time=0.0, rest_duration=0.0)
    ref = Trajectory(TrajectorySpec(kind='circle', amplitude=math.radians(10.0), rest_duration=0.0), H)
    ticks = [0.02 * k for k in range(1, 41)]
    for t in ticks:
        rig.tick(t)
    stamps = [round(_stamp(m), 6) for m in rig.got]
    assert stamps == [round(t + PERIOD, 6) for t in ticks]
    for m, s in zip(rig.got, stamps):
        assert m.phi == pytest.approx(ref(s).phi)


def test_one_clock_subscription_sets_the_node_clock_too(node_factory, executor):
    # Under sim time the node's /clock subscription is its only one (one wake a step): the
    # node clock takes each tick from it, before the setpoint of that tick goes out.
    rig = ClockRig(node_factory, executor, start_time=0.0, rest_duration=0.0)
    assert [s.topic_name for s in rig.node.subscriptions].count('/clock') == 1
    seen = []
    publish = rig.node._pub.publish
    rig.node._pub.publish = lambda msg: (seen.append(rig.node.get_clock().now().nanoseconds), publish(msg))
    for t in (0.5, 0.52, 0.54, 0.52):              # a tick repeated (the lock-step re-offer) and one back
        rig.tick(t)
    assert seen == [round(t * 1e9) for t in (0.5, 0.52, 0.54, 0.52)]
    assert rig.node.get_clock().now().nanoseconds == round(0.52e9)


def test_sim_time_rest_then_circle(node_factory, executor):
    rig = ClockRig(node_factory, executor, rest_duration=2.0, amplitude=math.radians(10.0), lookahead_periods=0)
    start = 100.0                                  # sim time does not start at 0: t0 is the first reading
    published = []
    for k in range(1, 176):                        # 3.5 s of sim time, one DAQ period per step
        t = start + k * PERIOD
        rig.tick(t)
        published.append(round(t, 6))
    got = rig.got
    stamps = [round(_stamp(m), 6) for m in got]
    assert set(stamps) <= set(published)           # stamped with the (sim) node clock
    t0 = stamps[0]
    ref = Trajectory(TrajectorySpec(kind='circle', amplitude=math.radians(10.0), rest_duration=2.0), H)
    rest = [m for m, s in zip(got, stamps) if s - t0 < 2.0 - 1e-6]
    moving = [(m, s) for m, s in zip(got, stamps) if s - t0 >= 2.0 - 1e-6]
    assert len(rest) >= 95 and len(moving) >= 70
    assert all(m.theta == 0.0 and m.phi_rate == 0.0 for m in rest)        # 2 s at the vertical
    for m, s in moving:
        expected = ref(s - t0)
        assert m.theta == pytest.approx(math.radians(10.0))
        assert m.phi == pytest.approx(expected.phi, abs=1e-6)
        assert m.phi_rate == pytest.approx(math.pi)
        assert not m.clipped
    assert moving[-1][0].phi == pytest.approx(math.pi * (moving[-1][1] - t0 - 2.0), abs=1e-6)


def test_clip_and_reject_on_the_node(node_factory, executor):
    probe = node_factory('probe')
    got = []
    probe.create_subscription(AttitudeSetpoint, 'attitude/setpoint', got.append, 10)
    wide = [Parameter('trajectory', value='step'), Parameter('amplitude', value=math.radians(35.0)),
            Parameter('rest_duration', value=0.0), Parameter('rate', value=200.0)]
    node = node_factory(TrajectoryNode, parameter_overrides=wide + [Parameter('out_of_reach', value='clip')])
    assert spin_until(executor, lambda: len(got) >= 3, timeout=5.0)
    assert all(m.clipped and m.theta < math.radians(35.0) for m in got)
    node.set_parameters([Parameter('out_of_reach', value='reject')])
    n = len(got)
    assert spin_until(executor, lambda: node.rejected >= 5, timeout=5.0)
    spin_until(executor, lambda: False, timeout=0.1)
    assert len(got) <= n + 1                      # at most one in flight when the mode changed


def test_invalid_parameters_at_start_up(node_factory):
    with pytest.raises(ValueError, match="trajectory: 'spiral' is not one of"):
        node_factory(TrajectoryNode, parameter_overrides=[Parameter('trajectory', value='spiral')])
    with pytest.raises(ValueError, match='out_of_reach'):
        node_factory(TrajectoryNode, parameter_overrides=[Parameter('out_of_reach', value='ignore')])
    with pytest.raises(ValueError, match='amplitude: 3.0 is outside'):
        node_factory(TrajectoryNode, parameter_overrides=[Parameter('amplitude', value=3.0)])


def test_invalid_parameter_changes_are_rejected(node_factory):
    node = node_factory(TrajectoryNode)
    bad = node.set_parameters([Parameter('trajectory', value='spiral')])[0]
    assert not bad.successful and 'not one of' in bad.reason
    zero = node.set_parameters([Parameter('angular_rate', value=0.0)])[0]
    assert not zero.successful and 'angular_rate' in zero.reason
    assert not node.set_parameters([Parameter('joint', value='homokinetic')])[0].successful   # read-only
    ok = node.set_parameters([Parameter('trajectory', value='two_point')])[0]
    assert ok.successful and node.get_parameter('trajectory').value == 'two_point'


def _run(processes, ros_domain, *ros_args):
    return processes.popen([str(ROS2RUN), 'tvc_control', 'trajectory', '--ros-args', *ros_args],
                           env=ros_env(ros_domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)


def test_process_exits_non_zero_with_a_clear_error(ros_domain, processes):
    proc = _run(processes, ros_domain, '-p', 'trajectory:=spiral')
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert "invalid parameters: trajectory: 'spiral' is not one of" in err


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_process_shuts_down_cleanly(ros_domain, node_factory, executor, sig, processes):
    probe = node_factory('probe')
    got = []
    probe.create_subscription(AttitudeSetpoint, 'attitude/setpoint', got.append, 10)
    proc = _run(processes, ros_domain, '-r', '__ns:=/tvc', '-r', 'attitude/setpoint:=/attitude/setpoint')
    assert spin_until(executor, lambda: len(got) >= 3, timeout=20.0), proc.stderr.read() if proc.poll() else ''
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err


def test_run_time_amplitude_stays_in_its_envelope(node_factory):
    """The safety probe's amplitude := 0.78 rad at run time is refused (15 deg at most while running)."""
    from tvc_control.trajectory_params import LIVE_AMPLITUDE
    node = node_factory(TrajectoryNode)
    res = node.set_parameters([Parameter('amplitude', value=0.78)])[0]
    assert not res.successful and 'run-time envelope' in res.reason
    assert node.get_parameter('amplitude').value == pytest.approx(math.radians(10.0))
    assert node.set_parameters([Parameter('amplitude', value=LIVE_AMPLITUDE)])[0].successful
