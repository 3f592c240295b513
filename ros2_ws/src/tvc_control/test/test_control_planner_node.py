"""``tvc_control planner`` node: demands in, spool-motion commands out (in-process, own DDS domain)."""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from tvc_testing.fixtures import spin_until

from tvc_control.planner_node import PlannerNode
from tvc_interfaces.msg import ValveCommand, ValveDemand
from tvc_model.params import ParameterError, load_platform
from tvc_model.stepper import SpoolMotion, quantize_target, trajectory_violations

PLATFORM = load_platform()
VALVE = PLATFORM.valve
PERIOD = PLATFORM.daq.period


class Rig:
    """The planner node plus a peer that publishes demands and collects commands and diagnostics."""

    def __init__(self, node_factory, executor, **overrides):
        params = [Parameter(k, value=v) for k, v in overrides.items()]
        self.node = node_factory(PlannerNode, parameter_overrides=params)
        self.peer = node_factory('planner_test_peer')
        self.executor = executor
        self.commands: list[ValveCommand] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.pub = self.peer.create_publisher(ValveDemand, 'valves/demand', 10)
        self.peer.create_subscription(ValveCommand, 'valves/command', self.commands.append, 10)
        self.peer.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        assert spin_until(executor, lambda: self.pub.get_subscription_count() > 0
                          and self.node.count_subscribers('valves/command') > 0, timeout=10.0)

    def demand(self, t, angles, status=ValveDemand.STATUS_OK, expect=True):
        msg = ValveDemand()
        msg.header.stamp.sec = int(t)
        msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
        msg.spool_angle = [float(a) for a in angles]
        msg.status = status
        n, received = len(self.commands), self.node.counts['demands']
        self.pub.publish(msg)
        assert spin_until(self.executor, lambda: self.node.counts['demands'] > received, timeout=10.0)
        if expect:
            assert spin_until(self.executor, lambda: len(self.commands) > n, timeout=10.0)
            return self.commands[-1]
        return None


def motions(cmd):
    return [SpoolMotion(v.start_angle, v.start_velocity, v.target_angle,
                        np.asarray(v.durations), np.asarray(v.accelerations)) for v in cmd.valves]


def test_command_answers_the_demand(node_factory, executor):
    rig = Rig(node_factory, executor)
    t = 37 * PERIOD
    demand = [0.1, -0.5]                           # HA2 beyond the stroke: clipped
    cmd = rig.demand(t, demand)
    assert (cmd.header.stamp.sec, cmd.header.stamp.nanosec) == (0, 740_000_000)
    assert cmd.step == 37 and not cmd.null
    for motion, target in zip(motions(cmd), demand):
        goal = quantize_target(VALVE, target)
        assert motion.target_angle == pytest.approx(goal)
        assert motion.state(motion.duration()) == (pytest.approx(goal), 0.0)
        assert motion.violations(VALVE) == []
    assert motions(cmd)[1].target_angle == pytest.approx(-VALVE.stroke)
    assert rig.node.counts['clipped'] == 1


def test_consecutive_commands_are_continuous(node_factory, executor):
    rig = Rig(node_factory, executor)
    first = rig.demand(1.0, [0.2, 0.0])
    second = rig.demand(1.0 + PERIOD, [-0.1, 0.05])     # HA1 mid-motion, reverses
    assert second.step == first.step + 1
    for k in range(2):
        plans = [(0.0, motions(first)[k]), (PERIOD, motions(second)[k])]
        assert trajectory_violations(plans, VALVE) == []
    m1 = motions(first)[0]
    p, v = m1.state(PERIOD)
    assert v > 0.0                                   # still moving towards 0.2 rad
    assert (motions(second)[0].start_angle, motions(second)[0].start_velocity) == \
        (pytest.approx(p, abs=1e-12), pytest.approx(v, abs=1e-9))


def test_non_finite_demand_gives_a_null_command(node_factory, executor):
    rig = Rig(node_factory, executor)
    rig.demand(0.0, [0.1, 0.1])
    cmd = rig.demand(PERIOD, [math.nan, 0.1])
    assert cmd.null
    assert all(m.target_angle == 0.0 for m in motions(cmd))
    assert rig.node.counts['rejected_non_finite'] == 1
    cmd = rig.demand(2 * PERIOD, [0.1, math.inf])
    assert cmd.null and rig.node.counts['rejected_non_finite'] == 2
    assert spin_until(executor, lambda: any(
        kv.key == 'rejected_non_finite' and kv.value == '2'
        for arr in rig.diagnostics for s in arr.status for kv in s.values), timeout=5.0)


def test_not_ok_demand_gives_a_null_command(node_factory, executor):
    rig = Rig(node_factory, executor)
    cmd = rig.demand(0.5, [0.1, 0.1], status=ValveDemand.STATUS_STALE_FEEDBACK)
    assert cmd.null and all(m.target_angle == 0.0 for m in motions(cmd))
    cmd = rig.demand(0.52, [0.1, 0.1])
    assert not cmd.null and motions(cmd)[0].target_angle == pytest.approx(quantize_target(VALVE, 0.1))


def test_out_of_order_demand_is_dropped(node_factory, executor):
    rig = Rig(node_factory, executor)
    rig.demand(1.0, [0.1, 0.1])
    rig.demand(0.98, [0.2, 0.2], expect=False)
    rig.demand(1.0, [0.2, 0.2], expect=False)           # duplicate stamp
    assert rig.node.counts['rejected_out_of_order'] == 2
    assert len(rig.commands) == 1
    cmd = rig.demand(1.02, [0.0, 0.0])
    assert cmd.step == 51


def test_a_repeated_demand_is_answered_with_the_same_command(node_factory, executor):
    # the lock-step plant's re-offer of set 0 reaches the planner as the same demand again:
    # the same command is published again (a plant that missed it gets it), not planned twice
    rig = Rig(node_factory, executor)
    first = rig.demand(1.0, [0.1, -0.1])
    again = rig.demand(1.0, [0.1, -0.1])
    assert again == first and rig.node.counts['repeated'] == 1
    assert rig.node.counts['rejected_out_of_order'] == 0
    later = rig.demand(1.02, [0.1, -0.1])                 # continues from the single plan
    assert motions(later)[0].start_angle == pytest.approx(motions(first)[0].target_angle, abs=1e-3)


def test_period_parameter(node_factory, executor):
    rig = Rig(node_factory, executor, period=0.01)
    assert rig.demand(0.5, [0.0, 0.0]).step == 50
    # the period times every command: a safety parameter, read-only at run time
    refused = rig.node.set_parameters([Parameter('period', value=0.02)])[0]
    assert not refused.successful and 'read-only' in refused.reason
    assert rig.demand(1.0, [0.0, 0.0]).step == 100
    assert rig.node.get_parameter('period').value == 0.01
    assert rig.node.describe_parameter('period').read_only
    rng = rig.node.describe_parameter('period').floating_point_range[0]
    assert (rng.from_value, rng.to_value) == (1e-4, 1.0)
    assert rig.node.describe_parameter('platform_file').read_only


def test_invalid_platform_file_is_rejected(node_factory, tmp_path):
    bad = tmp_path / 'platform.yaml'
    bad.write_text('valve: {}\n')
    with pytest.raises(ParameterError):
        node_factory(PlannerNode, parameter_overrides=[Parameter('platform_file', value=str(bad))])
